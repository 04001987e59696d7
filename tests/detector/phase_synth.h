/* Synthesised phase currents of a field-oriented drive for the phase-transform tests: the
 * controller's i1d, i1q in the rotor-flux frame, rotated by the flux angle into the stator frame
 * (the current leads the flux in the direction of rotation), split into phases a, b, c, with
 * white noise per phase. Header only; deterministic (own LCG). */
#ifndef TORSIO_TEST_PHASE_SYNTH_H
#define TORSIO_TEST_PHASE_SYNTH_H

#include <math.h>
#include <stdint.h>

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

#endif
