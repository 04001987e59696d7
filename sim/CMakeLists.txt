# sim/: the nonlinear drive-chain model of MODEL.md, integrated with CVODE. (Being built.)
add_library(torsio_sim_cli STATIC cmd_stub.c)
target_link_libraries(torsio_sim_cli PUBLIC torsio_detect torsio_cliutil)
torsio_strict(torsio_sim_cli)
