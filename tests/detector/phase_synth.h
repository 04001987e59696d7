/* Synthesised phase currents of a field-oriented drive for the phase-transform tests: the
 * controller's i1d, i1q in the rotor-flux frame, rotated by the flux angle into the stator frame
 * (the current leads the flux in the direction of rotation), split into phases a, b, c, with
 * white noise per phase; and what the tests read back from the transform. Header only;
 * deterministic (own LCG). */
#ifndef TORSIO_TEST_PHASE_SYNTH_H
#define TORSIO_TEST_PHASE_SYNTH_H

#include "torsio/phase.h"

#include <complex.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

typedef struct psynth {
    uint64_t rng;
} psynth;

static inline double ps_urand(psynth *s)
{
    s->rng = s->rng * 6364136223846793005ull + 1442695040888963407ull;
    return ((double)(s->rng >> 11) + 0.5) / 9007199254740992.0;
}

static inline double ps_gauss(psynth *s)
{
    return sqrt(-2.0 * log(ps_urand(s))) * cos(2.0 * M_PI * ps_urand(s));
}

/* One frame: flux angle th [rad] (signed by the direction of rotation dir = +1/-1), currents id,
 * iq [A] in the flux frame, noise sigma [A rms] per phase; writes nphase floats to abc. */
static inline void ps_frame(psynth *s, double th, int dir, double id, double iq, double sigma,
                            int nphase, float *abc)
{
    double al = id * cos(th) - dir * iq * sin(th), be = id * sin(th) + dir * iq * cos(th);
    double ph[3] = {al, -0.5 * al + 0.5 * sqrt(3.0) * be, -0.5 * al - 0.5 * sqrt(3.0) * be};
    for (int j = 0; j < nphase; j++)
        abc[j] = (float)(ph[j] + (sigma > 0.0 ? sigma * ps_gauss(s) : 0.0));
}

/* The transform's i1q over n frames into iq (n) and its f1 into f1 (n, may be NULL). */
static inline void ps_phase_iq(torsio_phase *p, const float *abc, long n, float *iq, float *f1)
{
    float *dq = malloc((size_t)n * 2 * sizeof *dq);
    torsio_phase_process(p, abc, (size_t)n, dq, f1);
    for (long k = 0; k < n; k++)
        iq[k] = dq[2 * k + 1];
    free(dq);
}

/* Amplitude of x's content at m times the angle angle(ctx, k) [rad] over frames [a, b), its mean
 * removed: 2 |sum (x_k - mean) e^(-i m angle_k)| / (b - a). */
static inline double ps_angle_amp(const float *x, long a, long b, double m,
                                  double (*angle)(const void *ctx, long k), const void *ctx)
{
    double mean = 0.0;
    for (long k = a; k < b; k++)
        mean += x[k];
    mean /= (double)(b - a);
    double complex z = 0.0;
    for (long k = a; k < b; k++)
        z += (x[k] - mean) * cexp(-I * m * angle(ctx, k));
    return 2.0 * cabs(z) / (double)(b - a);
}

#endif
