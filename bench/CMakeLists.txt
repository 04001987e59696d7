# bench/: benchmarks, built only with -DTORSIO_BENCH=ON and never registered with ctest. Each
# component's benchmarks are listed in their own .cmake file here; `./run bench` runs them.
if(TORSIO_BENCH)
  include(${CMAKE_CURRENT_SOURCE_DIR}/sim.cmake OPTIONAL)
  include(${CMAKE_CURRENT_SOURCE_DIR}/detect.cmake OPTIONAL)
endif()
