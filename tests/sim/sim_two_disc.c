/* Closed form: a free two-disc torsional oscillation. With the left clutch made very soft
 * (c_Cl = 100 N m/rad, 1e-5 of the axle, and undamped), the wheelset is two discs J_L, J_R on the axle c_S, b_S;
 * released from an axle twist it oscillates at f = sqrt(c_S (J_L + J_R) / (J_L J_R)) / 2 pi
 * (damped: times sqrt(1 - zeta^2)), zeta = b_S / (2 sqrt(c_S J_red)). Tolerances: frequency
 * 0.1 %, damping ratio 5 %, waveform 1 % of the initial amplitude. */
#include "check.h"
#include "sim_common.h"
#include "torsio/drive.h"

int main(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    d.c_Cl = 100.0;
    d.b_Cl = 0.0; /* the clutch damper would couple the left wheel to the hollow shaft */
    torsio_scenario sc;
    bare_scenario(&sc, 0.0, 1.0);
    const double th0 = 1e-3;
    sc.axle_twist0 = th0;
    torsio_sim_result *r = run_or_die(&d, &sc);
    double J1 = torsio_drive_J_left(&d), J2 = torsio_drive_J_right(&d);
    double Jr = J1 * J2 / (J1 + J2);
    double wn = sqrt(d.c_S / Jr), zeta = d.b_S / (2.0 * sqrt(d.c_S * Jr));
    double wd = wn * sqrt(1.0 - zeta * zeta);
    const float *ms = r->data[TORSIO_CH_M_S];
    /* Zero crossings (linear interpolation) */
    double first = -1, last = -1;
    int nz = 0;
    for (int64_t k = 1; k < r->frames; k++) {
        if ((ms[k - 1] < 0) != (ms[k] < 0)) {
            double t = ((double)k - 1 + ms[k - 1] / (ms[k - 1] - ms[k])) / r->fs;
            if (first < 0)
                first = t;
            last = t;
            nz++;
        }
    }
    double f = (nz - 1) / (2.0 * (last - first));
    CHECK_REL(f, wd / (2 * M_PI), 1e-3, "two-disc frequency [Hz]");
    /* Waveform: theta(t) = th0 e^{-zeta wn t} (cos wd t + zeta wn / wd sin wd t),
     * M_S = c_S theta + b_S theta'. */
    double worst = 0.0, amp = d.c_S * th0;
    for (int64_t k = 0; k < r->frames; k++) {
        double t = (double)k / r->fs, s = zeta * wn;
        double e = exp(-s * t);
        double th = th0 * e * (cos(wd * t) + s / wd * sin(wd * t));
        double thd = -th0 * e * (wn * wn / wd) * sin(wd * t);
        double want = d.c_S * th + d.b_S * thd;
        if (fabs(ms[k] - want) > worst)
            worst = fabs(ms[k] - want);
    }
    CHECK(worst < 0.01 * amp, "waveform error %.3g N m of %.3g", worst, amp);
    /* Damping from the decay of the envelope over the run */
    double p0 = 0, p1 = 0;
    int64_t n = r->frames, q = (int64_t)(0.1 * r->fs);
    for (int64_t k = 0; k < q; k++)
        p0 = fmax(p0, fabs(ms[k]));
    for (int64_t k = n - q; k < n; k++)
        p1 = fmax(p1, fabs(ms[k]));
    double tspan = (double)(n - q) / r->fs; /* peaks ~ at window starts */
    double zeta_m = log(p0 / p1) / (wn * tspan);
    CHECK_REL(zeta_m, zeta, 0.05, "damping ratio");
    printf("f %.4f Hz (closed form %.4f), zeta %.5f (%.5f), waveform error %.3g N m\n", f,
           wd / (2 * M_PI), zeta_m, zeta, worst);
    torsio_sim_result_free(r);
    return check_report();
}
