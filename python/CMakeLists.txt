# python/: the shared objects the Python package wraps with ctypes, besides libtorsio_detect.so
# (built in detect/): the trace library as libtorsio_trace.so, with the table of its struct
# layouts the binding checks itself against (abi/trace_layout.c). Not installed with the C
# libraries; `pip install ./python` bundles it into the package.
add_library(torsio_trace_shared SHARED abi/trace_layout.c)
set_target_properties(torsio_trace_shared PROPERTIES OUTPUT_NAME torsio_trace)
target_link_libraries(torsio_trace_shared PRIVATE $<LINK_LIBRARY:WHOLE_ARCHIVE,torsio_trace>)
target_link_options(torsio_trace_shared PRIVATE -Wl,--no-undefined)
torsio_strict(torsio_trace_shared)
