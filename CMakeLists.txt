# torsio: simulator and streaming detector of wheel slip and wheelset torsional oscillation.
cmake_minimum_required(VERSION 3.20)
project(torsio VERSION 0.1.0 DESCRIPTION "Wheelset torsional oscillation and slip detection"
        LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(TORSIO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TORSIO_WERROR "Treat warnings as errors" OFF)
option(TORSIO_BENCH "Build the benchmarks in bench/ (never registered with ctest)" OFF)
option(TORSIO_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; ./run fuzz)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TorsioWarnings)
include(GNUInstallDirs)

find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(LAPACKE REQUIRED IMPORTED_TARGET lapacke)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
find_package(SUNDIALS 6 REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense
             sunmatrixband sunlinsolband)

if(TORSIO_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TORSIO_FUZZ needs clang (cmake -DCMAKE_C_COMPILER=clang)")
  endif()
  # Everything instrumented for coverage and checked; libFuzzer's main only in the fuzz targets.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TORSIO_SANITIZE)
  # float-cast-overflow: gcc leaves it out of "undefined" (clang has it there), and a double
  # beyond the range of an integer it is cast to is exactly what bad input produces.
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined,float-cast-overflow)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()

# M_PI, strtok_r and friends under -std=c11.
add_compile_definitions(_DEFAULT_SOURCE)
add_compile_definitions(TORSIO_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

add_subdirectory(detect)
add_subdirectory(trace)
add_subdirectory(sim)
add_subdirectory(datasets)
add_subdirectory(cli)
add_subdirectory(python)
add_subdirectory(bench)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
# Fuzz targets: libFuzzer binaries in a TORSIO_FUZZ build, corpus replays under ctest otherwise.
if(TORSIO_FUZZ OR BUILD_TESTING)
  add_subdirectory(tests/fuzz)
endif()
