/* Closed form: the drive chain without contact, started in its consistent state under a constant
 * torque, accelerates as one rigid inertia J = J_R + J_G + (J_HS + J_L + J_Rw) / i^2 (motor side):
 * omega_R(t) = omega_R(0) + M t / J, every other speed in proportion, every twist constant.
 * Tolerance: 1e-6 relative on the speeds (float channels), 0.5 N m on the axle torque. */
#include "check.h"
#include "sim_common.h"
#include "torsio/drive.h"

int main(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    torsio_scenario sc;
    const double M = 2000.0, T = 1.0; /* stays below the power limit P_max / omega */
    bare_scenario(&sc, M, T);
    torsio_sim_result *r = run_or_die(&d, &sc);
    double J =
        d.J_R + d.J_G + (d.J_HS + torsio_drive_J_left(&d) + torsio_drive_J_right(&d)) / (d.i * d.i);
    const float *wR = r->data[TORSIO_CH_OMEGA_R], *wl = r->data[TORSIO_CH_OMEGA_WL];
    const float *wr = r->data[TORSIO_CH_OMEGA_WR], *ms = r->data[TORSIO_CH_M_S];
    double w0 = wR[0];
    double worst = 0.0, worst_ms = 0.0;
    for (int64_t k = 0; k < r->frames; k += 50) {
        double t = (double)k / r->fs;
        double want = w0 + M * t / J;
        double e = fabs(wR[k] - want) / want;
        e = fmax(e, fabs(wl[k] * d.i - want) / want);
        e = fmax(e, fabs(wr[k] * d.i - want) / want);
        if (e > worst)
            worst = e;
        if (fabs(ms[k] - ms[0]) > worst_ms)
            worst_ms = fabs(ms[k] - ms[0]);
    }
    CHECK(worst < 1e-6, "rigid-body speed deviates by %.3g relative", worst);
    CHECK(worst_ms < 0.5, "axle torque moved by %.3g N m", worst_ms);
    double tEnd = (double)(r->frames - 1) / r->fs;
    CHECK_REL(wR[r->frames - 1], w0 + M * tEnd / J, 1e-6, "final rotor speed");
    /* The axle carries only the right wheel's inertial torque: J_Rw alpha_W. */
    double alpha_W = M / J / d.i;
    CHECK_REL(ms[0], torsio_drive_J_right(&d) * alpha_W, 1e-4, "axle torque J_Rw alpha");
    printf("rigid-body speed error %.3g (relative), axle torque drift %.3g N m\n", worst, worst_ms);
    torsio_sim_result_free(r);
    return check_report();
}
