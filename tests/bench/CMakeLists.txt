# Benchmark harness logic (issue 10): the matching rule, the latency limits against closed forms,
# the baselines on a synthetic tone. Fast; the benchmarks themselves are never ctests.
torsio_test(bench_match SOURCES match_test.c LIBS torsio_benchlib m TIMEOUT 60)
torsio_test(bench_oracle SOURCES oracle_test.c LIBS torsio_benchlib m TIMEOUT 60)
torsio_test(bench_baselines SOURCES baselines_test.c LIBS torsio_benchlib m TIMEOUT 60)
# the benchmark's undoing of a dataset's wheel wear, w = 1 included (round 16)
torsio_test(bench_unwear SOURCES unwear_test.c LIBS torsio_benchlib m TIMEOUT 60)
target_include_directories(bench_unwear PRIVATE ${PROJECT_SOURCE_DIR}/bench)
foreach(t bench_oracle bench_baselines)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests/detector)
endforeach()
add_test(NAME bench_cli COMMAND ${CMAKE_COMMAND} -DEXE=${TORSIO_EXE}
                                -DWORK=${CMAKE_CURRENT_BINARY_DIR}/bench-cli-work
                                -P ${CMAKE_CURRENT_SOURCE_DIR}/bench_cli.cmake)
set_tests_properties(bench_cli PROPERTIES TIMEOUT 120)
# torsio bench synth's lone-tone rows: one flag, marked unexplained, in every trial (about 2 s)
add_test(NAME bench_synth_lone COMMAND ${CMAKE_COMMAND} -DEXE=${TORSIO_EXE}
                                       -P ${CMAKE_CURRENT_SOURCE_DIR}/bench_synth.cmake)
set_tests_properties(bench_synth_lone PROPERTIES TIMEOUT 120)
# bench/stress/stress.py (issue 7's required behaviours through `torsio detect`): its checks on
# made-up events (each bound met and missed), and a few of its cases that hold on every
# configuration, on this build's program (the full run is by hand: bench/stress/README.md).
add_test(NAME bench_stress_selftest COMMAND /usr/bin/python3
                                            ${PROJECT_SOURCE_DIR}/bench/stress/stress.py --selftest)
add_test(NAME bench_stress_smoke
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/stress/stress.py --torsio ${TORSIO_EXE}
                 --seeds 1 --out ${CMAKE_CURRENT_BINARY_DIR}/stress-work
                 --only "fs5000/quiet,fs5000/start0_3x,fs48000/start0_3x,fs5000/noisestep_x8,fs5000/outlier_quiet,fs5000/outlier_in_osc_2048,fs5000/cmd_ramps_steps,fmt_csv_dc600/nangap_between,fmt_wav16_dc600/sustain10s_10x,drive_soft40/band,x_fs12800/start0_3x,x_fs3333.33/onset2.5,x_drive_mid47/start0_3x,x_drive_light70/band,x_fs5000/pwm,x_fmt_flac24_dc600/sustain10s_10x,x_long_fs5000/long300s_osc250")
set_tests_properties(bench_stress_selftest bench_stress_smoke PROPERTIES TIMEOUT 120)
