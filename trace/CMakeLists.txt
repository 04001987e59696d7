# trace/: the trace format (torsio/trace.h, torsio/recording.h, docs/formats.md): writing and
# reading traces (libsndfile audio + sidecar JSON) and reading recordings (audio, CSV, raw
# float32). Library torsio_trace, on libsndfile, cJSON and libcsv only (no SUNDIALS, no detector),
# used by the simulator, the torsio program, datasets and the Python reader. The strict JSON
# helper of detect/ is compiled in under its own names (TORSIO_JSON_STRICT_TRACE), since this
# library does not link detect/.
find_package(Threads REQUIRED)
# libcsv (Debian libcsv-dev) parses CSV recordings (RFC 4180); it ships no pkg-config file.
find_path(TORSIO_LIBCSV_INCLUDE csv.h REQUIRED)
find_library(TORSIO_LIBCSV csv REQUIRED)
# FLAC traces are encoded with libFLAC directly (write.c); libsndfile, which depends on it, reads
# them and writes WAV.
pkg_check_modules(FLAC REQUIRED IMPORTED_TARGET GLOBAL flac) # GLOBAL: tests/trace decodes with it
add_library(torsio_trace STATIC trace.c write.c recording.c
                                ${PROJECT_SOURCE_DIR}/detect/json_strict.c)
add_library(torsio::trace ALIAS torsio_trace)
target_include_directories(torsio_trace PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                                ${PROJECT_SOURCE_DIR}/detect
                                                ${TORSIO_LIBCSV_INCLUDE})
target_link_libraries(torsio_trace PRIVATE PkgConfig::SNDFILE PkgConfig::FLAC PkgConfig::CJSON ${TORSIO_LIBCSV}
                                           Threads::Threads m)
set_target_properties(torsio_trace PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Program version and the commit it was built from (git describe at configure time; "unknown"
# outside a git checkout), written into every sidecar.
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE TORSIO_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE TORSIO_GIT_RC ERROR_QUIET)
if(NOT TORSIO_GIT_RC EQUAL 0 OR TORSIO_GIT_DESCRIBE STREQUAL "")
  set(TORSIO_GIT_DESCRIBE unknown)
endif()
set(TORSIO_COMMIT "${TORSIO_GIT_DESCRIBE}" CACHE STRING "commit written into trace sidecars" FORCE)
target_compile_definitions(torsio_trace PRIVATE TORSIO_TRACE_VERSION="${PROJECT_VERSION}"
                                                TORSIO_TRACE_COMMIT="${TORSIO_COMMIT}"
                                                TORSIO_JSON_STRICT_TRACE=1)
torsio_strict(torsio_trace)
