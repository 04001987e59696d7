/* Detection latency on the simulated seed scenario (docs/model.md §9), against the labels, the
 * simulator's speed-based anti-slip protection, a simple baseline (band-pass 45-72 Hz + envelope
 * + fixed threshold, min duration 0.1 s) and the sequential-detection oracle (CUSUM knowing the
 * mode frequency, the limit amplitude and the noise power, on blocks of 7 periods at that
 * frequency). Baseline and oracle thresholds are set to the smallest value that raises nothing
 * on the quiet runs (no drop, drop to Level 0.5, demand ramp from 2 kN m; 3 seeds each), which is
 * also where torsio's detector raises nothing (tests/detector/sim.c): the same false-alarm rate
 * on this set. Usage: detect_latency [seeds] */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "detector/simrun.h"
#include "torsio/bench.h"

#define CAP 512

/* ---- baseline: band-pass biquads + envelope, fixed threshold ---- */
/* envelope trace [A] of i1q, written into env[n] */
static void baseline_env(const float *x, int64_t n, double fs, float *env)
{
    torsio_bench_biquad a, b;
    torsio_bench_biquad_bandpass(&a, fs, 50.0, 3.0);
    torsio_bench_biquad_bandpass(&b, fs, 64.0, 3.0);
    double p = 0, al = 1.0 - exp(-1.0 / (0.02 * fs)), x0 = x[0];
    for (int64_t i = 0; i < n; i++) {
        double y = torsio_bench_biquad_run(&b, torsio_bench_biquad_run(&a, (double)x[i] - x0));
        p += al * (2.0 * y * y - p);
        env[i] = (float)sqrt(p);
    }
}

/* first time [s] the envelope stays above th for 0.1 s, after t_from; NaN if never */
static double baseline_first(const float *env, int64_t n, double fs, double th, double t_from)
{
    int64_t need = (int64_t)(0.1 * fs), run = 0;
    for (int64_t i = (int64_t)(t_from * fs); i < n; i++) {
        run = env[i] > th ? run + 1 : 0;
        if (run >= need)
            return (double)i / fs;
    }
    return NAN;
}

/* ---- oracle: CUSUM with known f, amplitude, noise ---- */
/* LLR per block of the Rician (amplitude a) against the Rayleigh hypothesis, known noise power
 * pn per block; returns the first time the CUSUM crosses h after t_from. */
static double log_i0(double u)
{
    if (u < 3.75) {
        double t = (u / 3.75) * (u / 3.75);
        return log(1 +
                   t * (3.5156229 +
                        t * (3.0899424 +
                             t * (1.2067492 + t * (0.2659732 + t * (0.0360768 + t * 0.0045813))))));
    }
    return u - 0.5 * log(2 * M_PI * u);
}

typedef struct oracle_blocks {
    int nb;
    double *p; /* |z|^2 per block, A^2 (amplitude^2 of a tone at f) */
    double t_block;
} oracle_blocks;

static oracle_blocks oracle_prepare(const float *x, int64_t n, double fs, double f)
{
    oracle_blocks o;
    int N = (int)lround(7.0 * fs / f);
    o.nb = (int)(n / N);
    o.t_block = N / fs;
    o.p = malloc(sizeof(double) * (size_t)o.nb);
    for (int k = 0; k < o.nb; k++) {
        const float *b = x + (int64_t)k * N;
        /* known commanded changes are slow: remove the block's linear trend */
        double st = 0, sy = 0, stt = 0, sty = 0;
        for (int i = 0; i < N; i++) {
            st += i;
            sy += b[i];
            stt += (double)i * i;
            sty += (double)i * b[i];
        }
        double sl = (N * sty - st * sy) / (N * stt - st * st), ic = (sy - sl * st) / N;
        double re = 0, im = 0;
        for (int i = 0; i < N; i++) {
            double v = b[i] - ic - sl * i, ph = 2 * M_PI * f * i / fs;
            re += v * cos(ph);
            im += v * sin(ph);
        }
        o.p[k] = 4.0 * (re * re + im * im) / ((double)N * N);
    }
    return o;
}

static double oracle_first(const oracle_blocks *o, double pn, double a, double h, double t_from)
{
    double lam = a * a / pn, S = 0;
    for (int k = (int)(t_from / o->t_block); k < o->nb; k++) {
        double xk = o->p[k] / pn;
        S += -lam + log_i0(2 * sqrt(lam * xk));
        if (S < 0)
            S = 0;
        if (S > h)
            return (k + 1) * o->t_block;
    }
    return NAN;
}

static double first_event(const torsio_event *ev, size_t ne, int kind, double fs, double from)
{
    for (size_t i = 0; i < ne; i++)
        if (ev[i].kind == kind && ev[i].phase == TORSIO_EV_RAISED &&
            (double)ev[i].start / fs >= from)
            return (double)ev[i].start / fs;
    return NAN;
}

/* Torsion labels at least min_len long, and how many of them a raised torsion flag overlaps
 * (raised before the label's end + 0.1 s and cleared after its start); latency of each hit
 * label = raise - label start (>= 0 when raised inside), summed into *lat_sum. */
static void label_hits(const torsio_sim_result *r, const torsio_event *ev, size_t ne, int lkind,
                       int ekind, double min_len, int *labels, int *hits, double *lat_sum)
{
    for (int l = 0; l < r->n_labels; l++) {
        const torsio_sim_label *L = &r->labels[l];
        if (L->kind != lkind || L->end - L->start < min_len)
            continue;
        (*labels)++;
        int hit0 = *hits;
        double up_hit = NAN;
        for (size_t i = 0; i < ne; i++) {
            if (ev[i].kind != ekind || ev[i].phase != TORSIO_EV_RAISED)
                continue;
            double up = (double)ev[i].start / r->fs, down = 1e9;
            for (size_t j = i; j < ne; j++)
                if (ev[j].id == ev[i].id && ev[j].phase == TORSIO_EV_CLEARED)
                    down = (double)ev[j].end / r->fs;
            /* slip: a flag raised up to 0.2 s before the label counts (the i1q dip comes with
             * the adhesion drop, before the creep passes the peak) */
            double early = ekind == TORSIO_EV_SLIP ? 0.2 : 0.0;
            if (up <= L->end + 0.1 && down >= L->start - early) {
                (*hits)++;
                *lat_sum += up > L->start ? up - L->start : 0.0;
                up_hit = up;
                break;
            }
        }
        if (getenv("DETAIL") && lkind == TORSIO_LABEL_TORSION) { /* per label, for tuning */
            double pk = 0.0;
            for (int64_t k = (int64_t)(L->start * r->fs); k < (int64_t)(L->end * r->fs); k++)
                if (k >= 0 && k < r->frames && r->data[TORSIO_CH_TORSION_ENV][k] > pk)
                    pk = r->data[TORSIO_CH_TORSION_ENV][k];
            printf("    label %7.3f..%7.3f (%3.0f ms) peak %5.1f kN m: %s %+5.0f ms\n", L->start,
                   L->end, 1e3 * (L->end - L->start), pk / 1e3, *hits > hit0 ? "hit " : "MISS",
                   1e3 * (up_hit - L->start));
        }
    }
}

static double flag_out_s, flag_all_s; /* torsion flag time outside labels, all [s] */

/* Raised flags of ekind that overlap no label of lkind (widened by 0.1 s at both ends). */
static int unmatched(const torsio_sim_result *r, const torsio_event *ev, size_t ne, int lkind,
                     int ekind)
{
    int c = 0;
    for (size_t i = 0; i < ne; i++) {
        if (ev[i].kind != ekind || ev[i].phase != TORSIO_EV_RAISED)
            continue;
        double up = (double)ev[i].start / r->fs, down = 1e9;
        for (size_t j = i; j < ne; j++)
            if (ev[j].id == ev[i].id && ev[j].phase == TORSIO_EV_CLEARED)
                down = (double)ev[j].end / r->fs;
        /* flagged time outside every torsion label (widened by 0.1 s), on a 1 ms grid */
        double d_end = down < 1e8 ? down : (double)r->frames / r->fs;
        for (double t = up; t < d_end; t += 1e-3) {
            int in = 0;
            for (int l = 0; l < r->n_labels && !in; l++)
                in = r->labels[l].kind == lkind && t >= r->labels[l].start - 0.1 &&
                     t <= r->labels[l].end + 0.1;
            flag_out_s += in ? 0.0 : 1e-3;
            flag_all_s += 1e-3;
        }
        int hit = 0;
        for (int l = 0; l < r->n_labels && !hit; l++)
            hit = r->labels[l].kind == lkind && up <= r->labels[l].end + 0.1 &&
                  down >= r->labels[l].start - 0.1;
        if (!hit && getenv("DETAIL"))
            printf("    unmatched torsion flag %.3f..%.3f %.2f Hz %.2f A\n", up, down,
                   ev[i].freq_hz, ev[i].amp_A);
        c += !hit;
    }
    return c;
}

static size_t run_torsio(const torsio_sim_result *r, unsigned inputs, torsio_event *ev)
{
    int nin;
    float *f = sim_frames(r, inputs, &nin);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.inputs = inputs;
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    size_t ne = run_det(d, f, (size_t)r->frames, (size_t)nin, 4096, 0, ev, CAP);
    torsio_detect_destroy(d);
    free(f);
    return ne;
}

int main(int argc, char **argv)
{
    if (!getenv("OPENBLAS_NUM_THREADS")) {
        setenv("OPENBLAS_NUM_THREADS", "1", 1);
        execv("/proc/self/exe", argv);
    }
    int seeds = argc > 1 ? atoi(argv[1]) : 5;
    static torsio_event ev[CAP];
    const double a_lim = 5.0 * 0.038; /* 5 kN m through iq_per_axle 0.038 A/kN m at 52.9 Hz [A] */
    /* quiet traces: the thresholds of baseline and oracle at zero false alarms */
    enum { NQ = 13 };
    float *qx[NQ];
    int64_t qn[NQ];
    double qfs = 5000.0, f_mode = 52.86;
    int nq = 0;
    for (int q = 0; q < 3; q++)
        for (int s = 1; s <= 3; s++) {
            torsio_scenario sc;
            torsio_scenario_default(&sc);
            torsio_scenario_set_drop_level(&sc, q == 1 ? 0.5 : 1.0);
            if (q == 2)
                sc.M_start = 2000.0;
            sc.seed = (uint64_t)s;
            torsio_sim_result *r = NULL;
            char msg[256];
            if (torsio_sim_run(NULL, &sc, &r, msg, sizeof msg) != 0) {
                fprintf(stderr, "sim: %s\n", msg);
                return 1;
            }
            qn[nq] = r->frames;
            qx[nq] = malloc(sizeof(float) * (size_t)r->frames);
            memcpy(qx[nq], r->data[TORSIO_CH_I1Q], sizeof(float) * (size_t)r->frames);
            f_mode = r->truth.mode_freq_pred;
            nq++;
            torsio_sim_result_free(r);
        }
    /* and the interference of tests/detector/acceptance.c that torsio's detector ignores: a line
     * sweeping through the band, a constant tone, commanded steps and ramps, a healthy resonance */
    for (int k = 0; k < 4; k++) {
        size_t n = (size_t)(30 * qfs);
        double *x = malloc(sizeof(double) * n);
        rng rr = {(uint64_t)(77 + k)};
        synth_base(x, n, 860, 0.5, &rr);
        if (k == 0) {
            synth_sweep(x, n, qfs, 1.0, 35, 85, 4.0, 50.0 / 3.0);
            synth_sweep(x, n, qfs, 0.5, 70, 170, 4.0, 50.0 / 3.0);
        } else if (k == 1) {
            synth_osc(x, n, qfs, 64.0, 1.0, 0.0, 0.0, 30.0, 0.0, 0.0);
        } else if (k == 2) {
            double kt = 11.6;
            for (size_t i = 0; i < n; i++)
                x[i] -= 760.0;
            synth_ramp(x, n, qfs, 3.0, 860.0 / (20e3 / kt), 860.0);
            synth_ramp(x, n, qfs, 8.0, 500.0 / (50e3 / kt), -500.0);
            synth_ramp(x, n, qfs, 12.0, 500.0 / (5e3 / kt), 500.0);
            synth_ramp(x, n, qfs, 16.0, 0.0, -300.0);
            synth_ramp(x, n, qfs, 20.0, 0.0, 50.0);
            synth_ramp(x, n, qfs, 24.0, 0.05, -30.0);
            synth_loop(x, n, qfs, 150.0);
        } else {
            synth_resonance(x, n, qfs, 53.0, 0.05, 0.15, &rr);
        }
        qn[nq] = (int64_t)n;
        qx[nq] = malloc(sizeof(float) * n);
        synth_quantise(x, qx[nq], n);
        free(x);
        nq++;
    }
    double base_th = 0.0, base_th_sim = 0.0, oracle_h = 0.0, pn_sum = 0.0;
    int pn_n = 0;
    oracle_blocks ob[NQ];
    for (int q = 0; q < nq; q++) {
        float *env = malloc(sizeof(float) * (size_t)qn[q]);
        baseline_env(qx[q], qn[q], qfs, env);
        int64_t need = (int64_t)(0.1 * qfs);
        for (int64_t i = (int64_t)qfs; i + need < qn[q]; i += need / 4) {
            float m = env[i];
            for (int64_t j = i; j < i + need; j++)
                m = env[j] < m ? env[j] : m;
            if (m > base_th)
                base_th = m;
            if (q < 9 && m > base_th_sim)
                base_th_sim = m;
        }
        free(env);
        ob[q] = oracle_prepare(qx[q], qn[q], qfs, f_mode);
        if (q < 9) /* noise power per block: the sim runs before the drop */
            for (int k = (int)(1.0 / ob[q].t_block); k < (int)(9.5 / ob[q].t_block); k++, pn_n++)
                pn_sum += ob[q].p[k];
    }
    double pn = pn_sum / pn_n;
    {
        double lo = 0.01, hi = 1000.0;
        for (int it = 0; it < 40; it++) {
            double h = 0.5 * (lo + hi);
            int fa = 0;
            for (int q = 0; q < 9 && !fa; q++) /* its own model: noise and known commands */
                fa = oracle_first(&ob[q], pn, a_lim, h, 1.0) ==
                     oracle_first(&ob[q], pn, a_lim, h, 1.0);
            if (fa)
                lo = h;
            else
                hi = h;
        }
        oracle_h = hi * 1.05;
    }
    for (int q = 0; q < nq; q++) {
        free(ob[q].p);
        free(qx[q]);
    }
    base_th *= 1.05;
    base_th_sim *= 1.05;
    printf(
        "quiet set (sim: no drop / Level 0.5 / demand ramp x 3 seeds; synthetic: sweeping line, "
        "tone, commanded steps and ramps, healthy resonance): baseline threshold %.3f A "
        "on all (%.3f A on the simulator runs alone; limit %.3f A), oracle CUSUM h = %.2f on the "
        "simulator runs (its model: noise plus known commands), noise per block %.4f A^2\n",
        base_th, base_th_sim, a_lim, oracle_h, pn);
    printf("latencies [ms] relative to the first label of each kind (negative: before it)\n");
    printf("level seed | slip: label  anti-slip  torsio(q) torsio(q+d+q*) | torsion: label   "
           "torsio(q)  baseline  base(sim-th)  oracle\n");
    double sum[7] = {0}, lab_lat = 0.0, sl_lat[2] = {0, 0};
    int t_unm = 0, t_all = 0, t_unm3 = 0, t_all3 = 0, lab_n3 = 0, lab_hit3 = 0;
    double lab_lat3 = 0.0;
    int cnt[7] = {0}, lab_n = 0, lab_hit = 0, sl_n[2] = {0, 0}, sl_hit[2] = {0, 0};
    for (int li = 0; li < 2; li++)
        for (int s = 1; s <= seeds; s++) {
            double level = li ? 0.0 : 0.25;
            torsio_sim_result *r = sim_seed(level, (uint64_t)s, 0, -1);
            if (!r)
                return 1;
            const torsio_sim_label *sl = sim_label(r, TORSIO_LABEL_SLIP),
                                   *tl = sim_label(r, TORSIO_LABEL_TORSION);
            size_t ne = run_torsio(r, TORSIO_IN_IQ, ev);
            double ts_q = first_event(ev, ne, TORSIO_EV_SLIP, r->fs, 0),
                   tt_q = first_event(ev, ne, TORSIO_EV_TORSION, r->fs, 0);
            label_hits(r, ev, ne, TORSIO_LABEL_TORSION, TORSIO_EV_TORSION, 0.1, &lab_n, &lab_hit,
                       &lab_lat);
            t_unm += unmatched(r, ev, ne, TORSIO_LABEL_TORSION, TORSIO_EV_TORSION);
            t_all += count_raised(ev, ne, TORSIO_EV_TORSION, 0, r->frames);
            label_hits(r, ev, ne, TORSIO_LABEL_SLIP, TORSIO_EV_SLIP, 0.0, &sl_n[0], &sl_hit[0],
                       &sl_lat[0]);
            ne = run_torsio(r, TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF, ev);
            double ts_3 = first_event(ev, ne, TORSIO_EV_SLIP, r->fs, 0);
            t_unm3 += unmatched(r, ev, ne, TORSIO_LABEL_TORSION, TORSIO_EV_TORSION);
            t_all3 += count_raised(ev, ne, TORSIO_EV_TORSION, 0, r->frames);
            label_hits(r, ev, ne, TORSIO_LABEL_TORSION, TORSIO_EV_TORSION, 0.1, &lab_n3, &lab_hit3,
                       &lab_lat3);
            label_hits(r, ev, ne, TORSIO_LABEL_SLIP, TORSIO_EV_SLIP, 0.0, &sl_n[1], &sl_hit[1],
                       &sl_lat[1]);
            float *env = malloc(sizeof(float) * (size_t)r->frames);
            baseline_env(r->data[TORSIO_CH_I1Q], r->frames, r->fs, env);
            double tb = baseline_first(env, r->frames, r->fs, base_th, 1.0);
            double tb2 = baseline_first(env, r->frames, r->fs, base_th_sim, 1.0);
            free(env);
            oracle_blocks o =
                oracle_prepare(r->data[TORSIO_CH_I1Q], r->frames, r->fs, r->truth.mode_freq_pred);
            double to = oracle_first(&o, pn, a_lim, oracle_h, 1.0);
            free(o.p);
            double s0 = sl ? sl->start : NAN, t0 = tl ? tl->start : NAN;
            double v[7] = {1e3 * (r->antislip_detect_time - s0),
                           1e3 * (ts_q - s0),
                           1e3 * (ts_3 - s0),
                           1e3 * (tt_q - t0),
                           1e3 * (tb - t0),
                           1e3 * (to - t0),
                           1e3 * (tb2 - t0)};
            printf(
                "%5.2f %4d | %10.3f %+9.0f %+9.0f %+14.0f | %8.3f %+10.0f %+9.0f %+13.0f %+7.0f\n",
                level, s, s0, v[0], v[1], v[2], t0, v[3], v[4], v[6], v[5]);
            for (int k = 0; k < 7; k++)
                if (v[k] == v[k]) {
                    sum[k] += v[k];
                    cnt[k]++;
                }
            torsio_sim_result_free(r);
        }
    printf("mean      | %21.0f %+9.0f %+14.0f | %8s %+10.0f %+9.0f %+13.0f %+7.0f   (ms, over "
           "the runs that flagged)\n",
           sum[0] / cnt[0], sum[1] / cnt[1], sum[2] / cnt[2], "", cnt[3] ? sum[3] / cnt[3] : NAN,
           cnt[4] ? sum[4] / cnt[4] : NAN, cnt[6] ? sum[6] / cnt[6] : NAN,
           cnt[5] ? sum[5] / cnt[5] : NAN);
    printf("flagged   | %21d %9d %14d | %8s %10d %9d %13d %7d   (of %d runs)\n", cnt[0], cnt[1],
           cnt[2], "", cnt[3], cnt[4], cnt[6], cnt[5], 2 * seeds);
    printf("torsio (i1q alone): %d of %d torsion labels >= 0.1 s long overlapped by a torsion "
           "flag, mean latency from the label start %.0f ms\n",
           lab_hit, lab_n, lab_hit ? 1e3 * lab_lat / lab_hit : NAN);
    printf("torsio (i1q alone): %d of %d torsion flags in these runs overlap no torsion label "
           "(+-0.1 s)\n",
           t_unm, t_all);
    printf("torsion flags up %.2f s in all, %.2f s of it outside the labels (+-0.1 s), both input "
           "sets\n",
           flag_all_s, flag_out_s);
    printf("torsio (i1q+i1d+i1q*): %d of %d torsion labels overlapped, mean latency %.0f ms; %d of "
           "%d torsion flags overlap no torsion label\n",
           lab_hit3, lab_n3, lab_hit3 ? 1e3 * lab_lat3 / lab_hit3 : NAN, t_unm3, t_all3);
    printf(
        "slip episodes (labels, re-slips included) overlapped by a slip flag: i1q alone %d of %d, "
        "i1q+i1d+i1q* %d of %d\n",
        sl_hit[0], sl_n[0], sl_hit[1], sl_n[1]);
    /* false alarms on quiet simulated runs, more seeds than the calibration set */
    {
        int fa[3] = {0, 0, 0}, fa3[3] = {0, 0, 0};
        double simulated = 0.0;
        for (int q = 0; q < 3; q++)
            for (int s = 1; s <= 2 * seeds; s++) {
                torsio_scenario sc;
                torsio_scenario_default(&sc);
                torsio_scenario_set_drop_level(&sc, q == 1 ? 0.5 : 1.0);
                if (q == 2)
                    sc.M_start = 2000.0;
                sc.seed = (uint64_t)(100 + s);
                torsio_sim_result *r = NULL;
                char msg[256];
                if (torsio_sim_run(NULL, &sc, &r, msg, sizeof msg) != 0)
                    continue;
                simulated += (double)r->frames / r->fs;
                for (int v = 0; v < 2; v++) {
                    size_t ne = run_torsio(
                        r, v ? (TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF) : TORSIO_IN_IQ, ev);
                    for (size_t i = 0; i < ne; i++)
                        if (ev[i].phase == TORSIO_EV_RAISED) {
                            int kind = ev[i].kind == TORSIO_EV_SLIP      ? 0
                                       : ev[i].kind == TORSIO_EV_TORSION ? 1
                                                                         : 2;
                            /* a torsion label in the run makes a torsion flag right */
                            if (kind == 1 &&
                                in_label(r, TORSIO_LABEL_TORSION, (double)ev[i].start / r->fs, 0.2))
                                continue;
                            (v ? fa3 : fa)[kind]++;
                            if (kind == 0)
                                printf("  quiet false slip (%s): %s seed %d at %.3f s\n",
                                       v ? "i1q+i1d+i1q*" : "i1q alone",
                                       q == 0   ? "no drop"
                                       : q == 1 ? "Level 0.5"
                                                : "demand ramp",
                                       100 + s, (double)ev[i].start / r->fs);
                        }
                }
                torsio_sim_result_free(r);
            }
        printf("quiet simulated runs (no drop / Level 0.5 / demand ramp, %d seeds each, %.0f s): "
               "i1q alone slip %d torsion %d warning %d; i1q+i1d+i1q* slip %d torsion %d "
               "warning %d\n",
               2 * seeds, simulated, fa[0], fa[1], fa[2], fa3[0], fa3[1], fa3[2]);
    }
    return 0;
}
