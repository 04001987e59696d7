/* Pick-up families whose other members lie outside the band (round 21, ctl21 eval tune), on
 * synthesised i1q (860 A DC, 12-bit ADC, 5 kHz; the default drive: band 50.0-68.5 Hz, limit
 * 0.19 A at 52.9 Hz):
 *  1. a stationary pick-up line in the band whose fundamental lies below it (33.4 Hz with
 *     66.8 Hz) or at a third of it (16.7 Hz with 50.1 Hz), present from the first sample,
 *     raises nothing, or one flag at start-up that ends once the family shows (base21: the
 *     50.1 Hz line raised at start-up and flagged for the whole record);
 *  2. an oscillation whose frequency is twice an unrelated pick-up line is flagged (base21
 *     explained it at once as the line's harmonic and missed it in 3 of 4 runs); the lone line
 *     beside the bank's lower guard bin still delays the raise (0.38-1.14 s against 0.21-0.26 s
 *     without it: every block a transient, as on base21);
 *  3. the in-band line without its fundamental is still flagged (a lone line);
 *  4. the same families on a veering drive's wide band (tests/drive_veer.h, 56-87 Hz), the
 *     fundamentals below it (28 + 56, 40 + 80, 25 + 75 Hz);
 *  5. an oscillation from the first sample beside a line near a third of its frequency that is
 *     no fundamental of it (still at 17.34 Hz, 0.9 Hz off; or sliding) is flagged throughout,
 *     in one flag (round 22: base22 explained it from the first frame, or cancelled its
 *     start-up flag once the average showed the line). */
#include "check.h"
#include "drive_veer.h"
#include "synth.h"

#define FS  5000.0
#define CAP 256

static torsio_event ev[CAP];

static size_t run(torsio_detector *d, const double *x, float *q, size_t n)
{
    synth_quantise(x, q, n);
    torsio_detect_reset(d);
    return run_det(d, q, n, 1, -3000, 7, ev, CAP);
}

/* seconds a torsion flag is up in the run, and the raises (*nr) */
static double up_time(size_t ne, int *nr)
{
    double up = 0.0;
    *nr = 0;
    for (size_t i = 0; i < ne; i++) {
        if (ev[i].kind != TORSIO_EV_TORSION)
            continue;
        *nr += ev[i].phase == TORSIO_EV_RAISED;
        if (ev[i].phase == TORSIO_EV_CLEARED)
            up += (double)(ev[i].end - ev[i].start) / FS;
    }
    return up;
}

/* the first torsion raise within [t0, t0 + 1.5) s at f +- 1.5 Hz: its latency [s] (NAN: none) */
static double osc_latency(size_t ne, double f, double t0)
{
    for (size_t i = 0; i < ne; i++) {
        if (ev[i].kind != TORSIO_EV_TORSION || ev[i].phase != TORSIO_EV_RAISED)
            continue;
        double t = (double)ev[i].start / FS;
        if (t >= t0 - 0.2 && t < t0 + 1.5 && fabs(ev[i].freq_hz - f) < 1.5)
            return t - t0 > 0.0 ? t - t0 : 0.0;
    }
    return NAN;
}

/* 16 s of a pick-up family from the first sample in noise [A rms]: fundamental f0 at 0.8 A
 * (none when lone) with its members at k1 f0 (0.35 A) and k2 f0 (0.15 A): 33.4 + 66.8 +
 * 100.2 Hz (fam 0), 16.7 + 50.1 + 83.5 Hz (fam 1); on the veering drive 28 + 56 (fam 2),
 * 40 + 80 (fam 3), 25 + 75 Hz (fam 4) */
static double family_run(torsio_detector *d, double *x, float *q, int seed, int fam, double noise,
                         int lone, int *nr)
{
    static const double f0s[5] = {33.4, 16.7, 28.0, 40.0, 25.0};
    static const int k1s[5] = {2, 3, 2, 2, 3}, k2s[5] = {3, 5, 4, 3, 5};
    const size_t n = (size_t)(16 * FS);
    const double f0 = f0s[fam];
    const int k1 = k1s[fam], k2 = k2s[fam];
    rng rs = {21500u + (uint64_t)seed};
    synth_base(x, n, 860, noise, &rs);
    if (!lone)
        synth_osc(x, n, FS, f0, 0.8, 0.0, 0.0, 16.0, 0.0, 0.3 * seed);
    synth_osc(x, n, FS, k1 * f0, 0.35, 0.0, 0.0, 16.0, 0.0, 1.1 + seed);
    synth_osc(x, n, FS, k2 * f0, 0.15, 0.0, 0.0, 16.0, 0.0, 2.0);
    size_t ne = run(d, x, q, n);
    double up = up_time(ne, nr);
    printf("   seed %d, %.1f Hz%s in %.1f A: %d raise(s), flag up %.2f s\n", seed, k1 * f0,
           lone ? " alone" : " with its fundamental", noise, *nr, up);
    return up;
}

/* 12 s: a 0.8 A pick-up line at fp from the first sample (pick 1) or none, and an oscillation
 * of 0.6 A (3 x the limit) at 2 fp from t0 for 2 s; its latency [s] */
static double double_run(torsio_detector *d, double *x, float *q, int seed, double fp, int pick,
                         double t0)
{
    const size_t n = (size_t)(12 * FS);
    rng rs = {21600u + (uint64_t)seed};
    synth_base(x, n, 860, 1.0, &rs);
    if (pick)
        synth_osc(x, n, FS, fp, 0.8, 0.0, 0.0, 12.0, 0.0, 0.7);
    synth_osc(x, n, FS, 2.0 * fp, 0.6, 0.0, t0, 2.0, 0.1, 0.2 * seed);
    size_t ne = run(d, x, q, n);
    double lat = osc_latency(ne, 2.0 * fp, t0);
    printf("   seed %d, %soscillation at %.1f Hz from %.1f s: latency %.3f s\n", seed,
           pick ? "pick-up + " : "", 2.0 * fp, t0, lat);
    return lat;
}

/* 8 s: an oscillation of 0.57 A (3 x the limit) at 52.9 Hz from the first sample for 4 s, with
 * a 0.8 A line near a third of it that is no fundamental of it: still at 17.34 Hz (3 x 17.34 =
 * 52.02 Hz, within a frame peak's family tolerance; kind 0) or sliding 18.2 -> 17.0 Hz over the
 * record (kind 1, as a PLL's start-up leaves in --phases i1q); the longest gap of the
 * oscillation's torsion flags within it [s] (4: never flagged), their raises (*nr) and the time
 * they were up (*cov) [s] */
static double third_run(torsio_detector *d, double *x, float *q, int seed, int kind, int *nr,
                        double *cov)
{
    const size_t n = (size_t)(8 * FS);
    rng rs = {21700u + (uint64_t)seed};
    synth_base(x, n, 860, 0.5, &rs);
    synth_osc(x, n, FS, 52.9, 0.57, 0.0, 0.0, 4.0, 0.0, 0.4 * seed);
    double ph = 1.3 * seed;
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS, f = kind ? 18.2 - 0.15 * t : 17.34;
        ph += 2.0 * M_PI * f / FS;
        x[i] += 0.8 * sin(ph);
    }
    size_t ne = run(d, x, q, n);
    double covered = 0.0, last = 0.0, gap = 0.0;
    *nr = 0;
    for (size_t i = 0; i < ne; i++) {
        if (ev[i].kind != TORSIO_EV_TORSION || ev[i].phase != TORSIO_EV_CLEARED ||
            fabs(ev[i].freq_hz - 52.9) > 1.5 || (double)ev[i].start / FS > 4.0)
            continue;
        double t0 = (double)ev[i].start / FS, t1 = (double)ev[i].end / FS;
        if (*nr > 0 && t0 - last > gap)
            gap = t0 - last;
        last = t1 > last ? t1 : last;
        covered += t1 - t0;
        ++*nr;
    }
    if (*nr == 0)
        gap = 4.0;
    *cov = covered;
    printf("   seed %d, oscillation from the first sample beside a %s line: %d flag(s), %.2f s "
           "flagged, longest gap %.2f s\n",
           seed, kind ? "sliding 18.2 -> 17.0 Hz" : "17.34 Hz", *nr, covered, gap);
    return gap;
}

int main(void)
{
    const size_t n = (size_t)(16 * FS);
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    int err = 0;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d || !x || !q) {
        fprintf(stderr, "create: %s\n", torsio_detect_strerror(err));
        return 1;
    }

    printf("1. a pick-up family from the first sample, the in-band member's fundamental below\n");
    {
        double up = 0.0;
        int nr, raises = 0;
        for (int seed = 0; seed < 4; seed++)
            for (int fam = 0; fam < 2; fam++) {
                up += family_run(d, x, q, seed, fam, seed & 1 ? 1.5 : 0.5, 0, &nr);
                raises += nr;
            }
        /* base21: 4 raises, up 61.2 s (the 50.1 Hz line for the whole record); now 2, 1.1 s */
        CHECK(up < 8.0 && raises <= 4, "a pick-up family: %d raise(s), up %.2f s of 128", raises,
              up);
    }

    printf("2. an oscillation at twice an unrelated pick-up line\n");
    {
        double lat0 = 0.0, lat1 = 0.0;
        int miss = 0;
        for (int seed = 0; seed < 4; seed++) {
            const double fp = seed & 1 ? 27.0 : 29.0, t0 = 4.0 + seed;
            double a = double_run(d, x, q, seed, fp, 0, t0);
            double b = double_run(d, x, q, seed, fp, 1, t0);
            miss += !(b == b);
            lat0 += a;
            lat1 += b == b ? b : 1.5;
        }
        /* base21: 3 of 4 missed; now none (0.86, 0.38, 1.14, 0.94 s against 0.24, 0.21, 0.26,
         * 0.23 s alone: the lone line beside the lower guard bin, 29 or 27 Hz against 31 Hz,
         * marks every block a transient, as on base21 with the line alone) */
        CHECK(miss == 0 && lat1 < 4.0,
              "an oscillation at twice a pick-up line: %d of 4 missed, latency %.3f s against "
              "%.3f s without the line",
              miss, lat1, lat0);
    }

    printf("5. an oscillation from the first sample, a line near a third of it\n");
    {
        double gap = 0.0, cov_min = 8.0, cov;
        int nr, flags = 0;
        for (int seed = 0; seed < 3; seed++)
            for (int kind = 0; kind < 2; kind++) {
                double g = third_run(d, x, q, seed, kind, &nr, &cov);
                gap = g > gap ? g : gap;
                cov_min = cov < cov_min ? cov : cov_min;
                flags += nr;
            }
        /* base22 (fam21's frame test at f / 3 and start-up flags re-judged by any member):
         * 8 flags, one oscillation never flagged (explained from the first frame as 3 x
         * 17.34 Hz), the others flagged 1.06-2.07 s of 4 or broken for up to 0.88 s; now one
         * flag each, 3.65-3.70 s */
        CHECK(gap < 0.3 && flags <= 6 && cov_min > 3.0,
              "an oscillation from the start beside a line near a third of it: %d flag(s) in 6 "
              "runs, longest gap %.2f s, shortest flagged %.2f s of 4",
              flags, gap, cov_min);
    }

    printf("3. the in-band line without its fundamental\n");
    {
        double up = 0.0;
        int nr;
        for (int fam = 0; fam < 2; fam++)
            up += family_run(d, x, q, 0, fam, 0.5, 1, &nr);
        CHECK(up > 24.0, "a lone in-band line flagged only %.2f s of 32", up);
    }
    torsio_detect_destroy(d);

    printf("4. pick-up families below a veering drive's wide band\n");
    {
        static torsio_drive veer; /* the config points at it */
        drive_veer(0.0, &veer);
        c.drive = &veer;
        d = torsio_detect_create(&c, &err);
        if (!d) {
            fprintf(stderr, "create: %s\n", torsio_detect_strerror(err));
            return 1;
        }
        double lo, hi, fm, up = 0.0, lone = 0.0;
        torsio_detect_band(d, &lo, &hi, &fm);
        printf("   band %.1f-%.1f Hz, mode %.1f Hz\n", lo, hi, fm);
        int nr, raises = 0;
        for (int seed = 0; seed < 2; seed++)
            for (int fam = 2; fam < 5; fam++) {
                up += family_run(d, x, q, seed, fam, seed & 1 ? 1.5 : 0.5, 0, &nr);
                raises += nr;
            }
        /* (not 56 Hz alone: at the band's edge, a stationary line there is cancelled as one just
         * outside the band) */
        for (int fam = 3; fam < 5; fam++)
            lone += family_run(d, x, q, 0, fam, 0.5, 1, &nr);
        CHECK(up < 6.0, "pick-up families on the veering drive: %d raise(s), up %.2f s of 96",
              raises, up);
        CHECK(lone > 24.0, "a lone line in the veering drive's band flagged only %.2f s of 32",
              lone);
    }
    torsio_detect_destroy(d);
    free(x);
    free(q);
    return check_report();
}
