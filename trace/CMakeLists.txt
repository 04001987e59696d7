# trace/: the trace format (torsio/trace.h, torsio/recording.h, docs/formats.md): writing and
# reading traces (libsndfile audio + sidecar JSON) and reading recordings (audio, CSV, raw
# float32). Library torsio_trace, on libsndfile and cJSON only (no SUNDIALS, no detector), used by
# the simulator, the torsio program, datasets and the Python reader.
add_library(torsio_trace STATIC trace.c recording.c)
add_library(torsio::trace ALIAS torsio_trace)
target_include_directories(torsio_trace PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(torsio_trace PRIVATE PkgConfig::SNDFILE PkgConfig::CJSON m)
set_target_properties(torsio_trace PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_definitions(torsio_trace PRIVATE TORSIO_TRACE_VERSION="${PROJECT_VERSION}")
torsio_strict(torsio_trace)
