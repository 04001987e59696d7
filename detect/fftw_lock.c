/* The library's FFTW planner lock (fftw_lock.h). */
#include "fftw_lock.h"

#include <pthread.h>

static pthread_mutex_t planner = PTHREAD_MUTEX_INITIALIZER;

void torsio_fftw_lock(void) { pthread_mutex_lock(&planner); }

void torsio_fftw_unlock(void) { pthread_mutex_unlock(&planner); }
