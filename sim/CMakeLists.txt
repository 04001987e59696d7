# sim/: the nonlinear drive-chain model of docs/model.md integrated with CVODE, sensors, truth and
# labels, written as traces through trace/ (torsio_trace). torsio_sim is the in-process library (header
# include/torsio/sim.h) that datasets/, bench/, tests and the torsio program (cli/) link.
add_library(torsio_sim STATIC model.c scenario.c run.c post.c write.c)
add_library(torsio::sim ALIAS torsio_sim)
target_include_directories(torsio_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                              ${PROJECT_SOURCE_DIR}/detect) # json_strict.h
find_package(Threads REQUIRED)
target_link_libraries(torsio_sim
  PUBLIC torsio_detect torsio_trace
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared PkgConfig::FFTW3 PkgConfig::CJSON
          Threads::Threads m)
# fftw_make_planner_thread_safe() lives in libfftw3_threads, which the fftw3 .pc does not list.
find_library(TORSIO_FFTW3_THREADS fftw3_threads)
if(TORSIO_FFTW3_THREADS)
  target_link_libraries(torsio_sim PRIVATE ${TORSIO_FFTW3_THREADS})
  target_compile_definitions(torsio_sim PRIVATE TORSIO_HAVE_FFTW3_THREADS=1)
endif()
torsio_strict(torsio_sim)
