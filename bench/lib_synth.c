/* `torsio bench synth`: the detector's acceptance procedure (tests/detector/acceptance.c, in the
 * spirit of spandsp's dtmf_rx_tests) as a benchmark table, one column per detector, so that a
 * regression shows as a changed row rather than only a failed test. The signals come from the
 * tests' own generators (tests/detector/synth.h: DC, white noise, 12-bit ADC, bursts, ramps,
 * sweeping lines, resonances); noise steps and glitches are built here from the same primitives.
 * The baselines' thresholds are set as in the accuracy benchmark: from their up-crossing rate on
 * nominal signal (here ten minutes of noise alone, which favours them) at the false-alarm budget,
 * never below the torsion limit (5 kN m through the linear model). */
#include "bench_internal.h"
#include "detector/synth.h"
#include "torsio/modes.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SFS    5000.0
#define TRIALS 12
#define SNDET  3 /* torsio, bandpass, stft */

static const int sdet[SNDET] = {BENCH_DET_TORSIO, BENCH_DET_BANDPASS, BENCH_DET_STFT};

typedef struct sctx {
    int sel[SNDET];
    double th[SNDET]; /* baseline thresholds [A] */
    double lim_A;     /* the torsion limit in i1q [A] */
    double band[3];
    double iq_per_axle; /* [A per N m] */
    double *x;
    float *q, *st, *held, *fq;
    size_t cap;
} sctx;

/* the detector's flags over q[n] at rate fs */
static int flags_of(sctx *c, int k, const float *q, int64_t n, double fs, bench_flags *out)
{
    out->n = 0;
    if (sdet[k] == BENCH_DET_TORSIO) {
        bench_trace bt;
        memset(&bt, 0, sizeof bt);
        bt.fs = fs;
        bt.n = n;
        bt.iq = q;
        torsio_drive_default(&bt.drive);
        bt.det_drive = bt.drive;
        char msg[256];
        return bench_run_torsio(&bt, 0, 0.1, out, NULL, msg, sizeof msg);
    }
    int64_t hold = (int64_t)llround(0.1 * fs);
    int rc = sdet[k] == BENCH_DET_BANDPASS
                 ? torsio_bench_bandpass_env(q, n, fs, c->band[0], c->band[1], 0.05, c->st)
                 : torsio_bench_stft_peak(q, n, fs, 40.0, 80.0, 0.4, 0.05, c->st, c->fq);
    if (rc != 0)
        return -1;
    torsio_bench_hold_min(c->st, n, hold, c->held);
    torsio_bench_flag tmp[512];
    int nf = torsio_bench_flags_from(c->held, c->st, sdet[k] == BENCH_DET_STFT ? c->fq : NULL, n,
                                     hold, c->th[k], TORSIO_BENCH_TORSION, tmp, 512, NULL);
    for (int i = 0; i < nf; i++) {
        tmp[i].axle_kNm = tmp[i].amp_A / c->iq_per_axle / 1e3;
        if (bench_flags_push(out, &tmp[i]) != 0)
            return -1;
    }
    return 0;
}

/* outcome of one row for one detector */
typedef struct cell {
    int trials, hits, false_flags;
    int other; /* flags of the other kind where one kind is expected (e.g. slip evidence) */
    double lat[64];
    int nlat;
    double ferr_sum;
    int nferr;
    double cover;   /* sustained case: fraction of the oscillation under a raised flag */
    double gap_max; /* longest stretch from the first raise to the oscillation's end that no flag
                       of the expected kind covers [s], over the trials */
    double clr_max; /* latest clear after the oscillation's end [s], over the trials */
    int reraised;   /* further flags of the expected kind raised during the oscillation */
    int line_flags, line_unmarked; /* flags at a flagged line's frequency (f_ok), and those of
                                      them not marked unexplained */
    int lone; /* a lone-tone row (score_lone): trials that met its expectation; */
    int lone_unmarked, lone_late, lone_dropped; /* trials whose flag at the tone was not marked
                                                   unexplained / late / not held to the end */
} cell;

/* A flag at a stationary line's own frequency, where the line is over the limit and nothing
 * explains it, is what issue 7 asks for ("unexplained"): such flags (within LINE_HZ of the row's
 * f_ok) are neither hits nor false flags. LINE_HZ is about one Goertzel block resolution. */
#define LINE_HZ 1.5

/* Score flags against an expected torsion (or slip) interval [t0, t1) s (t1 <= t0: none
 * expected): a hit is a flag of that kind raised in [t0, t1 + 0.5] (at f_true within LINE_HZ
 * where a flagged line may hold the flag at f_ok); further flags of that kind raised in the same
 * window are re-raises; every other torsion or slip flag is a false flag, except flags at f_ok.
 * Cover, gap and clear come from the union of the flags of that kind over [t0, t1]. */
static void score(cell *ce, const bench_flags *f, double fs, int kind, double t0, double t1,
                  double f_true, double f_ok)
{
    int hit = 0;
    double first = NAN, cur = NAN, cov = 0.0, gap = 0.0, clr = -INFINITY;
    ce->trials++;
    for (int i = 0; i < f->n; i++) { /* flags come in order of their start */
        const torsio_bench_flag *x = &f->v[i];
        double t = (double)x->start / fs, te = x->end < 0 ? t1 : (double)x->end / fs;
        int at_line =
            isfinite(f_ok) && x->kind == TORSIO_BENCH_TORSION && fabs(x->freq_hz - f_ok) <= LINE_HZ;
        int at_true = !isfinite(f_ok) || fabs(x->freq_hz - f_true) <= LINE_HZ;
        if (t1 > t0 && x->kind == kind && t >= t0 && t <= t1 + 0.5 && at_true) {
            if (!hit) {
                hit = 1;
                if (ce->nlat < 64)
                    ce->lat[ce->nlat++] = t - t0;
                if (isfinite(f_true) && isfinite(x->freq_hz) && x->freq_hz > 0) {
                    ce->ferr_sum += fabs(x->freq_hz - f_true);
                    ce->nferr++;
                }
                first = cur = t;
            } else if (t < t1) {
                ce->reraised++;
            }
            if (t > cur)
                gap = fmax(gap, fmin(t, t1) - cur);
            if (te > cur) {
                cov += fmax(0.0, fmin(te, t1) - fmax(cur, t0));
                cur = te;
            }
            if (t <= t1)
                clr = fmax(clr, te - t1);
            continue;
        }
        if (at_line) {
            /* issue 7: the flag of a lone line says it is unexplained */
            ce->line_flags++;
            ce->line_unmarked += !bench_flag_unexplained(f, i);
            continue;
        }
        if (t1 > t0 && x->kind != kind)
            ce->other++;
        else
            ce->false_flags++;
    }
    if (hit) {
        if (cur < t1)
            gap = fmax(gap, t1 - cur);
        ce->gap_max = fmax(ce->gap_max, gap);
        ce->clr_max = fmax(ce->clr_max, clr);
        ce->cover += cov / (t1 - fmax(t0, first < t0 ? first : t0));
    }
    ce->hits += hit;
}

/* A lone stationary tone over the limit, present from the first sample, that nothing explains
 * (issue 7: "flagged (a protection errs on the safe side), its event saying it is unexplained"):
 * a trial meets the row's expectation when it gives exactly one flag, a torsion flag at the tone
 * (within LINE_HZ), raised within LONE_BY of the start (an oscillation present from the first
 * sample is flagged within 1 s), marked unexplained (TORSIO_EVD_UNEXPLAINED) and still up at the
 * end of the recording (the tone never stops). Every other flag is a false flag. */
#define LONE_BY 1.0
static void score_lone(cell *ce, const bench_flags *f, double fs, double f_tone, double t_end)
{
    int ok = 0, n_at = 0;
    ce->trials++;
    for (int i = 0; i < f->n; i++) {
        const torsio_bench_flag *x = &f->v[i];
        double t = (double)x->start / fs;
        int at = x->kind == TORSIO_BENCH_TORSION && fabs(x->freq_hz - f_tone) <= LINE_HZ;
        if (at && n_at++ == 0) {
            if (ce->nlat < 64)
                ce->lat[ce->nlat++] = t;
            ce->ferr_sum += fabs(x->freq_hz - f_tone);
            ce->nferr++;
            /* cleared at the end of the stream (the flush) or later than t_end - 0.5 s */
            double te = x->end < 0 ? t_end : (double)x->end / fs;
            int mark = bench_flag_unexplained(f, i), held = te >= t_end - 0.5;
            ce->lone_unmarked += !mark;
            ce->lone_late += t > LONE_BY;
            ce->lone_dropped += !held;
            ok = t <= LONE_BY && mark && held;
            continue;
        }
        ce->false_flags++;
    }
    ce->hits += n_at > 0;
    ce->lone += ok && n_at == 1 && f->n == 1;
}

static int ensure(sctx *c, size_t n)
{
    if (n <= c->cap)
        return 0;
    free(c->x);
    free(c->q);
    free(c->st);
    free(c->held);
    free(c->fq);
    c->x = malloc(sizeof(double) * n);
    c->q = malloc(sizeof(float) * n);
    c->st = malloc(sizeof(float) * n);
    c->held = malloc(sizeof(float) * n);
    c->fq = malloc(sizeof(float) * n);
    c->cap = n;
    return c->x && c->q && c->st && c->held && c->fq ? 0 : -1;
}

typedef struct row {
    char what[96];
    char expect[32];
    cell ce[SNDET];
} row;

/* a row's case: fill c->x (n samples at fs), say what is expected */
typedef struct scase {
    int kind;         /* TORSIO_BENCH_TORSION / SLIP expected, or -1: nothing expected */
    double t0, t1, f; /* expected interval [s], frequency [Hz] (NaN: none) */
    double f_ok;      /* a flagged line's frequency [Hz] (0: none; see LINE_HZ) */
    int lone;         /* 1: a lone unexplained tone at f from 0 to t1 (score_lone) */
    size_t spike_at;  /* one sample replaced after the ADC by spike_A (0: none): values beyond */
    float spike_A;    /* the 12-bit ADC's range, as a recorder with a wider range gives them */
} scase;

static int run_row(sctx *c, row *r, size_t n, double fs, const scase *sc)
{
    synth_quantise(c->x, c->q, n);
    if (sc->spike_at > 0 && sc->spike_at < n)
        c->q[sc->spike_at] = sc->spike_A;
    for (int k = 0; k < SNDET; k++) {
        if (!c->sel[k])
            continue;
        bench_flags f = {0};
        if (flags_of(c, k, c->q, (int64_t)n, fs, &f) != 0) {
            bench_flags_free(&f);
            return -1;
        }
        if (sc->lone)
            score_lone(&r->ce[k], &f, fs, sc->f, sc->t1);
        else
            score(&r->ce[k], &f, fs, sc->kind < 0 ? TORSIO_BENCH_TORSION : sc->kind, sc->t0,
                  sc->kind < 0 ? sc->t0 : sc->t1, sc->f, sc->f_ok > 0 ? sc->f_ok : NAN);
        bench_flags_free(&f);
    }
    return 0;
}

static int dcmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void cell_text(const cell *ce, int expect_hit, char *o, size_t n)
{
    double lat[64];
    memcpy(lat, ce->lat, sizeof lat);
    qsort(lat, (size_t)ce->nlat, sizeof(double), dcmp);
    if (expect_hit) {
        int w = snprintf(o, n, "%d/%d", ce->hits, ce->trials);
        if (ce->nlat)
            w += snprintf(o + w, n - (size_t)w, ", %.0f ms", 1e3 * lat[ce->nlat / 2]);
        if (ce->nferr)
            w += snprintf(o + w, n - (size_t)w, ", df %.2f Hz", ce->ferr_sum / ce->nferr);
        if (ce->false_flags)
            w += snprintf(o + w, n - (size_t)w, ", %d false", ce->false_flags);
        if (ce->other)
            w += snprintf(o + w, n - (size_t)w, ", %d %s", ce->other, "other-kind");
        if (ce->line_unmarked)
            snprintf(o + w, n - (size_t)w, ", %d of %d line flags not marked unexplained",
                     ce->line_unmarked, ce->line_flags);
    } else {
        snprintf(o, n, "%d false", ce->false_flags);
    }
}

/* a lone-tone row: trials that met the expectation, then why the others did not */
static void lone_text(const cell *ce, char *o, size_t n)
{
    int w = snprintf(o, n, "%d/%d as expected", ce->lone, ce->trials);
    if (ce->nlat)
        w += snprintf(o + w, n - (size_t)w, ", raised %.0f ms", 1e3 * ce->lat[0]);
    if (ce->hits < ce->trials)
        w += snprintf(o + w, n - (size_t)w, ", %d not flagged", ce->trials - ce->hits);
    if (ce->lone_unmarked)
        w += snprintf(o + w, n - (size_t)w, ", %d not marked unexplained", ce->lone_unmarked);
    if (ce->lone_late)
        w += snprintf(o + w, n - (size_t)w, ", %d raised after %.0f s", ce->lone_late, LONE_BY);
    if (ce->lone_dropped)
        w += snprintf(o + w, n - (size_t)w, ", %d dropped before the end", ce->lone_dropped);
    if (ce->false_flags)
        snprintf(o + w, n - (size_t)w, ", %d other flags", ce->false_flags);
}

#define MAXROWS 96

int torsio_bench_synth(FILE *out, int json, const char *detectors, char *msg, size_t len)
{
    sctx c;
    memset(&c, 0, sizeof c);
    int selall[BENCH_NDET];
    if (bench_det_select(detectors, selall, msg, len) != 0)
        return -1;
    for (int k = 0; k < SNDET; k++)
        c.sel[k] = selall[sdet[k]];
    /* the plan and the limit from the default drive */
    {
        torsio_detect_config cfg;
        torsio_detect_config_default(&cfg);
        int err;
        torsio_detector *d = torsio_detect_create(&cfg, &err);
        if (!d) {
            bench_msg(msg, len, "detector: %s", torsio_detect_strerror(err));
            return -1;
        }
        torsio_detect_band(d, &c.band[0], &c.band[1], &c.band[2]);
        torsio_detect_destroy(d);
        torsio_drive dv;
        torsio_drive_default(&dv);
        torsio_op op;
        torsio_op_free(&op);
        op.electrical = 1;
        torsio_modes m;
        c.iq_per_axle = torsio_modes_compute(&dv, &op, &m, NULL, 0) == 0 && m.iq_per_axle > 0
                            ? m.iq_per_axle
                            : 0.043e-3;
        c.lim_A = 1e3 * cfg.min_axle_kNm * c.iq_per_axle;
    }
    row *rows = calloc(MAXROWS, sizeof *rows);
    if (!rows || ensure(&c, (size_t)(120 * SFS)) != 0) {
        free(rows);
        bench_msg(msg, len, "out of memory");
        return -1;
    }
    rng r = {2024};
    int nr = 0, rc = -1;
    /* thresholds of the baselines: 10 x 60 s of noise alone */
    {
        double lv[400], cnt[SNDET][400];
        memset(cnt, 0, sizeof cnt);
        for (int j = 0; j < 400; j++)
            lv[j] = 1e-3 * pow(1e5, j / 399.0);
        size_t n = (size_t)(60 * SFS);
        for (int t = 0; t < 10; t++) {
            synth_base(c.x, n, 860, 0.5, &r);
            synth_quantise(c.x, c.q, n);
            for (int k = 1; k < SNDET; k++) {
                if (sdet[k] == BENCH_DET_BANDPASS)
                    torsio_bench_bandpass_env(c.q, (int64_t)n, SFS, c.band[0], c.band[1], 0.05,
                                              c.st);
                else
                    torsio_bench_stft_peak(c.q, (int64_t)n, SFS, 40, 80, 0.4, 0.05, c.st, NULL);
                torsio_bench_hold_min(c.st, (int64_t)n, (int64_t)(0.1 * SFS), c.held);
                for (size_t i = 0; i < (size_t)(1.0 * SFS); i++) /* filter start-up */
                    c.held[i] = 0;
                torsio_bench_upcross(c.held, (int64_t)n, lv, 400, cnt[k]);
            }
        }
        for (int k = 1; k < SNDET; k++) {
            double th = torsio_bench_threshold(lv, cnt[k], 400, 10 * 60 / 3600.0, 0.1);
            c.th[k] = isfinite(th) && th > c.lim_A ? th : c.lim_A;
        }
    }
#define ROW(...)  snprintf(rows[nr].what, sizeof rows[nr].what, __VA_ARGS__)
#define EXPECT(s) snprintf(rows[nr].expect, sizeof rows[nr].expect, "%s", s)
    /* 1. detection probability against SNR (1 s bursts across the band of wear) */
    static const double tab[][2] = {{0.3, 0.5}, {0.3, 0.7},  {0.3, 1.0}, {0.3, 1.4},
                                    {0.3, 2.0}, {0.15, 0.5}, {0.2, 0.5}, {0.25, 0.5},
                                    {0.4, 0.5}, {0.6, 0.5},  {1.0, 0.5}, {1.5, 0.5}};
    for (size_t s = 0; s < sizeof tab / sizeof tab[0] && nr < MAXROWS; s++) {
        double a = tab[s][0], sg = tab[s][1];
        double snr = 10.0 * log10((a * a / 2.0) / ((sg * sg + 1.0 / 12.0) * 10.0 / (SFS / 2.0)));
        ROW("P_d: 1 s burst %.2f A, noise %.1f A (SNR %.1f dB in 10 Hz)", a, sg, snr);
        EXPECT(a < c.lim_A ? "below the limit" : "flag");
        for (int t = 0; t < TRIALS; t++) {
            size_t n = (size_t)(8 * SFS);
            double f = 52.9 + (65.1 - 52.9) * rng_unif(&r);
            synth_base(c.x, n, 860, sg, &r);
            synth_osc(c.x, n, SFS, f, a, 0.0, 5.0, 1.0, 0.03, 6.28 * rng_unif(&r));
            scase sc = {.kind = TORSIO_BENCH_TORSION, .t0 = 5.0, .t1 = 6.0, .f = f};
            if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                goto done;
        }
        nr++;
    }
    /* 2. band coverage: the wear band and beyond */
    for (double f = 52.9; f <= 65.15 && nr < MAXROWS; f += 12.2 / 4) {
        ROW("band: 1.5 s burst 0.5 A at %.2f Hz", f);
        EXPECT("flag");
        for (int t = 0; t < 4; t++) {
            size_t n = (size_t)(8 * SFS);
            synth_base(c.x, n, 860, 0.5, &r);
            synth_osc(c.x, n, SFS, f, 0.5, 0.0, 5.0, 1.5, 0.03, 6.28 * rng_unif(&r));
            scase sc = {.kind = TORSIO_BENCH_TORSION, .t0 = 5.0, .t1 = 6.5, .f = f};
            if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                goto done;
        }
        nr++;
    }
    for (double f = 25.0; f <= 120.0 && nr < MAXROWS; f += 95.0 / 4) {
        if (f > 45 && f < 75)
            continue;
        ROW("band: 1.5 s burst 1.0 A at %.1f Hz (out of band)", f);
        EXPECT("no flag");
        for (int t = 0; t < 2; t++) {
            size_t n = (size_t)(8 * SFS);
            synth_base(c.x, n, 860, 0.5, &r);
            synth_osc(c.x, n, SFS, f, 1.0, 0.0, 5.0, 1.5, 0.03, 1.0);
            scase sc = {.kind = -1, .t0 = 0, .t1 = 0, .f = NAN};
            if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                goto done;
        }
        nr++;
    }
    /* 3. onset at any time: random start, phase and frequency, growing (self-excited) */
    {
        ROW("onset anywhere in 4-40 s: growing 0.05 -> 1.2 A at 2.5/s");
        EXPECT("flag");
        for (int t = 0; t < TRIALS; t++) {
            double t0 = 4.0 + 36.0 * rng_unif(&r), f = 52.9 + 12.2 * rng_unif(&r);
            size_t n = (size_t)((t0 + 4.0) * SFS);
            synth_base(c.x, n, 860, 0.5, &r);
            double dur = log(1.2 / 0.05) / 2.5;
            synth_osc(c.x, n, SFS, f, 0.05, 2.5, t0, dur, 0.0, 6.28 * rng_unif(&r));
            /* the limit is crossed at t0 + ln(lim/0.05)/2.5: latency from there */
            double tc = t0 + log(c.lim_A / 0.05) / 2.5;
            scase sc = {.kind = TORSIO_BENCH_TORSION, .t0 = tc, .t1 = t0 + dur, .f = f};
            if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                goto done;
        }
        nr++;
    }
    /* 4. sustained: a 30 s oscillation (no protection) must stay flagged */
    {
        ROW("sustained: 0.5 A at 57 Hz for 30 s (cover = flagged share)");
        EXPECT("flag, held");
        for (int t = 0; t < 3; t++) {
            size_t n = (size_t)(40 * SFS);
            synth_base(c.x, n, 860, 0.5, &r);
            synth_osc(c.x, n, SFS, 57.0, 0.5, 0.0, 5.0, 30.0, 0.05, 6.28 * rng_unif(&r));
            scase sc = {.kind = TORSIO_BENCH_TORSION, .t0 = 5.0, .t1 = 35.0, .f = 57.0};
            if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                goto done;
        }
        nr++;
    }
    /* 5. interference: lines sweeping through the band, constant tones, healthy resonance */
    static const double sw[][4] = {{0.3, 30, 100, 10}, {1.5, 30, 100, 10}, {0.5, 100, 30, 5},
                                   {1.0, 35, 85, 3},   {0.8, 40, 80, 2},   {1.0, 30, 110, 20}};
    for (size_t k = 0; k < sizeof sw / sizeof sw[0] && nr < MAXROWS; k++) {
        double dur = fabs(sw[k][2] - sw[k][1]) / sw[k][3];
        ROW("interference: line %.1f A %g->%g Hz at %g Hz/s + 2nd harmonic", sw[k][0], sw[k][1],
            sw[k][2], sw[k][3]);
        EXPECT("no flag");
        size_t n = (size_t)((dur + 8) * SFS);
        synth_base(c.x, n, 860, 0.5, &r);
        synth_sweep(c.x, n, SFS, sw[k][0], sw[k][1], sw[k][2], 4.0, dur);
        synth_sweep(c.x, n, SFS, 0.5 * sw[k][0], 2 * sw[k][1], 2 * sw[k][2], 4.0, dur);
        scase sc = {.kind = -1, .t0 = 0, .t1 = 0, .f = NAN};
        if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
            goto done;
        nr++;
    }
    static const double ct[][2] = {{0.5, 55.0}, {1.5, 60.0}, {0.3, 52.9}};
    for (size_t k = 0; k < sizeof ct / sizeof ct[0] && nr < MAXROWS; k++) {
        ROW("interference: constant tone %.1f A at %.1f Hz (over the limit), 90 s", ct[k][0],
            ct[k][1]);
        EXPECT("one unexplained flag");
        size_t n = (size_t)(90 * SFS);
        synth_base(c.x, n, 860, 0.5, &r);
        synth_osc(c.x, n, SFS, ct[k][1], ct[k][0], 0.0, 0.0, (double)n / SFS, 0.0, 0.0);
        scase sc = {
            .kind = TORSIO_BENCH_TORSION, .t0 = 0, .t1 = (double)n / SFS, .f = ct[k][1], .lone = 1};
        if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
            goto done;
        nr++;
    }
    /* randomly excited resonances at the mode: the envelope of one of rms s exceeds the limit
     * L with probability exp(-L^2 / (2 s^2)) (Rayleigh): rms 0.15 A is over the 0.19 A limit
     * 45 % of the time, i.e. the axle torque exceeds 5 kN m for long stretches, which no rule
     * calls healthy ("no rule": the flags are counted, nothing expected); rms 0.05 A is over it
     * 0.07 % of the time, healthy, and must raise nothing (its own generator, so that the rows
     * after it draw the same samples as before it was added) */
    {
        ROW("interference: resonance zeta 0.08, rms 0.15 A (over the limit 45 %% of the time), "
            "60 s");
        EXPECT("no rule");
        size_t n = (size_t)(60 * SFS);
        synth_base(c.x, n, 860, 0.5, &r);
        synth_resonance(c.x, n, SFS, 53.0, 0.08, 0.15, &r);
        scase sc = {.kind = -1, .t0 = 0, .t1 = 0, .f = NAN};
        if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
            goto done;
        nr++;
        rng r2 = {4711};
        ROW("interference: healthy resonance zeta 0.08, rms 0.05 A (over the limit 0.07 %% of "
            "the time), 60 s");
        EXPECT("no flag");
        synth_base(c.x, n, 860, 0.5, &r2);
        synth_resonance(c.x, n, SFS, 53.0, 0.08, 0.05, &r2);
        if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
            goto done;
        nr++;
    }
    /* commanded ramps and steps through the 150 Hz current loop */
    {
        torsio_drive dv;
        torsio_drive_default(&dv);
        double k = torsio_drive_torque_const(&dv);
        static const double cm[][3] = {{3.0, 0, 860.0},    {5.0, 0, -500.0},   {6.0, 0, 500.0},
                                       {8.0, 0.0, -300.0}, {9.0, 0.0, 50.0},   {10.0, 0.0, -5.0},
                                       {11.0, 0.0, 20.0},  {13.5, 0.05, -30.0}};
        static const double rate[] = {20e3, 50e3, 5e3}; /* N m/s: demand, protection down / up */
        ROW("commanded ramps (20, -50, +5 kN m/s) and steps (-300..+50 A), 18 s");
        EXPECT("no flag");
        size_t n = (size_t)(18 * SFS);
        for (size_t i = 0; i < n; i++)
            c.x[i] = 100.0;
        for (size_t j = 0; j < sizeof cm / sizeof cm[0]; j++) {
            double rise = j < 3 ? fabs(cm[j][2]) / (rate[j] / k) : cm[j][1];
            synth_ramp(c.x, n, SFS, cm[j][0], rise, cm[j][2]);
        }
        synth_loop(c.x, n, SFS, 150.0);
        for (size_t i = 0; i < n; i++)
            c.x[i] += 0.5 * rng_gauss(&r);
        scase sc = {.kind = -1, .t0 = 0, .t1 = 0, .f = NAN};
        if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
            goto done;
        nr++;
    }
    /* 6. noise steps: the sensor noise jumps 0.5 -> 2 A and back (no oscillation) */
    {
        ROW("noise step 0.5 -> 2.0 A at 20 s, back at 40 s, 60 s");
        EXPECT("no flag");
        size_t n = (size_t)(60 * SFS), a = (size_t)(20 * SFS), b = (size_t)(40 * SFS);
        synth_base(c.x, a, 860, 0.5, &r);
        synth_base(c.x + a, b - a, 860, 2.0, &r);
        synth_base(c.x + b, n - b, 860, 0.5, &r);
        scase sc = {.kind = -1, .t0 = 0, .t1 = 0, .f = NAN};
        if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
            goto done;
        nr++;
        ROW("noise step 0.5 -> 2.0 A at 20 s, then a 1 s burst of 0.6 A at 30 s");
        EXPECT("flag");
        synth_base(c.x, a, 860, 0.5, &r);
        synth_base(c.x + a, n - a, 860, 2.0, &r);
        synth_osc(c.x, n, SFS, 56.0, 0.6, 0.0, 30.0, 1.0, 0.03, 0.0);
        scase sc2 = {.kind = TORSIO_BENCH_TORSION, .t0 = 30.0, .t1 = 31.0, .f = 56.0};
        if (run_row(&c, &rows[nr], n, SFS, &sc2) != 0)
            goto done;
        nr++;
    }
    /* 7. glitches: single-sample spikes and 10 ms dropouts to 0 A (a sensor or bus fault) */
    {
        ROW("glitches: +-400 A one-sample spikes every 1.7 s, 30 s");
        EXPECT("no flag");
        size_t n = (size_t)(30 * SFS);
        synth_base(c.x, n, 860, 0.5, &r);
        for (size_t i = (size_t)(3 * SFS); i < n; i += (size_t)(1.7 * SFS))
            c.x[i] += (i / 7) % 2 ? 400.0 : -400.0;
        scase sc = {.kind = -1, .t0 = 0, .t1 = 0, .f = NAN};
        if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
            goto done;
        nr++;
        ROW("glitches: 10 ms dropouts to 0 A every 3.1 s, 30 s");
        EXPECT("no flag");
        synth_base(c.x, n, 860, 0.5, &r);
        for (size_t i = (size_t)(3 * SFS); i + 50 < n; i += (size_t)(3.1 * SFS))
            for (size_t j = 0; j < 50; j++)
                c.x[i + j] = 0.5 * rng_gauss(&r);
        if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
            goto done;
        nr++;
    }
    /* 8. other sample rates: the same white-noise density as 0.5 A at 5 kHz */
    static const double rates[] = {1000.0, 2000.0, 4800.0, 10000.0, 20000.0, 48000.0};
    for (size_t k = 0; k < sizeof rates / sizeof rates[0] && nr < MAXROWS; k++) {
        double fsr = rates[k];
        ROW("rate %.0f Hz: 1.5 s burst 0.5 A at 58 Hz", fsr);
        EXPECT("flag");
        size_t n = (size_t)(9 * fsr);
        if (ensure(&c, n) != 0)
            goto done;
        for (int t = 0; t < 2; t++) {
            synth_base(c.x, n, 860, 0.5 * sqrt(fsr / 5000.0), &r);
            synth_osc(c.x, n, fsr, 58.0, 0.5, 0.0, 6.0, 1.5, 0.03, 6.28 * rng_unif(&r));
            scase sc = {.kind = TORSIO_BENCH_TORSION, .t0 = 6.0, .t1 = 7.5, .f = 58.0};
            if (run_row(&c, &rows[nr], n, fsr, &sc) != 0)
                goto done;
        }
        nr++;
    }
    /* 9. slip: i1q falls 5 A within 50-95 ms and stays down (docs/model.md §4) */
    {
        ROW("slip dip: -5 A in 50-95 ms");
        EXPECT("slip flag");
        for (int t = 0; t < 10; t++) {
            size_t n = (size_t)(8 * SFS);
            synth_base(c.x, n, 860, 0.5, &r);
            synth_ramp(c.x, n, SFS, 5.0, 0.05 + 0.005 * t, -5.0);
            scase sc = {.kind = TORSIO_BENCH_SLIP, .t0 = 5.0, .t1 = 5.3, .f = NAN};
            if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                goto done;
        }
        nr++;
    }
    /* 10. issue 7's required behaviours as rows (bench/stress/stress.py runs them across rates,
     * DC levels, noise, drives and file formats through the CLI): amplitudes as multiples of the
     * limit at the mode (c.lim_A, 5 kN m), the mode and band the detector plans for */
    {
        const double fm = c.band[2], a3 = 3.0 * c.lim_A, knm = 1e3 * c.iq_per_axle;
        const int T7 = 4; /* trials per row: each row is a requirement, not a P_d estimate */
        ROW("issue 7: %.2f A (3x limit) at %.1f Hz from the first sample, 4 s", a3, fm);
        EXPECT("flag, held");
        for (int t = 0; t < T7; t++) {
            size_t n = (size_t)(6 * SFS);
            synth_base(c.x, n, 860, 0.5, &r);
            synth_osc(c.x, n, SFS, fm, a3, 0.0, 0.0, 4.0, 0.0, 6.28 * rng_unif(&r));
            scase sc = {.kind = TORSIO_BENCH_TORSION, .t0 = 0.0, .t1 = 4.0, .f = fm};
            if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                goto done;
        }
        nr++;
        ROW("issue 7: 1.5 s of %.2f A (1.5x limit) from a random start in 0.2-4 s", 1.5 * c.lim_A);
        EXPECT("flag, held");
        for (int t = 0; t < TRIALS; t++) {
            double t0 = 0.2 + 3.8 * rng_unif(&r);
            size_t n = (size_t)((t0 + 3.0) * SFS);
            synth_base(c.x, n, 860, 0.5, &r);
            synth_osc(c.x, n, SFS, fm, 1.5 * c.lim_A, 0.0, t0, 1.5, 0.0, 6.28 * rng_unif(&r));
            scase sc = {.kind = TORSIO_BENCH_TORSION, .t0 = t0, .t1 = t0 + 1.5, .f = fm};
            if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                goto done;
        }
        nr++;
        static const double r5[] = {5000.0, 48000.0};
        for (size_t k = 0; k < sizeof r5 / sizeof r5[0]; k++) {
            ROW("issue 7: a 5 s recording at %.0f Hz, %.2f A from 2.5 s to its end", r5[k], a3);
            EXPECT("flag, held");
            size_t n = (size_t)(5 * r5[k]);
            if (ensure(&c, n) != 0)
                goto done;
            for (int t = 0; t < T7; t++) {
                synth_base(c.x, n, 860, 0.5, &r);
                synth_osc(c.x, n, r5[k], fm, a3, 0.0, 2.5, 2.5, 0.0, 6.28 * rng_unif(&r));
                scase sc = {.kind = TORSIO_BENCH_TORSION, .t0 = 2.5, .t1 = 5.0, .f = fm};
                if (run_row(&c, &rows[nr], n, r5[k], &sc) != 0)
                    goto done;
            }
            nr++;
        }
        /* sustained at high SNR (48 kHz, 0.5 A: 1/10 of the 5 kHz noise density) and very large */
        static const double sus[][3] = {{3.0, 48000.0, 0.5}, {100.0, 5000.0, 0.5}};
        for (size_t k = 0; k < sizeof sus / sizeof sus[0]; k++) {
            double a = sus[k][0] * c.lim_A, fsr = sus[k][1];
            ROW("issue 7: sustained %.2f A (%gx limit) 20 s at %.0f Hz, noise %.1f A", a, sus[k][0],
                fsr, sus[k][2]);
            EXPECT("flag, held");
            size_t n = (size_t)(24 * fsr);
            if (ensure(&c, n) != 0)
                goto done;
            for (int t = 0; t < 3; t++) {
                synth_base(c.x, n, 860, sus[k][2], &r);
                synth_osc(c.x, n, fsr, fm, a, 0.0, 2.0, 20.0, 0.0, 6.28 * rng_unif(&r));
                scase sc = {.kind = TORSIO_BENCH_TORSION, .t0 = 2.0, .t1 = 22.0, .f = fm};
                if (run_row(&c, &rows[nr], n, fsr, &sc) != 0)
                    goto done;
            }
            nr++;
        }
        /* the planned band's edges */
        const double fe[] = {c.band[0], c.band[0] + 0.3, c.band[1] - 0.3, c.band[1]};
        for (size_t k = 0; k < sizeof fe / sizeof fe[0]; k++) {
            ROW("issue 7: band edge: 1 s of 0.75 A at %.2f Hz", fe[k]);
            EXPECT("flag, held");
            for (int t = 0; t < T7; t++) {
                size_t n = (size_t)(6 * SFS);
                synth_base(c.x, n, 860, 0.5, &r);
                synth_osc(c.x, n, SFS, fe[k], 0.75, 0.0, 3.0, 1.0, 0.0, 6.28 * rng_unif(&r));
                scase sc = {.kind = TORSIO_BENCH_TORSION, .t0 = 3.0, .t1 = 4.0, .f = fe[k]};
                if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                    goto done;
            }
            nr++;
        }
        /* a stationary 1 A line from the start (over the limit: may be flagged at its own
         * frequency) and an oscillation at the mode elsewhere in the band */
        static const double ln[][2] = {{57.0, 26.0}, {60.0, 26.0}, {57.0, 13.0}, {60.0, 13.0}};
        for (size_t k = 0; k < sizeof ln / sizeof ln[0]; k++) {
            ROW("issue 7: 1 A line at %.0f Hz from 0 s + %.0f kN m at %.1f Hz 4-6 s", ln[k][0],
                ln[k][1], fm);
            EXPECT("flag, held");
            for (int t = 0; t < T7; t++) {
                size_t n = (size_t)(10 * SFS);
                synth_base(c.x, n, 860, 0.5, &r);
                synth_osc(c.x, n, SFS, ln[k][0], 1.0, 0.0, 0.0, 10.0, 0.0, 6.28 * rng_unif(&r));
                synth_osc(c.x, n, SFS, fm, ln[k][1] * knm, 0.0, 4.0, 2.0, 0.0, 6.28 * rng_unif(&r));
                scase sc = {
                    .kind = TORSIO_BENCH_TORSION, .t0 = 4.0, .t1 = 6.0, .f = fm, .f_ok = ln[k][0]};
                if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                    goto done;
            }
            nr++;
        }
        /* harmonic families: f1 with 2 f1 in the band (8-10 m/s), 6 f1 in the band with 12 f1
         * above it (about 3 m/s); stationary, from the start */
        static const double fam[][5] = {{29.0, 1.0, 2.0, 2.0, 1.0},
                                        {57.5 / 6.0, 6.0, 2.0, 12.0, 1.0}};
        for (size_t k = 0; k < sizeof fam / sizeof fam[0]; k++) {
            for (int osc = 0; osc < 2; osc++) {
                double f1 = fam[k][0], ka = fam[k][1], aa = fam[k][2], kb = fam[k][3],
                       ab = fam[k][4];
                if (osc)
                    ROW("issue 7: %g f1 %.0f A + %g f1 %.0f A (f1 %.2f Hz) + 26 kN m at %.1f Hz "
                        "4-6 s",
                        ka, aa, kb, ab, f1, fm);
                else
                    ROW("issue 7: %g f1 %.0f A + %g f1 %.0f A (f1 %.2f Hz), 10 s", ka, aa, kb, ab,
                        f1);
                EXPECT(osc ? "flag, held" : "no flag");
                for (int t = 0; t < T7; t++) {
                    size_t n = (size_t)(10 * SFS);
                    synth_base(c.x, n, 860, 0.5, &r);
                    synth_osc(c.x, n, SFS, ka * f1, aa, 0.0, 0.0, 10.0, 0.0, 6.28 * rng_unif(&r));
                    synth_osc(c.x, n, SFS, kb * f1, ab, 0.0, 0.0, 10.0, 0.0, 6.28 * rng_unif(&r));
                    if (osc)
                        synth_osc(c.x, n, SFS, fm, 26.0 * knm, 0.0, 4.0, 2.0, 0.0,
                                  6.28 * rng_unif(&r));
                    scase sc = {.kind = osc ? TORSIO_BENCH_TORSION : -1,
                                .t0 = osc ? 4.0 : 0.0,
                                .t1 = osc ? 6.0 : 0.0,
                                .f = osc ? fm : NAN};
                    if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                        goto done;
                }
                nr++;
            }
        }
        /* noise steps x2, x4, x8 (0.5 A -> 1, 2, 4 A at 10 s, back at 20 s) */
        for (int m = 2; m <= 8; m *= 2) {
            ROW("issue 7: noise step x%d (0.5 -> %.0f A rms) at 10 s, back at 20 s, 30 s", m,
                0.5 * m);
            EXPECT("no flag");
            size_t n = (size_t)(30 * SFS), a = (size_t)(10 * SFS), b = (size_t)(20 * SFS);
            for (int t = 0; t < 2; t++) {
                synth_base(c.x, a, 860, 0.5, &r);
                synth_base(c.x + a, b - a, 860, 0.5 * m, &r);
                synth_base(c.x + b, n - b, 860, 0.5, &r);
                scase sc = {.kind = -1, .t0 = 0, .t1 = 0, .f = NAN};
                if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                    goto done;
            }
            nr++;
        }
        /* single outliers at ADC full scale and far beyond, alone and during an oscillation */
        static const float sp[] = {2047.0f, -2048.0f, 1e6f};
        for (int osc = 0; osc < 2; osc++) {
            for (size_t k = 0; k < sizeof sp / sizeof sp[0]; k++) {
                if (osc)
                    ROW("issue 7: one sample of %g A at 7 s during %.2f A at %.1f Hz 2-12 s",
                        (double)sp[k], a3, fm);
                else
                    ROW("issue 7: one sample of %g A at 7 s, 14 s", (double)sp[k]);
                EXPECT(osc ? "flag, held" : "no flag");
                for (int t = 0; t < 2; t++) {
                    size_t n = (size_t)(14 * SFS);
                    synth_base(c.x, n, 860, 0.5, &r);
                    if (osc)
                        synth_osc(c.x, n, SFS, fm, a3, 0.0, 2.0, 10.0, 0.0, 6.28 * rng_unif(&r));
                    scase sc = {.kind = osc ? TORSIO_BENCH_TORSION : -1,
                                .t0 = osc ? 2.0 : 0.0,
                                .t1 = osc ? 12.0 : 0.0,
                                .f = osc ? fm : NAN,
                                .spike_at = (size_t)(7 * SFS),
                                .spike_A = sp[k]};
                    if (run_row(&c, &rows[nr], n, SFS, &sc) != 0)
                        goto done;
                }
                nr++;
            }
        }
    }
    /* the table */
    if (json) {
        cJSON *root = cJSON_CreateObject(), *arr;
        cJSON_AddStringToObject(root, "format", "torsio-bench-synth");
        cJSON *th = cJSON_AddObjectToObject(root, "thresholds_A");
        for (int k = 1; k < SNDET; k++)
            if (c.sel[k])
                cJSON_AddNumberToObject(th, bench_det_name[sdet[k]], c.th[k]);
        cJSON_AddNumberToObject(root, "limit_A", c.lim_A);
        arr = cJSON_AddArrayToObject(root, "rows");
        for (int i = 0; i < nr; i++) {
            cJSON *o = cJSON_CreateObject();
            cJSON_AddStringToObject(o, "case", rows[i].what);
            cJSON_AddStringToObject(o, "expect", rows[i].expect);
            for (int k = 0; k < SNDET; k++) {
                if (!c.sel[k])
                    continue;
                const cell *ce = &rows[i].ce[k];
                cJSON *d = cJSON_AddObjectToObject(o, bench_det_name[sdet[k]]);
                double lat[64];
                memcpy(lat, ce->lat, sizeof lat);
                qsort(lat, (size_t)ce->nlat, sizeof(double), dcmp);
                cJSON_AddNumberToObject(d, "trials", ce->trials);
                cJSON_AddNumberToObject(d, "hits", ce->hits);
                cJSON_AddNumberToObject(d, "false_flags", ce->false_flags);
                cJSON_AddNumberToObject(d, "other_kind_flags", ce->other);
                if (ce->line_flags) {
                    cJSON_AddNumberToObject(d, "line_flags", ce->line_flags);
                    cJSON_AddNumberToObject(d, "line_flags_not_marked", ce->line_unmarked);
                }
                if (strcmp(rows[i].expect, "one unexplained flag") == 0) {
                    cJSON_AddNumberToObject(d, "as_expected", ce->lone);
                    cJSON_AddNumberToObject(d, "not_marked_unexplained", ce->lone_unmarked);
                }
                if (ce->nlat)
                    cJSON_AddNumberToObject(d, "latency_median_ms", 1e3 * lat[ce->nlat / 2]);
                if (ce->nferr)
                    cJSON_AddNumberToObject(d, "freq_error_mean_hz", ce->ferr_sum / ce->nferr);
                if (ce->hits) {
                    cJSON_AddNumberToObject(d, "cover", ce->cover / ce->hits);
                    cJSON_AddNumberToObject(d, "gap_max_ms", 1e3 * ce->gap_max);
                    cJSON_AddNumberToObject(d, "clear_max_ms", 1e3 * ce->clr_max);
                    cJSON_AddNumberToObject(d, "reraised", ce->reraised);
                }
            }
            cJSON_AddItemToArray(arr, o);
        }
        char *s = cJSON_Print(root);
        cJSON_Delete(root);
        if (!s)
            goto done;
        fprintf(out, "%s\n", s);
        free(s);
    } else {
        fprintf(out,
                "# torsio bench synth\n\nThe detector's acceptance cases on synthetic i1q "
                "(860 A DC, white noise, 12-bit ADC over +-2048 A). Cells: flagged/trials, "
                "median latency from the expected onset (growing case: from the limit "
                "crossing), mean frequency error, false flags (of the expected kind, or any "
                "where nothing is expected), flags of the other kind (torsio reads sustained "
                "growth as slip evidence). Torsion limit %.3f A "
                "(5 kN m x %.4f A/kN m, the linear model). Baseline thresholds (budget "
                "0.1/h on 10 min of noise alone, floored at the limit):",
                c.lim_A, 1e3 * c.iq_per_axle);
        for (int k = 1; k < SNDET; k++)
            if (c.sel[k])
                fprintf(out, " %s %.3f A", bench_det_name[sdet[k]], c.th[k]);
        fprintf(out, ".\n\n| case | expected |");
        for (int k = 0; k < SNDET; k++)
            if (c.sel[k])
                fprintf(out, " %s |", bench_det_name[sdet[k]]);
        fprintf(out, "\n|---|---|");
        for (int k = 0; k < SNDET; k++)
            if (c.sel[k])
                fprintf(out, "---|");
        fprintf(out, "\n");
        for (int i = 0; i < nr; i++) {
            int eh =
                strcmp(rows[i].expect, "no flag") != 0 && strcmp(rows[i].expect, "no rule") != 0;
            fprintf(out, "| %s | %s |", rows[i].what, rows[i].expect);
            for (int k = 0; k < SNDET; k++) {
                if (!c.sel[k])
                    continue;
                char t[96];
                const cell *ce = &rows[i].ce[k];
                if (sdet[k] != BENCH_DET_TORSIO && strcmp(rows[i].expect, "slip flag") == 0) {
                    fprintf(out, " - |");
                    continue;
                }
                if (strcmp(rows[i].expect, "no rule") == 0) {
                    fprintf(out, " %d flags |", ce->false_flags);
                    continue;
                }
                if (strcmp(rows[i].expect, "one unexplained flag") == 0) {
                    lone_text(ce, t, sizeof t);
                    fprintf(out, " %s |", t);
                    continue;
                }
                cell_text(ce, eh, t, sizeof t);
                if ((strncmp(rows[i].what, "sustained", 9) == 0 ||
                     strcmp(rows[i].expect, "flag, held") == 0) &&
                    ce->hits)
                    fprintf(out, " %s, cover %.2f, gap %.0f ms, clear %.0f ms%s |", t,
                            ce->cover / ce->hits, 1e3 * ce->gap_max, 1e3 * ce->clr_max,
                            ce->reraised ? ", re-raised" : "");
                else
                    fprintf(out, " %s |", t);
            }
            fprintf(out, "\n");
        }
    }
    rc = 0;
done:
    if (rc != 0 && msg && !msg[0])
        bench_msg(msg, len, "a synthetic case failed to run (out of memory or a detector error)");
    free(rows);
    free(c.x);
    free(c.q);
    free(c.st);
    free(c.held);
    free(c.fq);
    return rc;
}
