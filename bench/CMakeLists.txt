# bench/: benchmarks and the `torsio bench` subcommand. The benchmark programs are built only with
# -DTORSIO_BENCH=ON and never registered with ctest. Each component's benchmarks are listed in
# their own .cmake file here.
add_library(torsio_bench_cli STATIC cmd_stub.c)
target_link_libraries(torsio_bench_cli PUBLIC torsio_cliutil)
torsio_strict(torsio_bench_cli)

if(TORSIO_BENCH)
  include(${CMAKE_CURRENT_SOURCE_DIR}/sim.cmake OPTIONAL)
  include(${CMAKE_CURRENT_SOURCE_DIR}/detect.cmake OPTIONAL)
endif()
