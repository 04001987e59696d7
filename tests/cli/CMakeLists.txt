# tests/cli: `torsio detect` — readers, the phase-current PLL, and the program on good and bad
# input. The unit tests compile the cli sources they test directly, so they build and run even
# while the detector library is in progress.
set(CLI_DIR ${PROJECT_SOURCE_DIR}/cli)

torsio_test(cli_phases SOURCES phases_test.c ${CLI_DIR}/phases.c LIBS m TIMEOUT 60)
target_include_directories(cli_phases PRIVATE ${CLI_DIR})
