# Fuzz targets (issue 12). With TORSIO_FUZZ (clang only) each is a libFuzzer binary built with
# -fsanitize=fuzzer,address,undefined, run by `./run fuzz [SECONDS]`; in every other build each is
# linked with replay.c instead and registered with ctest over its committed corpus
# (corpus/<target>/: seeds and the reproducers of bugs fuzzing found), so `./run test` and
# `./run sanitize` check them all on every run.
set(TORSIO_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
add_custom_target(torsio_fuzz_targets)

function(torsio_fuzz name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  if(TORSIO_FUZZ)
    add_executable(${name} ${F_SOURCES})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${name} ${F_SOURCES} replay.c)
    add_test(NAME ${name}_corpus COMMAND ${name} ${TORSIO_FUZZ_CORPUS}/${name})
    set_tests_properties(${name}_corpus PROPERTIES TIMEOUT 600)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${F_LIBS} m)
  torsio_strict(${name})
  add_dependencies(torsio_fuzz_targets ${name})
endfunction()

torsio_fuzz(fuzz_drive SOURCES fuzz_drive.c LIBS torsio_detect)
torsio_fuzz(fuzz_scenario SOURCES fuzz_scenario.c LIBS torsio_sim)
torsio_fuzz(fuzz_csv SOURCES fuzz_csv.c LIBS torsio_trace)
torsio_fuzz(fuzz_raw SOURCES fuzz_raw.c LIBS torsio_trace)
torsio_fuzz(fuzz_audio SOURCES fuzz_audio.c LIBS torsio_trace)
torsio_fuzz(fuzz_sidecar SOURCES fuzz_sidecar.c LIBS torsio_trace PkgConfig::SNDFILE)
torsio_fuzz(fuzz_detector SOURCES fuzz_detector.c LIBS torsio_detect)
torsio_fuzz(fuzz_drive_detector SOURCES fuzz_drive_detector.c LIBS torsio_detect)
