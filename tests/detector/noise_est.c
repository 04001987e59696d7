/* The block noise estimate's statistics (detect/det_front.c det_probe_noise): over the powers of
 * N_PROBE probe bins of white noise (exponential, unit mean) the probes' median must be an
 * unbiased estimate of the noise power per bin (divided by the population median ln 2 it read
 * 9.6 % high: the mean of the 4th and 5th of 8 order statistics is 0.7595, not 0.693), and its
 * relative variance must be 1 / K_PROBE, the degrees of freedom the early raise's test
 * (det_decide.c) gives it. Monte Carlo over TRIALS blocks with a fixed seed. */
#include <math.h>
#include <stdint.h>

#include "check.h"
#include "det_internal.h"

#define TRIALS 400000

static uint64_t rng = 0x9e3779b97f4a7c15ull;

/* uniform on (0, 1): splitmix64 */
static double unif(void)
{
    uint64_t z = (rng += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return ((double)(z >> 11) + 0.5) / 9007199254740992.0;
}

int main(void)
{
    double s = 0.0, s2 = 0.0;
    for (int t = 0; t < TRIALS; t++) {
        double pr[N_PROBE];
        for (int k = 0; k < N_PROBE; k++)
            pr[k] = -log(unif()); /* exponential power of unit mean */
        double e = det_probe_noise(pr);
        s += e;
        s2 += e * e;
        if (t == 0)
            for (int k = 1; k < N_PROBE; k++)
                CHECK(pr[k - 1] <= pr[k], "probes not sorted at %d", k);
    }
    double mean = s / TRIALS, var = s2 / TRIALS - mean * mean;
    /* standard error of the mean sqrt(0.207 / TRIALS) = 0.07 %; of the variance ~0.4 % */
    CHECK_REL(mean, 1.0, 0.005, "probe median's mean over the noise power");
    CHECK_REL(var / (mean * mean), 1.0 / K_PROBE, 0.03, "probe median's relative variance");
    printf("probe median: mean %.4f (want 1), relative variance %.4f (1 / K_PROBE %.4f)\n", mean,
           var / (mean * mean), 1.0 / K_PROBE);
    printf("%d passed, %d failed\n", check_passed, check_failed);
    return check_failed != 0;
}
