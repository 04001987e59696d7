# cli/: the torsio program (a dispatcher to each component's subcommand) and the small helpers
# every subcommand shares (errors, gnuplot, atomic output files).
add_library(torsio_cliutil STATIC util.c)
target_include_directories(torsio_cliutil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
torsio_strict(torsio_cliutil)

add_executable(torsio torsio.c)
target_link_libraries(torsio PRIVATE torsio_detect_cli torsio_sim_cli torsio_datasets_cli
                                     torsio_bench_cli torsio_cliutil)
torsio_strict(torsio)
install(TARGETS torsio RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
