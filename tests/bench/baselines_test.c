/* The baselines on a synthetic tone (tests/detector/synth.h): the band-pass + RMS envelope and
 * the STFT peak read a 55 Hz, 0.5 A tone's amplitude (and frequency) within stated tolerances and
 * raise one flag at its onset after the hold time; the running minimum equals brute force; the
 * up-crossing counts and the false-alarm threshold behave on known tails. */
#include "check.h"
#include "synth.h"
#include "torsio/bench.h"

#define FS 5000.0

static double mean_over(const float *x, double t0, double t1)
{
    double s = 0;
    int64_t a = (int64_t)(t0 * FS), b = (int64_t)(t1 * FS);
    for (int64_t i = a; i < b; i++)
        s += x[i];
    return s / (double)(b - a);
}

int main(void)
{
    int64_t n = (int64_t)(10 * FS);
    double *x = malloc(sizeof(double) * (size_t)n);
    float *q = malloc(sizeof(float) * (size_t)n), *env = malloc(sizeof(float) * (size_t)n),
          *held = malloc(sizeof(float) * (size_t)n), *amp = malloc(sizeof(float) * (size_t)n),
          *fr = malloc(sizeof(float) * (size_t)n);
    rng r = {11};
    synth_base(x, (size_t)n, 860, 0.5, &r);
    synth_osc(x, (size_t)n, FS, 55.0, 0.5, 0.0, 5.0, 2.0, 0.0, 0.3);
    synth_quantise(x, q, (size_t)n);

    CHECK(torsio_bench_bandpass_env(q, n, FS, 45.0, 72.0, 0.05, env) == 0, "band-pass runs");
    double on = mean_over(env, 5.3, 6.9), off = mean_over(env, 1.0, 4.9);
    printf("band-pass RMS envelope: tone %.3f A, noise %.3f A\n", on, off);
    CHECK(fabs(on - 0.5) < 0.1, "envelope reads the 0.5 A tone: %.3f", on);
    CHECK(off < 0.2, "noise-only envelope %.3f", off);
    int64_t hold = (int64_t)(0.1 * FS);
    torsio_bench_hold_min(env, n, hold, held);
    torsio_bench_flag f[8];
    int nf =
        torsio_bench_flags_from(held, env, NULL, n, hold, 0.3, TORSIO_BENCH_TORSION, f, 8, NULL);
    CHECK(nf == 1, "one band-pass flag: %d", nf);
    if (nf >= 1) {
        double t = (double)f[0].start / FS, te = (double)f[0].end / FS;
        printf("  flag %.3f .. %.3f s, peak %.3f A\n", t, te, f[0].amp_A);
        CHECK(t > 5.1 && t < 5.3, "raised 0.1-0.3 s after the onset: %.3f", t);
        CHECK(te > 7.0 && te < 7.3, "cleared after the tone ends: %.3f", te);
    }

    CHECK(torsio_bench_stft_peak(q, n, FS, 40.0, 80.0, 0.4, 0.05, amp, fr) == 0, "STFT runs");
    double a_on = mean_over(amp, 5.5, 6.9), f_on = mean_over(fr, 5.5, 6.9),
           a_off = mean_over(amp, 1.0, 4.5);
    printf("STFT peak: tone %.3f A at %.2f Hz, noise %.3f A\n", a_on, f_on, a_off);
    CHECK(fabs(a_on - 0.5) < 0.08, "STFT amplitude %.3f", a_on);
    CHECK(fabs(f_on - 55.0) < 0.5, "STFT frequency %.2f", f_on);
    CHECK(a_off < 0.2, "STFT noise peak %.3f", a_off);
    torsio_bench_hold_min(amp, n, hold, held);
    nf = torsio_bench_flags_from(held, amp, fr, n, hold, 0.3, TORSIO_BENCH_TORSION, f, 8, NULL);
    CHECK(nf == 1, "one STFT flag: %d", nf);
    if (nf >= 1) {
        double t = (double)f[0].start / FS;
        CHECK(t > 5.1 && t < 5.6, "STFT raised %.3f s", t);
        CHECK(fabs(f[0].freq_hz - 55.0) < 0.5, "STFT flag frequency %.2f", f[0].freq_hz);
    }

    /* running minimum = brute force, in place too */
    for (int64_t i = 0; i < 2000; i++)
        env[i] = (float)rng_unif(&r);
    torsio_bench_hold_min(env, 2000, 37, held);
    int bad = 0;
    for (int64_t i = 0; i < 2000; i++) {
        float m = env[i];
        for (int64_t k = i - 36 < 0 ? 0 : i - 36; k <= i; k++)
            m = env[k] < m ? env[k] : m;
        bad += held[i] != m;
    }
    CHECK(bad == 0, "running minimum: %d mismatches", bad);
    torsio_bench_hold_min(env, 2000, 37, env);
    bad = 0;
    for (int64_t i = 0; i < 2000; i++)
        bad += held[i] != env[i];
    CHECK(bad == 0, "in place: %d mismatches", bad);

    /* up-crossings: 0 1 3 1 0 2 2 0 at levels 0.5 1.5 2.5 */
    float h8[] = {0, 1, 3, 1, 0, 2, 2, 0};
    double lv[] = {0.5, 1.5, 2.5}, cnt[3] = {0, 0, 0};
    torsio_bench_upcross(h8, 8, lv, 3, cnt);
    CHECK(cnt[0] == 2 && cnt[1] == 2 && cnt[2] == 1, "up-crossings %g %g %g", cnt[0], cnt[1],
          cnt[2]);

    /* threshold on a Rayleigh tail: count(u) = 1e5 exp(-u^2 / (2 s^2)) over 1 h, budget 0.1/h:
     * u = s sqrt(2 ln(1e6)) */
    double s = 0.2, lvl[200], c2[200];
    for (int j = 0; j < 200; j++) {
        lvl[j] = 0.01 * (j + 1);
        c2[j] = floor(1e5 * exp(-lvl[j] * lvl[j] / (2 * s * s)));
    }
    double th = torsio_bench_threshold(lvl, c2, 200, 1.0, 0.1);
    double want = s * sqrt(2 * log(1e6));
    printf("threshold on a Rayleigh tail: %.4f, closed form %.4f\n", th, want);
    CHECK(fabs(th - want) < 0.03 * want, "extrapolated threshold %.4f, want %.4f", th, want);
    /* a budget the data resolve: interpolated, 1000 crossings/h */
    double th2 = torsio_bench_threshold(lvl, c2, 200, 1.0, 1000.0);
    double want2 = s * sqrt(2 * log(100.0));
    CHECK(fabs(th2 - want2) < 0.02, "interpolated threshold %.4f, want %.4f", th2, want2);
    CHECK(isnan(torsio_bench_threshold(lvl, c2, 200, 0.0, 0.1)), "no hours: NaN");

    free(x);
    free(q);
    free(env);
    free(held);
    free(amp);
    free(fr);
    return check_report();
}
