/* The detector's vector kernels against plain scalar references, bit for bit: every variant of
 * the Goertzel bank (SSE2 lanes, AVX lanes where the CPU has them) must give exactly the values
 * of the scalar recurrence s[n] = (x[n] - s[n-2]) + c s[n-1], in double, each product and sum
 * rounded on its own (an FMA or a reordering in one variant would change the detector's results
 * with the machine it runs on); every variant of the f1 probes' loop (scalar, AVX) the state of
 * the C99 complex-number loop it replaced; every variant of the conditioning's median-of-three
 * repair (SSE2, AVX2) the serial repair's output, counts and maximum; the slip fit's exact sums
 * (AVX2, in any order) the serial sums; the decimator's accumulators in one AVX2 vector, in a whole
 * detector, its two SSE quads; cos y + i sin y, cexp(I y). */
#include <string.h>

#include "check.h"
#include "det_internal.h"
#include "synth.h"

static void reference(const double *v, int N, const double *c, int nb, double *s1, double *s2)
{
    for (int b = 0; b < nb; b++) {
        double p = 0.0, q = 0.0;
        for (int n = 0; n < N; n++) {
            double t = (v[n] - q) + c[b] * p;
            q = p;
            p = t;
        }
        s1[b] = p;
        s2[b] = q;
    }
}

/* The f1 probes' loop as it was written with C99 complex numbers (before det_probe_run spelled the
 * arithmetic out): the reference for every variant. */
static void probe_reference(torsio_detector *det, const float *q, size_t m)
{
    double complex a[4] = {det->pr_acc[0], det->pr_acc[1], det->pr_acc[2], det->pr2_acc};
    double complex p[4] = {det->pr_ph[0], det->pr_ph[1], det->pr_ph[2], det->pr2_ph};
    const double complex r[4] = {det->pr_rot[0], det->pr_rot[1], det->pr_rot[2], det->pr2_rot};
    double complex wq = det->pr_wq;
    double last = det->pr_last, w2 = det->pr_w2;
    const int64_t half = det->pr_L / 2 - det->pr_n;
    for (size_t j = 0; j < m; j++) {
        if ((int64_t)j == half)
            for (int k = 0; k < 3; k++)
                det->pr_half[k] = a[k];
        double xq = (double)q[j], w = 0.5 - 0.5 * creal(wq), x = w * (xq - last);
        last = xq;
        w2 += w * w;
        wq *= det->pr_wr;
        for (int k = 0; k < 4; k++)
            a[k] += x * conj(p[k]);
        for (int k = 0; k < 4; k++)
            p[k] *= r[k];
    }
    det->pr_last = last;
    det->pr_w2 = w2;
    det->pr_wq = wq;
    for (int k = 0; k < 3; k++)
        det->pr_acc[k] = a[k], det->pr_ph[k] = p[k];
    det->pr2_acc = a[3];
    det->pr2_ph = p[3];
    det->pr_n += (int64_t)m;
}

static double complex unit(rng *r) { return cexp(I * 2.0 * M_PI * rng_unif(r)); }

/* Random probe states and inputs through every variant and the reference: the same bits. */
static int probe_variants(rng *r)
{
    static torsio_detector a, b;
    float q[700];
    int variants = 0;
    for (int variant = 0; variant < 2; variant++) {
        int ran = 0, same = 1;
        for (int trial = 0; trial < 300 && same; trial++) {
            memset(&a, 0, sizeof a);
            a.pr_L = 100 + (int64_t)(rng_next(r) % 1000);
            a.pr_n = (int64_t)(rng_next(r) % (uint64_t)a.pr_L);
            a.pr_last = 2000.0 * (rng_unif(r) - 0.5);
            a.pr_w2 = 100.0 * rng_unif(r);
            a.pr_wq = unit(r);
            a.pr_wr = cexp(I * 2.0 * M_PI / (double)a.pr_L);
            for (int k = 0; k < 3; k++) {
                a.pr_acc[k] = trial % 5 == 0 ? 0.0 : 1e4 * (rng_unif(r) - 0.5) + I * rng_gauss(r);
                a.pr_ph[k] = unit(r);
                a.pr_rot[k] = cexp(I * 0.9 * M_PI * rng_unif(r));
            }
            a.pr2_acc = trial % 5 == 0 ? 0.0 : rng_gauss(r) - I * rng_gauss(r);
            a.pr2_ph = unit(r);
            a.pr2_rot = cexp(I * 0.9 * M_PI * rng_unif(r));
            size_t m = 1 + (size_t)(rng_next(r) % 700);
            double dc = 3000.0 * (rng_unif(r) - 0.5), sc = trial % 9 == 0 ? 1e25 : 50 * rng_unif(r);
            for (size_t j = 0; j < m; j++) /* quantised: repeated samples, x = 0 steps */
                q[j] = (float)(dc + round(sc * (rng_unif(r) - 0.5)));
            b = a;
            probe_reference(&a, q, m);
            if (det_probe_run_variant(&b, q, m, variant) != 0)
                break; /* not on this CPU */
            ran = 1;
            same = memcmp(a.pr_acc, b.pr_acc, sizeof a.pr_acc) == 0 &&
                   memcmp(a.pr_ph, b.pr_ph, sizeof a.pr_ph) == 0 &&
                   memcmp(a.pr_half, b.pr_half, sizeof a.pr_half) == 0 &&
                   memcmp(&a.pr2_acc, &b.pr2_acc, sizeof a.pr2_acc) == 0 &&
                   memcmp(&a.pr2_ph, &b.pr2_ph, sizeof a.pr2_ph) == 0 &&
                   memcmp(&a.pr_wq, &b.pr_wq, sizeof a.pr_wq) == 0 &&
                   memcmp(&a.pr_w2, &b.pr_w2, sizeof a.pr_w2) == 0 && a.pr_last == b.pr_last &&
                   a.pr_n == b.pr_n;
            CHECK(same, "probe variant %d, %zu samples: not bitwise the C99 complex loop", variant,
                  m);
        }
        variants += ran;
    }
    return variants;
}

/* The median-of-three repair sample by sample (det_cond.c's serial path): the reference for
 * every variant of the vector scan. */
static void spike_reference(float *pa, float *pb, const float *x, size_t n, float thr, float *q,
                            uint64_t *spikes, uint64_t *n_rough, float *s_max)
{
    float a = *pa, b = *pb;
    for (size_t i = 0; i < n; i++) {
        float c = x[i], lo = a < c ? a : c, hi = a < c ? c : a, r = b;
        float d1 = b - hi, d2 = lo - b, so = d1 > d2 ? d1 : d2;
        *n_rough += so > 2.5f; /* ROUGH_FLOOR_A */
        *s_max = so > *s_max ? so : *s_max;
        if (b - hi > thr) {
            r = hi;
            (*spikes)++;
        } else if (lo - b > thr) {
            r = lo;
            (*spikes)++;
        }
        q[i] = r;
        a = r;
        b = c;
    }
    *pa = a;
    *pb = b;
}

/* Random inputs quantised to 1 A or 0.5 A steps (stand-outs exactly at the roughness floor) with spikes (none, few, many) through every variant of the repair and
 * the reference: the same output, counts, maximum and state. */
static int spike_variants(rng *r)
{
    float x[600], q0[600], q1[600];
    int variants = 0;
    for (int variant = 0; variant < 2; variant++) {
        int ran = 0, same = 1;
        for (int trial = 0; trial < 400 && same; trial++) {
            size_t n = 1 + (size_t)(rng_next(r) % 600);
            double dc = 2000.0 * (rng_unif(r) - 0.5), sc = 20.0 * rng_unif(r);
            double p_spike = trial % 3 == 0 ? 0.0 : (trial % 3 == 1 ? 0.002 : 0.05);
            for (size_t j = 0; j < n; j++) {
                x[j] = (float)(dc + (trial % 2 ? round(sc * rng_gauss(r))
                                               : 0.5 * round(2.0 * sc * rng_gauss(r))));
                if (rng_unif(r) < p_spike)
                    x[j] +=
                        (float)(rng_unif(r) < 0.5 ? -1.0 : 1.0) * (float)(50 + rng_next(r) % 500);
            }
            float thr = (float)(5.0 + 30.0 * rng_unif(r));
            float a0 = (float)dc, b0 = (float)dc, a1 = a0, b1 = b0;
            float m0 = trial % 4 == 0 ? -INFINITY : 0.0f, m1 = m0;
            uint64_t sp0 = 0, sp1 = 0, nr0 = 0, nr1 = 0;
            spike_reference(&a0, &b0, x, n, thr, q0, &sp0, &nr0, &m0);
            if (det_spike_repair_variant(&a1, &b1, x, n, thr, q1, &sp1, &nr1, &m1, variant) != 0)
                break; /* not on this CPU */
            ran = 1;
            same = memcmp(q0, q1, sizeof(float) * n) == 0 && sp0 == sp1 && nr0 == nr1 && m0 == m1 &&
                   a0 == a1 && b0 == b1;
            CHECK(same, "spike repair variant %d, %zu samples: not the serial repair", variant, n);
        }
        variants += ran;
    }
    return variants;
}

/* The slip baseline's fit sums as det_slip.c's lane_sums adds them, one mean after the other in
 * double (i1q's and the smoothed i1q's, less their means at m_i; i1q's squared increments): the
 * reference for every variant of det_lane_sums_variant. */
static void lane_reference(const torsio_detector *det, int j, int n, double *o)
{
    const double zq = det->mq[det->m_i], zu = det->mu[det->m_i];
    double sq = 0, tq = 0, qq = 0, su = 0, tu = 0, qu = 0, sd = 0, yl = 0;
    for (int k = 0; k < n; k++) {
        const double yq = det->mq[(j + k) % SLIP_HIST] - zq, yu = det->mu[(j + k) % SLIP_HIST] - zu;
        if (k > 0)
            sd += (yq - yl) * (yq - yl);
        yl = yq;
        sq += yq, tq += k * yq, qq += yq * yq;
        su += yu, tu += k * yu, qu += yu * yu;
    }
    const double v[8] = {sq, su, tq, tu, qq, qu, sd, yl};
    memcpy(o, v, sizeof v);
}

/* A float of the binade with sign and exponent field top (9 bits) and mantissa m. */
static float binade_float(unsigned top, unsigned m)
{
    const unsigned b = (top << 23) | (m & 0x7fffffu);
    float f;
    memcpy(&f, &b, sizeof f);
    return f;
}

/* Random rings through every variant of the fit sums and the reference: within one binade (the
 * exact sums run: the widest spans and largest sums of the bound included, subnormals and the
 * largest exponents) and across binades (the exact sums must decline); the same bits. Returns
 * the number of windows the exact sums took, or -1 where the CPU lacks them. */
static int lane_variants(rng *r)
{
    static torsio_detector d;
    int taken = 0, declined = 0;
    for (int trial = 0; trial < 3000; trial++) {
        memset(&d, 0, sizeof d);
        const int kind = trial % 3; /* 0, 1: one binade; 2: across binades */
        const int one = kind != 2;
        const unsigned e =
            trial % 17 == 0 ? 0u : (trial % 19 == 0 ? 250u : 1u + (unsigned)(rng_next(r) % 250));
        const unsigned top = ((unsigned)(rng_next(r) & 1u) << 8) | e;
        for (int i = 0; i < SLIP_HIST; i++) {
            const unsigned m = (unsigned)(rng_next(r) & 0x7fffffu);
            if (one) { /* extremes of the mantissa often: the widest span of the binade */
                const uint64_t u = rng_next(r) % 4;
                d.mq[i] = binade_float(top, u == 0 ? 0u : (u == 1 ? 0x7fffffu : m));
                d.mu[i] = binade_float(top, (unsigned)(rng_next(r) & 0x7fffffu));
            } else if (trial % 2) { /* the binade and the next few, full mantissas: y^2 and its
                                       sums need more than 53 bits, the order of the sums shows */
                d.mq[i] = binade_float(top + (unsigned)(rng_next(r) % 4), m);
                d.mu[i] = binade_float(top + (unsigned)(rng_next(r) % 4),
                                       (unsigned)(rng_next(r) & 0x7fffffu));
            } else { /* near zero, both signs, or a ramp across a power of two */
                d.mq[i] = trial % 4 == 1 ? (float)(rng_gauss(r) * 0.3)
                                         : (float)(500.0 + 0.5 * i + rng_gauss(r));
                d.mu[i] = (float)(1000.0 + 0.9 * i + rng_gauss(r));
            }
        }
        d.m_i = (int)(rng_next(r) % SLIP_HIST);
        const int shortw = trial % 4 == 3;
        const int n = shortw ? 20 : SLIP_HIST - SLIP_RECENT; /* det_slip.c: SLIP_SHORT 20 */
        const int j = shortw ? (d.m_i + SLIP_HIST - SLIP_RECENT - 20) % SLIP_HIST : d.m_i;
        double ref[8];
        lane_reference(&d, j, n, ref);
        for (int variant = -1; variant <= 1; variant++) {
            v2df s, st, ss;
            double sdq = 0.0, yl = 0.0;
            const int rc = det_lane_sums_variant(&d, j, n, &s, &st, &ss, &sdq, &yl, variant);
            if (variant == 1 && rc != 0) {
                if (one && __builtin_cpu_supports("avx2"))
                    CHECK(0, "exact fit sums declined a window within one binade (top 0x%x)", top);
                declined++;
                continue;
            }
            if (variant == 1)
                taken++;
            const double got[8] = {s[0], s[1], st[0], st[1], ss[0], ss[1], sdq, yl};
            CHECK(rc == 0 && memcmp(got, ref, sizeof got) == 0,
                  "fit sums variant %d, n %d, %s: not bitwise the serial sums", variant, n,
                  one ? "one binade" : "across binades");
        }
    }
    CHECK(declined > 0, "the exact fit sums never declined a window (across binades they must)");
    return taken > 0 ? taken : -1;
}

/* The long fit's sums and the pair means' sums slid along the ring (det_slide_sums_variant)
 * against the serial sums at every mean of long streams: stretches within one binade (the widest
 * spans of its mantissa, subnormals, both signs), a ramp across powers of two, a channel near
 * zero, an Inf, and gap bridges rewriting the newest means (as gap_hold does, before they enter
 * the window); the same bits at each. Returns the means the slid sums took (they must take some
 * and decline some). */
static int slide_variants(rng *r)
{
    static torsio_detector d;
    int taken = 0, declined = 0, ptaken = 0;
    for (int trial = 0; trial < 40; trial++) {
        memset(&d, 0, sizeof d);
        unsigned top = 0;
        int left = 0, kind = 0;
        for (int t = 0; t < 1500; t++) {
            if (left-- <= 0) { /* a new stretch */
                kind = (int)(rng_next(r) % 8);
                left = 20 + (int)(rng_next(r) % 150);
                const unsigned e = rng_next(r) % 7 == 0 ? 0u : 1u + (unsigned)(rng_next(r) % 253);
                top = ((unsigned)(rng_next(r) & 1u) << 8) | e;
            }
            float q, u;
            if (kind <= 1) { /* one binade, often the mantissa's extremes */
                const uint64_t x = rng_next(r) % 4;
                const unsigned m = (unsigned)(rng_next(r) & 0x7fffffu);
                q = binade_float(top, x == 0 ? 0u : (x == 1 ? 0x7fffffu : m));
                u = binade_float(top, (unsigned)(rng_next(r) & 0x7fffffu));
            } else if (kind == 2) { /* a ramp across powers of two */
                q = (float)(500.0 + 7.0 * t + rng_gauss(r));
                u = (float)(1000.0 + 0.9 * t);
            } else if (kind == 3) { /* near zero, both signs */
                q = (float)(0.3 * rng_gauss(r));
                u = (float)(800.0 + rng_gauss(r));
            } else if (kind == 4) { /* one binade in i1q, the smoothed channel across two */
                q = binade_float(top, (unsigned)(rng_next(r) & 0x7fffffu));
                u = binade_float(0x80u + (unsigned)(rng_next(r) % 2), 0x1234u);
            } else if (kind == 5) { /* three binades, full mantissas: the squares' sums over 2^53
                                       u^2, the serial sums round */
                q = binade_float(top + (unsigned)(rng_next(r) % 3), (unsigned)rng_next(r));
                u = binade_float(top + (unsigned)(rng_next(r) % 3), (unsigned)rng_next(r));
            } else if (kind == 6) { /* the binade's top, its bottom every 44th mean: the pair
                                       means' squares sum over 2^53 (u / 2)^2 when z0 is there */
                q = binade_float(top, t % 44 == 0 ? 0u : 0x7fffffu - (unsigned)(rng_next(r) % 64));
                u = binade_float(top, 0x7fffffu);
            } else { /* a level at a power of two and its noise: two binades, exact */
                q = (float)(-256.0 + 3.0 * rng_gauss(r));
                u = (float)(1024.0 + 0.5 * rng_gauss(r));
            }
            if (rng_next(r) % 500 == 0)
                q = INFINITY;
            v2df s, st, ss;
            double sdq = 0.0, yl = 0.0;
            double pr[3];
            const int rc = det_slide_sums_variant(&d, q, u, &s, &st, &ss, &sdq, &yl, pr);
            if (rng_next(r) % 40 == 0) { /* a bridge over the newest means (gap_hold's) */
                const int nb = 1 + (int)(rng_next(r) % 11);
                for (int k = 0; k < nb; k++) {
                    const int j = (d.m_i + SLIP_HIST - 1 - k) % SLIP_HIST;
                    d.mq[j] = 0.5f * d.mq[j] + 1.0f, d.mu[j] = -d.mu[j];
                }
            }
            if (rc < 0)
                continue;
            /* the window from the oldest mean (a bridge leaves it alone) */
            double ref[8], pref[3] = {0, 0, 0};
            lane_reference(&d, d.m_i, SLIP_HIST - SLIP_RECENT, ref);
            for (int k = 0; k < SLIP_HIST - SLIP_RECENT - 1; k++) { /* det_slip.c pair_fit's */
                const double a = d.mq[(d.m_i + k) % SLIP_HIST];
                const double y = 0.5 * (a + d.mq[(d.m_i + k + 1) % SLIP_HIST]) - d.mq[d.m_i];
                pref[0] += y, pref[1] += k * y, pref[2] += y * y;
            }
            int psame = 1;
            for (int k = 0; k < 3; k++)
                psame &=
                    memcmp(&pr[k], &pref[k], sizeof pr[k]) == 0 || (isnan(pr[k]) && isnan(pref[k]));
            CHECK(psame, "slid pair sums (%s), trial %d mean %d: not bitwise the serial sums",
                  rc & 2 ? "exact" : "serial", trial, t);
            ptaken += rc >> 1;
            const double got[8] = {s[0], s[1], st[0], st[1], ss[0], ss[1], sdq, yl};
            int same = 1; /* bit for bit; a NaN of an Inf's window as a NaN (its payload is the
                             compiler's choice of operand order) */
            for (int k = 0; k < 8; k++)
                same &= memcmp(&got[k], &ref[k], sizeof got[k]) == 0 ||
                        (isnan(got[k]) && isnan(ref[k]));
            CHECK(same, "slid fit sums (%s), trial %d mean %d: not bitwise the serial sums",
                  rc & 1 ? "exact" : "serial", trial, t);
            taken += rc & 1, declined += !(rc & 1);
        }
    }
    CHECK(declined > 0 && taken > 0, "slid fit sums: %d taken, %d declined", taken, declined);
    CHECK(ptaken > 0 && ptaken < taken + declined, "slid pair sums: %d taken of %d", ptaken,
          taken + declined);
    return taken;
}

/* A detector fed as torsio_detect_process feeds it, its decimator in one variant (events into ev,
 * cap; returns how many). */
static size_t feed(torsio_detector *det, const float *frames, size_t n, torsio_event *ev,
                   size_t cap, int variant, int *ran)
{
    outbuf o = {ev, cap, 0};
    if (det_process_variant(det, &o, frames, n, variant) != 0) {
        *ran = 0;
        return 0;
    }
    return o.n;
}

/* Every variant of the decimator against the SSE quads in a whole detector: a synthetic i1q
 * (noise, a sweeping line, an oscillation, commanded ramps; i1d and i1q* beside it for three
 * inputs) at 5 and 12 kHz in random pieces: after each piece the decimator's sums, its outputs in
 * the block and frame rings, the 10 ms sums and the events bitwise those of the quads. Returns
 * the variants that ran against it (0: the CPU has none but the quads). */
static int decimate_variants(rng *r)
{
    enum { CAP = 256 };
    static float x[3 * 12000 * 20];
    static double s[12000 * 20];
    static torsio_event ea[CAP], eb[CAP];
    int ran_any = 0;
    for (int run = 0; run < 4; run++) {
        const double fs = run < 2 ? 5000.0 : 12000.0;
        const int nin = run % 2 ? 3 : 1;
        const size_t n = (size_t)(20.0 * fs);
        rng g = {100 + (uint64_t)run};
        synth_speed_input(s, x, n, fs, nin, 10, 12, 8.0, &g);
        torsio_detect_config cfg;
        torsio_detect_config_default(&cfg);
        cfg.sample_rate = fs;
        cfg.inputs = nin == 3 ? TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF : TORSIO_IN_IQ;
        int err = 0;
        torsio_detector *a = torsio_detect_create(&cfg, &err),
                        *b = torsio_detect_create(&cfg, &err);
        CHECK(a && b, "create: %s", torsio_detect_strerror(err));
        if (!a || !b)
            return 0;
        int ran = 1, same = 1;
        size_t na = 0, nb = 0;
        for (size_t i = 0; i < n && ran && same;) {
            size_t m = 1 + (size_t)(rng_next(r) % 3000);
            if (m > n - i)
                m = n - i;
            na += feed(a, x + i * (size_t)nin, m, ea + na, CAP - na, 0, &ran);
            nb += feed(b, x + i * (size_t)nin, m, eb + nb, CAP - nb, 1, &ran);
            if (!ran)
                break;
            same = memcmp(a->acc, b->acc, sizeof a->acc) == 0 &&
                   memcmp(a->ring, b->ring, sizeof a->ring) == 0 &&
                   memcmp(a->fring, b->fring, sizeof a->fring) == 0 && a->ndec == b->ndec &&
                   a->pos == b->pos && a->phase == b->phase && a->mq_acc == b->mq_acc &&
                   a->mq_acc2 == b->mq_acc2 && a->md_acc == b->md_acc && na == nb;
            for (size_t e = 0; same && e < na; e++)
                same = events_equal(&ea[e], &eb[e]);
            CHECK(same,
                  "decimator variant 1, %.0f Hz, %d inputs, at sample %zu: not bitwise the SSE "
                  "quads",
                  fs, nin, i);
            i += m;
        }
        if (ran)
            CHECK(na > 0, "no events at %.0f Hz, %d inputs (the test's stream is meant to raise)",
                  fs, nin);
        ran_any |= ran;
        torsio_detect_destroy(a);
        torsio_detect_destroy(b);
    }
    return ran_any;
}

/* det_front.c's line references take e^{i y} as cos y + i sin y where they took cexp(I y): the
 * same bits wherever cexp computes exp(+-0) cos y, exp(+-0) sin y from one sincos (glibc), which
 * this checks over the phases and rotations the cancellers see (y = 2 pi ph, ph in [0, 1); y =
 * 2 pi f / fd, f / fd in [0, 0.5]) and at zero and the tiny. Returns the values compared. */
static int phasor_same(rng *r)
{
    int n = 0;
    for (int k = 0; k < 20000; k++) {
        const double ph = k < 4 ? (double[]){0.0, 1e-310, 1e-20, 0.5}[k] : rng_unif(r);
        const double y = 2.0 * M_PI * ph * (k % 2 ? 0.5 : 1.0);
        const double complex z = cexp(I * y);
        const double c = cos(y), s = sin(y);
        CHECK(memcmp(&c, (const double *)&z, sizeof c) == 0 &&
                  memcmp(&s, (const double *)&z + 1, sizeof s) == 0,
              "cexp(I y) is not cos y + i sin y bit for bit at y = %.17g", y);
        n++;
    }
    return n;
}

/* The trend's and the frame's output loops (det_front.c) in each variant against the scalar
 * loop (variant 0), bit for bit: random lengths (tails of 1-3 past the quads), scales from
 * subnormal to 1e300 (Inf and NaN in the products), signed zeros. Returns the variants that ran
 * beside the scalar one. */
static int out_variants(rng *r)
{
    static double v0[BLOCK_MAX], v1[BLOCK_MAX];
    static float w[BLOCK_MAX], fr[BLOCK_MAX];
    int ran = 0;
    for (int trial = 0; trial < 2000; trial++) {
        const int N = 1 + (int)(rng_next(r) % BLOCK_MAX);
        const double scale = trial % 5 == 0 ? 1e-310 : (trial % 7 == 0 ? 1e300 : 100.0);
        for (int n = 0; n < N; n++) {
            v0[n] = trial % 13 == 0 ? -0.0 : scale * rng_gauss(r);
            w[n] = (float)rng_unif(r);
            fr[n] = (float)(trial % 11 == 0 ? 0.0 : 300.0 * rng_gauss(r));
        }
        const double c0 = rng_gauss(r) * scale, c1 = rng_gauss(r), c2 = rng_gauss(r) * 1e-3;
        const double dt = 2.0 / (N > 1 ? N - 1 : 1), mean = rng_gauss(r), slope = rng_gauss(r);
        for (int variant = 1; variant <= 1; variant++) {
            memcpy(v1, v0, sizeof(double) * (size_t)N);
            double ref[BLOCK_MAX];
            memcpy(ref, v0, sizeof(double) * (size_t)N);
            (void)det_trend_out_variant(ref, w, N, dt, c0, c1, c2, 0);
            if (det_trend_out_variant(v1, w, N, dt, c0, c1, c2, variant) != 0)
                continue;
            CHECK(memcmp(v1, ref, sizeof(double) * (size_t)N) == 0,
                  "trend output variant %d, N %d: not bitwise the scalar loop", variant, N);
            (void)det_frame_out_variant(ref, fr, w, N, mean, slope, 0);
            (void)det_frame_out_variant(v1, fr, w, N, mean, slope, variant);
            CHECK(memcmp(v1, ref, sizeof(double) * (size_t)N) == 0,
                  "frame output variant %d, N %d: not bitwise the scalar loop", variant, N);
            ran = 1;
        }
    }
    return ran;
}

/* do_fft's median selection (det_select_k_variant) with the AVX2 partition against the scalar
 * one: random lengths and ranks, ties (values on a coarse grid), signed zeros, NaN; the same
 * bits. Returns 1 when the AVX2 variant ran. */
static int select_variants(rng *r)
{
    int ran = 0;
    for (int trial = 0; trial < 4000; trial++) {
        float a[NFFT_MAX / 2], b[NFFT_MAX / 2];
        const int n = 1 + (int)(rng_next(r) % (NFFT_MAX / 2)), k = (int)(rng_next(r) % (uint64_t)n);
        for (int i = 0; i < n; i++) {
            const double g = fabs(rng_gauss(r));
            a[i] = trial % 3 == 0 ? (float)floor(4.0 * g) : (float)g;
            if (trial % 5 == 0 && rng_next(r) % 9 == 0)
                a[i] = rng_next(r) % 2 ? -0.0f : NAN;
        }
        memcpy(b, a, sizeof(float) * (size_t)n);
        const float x = det_select_k_variant(a, n, k, 0), y = det_select_k_variant(b, n, k, 1);
        if (isnan(y) && !__builtin_cpu_supports("avx2"))
            continue;
        ran = 1;
        CHECK(memcmp(&x, &y, sizeof x) == 0, "median selection, n %d, k %d: %g against %g", n, k,
              (double)x, (double)y);
    }
    return ran;
}

int main(void)
{
    rng r = {7};
    double v[BLOCK_MAX], c[NB_PAD], s1[NB_PAD], s2[NB_PAD], r1[NB_PAD], r2[NB_PAD];
    int variants = 0;
    for (int variant = 0; variant < 2; variant++) {
        int ran = 0, same = 1;
        for (int trial = 0; trial < 400 && same; trial++) {
            int N = 4 * LAG + (int)(rng_next(&r) % (uint64_t)(BLOCK_MAX - 4 * LAG + 1));
            int nb = 1 + (int)(rng_next(&r) % NB_ALL);
            double scale = trial % 7 == 0 ? 1e25 : 10.0 * rng_unif(&r);
            for (int n = 0; n < N; n++)
                v[n] = scale * rng_gauss(&r);
            if (trial % 11 == 0)
                memset(v, 0, sizeof v); /* signed zeros stay as the reference has them */
            memset(c, 0, sizeof c);
            for (int b = 0; b < nb; b++)
                c[b] = 2.0 * cos(M_PI * rng_unif(&r));
            reference(v, N, c, nb, r1, r2);
            if (det_goertzel(v, N, c, nb, s1, s2, variant) != 0)
                break; /* not on this CPU */
            ran = 1;
            same = memcmp(s1, r1, sizeof(double) * (size_t)nb) == 0 &&
                   memcmp(s2, r2, sizeof(double) * (size_t)nb) == 0;
            CHECK(same, "Goertzel variant %d, N %d, %d bins: not bitwise the scalar recurrence",
                  variant, N, nb);
        }
        variants += ran;
    }
    CHECK(variants >= 1, "no Goertzel variant ran");
    int pv = probe_variants(&r);
    CHECK(pv >= 1, "no probe variant ran");
    int sv = spike_variants(&r);
    CHECK(sv >= 1, "no spike repair variant ran");
    int lt = lane_variants(&r);
    int sl = slide_variants(&r);
    int dv = decimate_variants(&r);
    const int ov = out_variants(&r);
    CHECK(select_variants(&r) == 1 || !__builtin_cpu_supports("avx2"),
          "the AVX2 median selection did not run");
    CHECK(ov == 1 || !__builtin_cpu_supports("avx"), "the AVX output loops did not run");
    CHECK(phasor_same(&r) > 0, "no phasor compared");
    printf(
        "Goertzel variants run: %d, probe variants: %d, spike repair variants: %d, exact fit "
        "sums taken in %d windows (-1: not on this CPU), slid fit sums in %d, decimator variants "
        "against the quads: %d\n",
        variants, pv, sv, lt, sl, dv);
    return check_report();
}
