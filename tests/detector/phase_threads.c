/* Phase transforms and detectors created, cloned, run and destroyed in four threads at once: FFTW's
 * planner is not thread-safe, so both take the library's one planner lock (detect/fftw_lock.h).
 * Every thread must get the output a single thread gets (bit for bit), 25 rounds each. */
#include "check.h"
#include "phase_synth.h"
#include "torsio/detect.h"
#include "torsio/phase.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define FS      5000.0
#define NFRAMES 2000
#define ROUNDS  25
#define THREADS 4

static float abc[NFRAMES * 3];
static float ref[NFRAMES * 2];

/* One round: create both, run the transform, clone it mid-way, destroy everything. */
static int round_trip(float *out)
{
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    pc.sample_rate = FS;
    torsio_detect_config dc;
    torsio_detect_config_default(&dc);
    dc.sample_rate = FS;
    torsio_phase *p = torsio_phase_create(&pc, NULL);
    torsio_detector *d = torsio_detect_create(&dc, NULL);
    if (!p || !d) {
        torsio_phase_destroy(p);
        torsio_detect_destroy(d);
        return -1;
    }
    torsio_phase_process(p, abc, NFRAMES / 2, out, NULL);
    torsio_phase *c = torsio_phase_clone(p);
    torsio_detector *dd = torsio_detect_clone(d);
    torsio_phase_destroy(p);
    int rc = c && dd ? 0 : -1;
    if (c)
        torsio_phase_process(c, abc + 3 * (NFRAMES / 2), NFRAMES / 2, out + NFRAMES, NULL);
    torsio_phase_destroy(c);
    torsio_detect_destroy(dd);
    torsio_detect_destroy(d);
    return rc;
}

static void *worker(void *arg)
{
    int *bad = arg;
    float *out = malloc(sizeof ref);
    for (int r = 0; r < ROUNDS && out; r++)
        if (round_trip(out) != 0 || memcmp(out, ref, sizeof ref) != 0)
            (*bad)++;
    free(out);
    return NULL;
}

int main(void)
{
    psynth ps = {3};
    for (long k = 0; k < NFRAMES; k++)
        ps_frame(&ps, 2.0 * M_PI * 25.0 * (double)k / FS, 1, 320.0, 860.0, 0.5, 3, abc + 3 * k);
    CHECK(round_trip(ref) == 0, "single thread");
    pthread_t th[THREADS];
    int bad[THREADS] = {0};
    for (int i = 0; i < THREADS; i++)
        CHECK(pthread_create(&th[i], NULL, worker, &bad[i]) == 0, "thread %d", i);
    for (int i = 0; i < THREADS; i++) {
        pthread_join(th[i], NULL);
        CHECK(bad[i] == 0, "thread %d: %d of %d rounds differ or failed", i, bad[i], ROUNDS);
    }
    printf("%d threads x %d rounds of create/clone/process/destroy: %s\n", THREADS, ROUNDS,
           check_failed ? "differences" : "identical to one thread");
    return check_report();
}
