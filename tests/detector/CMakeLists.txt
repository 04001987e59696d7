# Detector tests (issue 4): one executable per property, each ending in "N passed, N failed".
set(DET_LIBS torsio_detect m)

add_executable(detector_explore explore.c)
target_link_libraries(detector_explore PRIVATE ${DET_LIBS})
