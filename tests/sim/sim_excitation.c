/* Excitation and sensors (docs/model.md §2, §5). Wheel-load variation: rms 5 % on each wheel, the two
 * wheels uncorrelated (|rho| < 0.1), band-limited to 80 Hz (< 1 % of the power above 90 Hz).
 * Currents: with ideal orientation (controller frame = true flux frame) the recorded i1q differs
 * from the true one by the noise and the ADC only: rms sqrt(0.5^2 + 1/12) A within 5 %, and every
 * sample on the 1 A grid of 12 bits over +-2048 A; with the noise and ADC off, by the 6 f1 line
 * alone: rms A / sqrt(2) within 2 %, and demodulated at 6 f1 amplitude A within 2 %. Encoder: within 0.5 rad/s rms
 * of the true rotor speed. */
#include "check.h"
#include "sim_common.h"

#include <fftw3.h>
#include <string.h>

static double rms(const float *x, int64_t n)
{
    double s = 0;
    for (int64_t k = 0; k < n; k++)
        s += (double)x[k] * x[k];
    return sqrt(s / (double)n);
}

int main(void)
{
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = 4.0;
    sc.ideal_orient = 1;
    torsio_sim_result *r = run_or_die(NULL, &sc);
    int64_t n = r->frames;
    const float *ql = r->data[TORSIO_CH_Q_L], *qr = r->data[TORSIO_CH_Q_R];
    CHECK_REL(rms(ql, n), 0.05, 0.1, "q_l rms");
    CHECK_REL(rms(qr, n), 0.05, 0.1, "q_r rms");
    double c = 0;
    for (int64_t k = 0; k < n; k++)
        c += (double)ql[k] * qr[k];
    double rho = c / ((double)n * rms(ql, n) * rms(qr, n));
    CHECK(fabs(rho) < 0.1, "wheel loads correlated: rho %.3f", rho);
    /* band limit */
    double *in = fftw_malloc(sizeof(double) * (size_t)n);
    fftw_complex *X = fftw_malloc(sizeof(fftw_complex) * (size_t)(n / 2 + 1));
    fftw_plan p = fftw_plan_dft_r2c_1d((int)n, in, X, FFTW_ESTIMATE);
    for (int64_t k = 0; k < n; k++)
        in[k] = ql[k];
    fftw_execute(p);
    double lo = 0, hi = 0;
    for (int64_t k = 1; k <= n / 2; k++) {
        double f = (double)k * r->fs / (double)n, a = X[k][0] * X[k][0] + X[k][1] * X[k][1];
        if (f > 90.0)
            hi += a;
        else
            lo += a;
    }
    CHECK(hi < 0.01 * lo, "q power above 90 Hz: %.3g of %.3g", hi, lo);
    printf("wheel load: rms %.4f / %.4f, rho %.3f, power above 90 Hz %.2g %%\n", rms(ql, n),
           rms(qr, n), rho, 100 * hi / lo);

    /* noise + ADC, no lines */
    const float *iq = r->data[TORSIO_CH_I1Q], *it = r->data[TORSIO_CH_I1Q_TRUE];
    (void)iq;
    torsio_sim_result_free(r);
    sc.n_lines = 0;
    for (int k = 0; k < 3; k++) /* the phase sensor errors have their own test */
        sc.offset_A[k] = sc.gain_err[k] = 0.0;
    r = run_or_die(NULL, &sc);
    iq = r->data[TORSIO_CH_I1Q];
    it = r->data[TORSIO_CH_I1Q_TRUE];
    double s = 0;
    int off_grid = 0;
    for (int64_t k = 0; k < n; k++) {
        s += ((double)iq[k] - it[k]) * ((double)iq[k] - it[k]);
        off_grid += iq[k] != floorf(iq[k]);
    }
    double e = sqrt(s / (double)n);
    CHECK_REL(e, sqrt(0.25 + 1.0 / 12.0), 0.05, "noise + ADC rms [A]");
    CHECK(off_grid == 0, "%d samples off the 1 A ADC grid", off_grid);
    printf("i1q - true: %.4f A rms (noise 0.5 A + 1 A LSB: %.4f)\n", e, sqrt(0.25 + 1.0 / 12));
    double enc = 0;
    const float *wm = r->data[TORSIO_CH_OMEGA_R_MEAS], *wR = r->data[TORSIO_CH_OMEGA_R];
    for (int64_t k = n / 10; k < n; k++)
        enc += ((double)wm[k] - wR[k]) * ((double)wm[k] - wR[k]);
    enc = sqrt(enc / (double)(n - n / 10));
    CHECK(enc < 0.5, "encoder speed error %.3f rad/s rms", enc);
    printf("encoder: %.3f rad/s rms from the true rotor speed\n", enc);
    torsio_sim_result_free(r);

    /* line alone */
    sc.n_lines = 1;
    sc.line_A[0] = 3.0;
    sc.noise_A = 0.0;
    sc.adc_bits = 0;
    r = run_or_die(NULL, &sc);
    iq = r->data[TORSIO_CH_I1Q];
    it = r->data[TORSIO_CH_I1Q_TRUE];
    for (int64_t k = 0; k < n; k++)
        in[k] = (double)iq[k] - it[k];
    s = 0;
    for (int64_t k = 0; k < n; k++)
        s += in[k] * in[k];
    CHECK_REL(sqrt(s / (double)n), 3.0 / sqrt(2.0), 0.02, "line rms [A]");
    /* Demodulate at 6 gamma (gamma the integral of 2 pi f1): a line that tracks 6 f1 as the
     * speed sweeps it from 100 to 140 Hz leaves a constant phasor of magnitude A / 2. */
    const float *f1 = r->data[TORSIO_CH_F1];
    double g = 0, re = 0, im = 0;
    for (int64_t k = 0; k < n; k++) {
        if (k > 0)
            g += M_PI * ((double)f1[k] + f1[k - 1]) / r->fs;
        re += in[k] * cos(6 * g);
        im -= in[k] * sin(6 * g);
    }
    double amp = 2.0 * sqrt(re * re + im * im) / (double)n;
    CHECK_REL(amp, 3.0, 0.02, "line amplitude demodulated at 6 f1 [A]");
    printf("interference line: %.3f A rms; demodulated at 6 f1 (%.1f .. %.1f Hz): %.3f A\n",
           sqrt(s / (double)n), 6 * f1[0], 6 * f1[n - 1], amp);
    torsio_sim_result_free(r);
    fftw_destroy_plan(p);
    fftw_free(in);
    fftw_free(X);
    return check_report();
}
