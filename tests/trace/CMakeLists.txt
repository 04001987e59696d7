# tests/trace: the trace library (trace/): writing and reading traces and sidecars, and the readers
# of recordings (audio, CSV, raw float32), on good and malformed input.
torsio_test(trace_recording SOURCES recording_test.c LIBS torsio_trace PkgConfig::SNDFILE m
            TIMEOUT 60)
