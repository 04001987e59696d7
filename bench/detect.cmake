# Detector benchmarks (issue 4): built with -DTORSIO_BENCH=ON, never registered with ctest.
file(GLOB TORSIO_DETECT_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/detect_*.c)
foreach(src ${TORSIO_DETECT_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE torsio_detect m)
  torsio_strict(${name})
endforeach()
