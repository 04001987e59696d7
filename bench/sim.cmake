# Simulator speed benchmark (built with -DTORSIO_BENCH=ON, never a ctest):
#   build/bench/torsio_bench_sim [runs]
add_executable(torsio_bench_sim ${CMAKE_CURRENT_LIST_DIR}/sim_speed.c)
target_link_libraries(torsio_bench_sim PRIVATE torsio_sim m)
torsio_strict(torsio_bench_sim)
# Tractive effort curve and its figure: build/bench/torsio_bench_fv [docs/fv.png] [seconds]
add_executable(torsio_bench_fv ${CMAKE_CURRENT_LIST_DIR}/sim_fv.c)
target_link_libraries(torsio_bench_fv PRIVATE torsio_sim m)
torsio_strict(torsio_bench_fv)
# The seed scenario under each controller variant: build/bench/torsio_bench_variants [seeds]
add_executable(torsio_bench_variants ${CMAKE_CURRENT_LIST_DIR}/sim_variants.c)
target_link_libraries(torsio_bench_variants PRIVATE torsio_sim m)
torsio_strict(torsio_bench_variants)
