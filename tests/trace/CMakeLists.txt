# tests/trace: the trace library (trace/): writing and reading traces and sidecars, and the readers
# of recordings (audio, CSV, raw float32), on good and malformed input.
torsio_test(trace_recording SOURCES recording_test.c LIBS torsio_trace PkgConfig::SNDFILE m
            TIMEOUT 60)
foreach(t writer commit signals strict)
  torsio_test(trace_${t} SOURCES ${t}_test.c LIBS torsio_trace PkgConfig::SNDFILE m TIMEOUT 60)
endforeach()
target_link_libraries(trace_strict PRIVATE torsio_detect torsio_sim PkgConfig::CJSON)
target_link_libraries(trace_writer PRIVATE PkgConfig::FLAC) # decodes with libFLAC too
target_include_directories(trace_strict PRIVATE ${PROJECT_SOURCE_DIR}/detect)
target_include_directories(trace_commit PRIVATE ${PROJECT_SOURCE_DIR}/trace
                                                ${PROJECT_SOURCE_DIR}/detect)
torsio_test(trace_csv SOURCES csv_test.c LIBS torsio_trace m TIMEOUT 60)
target_include_directories(trace_csv PRIVATE ${PROJECT_SOURCE_DIR}/trace ${PROJECT_SOURCE_DIR}/detect)
torsio_test(trace_export SOURCES export_test.c LIBS torsio_trace m TIMEOUT 120)
target_compile_definitions(trace_export PRIVATE TORSIO_EXE="$<TARGET_FILE:torsio>")
add_dependencies(trace_export torsio)
