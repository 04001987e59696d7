/* The current loop's i1q and i1d per axle torque at the wheelset mode over the speed envelope,
 * field weakening included (torsio_modes_current_at_f1_iq from the run's stator frequency and
 * mean i1q, torsio_modes_current_at from its speed and torque demand; docs/model.md §4.3), against
 * the simulator: steady traction at 10-40 m/s with the FOC motor, the adhesion Level set so that
 * the wheels roll just below the adhesion peak (the contact barely damps the mode, as in the slips
 * where labels occur), an initial axle twist of 0.5 mrad (a ringing of ~4 kN m), sensors noise
 * free. The complex amplitudes at the mode come from a Hann-windowed demodulation (a fitted line
 * removed) of i1q, i1d and M_S over 0.05-1 s at the frequency where M_S peaks. Above ~25 m/s the
 * default drive weakens its flux (i1d 198 A at 40 m/s against 320 A rated), and the rated-flux
 * model of round 11 gave 1.5-1.7 x the simulated i1q per kN m there (0.048 against 0.029 A at
 * 40 m/s, 7 kN m). Tolerance 12 % on i1q per kN m, from f1 and i1q or from speed and torque
 * (measured within 0-4 % below the maximum-torque point, 2-11 % at it, the largest with a 1 ms
 * lag at 40 m/s), 8 % on i1d per kN m (within 3 %), 1 % on the weakened i1d. Left out: a
 * demand held at the corner where the rated flux meets the maximum-torque point (25 m/s at
 * M_max: the law has a kink there and the simulated gain is 1.4 x either side's slope). */
#include "../check.h"
#include "../sim/sim_common.h"
#include "torsio/modes.h"

#include <complex.h>

static double complex demod(const torsio_sim_result *r, int ch, double f, double t0)
{
    int64_t k0 = (int64_t)(t0 * r->fs);
    double n = (double)(r->frames - k0);
    /* least-squares line removed (the run's slow drift: the vehicle accelerates) */
    double st = 0, sx = 0, stt = 0, stx = 0;
    for (int64_t k = k0; k < r->frames; k++) {
        double t = (double)(k - k0), x = r->data[ch][k];
        st += t, sx += x, stt += t * t, stx += t * x;
    }
    double b = (n * stx - st * sx) / (n * stt - st * st), a = (sx - b * st) / n;
    double complex acc = 0.0;
    for (int64_t k = k0; k < r->frames; k++) {
        double u = (double)(k - k0);
        double w = 0.5 - 0.5 * cos(2.0 * M_PI * u / (n - 1.0));
        double x = r->data[ch][k] - a - b * u;
        acc += w * x * cexp(-I * 2.0 * M_PI * f * (double)k / r->fs);
    }
    return acc;
}

static double mean_of(const torsio_sim_result *r, int ch, double t0)
{
    int64_t k0 = (int64_t)(t0 * r->fs);
    double s = 0.0;
    for (int64_t k = k0; k < r->frames; k++)
        s += r->data[ch][k];
    return s / (double)(r->frames - k0);
}

/* The adhesion Level whose peak is mu_req / SHARE: the wheels roll just below the peak. */
#define SHARE 0.97
static double level_near_peak(const torsio_drive *d, double mu_req, double v)
{
    double lo = 0.0, hi = 1.0, s, mu;
    for (int it = 0; it < 40; it++) {
        double mid = 0.5 * (lo + hi);
        torsio_adhesion_peak(d, mid, v, &s, &mu);
        if (mu * SHARE > mu_req)
            hi = mid;
        else
            lo = mid;
    }
    return hi;
}

struct variant {
    const char *name;
    int decouple_measured, ideal;
    double tau, f_bw;
};

static void check_run(const struct variant *vt, double v, double M)
{
    torsio_drive d;
    torsio_drive_default(&d);
    d.decouple_measured = vt->decouple_measured;
    d.ideal_orient = vt->ideal;
    d.tau_speed = vt->tau;
    d.f_bw_i = vt->f_bw;
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = 1.0;
    sc.v0 = v;
    sc.M_start = sc.M_demand = M;
    sc.q_rms = 0.0;
    sc.antislip = 0;
    sc.axle_twist0 = 0.0005;
    sc.n_points[0] = sc.n_points[1] = 1;
    double L = 1.0;
    if (M > 0.0)
        L = level_near_peak(&d, M * d.i / d.r_w / (2.0 * d.Q0), v);
    else
        sc.adhesion = TORSIO_SIM_ADH_NONE; /* no torque: free wheels hold the speed */
    sc.points[0][0].level = sc.points[1][0].level = L;
    ideal_sensors(&sc);
    torsio_sim_result *r = run_or_die(&d, &sc);
    const double t0 = 0.05;
    double f0 = 45.0, best = 0.0;
    for (double f = 45.0; f <= 62.0; f += 0.02) {
        double a = cabs(demod(r, TORSIO_CH_M_S, f, t0));
        if (a > best) {
            best = a;
            f0 = f;
        }
    }
    double complex Ms = demod(r, TORSIO_CH_M_S, f0, t0);
    double iq_sim = cabs(demod(r, TORSIO_CH_I1Q, f0, t0) / Ms);
    double id_sim = cabs(demod(r, TORSIO_CH_I1D, f0, t0) / Ms);
    double f1 = mean_of(r, TORSIO_CH_F1, t0), i1q = mean_of(r, TORSIO_CH_I1Q, t0);
    double i1d = mean_of(r, TORSIO_CH_I1D, t0), s = mean_of(r, TORSIO_CH_S_L, t0);
    double wm = mean_of(r, TORSIO_CH_OMEGA_R_MEAS, t0), Mref = mean_of(r, TORSIO_CH_M_REF, t0);
    torsio_op op;
    torsio_op_free(&op);
    op.v0 = v;
    op.electrical = 1;
    if (M > 0.0) { /* the run's contact: Level and creep */
        op.damping_given = 0;
        op.level[0] = op.level[1] = L;
        op.creep[0] = op.creep[1] = s;
    }
    torsio_modes m;
    CHECK(torsio_modes_compute(&d, &op, &m, NULL, 0) == 0 && m.wheelset >= 0, "%s: modes",
          vt->name);
    double id_f1, iq_f1 = torsio_modes_current_at_f1_iq(&d, &m, f1, i1q, &id_f1);
    double iq_vm = torsio_modes_current_at(&d, &m, v, M, NULL);
    double id_law = torsio_drive_fw_id_at_f1(&d, f1, i1q, NULL), id_ref;
    torsio_drive_fw_refs(&d, wm, Mref, &id_ref, NULL, NULL);
    printf("%-36s v %4.1f M %5.0f (M* %5.0f): f1 %6.2f Hz, i1q %5.1f A, i1d %5.1f A (law %5.1f) | "
           "i1q per kN m sim %.5f, from f1 %.5f (%.3f), from v, M %.5f (%.3f) | i1d per kN m sim "
           "%.5f model %.5f\n",
           vt->name, v, M, Mref, f1, i1q, i1d, id_law, 1e3 * iq_sim, 1e3 * iq_f1, iq_sim / iq_f1,
           1e3 * iq_vm, iq_sim / iq_vm, 1e3 * id_sim, 1e3 * id_f1);
    char what[4][160];
    snprintf(what[0], sizeof what[0], "%s, %.0f m/s, %.0f N m: i1q per axle torque from f1, i1q",
             vt->name, v, M);
    snprintf(what[1], sizeof what[1], "%s, %.0f m/s, %.0f N m: i1q per axle torque from v, M",
             vt->name, v, M);
    snprintf(what[2], sizeof what[2], "%s, %.0f m/s, %.0f N m: i1d per axle torque from f1, i1q",
             vt->name, v, M);
    snprintf(what[3], sizeof what[3], "%s, %.0f m/s, %.0f N m: the weakened i1d from f1, i1q",
             vt->name, v, M);
    CHECK_REL(iq_sim, iq_f1, 0.12, what[0]);
    CHECK_REL(iq_sim, iq_vm, 0.12, what[1]);
    CHECK_REL(id_sim, id_f1, 0.08, what[2]);
    CHECK_REL(i1d, id_law, 0.01, what[3]);
    CHECK(fabs(i1d - id_ref) <= 0.01 * id_ref,
          "%s: the simulated i1d %.2f against torsio_drive_fw_refs %.2f", vt->name, i1d, id_ref);
    torsio_sim_result_free(r);
}

int main(void)
{
    static const struct variant def = {"default drive", 0, 0, 0.010, 150.0};
    static const struct variant meas = {"measured decoupling, 1 ms lag", 1, 0, 0.001, 150.0};
    static const struct variant ideal = {"ideal orientation, 300 Hz loop", 0, 1, 0.010, 300.0};
    static const struct {
        const struct variant *vt;
        double v, M;
    } c[] = {
        {&def, 10.0, 7000.0},    {&def, 25.0, 7000.0},   {&def, 30.0, 7000.0},
        {&def, 35.0, 10000.0},   {&def, 40.0, 0.0},      {&def, 40.0, 3000.0},
        {&def, 40.0, 5500.0},    {&def, 40.0, 10000.0},  {&meas, 30.0, 7000.0},
        {&meas, 40.0, 0.0},      {&meas, 40.0, 5500.0},  {&meas, 40.0, 10000.0},
        {&ideal, 35.0, 10000.0}, {&ideal, 40.0, 5500.0},
    };
    for (size_t k = 0; k < sizeof c / sizeof c[0]; k++)
        check_run(c[k].vt, c[k].v, c[k].M);
    /* the weakening is deep at the top of the range: the test would not see a rated-flux model */
    torsio_drive d;
    torsio_drive_default(&d);
    CHECK(torsio_drive_fw_id_at_f1(&d, 130.0, 800.0, NULL) < 0.7 * torsio_drive_id_rated(&d),
          "i1d at 130 Hz, 800 A below 0.7 x rated");
    return check_report();
}
