# torsio bench synth's lone-tone rows (issue 7: a lone, unexplained stationary tone over the limit
# in the band is flagged as ONE event marked unexplained): every trial of each such row must meet
# that expectation in the torsio column (as_expected == trials), and there must be such rows.
# Run as: cmake -DEXE=torsio -P bench_synth.cmake
execute_process(COMMAND ${EXE} bench synth --json --detector torsio RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bench synth: exit ${rc}: ${err}")
endif()
string(JSON nrows LENGTH "${out}" rows)
set(nlone 0)
math(EXPR last "${nrows} - 1")
foreach(i RANGE ${last})
  string(JSON expect GET "${out}" rows ${i} expect)
  if(expect STREQUAL "one unexplained flag")
    math(EXPR nlone "${nlone} + 1")
    string(JSON what GET "${out}" rows ${i} case)
    string(JSON trials GET "${out}" rows ${i} torsio trials)
    string(JSON ok GET "${out}" rows ${i} torsio as_expected)
    string(JSON unmarked GET "${out}" rows ${i} torsio not_marked_unexplained)
    string(JSON fa GET "${out}" rows ${i} torsio false_flags)
    message(STATUS "${what}: ${ok}/${trials} as expected (${unmarked} not marked, ${fa} other)")
    if(NOT ok EQUAL trials OR trials LESS 1)
      message(FATAL_ERROR "${what}: ${ok}/${trials} trials gave one unexplained flag "
                          "(${unmarked} not marked unexplained, ${fa} other flags)")
    endif()
  endif()
endforeach()
if(nlone LESS 3)
  message(FATAL_ERROR "bench synth: ${nlone} lone-tone rows, want 3")
endif()
