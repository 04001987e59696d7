/* Steady traction: after a demand step the creep settles where mu(s, L) Q0 r_w balances the
 * wheel torque of steady acceleration, T r_w with T = (i M + J_w F / (m r)) / (2 r + 2 n J_w /
 * (m r)), J_w = i^2 (J_R + J_G) + J_HS + J_L + J_Rw, F the running resistance at the current
 * speed (docs/model.md §1-§3). Ideal torque source, no load variation, Level 1 and Level 0.6.
 * Tolerances: 0.3 % on the tangential force, 1 % on the creep. */
#include "check.h"
#include "sim_common.h"
#include "torsio/drive.h"

static void one(double level)
{
    torsio_drive d;
    torsio_drive_default(&d);
    torsio_scenario sc;
    bare_scenario(&sc, 8000.0, 3.0);
    sc.M_start = 4000.0;
    sc.adhesion = TORSIO_SIM_ADH_DEXP;
    sc.points[0][0].level = sc.points[1][0].level = level;
    torsio_sim_result *r = run_or_die(&d, &sc);
    int64_t k = r->frames - 1;
    double v = r->data[TORSIO_CH_V][k];
    double m = d.m_loco + d.coach_mass_factor * d.m_coaches, g = 9.80665, rw = d.r_w;
    double F = m * g * (d.res_a + d.res_b * v + d.res_c * v * v);
    double Jw =
        d.i * d.i * (d.J_R + d.J_G) + d.J_HS + torsio_drive_J_left(&d) + torsio_drive_J_right(&d);
    double T = (d.i * 8000.0 + Jw * F / (m * rw)) / (2 * rw + 2 * d.n_ws * Jw / (m * rw));
    for (int w = 0; w < 2; w++) {
        double mu = r->data[TORSIO_CH_MU_L + w][k];
        double s = r->data[TORSIO_CH_S_L + w][k];
        char what[64];
        snprintf(what, sizeof what, "L %.1f wheel %d: mu Q0 r_w [N m]", level, w);
        CHECK_REL(mu * d.Q0 * rw, T * rw, 3e-3, what);
        /* creep where mu(s) = T / Q0, by bisection on the rising branch */
        double sp, lo = 0, hi;
        torsio_adhesion_peak(&d, level, v, &sp, NULL);
        hi = sp;
        for (int it = 0; it < 100; it++) {
            double mid = 0.5 * (lo + hi);
            if (torsio_adhesion_mu(&d, level, mid, v, NULL) < T / d.Q0)
                lo = mid;
            else
                hi = mid;
        }
        snprintf(what, sizeof what, "L %.1f wheel %d: creep", level, w);
        CHECK_REL(s, 0.5 * (lo + hi), 1e-2, what);
        printf("Level %.1f wheel %d: mu Q r = %.1f N m, balance %.1f N m; creep %.5f, mu^-1 "
               "%.5f\n",
               level, w, mu * d.Q0 * rw, T * rw, s, 0.5 * (lo + hi));
    }
    torsio_sim_result_free(r);
}

int main(void)
{
    one(1.0);
    one(0.6);
    return check_report();
}
