/* The torsion decision's slip context opened by a fall of |i1q| the runaway cue holds
 * (detect/det_decide.c det_torsion_ctx, round 21): a fall faster than the demand ramp can command
 * and not back by half is a slip's, and the decision reads the band as in a slip before the slip
 * path has the evidence to flag it.
 *
 * 860 A in 0.5 A rms of noise at 5 kHz; at 3 s |i1q| falls by 300 A in 30 ms and stays down (a
 * torque cut the slip path does not flag), and the mode rings with it: 1.0 A at 53 Hz (5 x the
 * 0.19 A limit) for 0.2 s from the fall, twenty seeds (21500-21519). Outside the slip context the
 * blocks holding the fall are transients that hold the decisions, and the oscillation is nearly
 * over when the blocks are clean: main 14b43e9 flagged it in 6 of 20 seeds. In the fall's context
 * the transient blocks are measured over the transient's spectrum: 14 of 20, at 3.228 s; the fall
 * alone raises no torsion flag, and no run raises SLIP. */
#include "check.h"
#include "synth.h"

#define FS    5000.0
#define CAP   256
#define NSEED 20
#define LIM   0.19 /* [A]: the embedded drive's 5 kN m at its mode */

int main(void)
{
    torsio_detector *d = det_at_limit(LIM);
    if (!d)
        return 1;
    const size_t n = (size_t)(7 * FS);
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n);
    static torsio_event ev[CAP];
    int flagged = 0, fa = 0, slips = 0;
    for (int seed = 0; seed < NSEED; seed++) {
        for (int c = 0; c < 2; c++) { /* 0: the fall and the oscillation, 1: the fall alone */
            rng r = {21500u + (uint64_t)seed};
            synth_base(x, n, 860, 0.5, &r);
            synth_ramp(x, n, FS, 3.0, 0.03, -300.0);
            if (c == 0)
                synth_osc(x, n, FS, 53.0, 1.0, 0.0, 3.0, 0.2, 0.0, 0.7 * seed);
            synth_quantise(x, q, n);
            torsio_detect_reset(d);
            size_t ne = run_det(d, q, n, 1, 100, 0, ev, CAP);
            double ts = first_raise_s(ev, ne, TORSIO_EV_SLIP, FS, 0.0),
                   t = first_raise_s(ev, ne, TORSIO_EV_TORSION, FS, 0.0);
            printf("seed %d %s: slip raised at %.3f s, torsion first raised at %.3f s\n", seed,
                   c == 0 ? "fall + oscillation" : "fall alone", ts, t);
            slips += ts >= 0.0;
            if (c == 0)
                flagged += t >= 3.0 && t <= 3.7;
            else
                fa += count_raised(ev, ne, TORSIO_EV_TORSION, 0, (int64_t)n);
        }
    }
    CHECK(slips == 0,
          "SLIP raised in %d of %d runs (the test wants a fall the slip path does not flag)", slips,
          2 * NSEED);
    CHECK(flagged >= 12, "the 0.2 s oscillation with the fall flagged in %d of %d seeds (main: 6)",
          flagged, NSEED);
    CHECK(fa == 0, "%d torsion flags on the fall alone", fa);
    free(x);
    free(q);
    torsio_detect_destroy(d);
    return check_report();
}
