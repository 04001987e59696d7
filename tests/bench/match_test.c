/* The matching rule on hand-made labels and flags: hits inside [onset - 0.5 s, end + 0.5 s]
 * (both ends inclusive), the earliest flag is the detection, flags outside every window of their
 * kind are false alarms, other kinds are ignored, the time outside the windows is the union's
 * complement, and the order of labels and flags does not matter. */
#include "check.h"
#include "torsio/bench.h"

#include <stdlib.h>

#define FS 1000.0

static torsio_bench_flag F(int kind, int64_t start)
{
    torsio_bench_flag f = {kind, start, start + 100, 55.0, 0.3, 8.0};
    return f;
}

int main(void)
{
    torsio_bench_rule r;
    torsio_bench_rule_default(&r);
    CHECK(r.before_s == 0.5 && r.grace_s == 0.5 && r.min_len_s == 0.1,
          "default rule %.2f %.2f %.2f", r.before_s, r.grace_s, r.min_len_s);

    torsio_bench_label L[] = {{TORSIO_BENCH_TORSION, 1000, 2000},
                              {TORSIO_BENCH_TORSION, 5000, 5500},
                              {TORSIO_BENCH_SLIP, 1100, 1600},
                              {TORSIO_BENCH_TORSION, 8000, 8200}};
    torsio_bench_flag fl[] = {
        F(TORSIO_BENCH_TORSION, 1500), /* inside label 0, not the earliest */
        F(TORSIO_BENCH_TORSION, 600),  /* 0.4 s before label 0: its detection */
        F(TORSIO_BENCH_TORSION, 3000), /* 1 s after label 0's end: false alarm */
        F(TORSIO_BENCH_TORSION, 6001), /* 1 sample past label 1's grace: false alarm */
        F(TORSIO_BENCH_TORSION, 6000), /* exactly at label 1's grace end: hit */
        F(TORSIO_BENCH_SLIP, 1050),    /* slip label: 50 ms early */
        F(TORSIO_BENCH_SLIP, 9500),    /* slip false alarm */
        F(TORSIO_BENCH_TORSION, 499),  /* 1 sample before label 0's window: false alarm */
    };
    int nf = (int)(sizeof fl / sizeof fl[0]), nl = 4, hit[4];
    int64_t out = 0;
    int fa = torsio_bench_match(L, nl, fl, nf, TORSIO_BENCH_TORSION, FS, 10000, &r, hit, &out);
    CHECK(hit[0] == 1, "label 0 detected by the flag at 600: %d", hit[0]);
    CHECK(hit[1] == 4, "label 1 detected at its grace end: %d", hit[1]);
    CHECK(hit[2] == -1, "slip label ignored for torsion: %d", hit[2]);
    CHECK(hit[3] == -1, "label 3 missed: %d", hit[3]);
    CHECK(fa == 3, "three torsion false alarms (499, 3000, 6001): %d", fa);
    /* windows [500, 2500], [4500, 6000], [7500, 8700]: 2001 + 1501 + 1201 samples */
    CHECK(out == 10000 - 2001 - 1501 - 1201, "outside %lld", (long long)out);

    int fs_ = torsio_bench_match(L, nl, fl, nf, TORSIO_BENCH_SLIP, FS, 10000, &r, hit, &out);
    CHECK(hit[2] == 5 && hit[0] == -1 && hit[1] == -1, "slip label hit by flag 5: %d", hit[2]);
    CHECK(fs_ == 1, "one slip false alarm: %d", fs_);
    CHECK(out == 10000 - 1501, "slip outside %lld", (long long)out);

    /* order does not matter: reverse both */
    torsio_bench_label Lr[4];
    torsio_bench_flag fr[8];
    for (int i = 0; i < nl; i++)
        Lr[i] = L[nl - 1 - i];
    for (int i = 0; i < nf; i++)
        fr[i] = fl[nf - 1 - i];
    int hr[4];
    int64_t outr;
    int far = torsio_bench_match(Lr, nl, fr, nf, TORSIO_BENCH_TORSION, FS, 10000, &r, hr, &outr);
    CHECK(far == 3 && outr == 10000 - 2001 - 1501 - 1201, "reversed: fa %d out %lld", far,
          (long long)outr);
    CHECK(hr[3] == nf - 1 - 1 && hr[2] == nf - 1 - 4 && hr[1] == -1 && hr[0] == -1,
          "reversed hits %d %d %d %d", hr[0], hr[1], hr[2], hr[3]);

    /* overlapping windows are counted once; windows clipped to the trace */
    torsio_bench_label L2[] = {{TORSIO_BENCH_TORSION, 1000, 2000},
                               {TORSIO_BENCH_TORSION, 2200, 3000},
                               {TORSIO_BENCH_TORSION, 200, 300},
                               {TORSIO_BENCH_TORSION, 9900, 10000}};
    int h2[4];
    torsio_bench_match(L2, 4, NULL, 0, TORSIO_BENCH_TORSION, FS, 10000, &r, h2, &out);
    /* [0, 800] U [500, 2500] U [1700, 3500] = [0, 3500]; [9400, 9999] */
    CHECK(out == 10000 - 3501 - 600, "union outside %lld", (long long)out);
    CHECK(h2[0] == -1 && h2[3] == -1, "no flags, no hits");

    /* another rule: no early tolerance, 0.1 s grace */
    torsio_bench_rule tight = {0.0, 0.1, 0.1};
    torsio_bench_flag f3[] = {F(TORSIO_BENCH_TORSION, 999), F(TORSIO_BENCH_TORSION, 2100)};
    int h3[4];
    int fa3 = torsio_bench_match(L, nl, f3, 2, TORSIO_BENCH_TORSION, FS, 10000, &tight, h3, NULL);
    CHECK(h3[0] == 1 && fa3 == 1, "tight rule: hit %d fa %d", h3[0], fa3);
    /* merging: fragments of one kind closer than the gap become one event, other kinds apart */
    torsio_bench_label M[] = {
        {TORSIO_BENCH_TORSION, 3000, 3100}, {TORSIO_BENCH_SLIP, 1000, 1500},
        {TORSIO_BENCH_TORSION, 1000, 1050}, {TORSIO_BENCH_TORSION, 1400, 1450},
        {TORSIO_BENCH_TORSION, 1950, 2200}, {TORSIO_BENCH_SLIP, 1900, 2000}};
    int nm = torsio_bench_merge_labels(M, 6, 500);
    CHECK(nm == 3, "merged into 3 events: %d", nm);
    CHECK(M[0].kind == TORSIO_BENCH_SLIP && M[0].start == 1000 && M[0].end == 2000,
          "slip 1000..2000: %d %lld..%lld", M[0].kind, (long long)M[0].start, (long long)M[0].end);
    CHECK(M[1].kind == TORSIO_BENCH_TORSION && M[1].start == 1000 && M[1].end == 2200,
          "torsion 1000..2200 (gaps 350 and 500 merge): %lld..%lld", (long long)M[1].start,
          (long long)M[1].end);
    CHECK(M[2].start == 3000 && M[2].end == 3100, "torsion 3000..3100 apart (gap 800)");

    /* covered: a flag raised before the window and still up at the onset flags the label (and
     * is a false alarm where it was raised); one that cleared before does not */
    torsio_bench_label C[] = {{TORSIO_BENCH_TORSION, 5000, 5600},
                              {TORSIO_BENCH_TORSION, 8000, 8100}};
    torsio_bench_flag cf[] = {{TORSIO_BENCH_TORSION, 3000, 5200, 55, 0.3, 8},
                              {TORSIO_BENCH_TORSION, 6500, 7400, 55, 0.3, 8}};
    int cov[2], hh[2];
    torsio_bench_cover(C, 2, cf, 2, TORSIO_BENCH_TORSION, FS, &r, cov);
    int fac = torsio_bench_match(C, 2, cf, 2, TORSIO_BENCH_TORSION, FS, 10000, &r, hh, NULL);
    CHECK(cov[0] == 0 && hh[0] == -1, "label 0 covered by the flag from 3000: cover %d hit %d",
          cov[0], hh[0]);
    CHECK(cov[1] == -1 && hh[1] == -1, "label 1: the flag cleared at 7400, none: %d %d", cov[1],
          hh[1]);
    CHECK(fac == 2, "both flags raised outside the windows are false alarms: %d", fac);

    /* time covered: the union of the flags of the kind within [lo, hi); a flag still raised
     * (end -1) runs to the end of the trace; other kinds do not count */
    torsio_bench_flag uf[] = {{TORSIO_BENCH_TORSION, 1000, 1500, 55, 0.3, 8},
                              {TORSIO_BENCH_TORSION, 1400, 2000, 55, 0.3, 8},
                              {TORSIO_BENCH_SLIP, 0, 9000, NAN, NAN, NAN},
                              {TORSIO_BENCH_TORSION, 2500, -1, 55, 0.3, 8}};
    int64_t u1 = torsio_bench_flagged_in(uf, 4, TORSIO_BENCH_TORSION, 1200, 3000, 10000);
    CHECK(u1 == 800 + 500, "overlapping flags 1200..2000 and 2500..3000: %lld", (long long)u1);
    int64_t u2 = torsio_bench_flagged_in(uf, 4, TORSIO_BENCH_TORSION, 9000, 12000, 10000);
    CHECK(u2 == 1000, "a flag still raised covers to the trace end: %lld", (long long)u2);
    int64_t u3 = torsio_bench_flagged_in(uf, 4, TORSIO_BENCH_TORSION, 2000, 2500, 10000);
    CHECK(u3 == 0, "between the flags: %lld", (long long)u3);
    CHECK(torsio_bench_flagged_in(uf, 4, TORSIO_BENCH_SLIP, 100, 200, 10000) == 100, "slip flag");
    return check_report();
}
