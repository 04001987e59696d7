/* The latency limits against closed forms and against simulation: the CUSUM bound
 * (ln(T I) - 1)/I at hand-computed values, the time-varying form reducing to it for constant I,
 * a Monte Carlo CUSUM on a Gaussian mean shift calibrated to the same mean time between false
 * alarms (its delay must sit near the bound, Lorden 1971), and the Neyman-Pearson window, whose
 * P_D and P_FA are checked with erfc and with a simulated matched filter. */
#include "check.h"
#include "synth.h"
#include "torsio/bench.h"

static double Q(double x) { return 0.5 * erfc(x / M_SQRT2); }

/* mean run length of CUSUM S = max(0, S + mu x - mu^2/2) to h, x ~ N(shift, 1) */
static double cusum_arl(double mu, double shift, double h, int runs, rng *r, long cap)
{
    double tot = 0;
    for (int k = 0; k < runs; k++) {
        double S = 0;
        long t = 0;
        while (S < h && t < cap) {
            double x = shift + rng_gauss(r);
            S += mu * x - 0.5 * mu * mu;
            if (S < 0)
                S = 0;
            t++;
        }
        tot += (double)t;
    }
    return tot / runs;
}

int main(void)
{
    /* closed form values: I = 10/s, T = 10 h: (ln 360000 - 1)/10 */
    CHECK_REL(torsio_bench_cusum_delay(10.0, 36000.0), 1.17938593, 1e-8, "D(10/s, 10 h)");
    CHECK_REL(torsio_bench_cusum_delay(1.0, 3600.0), log(3600.0) - 1.0, 1e-12, "D(1/s, 1 h)");
    CHECK(isnan(torsio_bench_cusum_delay(1e-5, 3600.0)), "T I < e: no bound");
    CHECK(isnan(torsio_bench_cusum_delay(-1.0, 3600.0)), "negative I");
    CHECK_NEAR(torsio_bench_qinv(0.5), 0.0, 1e-12, "Q^-1(0.5)");
    CHECK_NEAR(torsio_bench_qinv(0.025), 1.959963985, 1e-8, "Q^-1(0.025)");
    CHECK_NEAR(torsio_bench_qinv(1e-9), 5.997807015, 1e-7, "Q^-1(1e-9)");

    /* time-varying with constant I equals the closed form, to a sample */
    double fs = 1000, I = 10.0;
    int64_t n = 5000;
    double *Iv = malloc(sizeof(double) * (size_t)n);
    for (int64_t k = 0; k < n; k++)
        Iv[k] = I;
    CHECK_NEAR(torsio_bench_cusum_delay_varying(Iv, n, fs, 36000.0),
               torsio_bench_cusum_delay(I, 36000.0), 1.0 / fs, "varying, constant I");
    /* a growing change reaches the bound sooner than its starting rate alone would */
    for (int64_t k = 0; k < n; k++)
        Iv[k] = I * exp(2.0 * (double)k / fs);
    double Dg = torsio_bench_cusum_delay_varying(Iv, n, fs, 36000.0);
    CHECK(Dg < torsio_bench_cusum_delay(I, 36000.0) &&
              Dg > torsio_bench_cusum_delay(I * 3, 36000.0) * 0.5,
          "growing: %.3f s", Dg);
    CHECK(isnan(torsio_bench_cusum_delay_varying(Iv, 10, fs, 36000.0)),
          "not reached in 10 samples");
    free(Iv);

    /* Monte Carlo CUSUM, Gaussian mean shift mu = 0.5 per sample (I = mu^2/2 per sample), its
     * threshold found for a mean time between false alarms of T = 5000 samples; the mean delay
     * from a change at the start must lie within 25 % of (ln(T I) - 1)/I (the bound is
     * asymptotic; Siegmund's corrections are of the order of a few samples here). */
    rng r = {7};
    double mu = 0.5, Ism = mu * mu / 2, T = 5000;
    double lo = 2, hi = 12;
    for (int it = 0; it < 14; it++) {
        double h = 0.5 * (lo + hi);
        if (cusum_arl(mu, 0.0, h, 200, &r, 200000) < T)
            lo = h;
        else
            hi = h;
    }
    double h = 0.5 * (lo + hi);
    double arl = cusum_arl(mu, 0.0, h, 400, &r, 200000);
    double delay = cusum_arl(mu, mu, h, 4000, &r, 200000);
    double bound = torsio_bench_cusum_delay(Ism, T);
    printf("CUSUM mu %.2f: h %.3f, ARL0 %.0f samples, delay %.1f samples, bound %.1f\n", mu, h, arl,
           delay, bound);
    CHECK(arl > 0.8 * T && arl < 1.25 * T, "calibrated ARL0 %.0f", arl);
    CHECK(delay > 0.75 * bound && delay < 1.25 * bound, "delay %.1f against bound %.1f", delay,
          bound);

    /* Neyman-Pearson window: P_FA = T/T_fa per window and P_D = pd at d = sqrt(2 I T) */
    double Inp = 20.0, Tfa = 36000.0, pd = 0.5;
    double Tw = torsio_bench_np_window(Inp, Tfa, pd);
    double pfa = Tw / Tfa, d = sqrt(2 * Inp * Tw);
    printf("NP window: I %.0f/s, T_fa %.0f s: %.4f s (P_FA %.3g)\n", Inp, Tfa, Tw, pfa);
    CHECK_NEAR(Q(torsio_bench_qinv(pfa) - d), pd, 1e-6, "P_D at the NP window");
    CHECK(Tw < torsio_bench_cusum_delay(Inp, Tfa) * 2 && Tw > 0, "NP window %.3f s", Tw);
    /* simulated: a known 50 Hz tone of amplitude a in white noise (sigma, fs), correlator over
     * Tw, threshold from P_FA: the detection rate must be pd within 3 sigma of 400 trials */
    {
        double fsn = 2000, sigma = 1.0, N0 = 2 * sigma * sigma / fsn, a = sqrt(2 * Inp * N0);
        int N = (int)lround(Tw * fsn), hits = 0, trials = 400;
        double E = 0;
        for (int i = 0; i < N; i++) {
            double s = a * cos(2 * M_PI * 50 * i / fsn);
            E += s * s;
        }
        double thr = torsio_bench_qinv(pfa) * sigma * sqrt(E);
        for (int k = 0; k < trials; k++) {
            double c = 0;
            for (int i = 0; i < N; i++) {
                double s = a * cos(2 * M_PI * 50 * i / fsn);
                c += s * (s + sigma * rng_gauss(&r));
            }
            hits += c > thr;
        }
        double p = (double)hits / trials, sd = sqrt(pd * (1 - pd) / trials);
        printf("  simulated matched filter: P_D %.3f over %d trials\n", p, trials);
        CHECK(fabs(p - pd) < 3 * sd + 0.02, "simulated P_D %.3f, want %.2f", p, pd);
    }
    CHECK(isnan(torsio_bench_np_window(0.0, Tfa, pd)), "I = 0: no window");
    return check_report();
}
