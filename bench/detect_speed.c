/* Detector throughput (issue 4, docs/design.md quality bars): samples per second on one core in steady
 * state, median of 7 runs of 60 s of synthetic i1q (noise, lines, an oscillation) fed in 4096
 * sample chunks; state bytes per channel. Also the three-input variant (i1q, i1d, i1q*), and the
 * --phases path (phase transform alone, and phase transform + detector); last, i1q alone with a
 * commanded torque cycle throughout (the transient cleaning's cost).
 * Usage: detect_speed [seconds-per-run [case]], case 0 .. 3 one of the four alone (for a profiler),
 * 4 i1q alone at 20 kHz, 5 at 2.5 kHz, 6 at 48 kHz (4-6 only when asked for).
 * Case 7 [rounds [RATE ...]]: the drift-robust table, i1q alone at 2 / 3 / 4 / 5 / 12 / 32 kHz (or
 * the rates given, up to 8), each run timed between two runs of a calibration loop of known cost
 * in core cycles (cal_chain), so that the ratio, cycles per sample, does not follow the VM's
 * speed. Case 8 RATE: one pass of i1q alone at RATE Hz and nothing else, for an instruction count
 * (bench/speed_instr.py, callgrind). Cases 9 and 10: 7 and 8 with three lines listed to the
 * detector (16.7 / 33.4 / 50.1 Hz, a pick-up family of the ctl22 twin), whose cancellers run in
 * every block beside the moving line's (round 22). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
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

/* The benchmark's input (n = secs fs frames of nin inputs: synth_speed_input) into *q, and a
 * detector for it; exits on failure */
static torsio_detector *speed_setup(unsigned inputs, int nin, double secs, int ramps, double fs,
                                    int lines, float **q, size_t *n)
{
    *n = (size_t)(secs * fs);
    double *x = malloc(sizeof(double) * *n);
    *q = malloc(sizeof(float) * *n * (size_t)nin);
    if (!x || !*q) {
        fprintf(stderr, "out of memory\n");
        exit(1);
    }
    rng r = {1};
    synth_speed_input(x, *q, *n, fs, nin, secs - 10, secs / 2, ramps ? secs : 0.0, &r);
    free(x);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.inputs = inputs;
    c.sample_rate = fs;
    if (lines) { /* listed lines: their cancellers run in every block, present in i1q or not */
        static const double hz[] = {16.7, 33.4, 50.1};
        c.n_lines = (int)(sizeof hz / sizeof hz[0]);
        memcpy(c.lines_hz, hz, sizeof hz);
    }
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d) {
        fprintf(stderr, "create: %s\n", torsio_detect_strerror(err));
        exit(1);
    }
    return d;
}

/* ramps 1: a commanded torque cycle on top, from 1 s to the end (-60 A over 0.12 s, hold 0.06 s,
 * +60 A, hold, as tests/detector/transient.c): a corner every 60-120 ms, so that most blocks
 * outside the oscillation are guard-hot and the transient cleaning (det_front.c) runs in them */
static void bench(unsigned inputs, int nin, double secs, int ramps, double fs)
{
    size_t n;
    float *q;
    torsio_detector *d = speed_setup(inputs, nin, secs, ramps, fs, 0, &q, &n);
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

/* The calibration loop: a serial chain of 64-bit multiply-adds (x = x K + c). Each step waits for
 * the previous one, so it costs the chain's latency: 3 cycles for imul r64 and 1 for add on every
 * x86-64 core since 2011 (Intel Sandy Bridge .., AMD Zen 1-5; Agner Fog's instruction tables), 4
 * cycles a step whatever the clock (checked on the round-21 VM against a chain of 1-cycle adds:
 * 3.85-4.06 adds' time a step). Timing it beside the detector gives the core's current speed
 * in cycles per CPU second; the detector's time in those cycles does not move when the VM's clock
 * or its share of the host does. What it does not remove: slowdowns that hit the detector's
 * loads, vector units or caches but not a scalar chain (a busy SMT sibling, cache eviction by
 * other sessions, AVX clock licences); those stay in the spread between rounds. Not calibrated
 * for other ISAs (the 4 is then only a label). */
#define CAL_CYCLES_PER_STEP 4.0

static uint64_t cal_sink;

#define CAL_RATES_MAX 8 /* rates in one calibrated table (case 7) */

__attribute__((noinline)) static double cal_chain(uint64_t steps)
{
    uint64_t x = cal_sink | 1u;
    double t0 = now();
    for (uint64_t i = 0; i < steps; i++) {
        x = x * 6364136223846793005u + 1442695040888963407u;
        __asm__ volatile("" : "+r"(x)); /* keep the chain: no unrolled or closed form */
    }
    double t = now() - t0;
    cal_sink = x;
    return t;
}

/* Case 7: `rounds` rounds, each over every rate in turn (a burst of contention then costs a few
 * rounds of every rate, not all the rounds of one); each detector run between two calibrations.
 * The detector's CPU time over the mean of its two calibrations' gives its cost in core cycles
 * per input sample. Contention only ever slows a run, so the best round is the estimate of the
 * undisturbed cost (the median and quartiles are printed beside it). The samples per second
 * printed are that cost per GHz of core clock (no drift in it) and at the median clock the
 * calibration saw in this run (3.2-3.6 GHz on the round-21 VM, an AMD EPYC: it drifts). */
static void bench_calibrated(double secs, int rounds, const double *rates, int NR, int lines)
{
    enum { RMAX = 64 };
    if (rounds < 3)
        rounds = 3;
    if (rounds > RMAX)
        rounds = RMAX;
    double cps[CAL_RATES_MAX][RMAX], raw[CAL_RATES_MAX][RMAX], ghz_all[CAL_RATES_MAX * RMAX];
    size_t nsamp[CAL_RATES_MAX];
    float *qs[CAL_RATES_MAX];
    torsio_detector *ds[CAL_RATES_MAX];
    int ng = 0;
    for (int ri = 0; ri < NR; ri++)
        ds[ri] = speed_setup(TORSIO_IN_IQ, 1, secs, 0, rates[ri], lines, &qs[ri], &nsamp[ri]);
    torsio_event ev[64];
    for (int k = -1; k < rounds; k++) { /* k = -1: warm-up, not counted */
        for (int ri = 0; ri < NR; ri++) {
            const size_t n = nsamp[ri];
            /* about as long as the run itself at ~40 cycles a sample, so that both see the same
             * stretch of the VM's speed */
            const uint64_t steps = (uint64_t)n * 10u;
            double c0 = cal_chain(steps);
            torsio_detect_reset(ds[ri]);
            double t0 = now();
            for (size_t i = 0; i < n; i += 4096) {
                size_t m = n - i < 4096 ? n - i : 4096, got;
                torsio_detect_process(ds[ri], qs[ri] + i, m, ev, 64, &got);
            }
            double td = now() - t0;
            double c1 = cal_chain(steps);
            if (k < 0)
                continue;
            const double cycles_per_s = CAL_CYCLES_PER_STEP * (double)steps / (0.5 * (c0 + c1));
            cps[ri][k] = td * cycles_per_s / (double)n;
            raw[ri][k] = (double)n / td;
            ghz_all[ng++] = 1e-9 * CAL_CYCLES_PER_STEP * (double)steps / fmin(c0, c1);
        }
    }
    qsort(ghz_all, (size_t)ng, sizeof ghz_all[0], cmp);
    const double ghz_med = ghz_all[ng / 2];
    printf("calibrated (i1q alone%s, %g s a run, %d rounds a rate; calibration chain %.0f cycles a "
           "step): core clock seen %.3g GHz median (min %.3g, max %.3g)\n",
           lines ? ", three listed lines" : "", secs, rounds, CAL_CYCLES_PER_STEP, ghz_med,
           ghz_all[0], ghz_all[ng - 1]);
    for (int ri = 0; ri < NR; ri++) {
        qsort(cps[ri], (size_t)rounds, sizeof cps[ri][0], cmp);
        qsort(raw[ri], (size_t)rounds, sizeof raw[ri][0], cmp);
        const double med = cps[ri][rounds / 2];
        printf("rate %g kHz: %.2f cycles per sample best (median %.2f, quartiles %.2f-%.2f), "
               "%.0f per signal second; %.3g samples per second per GHz, %.3g at this run's "
               "median clock %.3g GHz (uncalibrated median %.3g samples per CPU second); state "
               "%zu bytes; %zu samples a run\n",
               rates[ri] / 1000.0, cps[ri][0], med, cps[ri][rounds / 4], cps[ri][(3 * rounds) / 4],
               cps[ri][0] * rates[ri], 1e9 / cps[ri][0], 1e9 * ghz_med / cps[ri][0], ghz_med,
               raw[ri][rounds / 2], torsio_detect_state_bytes(ds[ri]), nsamp[ri]);
        torsio_detect_destroy(ds[ri]);
        free(qs[ri]);
    }
}

/* Case 8: one pass over secs seconds of i1q alone at fs, nothing timed, for an instruction count
 * under valgrind --tool=callgrind --collect-atstart=no (bench/speed_instr.py): with valgrind's
 * client requests (callgrind.h) only the detector's calls on the second half are counted, past
 * the start-up (synthesis, create and the first half excluded); the count is the same on any
 * machine and at any load. Without the header nothing is toggled, and callgrind needs
 * --toggle-collect=torsio_detect_process instead (the whole stream then). */
#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define SPEED_COUNT_TOGGLE() CALLGRIND_TOGGLE_COLLECT
#endif
#endif
#ifndef SPEED_COUNT_TOGGLE
#define SPEED_COUNT_TOGGLE() ((void)0)
#endif

static void bench_once(double secs, double fs, int lines)
{
    size_t n;
    float *q;
    torsio_detector *d = speed_setup(TORSIO_IN_IQ, 1, secs, 0, fs, lines, &q, &n);
    torsio_event ev[64];
    size_t events = 0, half = (n / 2) / 4096 * 4096; /* counted from here, a chunk boundary */
    for (size_t i = 0; i < n; i += 4096) {
        size_t m = n - i < 4096 ? n - i : 4096, got;
        if (i == half)
            SPEED_COUNT_TOGGLE();
        torsio_detect_process(d, q + i, m, ev, 64, &got);
        events += got;
    }
    SPEED_COUNT_TOGGLE();
    printf("once%s: %zu samples at %g kHz, counted %zu (from %zu), %zu events, state %zu bytes\n",
           lines ? " (three listed lines)" : "", n, fs / 1000.0, n - half, half, events,
           torsio_detect_state_bytes(d));
    torsio_detect_destroy(d);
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
    if (only == 7 || only == 9) {
        /* the rates: 2 kHz (the lowest), 3 and 4 kHz (common on the ctl22 twin), 5, 12 and 32 kHz,
         * or those given after the rounds */
        double rates[CAL_RATES_MAX] = {2000.0, 3000.0, 4000.0, 5000.0, 12000.0, 32000.0};
        int nr = 6;
        if (argc > 4) {
            nr = 0;
            for (int a = 4; a < argc && nr < CAL_RATES_MAX; a++)
                if (atof(argv[a]) > 0.0)
                    rates[nr++] = atof(argv[a]);
        }
        if (nr > 0)
            bench_calibrated(secs, argc > 3 ? atoi(argv[3]) : 15, rates, nr, only == 9);
    }
    if (only == 8 || only == 10)
        bench_once(secs, argc > 3 ? atof(argv[3]) : 5000.0, only == 10);
    return 0;
}
