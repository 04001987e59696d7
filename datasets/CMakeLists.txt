# datasets/: scenario sweeps, parallel and sharded generation, manifests. (Not built yet.)
add_library(torsio_datasets_cli STATIC cmd_stub.c)
target_link_libraries(torsio_datasets_cli PUBLIC torsio_cliutil)
torsio_strict(torsio_datasets_cli)
