# detect/: the deployable library. Depends on FFTW3, LAPACKE and cJSON only; never on SUNDIALS
# or libsndfile, so that a drive controller can embed it.
set(TORSIO_DETECT_SOURCES
    drive.c
    json_strict.c
    adhesion.c
    modes.c
    phase.c
    fftw_lock.c
    ${TORSIO_DETECT_EXTRA_SOURCES})
# The detector's stages (detector.c and det_*.c: det_cond, det_front, det_track, det_interf,
# det_decide, det_slip, det_events, det_plan; det_internal.h lists their jobs).
file(GLOB TORSIO_DETECTOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/detector*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/det_*.c)

add_library(torsio_detect ${TORSIO_DETECT_SOURCES} ${TORSIO_DETECTOR_SOURCES})
add_library(torsio::detect ALIAS torsio_detect)
set_target_properties(torsio_detect PROPERTIES OUTPUT_NAME torsio_detect
                                               POSITION_INDEPENDENT_CODE ON
                                               VERSION ${PROJECT_VERSION}
                                               EXPORT_NAME detect)
target_include_directories(torsio_detect PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
find_package(Threads REQUIRED)
target_link_libraries(torsio_detect PRIVATE PkgConfig::FFTW3 PkgConfig::LAPACKE PkgConfig::CJSON
                                    Threads::Threads PUBLIC m)
torsio_strict(torsio_detect)

# The same library as a shared object, for the Python package (python/): the static archive whole,
# plus the struct-layout table the binding checks itself against. Not installed with the C
# library (a consumer linking -ltorsio_detect keeps getting the static one); pip bundles it.
add_library(torsio_detect_shared SHARED ${PROJECT_SOURCE_DIR}/python/abi/layout.c)
set_target_properties(torsio_detect_shared PROPERTIES OUTPUT_NAME torsio_detect)
target_link_libraries(torsio_detect_shared PRIVATE $<LINK_LIBRARY:WHOLE_ARCHIVE,torsio_detect>)
target_link_options(torsio_detect_shared PRIVATE -Wl,--no-undefined)
torsio_strict(torsio_detect_shared)

# Install: library, headers, exported CMake targets and a pkg-config file.
install(TARGETS torsio_detect EXPORT torsioTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/torsio DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT torsioTargets NAMESPACE torsio::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/torsio)
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/torsioConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/torsioConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/torsio)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/torsioConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/torsioConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/torsioConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/torsio)
configure_file(${PROJECT_SOURCE_DIR}/cmake/torsio-detect.pc.in
               ${CMAKE_CURRENT_BINARY_DIR}/torsio-detect.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/torsio-detect.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
