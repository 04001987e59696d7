# Benchmark harness logic (issue 10): the matching rule, the latency limits against closed forms,
# the baselines on a synthetic tone. Fast; the benchmarks themselves are never ctests.
torsio_test(bench_match SOURCES match_test.c LIBS torsio_benchlib m TIMEOUT 60)
torsio_test(bench_oracle SOURCES oracle_test.c LIBS torsio_benchlib m TIMEOUT 60)
torsio_test(bench_baselines SOURCES baselines_test.c LIBS torsio_benchlib m TIMEOUT 60)
foreach(t bench_oracle bench_baselines)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests/detector)
endforeach()
add_test(NAME bench_cli COMMAND ${CMAKE_COMMAND} -DEXE=${TORSIO_EXE}
                                -DWORK=${CMAKE_CURRENT_BINARY_DIR}/bench-cli-work
                                -P ${CMAKE_CURRENT_SOURCE_DIR}/bench_cli.cmake)
set_tests_properties(bench_cli PROPERTIES TIMEOUT 120)
