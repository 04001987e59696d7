# bench/: benchmarks, built only with -DTORSIO_BENCH=ON and never registered with ctest.
add_library(torsio_bench_cli STATIC cmd_stub.c)
target_link_libraries(torsio_bench_cli PUBLIC torsio_cliutil)
torsio_strict(torsio_bench_cli)
