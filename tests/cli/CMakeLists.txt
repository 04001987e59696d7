# tests/cli: `torsio detect` — readers and the program on good and bad
# input. The unit tests compile the cli sources they test directly, so they build and run even
# while the detector library is in progress.
set(CLI_DIR ${PROJECT_SOURCE_DIR}/cli)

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

# ./run: --help, usage errors, package lists of demo and test, build folders, CI's commands.
add_test(NAME cli_run_script COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}
                                     -P ${CMAKE_CURRENT_SOURCE_DIR}/run_script.cmake)

# Input sanity warnings (cli/sanity.c): unit rules and `torsio detect` warning with exit 0.
torsio_test(cli_sanity SOURCES sanity_test.c ${CLI_DIR}/sanity.c
            LIBS torsio_cliutil torsio_sim torsio_trace PkgConfig::SNDFILE m TIMEOUT 120)
target_include_directories(cli_sanity PRIVATE ${CLI_DIR})
target_compile_definitions(cli_sanity PRIVATE TORSIO_EXE="$<TARGET_FILE:torsio>")
add_dependencies(cli_sanity torsio)

# Malformed input across every command: exit status, message fragment, no file created or lost.
torsio_test(cli_bad_input SOURCES bad_input.c LIBS m TIMEOUT 300)
target_compile_definitions(cli_bad_input PRIVATE TORSIO_EXE="$<TARGET_FILE:torsio>")
add_dependencies(cli_bad_input torsio)

# The progress bar: silent off a terminal, rate and ETA on a pseudo-terminal.
torsio_test(cli_progress SOURCES progress_test.c LIBS torsio_cliutil TIMEOUT 60)
target_include_directories(cli_progress PRIVATE ${CLI_DIR})

# Conventions of the command line; sim --from reproducing a trace; -j not changing results; one
# figure style (shared colours, keys outside the panels) across plot, detect --plot and modes --plot.
foreach(t options sim_from jobs figure_style)
  torsio_test(cli_${t} SOURCES ${t}_test.c LIBS m TIMEOUT 300)
  target_compile_definitions(cli_${t} PRIVATE TORSIO_EXE="$<TARGET_FILE:torsio>")
  add_dependencies(cli_${t} torsio)
endforeach()

# torsio detect on the shared option parser, --scale on every format, --plot by extension, and
# --phases on a simulated trace's phase currents against its i1q.
torsio_test(cli_detect SOURCES detect_cli_test.c LIBS PkgConfig::SNDFILE PkgConfig::CJSON m TIMEOUT 300)
target_compile_definitions(cli_detect PRIVATE TORSIO_EXE="$<TARGET_FILE:torsio>")
add_dependencies(cli_detect torsio)
