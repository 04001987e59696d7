/* The transient cleaning's pre-test (detect/det_front.c hinges_hopeless, round 15). A block whose
 * guards are hot is fitted by up to two hinges (round 14); r hinges, each the projection of what
 * the ones before left, move a guard's amplitude by at most tr_kap sqrt(r E), E the block's sum of
 * squares, so a guard that stands over the white limit by more than that cannot pass the
 * cleaned block's test, and no hinge is fitted. The cleaning is the same with and without it:
 *  - 8000 synthetic blocks after 1 s of white noise (0.5 A at 5 kHz): a line at either guard
 *    (0.02-1 A), one or two corners of random slope, a tone in the band, white noise of
 *    0.02-0.3 A, each present or not: the block's bins, noise and windowed samples bit for bit
 *    those of round 14's cleaning, which fits every hinge; blocks cleaned, fitted in vain and
 *    not fitted at all among them, and fewer hinges fitted.
 *  - A 0.5 A line at the lower guard (bench/detect_speed's sweep crossing it): no hinge fitted,
 *    where round 14 fitted two in vain.
 *  - One ramp corner: fitted and cleaned as before.
 * On main dd5c7d4 every hot block fits the two hinges (det_clean_block does not exist there). */
#include <string.h>

#include "check.h"
#include "det_internal.h"
#include "synth.h"

#define FS 5000.0

/* the block's quadratic trend removed by least squares, as detrend_cancel does */
static void detrend(const torsio_detector *det, double *u)
{
    const int N = det->N;
    const double dt = 2.0 / (N - 1);
    double m[3] = {0, 0, 0};
    for (int n = 0; n < N; n++) {
        double t = n * dt - 1.0;
        m[0] += u[n], m[1] += u[n] * t, m[2] += u[n] * t * t;
    }
    double c[3];
    for (int p = 0; p < 3; p++)
        c[p] = det->ginv[p][0] * m[0] + det->ginv[p][1] * m[1] + det->ginv[p][2] * m[2];
    for (int n = 0; n < N; n++) {
        double t = n * dt - 1.0;
        u[n] -= c[0] + c[1] * t + c[2] * t * t;
    }
}

static void add_tone(const torsio_detector *det, double *u, double f, double a, double ph)
{
    for (int n = 0; n < det->N; n++)
        u[n] += a * cos(2.0 * M_PI * f * n / det->fd + ph);
}

static void add_corner(const torsio_detector *det, double *u, int j, double slope)
{
    for (int n = j + 1; n < det->N; n++)
        u[n] += slope * (n - j);
}

static int same_block(const torsio_detector *det, const det_block *a, const det_block *b,
                      const double *wa, const double *wb)
{
    const int nb = det->M + N_GUARD + N_PROBE;
    return memcmp(a->x2, b->x2, sizeof(double) * (size_t)nb) == 0 &&
           memcmp(a->z, b->z, sizeof(double complex) * (size_t)nb) == 0 && a->pn == b->pn &&
           a->pn_dof == b->pn_dof && memcmp(wa, wb, sizeof(double) * (size_t)det->N) == 0;
}

/* both cleanings of u: 1 when they agree; the hinges each fitted, whether the block changed */
static int both(torsio_detector *det, const double *u, int *fit0, int *fit1, int *cleaned)
{
    det_block b0, b1, raw;
    double w0[BLOCK_MAX], w1[BLOCK_MAX];
    double wr[BLOCK_MAX];
    *fit0 = det_clean_block(det, u, &b0, 0, w0);
    *fit1 = det_clean_block(det, u, &b1, 1, w1);
    det_clean_block(det, u, &raw, -1, wr); /* the block as it was */
    *cleaned = memcmp(raw.x2, b0.x2, sizeof raw.x2) != 0;
    return same_block(det, &b0, &b1, w0, w1);
}

int main(void)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.sample_rate = FS;
    int err = 0;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d) {
        fprintf(stderr, "create: %s\n", torsio_detect_strerror(err));
        return 1;
    }
    const size_t n = (size_t)FS;
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n);
    static torsio_event ev[64];
    rng r = {15500u};
    synth_base(x, n, 860, 0.5, &r);
    synth_quantise(x, q, n);
    run_det(d, q, n, 1, 0, 0, ev, 64);
    CHECK(d->S_in > 0.0, "a white floor after 1 s");
    CHECK(d->tr_kap[0] > 0.0 && d->tr_kap[1] > 0.0, "guard gains %g %g", d->tr_kap[0],
          d->tr_kap[1]);
    /* a unit-norm tone at a guard moves it by sqrt(2 / N) A: a hinge's 1/f^2 spectrum far less */
    const double kt = sqrt(2.0 / d->N);
    CHECK(d->tr_kap[0] < 0.5 * kt && d->tr_kap[1] < 0.5 * kt, "guard gains %g %g under %g",
          d->tr_kap[0], d->tr_kap[1], 0.5 * kt);

    const int M = d->M, N = d->N;
    const double fg[2] = {d->bin_f[M], d->bin_f[M + 1]};
    double u[BLOCK_MAX];
    int agree = 1, n_clean = 0, n_vain = 0, n_none = 0, n_hot = 0, sum0 = 0, sum1 = 0;
    for (int k = 0; k < 8000; k++) {
        double sig = 0.02 + 0.28 * rng_unif(&r);
        for (int i = 0; i < N; i++)
            u[i] = sig * rng_gauss(&r);
        unsigned what = (unsigned)(rng_next(&r) >> 59); /* 5 bits: which parts */
        for (int g = 0; g < 2; g++)
            if (what & (1u << g))
                add_tone(d, u, fg[g] + (rng_unif(&r) - 0.5) * d->res,
                         0.02 * pow(50.0, rng_unif(&r)), 2.0 * M_PI * rng_unif(&r));
        for (int h = 0; h < 2; h++)
            if (what & (4u << h))
                add_corner(d, u, 1 + (int)(rng_unif(&r) * (N - 3)),
                           (rng_unif(&r) < 0.5 ? -1 : 1) * 0.01 * pow(100.0, rng_unif(&r)));
        if (what & 16u)
            add_tone(d, u, d->f_mode, 0.5 * rng_unif(&r), 2.0 * M_PI * rng_unif(&r));
        detrend(d, u);
        int f0, f1, cl;
        if (!both(d, u, &f0, &f1, &cl)) {
            agree = 0;
            fprintf(stderr, "block %d (parts %u, noise %.3f A): cleanings differ\n", k, what, sig);
        }
        if (f0 < 0) /* not hot: no cleaning tried */
            continue;
        n_hot++;
        sum0 += f0, sum1 += f1;
        if (f0 > 0 && cl)
            n_clean++;
        else if (f0 > 0 && f1 > 0)
            n_vain++;
        else if (f0 > 0)
            n_none++;
    }
    CHECK(agree, "the pre-test changes no block");
    CHECK(n_clean > 100 && n_vain > 100 && n_none > 100,
          "blocks cleaned %d, fitted in vain %d, not fitted %d", n_clean, n_vain, n_none);
    CHECK(sum1 < sum0, "hinges fitted %d with the pre-test, %d without", sum1, sum0);
    printf("%d hot blocks: cleaned %d, fitted in vain %d, not fitted %d; hinges %d of %d\n", n_hot,
           n_clean, n_vain, n_none, sum1, sum0);

    /* the sweep's line at the lower guard */
    for (int i = 0; i < N; i++)
        u[i] = 0.02 * rng_gauss(&r);
    add_tone(d, u, fg[0], 0.5, 0.3);
    detrend(d, u);
    int f0, f1, cl;
    CHECK(both(d, u, &f0, &f1, &cl), "line at the guard: the same block");
    CHECK(f0 == 2 && f1 == 0, "line at the guard: hinges %d (round 14: %d)", f1, f0);
    /* a ramp's corner */
    for (int i = 0; i < N; i++)
        u[i] = 0.02 * rng_gauss(&r);
    add_corner(d, u, N / 3, 0.5);
    detrend(d, u);
    CHECK(both(d, u, &f0, &f1, &cl), "corner: the same block");
    CHECK(f0 == 1 && f1 == 1 && cl, "corner: hinges %d (round 14: %d), cleaned %d", f1, f0, cl);

    torsio_detect_destroy(d);
    free(x);
    free(q);
    return check_report();
}
