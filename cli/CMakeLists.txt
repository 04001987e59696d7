# cli/: the torsio program: the dispatcher, every subcommand (sim, plot, demo, modes, detect, ...),
# the helpers they share (errors, option parsing, gnuplot, atomic output files) and the figures.
# The libraries below it (detect/, sim/, datasets/, ...) never include anything from here.
find_package(Threads REQUIRED)
add_library(torsio_cliutil STATIC util.c progress.c)
target_link_libraries(torsio_cliutil PUBLIC Threads::Threads m)
target_include_directories(torsio_cliutil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
torsio_strict(torsio_cliutil)

file(GLOB TORSIO_CLI_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/plot.c ${CMAKE_CURRENT_SOURCE_DIR}/demo_detect.c
     ${CMAKE_CURRENT_SOURCE_DIR}/sanity.c)
add_library(torsio_cli_cmds STATIC ${TORSIO_CLI_CMD_SOURCES})
target_link_libraries(torsio_cli_cmds PUBLIC torsio_sim torsio_datasets torsio_detect torsio_trace
                                             torsio_cliutil
                                             PkgConfig::SNDFILE PkgConfig::CJSON Threads::Threads m)
torsio_strict(torsio_cli_cmds)

add_executable(torsio torsio.c)
target_link_libraries(torsio PRIVATE torsio_cli_cmds torsio_cliutil)
torsio_strict(torsio)
install(TARGETS torsio RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
