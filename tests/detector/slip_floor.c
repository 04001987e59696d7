/* The torsion test's noise in a sloped block of the slip context (detect/det_decide.c, round
 * 15): the CUSUM weighs each bin's power against the same local floor the candidate's amplitude
 * is measured over (the transient's own spectrum at the bin, through the bins two resolutions
 * either side), not against the guards' power law, which a strong component below the band
 * puts far over the band's floor (a straight line in log-log from the lit lower guard to the
 * dark upper one).
 *
 * A slip's dip (-5 A in 70 ms at 3 s, which raises SLIP: the slip context), then an 8 A line
 * sweeping 20 -> 26 Hz from 3.2 s for 1.2 s (a slipping wheelset's stator-frequency line below
 * the band: the lower guard lit in every block), and within it 0.6 A at 51 Hz (3 x the 0.19 A
 * limit of the embedded drive, near the band's lower edge, where a candidate cannot stand clear
 * of both sides, so that every block with the guard lit is a transient one) for 0.6 s in 0.5 A
 * rms of noise. The torsion flag must be raised while the tone lasts: main dd5c7d4, which
 * weighed the bins of such a block against the guards' law, raised it in 0 of 4 seeds. The same
 * run without the tone raises no torsion flag. */
#include "check.h"
#include "synth.h"

#define FS  5000.0
#define NS  30000 /* 6 s */
#define CAP 256
#define LIM 0.19 /* [A]: the embedded drive's 5 kN m at its mode */

/* One run (tone 0: without the oscillation) in chunks of 37 frames: the slip raised in its
 * window into *sl, the torsion flags raised while the tone lasts into *tr, in all into *any */
static void one_run(torsio_detector *d, int seed, int tone, int *sl, int *tr, int *any)
{
    static double x[NS];
    static float q[NS];
    static torsio_event ev[CAP];
    rng r = {15500u + (uint64_t)seed};
    synth_base(x, NS, 860, 0.5, &r);
    synth_ramp(x, NS, FS, 3.0, 0.07, -5.0);
    synth_sweep(x, NS, FS, 8.0, 20.0, 26.0, 3.2, 1.2);
    if (tone)
        synth_osc(x, NS, FS, 51.0, 0.6, 0.0, 3.4, 0.6, 0.0, 0.9 * seed);
    synth_quantise(x, q, NS);
    torsio_detect_reset(d);
    size_t ne = run_det(d, q, NS, 1, 37, 1, ev, CAP);
    *sl = count_raised(ev, ne, TORSIO_EV_SLIP, (int64_t)(3.0 * FS), (int64_t)(3.25 * FS));
    *tr = count_raised(ev, ne, TORSIO_EV_TORSION, (int64_t)(3.4 * FS), (int64_t)(4.0 * FS));
    *any = count_raised(ev, ne, TORSIO_EV_TORSION, 0, NS);
}

int main(void)
{
    torsio_detector *d = det_at_limit(LIM);
    if (!d)
        return 1;
    const int NSEED = 4;
    int slips = 0, hit = 0, quiet = 0;
    for (int seed = 0; seed < NSEED; seed++)
        for (int tone = 0; tone < 2; tone++) {
            int sl, tr, any;
            one_run(d, seed, tone, &sl, &tr, &any);
            printf("seed %d, tone %d: slip raised %d, torsion raised %d while the tone lasts, %d "
                   "in all\n",
                   seed, tone, sl, tr, any);
            slips += sl > 0;
            if (tone)
                hit += tr > 0;
            else
                quiet += any == 0;
        }
    CHECK(slips == 2 * NSEED, "the slip raised in %d of %d runs", slips, 2 * NSEED);
    CHECK(hit == NSEED, "torsion raised while the tone lasts in %d of %d seeds", hit, NSEED);
    CHECK(quiet == NSEED, "no torsion flag without the tone in %d of %d seeds", quiet, NSEED);
    torsio_detect_destroy(d);
    return check_report();
}
