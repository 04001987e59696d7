# tests/cli: `torsio detect` — readers, the phase-current PLL, and the program on good and bad
# input. The unit tests compile the cli sources they test directly, so they build and run even
# while the detector library is in progress.
set(CLI_DIR ${PROJECT_SOURCE_DIR}/cli)

torsio_test(cli_phases SOURCES phases_test.c ${CLI_DIR}/phases.c LIBS m TIMEOUT 60)
target_include_directories(cli_phases PRIVATE ${CLI_DIR})

# Tests that run the real program: its path is compiled in.
torsio_test(cli_program SOURCES program_test.c LIBS PkgConfig::SNDFILE m TIMEOUT 120)
target_compile_definitions(cli_program PRIVATE TORSIO_EXE="$<TARGET_FILE:torsio>")
add_dependencies(cli_program torsio)

# End to end: a synthesised growing 53 Hz oscillation gives a torsion event; none without it.
torsio_test(cli_e2e SOURCES e2e_test.c LIBS PkgConfig::SNDFILE m TIMEOUT 120)
target_compile_definitions(cli_e2e PRIVATE TORSIO_EXE="$<TARGET_FILE:torsio>")
add_dependencies(cli_e2e torsio)

# The libraries never include the program's code; every subcommand lives in cli/.
add_test(NAME cli_layering COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}
                                   -P ${CMAKE_CURRENT_SOURCE_DIR}/layering.cmake)
