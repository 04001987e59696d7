# datasets/: labelled dataset generation from a spec (docs/datasets.md): spec expansion, threaded
# and sharded generation with a manifest of SHA-256 checksums (Nettle), resume, verify and merge.
# torsio_datasets is the library (header include/torsio/datasets.h); the `torsio dataset`
# subcommands live in cli/cmd_dataset.c. specs/ holds the shipped specs, slurm/ the job array.
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET nettle)
find_package(Threads REQUIRED)
add_library(torsio_datasets STATIC spec.c sha256.c generate.c check.c)
add_library(torsio::datasets ALIAS torsio_datasets)
target_include_directories(torsio_datasets
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(torsio_datasets PUBLIC torsio_sim torsio_trace torsio_detect
                                      PRIVATE PkgConfig::NETTLE PkgConfig::CJSON PkgConfig::SNDFILE
                                              Threads::Threads m)
torsio_strict(torsio_datasets)
