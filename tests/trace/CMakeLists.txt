# tests/trace: the trace library (trace/): writing and reading traces and sidecars, and the readers
# of recordings (audio, CSV, raw float32), on good and malformed input.
torsio_test(trace_recording SOURCES recording_test.c LIBS torsio_trace PkgConfig::SNDFILE m
            TIMEOUT 60)
foreach(t writer commit signals strict)
  torsio_test(trace_${t} SOURCES ${t}_test.c LIBS torsio_trace PkgConfig::SNDFILE m TIMEOUT 60)
endforeach()
target_link_libraries(trace_strict PRIVATE torsio_detect torsio_sim PkgConfig::CJSON)
target_include_directories(trace_strict PRIVATE ${PROJECT_SOURCE_DIR}/detect)
target_include_directories(trace_commit PRIVATE ${PROJECT_SOURCE_DIR}/trace
                                                ${PROJECT_SOURCE_DIR}/detect)
