# Detector tests (issue 4): one executable per property, each ending in "N passed, N failed".
set(DET_LIBS torsio_detect m)

torsio_test(detector_contract SOURCES contract.c LIBS ${DET_LIBS} TIMEOUT 60)
torsio_test(detector_chunking SOURCES chunking.c LIBS ${DET_LIBS} TIMEOUT 120)
torsio_test(detector_noalloc SOURCES noalloc.c LIBS ${DET_LIBS} TIMEOUT 60)
# The vector kernels' variants (SSE2, AVX) bit for bit against scalar references.
torsio_test(detector_simd SOURCES simd.c LIBS ${DET_LIBS} TIMEOUT 60)
target_include_directories(detector_simd PRIVATE ${PROJECT_SOURCE_DIR}/detect)
# The required behaviours of issue 7 (onset anywhere, sustained, band edges, lines, noise steps,
# outliers, gaps, implausible samples, threads).
find_package(Threads REQUIRED)
torsio_test(detector_behaviour SOURCES behaviour.c LIBS ${DET_LIBS} Threads::Threads TIMEOUT 300)
# Re-slips during the protection's cycle on synthesised i1q (detect/det_slip.c).
torsio_test(detector_slip SOURCES slip.c LIBS ${DET_LIBS} TIMEOUT 300)
# The torsion limit in A through the current loop at the stator frequency (detect/det_plan.c).
torsio_test(detector_limit SOURCES limit.c LIBS ${DET_LIBS} TIMEOUT 120)
# The torsion raise within the slip context at the test's crossing (detect/det_decide.c).
torsio_test(detector_slip_raise SOURCES slip_raise.c LIBS ${DET_LIBS} TIMEOUT 120)
# The probes' noise without the probes a line stands in (detect/det_front.c).
torsio_test(detector_probe_lines SOURCES probe_lines.c LIBS ${DET_LIBS} TIMEOUT 120)
# The torsion stages' slip context opened by a fall the runaway cue holds (detect/det_decide.c).
torsio_test(detector_fall_ctx SOURCES fall_ctx.c LIBS ${DET_LIBS} TIMEOUT 120)
# The band at an avoided crossing covers the mixed wheelset mode's partner (detect/det_plan.c).
torsio_test(detector_band_partner SOURCES band_partner.c LIBS ${DET_LIBS} TIMEOUT 60)
# The torsion test's noise in a sloped block of the slip context: the local floor (det_decide.c).
torsio_test(detector_slip_floor SOURCES slip_floor.c LIBS ${DET_LIBS} TIMEOUT 120)
# The torsion event's reported amplitude and frequency (detect/det_events.c, det_decide.c).
torsio_test(detector_amplitude SOURCES amplitude.c LIBS ${DET_LIBS} TIMEOUT 120)
# Torsion under piecewise-linear transients outside the slip context (detect/det_front.c).
torsio_test(detector_transient SOURCES transient.c LIBS ${DET_LIBS} TIMEOUT 120)
# The transient cleaning's pre-test leaves every block as round 14's cleaning did (det_front.c).
torsio_test(detector_hinge SOURCES hinge.c LIBS ${DET_LIBS} TIMEOUT 60)
target_include_directories(detector_hinge PRIVATE ${PROJECT_SOURCE_DIR}/detect)
target_link_options(detector_noalloc PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc
                    -Wl,--wrap=realloc -Wl,--wrap=free -Wl,--wrap=aligned_alloc)

# Not a test: prints the tracker over synthetic scenarios, for tuning.
add_executable(detector_explore explore.c)
target_link_libraries(detector_explore PRIVATE ${DET_LIBS})
torsio_test(detector_acceptance SOURCES acceptance.c LIBS ${DET_LIBS} TIMEOUT 300)
torsio_test(detector_stream SOURCES stream.c LIBS ${DET_LIBS} TIMEOUT 600)
# The 24 h stream of issue 4 (4.3e8 samples, ~40 s); too slow under the sanitizers, where the 1 h
# run above stands for it.
if(NOT TORSIO_SANITIZE)
  add_test(NAME detector_stream24 COMMAND detector_stream 24)
  set_tests_properties(detector_stream24 PROPERTIES TIMEOUT 900)
endif()

# On simulator traces (sim/ library): only when it is part of the build.
if(TARGET torsio_sim)
  torsio_test(detector_sim SOURCES sim.c LIBS torsio_sim ${DET_LIBS} TIMEOUT 600)
  torsio_test(detector_wear SOURCES wear.c LIBS torsio_sim ${DET_LIBS} TIMEOUT 300)
  add_executable(detector_simexplore simexplore.c)
  target_link_libraries(detector_simexplore PRIVATE torsio_sim ${DET_LIBS})
endif()

# Several threads creating, running, cloning and destroying detectors at once (issue 12).
find_package(Threads REQUIRED)
torsio_test(detector_threads SOURCES threads.c LIBS ${DET_LIBS} Threads::Threads TIMEOUT 300)

# The phase-current transform (torsio/phase.h) on synthesised phase currents.
torsio_test(detector_phase SOURCES phase.c LIBS ${DET_LIBS} TIMEOUT 120)
torsio_test(detector_phase_detect SOURCES phase_detect.c LIBS ${DET_LIBS} TIMEOUT 300)
torsio_test(detector_phase_threads SOURCES phase_threads.c LIBS ${DET_LIBS} Threads::Threads
            TIMEOUT 120)
torsio_test(detector_phase_noalloc SOURCES phase_noalloc.c LIBS ${DET_LIBS} TIMEOUT 60)
# The inverter-harmonic canceller (6 f1, 12 f1 lines) alone and in front of the detector.
torsio_test(detector_phase_harm SOURCES phase_harm.c LIBS ${DET_LIBS} TIMEOUT 120)
# What recorders and real starts do: standstill, late harmonics, held samples, clipping.
torsio_test(detector_phase_record SOURCES phase_record.c LIBS ${DET_LIBS} TIMEOUT 120)
# Field weakening: the drive's law for i1d (torsio_phase_config.drive).
torsio_test(detector_phase_fw SOURCES phase_fw.c LIBS ${DET_LIBS} TIMEOUT 60)
# The stator-frequency slip cue (det_fslip.c) behind the phase transform.
torsio_test(detector_phase_fslip SOURCES phase_fslip.c LIBS ${DET_LIBS} TIMEOUT 120)
# The phase transform on what real recordings look like (rates, offsets, order, id0, braking,
# the simulator's phase channels from mid-run).
if(TARGET torsio_sim)
  torsio_test(detector_phase_robust SOURCES phase_robust.c LIBS torsio_sim ${DET_LIBS} TIMEOUT 120)
endif()
# Pick-up families whose members lie outside the band (detect/det_interf.c, round 21).
torsio_test(detector_pickup_family SOURCES pickup_family.c LIBS ${DET_LIBS} TIMEOUT 120)
