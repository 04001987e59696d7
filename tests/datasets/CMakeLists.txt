# datasets: spec parsing and expansion (C), and the generator end to end through the torsio
# program (shell): shards through GNU parallel merged equal one run, a SIGKILLed run resumes, an
# impossible scenario is recorded and the rest completes, a recording can start inside an event.
# Small specs of 1-2 s scenarios.
torsio_test(datasets_spec SOURCES spec_test.c LIBS torsio_datasets)
foreach(t shards resume failure window cli)
  add_test(NAME datasets_${t}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE:torsio>
                   ${PROJECT_SOURCE_DIR}/datasets/specs ${CMAKE_CURRENT_BINARY_DIR}/${t}-work)
  set_tests_properties(datasets_${t} PROPERTIES TIMEOUT 300)
endforeach()
