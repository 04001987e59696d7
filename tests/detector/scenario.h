/* A busy synthetic run shared by the chunking, reset/clone and allocation tests: noise, a demand
 * ramp, a slip-like dip, a growing oscillation that a protection-like ramp ends, a healthy
 * oscillation burst, a step, with i1q and (for the multi-input variant) i1d and i1q*. */
#ifndef TORSIO_DET_SCENARIO_H
#define TORSIO_DET_SCENARIO_H

#include "synth.h"

/* Frames of nin inputs (1: i1q; 3: i1q, i1d, i1q*), n = 20 s at 5 kHz. Caller frees. */
static inline float *busy_scenario(size_t *n_out, int nin, uint64_t seed)
{
    double fs = 5000;
    size_t n = (size_t)(20 * fs);
    double *q = malloc(sizeof(double) * n), *ref = malloc(sizeof(double) * n);
    double *dd = malloc(sizeof(double) * n);
    rng r = {seed};
    memset(ref, 0, sizeof(double) * n);
    for (size_t i = 0; i < n; i++)
        ref[i] = 600.0;
    synth_ramp(ref, n, fs, 2.0, 1.5, 260.0);   /* demand ramp */
    synth_ramp(ref, n, fs, 13.5, 0.2, -400.0); /* protection ramp down */
    synth_ramp(ref, n, fs, 14.0, 4.0, 300.0);  /* and up */
    synth_ramp(ref, n, fs, 18.0, 0.0, 30.0);   /* a step */
    memcpy(q, ref, sizeof(double) * n);
    synth_loop(q, n, fs, 150.0);
    for (size_t i = 0; i < n; i++)
        q[i] += 0.5 * rng_gauss(&r);
    synth_ramp(q, n, fs, 10.0, 0.08, -5.0);                     /* slip dip */
    synth_osc(q, n, fs, 52.9, 0.05, 3.0, 10.3, 1.4, 0.05, 0.3); /* self-excited */
    synth_osc(q, n, fs, 61.0, 0.6, -2.0, 16.0, 1.0, 0.0, 1.0);  /* decaying ring */
    for (size_t i = 0; i < n; i++)
        dd[i] = -300.0 + 0.5 * rng_gauss(&r);
    synth_ramp(dd, n, fs, 10.0, 0.08, 26.0);
    float *f = malloc(sizeof(float) * n * (size_t)nin);
    for (size_t i = 0; i < n; i++) {
        f[i * (size_t)nin] = adc12(q[i]);
        if (nin >= 3) {
            f[i * (size_t)nin + 1] = adc12(dd[i]);
            f[i * (size_t)nin + 2] = (float)ref[i];
        }
    }
    free(q);
    free(ref);
    free(dd);
    *n_out = n;
    return f;
}

#endif
