/* The free-oscillation frequency of the simulated axle torque equals the wheelset mode of the
 * linearised drive (torsio_modes_compute, free wheels, torque-source motor) within 1 %, for the
 * default and the worn drive. Released from an axle twist with no contact; spectrum by FFTW
 * (Hann window, zero padding, parabolic peak interpolation) between 30 and 100 Hz; and the decay
 * of the free oscillation gives the mode's damping ratio within 5 % (no numerical damping). */
#include "check.h"
#include "drive_veer.h"
#include "sim_common.h"
#include "torsio/drive.h"
#include "torsio/modes.h"

#include <fftw3.h>

static double peak_in(const float *x, int64_t n, double fs, double flo, double fhi)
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
    int lo = (int)(flo * N / fs), hi = (int)(fhi * N / fs), best = lo;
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

static double peak_freq(const float *x, int64_t n, double fs)
{
    return peak_in(x, n, fs, 30.0, 100.0);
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

/* At an avoided crossing (docs/model.md §6.1; the drive of test_modes' test_veering at wear 0.19:
 * a heavy hollow shaft close above the wheelset mode) the axle's strain energy is split between two
 * branches, neither holding over 1/2: the run no longer fails ("no wheelset mode"), the sidecar's
 * truth names the other branch, and the released axle twist rings at both branches' model
 * frequencies within 1 %. */
static void veering(void)
{
    torsio_drive d;
    drive_veer(0.19, &d);
    torsio_modes md;
    CHECK(torsio_modes_compute(&d, NULL, &md, NULL, 0) == 0 && md.wheelset >= 0 &&
              torsio_modes_mixed(&md) && torsio_modes_partner(&md) >= 0,
          "veering drive: a mixed wheelset mode with a partner");
    const int pt = torsio_modes_partner(&md);
    if (md.wheelset < 0 || pt < 0)
        return;
    torsio_scenario sc;
    bare_scenario(&sc, 0.0, 2.0);
    sc.axle_twist0 = 1e-3;
    torsio_sim_result *r = run_or_die(&d, &sc);
    const double fw = md.mode[md.wheelset].freq, fp = md.mode[pt].freq;
    CHECK_REL(r->truth.mode_freq_pred, fw, 1e-9, "truth: the wheelset branch");
    CHECK_REL(r->truth.mode_partner_pred, fp, 1e-9, "truth: the other branch");
    double sw = peak_in(r->data[TORSIO_CH_M_S], r->frames, r->fs, fw - 4.0, fw + 4.0);
    double sp = peak_in(r->data[TORSIO_CH_M_S], r->frames, r->fs, fp - 4.0, fp + 4.0);
    CHECK_REL(sw, fw, 0.01, "veering drive: the wheelset branch's axle-torque peak [Hz]");
    CHECK_REL(sp, fp, 0.01, "veering drive: the other branch's axle-torque peak [Hz]");
    printf("veering drive: branches simulated %.3f / %.3f Hz, torsio modes %.3f / %.3f Hz "
           "(axle shares %.3f / %.3f)\n",
           sw, sp, fw, fp, md.mode[md.wheelset].energy[TORSIO_EL_AXLE],
           md.mode[pt].energy[TORSIO_EL_AXLE]);
    torsio_sim_result_free(r);
}

int main(void)
{
    veering();
    one("default");
    one("worn");
    return check_report();
}
