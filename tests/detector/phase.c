/* The phase-current transform (torsio/phase.h) on synthesised phase currents of a field-oriented
 * drive: i1d = 320 A, i1q = 860 A plus a 5 A modulation at 53 Hz (the wheelset mode), white noise
 * 0.5 A per phase, 5 kHz. Stated tolerances (per 1 s window, 53 whole periods, from 0.5 s after
 * the first output unless said otherwise):
 *   - modulation amplitude at 53 Hz within 3 % of the truth, phase within 0.1 rad;
 *   - slow i1q (window mean) within 1 % of 860 A; f1 within 0.2 Hz of the truth;
 * for constant f1 (30 Hz, and 1 Hz), f1 sweeping 10 -> 90 Hz at 8 Hz/s, both directions, two and three
 * phases; id0 20 % low (modulation within 3 %); id0 = 0 (i1q = |i|).
 *   - start-up: from the very first frame, the 20 ms mean of the i1q error stays within 1 A
 *     (a slip cue in i1q is a 5 A dip) for constant f1, a 2 Hz/s ramp and a 30 Hz/s ramp (a
 *     slipping wheelset) at the start: i1q is output from frame 0 (while the angle is acquired,
 *     the magnitude-only estimate sqrt(|i|^2 - id0^2)), f1 from exactly warmup frames in (NaN
 *     before);
 *   - a jerk (the f1 ramp falling from 30 to 2 Hz/s at once): the 20 ms mean of the i1q error
 *     within 5 A (the frame follows below frame_hz; the limit of the method, measured);
 *   - small currents (i1d 20 A, i1q 30 A, 1 A modulation) with the default id0 of 320 A: i1q is
 *     not zero (slow i1q within 25 % of |i| sin 15 deg, the documented floor) and the modulation
 *     comes through within [cos(56 - 15 deg) - 5 %, 100 % + 5 %] of the truth; with the right
 *     id0 (20 A) within 3 % and slow i1q within 1 %;
 *   - heavy noise (5 A rms per phase): modulation within 5 %;
 *   - torque ramps 860 -> 100 -> 860 A in 0.3 s (the protection): i1q within 1 A rms and 3 A
 *     peak of the truth, at most 0.2 A of error at 53 Hz in any 0.2 s window;
 *   - outliers: a 2000 A glitch on one phase every 0.5 s changes no output frame farther than
 *     one frame from a glitch by more than 0.5 A against the clean run; a NaN or a 1e6 A sample
 *     (beyond range_A) is a gap of one frame, output as the band-limited i1q of the frame before
 *     (within 3.5 A of the truth: a 200 Hz band limit lags the 5 A modulation by 0.6 rad), other
 *     frames within 0.5 A of the clean run; a 0.3 s NaN gap (longer than the acquisition) is followed by a new acquisition, i1q
 *     output again from the first frame after the gap, and the same tolerances as at start-up;
 *   - zero current: nothing output, no acquisition, no NaN from the transform's arithmetic once
 *     a current appears;
 *   - f1 given out (f1_handout): once the sensor calibration has used three revolutions (its
 *     running mean then carries the sensors' lines at f1, 2 f1 out of the output), at once
 *     without the calibration, after 8 revolutions with a sensor the calibration rejects;
 *   - chunking (one call vs chunks of 1..997 frames), clone mid-stream and reset give
 *     bit-identical output; every error code is returned for its bad config and has its own
 *     message. */
#include "torsio/phase.h"
#include "check.h"
#include "phase_synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FS    5000.0
#define ID    320.0
#define IQ    860.0
#define AMOD  5.0
#define FMOD  53.0
#define SIGMA 0.5

/* A scenario: f1(t) = f0 + rate t (after t_ramp0: the ramp starts there), direction, currents. */
typedef struct scen {
    double f0, rate;
    int dir, nphase;
    double id, iq, amod, sigma;
    double dur;           /* [s] */
    int ramps;            /* 1: i1q follows the protection's torque ramps instead of a constant */
    double t_step, rate1; /* t_step > 0: the ramp changes to rate1 at t_step (a slip's jerk) */
} scen;

static double iq_at(const scen *s, double t)
{
    if (!s->ramps)
        return s->iq + s->amod * sin(2.0 * M_PI * FMOD * t);
    return t < 2.0   ? s->iq
           : t < 2.3 ? s->iq - 760.0 * (t - 2.0) / 0.3
           : t < 3.5 ? 100.0
           : t < 3.8 ? 100.0 + 760.0 * (t - 3.5) / 0.3
                     : s->iq;
}

/* Synthesise the whole scenario into abc (nphase floats per frame) and the truth i1q, f1. */
static long synth(const scen *s, float **abc, double **iq_true, double **f1_true, uint64_t seed)
{
    long n = (long)(s->dur * FS);
    *abc = malloc((size_t)n * 3 * sizeof **abc);
    *iq_true = malloc((size_t)n * sizeof **iq_true);
    *f1_true = malloc((size_t)n * sizeof **f1_true);
    psynth ps = {seed};
    for (long k = 0; k < n; k++) {
        double t = (double)k / FS;
        double ta = s->t_step > 0.0 && t > s->t_step ? s->t_step : t, tb = t - ta;
        double f_a = s->f0 + s->rate * ta;
        double th = s->dir * 2.0 * M_PI *
                    (s->f0 * ta + 0.5 * s->rate * ta * ta + f_a * tb + 0.5 * s->rate1 * tb * tb);
        double iq = iq_at(s, t);
        ps_frame(&ps, th, s->dir, s->id, iq, s->sigma, s->nphase,
                 *abc + (size_t)k * (size_t)s->nphase);
        (*iq_true)[k] = iq;
        (*f1_true)[k] = s->dir * (f_a + s->rate1 * tb);
    }
    return n;
}

static torsio_phase *make(int nphase, double id0)
{
    torsio_phase_config c;
    torsio_phase_config_default(&c);
    c.sample_rate = FS;
    c.n_phases = nphase;
    c.id0_A = id0;
    int err = -1;
    torsio_phase *p = torsio_phase_create(&c, &err);
    CHECK(p && err == 0, "create: %s", torsio_phase_strerror(err));
    return p;
}

typedef struct result {
    double amp_err, phase_err, mean_err, f1_err; /* worst over the 1 s windows */
    double start_err;                            /* worst 20 ms mean |error| from the first out */
    double all_err;                              /* the same over the whole run */
    long first_out;                              /* first non-NaN frame */
} result;

/* Run the transform over the scenario; want_amp/want_mean: what i1q should show (0: truth). */
static result run(const scen *s, double id0, double want_amp, double want_mean, int skip_mean)
{
    float *abc;
    double *iqt, *f1t;
    long n = synth(s, &abc, &iqt, &f1t, 0x9e3779b97f4a7c15ull);
    torsio_phase *p = make(s->nphase, id0);
    float *dq = malloc((size_t)n * 2 * sizeof *dq), *f1 = malloc((size_t)n * sizeof *f1);
    CHECK(torsio_phase_process(p, abc, (size_t)n, dq, f1) == 0, "process");
    result r = {0, 0, 0, 0, 0, 0, -1};
    for (long k = 0; k < n && r.first_out < 0; k++)
        if (!isnan(dq[2 * k + 1]))
            r.first_out = k;
    /* i1q from the first frame (the magnitude-only estimate while the angle is acquired), f1
     * from the end of the acquisition once the calibration has its estimate (f1_handout), and
     * from then on in every frame */
    long w = (long)torsio_phase_warmup(p), w1 = w;
    CHECK(r.first_out == 0, "first output at frame %ld, want 0", r.first_out);
    while (w1 < n && isnan(f1[w1]))
        w1++;
    long nan_after = 0;
    for (long k = w1; k < n; k++)
        nan_after += !isfinite(f1[k]);
    CHECK(w > 0 && w1 < n && isnan(f1[w - 1]) && nan_after == 0,
          "f1 from frame %ld (warm-up %ld) on, NaN before (%ld NaN after)", w1, w, nan_after);
    /* start-up: 20 ms means of the error against the truth (modulation included), first 1 s */
    long w20 = (long)(0.02 * FS);
    for (long k0 = r.first_out; k0 + w20 <= n; k0 += w20) {
        double e = 0.0;
        for (long k = k0; k < k0 + w20; k++) {
            double want = want_mean > 0 ? want_mean / s->iq * iqt[k] : iqt[k];
            e += dq[2 * k + 1] - want;
        }
        e = fabs(e / (double)w20);
        if (k0 + w20 <= r.first_out + (long)FS)
            r.start_err = e > r.start_err ? e : r.start_err;
        r.all_err = e > r.all_err ? e : r.all_err;
    }
    long win = (long)FS, k0 = r.first_out + (long)(0.5 * FS);
    for (; k0 + win <= n; k0 += win) {
        double sum = 0, re = 0, im = 0, fe = 0;
        long nf = 0;
        for (long k = k0; k < k0 + win; k++) {
            double t = (double)k / FS, q = dq[2 * k + 1];
            sum += q;
            re += q * sin(2.0 * M_PI * FMOD * t);
            im += q * cos(2.0 * M_PI * FMOD * t);
            if (k >= w1) {
                fe += f1[k] - f1t[k];
                nf++;
            }
        }
        double amp = 2.0 * hypot(re, im) / (double)win, ph = atan2(im, re);
        double mean = sum / (double)win, wm = want_mean > 0 ? want_mean : s->iq;
        double ea = want_amp > 0 ? fabs(amp - want_amp) / want_amp : 0.0;
        double em = fabs(mean - wm) / wm, ef = nf > 0 ? fabs(fe) / (double)nf : 0.0;
        r.amp_err = ea > r.amp_err ? ea : r.amp_err;
        r.phase_err = want_amp > 0 && fabs(ph) > r.phase_err ? fabs(ph) : r.phase_err;
        if (!skip_mean)
            r.mean_err = em > r.mean_err ? em : r.mean_err;
        r.f1_err = ef > r.f1_err ? ef : r.f1_err;
    }
    torsio_phase_destroy(p);
    free(abc);
    free(iqt);
    free(f1t);
    free(dq);
    free(f1);
    return r;
}

static void expect(const char *what, result r, double amp_tol, double mean_tol, double start_tol)
{
    printf("%-40s amp %.2f %%, phase %.3f rad, slow i1q %.2f %%, f1 %.3f Hz, start-up %.3f A\n",
           what, 100 * r.amp_err, r.phase_err, 100 * r.mean_err, r.f1_err, r.start_err);
    CHECK(r.amp_err <= amp_tol, "%s: modulation amplitude error %.3f %%", what, 100 * r.amp_err);
    CHECK(r.phase_err <= 0.1, "%s: modulation phase error %.3f rad", what, r.phase_err);
    CHECK(r.mean_err <= mean_tol, "%s: slow i1q error %.3f %%", what, 100 * r.mean_err);
    CHECK(r.f1_err <= 0.2, "%s: f1 error %.3f Hz", what, r.f1_err);
    if (start_tol > 0)
        CHECK(r.start_err <= start_tol, "%s: start-up error %.3f A (20 ms mean)", what,
              r.start_err);
}

static scen base(void)
{
    scen s = {30.0, 0.0, +1, 3, ID, IQ, AMOD, SIGMA, 6.0, 0, 0.0, 0.0};
    return s;
}

static void tracking(void)
{
    scen s = base();
    expect("constant f1 30 Hz, 3 phases", run(&s, ID, AMOD, 0, 0), 0.03, 0.01, 1.0);
    s.nphase = 2;
    expect("constant f1 30 Hz, 2 phases", run(&s, ID, AMOD, 0, 0), 0.03, 0.01, 1.0);
    s = base();
    s.dir = -1;
    expect("constant f1 30 Hz, reverse", run(&s, ID, AMOD, 0, 0), 0.03, 0.01, 1.0);
    s = base();
    s.f0 = 10.0;
    s.rate = 8.0;
    s.dur = 10.0;
    expect("f1 10 -> 90 Hz at 8 Hz/s", run(&s, ID, AMOD, 0, 0), 0.03, 0.01, 1.0);
    s.dir = -1;
    expect("f1 10 -> 90 Hz, reverse", run(&s, ID, AMOD, 0, 0), 0.03, 0.01, 1.0);
    s.dir = +1;
    s.nphase = 2;
    expect("f1 10 -> 90 Hz, 2 phases", run(&s, ID, AMOD, 0, 0), 0.03, 0.01, 1.0);
    s = base();
    s.f0 = 1.0; /* a tenth of a period in the acquisition window */
    expect("constant f1 1 Hz", run(&s, ID, AMOD, 0, 0), 0.03, 0.01, 1.0);
    s = base();
    s.f0 = 17.0;
    s.rate = 2.0;
    expect("start f1 17 Hz ramping 2 Hz/s", run(&s, ID, AMOD, 0, 0), 0.03, 0.01, 1.0);
    s.rate = 30.0;
    s.dur = 3.0;
    expect("start f1 17 Hz ramping 30 Hz/s", run(&s, ID, AMOD, 0, 0), 0.03, 0.01, 1.0);
    /* a jerk: the ramp drops from 30 to 2 Hz/s at once (a wheelset re-adhering), at 1 s */
    s.t_step = 1.0;
    s.rate1 = 2.0;
    result r = run(&s, ID, AMOD, 0, 0);
    printf("%-40s worst 20 ms mean i1q error %.2f A\n", "f1 ramp 30 -> 2 Hz/s at once", r.all_err);
    CHECK(r.all_err <= 5.0, "ramp step: i1q error %.2f A (20 ms mean)", r.all_err);
    s = base();
    expect("id0 20 % low", run(&s, 0.8 * ID, AMOD, 0, 1), 0.03, 1.0, 0.0);
    double mag = hypot(ID, IQ);
    expect("id0 = 0: i1q = |i|", run(&s, 0.0, AMOD * IQ / mag, mag, 0), 0.03, 0.01, 0.0);
    s.sigma = 5.0;
    expect("noise 5 A rms per phase", run(&s, ID, AMOD, 0, 0), 0.05, 0.01, 0.0);
}

static void small_currents(void)
{
    scen s = base();
    s.id = 20.0;
    s.iq = 30.0;
    s.amod = 1.0;
    double mag = hypot(s.id, s.iq), floor_q = mag * sin(15.0 * M_PI / 180.0);
    /* default id0 (320 A) against a 36 A current: the floor of the load angle applies */
    result r = run(&s, ID, 0.0, floor_q, 0);
    printf("%-40s slow i1q err %.1f %% of |i| sin 15 deg\n", "small currents, id0 320 A",
           100 * r.mean_err);
    CHECK(r.mean_err <= 0.25, "small currents: slow i1q %.1f %% off |i| sin 15 deg",
          100 * r.mean_err);
    /* the modulation: measured directly */
    float *abc;
    double *iqt, *f1t;
    long n = synth(&s, &abc, &iqt, &f1t, 7);
    torsio_phase *p = make(3, ID);
    float *dq = malloc((size_t)n * 2 * sizeof *dq);
    torsio_phase_process(p, abc, (size_t)n, dq, NULL);
    double re = 0, im = 0;
    long k0 = (long)FS, cnt = 0;
    for (long k = k0; k < n; k++, cnt++) {
        double t = (double)k / FS;
        re += dq[2 * k + 1] * sin(2.0 * M_PI * FMOD * t);
        im += dq[2 * k + 1] * cos(2.0 * M_PI * FMOD * t);
    }
    double amp = 2.0 * hypot(re, im) / (double)cnt;
    double lo = cos((atan2(s.iq, s.id) - 15.0 * M_PI / 180.0)) - 0.05;
    printf("%-40s modulation %.3f of the truth (floor %.3f)\n", "small currents, id0 320 A", amp,
           lo);
    CHECK(amp >= lo && amp <= 1.05, "small currents: modulation %.3f of 1 A", amp);
    torsio_phase_destroy(p);
    free(abc);
    free(iqt);
    free(f1t);
    free(dq);
    /* with the right id0 it is exact */
    expect("small currents, id0 20 A", run(&s, 20.0, 1.0, 0, 0), 0.03, 0.01, 0.0);
}

static void ramps(void)
{
    scen s = base();
    s.ramps = 1;
    s.dur = 5.0;
    float *abc;
    double *iqt, *f1t;
    long n = synth(&s, &abc, &iqt, &f1t, 3);
    torsio_phase *p = make(3, ID);
    float *dq = malloc((size_t)n * 2 * sizeof *dq);
    torsio_phase_process(p, abc, (size_t)n, dq, NULL);
    double sq = 0, peak = 0, re = 0, im = 0, worst = 0;
    long cnt = 0, win = (long)(0.2 * FS);
    for (long k = (long)FS; k < n; k++) {
        double t = (double)k / FS, e = dq[2 * k + 1] - iqt[k];
        sq += e * e;
        cnt++;
        peak = fabs(e) > peak ? fabs(e) : peak;
        re += e * sin(2.0 * M_PI * FMOD * t);
        im += e * cos(2.0 * M_PI * FMOD * t);
        if ((k + 1) % win == 0) {
            double a = 2.0 * hypot(re, im) / (double)win;
            worst = a > worst ? a : worst;
            re = im = 0.0;
        }
    }
    double rms = sqrt(sq / (double)cnt);
    printf("%-40s i1q error %.2f A rms, %.2f A peak, %.3f A at 53 Hz\n",
           "torque ramps 860 -> 100 -> 860 A", rms, peak, worst);
    CHECK(rms <= 1.0, "ramps: %.2f A rms", rms);
    CHECK(peak <= 3.0, "ramps: %.2f A peak", peak);
    CHECK(worst <= 0.2, "ramps: %.3f A at 53 Hz", worst);
    torsio_phase_destroy(p);
    free(abc);
    free(iqt);
    free(f1t);
    free(dq);
}

/* Outliers and gaps against the clean run of the same stream. */
static void outliers(void)
{
    scen s = base();
    s.dur = 4.0;
    float *abc, *bad;
    double *iqt, *f1t;
    long n = synth(&s, &abc, &iqt, &f1t, 5);
    bad = malloc((size_t)n * 3 * sizeof *bad);
    memcpy(bad, abc, (size_t)n * 3 * sizeof *bad);
    long step = (long)(0.5 * FS);
    /* glitches within range, at 0.5 s + 0.5 s k, phase a, +-2000 A */
    for (long k = step; k < n; k += step)
        bad[3 * k] = (k / step) % 2 ? 2000.0f : -2000.0f;
    /* a NaN and a 1e6 A sample (beyond range_A), 0.25 s apart from the glitches */
    long knan = (long)(1.25 * FS), kbig = (long)(2.25 * FS);
    bad[3 * knan + 1] = NAN;
    bad[3 * kbig + 2] = 1e6f;
    torsio_phase *p = make(3, ID), *q = make(3, ID);
    float *d0 = malloc((size_t)n * 2 * sizeof *d0), *d1 = malloc((size_t)n * 2 * sizeof *d1);
    torsio_phase_process(p, abc, (size_t)n, d0, NULL);
    torsio_phase_process(q, bad, (size_t)n, d1, NULL);
    double worst = 0, fill_err = 0;
    for (long k = torsio_phase_warmup(p); k < n; k++) {
        if (k == knan || k == kbig) {
            /* a gap of one frame: the output band-limited at 200 Hz (FILL_HZ), which lags the
             * 5 A modulation at 53 Hz by 0.6 rad: up to 2.9 A off the frame's true i1q */
            double e = isfinite(d1[2 * k + 1]) ? fabs(d1[2 * k + 1] - iqt[k]) : INFINITY;
            fill_err = fmax(fill_err, e);
            continue;
        }
        if (k % step <= 1 || k % step == step - 1)
            continue; /* the glitch frame itself and its neighbours */
        double e = fabs(d1[2 * k + 1] - d0[2 * k + 1]);
        worst = e > worst ? e : worst;
    }
    torsio_phase_stats st;
    torsio_phase_get_stats(q, &st);
    printf("%-40s worst i1q change %.3f A elsewhere; gap frames %llu, %.3f A off there\n",
           "glitches 2000 A, NaN, 1e6 A", worst, (unsigned long long)st.gap_frames, fill_err);
    CHECK(worst <= 0.5, "outliers moved i1q by %.3f A away from them", worst);
    CHECK(fill_err <= 3.5,
          "a NaN or out-of-range frame: i1q %.3f A off (the band-limited "
          "output of the frame before)",
          fill_err);
    CHECK(st.gap_frames == 2 && st.acquisitions == 1 && st.locked == 1,
          "stats: %llu gaps, %llu "
          "acquisitions",
          (unsigned long long)st.gap_frames, (unsigned long long)st.acquisitions);

    /* a 0.3 s gap: the loop acquires again and is as good as at start-up */
    memcpy(bad, abc, (size_t)n * 3 * sizeof *bad);
    long g0 = (long)(2.0 * FS), g1 = (long)(2.3 * FS);
    for (long k = g0; k < g1; k++)
        bad[3 * k] = NAN;
    torsio_phase_reset(q);
    torsio_phase_process(q, bad, (size_t)n, d1, NULL);
    long first = -1;
    for (long k = g1; k < n && first < 0; k++)
        if (!isnan(d1[2 * k + 1]))
            first = k;
    long w20 = (long)(0.02 * FS);
    double serr = 0;
    for (long k0 = first; k0 + w20 <= first + (long)FS && k0 + w20 <= n; k0 += w20) {
        double e = 0;
        for (long k = k0; k < k0 + w20; k++)
            e += d1[2 * k + 1] - iqt[k];
        e = fabs(e / (double)w20);
        serr = e > serr ? e : serr;
    }
    torsio_phase_get_stats(q, &st);
    printf("%-40s output again %.3f s after the gap, start-up error %.3f A, %llu acquisitions\n",
           "0.3 s NaN gap", (double)(first - g1) / FS, serr, (unsigned long long)st.acquisitions);
    CHECK(first == g1, "first output after the gap at %ld, want 0 (the magnitude estimate)",
          first - g1);
    CHECK(serr <= 1.0, "after the gap: start-up error %.3f A", serr);
    CHECK(st.acquisitions == 2, "two acquisitions, got %llu", (unsigned long long)st.acquisitions);
    torsio_phase_destroy(p);
    torsio_phase_destroy(q);
    free(abc);
    free(bad);
    free(iqt);
    free(f1t);
    free(d0);
    free(d1);
}

static void zero_current(void)
{
    torsio_phase *p = make(3, ID);
    long n = (long)FS;
    float *abc = calloc((size_t)n * 3, sizeof *abc), *dq = malloc((size_t)n * 2 * sizeof *dq);
    torsio_phase_process(p, abc, (size_t)n, dq, NULL);
    int all_nan = 1;
    for (long k = 0; k < n; k++)
        all_nan &= isnan(dq[2 * k + 1]);
    torsio_phase_stats st;
    torsio_phase_get_stats(p, &st);
    CHECK(all_nan && st.acquisitions == 0 && !st.locked && st.unlocked == (uint64_t)n,
          "zero current: no lock, nothing output");
    /* then a current appears: locked after one window, finite output */
    psynth ps = {11};
    for (long k = 0; k < n; k++)
        ps_frame(&ps, 2.0 * M_PI * 25.0 * (double)k / FS, 1, ID, IQ, SIGMA, 3, abc + 3 * k);
    torsio_phase_process(p, abc, (size_t)n, dq, NULL);
    int finite = 1;
    for (long k = torsio_phase_warmup(p); k < n; k++)
        finite &= isfinite(dq[2 * k]) && isfinite(dq[2 * k + 1]);
    torsio_phase_get_stats(p, &st);
    CHECK(finite && st.acquisitions == 1 && st.locked, "a current after silence locks");
    CHECK(fabs(st.f1_hz - 25.0) < 0.2, "f1 %.3f Hz, want 25", st.f1_hz);
    torsio_phase_destroy(p);
    free(abc);
    free(dq);
}

static void contract(void)
{
    scen s = base();
    s.f0 = 17.0;
    s.rate = 5.0;
    s.dur = 3.0;
    float *abc;
    double *iqt, *f1t;
    long n = synth(&s, &abc, &iqt, &f1t, 9);
    abc[3 * 7000 + 1] = NAN; /* a gap in the middle, too */
    /* phase-sensor offsets and gain errors, so that the sensor calibration is at work */
    const float off[3] = {1.0f, -0.5f, 0.3f}, gain[3] = {1.002f, 0.999f, 1.0f};
    for (long k = 0; k < n; k++)
        for (int j = 0; j < 3; j++)
            abc[3 * k + j] = gain[j] * abc[3 * k + j] + off[j];
    torsio_phase *p = make(3, ID);
    size_t bytes = (size_t)n * 2 * sizeof(float);
    float *a = malloc(bytes), *b = malloc(bytes), *c = malloc(bytes), *fa = malloc(bytes / 2),
          *fb = malloc(bytes / 2);
    torsio_phase_process(p, abc, (size_t)n, a, fa);
    torsio_phase_stats s1, s2;
    torsio_phase_get_stats(p, &s1);
    torsio_phase_reset(p);
    uint64_t r = 12345;
    torsio_phase *cl = NULL;
    long half = n / 2 + 333;
    for (long k = 0; k < n;) {
        r = r * 6364136223846793005ull + 1442695040888963407ull;
        long m = 1 + (long)((r >> 33) % 997);
        if (k < half && k + m > half)
            m = half - k;
        if (k + m > n)
            m = n - k;
        torsio_phase_process(p, abc + 3 * k, (size_t)m, b + 2 * k, fb + k);
        k += m;
        if (k == half)
            cl = torsio_phase_clone(p);
    }
    CHECK(memcmp(a, b, bytes) == 0, "chunks of 1..997 frames give the same output");
    CHECK(memcmp(fa, fb, bytes / 2) == 0, "and the same f1");
    torsio_phase_get_stats(p, &s2);
    CHECK(s1.cal_revolutions > 50 && s2.cal_revolutions == s1.cal_revolutions &&
              s2.offset_alpha_A == s1.offset_alpha_A && s2.neg_seq_im == s1.neg_seq_im,
          "the sensor calibration, the same in chunks: %llu / %llu revolutions",
          (unsigned long long)s1.cal_revolutions, (unsigned long long)s2.cal_revolutions);
    CHECK(cl != NULL, "clone");
    if (cl) {
        torsio_phase_process(cl, abc + 3 * half, (size_t)(n - half), c + 2 * half, NULL);
        CHECK(memcmp(a + 2 * half, c + 2 * half, bytes - 2 * (size_t)half * sizeof(float)) == 0,
              "a clone mid-stream continues identically");
    }
    torsio_phase_destroy(cl);
    torsio_phase_destroy(p);
    free(abc);
    free(iqt);
    free(f1t);
    free(a);
    free(b);
    free(c);
    free(fa);
    free(fb);

    /* errors */
    struct {
        const char *what;
        int code;
        torsio_phase_config c;
    } bad[24];
    int nb = 0;
    torsio_phase_config d;
    torsio_phase_config_default(&d);
#define BAD(WHAT, CODE, FIELD, VAL)                                                                \
    do {                                                                                           \
        bad[nb].what = WHAT;                                                                       \
        bad[nb].code = CODE;                                                                       \
        bad[nb].c = d;                                                                             \
        bad[nb].c.FIELD = VAL;                                                                     \
        nb++;                                                                                      \
    } while (0)
    BAD("4 phases", TORSIO_PHASE_ERR_PHASES, n_phases, 4);
    BAD("1 phase", TORSIO_PHASE_ERR_PHASES, n_phases, 1);
    BAD("rate 0", TORSIO_PHASE_ERR_RATE, sample_rate, 0.0);
    BAD("rate NaN", TORSIO_PHASE_ERR_RATE, sample_rate, NAN);
    BAD("rate 15 Hz", TORSIO_PHASE_ERR_RATE, sample_rate, 15.0);
    BAD("id0 -1", TORSIO_PHASE_ERR_ID0, id0_A, -1.0);
    BAD("id0 inf", TORSIO_PHASE_ERR_ID0, id0_A, INFINITY);
    BAD("pll 0 Hz", TORSIO_PHASE_ERR_LOOP, pll_hz, 0.0);
    BAD("frame corner 200 Hz", TORSIO_PHASE_ERR_LOOP, frame_hz, 200.0);
    BAD("acquire 10 s", TORSIO_PHASE_ERR_ACQUIRE, acquire_s, 10.0);
    BAD("load angle 80 deg", TORSIO_PHASE_ERR_ANGLE, min_load_deg, 80.0);
    BAD("range 0", TORSIO_PHASE_ERR_RANGE, range_A, 0.0);
    BAD("calibration -1 s", TORSIO_PHASE_ERR_CAL, cal_tau_s, -1.0);
    BAD("calibration 0.05 s", TORSIO_PHASE_ERR_CAL, cal_tau_s, 0.05);
    BAD("calibration NaN", TORSIO_PHASE_ERR_CAL, cal_tau_s, NAN);
    BAD("harmonic canceller -1 s", TORSIO_PHASE_ERR_HARM, harm_tau_s, -1.0);
    BAD("harmonic canceller 0.05 s", TORSIO_PHASE_ERR_HARM, harm_tau_s, 0.05);
    BAD("harmonic canceller NaN", TORSIO_PHASE_ERR_HARM, harm_tau_s, NAN);
#undef BAD
    for (int i = 0; i < nb; i++) {
        int err = 0;
        torsio_phase *x = torsio_phase_create(&bad[i].c, &err);
        CHECK(!x && err == bad[i].code, "%s: err %d (%s), want %d", bad[i].what, err,
              torsio_phase_strerror(err), bad[i].code);
        torsio_phase_destroy(x);
    }
    int err = 0;
    CHECK(!torsio_phase_create(NULL, &err) && err == TORSIO_PHASE_ERR_NULL, "NULL config");
    d.cal_tau_s = 0.0; /* off: accepted */
    p = torsio_phase_create(&d, &err);
    CHECK(p && err == 0, "cal_tau_s 0 (no calibration) accepted: %s", torsio_phase_strerror(err));
    torsio_phase_destroy(p);
    d.harm_tau_s = 0.0; /* off: accepted */
    p = torsio_phase_create(&d, &err);
    CHECK(p && err == 0, "harm_tau_s 0 (no canceller) accepted: %s", torsio_phase_strerror(err));
    torsio_phase_destroy(p);
    for (int i = 0; i <= TORSIO_PHASE_ERR_HARM; i++)
        for (int j = 0; j < i; j++)
            CHECK(strcmp(torsio_phase_strerror(i), torsio_phase_strerror(j)) != 0,
                  "messages %d and %d differ", i, j);
    CHECK(torsio_phase_strerror(999) != NULL, "unknown code has a message");
    CHECK(torsio_phase_process(NULL, NULL, 0, NULL, NULL) == TORSIO_PHASE_ERR_NULL, "NULL p");
    p = make(2, ID);
    float one[2] = {1, 2};
    CHECK(torsio_phase_process(p, one, 1, NULL, NULL) == TORSIO_PHASE_ERR_NULL, "NULL dq");
    CHECK(torsio_phase_process(p, NULL, 0, NULL, NULL) == 0, "n = 0 with NULLs");
    torsio_phase_destroy(p);
    torsio_phase_destroy(NULL);
    CHECK(torsio_phase_warmup(NULL) == 0, "warmup(NULL)");
}

/* When f1 is given out (CAL_F1_REVS, CAL_F1_WAIT in phase.c): f1 30 Hz, 3 phases. With the
 * calibration, the first finite f1 is the frame at which it has used its third revolution (NaN
 * before, from the warm-up on); without it (cal_tau_s 0), from exactly the warm-up; with a broken
 * sensor (gains 1.3 / 0.8 / 1: a negative sequence of 14 %, over KAPPA_MAX, no revolution used)
 * after 8 revolutions of the loop from the warm-up. */
static long first_f1(double cal_tau_s, const double gain[3], uint64_t *revs_before,
                     uint64_t *revs_at, long *warm)
{
    const double f1 = 30.0;
    long n = (long)(1.0 * FS);
    torsio_phase_config c;
    torsio_phase_config_default(&c);
    c.sample_rate = FS;
    c.cal_tau_s = cal_tau_s;
    torsio_phase *p = torsio_phase_create(&c, NULL);
    psynth ps = {77};
    long first = -1;
    *revs_before = *revs_at = 0;
    *warm = (long)torsio_phase_warmup(p);
    for (long k = 0; k < n && first < 0; k++) {
        float abc[3], dq[2], f;
        ps_frame(&ps, 2.0 * M_PI * f1 * (double)k / FS + 0.4, 1, ID, IQ, SIGMA, 3, abc);
        for (int j = 0; j < 3; j++)
            abc[j] = (float)(gain[j] * abc[j]);
        torsio_phase_stats st;
        torsio_phase_get_stats(p, &st);
        torsio_phase_process(p, abc, 1, dq, &f);
        if (isfinite(f)) {
            first = k;
            *revs_before = st.cal_revolutions;
            torsio_phase_get_stats(p, &st);
            *revs_at = st.cal_revolutions;
        }
    }
    torsio_phase_destroy(p);
    return first;
}

static void f1_handout(void)
{
    const double ok[3] = {1.0, 1.0, 1.0}, broken[3] = {1.3, 0.8, 1.0};
    uint64_t rb, ra;
    long w;
    long k = first_f1(4.0, ok, &rb, &ra, &w);
    printf("f1 given out from frame %ld (warm-up %ld), calibration revolutions %llu -> %llu\n", k,
           w, (unsigned long long)rb, (unsigned long long)ra);
    CHECK(k > w && rb < 3 && ra >= 3, "calibrated: f1 from its third revolution (frame %ld)", k);
    k = first_f1(0.0, ok, &rb, &ra, &w);
    CHECK(k == w, "no calibration: f1 from the warm-up (frame %ld, warm-up %ld)", k, w);
    k = first_f1(4.0, broken, &rb, &ra, &w);
    printf("broken sensor: f1 from frame %ld, %llu revolutions used\n", k, (unsigned long long)ra);
    CHECK(ra == 0 && llabs(k - w - (long)(8.0 * FS / 30.0)) <= (long)(0.02 * 8.0 * FS / 30.0),
          "broken sensor: f1 after 8 revolutions from the warm-up (frame %ld, warm-up %ld)", k, w);
}

int main(void)
{
    f1_handout();
    tracking();
    small_currents();
    ramps();
    outliers();
    zero_current();
    contract();
    return check_report();
}
