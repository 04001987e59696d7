/* The detector's vector kernels against plain scalar references, bit for bit: every variant of
 * the Goertzel bank (SSE2 lanes, AVX lanes where the CPU has them) must give exactly the values
 * of the scalar recurrence s[n] = (x[n] - s[n-2]) + c s[n-1], in double, each product and sum
 * rounded on its own (an FMA or a reordering in one variant would change the detector's results
 * with the machine it runs on). */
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
    printf("Goertzel variants run: %d\n", variants);
    return check_report();
}
