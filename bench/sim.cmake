# Simulator speed benchmark (built with -DTORSIO_BENCH=ON, never a ctest):
#   build/bench/torsio_bench_sim [runs]
add_executable(torsio_bench_sim ${CMAKE_CURRENT_LIST_DIR}/sim_speed.c)
target_link_libraries(torsio_bench_sim PRIVATE torsio_sim m)
torsio_strict(torsio_bench_sim)
