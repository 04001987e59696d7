# Simulator tests (sim/): closed forms, steady traction, modes, the seed scenario, determinism,
# bad input through the API and through the torsio program.
set(SIM_LIBS torsio_sim torsio_detect m)
torsio_test(sim_single_inertia SOURCES sim_single_inertia.c LIBS ${SIM_LIBS} TIMEOUT 60)
torsio_test(sim_two_disc SOURCES sim_two_disc.c LIBS ${SIM_LIBS} TIMEOUT 60)
torsio_test(sim_energy SOURCES sim_energy.c LIBS ${SIM_LIBS} TIMEOUT 120)
torsio_test(sim_steady_creep SOURCES sim_steady_creep.c LIBS ${SIM_LIBS} TIMEOUT 60)
torsio_test(sim_mode_freq SOURCES sim_mode_freq.c LIBS ${SIM_LIBS} PkgConfig::FFTW3 TIMEOUT 60)
find_package(Threads REQUIRED)
torsio_test(sim_seed SOURCES sim_seed.c LIBS ${SIM_LIBS} Threads::Threads TIMEOUT 300)
torsio_test(sim_determinism SOURCES sim_determinism.c LIBS ${SIM_LIBS} TIMEOUT 180)
torsio_test(sim_bad_input SOURCES sim_bad_input.c LIBS ${SIM_LIBS} TIMEOUT 60)

add_executable(sim_cli sim_cli.c)
target_include_directories(sim_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
torsio_strict(sim_cli)
add_test(NAME sim_cli COMMAND sim_cli $<TARGET_FILE:torsio> ${CMAKE_CURRENT_BINARY_DIR}/cli-work)
set_tests_properties(sim_cli PROPERTIES TIMEOUT 120)
