torsio_test(test_modes SOURCES test_modes.c LIBS torsio_detect)
torsio_test(test_drive SOURCES test_drive.c LIBS torsio_detect PkgConfig::CJSON m)
add_test(NAME test_cli_modes
         COMMAND ${CMAKE_COMMAND} -DTORSIO=$<TARGET_FILE:torsio>
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli-modes
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_modes.cmake)
# field weakening against the simulator (links torsio_sim; detect/ itself does not)
torsio_test(test_fw_gain SOURCES test_fw_gain.c LIBS torsio_sim torsio_detect m TIMEOUT 300)
