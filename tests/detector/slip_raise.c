/* The torsion raise within the slip context (detect/det_decide.c, round 13): once the amplitude
 * has been over the limit for min_duration, the test crossing its threshold raises the flag in
 * the block where it crosses, as outside the slip context; it is not delayed by min_duration of
 * further blocks with the test over its threshold.
 *
 * A slip's dip (-5 A in 70 ms at 3 s, which raises SLIP: the slip context for SLIP_CTX_S), then,
 * in clean blocks 0.6 s later, 0.55 A at 53 Hz (2.9 x the 0.19 A limit of the embedded drive)
 * in 1.5 A rms of noise, where the limit is under the noise per bin and the test is designed
 * for a tone of SNR 4 per block: the amplitude is over the limit a block or two before the
 * test crosses. The tracker is read every 10 samples; the flag must be raised by the read
 * after the block in which its statistic first reaches 1 (main a78e265 raised two hops, 88 ms,
 * later, when the count of blocks with both over their thresholds reached min_duration). */
#include "check.h"
#include "synth.h"

#define FS    5000.0
#define CAP   256
#define CHUNK 10
#define LIM   0.19 /* [A]: the embedded drive's 5 kN m at its mode */

int main(void)
{
    torsio_detector *d = det_at_limit(LIM);
    if (!d)
        return 1;
    const size_t n = (size_t)(6 * FS);
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n);
    static torsio_event ev[CAP];
    const int NSEED = 4;
    int slips = 0, on_cross = 0, raised = 0;
    for (int seed = 0; seed < NSEED; seed++) {
        rng r = {13500u + (uint64_t)seed};
        synth_base(x, n, 860, 2.0, &r);
        synth_ramp(x, n, FS, 3.0, 0.07, -5.0);
        synth_osc(x, n, FS, 53.0, 0.55, 0.0, 3.6, 1.4, 0.0, 0.9 * seed);
        synth_quantise(x, q, n);
        torsio_detect_reset(d);
        size_t ne = 0;
        int64_t t_due = -1, t_raise = -1, t_slip = -1;
        torsio_detect_track prev = {0};
        int over = 0; /* blocks in a row with the amplitude over the limit */
        for (size_t i = 0; i < n; i += CHUNK) {
            size_t got = 0, m = n - i < CHUNK ? n - i : CHUNK;
            torsio_detect_process(d, q + i, m, ev + ne, CAP - ne, &got);
            for (size_t k = ne; k < ne + got; k++) {
                if (ev[k].phase != TORSIO_EV_RAISED)
                    continue;
                if (ev[k].kind == TORSIO_EV_SLIP && t_slip < 0)
                    t_slip = ev[k].start;
                if (ev[k].kind == TORSIO_EV_TORSION && t_raise < 0 && ev[k].start >= 3.6 * FS)
                    t_raise = ev[k].start;
            }
            ne += got;
            torsio_detect_track tk;
            torsio_detect_get_track(d, &tk);
            /* a new block: the tracker's values change */
            if (tk.amp_A != prev.amp_A || tk.noise_A != prev.noise_A ||
                tk.torsion_stat != prev.torsion_stat) {
                over = tk.amp_A >= LIM ? over + 1 : 0;
                /* the block from which the amplitude has been over the limit for min_duration
                 * (0.1 s: 3 blocks of 44 ms hop) and the test is over its threshold */
                if (t_due < 0 && (double)(i + m) > 3.6 * FS && tk.torsion_stat >= 1.0 && over >= 3)
                    t_due = (int64_t)(i + m);
            }
            prev = tk;
        }
        int sl = t_slip >= 3.0 * FS && t_slip < 3.25 * FS;
        printf("seed %d: slip raised at %.3f s, amplitude over the limit for min_duration and the "
               "test over its threshold at %.3f s, torsion raised at %.3f s\n",
               seed, (double)t_slip / FS, (double)t_due / FS, (double)t_raise / FS);
        slips += sl;
        raised += t_raise >= 0;
        on_cross += t_raise >= 0 && t_due >= 0 && t_raise <= t_due;
    }
    CHECK(slips == NSEED, "the slip raised in %d of %d seeds", slips, NSEED);
    CHECK(raised == NSEED, "torsion raised in %d of %d seeds", raised, NSEED);
    CHECK(on_cross == NSEED, "raised in the first block with both over in %d of %d seeds", on_cross,
          NSEED);
    free(x);
    free(q);
    torsio_detect_destroy(d);
    return check_report();
}
