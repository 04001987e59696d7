# The Python package's tests (pytest, Debian's python3-pytest), one ctest per file. They load
# libtorsio_detect.so into the system interpreter, which an ASan/UBSan build cannot do, so they
# are left out of sanitizer builds (the plain build in ./run test runs them).
if(TORSIO_SANITIZE)
  return()
endif()
set(TORSIO_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with numpy, soundfile and pytest")
foreach(t trace detector modes_layout simulate install readme)
  add_test(NAME python_${t}
           COMMAND ${TORSIO_PYTHON} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.py)
  set_tests_properties(python_${t} PROPERTIES
    ENVIRONMENT "TORSIO_BUILD_DIR=${PROJECT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 300)
endforeach()
