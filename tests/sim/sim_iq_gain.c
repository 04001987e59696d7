/* The current loop's i1q and i1d per rotor speed and per axle torque at the wheelset mode
 * (torsio_iq_per_rotor_speed_at, torsio_modes_current_at and, from the run's own stator
 * frequency, torsio_modes_current_at_f1; docs/model.md §4.2) against simulated free oscillations: FOC motor without torque, wheels free of the rail
 * (adhesion "none", the model's free operating point), an initial axle twist of 2 mrad, sensors
 * noise free. The complex amplitudes at the mode come from a Hann-windowed demodulation of
 * i1q, i1d, omega_R and M_S over 0.1-1.5 s at the frequency where M_S peaks. Controller variants
 * where the single-axis model of round 8 (back-EMF through one loop, R1) was off by 5-40 %:
 * decoupling from the references with ideal orientation at 25 m/s (the cross-coupling w_k sigma
 * L1 of the current errors: -29 % at 100 Hz), decoupling from the measured currents with the
 * current-model observer and no speed feed-forward (the observer's frame error reaching the q
 * axis through the d current's flux: -5 %), the default drive at 25 m/s (-10 %); and the measured
 * decoupling with the observer and a 5 ms lag, where only i1d (the frame error, which the old model
 * had not) differs. Tolerance 2 % on each ratio (measured within 0.8 %). */
#include "check.h"
#include "sim_common.h"
#include "torsio/modes.h"

#include <complex.h>

static double complex demod(const torsio_sim_result *r, int ch, double f, double t0)
{
    int64_t k0 = (int64_t)(t0 * r->fs), n = r->frames - k0;
    double mean = 0.0;
    for (int64_t k = k0; k < r->frames; k++)
        mean += r->data[ch][k];
    mean /= (double)n;
    double complex acc = 0.0;
    for (int64_t k = k0; k < r->frames; k++) {
        double w = 0.5 - 0.5 * cos(2.0 * M_PI * (double)(k - k0) / (double)(n - 1));
        double t = (double)k / r->fs;
        acc += w * ((double)r->data[ch][k] - mean) * cexp(-I * 2.0 * M_PI * f * t);
    }
    return acc;
}

struct variant {
    const char *name;
    int decouple_measured, ideal, speed_ff;
    double tau, f_bw, v;
};

static void check_variant(const struct variant *vt)
{
    torsio_drive d;
    torsio_drive_default(&d);
    d.decouple_measured = vt->decouple_measured;
    d.ideal_orient = vt->ideal;
    d.speed_ff = vt->speed_ff;
    d.tau_speed = vt->tau;
    d.f_bw_i = vt->f_bw;
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = 1.5;
    sc.v0 = vt->v;
    sc.M_start = sc.M_demand = 0.0;
    sc.adhesion = TORSIO_SIM_ADH_NONE;
    sc.q_rms = 0.0;
    sc.antislip = 0;
    sc.axle_twist0 = 0.002;
    sc.n_points[0] = sc.n_points[1] = 1;
    sc.points[0][0].level = sc.points[1][0].level = 1.0;
    ideal_sensors(&sc);
    torsio_sim_result *r = run_or_die(&d, &sc);
    double f0 = 45.0, best = 0.0;
    for (double f = 45.0; f <= 60.0; f += 0.005) {
        double a = cabs(demod(r, TORSIO_CH_M_S, f, 0.1));
        if (a > best) {
            best = a;
            f0 = f;
        }
    }
    double complex M = demod(r, TORSIO_CH_M_S, f0, 0.1), w = demod(r, TORSIO_CH_OMEGA_R, f0, 0.1);
    double complex iq = demod(r, TORSIO_CH_I1Q, f0, 0.1), id = demod(r, TORSIO_CH_I1D, f0, 0.1);
    double id_model, iq_model = torsio_iq_per_rotor_speed_at(&d, f0, vt->v, 0.0, &id_model);
    torsio_op op;
    torsio_op_free(&op);
    op.v0 = vt->v;
    op.electrical = 1;
    torsio_modes m;
    CHECK(torsio_modes_compute(&d, &op, &m, NULL, 0) == 0 && m.wheelset >= 0, "%s: modes",
          vt->name);
    double id_axle, iq_axle = torsio_modes_current_at(&d, &m, vt->v, 0.0, &id_axle);
    /* the same from the run's own stator frequency (the f1 channel), as a detector given f1 has it */
    double f1 = 0.0;
    for (int64_t k = 0; k < r->frames; k++)
        f1 += r->data[TORSIO_CH_F1][k];
    f1 /= (double)r->frames;
    double id_f1, iq_f1 = torsio_modes_current_at_f1(&d, &m, f1, &id_f1);
    printf("f1 %.2f Hz: i1q %.5f, i1d %.5f A per kN m\n", f1, 1e3 * iq_f1, 1e3 * id_f1);
    printf("%-44s f %.2f Hz | i1q/omega_R sim %.4f model %.4f (%.4f) | i1d/omega_R sim %.4f "
           "model %.4f | i1q per kN m sim %.5f model %.5f (%.4f), i1d %.5f / %.5f\n",
           vt->name, f0, cabs(iq / w), iq_model, cabs(iq / w) / iq_model, cabs(id / w), id_model,
           1e3 * cabs(iq / M), 1e3 * iq_axle, cabs(iq / M) / iq_axle, 1e3 * cabs(id / M),
           1e3 * id_axle);
    char what[6][120];
    snprintf(what[0], sizeof what[0], "%s: i1q per rotor speed", vt->name);
    snprintf(what[1], sizeof what[1], "%s: i1q per axle torque", vt->name);
    snprintf(what[2], sizeof what[2], "%s: i1d per rotor speed", vt->name);
    snprintf(what[3], sizeof what[3], "%s: i1d per axle torque", vt->name);
    snprintf(what[4], sizeof what[4], "%s: i1q per axle torque at the run's f1", vt->name);
    snprintf(what[5], sizeof what[5], "%s: i1d per axle torque at the run's f1", vt->name);
    CHECK_REL(cabs(iq / w), iq_model, 0.02, what[0]);
    CHECK_REL(cabs(iq / M), iq_axle, 0.02, what[1]);
    CHECK_REL(cabs(iq / M), iq_f1, 0.02, what[4]);
    if (id_model > 0.05 * iq_model) {
        CHECK_REL(cabs(id / w), id_model, 0.02, what[2]);
        CHECK_REL(cabs(id / M), id_axle, 0.02, what[3]);
        CHECK_REL(cabs(id / M), id_f1, 0.02, what[5]);
    } else {
        CHECK(cabs(id / w) < 0.05 * iq_model, "%s: no i1d (%.4f)", vt->name, cabs(id / w));
    }
    torsio_sim_result_free(r);
}

/* The label's i1q-per-axle-torque envelope ratio in a slip (docs/model.md §4.2): in the seed
 * scenario (default drive, Level 1 -> 0.25 at 10 s, the drive's protection) the protection cuts
 * i1q* while the torsion label is on, and the closed loop passes the cut's band content into i1q
 * (|w_c / (s + w_c)| = 0.94 at 52.9 Hz). truth.iq_per_axle, the envelope ratio of i1q itself,
 * depends on how large the oscillation is against the cut: seeds 1, 3, 4 (peak axle torque 31, 12,
 * 22 kN m) 1.44, 3.09, 1.50 x the linear model's transfer. With the loop's response to i1q*
 * removed, truth.iq_per_axle_mech is the transfer: 1.15, 1.20, 1.14 x the standstill prediction
 * (the creep and the run's speed are not in it). Within 25 % of it in each; the plain ratio over
 * 1.35 x it in each. */
static void check_reference_content(void)
{
    static const uint64_t seeds[] = {1, 3, 4};
    for (size_t k = 0; k < sizeof seeds / sizeof seeds[0]; k++) {
        torsio_drive d;
        torsio_drive_default(&d);
        torsio_scenario sc;
        torsio_scenario_default(&sc);
        sc.duration = 12.5;
        sc.seed = seeds[k];
        torsio_sim_result *r = run_or_die(&d, &sc);
        const double pred = r->truth.iq_per_axle_pred, mech = r->truth.iq_per_axle_mech;
        printf("seed scenario, seed %d: i1q per kN m %.5f (envelope ratio), %.5f (less the "
               "reference's response), %.5f predicted\n",
               (int)seeds[k], 1e3 * r->truth.iq_per_axle, 1e3 * mech, 1e3 * pred);
        char what[96];
        snprintf(what, sizeof what, "seed %d: the transfer without i1q*'s band content",
                 (int)seeds[k]);
        CHECK_REL(mech, pred, 0.25, what);
        CHECK(r->truth.iq_per_axle > 1.35 * pred, "seed %d: i1q*'s cut in the plain ratio (%.3g)",
              (int)seeds[k], r->truth.iq_per_axle / pred);
        torsio_sim_result_free(r);
    }
}

int main(void)
{
    check_reference_content();
    static const struct variant v[] = {
        {"default drive, 25 m/s", 0, 0, 1, 0.010, 150.0, 25.0},
        {"reference decoupling, ideal, 100 Hz, 25 m/s", 0, 1, 1, 0.010, 100.0, 25.0},
        {"measured decoupling, no feed-forward, 25 m/s", 1, 0, 0, 0.010, 150.0, 25.0},
        {"measured decoupling, 5 ms lag, 25 m/s", 1, 0, 1, 0.005, 150.0, 25.0},
        {"measured decoupling, ideal, 300 Hz, 5 m/s", 1, 1, 1, 0.010, 300.0, 5.0},
    };
    for (size_t k = 0; k < sizeof v / sizeof v[0]; k++)
        check_variant(&v[k]);
    return check_report();
}
