/* The block's noise from its out-of-band probes when lines stand in them, within the slip context
 * (detect/det_front.c block_noise, round 20): a probe over LINE_K x the white floor in its block
 * holds a line and is left out of the probes' median the test's noise is taken from.
 *
 * 860 A in 0.5 A rms of noise with four stationary lines of LINE_A on four of the embedded
 * drive's eight probes at 5 kHz (21, 92, 158 and 175 Hz: pick-ups and inverter lines outside the
 * band); a slip's dip (-5 A in 70 ms at 3 s, which raises SLIP: the slip context), then 0.5 A at
 * 53 Hz (2.6 x the 0.19 A limit) from 3.6 s for 1 s. With the lines in half the probes the
 * probes' median is a line's power: the test's noise per bin rose 3-10 x over the white floor,
 * and the oscillation in the slip context was flagged late (main a084581: seeds 0, 1 and 2 at
 * 3.976, 3.888 and 4.064 s). Without the lines' probes it is flagged at 3.800, 3.756 and 3.800 s,
 * as without the lines; the lines and the dip alone raise no torsion flag. */
#include "check.h"
#include "synth.h"

#define FS  5000.0
#define CAP 256
#ifndef LINE_A
#define LINE_A 0.3 /* [A] */
#endif
#define LIM 0.19 /* [A]: the embedded drive's 5 kN m at its mode */

int main(void)
{
    torsio_detector *d = det_at_limit(LIM);
    if (!d)
        return 1;
    const size_t n = (size_t)(6 * FS);
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n);
    static torsio_event ev[CAP];
    static const double lf[4] = {21.0, 92.0, 158.0, 175.0};
    const int NSEED = 3;
    int fast = 0, fa = 0, slips = 0;
    for (int seed = 0; seed < NSEED; seed++) {
        for (int c = 0; c < 2; c++) { /* 0: lines + dip + tone, 1: lines + dip alone */
            rng r = {20500u + (uint64_t)seed};
            synth_base(x, n, 860, 0.5, &r);
            for (int l = 0; l < 4; l++) {
                const double ph = 6.283185307179586 * rng_unif(&r);
                for (size_t i = 0; i < n; i++)
                    x[i] += LINE_A * sin(6.283185307179586 * lf[l] * (double)i / FS + ph);
            }
            synth_ramp(x, n, FS, 3.0, 0.07, -5.0);
            if (c == 0)
                synth_osc(x, n, FS, 53.0, 0.5, 0.0, 3.6, 1.0, 0.0, 0.7 * seed);
            synth_quantise(x, q, n);
            torsio_detect_reset(d);
            size_t ne = run_det(d, q, n, 1, 100, 0, ev, CAP);
            double ts = first_raise_s(ev, ne, TORSIO_EV_SLIP, FS, 2.9);
            double t = first_raise_s(ev, ne, TORSIO_EV_TORSION, FS, 3.5);
            printf("seed %d %s: slip raised at %.3f s, torsion first raised at %.3f s\n", seed,
                   c == 0 ? "lines + dip + tone" : "lines + dip alone", ts, t);
            slips += ts >= 3.0 && ts < 3.6;
            if (c == 0)
                fast += t >= 3.6 && t <= 3.95;
            else
                fa += count_raised(ev, ne, TORSIO_EV_TORSION, 0, (int64_t)n);
        }
    }
    CHECK(slips == 2 * NSEED, "the dip raised SLIP before the tone in %d of %d runs", slips,
          2 * NSEED);
    CHECK(fast == NSEED,
          "with lines in half the probes the tone in the slip context flagged within 0.35 s in "
          "%d of %d seeds",
          fast, NSEED);
    CHECK(fa == 0, "%d torsion flags on the lines and the dip alone", fa);
    free(x);
    free(q);
    torsio_detect_destroy(d);
    return check_report();
}
