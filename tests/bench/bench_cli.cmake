# torsio bench from the command line: usage errors exit 2, a bad set exits 1 naming the problem
# and prints no report; an end-to-end run on two simulated traces (Level drop to 0, and none)
# prints the tables, finds the torsion and slip labels and writes the plot data.
# Run as: cmake -DEXE=torsio -DWORK=dir -P bench_cli.cmake
function(expect_rc rc want what)
  if(NOT rc EQUAL want)
    message(FATAL_ERROR "${what}: exit ${rc}, want ${want}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK}/set ${WORK}/empty)

execute_process(COMMAND ${EXE} bench RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
expect_rc(${rc} 2 "no benchmark")
execute_process(COMMAND ${EXE} bench nonsense RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
expect_rc(${rc} 2 "unknown benchmark")
execute_process(COMMAND ${EXE} bench accuracy RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
expect_rc(${rc} 2 "accuracy without a set")
execute_process(COMMAND ${EXE} bench accuracy ${WORK}/set --budget -1 RESULT_VARIABLE rc
                OUTPUT_QUIET ERROR_QUIET)
expect_rc(${rc} 2 "negative budget")
execute_process(COMMAND ${EXE} bench accuracy ${WORK}/nowhere RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect_rc(${rc} 1 "missing directory")
if(NOT err MATCHES "not a directory" OR NOT out STREQUAL "")
  message(FATAL_ERROR "missing directory: stderr '${err}', stdout '${out}'")
endif()
execute_process(COMMAND ${EXE} bench accuracy ${WORK}/empty RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect_rc(${rc} 1 "empty directory")
if(NOT err MATCHES "no traces" OR NOT out STREQUAL "")
  message(FATAL_ERROR "empty directory: stderr '${err}', stdout '${out}'")
endif()
file(WRITE ${WORK}/bad/manifest.json "{\"traces\": [")
execute_process(COMMAND ${EXE} bench accuracy ${WORK}/bad RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect_rc(${rc} 1 "malformed manifest")
if(NOT err MATCHES "malformed JSON")
  message(FATAL_ERROR "malformed manifest: '${err}'")
endif()

# two short traces
execute_process(COMMAND ${EXE} sim --level 0 --seed 3 --duration 13 -o ${WORK}/set/drop.flac
                RESULT_VARIABLE rc OUTPUT_QUIET)
expect_rc(${rc} 0 "sim drop")
execute_process(COMMAND ${EXE} sim --level 1 --seed 4 --duration 13 -o ${WORK}/set/quiet.flac
                RESULT_VARIABLE rc OUTPUT_QUIET)
expect_rc(${rc} 0 "sim quiet")
execute_process(COMMAND ${EXE} bench accuracy ${WORK}/set --detector torsio,bandpass,unknown
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect_rc(${rc} 1 "unknown detector")
if(NOT err MATCHES "unknown detector 'unknown'")
  message(FATAL_ERROR "unknown detector: '${err}'")
endif()
execute_process(COMMAND ${EXE} bench accuracy ${WORK}/set --plots ${WORK}/plots --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect_rc(${rc} 0 "accuracy run (${err})")
foreach(want "## Torsional oscillation" "## Slip" "NO SPLIT" "\\| torsio \\|" "\\| bandpass \\|"
             "\\| protection \\|" "oracle: CUSUM bound" "## Targets")
  if(NOT out MATCHES "${want}")
    message(FATAL_ERROR "accuracy report lacks '${want}':\n${out}")
  endif()
endforeach()
foreach(f latency_cdf.dat roc.dat latency_snr.dat example.dat latency_cdf.gp roc.gp)
  if(NOT EXISTS ${WORK}/plots/${f})
    message(FATAL_ERROR "plot file ${f} missing")
  endif()
endforeach()
execute_process(COMMAND ${EXE} bench accuracy ${WORK}/set --json --quiet --detector torsio
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
expect_rc(${rc} 0 "accuracy --json")
string(JSON fmt GET "${out}" format)
string(JSON nlab GET "${out}" detectors torsio torsion labels)
string(JSON nslip GET "${out}" detectors torsio slip labels)
if(NOT fmt STREQUAL "torsio-bench-accuracy" OR nlab LESS 1 OR nslip LESS 1)
  message(FATAL_ERROR "json: format ${fmt}, torsion labels ${nlab}, slip labels ${nslip}")
endif()
