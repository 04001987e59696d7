# bench/: the benchmark library behind `torsio bench` (torsio_benchlib: matching rule, latency
# limits, baselines, accuracy/acceptance/speed harness), always built because the torsio program
# links it; plus stand-alone benchmark programs, built only with -DTORSIO_BENCH=ON and never
# registered with ctest. Each component's benchmark programs are listed in their own .cmake file.
file(GLOB TORSIO_BENCHLIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib_*.c)
add_library(torsio_benchlib STATIC match.c oracle.c baselines.c ${TORSIO_BENCHLIB_SOURCES})
target_include_directories(torsio_benchlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(torsio_benchlib PUBLIC torsio_sim torsio_trace torsio_detect
                                      PRIVATE PkgConfig::FFTW3 PkgConfig::CJSON m)
torsio_strict(torsio_benchlib)
# dataset generation speed, once the datasets library is part of the build
if(TARGET torsio_datasets)
  target_link_libraries(torsio_benchlib PRIVATE torsio_datasets)
  target_compile_definitions(torsio_benchlib PRIVATE TORSIO_BENCH_HAVE_DATASETS=1)
endif()
# `torsio bench` (cli/cmd_bench.c) is one of the program's commands.
target_link_libraries(torsio_cli_cmds PUBLIC torsio_benchlib)

if(TORSIO_BENCH)
  include(${CMAKE_CURRENT_SOURCE_DIR}/sim.cmake OPTIONAL)
  include(${CMAKE_CURRENT_SOURCE_DIR}/detect.cmake OPTIONAL)
endif()
