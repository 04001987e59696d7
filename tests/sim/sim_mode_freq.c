/* The free-oscillation frequency of the simulated axle torque equals the wheelset mode of the
 * linearised drive (torsio_modes_compute, free wheels, torque-source motor) within 1 %, for the
 * default and the worn drive. Released from an axle twist with no contact; spectrum by FFTW
 * (Hann window, zero padding, parabolic peak interpolation) between 30 and 100 Hz; and the decay
 * of the free oscillation gives the mode's damping ratio within 5 % (no numerical damping). */
#include "check.h"
#include "sim_common.h"
#include "torsio/drive.h"
#include "torsio/modes.h"

#include <fftw3.h>

static double peak_freq(const float *x, int64_t n, double fs)
{
    int N = 1 << 18;
    double *in = fftw_malloc(sizeof(double) * (size_t)N);
    fftw_complex *X = fftw_malloc(sizeof(fftw_complex) * (size_t)(N / 2 + 1));
    fftw_plan p = fftw_plan_dft_r2c_1d(N, in, X, FFTW_ESTIMATE);
    double mean = 0;
    for (int64_t k = 0; k < n; k++)
        mean += x[k];
    mean /= (double)n;
    for (int k = 0; k < N; k++)
        in[k] = 0.0;
    for (int64_t k = 0; k < n; k++)
        in[k] = (x[k] - mean) * (0.5 - 0.5 * cos(2 * M_PI * (double)k / (double)(n - 1)));
    fftw_execute(p);
    int lo = (int)(30.0 * N / fs), hi = (int)(100.0 * N / fs), best = lo;
    double bv = 0;
    for (int k = lo; k <= hi; k++) {
        double a = X[k][0] * X[k][0] + X[k][1] * X[k][1];
        if (a > bv) {
            bv = a;
            best = k;
        }
    }
    double a0 = sqrt(X[best - 1][0] * X[best - 1][0] + X[best - 1][1] * X[best - 1][1]);
    double a1 = sqrt(bv);
    double a2 = sqrt(X[best + 1][0] * X[best + 1][0] + X[best + 1][1] * X[best + 1][1]);
    double dk = 0.5 * (a0 - a2) / (a0 - 2 * a1 + a2);
    fftw_destroy_plan(p);
    fftw_free(in);
    fftw_free(X);
    return ((double)best + dk) * fs / N;
}

static void one(const char *name)
{
    torsio_drive d;
    torsio_drive_builtin(name, &d);
    torsio_modes md;
    char msg[200];
    CHECK(torsio_modes_compute(&d, NULL, &md, msg, sizeof msg) == 0, "modes: %s", msg);
    CHECK(md.wheelset >= 0, "no wheelset mode");
    if (md.wheelset < 0)
        return;
    torsio_scenario sc;
    bare_scenario(&sc, 0.0, 2.0);
    sc.axle_twist0 = 1e-3;
    torsio_sim_result *r = run_or_die(&d, &sc);
    double f = peak_freq(r->data[TORSIO_CH_M_S], r->frames, r->fs);
    char what[64];
    snprintf(what, sizeof what, "%s drive: axle-torque peak [Hz]", name);
    CHECK_REL(f, md.mode[md.wheelset].freq, 0.01, what);
    printf("%s drive: simulated %.3f Hz, torsio modes %.3f Hz (%.3f %%)\n", name, f,
           md.mode[md.wheelset].freq, 100 * (f / md.mode[md.wheelset].freq - 1));
    /* The solver adds no damping of its own: the decay of the band-passed envelope gives the
     * mode's damping ratio within 5 %. */
    const float *env = r->data[TORSIO_CH_TORSION_ENV];
    double e1 = env[(int64_t)(0.5 * r->fs)], e2 = env[(int64_t)(1.5 * r->fs)];
    double zeta = log(e1 / e2) / (2 * M_PI * md.mode[md.wheelset].freq * 1.0);
    snprintf(what, sizeof what, "%s drive: damping ratio", name);
    CHECK_REL(zeta, md.mode[md.wheelset].zeta, 0.05, what);
    printf("%s drive: damping ratio %.5f simulated, %.5f torsio modes\n", name, zeta,
           md.mode[md.wheelset].zeta);
    torsio_sim_result_free(r);
}

int main(void)
{
    one("default");
    one("worn");
    return check_report();
}
