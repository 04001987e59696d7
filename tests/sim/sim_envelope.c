/* The drive over its whole speed range (docs/model.md, "Field weakening and the voltage limit").
 * 1. Tractive effort curve: steady full-demand runs of the default drive from standstill to
 *    200 km/h; the force at the rail n_ws Q0 sum mu (1 + q) follows the ideal
 *    min(n_ws i M_max / r_w, n_ws P_max / v) within 5 % (the bar; the chain's rotating
 *    inertia takes ~1 % and the lagging speed measurement's flux-angle error ~1.5 %).
 * 2. Level drops at 30, 40 and 55 m/s: a slip label appears where the demanded adhesion
 *    (the power-limited demand at that speed) is clearly above the peak of mu(s) at the new Level
 *    (by 10 % or more), and none where it is clearly below (by 10 % or more). The default drive's
 *    demand at these speeds (0.25, 0.19, 0.14) is below even the wet peak (0.244), so the slip
 *    cases use a light variant of it (axle load 13 t: Q0 x 0.6) and, at 55 m/s, the Polach law,
 *    whose peak falls with speed. The protection is off for these, so that the label reflects
 *    the drive and the contact alone; with the slow protection on, the same drops trigger it.
 *    Before the slip, the drive holds at least 70 % of its command (the torque collapsed to 14-37 %
 *    at the voltage limit before field weakening was planned on the voltage ellipse; what remains
 *    is the dip of a fast slip in the field-weakening range: the rotor races ahead of the flux
 *    plan and the rotor flux cannot fall faster than T2 = 0.46 s; 72 % at 40 m/s, Level 0). */
#include "check.h"
#include "sim_common.h"
#include "torsio/drive.h"

#include <math.h>

static void tractive_effort(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    const double vmax = 200.0 / 3.6;
    double worst = 0.0;
    for (int j = 0; j <= 12; j++) {
        torsio_scenario sc;
        torsio_scenario_default(&sc);
        sc.duration = 1.0;
        sc.v0 = vmax * j / 12.0;
        sc.n_points[0] = sc.n_points[1] = 1;
        sc.q_rms = 0.0;
        sc.antislip = 0;
        sc.fs = 1000.0;
        torsio_sim_result *r = run_or_die(&d, &sc);
        int64_t n = r->frames, k0 = n - n / 3;
        double F = 0.0, v = 0.0;
        for (int64_t k = k0; k < n; k++) {
            F += d.n_ws * d.Q0 *
                 (r->data[TORSIO_CH_MU_L][k] * (1.0 + r->data[TORSIO_CH_Q_L][k]) +
                  r->data[TORSIO_CH_MU_R][k] * (1.0 + r->data[TORSIO_CH_Q_R][k]));
            v += r->data[TORSIO_CH_V][k];
        }
        F /= (double)(n - k0);
        v /= (double)(n - k0);
        double Fi = d.n_ws * d.i * d.M_max / d.r_w;
        if (v > 0.0 && d.n_ws * d.P_max / v < Fi)
            Fi = d.n_ws * d.P_max / v;
        char what[64];
        snprintf(what, sizeof what, "F at %.1f km/h", 3.6 * v);
        CHECK_REL(F, Fi, 0.05, what);
        if (fabs(F / Fi - 1.0) > worst)
            worst = fabs(F / Fi - 1.0);
        torsio_sim_result_free(r);
    }
    printf("tractive effort: worst deviation from min(F_max, P/v) %.2f %%\n", 100.0 * worst);
}

static void drop(const torsio_drive *d, double v0, double L, int antislip, int *slip, double *t_as,
                 double *held, double *mu_dem, double *mu_peak)
{
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = 3.0;
    sc.v0 = v0;
    sc.fs = 1000.0;
    sc.antislip = antislip;
    for (int w = 0; w < 2; w++)
        sc.points[w][1].at = 1.0;
    torsio_scenario_set_drop_level(&sc, L);
    torsio_sim_result *r = run_or_die(d, &sc);
    *slip = 0;
    double t_slip = sc.duration;
    for (int k = 0; k < r->n_labels; k++)
        if (r->labels[k].kind == TORSIO_LABEL_SLIP) {
            *slip = 1;
            if (r->labels[k].start < t_slip)
                t_slip = r->labels[k].start;
        }
    *t_as = r->antislip_detect_time;
    /* lowest motor torque over command between the drop and the slip (or the end) */
    *held = HUGE_VAL;
    for (int64_t k = (int64_t)(1.0 * sc.fs); k < (int64_t)(t_slip * sc.fs) && k < r->frames; k++) {
        double q = r->data[TORSIO_CH_M_M][k] / r->data[TORSIO_CH_M_REF][k];
        if (r->data[TORSIO_CH_M_REF][k] > 1000.0 && q < *held)
            *held = q;
    }
    double wR = d->i * v0 / d->r_w;
    double M = d->M_max < d->P_max / wR ? d->M_max : d->P_max / wR;
    *mu_dem = d->i * M / d->r_w / (2.0 * d->Q0);
    torsio_adhesion_peak(d, L, v0, NULL, mu_peak);
    torsio_sim_result_free(r);
}

static void level_drops(void)
{
    torsio_drive def, light, light_p;
    torsio_drive_default(&def);
    light = def;
    light.Q0 *= 0.6;
    light_p = light;
    light_p.law = TORSIO_ADHESION_POLACH;
    const struct {
        const torsio_drive *d;
        const char *name;
        double v0, L;
    } cases[] = {
        {&light, "light", 30.0, 0.5},          {&light, "light", 40.0, 0.0},
        {&light_p, "light polach", 55.0, 0.0}, {&def, "default", 30.0, 0.5},
        {&def, "default", 40.0, 0.5},          {&def, "default", 55.0, 0.0},
    };
    int n_slip = 0, n_quiet = 0;
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        int slip;
        double t_as, held, mud, mup;
        drop(cases[c].d, cases[c].v0, cases[c].L, 0, &slip, &t_as, &held, &mud, &mup);
        printf("%-13s v0 %4.0f m/s Level %.2f: demand mu %.3f, peak %.3f: slip label %s, torque "
               "held >= %.0f %% of command before it\n",
               cases[c].name, cases[c].v0, cases[c].L, mud, mup, slip ? "yes" : "no", 100.0 * held);
        if (mud > 1.1 * mup) {
            CHECK(slip, "%s at %.0f m/s, Level %.2f: demand %.3f above peak %.3f but no slip",
                  cases[c].name, cases[c].v0, cases[c].L, mud, mup);
            n_slip++;
        } else if (mud < 0.9 * mup) {
            CHECK(!slip, "%s at %.0f m/s, Level %.2f: demand %.3f below peak %.3f but a slip",
                  cases[c].name, cases[c].v0, cases[c].L, mud, mup);
            n_quiet++;
        }
        CHECK(held > 0.7, "%s at %.0f m/s: torque fell to %.0f %% of the command", cases[c].name,
              cases[c].v0, 100.0 * held);
        if (mud > 1.1 * mup) { /* the slow protection catches the same slip */
            drop(cases[c].d, cases[c].v0, cases[c].L, 1, &slip, &t_as, &held, &mud, &mup);
            CHECK(t_as > 1.0 && t_as < 1.6, "%s at %.0f m/s: protection at %.3f s", cases[c].name,
                  cases[c].v0, t_as);
        }
    }
    CHECK(n_slip == 3 && n_quiet == 3, "cases: %d slip, %d quiet", n_slip, n_quiet);
}

int main(void)
{
    tractive_effort();
    level_drops();
    return check_report();
}
