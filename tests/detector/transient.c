/* Torsion through broadband transients outside the slip context (detect/det_front.c, round 14):
 * a block whose guards show a transient is fitted by hinges (t - t_j)_+ beside its quadratic
 * trend, and the cleaned block replaces it when its guards and probes are back at the white
 * floor, so that an oscillation under a piecewise-linear current is no longer held.
 *
 * The embedded drive, 5 kHz, 860 A, 0.5 A rms of noise: from 2 s a commanded torque cycle of
 * piecewise-linear ramps (-60 A over 0.12 s, hold 0.06 s, +60 A over 0.12 s, hold 0.06 s; a
 * corner every 60-120 ms, so most blocks hold one), 2.4 s of it.
 *  - With 0.6 A at 53 Hz (3.2 x the 0.19 A limit) from 2.3 s for 0.35 s: torsion is raised
 *    while the oscillation lasts, its frequency within 0.5 Hz, in every seed (main 20a603a
 *    holds the blocks with a corner and raised at 2.656 s, after the oscillation, in all four
 *    seeds, three of them 1.2-12 Hz off).
 *  - The ramps alone raise no torsion flag.
 *  - No slip is raised (the cycle is a commanded one: the test is the hold outside a slip). */
#include "check.h"
#include "synth.h"

#define FS    5000.0
#define CAP   256
#define LIM   0.19 /* [A]: the embedded drive's 5 kN m at its mode */
#define T_OSC 2.3  /* [s] the oscillation from */
#define D_OSC 0.35 /* [s] for (the raise) */
#define D_FRQ                                                                                      \
    0.5 /* [s] for (the frequency: the issue's goal is 0.5 Hz on oscillations of >= 0.5 s) */

/* the commanded torque cycle: ramps of delta over rise, holds of hold, from t0 for dur */
static void cycle(double *x, size_t n, double t0, double dur)
{
    const double rise = 0.12, hold = 0.06, delta = 60.0;
    for (double t = t0; t + 2 * (rise + hold) <= t0 + dur + 1e-9; t += 2 * (rise + hold)) {
        synth_ramp(x, n, FS, t, rise, -delta);
        synth_ramp(x, n, FS, t + rise + hold, rise, delta);
    }
}

int main(void)
{
    torsio_detector *d = det_at_limit(LIM);
    if (!d)
        return 1;
    const size_t n = (size_t)(5 * FS);
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n);
    static torsio_event ev[CAP];
    const int NSEED = 4;
    int raised = 0, freq_ok = 0, quiet = 0, slips = 0;
    for (int seed = 0; seed < NSEED; seed++) {
        for (int osc = 0; osc < 3; osc++) { /* none, D_OSC (the raise), D_FRQ (the frequency) */
            rng r = {14500u + (uint64_t)seed};
            synth_base(x, n, 860, 0.5, &r);
            cycle(x, n, 2.0, 2.4);
            if (osc)
                synth_osc(x, n, FS, 53.0, 0.6, 0.0, T_OSC, osc == 1 ? D_OSC : D_FRQ, 0.0,
                          0.7 * seed);
            synth_quantise(x, q, n);
            torsio_detect_reset(d);
            size_t ne = run_det(d, q, n, 1, 50, 0, ev, CAP);
            int nt = count_raised(ev, ne, TORSIO_EV_TORSION, (int64_t)(2.3 * FS), (int64_t)n);
            int nt_all = count_raised(ev, ne, TORSIO_EV_TORSION, 0, (int64_t)n);
            slips += count_raised(ev, ne, TORSIO_EV_SLIP, 0, (int64_t)n);
            double f = NAN, t_r = NAN;
            for (size_t k = 0; k < ne; k++)
                if (ev[k].kind == TORSIO_EV_TORSION && ev[k].phase == TORSIO_EV_CLEARED &&
                    isnan(f)) {
                    f = ev[k].freq_hz;
                    t_r = (double)ev[k].start / FS;
                }
            printf("seed %d, %s: torsion raised %d (first at %.3f s, %.2f Hz)\n", seed,
                   osc == 0   ? "ramps alone"
                   : osc == 1 ? "0.35 s of 0.6 A at 53 Hz"
                              : "0.5 s of 0.6 A at 53 Hz",
                   nt_all, t_r, f);
            if (osc == 1) {
                raised += nt >= 1 && t_r <= T_OSC + D_OSC;
            } else if (osc == 2) {
                freq_ok += fabs(f - 53.0) <= 0.5;
            } else {
                quiet += nt_all == 0;
            }
        }
    }
    CHECK(raised == NSEED, "torsion raised within the oscillation in %d of %d seeds", raised,
          NSEED);
    CHECK(freq_ok == NSEED, "frequency within 0.5 Hz in %d of %d seeds", freq_ok, NSEED);
    CHECK(quiet == NSEED, "no torsion on the ramps alone in %d of %d seeds", quiet, NSEED);
    CHECK(slips == 0, "%d slip flags on a commanded cycle", slips);
    free(x);
    free(q);
    torsio_detect_destroy(d);
    return check_report();
}
