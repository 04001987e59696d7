/* Acceptance procedure on synthesised i1q, in the spirit of spandsp's dtmf_rx_tests: i1q of
 * 860 A DC, white noise, 12-bit quantisation over +-2048 A (docs/model.md §5), with wheelset
 * oscillations of 0.2-1.5 A (0.043 A per kN m x 5-35 kN m, docs/model.md §4) and the interference a
 * drive shows. Printed: detection probability against SNR, frequency tolerance across the band of
 * wear, growing/decaying oscillations, minimum duration; then the things that must raise nothing:
 * noise alone, a healthy randomly excited resonance, inverter lines sweeping through the band,
 * constant tones, commanded torque steps and ramps. A synthetic slip dip is flagged. Last, issue 7's
 * required behaviours across sample rates, at the library level (issue7_rates: ready within
 * 0.5 s, an oscillation from the first sample flagged within 1 s, held without a second raise
 * and cleared within 0.5 s, noise steps x8 raise nothing, an outlier changes no event after
 * 0.3 s, a NaN gap is held over and counted).
 *
 * SNR is the oscillation's power A^2/2 over the noise power (white + quantisation) in a 10 Hz band. */
#include "check.h"
#include "synth.h"
#include "torsio/modes.h"

#define FS  5000.0
#define CAP 128

static torsio_event ev[CAP];
static double *xs;
static float *qs;

static torsio_detector *make(double min_duration)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.min_duration = min_duration;
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d) {
        fprintf(stderr, "create: %s\n", torsio_detect_strerror(err));
        exit(1);
    }
    return d;
}

static size_t run(torsio_detector *d, size_t n)
{
    synth_quantise(xs, qs, n);
    torsio_detect_reset(d);
    return run_det(d, qs, n, 1, 4096, 0, ev, CAP);
}

static int64_t S(double t) { return (int64_t)(t * FS); }

/* first TORSION raised in [lo, hi) s, or NULL */
static const torsio_event *first_raised(size_t ne, int kind, double lo, double hi)
{
    for (size_t i = 0; i < ne; i++)
        if (ev[i].phase == TORSIO_EV_RAISED && ev[i].kind == kind && ev[i].start >= S(lo) &&
            ev[i].start < S(hi))
            return &ev[i];
    return NULL;
}

static const torsio_event *cleared_of(size_t ne, uint64_t id)
{
    for (size_t i = 0; i < ne; i++)
        if (ev[i].phase == TORSIO_EV_CLEARED && ev[i].id == id)
            return &ev[i];
    return NULL;
}

static int raised_any(size_t ne)
{
    int c = 0;
    for (size_t i = 0; i < ne; i++)
        c += ev[i].phase == TORSIO_EV_RAISED;
    return c;
}

/* ---- issue 7 across sample rates (library level, no CLI) ----
 * Rates a user's recorder or controller gives: 1, 2, 5, 12.8, 20, 25.6 and 48 kHz, and a 300 us
 * log (3333.3 Hz); the white noise density of 0.5 A rms at 5 kHz, 12-bit ADC, 860 A DC; the
 * default drive's mode and its 5 kN m limit through the linear model (torsio_modes_compute).
 * Tolerances, from the issue's text: ready (torsio_detect_warmup) within R7_READY; an oscillation
 * of 3x the limit from the first sample flagged within R7_FIRST, one from R7_READY within the
 * usual latency R7_LAT (detect.h: min_duration 0.1 s + 0.1-0.2 s, plus a hop); the flag raised
 * once (no gap, which would be a second raise) and cleared within R7_CLEAR of the end; noise
 * steps x8 raise nothing; an outlier changes no event more than R7_SETTLE after it; a NaN gap
 * inside an oscillation is held over (one raise, the GAP bit) and counted. */
#define R7_READY  0.5
#define R7_FIRST  1.0
#define R7_LAT    0.4
#define R7_CLEAR  0.5
#define R7_SETTLE 0.3

static torsio_detector *make_rate(double fs)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.sample_rate = fs;
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d) {
        fprintf(stderr, "create at %.1f Hz: %s\n", fs, torsio_detect_strerror(err));
        exit(1);
    }
    return d;
}

/* the torsion RAISED events of ev[0..ne) and the end of the first one's flag [s] */
static int torsion_raises(size_t ne, double fs, double *t_first, double *t_clear)
{
    int nr = 0;
    *t_first = *t_clear = NAN;
    for (size_t i = 0; i < ne; i++) {
        if (ev[i].kind != TORSIO_EV_TORSION)
            continue;
        if (ev[i].phase == TORSIO_EV_RAISED && nr++ == 0)
            *t_first = (double)ev[i].start / fs;
        if (ev[i].phase == TORSIO_EV_CLEARED && isfinite(*t_first) && !isfinite(*t_clear))
            *t_clear = (double)ev[i].end / fs;
    }
    return nr;
}

/* Events that start or end after t_s [samples] (RAISED: start, CLEARED: end), as (kind, phase,
 * time) triples, identical in both runs. */
static int same_after(const torsio_event *a, size_t na, const torsio_event *b, size_t nb,
                      int64_t t_s)
{
    size_t i = 0, j = 0;
    for (;;) {
        while (i < na && (a[i].phase == TORSIO_EV_RAISED ? a[i].start : a[i].end) <= t_s)
            i++;
        while (j < nb && (b[j].phase == TORSIO_EV_RAISED ? b[j].start : b[j].end) <= t_s)
            j++;
        if (i == na || j == nb)
            return i == na && j == nb;
        int64_t ta = a[i].phase == TORSIO_EV_RAISED ? a[i].start : a[i].end,
                tb = b[j].phase == TORSIO_EV_RAISED ? b[j].start : b[j].end;
        if (a[i].kind != b[j].kind || a[i].phase != b[j].phase || ta != tb)
            return 0;
        i++;
        j++;
    }
}

static torsio_event ev_ref[CAP];

static void issue7_rates(rng *r)
{
    torsio_drive dv;
    torsio_drive_default(&dv);
    torsio_op op;
    torsio_op_free(&op);
    op.electrical = 1;
    torsio_modes m;
    CHECK(torsio_modes_compute(&dv, &op, &m, NULL, 0) == 0 && m.iq_per_axle > 0, "modes");
    torsio_detect_config c0;
    torsio_detect_config_default(&c0);
    double lim = 1e3 * c0.min_axle_kNm * m.iq_per_axle; /* A */
    static const double rates[] = {1000.0,  2000.0,  5000.0,  10000.0 / 3.0,
                                   12800.0, 20000.0, 25600.0, 48000.0};
    printf("issue 7 across rates (limit %.3f A; 3x the limit at the mode; noise 0.5 A rms at "
           "5 kHz density)\n  rate Hz   warm-up s  first-sample: raised s  raises  cleared s  "
           "from %.1f s: latency s\n",
           lim, R7_READY);
    for (size_t k = 0; k < sizeof rates / sizeof rates[0]; k++) {
        double fs = rates[k], sg = 0.5 * sqrt(fs / 5000.0);
        torsio_detector *d = make_rate(fs);
        double lo, hi, fm;
        torsio_detect_band(d, &lo, &hi, &fm);
        double warm = (double)torsio_detect_warmup(d) / fs;
        CHECK(warm <= R7_READY, "%.1f Hz: warm-up %.3f s", fs, warm);
        /* from the first sample, 4 s, in a 6 s recording */
        size_t n = (size_t)(6 * fs);
        double *x = malloc(sizeof(double) * n);
        float *q = malloc(sizeof(float) * n);
        synth_base(x, n, 860, sg, r);
        synth_osc(x, n, fs, fm, 3 * lim, 0.0, 0.0, 4.0, 0.0, 6.28 * rng_unif(r));
        synth_quantise(x, q, n);
        size_t ne = run_det(d, q, n, 1, 4096, 0, ev, CAP);
        double t1, tc;
        int nr = torsion_raises(ne, fs, &t1, &tc);
        CHECK(nr == 1 && t1 <= R7_FIRST,
              "%.1f Hz: first-sample oscillation: %d raises, first %.3f s", fs, nr, t1);
        CHECK(tc > 4.0 - 1e-9 && tc <= 4.0 + R7_CLEAR, "%.1f Hz: cleared %.3f s (ends 4 s)", fs,
              tc);
        /* from R7_READY, 2 s */
        synth_base(x, n, 860, sg, r);
        synth_osc(x, n, fs, fm, 3 * lim, 0.0, R7_READY, 2.0, 0.0, 6.28 * rng_unif(r));
        synth_quantise(x, q, n);
        torsio_detect_reset(d);
        ne = run_det(d, q, n, 1, 4096, 0, ev, CAP);
        double u1, uc;
        int nu = torsion_raises(ne, fs, &u1, &uc);
        printf("  %8.1f  %9.3f  %21.3f  %6d  %9.3f  %8.3f\n", fs, warm, t1, nr, tc, u1 - R7_READY);
        CHECK(nu == 1 && u1 - R7_READY <= R7_LAT && u1 >= R7_READY - 0.1,
              "%.1f Hz: oscillation from %.1f s: %d raises, first %.3f s", fs, R7_READY, nu, u1);
        CHECK(uc <= R7_READY + 2.0 + R7_CLEAR, "%.1f Hz: cleared %.3f s", fs, uc);
        free(x);
        free(q);
        torsio_detect_destroy(d);
    }
    /* noise step x8 (0.5 -> 4 A rms at 5 kHz density) for 6 s, then back; outliers; a NaN gap:
     * at 2 kHz, 12.8 kHz and 48 kHz */
    static const double rr[] = {2000.0, 12800.0, 48000.0};
    for (size_t k = 0; k < sizeof rr / sizeof rr[0]; k++) {
        double fs = rr[k], sg = 0.5 * sqrt(fs / 5000.0);
        torsio_detector *d = make_rate(fs);
        double lo, hi, fm;
        torsio_detect_band(d, &lo, &hi, &fm);
        size_t n = (size_t)(14 * fs);
        double *x = malloc(sizeof(double) * n);
        float *q = malloc(sizeof(float) * n);
        synth_base(x, n, 860, sg, r);
        for (size_t i = (size_t)(4 * fs); i < (size_t)(10 * fs); i++)
            x[i] += sg * sqrt(63.0) * rng_gauss(r);
        synth_quantise(x, q, n);
        size_t ne = run_det(d, q, n, 1, 4096, 0, ev, CAP);
        printf("  %.1f Hz: noise step x8 4-10 s: %d flags\n", fs, raised_any(ne));
        CHECK(raised_any(ne) == 0, "%.1f Hz: noise step x8 raised %d", fs, raised_any(ne));
        /* one outlier at 7 s during a 3x oscillation 2-12 s (set after the ADC: a recorder with
         * a wider range), and alone in noise */
        synth_base(x, n, 860, sg, r);
        synth_osc(x, n, fs, fm, 3 * lim, 0.0, 2.0, 10.0, 0.0, 6.28 * rng_unif(r));
        synth_quantise(x, q, n);
        size_t g = (size_t)(7 * fs);
        torsio_detect_reset(d);
        size_t ne0 = run_det(d, q, n, 1, 4096, 0, ev_ref, CAP);
        static const float gl[] = {2047.0f, -2048.0f, 1e6f};
        for (size_t j = 0; j < sizeof gl / sizeof gl[0]; j++) {
            float keep = q[g];
            q[g] = gl[j];
            torsio_detect_reset(d);
            ne = run_det(d, q, n, 1, 4096, 0, ev, CAP);
            q[g] = keep;
            int same = same_after(ev_ref, ne0, ev, ne, (int64_t)g + (int64_t)(R7_SETTLE * fs));
            printf("  %.1f Hz: outlier %g A at 7 s in an oscillation: events after %.1f s %s\n", fs,
                   (double)gl[j], 7.0 + R7_SETTLE, same ? "unchanged" : "CHANGED");
            CHECK(same, "%.1f Hz: outlier %g changed the events after %.1f s", fs, (double)gl[j],
                  R7_SETTLE);
        }
        /* a 50 ms NaN gap at 7 s inside the same oscillation */
        for (size_t i = g; i < g + (size_t)(0.05 * fs); i++)
            q[i] = NAN;
        torsio_detect_reset(d);
        ne = run_det(d, q, n, 1, 4096, 0, ev, CAP);
        torsio_detect_input_stats st;
        torsio_detect_get_input_stats(d, &st);
        double t1, tc;
        int nr = torsion_raises(ne, fs, &t1, &tc);
        int gapbit = 0;
        for (size_t i = 0; i < ne; i++)
            if (ev[i].kind == TORSIO_EV_TORSION && ev[i].phase == TORSIO_EV_CLEARED)
                gapbit |= (ev[i].detail & TORSIO_EVD_GAP) != 0;
        printf("  %.1f Hz: 50 ms NaN gap at 7 s: %d raise(s), cleared %.3f s, gap bit %d, %llu "
               "gap(s)\n",
               fs, nr, tc, gapbit, (unsigned long long)st.gaps);
        CHECK(nr == 1 && tc > 12.0 - 1e-9 && tc <= 12.0 + R7_CLEAR && gapbit,
              "%.1f Hz: flag held over the NaN gap (%d raises, cleared %.3f s)", fs, nr, tc);
        CHECK(st.gaps == 1, "%.1f Hz: %llu gaps counted", fs, (unsigned long long)st.gaps);
        free(x);
        free(q);
        torsio_detect_destroy(d);
    }
}

int main(void)
{
    size_t nmax = (size_t)(120 * FS);
    xs = malloc(sizeof(double) * nmax);
    qs = malloc(sizeof(float) * nmax);
    torsio_detector *d = make(0.1);
    rng r = {2024};

    /* 1. detection probability against SNR. (a) 1 s oscillations of 0.3 A (7.9 kN m at 52.9 Hz,
     * above the 5 kN m limit) at random frequencies across the band of wear, noise raised from
     * the default 0.5 A (below it the 1 A quantiser is not dithered enough and the small signal
     * loses gain); (b) the default noise and the amplitude varied from below the limit up. */
    printf("detection probability vs SNR, 1 s bursts at 52.9-65.1 Hz, 25 trials each\n");
    printf("  A A    noise A rms  SNR dB  P_d    false  median latency ms\n");
    static const double tab[][2] = {{0.3, 0.5}, {0.3, 0.7},  {0.3, 1.0}, {0.3, 1.4},  {0.3, 2.0},
                                    {0.3, 2.8}, {0.15, 0.5}, {0.2, 0.5}, {0.25, 0.5}, {0.4, 0.5},
                                    {0.6, 0.5}, {1.0, 0.5},  {1.5, 0.5}};
    double pd_at[sizeof tab / sizeof tab[0]];
    for (size_t s = 0; s < sizeof tab / sizeof tab[0]; s++) {
        int hits = 0, fa = 0, trials = 25;
        double lat[25];
        int nl = 0;
        double a = tab[s][0], sg = tab[s][1];
        double snr = 10.0 * log10((a * a / 2.0) / ((sg * sg + 1.0 / 12.0) * 10.0 / (FS / 2.0)));
        for (int k = 0; k < trials; k++) {
            size_t n = (size_t)(8 * FS);
            int dbg = getenv("DET_DEBUG") != NULL;
            double f = 52.9 + (65.1 - 52.9) * rng_unif(&r);
            synth_base(xs, n, 860, sg, &r);
            synth_osc(xs, n, FS, f, a, 0.0, 5.0, 1.0, 0.03, 6.28 * rng_unif(&r));
            size_t ne = run(d, n);
            const torsio_event *e = first_raised(ne, TORSIO_EV_TORSION, 5.0, 6.2);
            if (e) {
                hits++;
                lat[nl++] = (double)(e->start - S(5.0)) / FS * 1e3;
            }
            int fak = raised_any(ne) - (e ? 1 : 0) -
                      (first_raised(ne, TORSIO_EV_WARNING, 5.0, 6.5) ? 1 : 0);
            fa += fak;
            for (size_t i = 0; dbg && fak && i < ne; i++)
                printf("    f %.2f: kind %d phase %d at %.3f\n", f, ev[i].kind, ev[i].phase,
                       (double)ev[i].start / FS);
        }
        for (int i = 0; i < nl; i++) /* sort latencies */
            for (int j = i + 1; j < nl; j++)
                if (lat[j] < lat[i]) {
                    double t = lat[i];
                    lat[i] = lat[j];
                    lat[j] = t;
                }
        pd_at[s] = (double)hits / trials;
        printf("  %.2f  %11.3f  %6.1f  %.2f  %5d  %8.0f\n", a, sqrt(sg * sg + 1.0 / 12.0), snr,
               pd_at[s], fa, nl ? lat[nl / 2] : -1.0);
        CHECK(fa == 0, "A %.2f noise %.2f: %d false alarms outside the burst", a, sg, fa);
    }
    CHECK(pd_at[0] >= 0.96, "P_d >= 0.96 at 0.3 A in the default noise (15.3 dB): %.2f", pd_at[0]);
    CHECK(pd_at[1] >= 0.96, "P_d >= 0.96 at 12.5 dB: %.2f", pd_at[1]);
    CHECK(pd_at[2] >= 0.8, "P_d >= 0.8 at 9.6 dB: %.2f", pd_at[2]);
    CHECK(pd_at[6] <= 0.04, "below the limit (0.15 A < 0.19 A) not flagged: %.2f", pd_at[6]);
    CHECK(pd_at[8] >= 0.88, "P_d >= 0.88 at 0.25 A (1.3 x the limit): %.2f", pd_at[8]);
    for (size_t s = 9; s < sizeof tab / sizeof tab[0]; s++)
        CHECK(pd_at[s] >= 0.96, "P_d >= 0.96 at %.2f A in the default noise: %.2f", tab[s][0],
              pd_at[s]);

    /* 2. frequency tolerance across the band of wear; out-of-band tones not flagged */
    printf(
        "frequency tolerance (A = 0.5 A, default noise 0.5 A + 12-bit)\n  f Hz   flagged  f_est\n");
    for (double f = 52.9; f <= 65.15; f += 12.2 / 8) {
        size_t n = (size_t)(8 * FS);
        synth_base(xs, n, 860, 0.5, &r);
        synth_osc(xs, n, FS, f, 0.5, 0.0, 5.0, 1.5, 0.03, 1.0);
        size_t ne = run(d, n);
        const torsio_event *e = first_raised(ne, TORSIO_EV_TORSION, 5.0, 6.6);
        const torsio_event *c = e ? cleared_of(ne, e->id) : NULL;
        double fe = c ? c->freq_hz : (e ? e->freq_hz : 0.0);
        printf("  %5.2f  %d        %.2f\n", f, e != NULL, fe);
        CHECK(e != NULL, "%.2f Hz flagged", f);
        CHECK(fabs(fe - f) < 0.6, "%.2f Hz estimated %.2f", f, fe);
        if (c) {
            double kNm = 0.5 / 0.043;
            CHECK(c->axle_kNm > 0.6 * kNm && c->axle_kNm < 1.6 * kNm, "axle torque %.1f kN m",
                  c->axle_kNm);
        }
    }
    for (double f = 25.0; f <= 120.0; f += 95.0 / 4) {
        if (f > 45 && f < 75)
            continue;
        size_t n = (size_t)(8 * FS);
        synth_base(xs, n, 860, 0.5, &r);
        synth_osc(xs, n, FS, f, 1.0, 0.0, 5.0, 1.5, 0.03, 1.0);
        size_t ne = run(d, n);
        printf("  %5.2f  %d        (out of band)\n", f, raised_any(ne) > 0);
        CHECK(raised_any(ne) == 0, "out-of-band %.1f Hz raised", f);
    }

    /* 3. growing and decaying oscillations */
    printf("growing / decaying (default noise)\n  g 1/s  A0 A   flagged  zeta_est  zeta_true\n");
    static const double gg[][2] = {{2.0, 0.05}, {4.0, 0.03},  {6.0, 0.02}, {-2.0, 1.5},
                                   {-4.0, 1.5}, {-30.0, 1.5}, {-60.0, 1.5}};
    for (size_t k = 0; k < sizeof gg / sizeof gg[0]; k++) {
        size_t n = (size_t)(9 * FS);
        double g = gg[k][0], a0 = gg[k][1], dur = g > 0 ? log(1.5 / a0) / g : 2.0;
        synth_base(xs, n, 860, 0.5, &r);
        synth_osc(xs, n, FS, 53.5, a0, g, 5.0, dur, 0.0, 0.0);
        size_t ne = run(d, n);
        const torsio_event *e = first_raised(ne, TORSIO_EV_TORSION, 5.0, 5.0 + dur + 0.3);
        const torsio_event *c = e ? cleared_of(ne, e->id) : NULL;
        double zt = -g / (2 * M_PI * 53.5), ze = c ? c->zeta : (e ? e->zeta : NAN);
        printf("  %5.0f  %.2f   %d        %8.4f  %8.4f\n", g, a0, e != NULL, ze, zt);
        if (g > -10.0) {
            CHECK(e != NULL, "g %.0f flagged", g);
            if (g > 0)
                CHECK(ze < 0.0, "growth seen as negative damping: %.4f", ze);
            else
                CHECK(ze > 0.5 * zt && ze < 2.0 * zt, "decay: zeta %.4f, true %.4f", ze, zt);
            if (g > 0 && g < 3) /* growth sustained over >= 0.5 s: self-excited */
                CHECK(count_raised(ev, ne, TORSIO_EV_SLIP, S(5.0), S(9.0)) >= 1,
                      "self-excitation is slip evidence (g %.0f)", g);
        } else {
            CHECK(e == NULL, "strongly damped ring (g %.0f, zeta %.3f) flagged", g, zt);
        }
    }

    /* 4. minimum duration */
    printf("minimum duration (A = 0.6 A)\n  min_dur s  burst s  flagged\n");
    static const double md[][3] = {{0.1, 0.03, 0}, {0.1, 0.06, 0}, {0.1, 0.4, 1}, {0.1, 1.0, 1},
                                   {0.5, 0.2, 0},  {0.5, 0.35, 0}, {0.5, 1.0, 1}, {0.5, 2.0, 1}};
    for (size_t k = 0; k < sizeof md / sizeof md[0]; k++) {
        torsio_detector *dm = make(md[k][0]);
        size_t n = (size_t)(9 * FS);
        synth_base(xs, n, 860, 0.5, &r);
        synth_osc(xs, n, FS, 55.0, 0.6, 0.0, 5.0, md[k][1], 0.0, 0.0);
        size_t ne = run(dm, n);
        int fl = first_raised(ne, TORSIO_EV_TORSION, 5.0, 9.0) != NULL;
        printf("  %9.2f  %7.2f  %d\n", md[k][0], md[k][1], fl);
        CHECK(fl == (int)md[k][2], "min_duration %.2f burst %.2f: flagged %d", md[k][0], md[k][1],
              fl);
        torsio_detect_destroy(dm);
    }

    /* 5. what must raise nothing */
    int total_fa = 0;
    printf("no flag expected:\n");
    /* noise alone: 10 min */
    for (int k = 0; k < 10; k++) {
        size_t n = (size_t)(60 * FS);
        synth_base(xs, n, 860, 0.5, &r);
        size_t ne = run(d, n);
        total_fa += raised_any(ne);
        CHECK(raised_any(ne) == 0, "noise alone run %d raised %d", k, raised_any(ne));
    }
    printf("  noise alone, 10 x 60 s: %d\n", total_fa);
    /* healthy randomly excited resonances whose envelope stays below the limit (0.19 A: an
     * envelope of rms r exceeds it with probability exp(-0.19^2 / (2 r^2)), 1e-3 at r = 0.05 A)
     * raise nothing; one whose envelope exceeds the limit most of the time is a torsional
     * oscillation by docs/model.md §7 whatever its damping, and is flagged */
    static const double hr[][3] = {
        {0.05, 0.04, 0}, {0.08, 0.05, 0}, {0.12, 0.05, 0}, {0.05, 0.03, 0}, {0.12, 0.4, 1}};
    for (size_t k = 0; k < sizeof hr / sizeof hr[0]; k++) {
        size_t n = (size_t)(60 * FS);
        synth_base(xs, n, 860, 0.5, &r);
        synth_resonance(xs, n, FS, 53.0, hr[k][0], hr[k][1], &r);
        size_t ne = run(d, n);
        int t = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(60)),
            w = count_raised(ev, ne, TORSIO_EV_WARNING, 0, S(60));
        printf("  resonance zeta %.2f rms %.2f A, 60 s: torsion %d warning %d\n", hr[k][0],
               hr[k][1], t, w);
        if (hr[k][2] == 0)
            CHECK(t == 0 && w == 0, "healthy resonance zeta %.2f rms %.2f flagged", hr[k][0],
                  hr[k][1]);
        else
            CHECK(t >= 1 && w == 0, "resonance over the limit (rms %.2f A) not flagged", hr[k][1]);
    }
    /* inverter lines sweeping through the band (6 f1 and 12 f1 of a speed ramp) */
    static const double sw[][4] = {{0.3, 30, 100, 10}, {1.5, 30, 100, 10}, {0.5, 100, 30, 5},
                                   {1.0, 35, 85, 3},   {0.8, 40, 80, 2},   {1.0, 30, 110, 20}};
    for (size_t k = 0; k < sizeof sw / sizeof sw[0]; k++) {
        double dur = fabs(sw[k][2] - sw[k][1]) / sw[k][3];
        size_t n = (size_t)((dur + 8) * FS);
        synth_base(xs, n, 860, 0.5, &r);
        synth_sweep(xs, n, FS, sw[k][0], sw[k][1], sw[k][2], 4.0, dur);
        synth_sweep(xs, n, FS, 0.5 * sw[k][0], 2 * sw[k][1], 2 * sw[k][2], 4.0, dur);
        size_t ne = run(d, n);
        printf("  line %.1f A %g->%g Hz at %g Hz/s (+ 2nd harmonic): %d\n", sw[k][0], sw[k][1],
               sw[k][2], sw[k][3], raised_any(ne));
        for (size_t i = 0; getenv("DET_DEBUG") && i < ne; i++)
            printf("    kind %d phase %d at %.3f f %.2f A %.3f\n", ev[i].kind, ev[i].phase,
                   (double)ev[i].start / FS, ev[i].freq_hz, ev[i].amp_A);
        CHECK(raised_any(ne) == 0, "sweeping line %zu raised %d", k, raised_any(ne));
    }
    /* constant tones, present throughout: a lone unexplained tone over the limit in the band
     * is flagged once, held without a gap, its CLEARED report (at flush) marked stationary;
     * the same tone listed in the config, or with its family member (f / 2: f1 and 2 f1 of a
     * sensor offset and gain mismatch) in the spectrum, is explained and raises nothing */
    static const double ct[][2] = {{0.5, 55.0}, {1.5, 60.0}, {1.0, 64.0}, {0.3, 52.9}};
    for (size_t k = 0; k < sizeof ct / sizeof ct[0]; k++) {
        size_t n = (size_t)(90 * FS);
        synth_base(xs, n, 860, 0.5, &r);
        synth_osc(xs, n, FS, ct[k][1], ct[k][0], 0.0, 0.0, 90.0, 0.0, 0.0);
        size_t ne = run(d, n);
        int t = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(90));
        const torsio_event *e = first_raised(ne, TORSIO_EV_TORSION, 0.0, 90.0);
        const torsio_event *c = e ? cleared_of(ne, e->id) : NULL;
        printf("  lone tone %.1f A at %.1f Hz, 90 s: torsion %d raised at %.2f s, cleared at "
               "%.2f s, stationary %d\n",
               ct[k][0], ct[k][1], t, e ? (double)e->start / FS : -1.0,
               c ? (double)c->end / FS : -1.0, c ? (c->detail & TORSIO_EVD_STATIONARY) != 0 : 0);
        CHECK(t == 1 && e && e->start < S(1.0), "lone tone %zu: %d raises", k, t);
        CHECK(c && c->end >= S(90.0) - 1 && (c->detail & TORSIO_EVD_STATIONARY),
              "lone tone %zu held to the end, marked stationary", k);
        /* configured */
        torsio_detect_config cc;
        torsio_detect_config_default(&cc);
        cc.n_lines = 1;
        cc.lines_hz[0] = ct[k][1];
        torsio_detector *dc = torsio_detect_create(&cc, NULL);
        ne = run(dc, n);
        printf("    listed in the config: %d\n", raised_any(ne));
        CHECK(raised_any(ne) == 0, "configured tone %zu raised %d", k, raised_any(ne));
        torsio_detect_destroy(dc);
        /* with its family member at f / 2 */
        synth_osc(xs, n, FS, 0.5 * ct[k][1], 2.0, 0.0, 0.0, 90.0, 0.0, 0.3);
        ne = run(d, n);
        printf("    with a 2 A line at f / 2: %d\n", raised_any(ne));
        CHECK(raised_any(ne) == 0, "tone %zu with its family raised %d", k, raised_any(ne));
    }
    /* commanded torque changes through the 150 Hz current loop: demand ramps (20 kN m/s motor
     * side), protection ramps (-50 / +5 kN m/s), steps of 5..300 A */
    {
        torsio_drive dv;
        torsio_drive_default(&dv);
        double k = torsio_drive_torque_const(&dv); /* N m per A */
        struct {
            const char *what;
            double t0, rise, delta;
        } cm[] = {
            {"demand ramp up 0->860 A", 3.0, 860.0 / (20e3 / k), 860.0},
            {"protection ramp down", 5.0, 500.0 / (50e3 / k), -500.0},
            {"protection ramp up", 6.0, 500.0 / (5e3 / k), 500.0},
            {"step -300 A", 8.0, 0.0, -300.0},
            {"step +50 A", 9.0, 0.0, 50.0},
            {"step -5 A", 10.0, 0.0, -5.0},
            {"step +20 A", 11.0, 0.0, 20.0},
            {"demand ramp down", 12.0, 400.0 / (20e3 / k), -400.0},
            {"short ramp -30 A in 50 ms", 13.5, 0.05, -30.0},
            {"slow ramp up 2 kN m/s", 14.2, 100.0 / (2e3 / k), 100.0},
            {"slow ramp down 1 kN m/s", 15.6, 60.0 / (1e3 / k), -60.0},
        };
        size_t n = (size_t)(18 * FS);
        for (size_t i = 0; i < n; i++)
            xs[i] = 100.0;
        for (size_t j = 0; j < sizeof cm / sizeof cm[0]; j++)
            synth_ramp(xs, n, FS, cm[j].t0, cm[j].rise, cm[j].delta);
        synth_loop(xs, n, FS, 150.0);
        for (size_t i = 0; i < n; i++)
            xs[i] += 0.5 * rng_gauss(&r);
        size_t ne = run(d, n);
        printf("  commanded ramps and steps (k = %.2f N m/A), 18 s: %d\n", k, raised_any(ne));
        for (size_t i = 0; i < ne; i++)
            if (ev[i].phase == TORSIO_EV_RAISED)
                printf("    raised kind %d at %.3f s\n", ev[i].kind, (double)ev[i].start / FS);
        CHECK(raised_any(ne) == 0, "commanded changes raised %d", raised_any(ne));
    }

    /* 5b. early warning: a lightly damped randomly excited mode (zeta 0.003, below the torsion
     * limit) raises WARNING; the tracked damping maps to the contact damping of the linear model
     * (positive for zeta above the free wheels' 0.008, negative below the zero crossing) */
    {
        static const double zw[] = {0.003, 0.05};
        for (int k = 0; k < 2; k++) {
            size_t n = (size_t)(40 * FS);
            synth_base(xs, n, 860, 0.5, &r);
            synth_resonance(xs, n, FS, 53.0, zw[k], 0.08, &r);
            synth_quantise(xs, qs, n);
            torsio_detect_reset(d);
            size_t ne = 0, got;
            double zsum = 0, dsum = 0;
            int zn = 0;
            for (size_t i = 0; i < n; i += 5000) {
                torsio_detect_process(d, qs + i, 5000, ev + ne, CAP - ne, &got);
                ne += got;
                torsio_detect_track tr;
                torsio_detect_get_track(d, &tr);
                if (i > (size_t)(10 * FS) && tr.zeta < 0.5) {
                    zsum += tr.zeta;
                    dsum += tr.contact_d;
                    zn++;
                }
            }
            torsio_detect_flush(d, ev + ne, CAP - ne, &got);
            ne += got;
            int w = count_raised(ev, ne, TORSIO_EV_WARNING, 0, S(40));
            printf("resonance zeta %.3f rms 0.08 A, 40 s: warning %d, mean tracked zeta %.4f, "
                   "contact damping %.0f N m s/rad\n",
                   zw[k], w, zn ? zsum / zn : NAN, zn ? dsum / zn : NAN);
            if (k == 0) {
                CHECK(w >= 1, "lightly damped mode: no early warning");
                CHECK(zn > 0 && zsum / zn < 0.012, "tracked zeta %.4f", zn ? zsum / zn : NAN);
            } else {
                CHECK(w == 0, "healthy mode warned");
                CHECK(zn == 0 || dsum / zn > 1000.0, "healthy: contact damping %.0f", dsum / zn);
            }
        }
    }

    /* 5c. other sample rates: the plan adapts (decimation factor, block, FFT length) */
    {
        static const double rates[] = {1000.0, 2000.0, 4800.0, 10000.0, 20000.0};
        for (size_t k = 0; k < sizeof rates / sizeof rates[0]; k++) {
            double fsr = rates[k];
            torsio_detect_config c;
            torsio_detect_config_default(&c);
            c.sample_rate = fsr;
            int err;
            torsio_detector *dr = torsio_detect_create(&c, &err);
            CHECK(dr != NULL, "rate %.0f: %s", fsr, torsio_detect_strerror(err));
            if (!dr)
                continue;
            size_t n = (size_t)(9 * fsr);
            double *x = malloc(sizeof(double) * n);
            float *q = malloc(sizeof(float) * n);
            /* the same white noise density as 0.5 A rms at 5 kHz */
            synth_base(x, n, 860, 0.5 * sqrt(fsr / 5000.0), &r);
            synth_osc(x, n, fsr, 58.0, 0.5, 0.0, 6.0, 1.5, 0.03, 0.0);
            synth_quantise(x, q, n);
            size_t ne = run_det(dr, q, n, 1, 1000, 0, ev, CAP);
            int hit = 0, other = 0;
            for (size_t i = 0; i < ne; i++) {
                if (ev[i].phase != TORSIO_EV_RAISED)
                    continue;
                double t = (double)ev[i].start / fsr;
                if (ev[i].kind == TORSIO_EV_TORSION && t >= 6.0 && t < 7.6)
                    hit = 1;
                else if (ev[i].kind != TORSIO_EV_WARNING)
                    other++;
            }
            printf("rate %6.0f Hz: state %zu B, burst flagged %d, other flags %d\n", fsr,
                   torsio_detect_state_bytes(dr), hit, other);
            CHECK(hit && other == 0, "rate %.0f: flagged %d, others %d", fsr, hit, other);
            free(x);
            free(q);
            torsio_detect_destroy(dr);
        }
    }

    /* 6. a synthetic slip dip: i1q falls 5 A within 70 ms (docs/model.md §4) and stays down */
    {
        int hits = 0;
        double lat_max = 0;
        for (int k = 0; k < 10; k++) {
            size_t n = (size_t)(8 * FS);
            synth_base(xs, n, 860, 0.5, &r);
            synth_ramp(xs, n, FS, 5.0, 0.05 + 0.005 * k, -5.0);
            size_t ne = run(d, n);
            const torsio_event *e = first_raised(ne, TORSIO_EV_SLIP, 5.0, 5.3);
            if (e) {
                hits++;
                double l = (double)(e->start - S(5.0)) / FS;
                if (l > lat_max)
                    lat_max = l;
            }
            CHECK(count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(8)) == 0, "slip dip raised torsion");
        }
        printf("synthetic slip dip (-5 A in 50-95 ms): %d/10 flagged, latency <= %.0f ms\n", hits,
               lat_max * 1e3);
        CHECK(hits == 10, "slip dips flagged %d/10", hits);
        CHECK(lat_max < 0.15, "slip latency %.3f s", lat_max);
    }
    torsio_detect_destroy(d);
    free(xs);
    free(qs);
    issue7_rates(&r);
    return check_report();
}
