/* Detector throughput (issue 4, DESIGN.md quality bars): samples per second on one core in steady
 * state, median of 7 runs of 60 s of synthetic i1q (noise, lines, an oscillation) fed in 4096
 * sample chunks; state bytes per channel. Also the three-input variant (i1q, i1d, i1q*), and the
 * --phases path (phase transform alone, and phase transform + detector); last, i1q alone with a
 * commanded torque cycle throughout (the transient cleaning's cost).
 * Usage: detect_speed [seconds-per-run [case]], case 0 .. 3 one of the four alone (for a profiler),
 * 4 i1q alone at 20 kHz, 5 at 2.5 kHz, 6 at 48 kHz (4-6 only when asked for). */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

#include "../tests/detector/synth.h"
#include "torsio/phase.h"

/* CPU time of this thread: samples per CPU second is the per-core rate even while other
 * processes share the machine (wall time is printed beside it) */
static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double wall(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* ramps 1: a commanded torque cycle on top, from 1 s to the end (-60 A over 0.12 s, hold 0.06 s,
 * +60 A, hold, as tests/detector/transient.c): a corner every 60-120 ms, so that most blocks
 * outside the oscillation are guard-hot and the transient cleaning (det_front.c) runs in them */
static void bench(unsigned inputs, int nin, double secs, int ramps, double fs)
{
    size_t n = (size_t)(secs * fs);
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n * (size_t)nin);
    rng r = {1};
    synth_speed_input(x, q, n, fs, nin, secs - 10, secs / 2, ramps ? secs : 0.0, &r);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.inputs = inputs;
    c.sample_rate = fs;
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d) {
        fprintf(stderr, "create: %s\n", torsio_detect_strerror(err));
        exit(1);
    }
    double rates[7], wrates[7];
    torsio_event ev[64];
    size_t events = 0;
    for (int k = 0; k < 7; k++) {
        torsio_detect_reset(d);
        double t0 = now(), w0 = wall();
        for (size_t i = 0; i < n; i += 4096) {
            size_t m = n - i < 4096 ? n - i : 4096, got;
            torsio_detect_process(d, q + i * (size_t)nin, m, ev, 64, &got);
            events += got;
        }
        rates[k] = (double)n / (now() - t0);
        wrates[k] = (double)n / (wall() - w0);
    }
    qsort(rates, 7, sizeof rates[0], cmp);
    qsort(wrates, 7, sizeof wrates[0], cmp);
    printf("inputs 0x%x (%d per frame)%s: median %.3g samples per CPU second (min %.3g, max %.3g; "
           "wall-clock median %.3g), %.0fx real time at %g kHz; state %zu bytes; %zu events in "
           "7 runs\n",
           inputs, nin, ramps ? ", a commanded torque cycle throughout" : "", rates[3], rates[0],
           rates[6], wrates[3], rates[3] / fs, fs / 1000.0, torsio_detect_state_bytes(d), events);
    torsio_detect_destroy(d);
    free(x);
    free(q);
}

/* The --phases path: three phase currents of the same i1q (i1d 320 A, f1 30 Hz) through the phase
 * transform alone, and through the transform and the detector (i1q and, every 10 ms, f1 to the
 * detector, as torsio detect --phases does). */
static void bench_phases(double secs)
{
    double fs = 5000;
    size_t n = (size_t)(secs * fs);
    double *x = malloc(sizeof(double) * n);
    float *abc = malloc(sizeof(float) * 3 * n), *dq = malloc(sizeof(float) * 2 * n);
    float *f1 = malloc(sizeof(float) * n), *q = malloc(sizeof(float) * n);
    if (!x || !abc || !dq || !f1 || !q) {
        fprintf(stderr, "out of memory\n");
        exit(1);
    }
    rng r = {1};
    synth_base(x, n, 860, 0.5, &r);
    synth_osc(x, n, fs, 53, 0.5, 0, secs / 2, 2, 0.05, 0);
    for (size_t i = 0; i < n; i++) {
        double th = 2.0 * M_PI * 30.0 * (double)i / fs, id = 320.0, iq = x[i];
        double al = id * cos(th) - iq * sin(th), be = id * sin(th) + iq * cos(th);
        abc[3 * i] = adc12(al);
        abc[3 * i + 1] = adc12(-0.5 * al + 0.5 * sqrt(3.0) * be);
        abc[3 * i + 2] = adc12(-0.5 * al - 0.5 * sqrt(3.0) * be);
    }
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    int err;
    torsio_phase *ph = torsio_phase_create(&pc, &err);
    torsio_detector *d = torsio_detect_create(&c, NULL);
    if (!ph || !d) {
        fprintf(stderr, "create failed\n");
        exit(1);
    }
    double rp[7], rd[7];
    torsio_event ev[64];
    size_t events = 0;
    for (int k = 0; k < 7; k++) {
        torsio_phase_reset(ph);
        double t0 = now();
        for (size_t i = 0; i < n; i += 4096) {
            size_t m = n - i < 4096 ? n - i : 4096;
            torsio_phase_process(ph, abc + 3 * i, m, dq + 2 * i, f1 + i);
        }
        rp[k] = (double)n / (now() - t0);
        torsio_phase_reset(ph);
        torsio_detect_reset(d);
        t0 = now();
        for (size_t i = 0; i < n; i += 50) { /* 10 ms pieces */
            size_t m = n - i < 50 ? n - i : 50, got;
            torsio_phase_process(ph, abc + 3 * i, m, dq + 2 * i, f1 + i);
            for (size_t j = 0; j < m; j++)
                q[i + j] = dq[2 * (i + j) + 1];
            torsio_detect_set_stator_hz(d, f1[i]);
            torsio_detect_process(d, q + i, m, ev, 64, &got);
            events += got;
        }
        rd[k] = (double)n / (now() - t0);
    }
    qsort(rp, 7, sizeof rp[0], cmp);
    qsort(rd, 7, sizeof rd[0], cmp);
    printf("phases (3 phase currents, f1 30 Hz): transform alone median %.3g samples per CPU "
           "second (min %.3g, max %.3g); transform + detector median %.3g (min %.3g, max %.3g); "
           "%zu events in 7 runs\n",
           rp[3], rp[0], rp[6], rd[3], rd[0], rd[6], events);
    torsio_phase_destroy(ph);
    torsio_detect_destroy(d);
    free(x);
    free(abc);
    free(dq);
    free(f1);
    free(q);
}

int main(int argc, char **argv)
{
    /* OpenBLAS (behind LAPACKE, used once in create) leaves worker threads spinning that steal
     * the second core of a small machine; the detector needs one thread. OpenBLAS reads this at
     * load time, hence the re-exec. */
    if (!getenv("OPENBLAS_NUM_THREADS")) {
        setenv("OPENBLAS_NUM_THREADS", "1", 1);
        execv("/proc/self/exe", argv);
    }
    double secs = argc > 1 ? atof(argv[1]) : 60.0;
    /* one case alone (0 .. 3 in the order below; for a profiler), else all */
    const int only = argc > 2 ? atoi(argv[2]) : -1;
    if (only < 0 || only == 0)
        bench(TORSIO_IN_IQ, 1, secs, 0, 5000.0);
    if (only < 0 || only == 1)
        bench(TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF, 3, secs, 0, 5000.0);
    if (only < 0 || only == 2)
        bench_phases(secs);
    /* last, so that the lines before keep their places (/work/notes/tools/pairs.py reads them by
     * position) */
    if (only < 0 || only == 3)
        bench(TORSIO_IN_IQ, 1, secs, 1, 5000.0);
    /* asked for only: i1q alone at 20 kHz (most of the ctl19 recordings run at 12-40 kHz, where
     * the per-input-sample work, the decimator and the f1 probes, is most of the cost) */
    if (only == 4)
        bench(TORSIO_IN_IQ, 1, secs, 0, 20000.0);
    /* and at the lowest and highest rates the ctl20 recordings run at (2.5 and 48 kHz) */
    if (only == 5)
        bench(TORSIO_IN_IQ, 1, secs, 0, 2500.0);
    if (only == 6)
        bench(TORSIO_IN_IQ, 1, secs, 0, 48000.0);
    return 0;
}
