/* Synthetic i1q for the detector tests (docs/model.md §4-§5): DC traction current, white noise,
 * 12-bit quantisation over +-2048 A, wheelset oscillations of given envelope, commanded ramps and
 * steps, constant tones, inverter lines sweeping with speed, randomly excited resonances.
 * Header only; every generator is deterministic for a seed. */
#ifndef TORSIO_DET_SYNTH_H
#define TORSIO_DET_SYNTH_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "torsio/detect.h"

typedef struct rng {
    uint64_t s;
} rng;

static inline uint64_t rng_next(rng *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static inline double rng_unif(rng *r) { return ((double)(rng_next(r) >> 11) + 0.5) * 0x1.0p-53; }

static inline double rng_gauss(rng *r)
{
    double u = rng_unif(r), v = rng_unif(r);
    return sqrt(-2.0 * log(u)) * cos(2.0 * M_PI * v);
}

/* ADC: 12 bit over +-2048 A (1 A steps), clipped. */
static inline float adc12(double x)
{
    double q = floor(x + 0.5);
    if (q > 2047.0)
        q = 2047.0;
    if (q < -2048.0)
        q = -2048.0;
    return (float)q;
}

/* Base signal: DC plus white noise into buf (double, not yet quantised). */
static inline void synth_base(double *x, size_t n, double dc, double noise, rng *r)
{
    for (size_t i = 0; i < n; i++)
        x[i] = dc + noise * rng_gauss(r);
}

/* Oscillation at f [Hz]: amplitude a0 from t0 [s] for dur [s], envelope a0 exp(g (t - t0)), with
 * cosine tapers of taper seconds at both ends (taper 0: abrupt). */
static inline void synth_osc(double *x, size_t n, double fs, double f, double a0, double g,
                             double t0, double dur, double taper, double ph)
{
    size_t i0 = (size_t)(t0 * fs), i1 = (size_t)((t0 + dur) * fs);
    if (i1 > n)
        i1 = n;
    for (size_t i = i0; i < i1; i++) {
        double t = (double)(i - i0) / fs, w = 1.0;
        if (taper > 0 && t < taper)
            w = 0.5 - 0.5 * cos(M_PI * t / taper);
        if (taper > 0 && dur - t < taper)
            w = 0.5 - 0.5 * cos(M_PI * (dur - t) / taper);
        x[i] += w * a0 * exp(g * t) * sin(2.0 * M_PI * f * t + ph);
    }
}

/* Piecewise-linear command: ramp by delta [A] starting at t0 over rise [s] (rise 0: step). */
static inline void synth_ramp(double *x, size_t n, double fs, double t0, double rise, double delta)
{
    for (size_t i = (size_t)(t0 * fs); i < n; i++) {
        double t = (double)i / fs - t0;
        x[i] += rise > 0 ? delta * (t < rise ? t / rise : 1.0) : delta;
    }
}

/* Current loop: first-order low-pass of bandwidth fb [Hz] (the commanded change as i1q shows it). */
static inline void synth_loop(double *x, size_t n, double fs, double fb)
{
    double a = 1.0 - exp(-2.0 * M_PI * fb / fs), y = x[0];
    for (size_t i = 0; i < n; i++) {
        y += a * (x[i] - y);
        x[i] = y;
    }
}

/* Line of amplitude a whose frequency moves linearly from f0 to f1 over [t0, t0 + dur]. */
static inline void synth_sweep(double *x, size_t n, double fs, double a, double f0, double f1,
                               double t0, double dur)
{
    double ph = 0.0;
    size_t i0 = (size_t)(t0 * fs), i1 = (size_t)((t0 + dur) * fs);
    if (i1 > n)
        i1 = n;
    for (size_t i = i0; i < i1; i++) {
        double t = (double)(i - i0) / fs, f = f0 + (f1 - f0) * t / dur;
        ph += 2.0 * M_PI * f / fs;
        x[i] += a * sin(ph);
    }
}

/* Randomly excited resonance: a two-pole filter (f, zeta) driven by white noise, scaled so that
 * its rms is rms [A]. */
static inline void synth_resonance(double *x, size_t n, double fs, double f, double zeta,
                                   double rms, rng *r)
{
    double w = 2.0 * M_PI * f, rr = exp(-zeta * w / fs);
    double a1 = 2.0 * rr * cos(w * sqrt(1.0 - zeta * zeta) / fs), a2 = -rr * rr;
    double *y = malloc(sizeof(double) * n);
    double y1 = 0, y2 = 0, ss = 0;
    for (size_t i = 0; i < n; i++) {
        double v = rng_gauss(r) + a1 * y1 + a2 * y2;
        y2 = y1;
        y1 = v;
        y[i] = v;
        ss += v * v;
    }
    double k = rms / sqrt(ss / (double)n);
    for (size_t i = 0; i < n; i++)
        x[i] += k * y[i];
    free(y);
}

static inline void synth_quantise(const double *x, float *q, size_t n)
{
    for (size_t i = 0; i < n; i++)
        q[i] = adc12(x[i]);
}

/* Run a detector over n frames in chunks (chunk 0: one call; < 0: random 1..-chunk), then flush;
 * events into ev (cap), returns the number of events. */
/* i1q of a lone oscillation, 12-bit: DC 860 A, 0.5 A noise, 52.9 Hz at 1 A (5 % tapers) from t0
 * for dur s, over secs s at fs; *n_out samples (the caller frees) */
static inline float *synth_lone_osc(double fs, double secs, uint64_t seed, double t0, double dur,
                                    size_t *n_out)
{
    size_t n = (size_t)(fs * secs);
    double *xs = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n);
    rng r = {seed};
    synth_base(xs, n, 860, 0.5, &r);
    synth_osc(xs, n, fs, 52.9, 1.0, 0.0, t0, dur, 0.05, 0.0);
    synth_quantise(xs, q, n);
    free(xs);
    *n_out = n;
    return q;
}

static inline size_t run_det(torsio_detector *det, const float *x, size_t n, size_t nin, long chunk,
                             uint64_t seed, torsio_event *ev, size_t cap)
{
    rng r = {seed};
    size_t i = 0, ne = 0;
    while (i < n) {
        size_t c = n - i;
        if (chunk > 0 && (size_t)chunk < c)
            c = (size_t)chunk;
        if (chunk < 0) {
            size_t m = 1 + (size_t)(rng_next(&r) % (uint64_t)(-chunk));
            if (m < c)
                c = m;
        }
        size_t got = 0;
        torsio_detect_process(det, x + i * nin, c, ev + ne, cap - ne, &got);
        ne += got;
        i += c;
    }
    size_t got = 0;
    torsio_detect_flush(det, ev + ne, cap - ne, &got);
    return ne + got;
}

/* Equal values, NaN (unknown) equal to NaN. */
static inline int same_value(double a, double b) { return a == b || (isnan(a) && isnan(b)); }

static inline int events_equal(const torsio_event *a, const torsio_event *b)
{
    return a->id == b->id && a->kind == b->kind && a->phase == b->phase && a->start == b->start &&
           a->end == b->end && a->onset == b->onset && same_value(a->freq_hz, b->freq_hz) &&
           same_value(a->amp_A, b->amp_A) && same_value(a->axle_kNm, b->axle_kNm) &&
           same_value(a->zeta, b->zeta) && same_value(a->growth_per_s, b->growth_per_s) &&
           a->confidence == b->confidence && a->detail == b->detail;
}

/* Count RAISED events of a kind, optionally only those raised in [lo, hi) samples. */
static inline int count_raised(const torsio_event *ev, size_t n, int kind, int64_t lo, int64_t hi)
{
    int c = 0;
    for (size_t i = 0; i < n; i++)
        if (ev[i].phase == TORSIO_EV_RAISED && ev[i].kind == kind && ev[i].start >= lo &&
            ev[i].start < hi)
            c++;
    return c;
}

/* The time [s] of the first RAISED event of a kind starting at or after t0 [s] (fs the rate); -1
 * when there is none. */
static inline double first_raise_s(const torsio_event *ev, size_t n, int kind, double fs, double t0)
{
    for (size_t k = 0; k < n; k++)
        if (ev[k].phase == TORSIO_EV_RAISED && ev[k].kind == kind &&
            ev[k].start >= (int64_t)(t0 * fs))
            return (double)ev[k].start / fs;
    return -1.0;
}

/* A detector on the embedded drive with the limit given in A (lim_A), else the defaults; NULL
 * (the reason printed) when it cannot be created. */
static inline torsio_detector *det_at_limit(double lim_A)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.min_axle_kNm = 0.0;
    c.min_amp_A = lim_A;
    int err = 0;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d)
        fprintf(stderr, "create: %s\n", torsio_detect_strerror(err));
    return d;
}

/* The throughput benchmark's input (bench/detect_speed.c, tests/detector/simd.c): 860 A with
 * 0.5 A noise into s[0..n), a 0.5 A line sweeping 30 -> 100 Hz from 5 s to sweep_end, a 0.5 A
 * 53 Hz oscillation from osc_t for 2 s, and a commanded torque cycle from 1 s to ramps_end (-60 A
 * over 0.12 s, hold 0.06 s, +60 A, hold; ramps_end 0: none); quantised into nin interleaved
 * channels of x: i1q, then i1d = i1q - 1160 A and i1q* = 860 A. */
static inline void synth_speed_input(double *s, float *x, size_t n, double fs, int nin,
                                     double sweep_end, double osc_t, double ramps_end, rng *r)
{
    synth_base(s, n, 860, 0.5, r);
    synth_sweep(s, n, fs, 0.5, 30, 100, 5, sweep_end);
    synth_osc(s, n, fs, 53, 0.5, 0, osc_t, 2, 0.05, 0);
    for (double t = 1.0; t + 0.36 <= ramps_end; t += 0.36) {
        synth_ramp(s, n, fs, t, 0.12, -60.0);
        synth_ramp(s, n, fs, t + 0.18, 0.12, 60.0);
    }
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < nin; c++)
            x[i * (size_t)nin + (size_t)c] =
                c == 1 ? -300.0f + adc12(s[i]) - 860.0f : (c == 2 ? 860.0f : adc12(s[i]));
}

#endif
