/* `torsio bench accuracy`: every detector over the test split of a benchmark set, matched to the
 * labels by the one rule of match.c, with the baselines' thresholds set beforehand from the tune
 * split's nominal running at the same false-alarm budget torsio's detector is configured with,
 * and each torsional-oscillation label's latency limit (oracle.c) from its own C/N0: the
 * oscillation's i1q amplitude from the truth (axle-torque envelope times the simulator's
 * measured i1q-per-axle-torque transfer) over the noise density of the sensor noise, the ADC and
 * any interference line within 2 Hz of the mode. Results as Markdown or JSON, plots as gnuplot
 * scripts with their data. */
#include "bench_internal.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define NLV  400 /* threshold levels for the up-crossing counts, log-spaced 1 mA .. 100 A */
#define NROC 9   /* points of the detection / false-alarm curves */

static const double roc_mult[NROC] = {0.01, 0.02, 0.05, 0.1, 0.2, 0.35, 0.5, 1.0, 2.0};
static const double roc_budget[NROC] = {0.001, 0.01, 0.03, 0.1, 0.3, 1, 3, 10, 100};

void torsio_bench_accuracy_defaults(torsio_bench_accuracy_opts *o)
{
    memset(o, 0, sizeof *o);
    o->budget_per_h = 0.1;
    torsio_bench_rule_default(&o->rule);
    o->out = stdout;
    o->log = stderr;
}

/* One label of the test split, with what every detector did about it. */
typedef struct lab {
    int trace, kind;
    int64_t start, end;
    double fs;
    int is_short;   /* shorter than the rule's min_len_s: reported apart */
    double cn0;     /* C/N0 over the label's first 0.25 s [1/s] (torsion); NaN for slip */
    double oracle;  /* sequential bound with the label's varying C/N0 [s] */
    double oracle0; /* constant-C/N0 form (ln(T I) - 1)/I [s] */
    double np;      /* fixed-window Neyman-Pearson bound, P_D 0.5 [s] */
    double level, speed, wear, rw;
    double f_true, a_peak_kNm;
    int64_t t10; /* first sample with the axle-torque envelope over 10 kN m, -1 if never */
    double prot; /* the protection's first detection in the window [s from onset], NaN if none */
    double prot_act; /* when it acts on it: detection + its reaction delay [s from onset] */
    double drop;     /* the Level drop (adhesion loss) [s from onset], for the first slip label
                        within 1 s after it; NaN otherwise */
    char drive[64], protection[16];
    /* per detector */
    int hit[BENCH_NDET];
    double lat[BENCH_NDET], f_est[BENCH_NDET], a_est[BENCH_NDET];
    /* for the per-label JSON (where an estimate's error comes from): the matched flag's i1q
     * amplitude [A], its span (end -1: up at the end), the truth's peaks over that span (axle
     * torque [kN m], noise-free i1q envelope at the mode [A]) */
    double a_est_A[BENCH_NDET];
    int64_t fl_start[BENCH_NDET], fl_end[BENCH_NDET];
    double fl_env_pk[BENCH_NDET], fl_ienv_pk[BENCH_NDET];
    /* torsion: the peak of the noise-free i1q's envelope at the mode over the label [A]; the
     * sensor noise [A]; the measured and the linear model's i1q per axle torque [A per N m]; the
     * lowest 10 ms mean of i1q - i1q* over the label [A] (the loop open at the voltage limit
     * when hundreds of A under), NaN without i1q* */
    double iq_env_peak, noise_rms, iq_per_axle, iq_per_axle_pred, iq_per_axle_mech, sag_min;
    int64_t cov[BENCH_NDET]; /* samples of the label under a flag of its kind */
    int64_t n_over; /* torsion: samples of the label with the truth envelope over the threshold
                       (labels merged across gaps shorter than the grace hold time under it) */
    int64_t cov_over[BENCH_NDET]; /* ... of them under a flag of its kind */
} lab;

typedef struct acc {
    int fa[BENCH_NDET][TORSIO_BENCH_KINDS];
    double outside_s[BENCH_NDET][TORSIO_BENCH_KINDS];
    int fa_nom[BENCH_NDET][TORSIO_BENCH_KINDS];
    /* what the truth held around each false alarm (within +-0.5 s of its raise): torsion, the
     * axle-torque envelope's peak >= half the limit ("near the limit") or below; slip, the
     * slip velocity's peak >= 0.5 m/s (the wheel slipping, creep short of the adhesion peak) */
    int fa_near[BENCH_NDET][TORSIO_BENCH_KINDS];
    /* of the false alarms, those in traces without that truth (slip: no w_l, w_r, as in the
     * "bench" and phase-current channel sets; torsion: no axle-torque envelope): not known */
    int fa_unk[BENCH_NDET][TORSIO_BENCH_KINDS];
    /* of the false alarms, those torsio's detector marks unexplained stationary tones */
    int fa_unx[BENCH_NDET][TORSIO_BENCH_KINDS];
    double nom_s; /* seconds of traces without any label */
    double total_s;
    /* detection / false-alarm curves (torsion) */
    int roc_hit[BENCH_NDET][NROC], roc_fa[BENCH_NDET][NROC];
    double roc_out_s[BENCH_NDET][NROC];
    int roc_n;
} acc;

static int push_lab(lab **v, int *n, int *cap, const lab *x)
{
    if (*n == *cap) {
        int c = *cap ? 2 * *cap : 64;
        lab *g = realloc(*v, sizeof *g * (size_t)c);
        if (!g)
            return -1;
        *v = g;
        *cap = c;
    }
    (*v)[(*n)++] = *x;
    return 0;
}

/* 1 where sample i lies in a label window of any kind (widened by the rule) */
static void label_mask(const bench_trace *bt, const torsio_bench_rule *r, unsigned char *m)
{
    memset(m, 0, (size_t)bt->n);
    int64_t b = (int64_t)(r->before_s * bt->fs), g = (int64_t)(r->grace_s * bt->fs);
    for (int i = 0; i < bt->n_labels; i++) {
        int64_t lo = bt->labels[i].start - b, hi = bt->labels[i].end + g;
        for (int64_t k = lo < 0 ? 0 : lo; k < bt->n && k <= hi; k++)
            m[k] = 1;
    }
}

static double noise_at(const bench_trace *bt, int64_t at, double f_mode)
{
    double N0 = bt->noise_density;
    if (bt->f1 && at >= 0 && at < bt->n && isfinite(f_mode))
        for (int k = 0; k < bt->n_lines; k++) {
            double fl = bt->line_harm[k] * fabs(bt->f1[at]);
            if (fabs(fl - f_mode) < 2.0) /* a line inside a 4 Hz cell around the mode */
                N0 += 0.5 * bt->line_amp[k] * bt->line_amp[k] / 4.0;
        }
    return N0;
}

typedef struct ctx {
    const torsio_bench_accuracy_opts *o;
    int sel[BENCH_NDET];
    double th_fa[BENCH_NDET]; /* false-alarm thresholds from the tune split [A] (NaN: none) */
    double tune_h;
    int n_tune, n_test;
    char split_how[256];
    lab *labs;
    int nlab, caplab;
    acc a;
    /* the example trace for the plot */
    const bench_item *test; /* the test traces, for the report */
    char noise_how[160];    /* where the limit's noise density came from (first trace) */
    int amp_from_env;       /* 1: the i1q oscillation amplitude from the i1q_mode_env channel */
    int ex_trace;
    char ex_path[4096];
    double ex_wear;
    double ex_base[4]; /* its base wheels (bench_item base_wheels) */
} ctx;

static void logf_(const ctx *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void logf_(const ctx *c, const char *fmt, ...)
{
    if (!c->o->log)
        return;
    va_list ap;
    va_start(ap, fmt);
    vfprintf(c->o->log, fmt, ap);
    va_end(ap);
}

/* for each false alarm of kind (raised outside every window), whether the truth shows the
 * phenomenon below its label's threshold nearby; adds to *near */
/* Samples of [lo, hi) with the truth axle-torque envelope over the label threshold that a flag
 * of the kind covers (from its raise to its clear; still raised: to the end). */
static int64_t flagged_over(const bench_trace *bt, const torsio_bench_flag *f, int nf, int kind,
                            int64_t lo, int64_t hi)
{
    if (!bt->env)
        return 0;
    double a_th = bt->have_sc ? bt->sc.torsion_threshold : 5e3;
    int64_t n = 0;
    if (hi > bt->n)
        hi = bt->n;
    for (int64_t k = lo; k < hi; k++) {
        if (!(bt->env[k] > a_th))
            continue;
        for (int j = 0; j < nf; j++)
            if (f[j].kind == kind && f[j].start <= k && (f[j].end < 0 || k < f[j].end)) {
                n++;
                break;
            }
    }
    return n;
}

static void fa_truth(const bench_trace *bt, const torsio_bench_flag *f, int nf, int kind,
                     const torsio_bench_rule *r, int *near, int *unk)
{
    int64_t b = (int64_t)llround(r->before_s * bt->fs), g = (int64_t)llround(r->grace_s * bt->fs);
    int64_t w = (int64_t)llround(0.5 * bt->fs);
    const float *wl = torsio_trace_channel(bt->t, "w_l"), *wr = torsio_trace_channel(bt->t, "w_r");
    double lim = bt->have_sc ? bt->sc.torsion_threshold : 5e3;
    for (int j = 0; j < nf; j++) {
        if (f[j].kind != kind)
            continue;
        int in = 0;
        for (int i = 0; i < bt->n_labels && !in; i++)
            in = bt->labels[i].kind == kind && f[j].start >= bt->labels[i].start - b &&
                 f[j].start <= bt->labels[i].end + g;
        if (in)
            continue;
        if (kind == TORSIO_BENCH_TORSION ? !bt->env : !wl && !wr) {
            (*unk)++; /* the trace holds no such truth */
            continue;
        }
        double pk = 0;
        for (int64_t k = f[j].start - w < 0 ? 0 : f[j].start - w; k < bt->n && k <= f[j].start + w;
             k++) {
            double v = kind == TORSIO_BENCH_TORSION
                           ? (bt->env ? bt->env[k] : 0)
                           : fmax(wl ? fabs(wl[k]) : 0, wr ? fabs(wr[k]) : 0);
            pk = v > pk ? v : pk;
        }
        *near += kind == TORSIO_BENCH_TORSION ? pk >= 0.5 * lim : pk >= 0.5;
    }
}

static int is_baseline(int d) { return d == BENCH_DET_BANDPASS || d == BENCH_DET_STFT; }

/* torsio's detector in one of its configurations */
static int is_torsio(int d)
{
    return d == BENCH_DET_TORSIO || d == BENCH_DET_TORSIO3 || d == BENCH_DET_TORSIO_LINES;
}

/* false alarms of kind (raised outside every window) that torsio marks unexplained stationary
 * tones (TORSIO_EVD_UNEXPLAINED): counted apart, so that the figures say what they are */
static int fa_unexplained(const bench_trace *bt, const bench_flags *f, int kind,
                          const torsio_bench_rule *r)
{
    int64_t b = (int64_t)llround(r->before_s * bt->fs), g = (int64_t)llround(r->grace_s * bt->fs);
    int n = 0;
    for (int j = 0; j < f->n; j++) {
        if (f->v[j].kind != kind || !bench_flag_unexplained(f, j))
            continue;
        int in = 0;
        for (int i = 0; i < bt->n_labels && !in; i++)
            in = bt->labels[i].kind == kind && f->v[j].start >= bt->labels[i].start - b &&
                 f->v[j].start <= bt->labels[i].end + g;
        n += !in;
    }
    return n;
}

/* ---- tune: the baselines' thresholds --------------------------------------------------------- */

static int tune(ctx *c, const bench_item *it, int n, char *msg, size_t len)
{
    double lv[NLV], cnt[BENCH_NDET][NLV];
    for (int j = 0; j < NLV; j++)
        lv[j] = 1e-3 * pow(1e5, (double)j / (NLV - 1));
    memset(cnt, 0, sizeof cnt);
    double secs = 0;
    for (int i = 0; i < n; i++) {
        bench_trace bt;
        if (bench_trace_load(it[i].path, c->o->simulated_controller, &bt, msg, len) != 0)
            return -1;
        bench_trace_unwear(&bt, it[i].wear, it[i].base_wheels);
        double band[3];
        float *st = malloc(sizeof(float) * (size_t)bt.n),
              *held = malloc(sizeof(float) * (size_t)bt.n);
        unsigned char *m = malloc((size_t)bt.n);
        int64_t warm = 0;
        if (!st || !held || !m || bench_band(&bt, band, &warm) != 0) {
            free(st);
            free(held);
            free(m);
            bench_trace_free(&bt);
            bench_msg(msg, len, "%s: out of memory or no detector plan", it[i].path);
            return -1;
        }
        label_mask(&bt, &c->o->rule, m);
        int64_t hold = (int64_t)llround(0.1 * bt.fs);
        for (int64_t k = 0; k < bt.n; k++)
            secs += (!m[k] && k >= warm) / bt.fs;
        for (int d = 0; d < BENCH_NDET; d++) {
            if (!c->sel[d] || !is_baseline(d))
                continue;
            bench_baseline_track(&bt, d, band, st, NULL);
            torsio_bench_hold_min(st, bt.n, hold, held);
            /* labelled time and the detector's warm-up (the filters' start transient) do not
             * count as nominal running */
            for (int64_t k = 0; k < bt.n; k++)
                if (m[k] || k < warm)
                    held[k] = 0;
            torsio_bench_upcross(held, bt.n, lv, NLV, cnt[d]);
        }
        free(st);
        free(held);
        free(m);
        bench_trace_free(&bt);
    }
    c->tune_h = secs / 3600.0;
    for (int d = 0; d < BENCH_NDET; d++)
        c->th_fa[d] = is_baseline(d) && c->sel[d]
                          ? torsio_bench_threshold(lv, cnt[d], NLV, c->tune_h, c->o->budget_per_h)
                          : NAN;
    return 0;
}

/* ---- one test trace ------------------------------------------------------------------------ */

static double first_prot(const bench_trace *bt, double lo_s, double hi_s)
{
    for (int k = 0; k < bt->n_as; k++)
        if (bt->as_time[k] >= lo_s && bt->as_time[k] <= hi_s)
            return bt->as_time[k];
    return NAN;
}

static int run_trace(ctx *c, const bench_item *item, int ti, char *msg, size_t len)
{
    const torsio_bench_accuracy_opts *o = c->o;
    bench_trace bt;
    if (bench_trace_load(item->path, o->simulated_controller, &bt, msg, len) != 0)
        return -1;
    bench_trace_unwear(&bt, item->wear, item->base_wheels);
    /* one event per episode: labels of a kind closer than the grace merge */
    bt.n_labels = torsio_bench_merge_labels(bt.labels, bt.n_labels,
                                            (int64_t)llround(o->rule.grace_s * bt.fs));
    double fs = bt.fs, Tfa = 3600.0 / o->budget_per_h;
    if (!c->noise_how[0]) {
        snprintf(c->noise_how, sizeof c->noise_how, "%s", bt.noise_how);
        c->amp_from_env = bt.iq_mode_env != NULL;
    }
    int64_t b = (int64_t)(o->rule.before_s * fs), g = (int64_t)(o->rule.grace_s * fs);
    int first_lab = c->nlab;
    /* labels */
    for (int i = 0; i < bt.n_labels; i++) {
        lab L;
        memset(&L, 0, sizeof L);
        L.trace = ti;
        L.kind = bt.labels[i].kind;
        L.start = bt.labels[i].start;
        L.end = bt.labels[i].end;
        L.fs = fs;
        L.is_short = (double)(L.end - L.start) < o->rule.min_len_s * fs;
        L.level = isfinite(item->drop_level) ? item->drop_level : bt.t->level_after;
        L.speed = bt.v && L.start < bt.n ? bt.v[L.start] : NAN;
        L.wear = item->wear;
        L.rw = bt.drive.r_w;
        snprintf(L.drive, sizeof L.drive, "%s", item->drive[0] ? item->drive : bt.drive.name);
        snprintf(L.protection, sizeof L.protection, "%s",
                 item->protection[0]
                     ? item->protection
                     : (bt.sc.antislip
                            ? (bt.sc.as_delay >= 0 && bt.sc.as_delay < 0.1 ? "fast" : "slow")
                            : "none"));
        L.cn0 = L.oracle = L.oracle0 = L.np = L.f_true = L.a_peak_kNm = NAN;
        L.t10 = -1;
        L.prot = L.prot_act = L.drop = NAN;
        int64_t e = L.end < bt.n ? L.end : bt.n;
        if (L.kind == TORSIO_BENCH_TORSION && bt.env) {
            double fsum = 0, pk = 0, a_th = bt.have_sc ? bt.sc.torsion_threshold : 5e3;
            int fn = 0;
            for (int64_t k = L.start; k < e; k++) {
                L.n_over += bt.env[k] > a_th;
                if (bt.env[k] > pk)
                    pk = bt.env[k];
                if (L.t10 < 0 && bt.env[k] > 10e3)
                    L.t10 = k;
                if (bt.ifreq && isfinite(bt.ifreq[k]) && bt.ifreq[k] > 0) {
                    fsum += bt.ifreq[k];
                    fn++;
                }
            }
            L.a_peak_kNm = pk / 1e3;
            L.iq_env_peak = NAN;
            if (bt.iq_mode_env) {
                double pi = 0;
                for (int64_t k = L.start; k < e; k++)
                    pi = fmax(pi, bt.iq_mode_env[k]);
                L.iq_env_peak = pi;
            }
            L.noise_rms = bt.noise_rms;
            L.sag_min = NAN;
            if (bt.iq_ref) {
                int64_t m = (int64_t)(0.01 * fs);
                for (int64_t k = L.start; k + m <= e; k += m) {
                    double sm = 0;
                    for (int64_t j = k; j < k + m; j++)
                        sm += bt.iq[j] - bt.iq_ref[j];
                    sm /= (double)m;
                    if (!(sm >= L.sag_min))
                        L.sag_min = sm;
                }
            }
            L.iq_per_axle = bt.iq_per_axle;
            L.iq_per_axle_pred = bt.iq_per_axle_pred;
            L.iq_per_axle_mech = bt.iq_per_axle_mech;
            L.f_true = fn ? fsum / fn : NAN;
            double N0 = noise_at(&bt, L.start, L.f_true);
            int64_t n_or = bt.n - L.start;
            double *I = malloc(sizeof(double) * (size_t)(n_or > 0 ? n_or : 1));
            double isum = 0;
            int64_t iw = (int64_t)(0.25 * fs), in = 0;
            for (int64_t k = 0; I && k < n_or; k++) {
                /* the oscillation in i1q: the simulator's envelope of the noise-free i1q at the
                 * mode where written, else the axle-torque envelope through the measured
                 * transfer */
                double a = bt.iq_mode_env ? bt.iq_mode_env[L.start + k]
                                          : bt.env[L.start + k] * bt.iq_per_axle;
                I[k] = 0.5 * a * a / N0;
                if (k < iw && L.start + k < e) {
                    isum += I[k];
                    in++;
                }
            }
            L.cn0 = in ? isum / (double)in : NAN;
            L.oracle = I ? torsio_bench_cusum_delay_varying(I, n_or, fs, Tfa) : NAN;
            L.oracle0 = torsio_bench_cusum_delay(L.cn0, Tfa);
            L.np = torsio_bench_np_window(L.cn0, Tfa, 0.5);
            free(I);
        }
        if (L.kind == TORSIO_BENCH_SLIP)
            L.prot = first_prot(&bt, (double)(L.start - b) / fs, (double)(L.end + g) / fs);
        if (isfinite(L.prot))
            L.prot -= (double)L.start / fs;
        L.prot_act = L.prot + (isfinite(bt.as_delay) ? bt.as_delay : 0.0);
        if (L.kind == TORSIO_BENCH_SLIP && isfinite(bt.t_drop)) {
            double on = (double)L.start / fs;
            int first = 1;
            for (int j = 0; j < bt.n_labels; j++)
                if (bt.labels[j].kind == TORSIO_BENCH_SLIP && bt.labels[j].start < L.start &&
                    (double)bt.labels[j].start / fs >= bt.t_drop - 0.5)
                    first = 0;
            if (first && on >= bt.t_drop - 0.5 && on <= bt.t_drop + 1.0)
                L.drop = bt.t_drop - on;
        }
        for (int d = 0; d < BENCH_NDET; d++) {
            L.hit[d] = 0;
            L.lat[d] = L.f_est[d] = L.a_est[d] = L.a_est_A[d] = NAN;
            L.fl_start[d] = L.fl_end[d] = -1;
            L.fl_env_pk[d] = L.fl_ienv_pk[d] = NAN;
        }
        if (push_lab(&c->labs, &c->nlab, &c->caplab, &L) != 0) {
            bench_trace_free(&bt);
            bench_msg(msg, len, "out of memory");
            return -1;
        }
    }
    double band[3] = {NAN, NAN, NAN};
    int64_t warm = 0;
    if (bench_band(&bt, band, &warm) != 0) {
        bench_trace_free(&bt);
        bench_msg(msg, len, "%s: the detector finds no plan for this drive", item->path);
        return -1;
    }
    float *st = malloc(sizeof(float) * (size_t)bt.n), *held = malloc(sizeof(float) * (size_t)bt.n),
          *fq = malloc(sizeof(float) * (size_t)bt.n);
    int hitbuf[512], covbuf[512];
    int nl = bt.n_labels < 512 ? bt.n_labels : 512;
    int any_label = bt.n_labels > 0;
    c->a.total_s += (double)bt.n / fs;
    if (!any_label)
        c->a.nom_s += (double)bt.n / fs;
    int rc = 0;
    int64_t hold = (int64_t)llround(0.1 * fs);
    double lim = bench_limit_A(&bt);
    for (int d = 0; d < BENCH_NDET && rc == 0; d++) {
        if (!c->sel[d])
            continue;
        /* NROC + 1 runs: the operating point, then the curve */
        for (int r = -1; r < NROC && rc == 0; r++) {
            bench_flags f = {0};
            if (is_torsio(d)) {
                if (d == BENCH_DET_TORSIO3 && (!bt.id || !bt.iq_ref))
                    break;
                double bud = r < 0 ? o->budget_per_h : roc_budget[r];
                rc = bench_run_torsio_lines(&bt, d == BENCH_DET_TORSIO3,
                                            d == BENCH_DET_TORSIO_LINES, bud, &f, NULL, msg, len);
            } else if (d == BENCH_DET_PHASES) {
                if (!bt.ia || !bt.ib)
                    break; /* no phase currents in this trace */
                double bud = r < 0 ? o->budget_per_h : roc_budget[r];
                rc = bench_run_torsio_phases(&bt, bud, &f, msg, len);
            } else if (is_baseline(d)) {
                if (!st || !held || !fq) {
                    rc = -1;
                    break;
                }
                if (r < 0) {
                    bench_baseline_track(&bt, d, band, st, d == BENCH_DET_STFT ? fq : NULL);
                    torsio_bench_hold_min(st, bt.n, hold, held);
                    for (int64_t k = 0; k < warm && k < bt.n; k++)
                        held[k] = 0; /* the same warm-up as torsio's detector */
                }
                double th = isfinite(c->th_fa[d]) ? fmax(c->th_fa[d], lim) : lim;
                if (r >= 0)
                    th *= roc_mult[r];
                torsio_bench_flag tmp[256];
                int nf = torsio_bench_flags_from(held, st, d == BENCH_DET_STFT ? fq : NULL, bt.n,
                                                 hold, th, TORSIO_BENCH_TORSION, tmp, 256, NULL);
                for (int k = 0; k < nf; k++) {
                    tmp[k].axle_kNm = tmp[k].amp_A / bt.iq_per_axle_pred / 1e3;
                    if (d == BENCH_DET_BANDPASS)
                        tmp[k].freq_hz = NAN;
                    bench_flags_push(&f, &tmp[k]);
                }
            } else if (d == BENCH_DET_PROTECTION) {
                if (r >= 0)
                    break;
                for (int k = 0; k < bt.n_as; k++) {
                    torsio_bench_flag x = {
                        TORSIO_BENCH_SLIP, (int64_t)llround(bt.as_time[k] * fs), -1, NAN, NAN, NAN};
                    bench_flags_push(&f, &x);
                }
            }
            if (rc != 0) {
                bench_flags_free(&f);
                break;
            }
            for (int kind = 0; kind < TORSIO_BENCH_KINDS; kind++) {
                if ((is_baseline(d) && kind != TORSIO_BENCH_TORSION) ||
                    (d == BENCH_DET_PROTECTION && kind != TORSIO_BENCH_SLIP))
                    continue;
                if (r >= 0 && kind != TORSIO_BENCH_TORSION)
                    continue;
                int64_t out = 0;
                int fa = torsio_bench_match(bt.labels, nl, f.v, f.n, kind, fs, bt.n, &o->rule,
                                            hitbuf, &out);
                torsio_bench_cover(bt.labels, nl, f.v, f.n, kind, fs, &o->rule, covbuf);
                if (r >= 0) {
                    int h = 0;
                    for (int i = 0; i < nl; i++)
                        h += bt.labels[i].kind == kind && !c->labs[first_lab + i].is_short &&
                             (hitbuf[i] >= 0 || covbuf[i] >= 0);
                    c->a.roc_hit[d][r] += h;
                    c->a.roc_fa[d][r] += fa;
                    c->a.roc_out_s[d][r] += (double)out / fs;
                    continue;
                }
                c->a.fa[d][kind] += fa;
                c->a.fa_unx[d][kind] += fa_unexplained(&bt, &f, kind, &o->rule);
                fa_truth(&bt, f.v, f.n, kind, &o->rule, &c->a.fa_near[d][kind],
                         &c->a.fa_unk[d][kind]);
                c->a.outside_s[d][kind] += (double)out / fs;
                if (!any_label)
                    c->a.fa_nom[d][kind] += fa;
                for (int i = 0; i < nl; i++) {
                    lab *L = &c->labs[first_lab + i];
                    if (L->kind != kind)
                        continue;
                    L->cov[d] = torsio_bench_flagged_in(f.v, f.n, kind, bt.labels[i].start,
                                                        bt.labels[i].end, bt.n);
                    L->cov_over[d] = kind == TORSIO_BENCH_TORSION
                                         ? flagged_over(&bt, f.v, f.n, kind, bt.labels[i].start,
                                                        bt.labels[i].end)
                                         : 0;
                    if (hitbuf[i] < 0 && covbuf[i] < 0)
                        continue;
                    const torsio_bench_flag *x = &f.v[hitbuf[i] >= 0 ? hitbuf[i] : covbuf[i]];
                    /* 1: raised in the window (a latency); 2: covered by a flag raised before */
                    L->hit[d] = hitbuf[i] >= 0 ? 1 : 2;
                    L->lat[d] = hitbuf[i] >= 0 ? (double)(x->start - L->start) / fs : NAN;
                    L->f_est[d] = x->freq_hz > 0 ? x->freq_hz : NAN;
                    L->a_est[d] = x->axle_kNm;
                    L->a_est_A[d] = x->amp_A;
                    L->fl_start[d] = x->start;
                    L->fl_end[d] = x->end;
                    if (kind == TORSIO_BENCH_TORSION && bt.env) {
                        int64_t k1 = x->end >= 0 && x->end < bt.n ? x->end : bt.n;
                        double p1 = 0, p2 = 0;
                        for (int64_t k = x->start; k < k1; k++) {
                            p1 = fmax(p1, bt.env[k]);
                            if (bt.iq_mode_env)
                                p2 = fmax(p2, bt.iq_mode_env[k]);
                        }
                        L->fl_env_pk[d] = p1 / 1e3;
                        L->fl_ienv_pk[d] = bt.iq_mode_env ? p2 : NAN;
                    }
                }
            }
            bench_flags_free(&f);
        }
    }
    if (c->ex_trace < 0)
        for (int i = 0; i < bt.n_labels; i++)
            if (bt.labels[i].kind == TORSIO_BENCH_TORSION) {
                c->ex_trace = ti;
                c->ex_wear = item->wear;
                memcpy(c->ex_base, item->base_wheels, sizeof c->ex_base);
                snprintf(c->ex_path, sizeof c->ex_path, "%s", item->path);
                break;
            }
    free(st);
    free(held);
    free(fq);
    bench_trace_free(&bt);
    return rc;
}

/* ---- summaries ------------------------------------------------------------------------------ */

typedef struct summ {
    int n, hits;         /* events at least min_len_s long; flagged (raised or covered) */
    int covered;         /* of hits: covered by a flag raised before the window (no latency) */
    int n_all, hits_all; /* every event, the short ones too */
    double recall_all;
    double recall, lat_med, lat_p90, lat_p99, per_med; /* [s], periods */
    double ratio_med;                                  /* median of latency / oracle */
    double ferr_med, aerr_med;                         /* [Hz], [%] */
    int n10, before10;                                 /* labels reaching 10 kN m; flagged before */
    int nprot, before_prot;                            /* labels the protection acted on */
    int before_act;       /* flagged before the protection acts (detection + reaction delay) */
    double prot_lead_med; /* median protection time - flag time [s] */
    double drop_lat_med;  /* median latency from the Level drop [s] (first slip label after it) */
    int ndrop;
    double coverage;      /* labelled time under a flag of the kind / labelled time (long labels) */
    double coverage_over; /* the same over the labelled time with the truth over the threshold */
    double over_share;    /* that time / the labelled time */
} summ;

typedef int (*lab_pred)(const lab *L, const void *arg);

static summ summarise(const ctx *c, int d, int kind, lab_pred pred, const void *arg)
{
    summ s;
    memset(&s, 0, sizeof s);
    int n = c->nlab;
    double *lat_v = malloc(sizeof(double) * (size_t)(n + 1)),
           *per = malloc(sizeof(double) * (size_t)(n + 1)),
           *rat = malloc(sizeof(double) * (size_t)(n + 1)),
           *fe = malloc(sizeof(double) * (size_t)(n + 1)),
           *ae = malloc(sizeof(double) * (size_t)(n + 1)),
           *pl = malloc(sizeof(double) * (size_t)(n + 1)),
           *dl = malloc(sizeof(double) * (size_t)(n + 1));
    int nlat = 0, nper = 0, nrat = 0, nfe = 0, nae = 0, npl = 0, ndl = 0;
    double cov_num = 0.0, cov_den = 0.0, covo_num = 0.0, covo_den = 0.0;
    for (int i = 0; lat_v && per && rat && fe && ae && pl && dl && i < n; i++) {
        const lab *L = &c->labs[i];
        if (L->kind != kind || (pred && !pred(L, arg)))
            continue;
        s.n_all++;
        s.hits_all += L->hit[d] != 0;
        if (L->is_short)
            continue; /* shorter than the minimum duration: counted apart */
        s.n++;
        cov_num += (double)L->cov[d];
        cov_den += (double)(L->end - L->start);
        covo_num += (double)L->cov_over[d];
        covo_den += (double)L->n_over;
        /* raised in the window: a latency; covered by a flag raised before: flagged, and before
         * anything the label holds */
        int raised = L->hit[d] == 1, flagged = L->hit[d] != 0;
        double lat = raised ? L->lat[d] : -INFINITY;
        if (kind == TORSIO_BENCH_TORSION && L->t10 >= 0) {
            s.n10++;
            if (flagged && L->start + (raised ? (int64_t)llround(lat * L->fs) : 0) <= L->t10)
                s.before10++;
        }
        if (kind == TORSIO_BENCH_SLIP && isfinite(L->prot)) {
            s.nprot++;
            if (flagged && lat < L->prot)
                s.before_prot++;
            if (flagged && lat < L->prot_act)
                s.before_act++;
            if (raised)
                pl[npl++] = L->prot - lat;
        }
        if (isfinite(L->drop))
            s.ndrop++;
        if (!flagged)
            continue;
        s.hits++;
        if (!raised) {
            s.covered++;
            continue;
        }
        if (isfinite(L->drop))
            dl[ndl++] = lat - L->drop;
        lat_v[nlat++] = lat;
        if (isfinite(L->f_true))
            per[nper++] = lat * L->f_true;
        if (isfinite(L->oracle) && L->oracle > 0)
            rat[nrat++] = lat / L->oracle;
        if (isfinite(L->f_est[d]) && isfinite(L->f_true))
            fe[nfe++] = fabs(L->f_est[d] - L->f_true);
        if (isfinite(L->a_est[d]) && isfinite(L->a_peak_kNm) && L->a_peak_kNm > 0)
            ae[nae++] = 100.0 * fabs(L->a_est[d] - L->a_peak_kNm) / L->a_peak_kNm;
    }
    s.recall = s.n ? (double)s.hits / s.n : NAN;
    s.coverage = cov_den > 0 ? cov_num / cov_den : NAN;
    s.coverage_over = covo_den > 0 ? covo_num / covo_den : NAN;
    s.over_share = cov_den > 0 && covo_den > 0 ? covo_den / cov_den : NAN;
    s.recall_all = s.n_all ? (double)s.hits_all / s.n_all : NAN;
    s.lat_med = bench_pct(lat_v, nlat, 50);
    s.lat_p90 = bench_pct(lat_v, nlat, 90);
    s.lat_p99 = bench_pct(lat_v, nlat, 99);
    s.per_med = bench_pct(per, nper, 50);
    s.ratio_med = bench_pct(rat, nrat, 50);
    s.ferr_med = bench_pct(fe, nfe, 50);
    s.aerr_med = bench_pct(ae, nae, 50);
    s.prot_lead_med = bench_pct(pl, npl, 50);
    s.drop_lat_med = bench_pct(dl, ndl, 50);
    free(lat_v);
    free(per);
    free(rat);
    free(fe);
    free(ae);
    free(pl);
    free(dl);
    return s;
}

/* oracle summary over the labels of a kind: median/p90/p99 of a field */
static void oracle_pct(const ctx *c, int which, double out[3])
{
    double *v = malloc(sizeof(double) * (size_t)(c->nlab + 1));
    int m = 0;
    for (int i = 0; v && i < c->nlab; i++) {
        const lab *L = &c->labs[i];
        double x = which == 0 ? L->oracle : (which == 1 ? L->oracle0 : L->np);
        if (L->kind == TORSIO_BENCH_TORSION && !L->is_short && isfinite(x))
            v[m++] = x;
    }
    out[0] = bench_pct(v, m, 50);
    out[1] = bench_pct(v, m, 90);
    out[2] = bench_pct(v, m, 99);
    free(v);
}

/* breakdowns: a dimension maps a label to a bin name */
typedef struct dim {
    const char *name;
    void (*bin)(const lab *L, char *out, size_t len);
} dim;

static void bin_cn0(const lab *L, char *o, size_t n)
{
    if (!isfinite(L->cn0)) {
        snprintf(o, n, "n/a");
        return;
    }
    double db = 10 * log10(L->cn0);
    int lo = (int)floor(db / 5.0) * 5;
    snprintf(o, n, "%d-%d dB-Hz", lo, lo + 5);
}
static void bin_level(const lab *L, char *o, size_t n)
{
    if (isfinite(L->level))
        snprintf(o, n, "Level %.2f", floor(L->level * 20 + 0.5) / 20);
    else
        snprintf(o, n, "Level n/a");
}
static void bin_speed(const lab *L, char *o, size_t n)
{
    static const double e[] = {0, 10, 20, 40, 1e9};
    for (int k = 0; k < 4; k++)
        if (L->speed < e[k + 1]) {
            if (k == 3)
                snprintf(o, n, ">= 40 m/s");
            else
                snprintf(o, n, "%.0f-%.0f m/s", e[k], e[k + 1]);
            return;
        }
    snprintf(o, n, "speed n/a");
}
static void bin_wear(const lab *L, char *o, size_t n)
{
    if (isfinite(L->wear))
        snprintf(o, n, "wear %.2f", floor(L->wear * 4 + 0.5) / 4);
    else
        snprintf(o, n, "r_w %.3f m", L->rw);
}
static void bin_prot(const lab *L, char *o, size_t n) { snprintf(o, n, "%s", L->protection); }
static void bin_drive(const lab *L, char *o, size_t n) { snprintf(o, n, "%s", L->drive); }
/* Whether any detector fed i1q alone could flag the label before its end at the set's false-alarm
 * budget: the sequential (CUSUM) bound with the label's varying C/N0 against its length. The
 * labels the bound catches only after their end, or never, are out of reach of every detector of
 * i1q; the recall over the others is the share of the reachable labels a detector finds. */
static void bin_reach(const lab *L, char *o, size_t n)
{
    if (L->kind != TORSIO_BENCH_TORSION || !isfinite(L->cn0))
        snprintf(o, n, "n/a");
    else if (isfinite(L->oracle) && L->oracle <= (double)(L->end - L->start) / L->fs)
        snprintf(o, n, "bound within the label");
    else
        snprintf(o, n, "bound after the label or never");
}

static const dim dims[] = {{"C/N0 at the mode (first 0.25 s)", bin_cn0},
                           {"Level after the drop", bin_level},
                           {"speed at onset", bin_speed},
                           {"wheel wear", bin_wear},
                           {"protection", bin_prot},
                           {"drive", bin_drive},
                           {"sequential bound", bin_reach}};
#define NDIMS (sizeof dims / sizeof dims[0])

typedef struct bin_arg {
    const dim *d;
    const char *name;
} bin_arg;

static int in_bin(const lab *L, const void *arg)
{
    const bin_arg *b = arg;
    char s[64];
    b->d->bin(L, s, sizeof s);
    return strcmp(s, b->name) == 0;
}

/* distinct bin names of a dimension for a kind, sorted; returns the count */
static int bins_of(const ctx *c, const dim *d, int kind, char (*names)[64], int cap)
{
    int m = 0;
    for (int i = 0; i < c->nlab; i++) {
        if (c->labs[i].kind != kind)
            continue;
        char s[64];
        d->bin(&c->labs[i], s, sizeof s);
        int f = 0;
        for (int k = 0; k < m && !f; k++)
            f = strcmp(names[k], s) == 0;
        if (!f && m < cap)
            snprintf(names[m++], 64, "%s", s);
    }
    for (int i = 0; i < m; i++) /* insertion sort, numbers inside compare as text: fine here */
        for (int j = i + 1; j < m; j++)
            if (strcmp(names[j], names[i]) < 0) {
                char t[64];
                memcpy(t, names[i], 64);
                memcpy(names[i], names[j], 64);
                memcpy(names[j], t, 64);
            }
    return m;
}

static int applies(int d, int kind)
{
    if (is_baseline(d))
        return kind == TORSIO_BENCH_TORSION;
    if (d == BENCH_DET_PROTECTION)
        return kind == TORSIO_BENCH_SLIP;
    return 1;
}

static const char *kind_name(int k) { return k == TORSIO_BENCH_TORSION ? "torsion" : "slip"; }

static double per_h(int n, double s) { return s > 0 ? n / (s / 3600.0) : NAN; }

/* Markdown number or "n/a" */
static const char *fmtd(char *b, size_t n, const char *fmt, double x)
{
    if (!isfinite(x))
        snprintf(b, n, "n/a");
    else
        snprintf(b, n, fmt, x);
    return b;
}

static void report_md(const ctx *c, FILE *f)
{
    const torsio_bench_accuracy_opts *o = c->o;
    char b1[32], b2[32], b3[32], b4[32], b5[32], b6[32], b7[32], b8[32];
    fprintf(f, "# torsio bench accuracy\n\n");
    fprintf(f,
            "Set `%s`: %d test traces (%.2f h, %.2f h of them without any label), %d tune "
            "traces (%.2f h of nominal running). %s\n\n",
            o->dir, c->n_test, c->a.total_s / 3600, c->a.nom_s / 3600, c->n_tune, c->tune_h,
            c->split_how);
    fprintf(f, "Drive given to the detectors: the sidecar's, wheel wear undone, with %s.\n\n",
            o->simulated_controller
                ? "the current controller each scenario ran (--simulated-controller)"
                : "the drive file's current controller (not the scenario's motor.* keys)");
    fprintf(f,
            "Matching rule: labels of a kind less than %.2f s apart are one event; a flag hits "
            "an event of its kind if raised within [onset - %.2f s, end + %.2f s]; the earliest "
            "is the detection and gives the latency; an event during which a flag raised "
            "before its window is still up counts as flagged (covered, no latency); time covered "
            "is the labelled time (events at least the minimum length) under a flag of the kind, "
            "from its raise to the event's end, over all labelled time; flags "
            "outside every window are false alarms, counted per hour of time outside the "
            "windows. Recall, latency and the targets are over events at least %.2f s long "
            "(the detectors' minimum duration); (all) includes the shorter ones. "
            "False-alarm budget %.3g per hour (torsio's detector: its false_alarm_per_h; "
            "baselines: threshold from the tune split's nominal running).\n\n",
            o->rule.grace_s, o->rule.before_s, o->rule.grace_s, o->rule.min_len_s, o->budget_per_h);
    fprintf(f,
            "Latency limit: C/N0 per torsion label, C from %s, N0 from %s, plus interference "
            "lines within 2 Hz of the mode; T_FA = %.0f s.\n\n",
            c->amp_from_env ? "the simulator's i1q envelope at the mode (i1q_mode_env)"
                            : "the axle-torque envelope x the measured i1q per axle torque",
            c->noise_how, 3600.0 / o->budget_per_h);
    fprintf(f, "| detector | what | threshold from the budget [A] |\n|---|---|---|\n");
    for (int d = 0; d < BENCH_NDET; d++)
        if (c->sel[d])
            fprintf(f, "| %s | %s | %s |\n", bench_det_name[d], bench_det_what[d],
                    is_baseline(d) ? fmtd(b1, sizeof b1, "%.3f", c->th_fa[d]) : "-");
    fprintf(f, "\nBaselines flag at max(threshold from the budget, the 5 kN m limit through the "
               "linear model's i1q per axle torque) held for 0.1 s, torsio's minimum duration.\n");
    for (int kind = TORSIO_BENCH_TORSION; kind >= 0; kind--) {
        fprintf(f, "\n## %s\n\n", kind == TORSIO_BENCH_TORSION ? "Torsional oscillation" : "Slip");
        fprintf(
            f,
            "| detector | events (all) | recall (all) [covered] / time covered | latency median / "
            "p90 / p99 "
            "[ms] | median "
            "[periods] | %s | false alarms | per h outside labels | per h, label-free "
            "traces | %s |\n|---|---|---|---|---|---|---|---|---|---|\n",
            kind == TORSIO_BENCH_TORSION ? "median latency / oracle"
                                         : "flagged before the protection detects / acts",
            kind == TORSIO_BENCH_TORSION ? "freq. error median [Hz] / axle-torque error "
                                           "median [%] / flagged before 10 kN m"
                                         : "median lead on the protection's detection [ms] / "
                                           "median latency from the Level drop [ms]");
        for (int d = 0; d < BENCH_NDET; d++) {
            if (!c->sel[d] || !applies(d, kind))
                continue;
            summ s = summarise(c, d, kind, NULL, NULL);
            char extra[128], mid[64];
            if (kind == TORSIO_BENCH_TORSION) {
                snprintf(extra, sizeof extra, "%s / %s / %d of %d",
                         fmtd(b1, sizeof b1, "%.2f", s.ferr_med),
                         fmtd(b2, sizeof b2, "%.0f", s.aerr_med), s.before10, s.n10);
                snprintf(mid, sizeof mid, "%s", fmtd(b3, sizeof b3, "%.2f", s.ratio_med));
            } else {
                snprintf(extra, sizeof extra, "%s / %s",
                         fmtd(b1, sizeof b1, "%.0f", 1e3 * s.prot_lead_med),
                         fmtd(b2, sizeof b2, "%.0f", 1e3 * s.drop_lat_med));
                snprintf(mid, sizeof mid, "%d / %d of %d", s.before_prot, s.before_act, s.nprot);
            }
            char rc[160], b9[32], b10[32];
            snprintf(rc, sizeof rc, "%s (%s) [%d] / %s", fmtd(b4, sizeof b4, "%.3f", s.recall),
                     fmtd(b9, sizeof b9, "%.3f", s.recall_all), s.covered,
                     fmtd(b10, sizeof b10, "%.3f", s.coverage));
            fprintf(f, "| %s | %d (%d) | %s | %s / %s / %s | %s | %s | %d | %s | %s | %s |\n",
                    bench_det_name[d], s.n, s.n_all, rc,
                    fmtd(b5, sizeof b5, "%.0f", 1e3 * s.lat_med),
                    fmtd(b6, sizeof b6, "%.0f", 1e3 * s.lat_p90),
                    fmtd(b7, sizeof b7, "%.0f", 1e3 * s.lat_p99),
                    fmtd(b8, sizeof b8, "%.1f", s.per_med), mid, c->a.fa[d][kind],
                    fmtd(b1, sizeof b1, "%.3g", per_h(c->a.fa[d][kind], c->a.outside_s[d][kind])),
                    fmtd(b2, sizeof b2, "%.3g", per_h(c->a.fa_nom[d][kind], c->a.nom_s)), extra);
        }
        if (kind == TORSIO_BENCH_TORSION) {
            double p[3][3];
            for (int w = 0; w < 3; w++)
                oracle_pct(c, w, p[w]);
            static const char *const on[] = {"oracle: CUSUM bound, the label's C/N0 as it grows",
                                             "oracle: (ln(T_FA I) - 1)/I, C/N0 of the first 0.25 s",
                                             "oracle: fixed-window Neyman-Pearson, P_D 0.5"};
            for (int w = 0; w < 3; w++)
                fprintf(f, "| %s | | | %s / %s / %s | | 1 | | | | |\n", on[w],
                        fmtd(b1, sizeof b1, "%.0f", 1e3 * p[w][0]),
                        fmtd(b2, sizeof b2, "%.0f", 1e3 * p[w][1]),
                        fmtd(b3, sizeof b3, "%.0f", 1e3 * p[w][2]));
        }
        fprintf(f, "\nFalse alarms with the truth %s within 0.5 s of the raise:",
                kind == TORSIO_BENCH_TORSION
                    ? "axle-torque envelope at or above half the limit (an oscillation near it)"
                    : "slip velocity at or above 0.5 m/s (a wheel slipping, creep short of the "
                      "adhesion peak)");
        const char *unk_what = kind == TORSIO_BENCH_TORSION
                                   ? "the axle-torque envelope"
                                   : "the wheels' slip velocities w_l, w_r";
        for (int d = 0; d < BENCH_NDET; d++)
            if (c->sel[d] && applies(d, kind)) {
                const int u = c->a.fa_unk[d][kind], n = c->a.fa[d][kind];
                if (u > 0 && u == n)
                    fprintf(f, " %s n/a (%d in traces without %s);", bench_det_name[d], u,
                            unk_what);
                else if (u > 0)
                    fprintf(f, " %s %d of %d (%d more in traces without %s: not known);",
                            bench_det_name[d], c->a.fa_near[d][kind], n - u, u, unk_what);
                else
                    fprintf(f, " %s %d of %d;", bench_det_name[d], c->a.fa_near[d][kind], n);
            }
        if (kind == TORSIO_BENCH_TORSION) {
            fprintf(f, "\n\nFalse alarms that torsio's detector marks unexplained stationary tones "
                       "(one event per in-band tone over the limit that nothing explains: a "
                       "protection errs on the safe side; listing the tone's frequency as a known "
                       "line explains it):");
            for (int d = 0; d < BENCH_NDET; d++)
                if (c->sel[d] && is_torsio(d))
                    fprintf(f, " %s %d of %d (%s per h; the others %s per h);", bench_det_name[d],
                            c->a.fa_unx[d][kind], c->a.fa[d][kind],
                            fmtd(b1, sizeof b1, "%.3g",
                                 per_h(c->a.fa_unx[d][kind], c->a.outside_s[d][kind])),
                            fmtd(b2, sizeof b2, "%.3g",
                                 per_h(c->a.fa[d][kind] - c->a.fa_unx[d][kind],
                                       c->a.outside_s[d][kind])));
            fprintf(f, "\n\nTime covered while the truth axle-torque envelope is over the "
                       "threshold (events merged across gaps shorter than the grace hold time "
                       "under it, which a flag that clears after the fall does not cover):");
            for (int d = 0; d < BENCH_NDET; d++)
                if (c->sel[d] && applies(d, kind)) {
                    summ s = summarise(c, d, kind, NULL, NULL);
                    fprintf(f, " %s %s (the truth over the threshold in %s of the labelled time);",
                            bench_det_name[d], fmtd(b1, sizeof b1, "%.3f", s.coverage_over),
                            fmtd(b2, sizeof b2, "%.3f", s.over_share));
                }
        }
        fprintf(f, "\n\n");
        for (size_t k = 0; k < NDIMS; k++) {
            char names[32][64];
            int nb = bins_of(c, &dims[k], kind, names, 32);
            if (nb == 0)
                continue;
            fprintf(f, "\nBy %s (recall, median latency ms):\n\n| %s | labels |", dims[k].name,
                    dims[k].name);
            for (int d = 0; d < BENCH_NDET; d++)
                if (c->sel[d] && applies(d, kind))
                    fprintf(f, " %s |", bench_det_name[d]);
            fprintf(f, "%s\n|---|---|", kind == TORSIO_BENCH_TORSION ? " oracle ms |" : "");
            for (int d = 0; d < BENCH_NDET; d++)
                if (c->sel[d] && applies(d, kind))
                    fprintf(f, "---|");
            fprintf(f, "%s\n", kind == TORSIO_BENCH_TORSION ? "---|" : "");
            for (int j = 0; j < nb; j++) {
                bin_arg ba = {&dims[k], names[j]};
                int nn = 0;
                double orc[64];
                int no = 0;
                for (int i = 0; i < c->nlab; i++)
                    if (c->labs[i].kind == kind && !c->labs[i].is_short &&
                        in_bin(&c->labs[i], &ba)) {
                        nn++;
                        if (isfinite(c->labs[i].oracle) && no < 64)
                            orc[no++] = c->labs[i].oracle;
                    }
                fprintf(f, "| %s | %d |", names[j], nn);
                for (int d = 0; d < BENCH_NDET; d++) {
                    if (!c->sel[d] || !applies(d, kind))
                        continue;
                    summ s = summarise(c, d, kind, in_bin, &ba);
                    fprintf(f, " %s, %s |", fmtd(b1, sizeof b1, "%.2f", s.recall),
                            fmtd(b2, sizeof b2, "%.0f", 1e3 * s.lat_med));
                }
                if (kind == TORSIO_BENCH_TORSION)
                    fprintf(f, " %s |", fmtd(b1, sizeof b1, "%.0f", 1e3 * bench_pct(orc, no, 50)));
                fprintf(f, "\n");
            }
        }
    }
    /* targets (issue 10), reported, never asserted */
    fprintf(f, "\n## Targets\n\n");
    for (int d = 0; d < BENCH_NDET; d++) {
        if (!c->sel[d] || !(is_torsio(d) || d == BENCH_DET_PHASES))
            continue;
        summ t = summarise(c, d, TORSIO_BENCH_TORSION, NULL, NULL);
        summ s = summarise(c, d, TORSIO_BENCH_SLIP, NULL, NULL);
        double fa10 =
            10 * per_h(c->a.fa[d][TORSIO_BENCH_TORSION], c->a.outside_s[d][TORSIO_BENCH_TORSION]);
        fprintf(f,
                "- %s: torsion recall %s (target >= 0.99) with %s false alarms per 10 h "
                "(target <= 1); median latency %s x the oracle (target <= 2); flagged before "
                "10 kN m in %d of %d (%s, target >= 90 %%); slip flagged before the protection "
                "acts in %d of %d (%s, target >= 90 %%; before it detects: %d), median latency %s "
                "ms after the slip onset (creep past the peak) and %s ms after the Level drop "
                "(target <= 50 ms).\n",
                bench_det_name[d], fmtd(b1, sizeof b1, "%.3f", t.recall),
                fmtd(b2, sizeof b2, "%.2f", fa10), fmtd(b3, sizeof b3, "%.2f", t.ratio_med),
                t.before10, t.n10,
                fmtd(b4, sizeof b4, "%.0f %%", t.n10 ? 100.0 * t.before10 / t.n10 : NAN),
                s.before_act, s.nprot,
                fmtd(b5, sizeof b5, "%.0f %%", s.nprot ? 100.0 * s.before_act / s.nprot : NAN),
                s.before_prot, fmtd(b6, sizeof b6, "%.0f", 1e3 * s.lat_med),
                fmtd(b7, sizeof b7, "%.0f", 1e3 * s.drop_lat_med));
    }
}

static cJSON *num(double x) { return isfinite(x) ? cJSON_CreateNumber(x) : cJSON_CreateNull(); }

static cJSON *summ_json(const summ *s)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "labels", s->n);
    cJSON_AddNumberToObject(o, "hits", s->hits);
    cJSON_AddNumberToObject(o, "covered", s->covered);
    cJSON_AddNumberToObject(o, "labels_all", s->n_all);
    cJSON_AddNumberToObject(o, "hits_all", s->hits_all);
    cJSON_AddItemToObject(o, "recall_all", num(s->recall_all));
    cJSON_AddItemToObject(o, "recall", num(s->recall));
    cJSON_AddItemToObject(o, "coverage", num(s->coverage));
    cJSON_AddItemToObject(o, "coverage_over", num(s->coverage_over));
    cJSON_AddItemToObject(o, "over_share", num(s->over_share));
    cJSON_AddItemToObject(o, "latency_median_ms", num(1e3 * s->lat_med));
    cJSON_AddItemToObject(o, "latency_p90_ms", num(1e3 * s->lat_p90));
    cJSON_AddItemToObject(o, "latency_p99_ms", num(1e3 * s->lat_p99));
    cJSON_AddItemToObject(o, "latency_median_periods", num(s->per_med));
    cJSON_AddItemToObject(o, "latency_over_oracle_median", num(s->ratio_med));
    cJSON_AddItemToObject(o, "freq_error_median_hz", num(s->ferr_med));
    cJSON_AddItemToObject(o, "axle_torque_error_median_pct", num(s->aerr_med));
    cJSON_AddNumberToObject(o, "labels_over_10kNm", s->n10);
    cJSON_AddNumberToObject(o, "flagged_before_10kNm", s->before10);
    cJSON_AddNumberToObject(o, "labels_with_protection", s->nprot);
    cJSON_AddNumberToObject(o, "flagged_before_protection_detects", s->before_prot);
    cJSON_AddNumberToObject(o, "flagged_before_protection_acts", s->before_act);
    cJSON_AddItemToObject(o, "lead_on_protection_median_ms", num(1e3 * s->prot_lead_med));
    cJSON_AddNumberToObject(o, "labels_after_level_drop", s->ndrop);
    cJSON_AddItemToObject(o, "latency_from_level_drop_median_ms", num(1e3 * s->drop_lat_med));
    return o;
}

static char *report_json(const ctx *c)
{
    const torsio_bench_accuracy_opts *o = c->o;
    cJSON *r = cJSON_CreateObject();
    cJSON_AddStringToObject(r, "format", "torsio-bench-accuracy");
    cJSON_AddStringToObject(r, "set", o->dir);
    cJSON_AddStringToObject(r, "split", c->split_how);
    cJSON_AddNumberToObject(r, "test_traces", c->n_test);
    cJSON_AddNumberToObject(r, "tune_traces", c->n_tune);
    cJSON_AddNumberToObject(r, "test_hours", c->a.total_s / 3600);
    cJSON_AddNumberToObject(r, "test_label_free_hours", c->a.nom_s / 3600);
    cJSON_AddNumberToObject(r, "tune_nominal_hours", c->tune_h);
    cJSON_AddNumberToObject(r, "budget_per_h", o->budget_per_h);
    cJSON_AddStringToObject(r, "detector_controller",
                            o->simulated_controller ? "as simulated" : "drive file");
    cJSON *ru = cJSON_AddObjectToObject(r, "rule");
    cJSON_AddNumberToObject(ru, "before_s", o->rule.before_s);
    cJSON_AddNumberToObject(ru, "grace_s", o->rule.grace_s);
    cJSON_AddNumberToObject(ru, "min_len_s", o->rule.min_len_s);
    cJSON *dets = cJSON_AddObjectToObject(r, "detectors");
    for (int d = 0; d < BENCH_NDET; d++) {
        if (!c->sel[d])
            continue;
        cJSON *x = cJSON_AddObjectToObject(dets, bench_det_name[d]);
        cJSON_AddStringToObject(x, "what", bench_det_what[d]);
        cJSON_AddItemToObject(x, "threshold_A", num(c->th_fa[d]));
        for (int kind = 0; kind < TORSIO_BENCH_KINDS; kind++) {
            if (!applies(d, kind))
                continue;
            summ s = summarise(c, d, kind, NULL, NULL);
            cJSON *k = summ_json(&s);
            cJSON_AddNumberToObject(k, "false_alarms", c->a.fa[d][kind]);
            /* null when some false alarms were in traces without the truth (not known) */
            if (c->a.fa_unk[d][kind] > 0)
                cJSON_AddNullToObject(k, "false_alarms_near");
            else
                cJSON_AddNumberToObject(k, "false_alarms_near", c->a.fa_near[d][kind]);
            cJSON_AddNumberToObject(k, "false_alarms_near_unknown", c->a.fa_unk[d][kind]);
            if (is_torsio(d))
                cJSON_AddNumberToObject(k, "false_alarms_unexplained", c->a.fa_unx[d][kind]);
            cJSON_AddItemToObject(k, "false_alarms_per_h",
                                  num(per_h(c->a.fa[d][kind], c->a.outside_s[d][kind])));
            cJSON_AddItemToObject(k, "false_alarms_per_h_label_free",
                                  num(per_h(c->a.fa_nom[d][kind], c->a.nom_s)));
            cJSON *bd = cJSON_AddObjectToObject(k, "breakdown");
            for (size_t m = 0; m < NDIMS; m++) {
                char names[32][64];
                int nb = bins_of(c, &dims[m], kind, names, 32);
                cJSON *dm = cJSON_AddObjectToObject(bd, dims[m].name);
                for (int j = 0; j < nb; j++) {
                    bin_arg ba = {&dims[m], names[j]};
                    summ sb = summarise(c, d, kind, in_bin, &ba);
                    cJSON_AddItemToObject(dm, names[j], summ_json(&sb));
                }
            }
            cJSON_AddItemToObject(x, kind_name(kind), k);
        }
        if (d != BENCH_DET_PROTECTION) {
            cJSON *roc = cJSON_AddArrayToObject(x, "torsion_curve");
            for (int q = 0; q < NROC && c->a.roc_n; q++) {
                cJSON *p = cJSON_CreateObject();
                if (is_baseline(d))
                    cJSON_AddNumberToObject(p, "threshold_factor", roc_mult[q]);
                else
                    cJSON_AddNumberToObject(p, "false_alarm_per_h_setting", roc_budget[q]);
                cJSON_AddNumberToObject(p, "hits", c->a.roc_hit[d][q]);
                cJSON_AddNumberToObject(p, "false_alarms", c->a.roc_fa[d][q]);
                cJSON_AddItemToObject(p, "false_alarms_per_h",
                                      num(per_h(c->a.roc_fa[d][q], c->a.roc_out_s[d][q])));
                cJSON_AddItemToArray(roc, p);
            }
        }
    }
    double p[3][3];
    for (int w = 0; w < 3; w++)
        oracle_pct(c, w, p[w]);
    cJSON *orc = cJSON_AddObjectToObject(r, "oracle_torsion_ms");
    static const char *const on[] = {"cusum_varying", "cusum_constant", "neyman_pearson"};
    for (int w = 0; w < 3; w++) {
        cJSON *x = cJSON_AddObjectToObject(orc, on[w]);
        cJSON_AddItemToObject(x, "median", num(1e3 * p[w][0]));
        cJSON_AddItemToObject(x, "p90", num(1e3 * p[w][1]));
        cJSON_AddItemToObject(x, "p99", num(1e3 * p[w][2]));
    }
    cJSON *tr = cJSON_AddArrayToObject(r, "traces");
    for (int i = 0; i < c->n_test; i++)
        cJSON_AddItemToArray(tr, cJSON_CreateString(c->test[i].path));
    /* every label, for plots and checks of one's own (trace: index into traces) */
    cJSON *la = cJSON_AddArrayToObject(r, "labels");
    for (int i = 0; i < c->nlab; i++) {
        const lab *L = &c->labs[i];
        cJSON *x = cJSON_CreateObject();
        cJSON_AddNumberToObject(x, "trace", L->trace);
        cJSON_AddStringToObject(x, "kind", kind_name(L->kind));
        cJSON_AddNumberToObject(x, "onset_s", (double)L->start / L->fs);
        cJSON_AddNumberToObject(x, "end_s", (double)L->end / L->fs);
        cJSON_AddBoolToObject(x, "short", L->is_short);
        cJSON_AddItemToObject(x, "cn0_dBHz", num(isfinite(L->cn0) ? 10 * log10(L->cn0) : NAN));
        cJSON_AddItemToObject(x, "oracle_ms", num(1e3 * L->oracle));
        cJSON_AddItemToObject(x, "np_ms", num(1e3 * L->np));
        cJSON_AddItemToObject(x, "f_true_hz", num(L->f_true));
        cJSON_AddItemToObject(x, "peak_axle_kNm", num(L->a_peak_kNm));
        cJSON_AddItemToObject(x, "level", num(L->level));
        cJSON_AddItemToObject(x, "speed_mps", num(L->speed));
        cJSON_AddItemToObject(x, "protection_detects_ms", num(1e3 * L->prot));
        /* flagged: "raised" in the label's window (latency_ms its latency), "before" (covered by
         * a flag raised before the window opened: a hit without a latency), "missed" */
        cJSON *lt = cJSON_AddObjectToObject(x, "latency_ms");
        cJSON *lf = cJSON_AddObjectToObject(x, "flagged");
        for (int d = 0; d < BENCH_NDET; d++)
            if (c->sel[d] && applies(d, L->kind)) {
                cJSON_AddItemToObject(lt, bench_det_name[d],
                                      num(L->hit[d] ? 1e3 * L->lat[d] : NAN));
                cJSON_AddStringToObject(lf, bench_det_name[d],
                                        L->hit[d] == 1   ? "raised"
                                        : L->hit[d] == 2 ? "before"
                                                         : "missed");
            }
        if (L->kind == TORSIO_BENCH_TORSION) {
            cJSON_AddItemToObject(x, "peak_iq_mode_env_A", num(L->iq_env_peak));
            cJSON_AddItemToObject(x, "noise_rms_A", num(L->noise_rms));
            cJSON_AddItemToObject(x, "sag_min_A", num(L->sag_min));
            cJSON_AddItemToObject(x, "iq_per_axle_A_per_kNm", num(1e3 * L->iq_per_axle));
            cJSON_AddItemToObject(x, "iq_per_axle_pred_A_per_kNm", num(1e3 * L->iq_per_axle_pred));
            /* the same without the reference's band content (null on older traces) */
            cJSON_AddItemToObject(x, "iq_per_axle_mech_A_per_kNm", num(1e3 * L->iq_per_axle_mech));
            cJSON *ea = cJSON_AddObjectToObject(x, "est");
            for (int d = 0; d < BENCH_NDET; d++)
                if (c->sel[d] && applies(d, L->kind) && L->hit[d]) {
                    cJSON *y = cJSON_AddObjectToObject(ea, bench_det_name[d]);
                    cJSON_AddItemToObject(y, "axle_kNm", num(L->a_est[d]));
                    cJSON_AddItemToObject(y, "amp_A", num(L->a_est_A[d]));
                    cJSON_AddItemToObject(y, "freq_hz", num(L->f_est[d]));
                    cJSON_AddItemToObject(y, "flag_start_s", num((double)L->fl_start[d] / L->fs));
                    cJSON_AddItemToObject(y, "flag_peak_axle_kNm", num(L->fl_env_pk[d]));
                    cJSON_AddItemToObject(y, "flag_peak_iq_mode_env_A", num(L->fl_ienv_pk[d]));
                    cJSON_AddItemToObject(
                        y, "flag_end_s",
                        num(L->fl_end[d] >= 0 ? (double)L->fl_end[d] / L->fs : NAN));
                }
        }
        cJSON_AddItemToArray(la, x);
    }
    char *s = cJSON_Print(r);
    cJSON_Delete(r);
    return s;
}

/* ---- plots ---------------------------------------------------------------------------------- */

typedef struct outf {
    FILE *f;
    char path[4200], tmp[4300];
} outf;

static int of_open(outf *o, const char *dir, const char *name)
{
    snprintf(o->path, sizeof o->path, "%s/%s", dir, name);
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp.%ld", o->path, (long)getpid());
    o->f = fopen(o->tmp, "w");
    return o->f ? 0 : -1;
}

static int of_close(outf *o)
{
    int bad = ferror(o->f) != 0;
    bad |= fclose(o->f) != 0;
    if (bad || rename(o->tmp, o->path) != 0) {
        remove(o->tmp);
        return -1;
    }
    return 0;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int write_plots(const ctx *c, char *msg, size_t len)
{
    const char *dir = c->o->plots_dir;
    mkdir(dir, 0777);
    outf o;
    double Tfa = 3600.0 / c->o->budget_per_h;
    /* 1. latency CDF (torsion), per detector, as a fraction of all labels */
    if (of_open(&o, dir, "latency_cdf.dat") != 0)
        goto fail;
    int ntor = 0;
    for (int i = 0; i < c->nlab; i++)
        ntor += c->labs[i].kind == TORSIO_BENCH_TORSION && !c->labs[i].is_short;
    double *v = malloc(sizeof(double) * (size_t)(c->nlab + 1));
    int blocks = 0;
    char titles[BENCH_NDET + 1][64];
    for (int d = 0; d <= BENCH_NDET && v; d++) {
        if (d < BENCH_NDET && (!c->sel[d] || !applies(d, TORSIO_BENCH_TORSION)))
            continue;
        int m = 0;
        for (int i = 0; i < c->nlab; i++) {
            const lab *L = &c->labs[i];
            if (L->kind != TORSIO_BENCH_TORSION || L->is_short)
                continue;
            if (d == BENCH_NDET) {
                if (isfinite(L->oracle))
                    v[m++] = L->oracle;
            } else if (L->hit[d] == 1) {
                v[m++] = L->lat[d];
            }
        }
        qsort(v, (size_t)m, sizeof(double), cmp_d);
        fprintf(o.f, "# %s\n", d < BENCH_NDET ? bench_det_name[d] : "oracle");
        fprintf(o.f, "%g 0\n", m ? 1e3 * v[0] : 0.0);
        for (int k = 0; k < m; k++)
            fprintf(o.f, "%g %g\n", 1e3 * v[k], (double)(k + 1) / (ntor ? ntor : 1));
        fprintf(o.f, "\n\n");
        snprintf(titles[blocks++], 64, "%s",
                 d < BENCH_NDET ? bench_det_name[d] : "oracle (CUSUM bound)");
    }
    free(v);
    if (of_close(&o) != 0)
        goto fail;
    if (of_open(&o, dir, "latency_cdf.gp") != 0)
        goto fail;
    fprintf(o.f,
            "set terminal pngcairo size 900,560 font 'DejaVu Sans,11'\nset output "
            "'%s/latency_cdf.png'\n"
            "set title 'Torsional oscillation: detection latency from label onset (CDF over all "
            "labels)'\n"
            "set xlabel 'latency [ms]'\nset ylabel 'fraction of labels detected'\nset key right "
            "bottom\n"
            "set grid\nset yrange [0:1.02]\nplot ",
            dir);
    for (int k = 0; k < blocks; k++)
        fprintf(o.f, "%s'%s/latency_cdf.dat' index %d using 1:2 with steps lw 2 title '%s'",
                k ? ", " : "", dir, k, titles[k]);
    fprintf(o.f, "\n");
    if (of_close(&o) != 0)
        goto fail;
    /* 2. detections against false-alarm rate */
    if (of_open(&o, dir, "roc.dat") != 0)
        goto fail;
    blocks = 0;
    for (int d = 0; d < BENCH_NDET; d++) {
        if (!c->sel[d] || !applies(d, TORSIO_BENCH_TORSION))
            continue;
        fprintf(o.f, "# %s: false alarms per h, recall\n", bench_det_name[d]);
        for (int q = 0; q < NROC; q++) {
            double fa = per_h(c->a.roc_fa[d][q], c->a.roc_out_s[d][q]);
            /* no false alarm: plotted at the resolution of the data (one per test duration) */
            double shown = c->a.roc_fa[d][q] ? fa : per_h(1, c->a.roc_out_s[d][q]) * 0.5;
            fprintf(o.f, "%g %g %d\n", shown, ntor ? (double)c->a.roc_hit[d][q] / ntor : 0.0,
                    c->a.roc_fa[d][q]);
        }
        fprintf(o.f, "\n\n");
        snprintf(titles[blocks++], 64, "%s", bench_det_name[d]);
    }
    if (of_close(&o) != 0)
        goto fail;
    if (of_open(&o, dir, "roc.gp") != 0)
        goto fail;
    fprintf(o.f,
            "set terminal pngcairo size 900,560 font 'DejaVu Sans,11'\nset output '%s/roc.png'\n"
            "set title 'Torsional oscillation: recall against false alarms (test split; zero "
            "false alarms drawn at half the resolution)'\nset logscale x\n"
            "set xlabel 'false alarms per hour outside labels'\nset ylabel 'recall'\n"
            "set key right bottom\nset grid\nset yrange [0:1.02]\nplot ",
            dir);
    for (int k = 0; k < blocks; k++)
        fprintf(o.f, "%s'%s/roc.dat' index %d using 1:2 with linespoints lw 2 title '%s'",
                k ? ", " : "", dir, k, titles[k]);
    fprintf(o.f, "\n");
    if (of_close(&o) != 0)
        goto fail;
    /* 3. latency against C/N0 with the oracle curve */
    if (of_open(&o, dir, "latency_snr.dat") != 0)
        goto fail;
    fprintf(o.f, "# C/N0 [dB-Hz], oracle [ms], then latency [ms] per detector (NaN: missed):");
    for (int d = 0; d < BENCH_NDET; d++)
        if (c->sel[d] && applies(d, TORSIO_BENCH_TORSION))
            fprintf(o.f, " %s", bench_det_name[d]);
    fprintf(o.f, "\n");
    for (int i = 0; i < c->nlab; i++) {
        const lab *L = &c->labs[i];
        if (L->kind != TORSIO_BENCH_TORSION || L->is_short || !isfinite(L->cn0))
            continue;
        fprintf(o.f, "%g %g", 10 * log10(L->cn0), 1e3 * L->oracle);
        for (int d = 0; d < BENCH_NDET; d++)
            if (c->sel[d] && applies(d, TORSIO_BENCH_TORSION))
                fprintf(o.f, " %g", L->hit[d] == 1 ? 1e3 * L->lat[d] : NAN);
        fprintf(o.f, "\n");
    }
    if (of_close(&o) != 0)
        goto fail;
    if (of_open(&o, dir, "latency_snr.gp") != 0)
        goto fail;
    fprintf(
        o.f,
        "set terminal pngcairo size 900,560 font 'DejaVu Sans,11'\nset output "
        "'%s/latency_snr.png'\n"
        "set title 'Torsional oscillation: latency against C/N0 at the mode'\n"
        "set xlabel 'C/N0 over the first 0.25 s of the label [dB-Hz]'\nset ylabel 'latency [ms]'\n"
        "set logscale y\nset grid\nset key outside right\nT = %g\n"
        "D(x) = (log(T*10**(x/10.0)) - 1) / 10**(x/10.0) * 1000\nset datafile missing 'nan'\n"
        "plot D(x) with lines lw 2 dt 2 lc rgb 'black' title '(ln(T_{FA} I) - 1)/I', "
        "'%s/latency_snr.dat' using 1:2 with points pt 6 lc rgb 'black' title 'oracle (varying "
        "C/N0)'",
        dir, Tfa, dir);
    int col = 3;
    for (int d = 0; d < BENCH_NDET; d++) {
        if (!c->sel[d] || !applies(d, TORSIO_BENCH_TORSION))
            continue;
        int any = 0; /* a detector without a single latency has nothing to draw */
        for (int i = 0; i < c->nlab && !any; i++)
            any = c->labs[i].kind == TORSIO_BENCH_TORSION && !c->labs[i].is_short &&
                  c->labs[i].hit[d] == 1 && isfinite(c->labs[i].cn0);
        if (any)
            fprintf(o.f,
                    ", '%s/latency_snr.dat' using 1:(($%d > 0) ? $%d : 1/0) with points pt 7 "
                    "title '%s'",
                    dir, col, col, bench_det_name[d]);
        col++;
    }
    fprintf(o.f, "\n");
    if (of_close(&o) != 0)
        goto fail;
    /* 4. an example trace with every detector's flags */
    if (c->ex_trace >= 0) {
        bench_trace bt;
        if (bench_trace_load(c->ex_path, c->o->simulated_controller, &bt, msg, len) != 0)
            return -1;
        bench_trace_unwear(&bt, c->ex_wear, c->ex_base);
        int64_t s0 = 0, s1 = bt.n;
        for (int i = 0; i < bt.n_labels; i++)
            if (bt.labels[i].kind == TORSIO_BENCH_TORSION) {
                s0 = bt.labels[i].start - (int64_t)(1.5 * bt.fs);
                s1 = bt.labels[i].end + (int64_t)(2.0 * bt.fs);
                break;
            }
        if (s0 < 0)
            s0 = 0;
        if (s1 > bt.n)
            s1 = bt.n;
        if (of_open(&o, dir, "example.dat") != 0) {
            bench_trace_free(&bt);
            goto fail;
        }
        fprintf(o.f, "# t [s], i1q [A], axle-torque envelope (truth) [kN m]\n");
        for (int64_t k = s0; k < s1; k += 2)
            fprintf(o.f, "%.4f %.3f %.3f\n", (double)k / bt.fs, bt.iq[k],
                    bt.env ? bt.env[k] / 1e3 : NAN);
        fprintf(o.f, "\n\n# flags: t0 t1 row (detector), kind\n");
        int row = 0;
        char rows[BENCH_NDET + 2][64];
        double band[3];
        int64_t warm = 0;
        bench_band(&bt, band, &warm);
        for (int d = 0; d < BENCH_NDET; d++) {
            if (!c->sel[d])
                continue;
            bench_flags f = {0};
            if (is_torsio(d)) {
                if (d == BENCH_DET_TORSIO3 && (!bt.id || !bt.iq_ref))
                    continue;
                bench_run_torsio_lines(&bt, d == BENCH_DET_TORSIO3, d == BENCH_DET_TORSIO_LINES,
                                       c->o->budget_per_h, &f, NULL, msg, len);
            } else if (d == BENCH_DET_PHASES) {
                if (!bt.ia || !bt.ib)
                    continue;
                bench_run_torsio_phases(&bt, c->o->budget_per_h, &f, msg, len);
            } else if (is_baseline(d)) {
                float *st = malloc(sizeof(float) * (size_t)bt.n),
                      *held = malloc(sizeof(float) * (size_t)bt.n);
                if (st && held) {
                    bench_baseline_track(&bt, d, band, st, NULL);
                    torsio_bench_hold_min(st, bt.n, (int64_t)llround(0.1 * bt.fs), held);
                    for (int64_t k = 0; k < warm && k < bt.n; k++)
                        held[k] = 0;
                    double lim = bench_limit_A(&bt),
                           th = isfinite(c->th_fa[d]) ? fmax(c->th_fa[d], lim) : lim;
                    torsio_bench_flag tmp[256];
                    int nf =
                        torsio_bench_flags_from(held, st, NULL, bt.n, (int64_t)llround(0.1 * bt.fs),
                                                th, TORSIO_BENCH_TORSION, tmp, 256, NULL);
                    for (int k = 0; k < nf; k++)
                        bench_flags_push(&f, &tmp[k]);
                }
                free(st);
                free(held);
            } else {
                for (int k = 0; k < bt.n_as; k++) {
                    torsio_bench_flag x = {TORSIO_BENCH_SLIP,
                                           (int64_t)llround(bt.as_time[k] * bt.fs),
                                           (int64_t)llround((bt.as_time[k] + 0.02) * bt.fs),
                                           NAN,
                                           NAN,
                                           NAN};
                    bench_flags_push(&f, &x);
                }
            }
            for (int k = 0; k < f.n; k++) {
                int64_t e = f.v[k].end < 0 ? bt.n : f.v[k].end;
                fprintf(o.f, "%.4f %.4f %d %d\n", (double)f.v[k].start / bt.fs, (double)e / bt.fs,
                        row, f.v[k].kind);
            }
            snprintf(rows[row++], 64, "%s", bench_det_name[d]);
            bench_flags_free(&f);
        }
        fprintf(o.f, "\n\n# labels: t0 t1 row, kind\n");
        for (int i = 0; i < bt.n_labels; i++)
            fprintf(o.f, "%.4f %.4f %d %d\n", (double)bt.labels[i].start / bt.fs,
                    (double)bt.labels[i].end / bt.fs, row, bt.labels[i].kind);
        snprintf(rows[row++], 64, "labels");
        if (of_close(&o) != 0) {
            bench_trace_free(&bt);
            goto fail;
        }
        if (of_open(&o, dir, "example.gp") != 0) {
            bench_trace_free(&bt);
            goto fail;
        }
        fprintf(o.f,
                "set terminal pngcairo size 1000,760 font 'DejaVu Sans,11'\nset output "
                "'%s/example.png'\n"
                "set multiplot layout 3,1 title 'Example trace: %s' noenhanced\nset grid\nset "
                "xrange [%g:%g]\n"
                "set lmargin 14\nset ylabel 'i1q [A]'\nplot '%s/example.dat' index 0 using 1:2 "
                "with lines "
                "lc rgb '#3060a0' notitle\nset ylabel 'axle-torque envelope [kN m]'\nplot "
                "'%s/example.dat' "
                "index 0 using 1:3 with lines lw 2 lc rgb '#c03020' title 'truth', 5 dt 2 lc rgb "
                "'gray' "
                "title 'A_{th}'\nset ylabel ''\nset xlabel 't [s]'\nset key below\nset yrange "
                "[-0.7:%d.7]\nset "
                "ytics (",
                dir, bt.t ? c->ex_path : "", (double)s0 / bt.fs, (double)s1 / bt.fs, dir, dir,
                row - 1);
        for (int k = 0; k < row; k++)
            fprintf(o.f, "%s'%s' %d", k ? ", " : "", rows[k], k);
        fprintf(
            o.f,
            ")\nplot '%s/example.dat' index 1 using 1:($3 + 0.15 * ($4 - 0.5)):($2 - $1):(0):($4 + "
            "1) "
            "with vectors nohead lw 6 lc variable title 'flags (slip lower, torsion upper)', "
            "'%s/example.dat' index 2 using 1:($3 + 0.15 * ($4 - 0.5)):($2 - $1):(0) with vectors "
            "nohead lw 6 lc rgb 'black' title 'labels'\nunset multiplot\n",
            dir, dir);
        bench_trace_free(&bt);
        if (of_close(&o) != 0)
            goto fail;
    }
    return 0;
fail:
    bench_msg(msg, len, "%s: cannot write the plot files (%s)", dir, strerror(errno));
    return -1;
}

/* ---- entry ---------------------------------------------------------------------------------- */

int torsio_bench_accuracy(const torsio_bench_accuracy_opts *o, char *msg, size_t len)
{
    if (!o || !o->dir || !o->out) {
        bench_msg(msg, len, "no benchmark set given");
        return -1;
    }
    if (!(o->budget_per_h > 0) || !(o->rule.before_s >= 0) || !(o->rule.grace_s >= 0)) {
        bench_msg(msg, len, "false-alarm budget must be > 0 and the rule's tolerances >= 0");
        return -1;
    }
    ctx *c = calloc(1, sizeof *c);
    if (!c) {
        bench_msg(msg, len, "out of memory");
        return -1;
    }
    c->o = o;
    c->ex_trace = -1;
    int rc = -1;
    bench_item *all = NULL, *tl = NULL;
    int nall = 0, ntl = 0;
    bench_item *test = NULL, *tunev = NULL;
    if (bench_det_select(o->detectors, c->sel, msg, len) != 0)
        goto done;
    if (bench_list(o->dir, &all, &nall, msg, len) != 0)
        goto done;
    test = malloc(sizeof *test * (size_t)nall);
    tunev = malloc(sizeof *tunev * (size_t)nall);
    if (!test || !tunev) {
        bench_msg(msg, len, "out of memory");
        goto done;
    }
    int nte = 0, ntu = 0, with_split = 0;
    for (int i = 0; i < nall; i++)
        with_split |= all[i].split[0] != 0;
    if (o->tune_dir) {
        if (bench_list(o->tune_dir, &tl, &ntl, msg, len) != 0)
            goto done;
        for (int i = 0; i < nall; i++)
            if (!with_split || strcmp(all[i].split, "tune") != 0)
                test[nte++] = all[i];
        snprintf(c->split_how, sizeof c->split_how,
                 "Thresholds from the separate tune set `%s`; figures from `%s`.", o->tune_dir,
                 o->dir);
    } else if (with_split) {
        for (int i = 0; i < nall; i++) {
            if (strcmp(all[i].split, "tune") == 0)
                tunev[ntu++] = all[i];
            else if (strcmp(all[i].split, "test") == 0)
                test[nte++] = all[i];
        }
        snprintf(c->split_how, sizeof c->split_how,
                 "Thresholds from the manifest's tune split, figures from its test split (other "
                 "seeds and drives).");
    } else {
        for (int i = 0; i < nall; i++)
            test[nte++] = tunev[ntu++] = all[i];
        snprintf(c->split_how, sizeof c->split_how,
                 "NO SPLIT: the set has no tune/test split and no --tune set was given, so the "
                 "baselines' thresholds come from the nominal running of these same traces; "
                 "these figures are not held out.");
        logf_(c, "torsio bench: warning: %s\n", c->split_how);
    }
    if (o->max_traces > 0 && nte > o->max_traces)
        nte = o->max_traces;
    if (nte == 0) {
        bench_msg(msg, len, "%s: no test traces", o->dir);
        goto done;
    }
    c->n_test = nte;
    c->test = test;
    c->n_tune = tl ? ntl : ntu;
    logf_(c, "torsio bench: tuning the baselines on %d traces\n", c->n_tune);
    if (c->n_tune > 0 && tune(c, tl ? tl : tunev, c->n_tune, msg, len) != 0)
        goto done;
    c->a.roc_n = NROC;
    for (int i = 0; i < nte; i++) {
        if (o->log && (i % 10 == 0 || i == nte - 1))
            logf_(c, "torsio bench: test trace %d of %d\n", i + 1, nte);
        if (run_trace(c, &test[i], i, msg, len) != 0)
            goto done;
    }
    if (o->plots_dir && write_plots(c, msg, len) != 0)
        goto done;
    if (o->json) {
        char *s = report_json(c);
        if (!s) {
            bench_msg(msg, len, "out of memory");
            goto done;
        }
        fputs(s, o->out);
        fputc('\n', o->out);
        free(s);
    } else {
        report_md(c, o->out);
    }
    rc = 0;
done:
    free(all);
    free(tl);
    free(test);
    free(tunev);
    free(c->labs);
    free(c);
    return rc;
}
