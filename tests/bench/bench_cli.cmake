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
# the label list agrees with the summary: labels of at least the minimum duration flagged
# ("raised" in their window or "before" it) are the summary's hits; "raised" ones carry a latency
string(JSON nhit GET "${out}" detectors torsio torsion hits)
string(JSON nl LENGTH "${out}" labels)
set(lhit 0)
math(EXPR last "${nl} - 1")
foreach(k RANGE ${last})
  string(JSON kind GET "${out}" labels ${k} kind)
  string(JSON short GET "${out}" labels ${k} short)
  string(JSON fl GET "${out}" labels ${k} flagged torsio)
  if(kind STREQUAL "torsion" AND NOT short AND NOT fl STREQUAL "missed")
    math(EXPR lhit "${lhit} + 1")
  endif()
  if(fl STREQUAL "raised")
    string(JSON lat GET "${out}" labels ${k} latency_ms torsio)
    if(lat STREQUAL "null")
      message(FATAL_ERROR "label ${k}: raised without a latency")
    endif()
  endif()
endforeach()
if(NOT lhit EQUAL nhit)
  message(FATAL_ERROR "label list: ${lhit} torsion labels flagged, summary hits ${nhit}")
endif()
# the "sequential bound" breakdown agrees with the labels' own bound and length: a torsion label
# is in "bound within the label" when its oracle_ms is at most its length
set(lreach 0)
set(lundec 0)
set(lall 0)
foreach(k RANGE ${last})
  string(JSON kind GET "${out}" labels ${k} kind)
  string(JSON short GET "${out}" labels ${k} short)
  if(kind STREQUAL "torsion" AND NOT short)
    math(EXPR lall "${lall} + 1")
    string(JSON orc GET "${out}" labels ${k} oracle_ms)
    string(JSON t0 GET "${out}" labels ${k} onset_s)
    string(JSON t1 GET "${out}" labels ${k} end_s)
    foreach(tv t0 t1)
      if(NOT ${tv} MATCHES "\\.")
        set(${tv} "${${tv}}.000")
      endif()
    endforeach()
    if(NOT orc STREQUAL "null")
      # milliseconds in integers: CMake's math has no floating point
      string(REGEX REPLACE "\\..*" "" orc_i "${orc}")
      string(REGEX MATCH "^[0-9]+" t0i "${t0}")
      string(REGEX MATCH "^[0-9]+" t1i "${t1}")
      string(REGEX MATCH "\\.([0-9][0-9][0-9])" t0f "${t0}000")
      string(REGEX MATCH "\\.([0-9][0-9][0-9])" t1f "${t1}000")
      string(SUBSTRING "${t0f}" 1 3 t0f)
      string(SUBSTRING "${t1f}" 1 3 t1f)
      math(EXPR len_ms "(${t1i} * 1000 + 1${t1f} - 1000) - (${t0i} * 1000 + 1${t0f} - 1000)")
      # within a millisecond of the length the integer parts cannot decide: either bin
      math(EXPR d "${orc_i} - ${len_ms}")
      if(d LESS -1)
        math(EXPR lreach "${lreach} + 1")
      elseif(d LESS 2)
        math(EXPR lundec "${lundec} + 1")
      endif()
    endif()
  endif()
endforeach()
string(JSON breach ERROR_VARIABLE nob GET "${out}" detectors torsio torsion breakdown
       "sequential bound" "bound within the label" labels)
if(nob)
  set(breach 0)
endif()
string(JSON bnot ERROR_VARIABLE nob2 GET "${out}" detectors torsio torsion breakdown
       "sequential bound" "bound after the label or never" labels)
if(nob2)
  set(bnot 0)
endif()
math(EXPR bsum "${breach} + ${bnot}")
math(EXPR rmax "${lreach} + ${lundec}")
if(NOT bsum EQUAL lall OR lall EQUAL 0 OR breach LESS lreach OR breach GREATER rmax)
  message(FATAL_ERROR "sequential-bound breakdown: ${breach} within + ${bnot} after, labels "
                      "${lall} of which ${lreach} have the bound within their length "
                      "(${lundec} within a millisecond of it)")
endif()
string(JSON ctl GET "${out}" detector_controller)
if(NOT ctl STREQUAL "drive file")
  message(FATAL_ERROR "default detector_controller '${ctl}', want 'drive file'")
endif()
# --simulated-controller: a scenario whose current loop is not the drive file's
file(WRITE ${WORK}/bw.json "{\"duration\": 13, \"seed\": 5, \"motor\": {\"f_bw_i\": 500}}")
file(MAKE_DIRECTORY ${WORK}/bwset)
execute_process(COMMAND ${EXE} sim ${WORK}/bw.json --level 0 -o ${WORK}/bwset/bw.flac
                RESULT_VARIABLE rc OUTPUT_QUIET)
expect_rc(${rc} 0 "sim bw")
execute_process(COMMAND ${EXE} bench accuracy ${WORK}/bwset --json --quiet --detector torsio
                RESULT_VARIABLE rc OUTPUT_VARIABLE out_nom)
execute_process(COMMAND ${EXE} bench accuracy ${WORK}/bwset --json --quiet --detector torsio
                --simulated-controller RESULT_VARIABLE rc2 OUTPUT_VARIABLE out_sim)
expect_rc(${rc} 0 "accuracy bwset")
expect_rc(${rc2} 0 "accuracy bwset --simulated-controller")
string(JSON ctl GET "${out_sim}" detector_controller)
if(NOT ctl STREQUAL "as simulated")
  message(FATAL_ERROR "--simulated-controller: detector_controller '${ctl}'")
endif()

# a drop trace written with the "bench" channel set (no w_l, w_r: the wheels' slip velocities):
# what the truth held around a slip false alarm is not known there, so the report's count near a
# slipping wheel is null, not 0, and every false alarm is counted as unknown (round 8; main
# before printed "0 of N"). The slow protection's cycles on this drop raise 2 slips outside the
# labels with main 1226c23's detector.
file(MAKE_DIRECTORY ${WORK}/nowheel)
file(WRITE ${WORK}/nowheel/spec.json [=[
{ "format": "torsio-dataset-spec", "name": "nowheel", "channels": "bench",
  "base": { "duration": 9, "start_torque": 3000, "sensors": { "fs": 5000 } },
  "drives": { "new": { "builtin": "default" } },
  "splits": [ { "name": "tune", "seed": 8821, "drives": ["new"], "count": 1 } ],
  "vary": { "drop_level": { "grid": [0.25] }, "protection": { "grid": ["slow"] },
            "drop_time": { "grid": [3.4] }, "drop_length": { "grid": [2] },
            "v0": { "grid": [28] }, "demand": { "grid": [0.89] },
            "sensors.noise_A": { "grid": [1.17] } } }
]=])
execute_process(COMMAND ${EXE} dataset generate ${WORK}/nowheel/spec.json -o ${WORK}/nowheel/set
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
expect_rc(${rc} 0 "dataset without wheel speeds (${err})")
execute_process(COMMAND ${EXE} bench accuracy ${WORK}/nowheel/set/tune --json --quiet
                        --detector torsio RESULT_VARIABLE rc OUTPUT_VARIABLE out)
expect_rc(${rc} 0 "accuracy --json without wheel speeds")
string(JSON nfa GET "${out}" detectors torsio slip false_alarms)
string(JSON nunk GET "${out}" detectors torsio slip false_alarms_near_unknown)
string(JSON tnear TYPE "${out}" detectors torsio slip false_alarms_near)
if(NOT nunk EQUAL nfa OR (nfa GREATER 0 AND NOT tnear STREQUAL "NULL"))
  message(FATAL_ERROR "no wheel speeds: slip false alarms ${nfa}, unknown ${nunk}, near ${tnear}")
endif()
if(nfa EQUAL 0)
  message(WARNING "no wheel speeds: no slip false alarm on this trace any more (the check is void)")
endif()
message(STATUS "no wheel speeds: slip false alarms ${nfa}, all of them unknown")
