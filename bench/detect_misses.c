/* Not a benchmark figure: why torsio's detector (i1q alone) misses a torsion label, or raises a
 * flag outside every label, on the traces of a set (issue 7 diagnosis; run it on the tune split
 * only). The detector runs in chunks of 100 frames and its tracker is read after each ("reads":
 * every analysis block is seen once or twice). Per label (labels less than the matching rule's grace apart merged,
 * at least its minimum length) over [onset, end + grace]:
 *   flagged    a torsion flag up at some point of the window
 *   weak       the noise-free i1q at the mode (truth i1q_mode_env) never reaches the limit: the
 *              oscillation is under the detector's limit in the current it sees
 *   transient  at least half the blocks were hit by a broadband transient (decisions held
 *              outside the slip context, the transient's spectrum is the noise within it)
 *   explained  the strongest peak in the band was explained as interference in half the blocks
 *   amplitude  no block had the candidate's amplitude over the limit
 *   cusum      no block had the candidate's CUSUM over its threshold
 *   duration   blocks over both, but never min_duration of them in a row
 * and a second line per label: its length, whether it overlaps a slip label, the sensor noise,
 * the truth axle-torque envelope's maximum over the label threshold and the share of the label
 * above it (a label merged across gaps shorter than the grace holds time under the threshold),
 * the raise time from the onset, and where its time went: under a flag, before the first raise,
 * or with the flag down after it while the truth is over / under the threshold. The totals of
 * that accounting over all labels close the report (the time-covered figure of bench accuracy
 * is its "flagged" share). Each label's second line ends with its design SNR: the limit squared
 * over the block's white-noise power per bin (the tracker's noise), averaged over its reads; the
 * totals split the labels at LAM_VIS, the floor of the CUSUM's design SNR in det_decide.c.
 * Flags raised outside every window are listed with the speed, the stator frequency and the
 * nearest k f1 (k = 1, 2, 6, 12) of the truth.
 *
 * usage: detect_misses SET_DIR [SPLIT [NAME T0 T1]]   (SPLIT: only the traces of that split, e.g.
 * tune; NAME T0 T1: also print the tracker after every read from T0 to T1 [s] of the traces whose
 * path contains NAME) */
#include "bench_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CH 100
/* The torsion CUSUM's design SNR floor (detect/det_decide.c): under it the test is designed for a
 * tone of SNR LAM_VIS per block, not for the limit */
#define LAM_VIS 4.0

enum { C_FLAGGED, C_WEAK, C_TRANSIENT, C_EXPLAINED, C_AMP, C_CUSUM, C_DUR, NC };
static const char *const cname[NC] = {"flagged",   "weak",  "transient", "explained",
                                      "amplitude", "cusum", "duration"};

typedef struct win {
    int64_t lo, hi;
    int blocks, transient, line, over, det, both, run, best_run, up, in_slip;
    double max_stat, max_amp, max_true;
    /* time accounting over [lo, end) in reads: flag up; before the first raise; after it with
     * the flag down while the truth envelope is over / under the label threshold */
    int64_t end, raise, n_len, n_cov, n_before, n_down_over, n_down_under, n_env_over, n_cov_over,
        n_before_over;
    double env_max, noise;
    double lam_sum; /* sum over the reads of (limit / the block's noise per bin)^2 */
} win;

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: detect_misses SET_DIR [SPLIT]\n");
        return 2;
    }
    char msg[512];
    bench_item *items = NULL;
    int n_items = 0;
    if (bench_list(argv[1], &items, &n_items, msg, sizeof msg) != 0) {
        fprintf(stderr, "detect_misses: %s\n", msg);
        return 1;
    }
    torsio_bench_rule rule;
    torsio_bench_rule_default(&rule);
    int count[NC] = {0}, n_lab = 0, n_fa = 0;
    double tot[8] = {0};      /* labelled s: all, flagged, before the raise, down over, down under,
                            truth over the threshold */
    int by_lam[2][2] = {{0}}; /* [design SNR under LAM_VIS][flagged]: labels */
    for (int it = 0; it < n_items; it++) {
        if (argc > 2 && strcmp(items[it].split, argv[2]) != 0)
            continue;
        int dump = argc > 5 && strstr(items[it].path, argv[3]) != NULL;
        double d_t0 = dump ? atof(argv[4]) : 0.0, d_t1 = dump ? atof(argv[5]) : 0.0;
        bench_trace bt;
        if (bench_trace_load(items[it].path, 0, &bt, msg, sizeof msg) != 0) {
            fprintf(stderr, "detect_misses: %s\n", msg);
            continue;
        }
        bench_trace_unwear(&bt, items[it].wear, items[it].base_wheels);
        bt.n_labels = torsio_bench_merge_labels(bt.labels, bt.n_labels,
                                                (int64_t)llround(rule.grace_s * bt.fs));
        torsio_detect_config c;
        torsio_detect_config_default(&c);
        c.sample_rate = bt.fs;
        c.drive = &bt.det_drive;
        int err = 0;
        torsio_detector *d = torsio_detect_create(&c, &err);
        if (!d) {
            fprintf(stderr, "detect_misses: %s: %s\n", items[it].path, torsio_detect_strerror(err));
            bench_trace_free(&bt);
            continue;
        }
        double lim = bench_limit_A(&bt), a_th = bt.have_sc ? bt.sc.torsion_threshold : 5e3;
        int64_t grace = (int64_t)llround(rule.grace_s * bt.fs),
                before = (int64_t)llround(rule.before_s * bt.fs);
        win w[64];
        int nw = 0;
        for (int i = 0; i < bt.n_labels && nw < 64; i++)
            if (bt.labels[i].kind == TORSIO_BENCH_TORSION &&
                (double)(bt.labels[i].end - bt.labels[i].start) >= rule.min_len_s * bt.fs) {
                memset(&w[nw], 0, sizeof w[nw]);
                w[nw].lo = bt.labels[i].start;
                w[nw].end = bt.labels[i].end;
                w[nw].hi = bt.labels[i].end + grace;
                w[nw].raise = -1;
                w[nw].noise = bt.noise_rms;
                for (int j = 0; j < bt.n_labels; j++)
                    w[nw].in_slip |= bt.labels[j].kind == TORSIO_BENCH_SLIP &&
                                     bt.labels[j].start < bt.labels[i].end &&
                                     bt.labels[j].end > bt.labels[i].start;
                nw++;
            }
        torsio_event ev[64];
        for (int64_t i = 0; i < bt.n; i += CH) {
            size_t m = (size_t)(bt.n - i < CH ? bt.n - i : CH), got = 0;
            torsio_detect_process(d, bt.iq + i, m, ev, 64, &got);
            for (size_t k = 0; k < got; k++) {
                if (ev[k].kind != TORSIO_EV_TORSION || ev[k].phase != TORSIO_EV_RAISED)
                    continue;
                int inside = 0;
                for (int j = 0; j < bt.n_labels; j++)
                    inside |= bt.labels[j].kind == TORSIO_BENCH_TORSION &&
                              ev[k].start >= bt.labels[j].start - before &&
                              ev[k].start <= bt.labels[j].end + grace;
                if (inside)
                    continue;
                n_fa++;
                double f1 = bt.f1 ? (double)bt.f1[ev[k].start] : NAN, kb = NAN;
                static const double ks[4] = {1, 2, 6, 12};
                for (int q = 0; q < 4; q++)
                    if (isnan(kb) ||
                        fabs(ev[k].freq_hz - ks[q] * f1) < fabs(ev[k].freq_hz - kb * f1))
                        kb = ks[q];
                printf("FA %s %.3f s: %.2f Hz %.2f A; v %.1f m/s, f1 %.2f Hz, nearest %g f1 = "
                       "%.2f Hz; truth env %.1f kN m\n",
                       items[it].path, (double)ev[k].start / bt.fs, ev[k].freq_hz, ev[k].amp_A,
                       bt.v ? (double)bt.v[ev[k].start] : NAN, f1, kb, kb * f1,
                       bt.env ? (double)bt.env[ev[k].start] / 1e3 : NAN);
            }
            torsio_detect_track tr;
            torsio_detect_get_track(d, &tr);
            int64_t now = i + (int64_t)m;
            if (dump && now >= d_t0 * bt.fs && now <= d_t1 * bt.fs)
                printf("  %.3f s: f %.2f Hz amp %.3f A noise %.3f A stat %.2f line %d transient %d "
                       "flags %u; truth i1q env %.3f A\n",
                       (double)now / bt.fs, tr.freq_hz, tr.amp_A, tr.noise_A, tr.torsion_stat,
                       tr.line, tr.transient, tr.flags,
                       bt.iq_mode_env ? (double)bt.iq_mode_env[now - 1] : NAN);
            for (int j = 0; j < nw; j++) {
                win *x = &w[j];
                int up = (tr.flags & 1u) != 0;
                if (up && x->raise < 0 && now >= x->lo - before && now <= x->hi)
                    x->raise = now;
                if (now > x->lo && now - (int64_t)m < x->end) { /* this read's samples */
                    int64_t a = i > x->lo ? i : x->lo, b = now < x->end ? now : x->end;
                    for (int64_t k = a; k < b; k++) {
                        int eo = bt.env && bt.env[k] >= a_th;
                        x->n_len++;
                        x->n_env_over += eo;
                        if (bt.env && bt.env[k] > x->env_max)
                            x->env_max = bt.env[k];
                        if (up) {
                            x->n_cov++;
                            x->n_cov_over += eo;
                        } else if (x->raise < 0) {
                            x->n_before++;
                            x->n_before_over += eo;
                        } else if (eo)
                            x->n_down_over++;
                        else
                            x->n_down_under++;
                    }
                }
                if (now < w[j].lo || now > w[j].hi)
                    continue;
                x->blocks++;
                x->transient += tr.transient;
                x->line += tr.line;
                int over = tr.amp_A >= lim, det = tr.torsion_stat >= 1.0;
                x->over += over;
                x->det += det;
                x->both += over && det;
                x->run = over && det ? x->run + 1 : 0;
                if (x->run > x->best_run)
                    x->best_run = x->run;
                x->up |= (tr.flags & 1u) != 0;
                x->max_stat = fmax(x->max_stat, tr.torsion_stat);
                x->lam_sum += tr.noise_A > 0.0 ? (lim / tr.noise_A) * (lim / tr.noise_A) : 0.0;
                x->max_amp = fmax(x->max_amp, tr.amp_A);
                if (bt.iq_mode_env && now - 1 < bt.n)
                    x->max_true = fmax(x->max_true, (double)bt.iq_mode_env[now - 1]);
            }
        }
        for (int j = 0; j < nw; j++) {
            win *x = &w[j];
            int cl = x->up                                   ? C_FLAGGED
                     : (bt.iq_mode_env && x->max_true < lim) ? C_WEAK
                     : 2 * x->transient >= x->blocks         ? C_TRANSIENT
                     : 2 * x->line >= x->blocks              ? C_EXPLAINED
                     : x->over == 0                          ? C_AMP
                     : x->det == 0                           ? C_CUSUM
                                                             : C_DUR;
            count[cl]++;
            n_lab++;
            double lam = x->blocks > 0 ? x->lam_sum / x->blocks : 0.0;
            by_lam[lam < LAM_VIS][cl == C_FLAGGED]++;
            printf("%-9s %s %.3f-%.3f s: true i1q %.2f A (limit %.2f), amp max %.2f, stat max "
                   "%.2f; reads %d: transient %d, line %d, over %d, detected %d, both %d "
                   "(longest run %d)\n",
                   cname[cl], items[it].path, (double)x->lo / bt.fs,
                   (double)(x->hi - grace) / bt.fs, x->max_true, lim, x->max_amp, x->max_stat,
                   x->blocks, x->transient, x->line, x->over, x->det, x->both, x->best_run);
            double L = (double)(x->n_len > 0 ? x->n_len : 1);
            printf("          len %.2f s%s, noise %.2f A rms, truth env max %.2f x the threshold, "
                   "over it %.0f %%; raise %+.3f s; time: flagged %.0f %%, before the raise %.0f "
                   "%%, down after it with the truth over %.0f %% / under %.0f %%; design SNR "
                   "%.1f\n",
                   (double)(x->end - x->lo) / bt.fs, x->in_slip ? " (in a slip)" : "", x->noise,
                   x->env_max / a_th, 100.0 * (double)x->n_env_over / L,
                   x->raise >= 0 ? (double)(x->raise - x->lo) / bt.fs : NAN,
                   100.0 * (double)x->n_cov / L, 100.0 * (double)x->n_before / L,
                   100.0 * (double)x->n_down_over / L, 100.0 * (double)x->n_down_under / L, lam);
            for (int q = 0; q < 8; q++)
                tot[q] += (double)(q == 0   ? x->n_len
                                   : q == 1 ? x->n_cov
                                   : q == 2 ? x->n_before
                                   : q == 3 ? x->n_down_over
                                   : q == 4 ? x->n_down_under
                                   : q == 5 ? x->n_env_over
                                   : q == 6 ? x->n_cov_over
                                            : x->n_before_over) /
                          bt.fs;
        }
        torsio_detect_destroy(d);
        bench_trace_free(&bt);
    }
    printf("\n%d torsion labels (at least %.2f s):", n_lab, rule.min_len_s);
    for (int k = 0; k < NC; k++)
        printf(" %s %d", cname[k], count[k]);
    printf("; %d flags outside every label\n", n_fa);
    printf("design SNR (limit^2 over the block's noise power per bin, mean over the label's reads) "
           "under %.0f, where the sequential test is designed at %.0f instead: %d of %d labels "
           "flagged; at or over it: %d of %d\n",
           LAM_VIS, LAM_VIS, by_lam[1][1], by_lam[1][0] + by_lam[1][1], by_lam[0][1],
           by_lam[0][0] + by_lam[0][1]);
    if (tot[0] > 0)
        printf("labelled time %.1f s, the truth envelope over the threshold in %.1f %% of it "
               "(labels merged across gaps under the grace): flagged %.1f %% (%.1f %% with the "
               "truth over), before the raise %.1f %% (%.1f %% over), flag down after the raise "
               "with the truth over the threshold %.1f %%, under it %.1f %%\n",
               tot[0], 100 * tot[5] / tot[0], 100 * tot[1] / tot[0], 100 * tot[6] / tot[0],
               100 * tot[2] / tot[0], 100 * tot[7] / tot[0], 100 * tot[3] / tot[0],
               100 * tot[4] / tot[0]);
    free(items);
    return 0;
}
