/* One lock around FFTW's planner for the whole library (FFTW's planner and plan destruction are
 * not thread-safe; fftw_execute on distinct plans is). Every create/clone/destroy that plans or
 * frees a plan in detect/ takes it, so detectors and phase transforms may be created in several
 * threads at once. Internal: not installed. */
#ifndef TORSIO_FFTW_LOCK_H
#define TORSIO_FFTW_LOCK_H

#if defined(__GNUC__) && !defined(_WIN32)
#define TORSIO_FFTW_HIDDEN __attribute__((visibility("hidden")))
#else
#define TORSIO_FFTW_HIDDEN
#endif

TORSIO_FFTW_HIDDEN void torsio_fftw_lock(void);
TORSIO_FFTW_HIDDEN void torsio_fftw_unlock(void);

#endif
