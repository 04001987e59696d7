/* The matching rule of the benchmark (README, "Results"): flags against labelled intervals, the
 * same for every detector. A flag of kind K hits a label of kind K when it is raised inside
 * [onset - before, end + grace]; the label's detection is the earliest such flag; flags raised
 * outside every window of their kind are false alarms, counted over the time outside the
 * windows. Deliberately plain: everything the benchmark reports goes through this one function. */
#include "torsio/bench.h"

#include <math.h>
#include <stdlib.h>

void torsio_bench_rule_default(torsio_bench_rule *r)
{
    r->before_s = TORSIO_BENCH_BEFORE_S;
    r->grace_s = TORSIO_BENCH_GRACE_S;
    r->min_len_s = TORSIO_BENCH_MIN_LEN_S;
}

static int lab_cmp(const void *a, const void *b)
{
    const torsio_bench_label *x = a, *y = b;
    if (x->kind != y->kind)
        return x->kind - y->kind;
    return (x->start > y->start) - (x->start < y->start);
}

int torsio_bench_merge_labels(torsio_bench_label *l, int n, int64_t gap)
{
    if (n <= 1)
        return n;
    qsort(l, (size_t)n, sizeof *l, lab_cmp);
    int m = 0;
    for (int i = 1; i < n; i++) {
        if (l[i].kind == l[m].kind && l[i].start - l[m].end <= gap) {
            if (l[i].end > l[m].end)
                l[m].end = l[i].end;
        } else {
            l[++m] = l[i];
        }
    }
    return m + 1;
}

void torsio_bench_cover(const torsio_bench_label *labels, int n_labels,
                        const torsio_bench_flag *flags, int n_flags, int kind, double fs,
                        const torsio_bench_rule *rule, int *cover)
{
    torsio_bench_rule def;
    if (!rule) {
        torsio_bench_rule_default(&def);
        rule = &def;
    }
    int64_t before = (int64_t)llround(rule->before_s * fs);
    for (int i = 0; i < n_labels; i++) {
        cover[i] = -1;
        if (labels[i].kind != kind)
            continue;
        for (int j = 0; j < n_flags && cover[i] < 0; j++)
            if (flags[j].kind == kind && flags[j].start < labels[i].start - before &&
                (flags[j].end < 0 || flags[j].end > labels[i].start))
                cover[i] = j;
    }
}

int64_t torsio_bench_flagged_in(const torsio_bench_flag *flags, int n_flags, int kind, int64_t lo,
                                int64_t hi, int64_t n_samples)
{
    /* sweep: the flags clipped to [lo, hi), taken in order of start, their union's length */
    int64_t covered = 0, upto = lo;
    for (;;) {
        int best = -1;
        int64_t bs = 0, be = 0;
        for (int j = 0; j < n_flags; j++) {
            if (flags[j].kind != kind)
                continue;
            int64_t s = flags[j].start > upto ? flags[j].start : upto;
            int64_t e = flags[j].end < 0 ? n_samples : flags[j].end;
            if (e > hi)
                e = hi;
            if (e <= s)
                continue;
            if (best < 0 || s < bs) {
                best = j;
                bs = s;
                be = e;
            }
        }
        if (best < 0)
            return covered;
        /* extend over the flags that overlap this one */
        for (int again = 1; again;) {
            again = 0;
            for (int j = 0; j < n_flags; j++) {
                int64_t e = flags[j].end < 0 ? n_samples : flags[j].end;
                if (e > hi)
                    e = hi;
                if (flags[j].kind == kind && flags[j].start <= be && e > be) {
                    be = e;
                    again = 1;
                }
            }
        }
        covered += be - bs;
        upto = be;
    }
}

typedef struct win {
    int64_t lo, hi; /* inclusive sample range of a window */
} win;

static int win_cmp(const void *a, const void *b)
{
    const win *x = a, *y = b;
    return (x->lo > y->lo) - (x->lo < y->lo);
}

int torsio_bench_match(const torsio_bench_label *labels, int n_labels,
                       const torsio_bench_flag *flags, int n_flags, int kind, double fs,
                       int64_t n_samples, const torsio_bench_rule *rule, int *hit, int64_t *outside)
{
    torsio_bench_rule def;
    if (!rule) {
        torsio_bench_rule_default(&def);
        rule = &def;
    }
    int64_t before = (int64_t)llround(rule->before_s * fs),
            grace = (int64_t)llround(rule->grace_s * fs);
    win *w = malloc(sizeof(win) * (size_t)(n_labels > 0 ? n_labels : 1));
    int nw = 0;
    for (int i = 0; i < n_labels; i++) {
        if (labels[i].kind != kind) {
            if (hit)
                hit[i] = -1;
            continue;
        }
        int64_t lo = labels[i].start - before, hi = labels[i].end + grace;
        int best = -1;
        for (int j = 0; j < n_flags; j++)
            if (flags[j].kind == kind && flags[j].start >= lo && flags[j].start <= hi &&
                (best < 0 || flags[j].start < flags[best].start))
                best = j;
        if (hit)
            hit[i] = best;
        if (w) {
            w[nw].lo = lo;
            w[nw].hi = hi;
            nw++;
        }
    }
    int fa = 0;
    for (int j = 0; j < n_flags; j++) {
        if (flags[j].kind != kind)
            continue;
        int in = 0;
        for (int k = 0; k < nw && !in; k++)
            in = flags[j].start >= w[k].lo && flags[j].start <= w[k].hi;
        fa += !in;
    }
    if (outside) {
        /* union of the windows clipped to the trace */
        int64_t covered = 0, cur_lo = 0, cur_hi = -1;
        if (w && nw > 0)
            qsort(w, (size_t)nw, sizeof(win), win_cmp);
        for (int k = 0; k < nw; k++) {
            int64_t lo = w[k].lo < 0 ? 0 : w[k].lo,
                    hi = w[k].hi >= n_samples ? n_samples - 1 : w[k].hi;
            if (hi < lo)
                continue;
            if (lo > cur_hi + 1) {
                if (cur_hi >= cur_lo)
                    covered += cur_hi - cur_lo + 1;
                cur_lo = lo;
                cur_hi = hi;
            } else if (hi > cur_hi) {
                cur_hi = hi;
            }
        }
        if (cur_hi >= cur_lo)
            covered += cur_hi - cur_lo + 1;
        *outside = n_samples - covered;
    }
    free(w);
    return fa;
}
