# cli/: the torsio program (a dispatcher to each component's subcommand), the helpers every
# subcommand shares (errors, gnuplot, atomic output files), and `torsio detect`. That command lives
# here, not in detect/, because it reads recordings through trace/ (libsndfile), which the
# embeddable detect/ library must never depend on.
add_library(torsio_cliutil STATIC util.c)
target_include_directories(torsio_cliutil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
torsio_strict(torsio_cliutil)

file(GLOB TORSIO_CLI_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/phases*.c)
add_library(torsio_cli_cmds STATIC ${TORSIO_CLI_CMD_SOURCES})
target_link_libraries(torsio_cli_cmds PUBLIC torsio_detect torsio_trace torsio_cliutil
                                              PkgConfig::SNDFILE PkgConfig::CJSON m)
torsio_strict(torsio_cli_cmds)

add_executable(torsio torsio.c)
target_link_libraries(torsio PRIVATE torsio_cli_cmds torsio_detect_cli torsio_sim_cli
                                     torsio_cliutil)
torsio_strict(torsio)
install(TARGETS torsio RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
