/* Linearised wheelset against closed forms and the expected figures of docs/model.md §6: two-disc
 * torsional frequency sqrt(k (J1 + J2) / (J1 J2)) / 2 pi within 0.1 %; default drive with free
 * wheels: wheelset mode 52.9 Hz +-1 %, zeta 0.008 +-10 %, other modes near 12.8, 83 and 230 Hz;
 * worn wheels 65.1 Hz +-1 %; the wheelset mode's zeta crosses zero for a contact damping between
 * -0.7e3 and -1.0e3 N m s/rad per wheel; the electrical option changes the mode only slightly and
 * the i1q-per-axle-torque transfer is of the size docs/model.md §4 reports. */
#include "check.h"
#include "drive_veer.h"
#include "torsio/modes.h"

#include <math.h>

static double two_disc(double k, double J1, double J2)
{
    return sqrt(k * (J1 + J2) / (J1 * J2)) / (2.0 * M_PI);
}

static void test_two_disc_decoupled(void)
{
    /* A near-zero left clutch decouples the wheelset: two discs on the axle. */
    torsio_drive d;
    torsio_drive_default(&d);
    d.c_Cl = 1e-3;
    d.b_Cl = 0.0;
    d.b_S = 0.0;
    torsio_modes m;
    CHECK(torsio_modes_compute(&d, NULL, &m, NULL, 0) == 0, "compute");
    CHECK(m.wheelset >= 0, "wheelset mode found");
    if (m.wheelset < 0)
        return;
    double want = two_disc(d.c_S, torsio_drive_J_left(&d), torsio_drive_J_right(&d));
    CHECK_REL(m.mode[m.wheelset].freq, want, 1e-3, "decoupled two-disc frequency");
    CHECK_NEAR(m.mode[m.wheelset].zeta, 0.0, 1e-9, "undamped two-disc zeta");
}

static void test_two_disc_rigid_drive(void)
{
    /* Stiff gear and clutches: rotor, gear, hollow shaft and left wheel move as one disc (gear
     * inertias reflected by i^2), the right wheel is the other. */
    torsio_drive d;
    torsio_drive_default(&d);
    d.c_G = d.c_Cr = d.c_Cl = 1e11;
    d.b_G = d.b_Cr = d.b_Cl = d.b_S = 0.0;
    torsio_modes m;
    CHECK(torsio_modes_compute(&d, NULL, &m, NULL, 0) == 0, "compute");
    CHECK(m.wheelset >= 0, "wheelset mode found");
    if (m.wheelset < 0)
        return;
    double J1 = (d.J_R + d.J_G) * d.i * d.i + d.J_HS + torsio_drive_J_left(&d);
    double want = two_disc(d.c_S, J1, torsio_drive_J_right(&d));
    CHECK_REL(m.mode[m.wheelset].freq, want, 1e-3, "rigid-drive two-disc frequency");
}

static int near_mode(const torsio_modes *m, double f, double rel)
{
    for (int k = 0; k < m->n; k++)
        if (fabs(m->mode[k].freq - f) <= rel * f)
            return 1;
    return 0;
}

static void test_default_and_worn(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    torsio_modes m;
    CHECK(torsio_modes_compute(&d, NULL, &m, NULL, 0) == 0, "compute default");
    CHECK(m.n == 4, "four oscillatory modes, got %d", m.n);
    CHECK(m.wheelset >= 0, "wheelset mode found");
    if (m.wheelset < 0)
        return;
    CHECK_REL(m.mode[m.wheelset].freq, 52.9, 0.01, "default wheelset mode [Hz]");
    CHECK_REL(m.mode[m.wheelset].zeta, 0.008, 0.10, "default wheelset zeta");
    CHECK(m.mode[m.wheelset].energy[TORSIO_EL_AXLE] > 0.9, "axle energy share %.3f",
          m.mode[m.wheelset].energy[TORSIO_EL_AXLE]);
    CHECK(near_mode(&m, 12.8, 0.03), "mode near 12.8 Hz");
    CHECK(near_mode(&m, 83.0, 0.03), "mode near 83 Hz");
    CHECK(near_mode(&m, 230.0, 0.03), "mode near 230 Hz");
    double esum = 0.0;
    for (int e = 0; e < TORSIO_NELEM; e++)
        esum += m.mode[0].energy[e];
    CHECK_NEAR(esum, 1.0, 1e-12, "energy shares sum to 1");
    /* Antisymmetric: the wheels move against each other. */
    double dphase = fabs(m.mode[m.wheelset].shape_arg[TORSIO_DOF_WL] -
                         m.mode[m.wheelset].shape_arg[TORSIO_DOF_WR]);
    CHECK(fabs(dphase - M_PI) < 0.2, "wheels in anti-phase (phase difference %.3f rad)", dphase);

    torsio_drive_default_worn(&d);
    CHECK(torsio_modes_compute(&d, NULL, &m, NULL, 0) == 0, "compute worn");
    CHECK(m.wheelset >= 0, "worn wheelset mode found");
    if (m.wheelset >= 0)
        CHECK_REL(m.mode[m.wheelset].freq, 65.1, 0.01, "worn wheelset mode [Hz]");
}

static void test_zero_damping(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    double z = torsio_modes_zero_damping(&d, 0, -4e3, 0.0);
    CHECK(z > -1.0e3 && z < -0.7e3, "zeta crosses zero at d_w = %.1f", z);
    /* Either side of the crossing: stable above, self-excited below. */
    torsio_op op;
    torsio_op_free(&op);
    torsio_modes m;
    op.d_w[0] = op.d_w[1] = z + 100.0;
    torsio_modes_compute(&d, &op, &m, NULL, 0);
    CHECK(m.wheelset >= 0 && m.mode[m.wheelset].zeta > 0.0, "stable above the crossing");
    op.d_w[0] = op.d_w[1] = z - 100.0;
    torsio_modes_compute(&d, &op, &m, NULL, 0);
    CHECK(m.wheelset >= 0 && m.mode[m.wheelset].zeta < 0.0, "unstable below the crossing");
}

static void test_creep_operating_points(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    /* docs/model.md §2: d ~ +6.9e4 at s = 0.01 on the dry curve at 10 m/s. */
    CHECK_REL(torsio_contact_damping(&d, 1.0, 0.01, 10.0), 6.9e4, 0.02, "d_W at s = 0.01");
    torsio_op op;
    torsio_op_free(&op);
    op.damping_given = 0;
    op.creep[0] = op.creep[1] = 0.01;
    torsio_modes m;
    CHECK(torsio_modes_compute(&d, &op, &m, NULL, 0) == 0, "compute at creep 0.01");
    /* Held by the rail: the wheelset mode is heavily damped (or overdamped). */
    CHECK(m.wheelset < 0 || m.mode[m.wheelset].zeta > 0.3, "held by the rail");
    /* On the falling branch the wheelset mode turns unstable. */
    op.creep[0] = op.creep[1] = 0.1;
    CHECK(torsio_modes_compute(&d, &op, &m, NULL, 0) == 0, "compute at creep 0.1");
    CHECK(m.d_w[0] < -8.6e2, "negative contact damping past the peak (%.1f)", m.d_w[0]);
    CHECK(m.wheelset >= 0 && m.mode[m.wheelset].zeta < 0.0, "self-excited past the peak");
}

static void test_electrical(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    torsio_op op;
    torsio_op_free(&op);
    torsio_modes m0, m1;
    torsio_modes_compute(&d, &op, &m0, NULL, 0);
    op.electrical = 1;
    CHECK(torsio_modes_compute(&d, &op, &m1, NULL, 0) == 0, "compute electrical");
    CHECK(m1.wheelset >= 0, "wheelset mode with electrical states");
    if (m0.wheelset < 0 || m1.wheelset < 0)
        return;
    CHECK_REL(m1.mode[m1.wheelset].freq, m0.mode[m0.wheelset].freq, 0.01,
              "electrical option: frequency barely changes");
    /* docs/model.md §4 measures 0.043 A per kN m with 10 ms lag and 0.0125 with 1 ms: the linear
     * transfer must be of that size and fall with the lag. */
    double a10 = m0.iq_per_axle * 1e3;
    CHECK(a10 > 0.025 && a10 < 0.065, "i1q per kN m with 10 ms lag: %.4f A", a10);
    d.tau_speed = 0.001;
    torsio_modes_compute(&d, NULL, &m0, NULL, 0);
    double a1 = m0.iq_per_axle * 1e3;
    CHECK(a1 < 0.5 * a10, "shorter lag passes less back-EMF: %.4f < %.4f / 2", a1, a10);
}

/* The free chain's rigid rotation is no mode: with the current loop it can come out of dgeev as a
 * complex pair of ~0 Hz whose (negligible) strain sits in the axle. */
static void test_no_rigid_body_mode(void)
{
    const char *names[2] = {"default", "worn"};
    for (int w = 0; w < 2; w++) {
        torsio_drive d;
        torsio_drive_builtin(names[w], &d);
        for (int el = 0; el < 2; el++) {
            torsio_op op;
            torsio_op_free(&op);
            op.electrical = el;
            torsio_modes m;
            CHECK(torsio_modes_compute(&d, &op, &m, NULL, 0) == 0, "compute");
            CHECK(m.n == 4, "%s drive, electrical %d: 4 modes, got %d", names[w], el, m.n);
            for (int k = 0; k < m.n; k++)
                CHECK(m.mode[k].freq > 5.0, "%s drive, electrical %d: mode at %.3f Hz", names[w],
                      el, m.mode[k].freq);
            CHECK(m.wheelset >= 0 && m.mode[m.wheelset].freq > 50.0,
                  "%s drive, electrical %d: wheelset mode found", names[w], el);
        }
    }
}

static void test_adhesion_peaks(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    double s, mu;
    /* docs/model.md §2: fits to Polach curves peak 0.438 at s 0.036 (dry), 0.244 at 0.097 (wet). */
    torsio_adhesion_peak(&d, 1.0, 10.0, &s, &mu);
    CHECK_REL(mu, 0.438, 0.02, "dry dexp peak mu");
    CHECK_REL(s, 0.036, 0.05, "dry dexp peak creep");
    torsio_adhesion_peak(&d, 0.0, 10.0, &s, &mu);
    CHECK_REL(mu, 0.244, 0.02, "wet dexp peak mu");
    CHECK_REL(s, 0.097, 0.05, "wet dexp peak creep");
    /* Odd extension, and the analytic derivative against a central difference. */
    double g;
    double m1 = torsio_adhesion_mu(&d, 0.6, 0.02, 10.0, &g);
    CHECK_NEAR(torsio_adhesion_mu(&d, 0.6, -0.02, 10.0, NULL), -m1, 1e-15, "odd in s");
    double h = 1e-7;
    double fd = (torsio_adhesion_mu(&d, 0.6, 0.02 + h, 10.0, NULL) -
                 torsio_adhesion_mu(&d, 0.6, 0.02 - h, 10.0, NULL)) /
                (2 * h);
    CHECK_REL(g, fd, 1e-5, "dexp dmu/ds");
    d.law = TORSIO_ADHESION_POLACH;
    torsio_adhesion_mu(&d, 0.3, 0.05, 12.0, &g);
    fd = (torsio_adhesion_mu(&d, 0.3, 0.05 + h, 12.0, NULL) -
          torsio_adhesion_mu(&d, 0.3, 0.05 - h, 12.0, NULL)) /
         (2 * h);
    CHECK_REL(g, fd, 1e-5, "Polach dmu/ds");
    torsio_adhesion_peak(&d, 1.0, 10.0, &s, &mu);
    CHECK(mu > 0.38 && mu < 0.50 && s > 0.01 && s < 0.08,
          "Polach dry peak near the dexp fit's: mu %.3f at s %.4f", mu, s);
    torsio_adhesion_peak(&d, 0.0, 10.0, &s, &mu);
    CHECK(mu > 0.15 && mu < 0.30, "Polach wet peak below the dry one: mu %.3f at s %.4f", mu, s);
}

/* The least i1q per kN m over the envelope (docs/model.md §4.3) lies at or below the gain at every
 * operating point inside it (speeds to v_top, demands held to TORSIO_ENV_SHARE of the ellipse's
 * maximum torque), within the grid's resolution (5 %), and where it says it is. */
static void test_least_current(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    torsio_modes m;
    CHECK(torsio_modes_compute(&d, NULL, &m, NULL, 0) == 0 && m.wheelset >= 0, "modes");
    double f1a, iqa, g = torsio_modes_least_current(&d, &m, 40.0, TORSIO_ENV_SHARE, &f1a, &iqa);
    CHECK(g > 0.0 && g < m.iq_per_axle, "least %.5f below standstill %.5f A per kN m", 1e3 * g,
          1e3 * m.iq_per_axle);
    int below = 0;
    for (double v = 0.0; v <= 40.0; v += 2.5)
        for (double s = 0.0; s <= 1.0; s += 0.125) {
            double w = v * d.i / d.r_w;
            double Mt = fmin(fmin(d.M_max, w > 0.0 ? d.P_max / w : d.M_max),
                             TORSIO_ENV_SHARE * torsio_drive_fw_max_torque(&d, w));
            double gv = torsio_modes_current_at(&d, &m, v, s * Mt, NULL);
            below += gv < 0.95 * g;
        }
    CHECK(below == 0, "%d envelope points below 0.95 x the least %.5f", below, 1e3 * g);
    double g_at = torsio_modes_current_at_f1_iq(&d, &m, f1a, iqa, NULL);
    CHECK_REL(g_at, g, 0.05, "the gain at the least's own f1 and i1q");
    CHECK(f1a > 0.0 && f1a < 150.0, "least at f1 %.1f Hz, inside 40 m/s", f1a);
    /* a wider envelope cannot have a larger least */
    CHECK(torsio_modes_least_current(&d, &m, 0.0, TORSIO_ENV_SHARE, NULL, NULL) <= g,
          "to the top speed <= to 40 m/s");
    CHECK(isnan(torsio_modes_least_current(&d, NULL, 40.0, 0.9, NULL, NULL)), "no modes: NaN");
}

/* Mode veering (docs/model.md §6.1): the default drive with a heavy hollow shaft (J_HS 40 kg m^2)
 * on stiff clutches (3.2 MN m/rad) and a stiffer axle (12 MN m/rad) has its hollow-shaft mode
 * close above the wheelset mode (59.1 / 70.3 Hz with new wheels); wear moves the wheelset
 * frequency into it and the two branches exchange the axle's strain energy. Over the whole wear
 * sweep a wheelset mode is found (the old rule, axle share > 1/2, had none at x 0.158-0.217: "no
 * wheelset mode" in torsio sim), mixed exactly where its share is <= 1/2, with the other branch
 * as its partner holding nearly as much; the wheelset frequency jumps once, from the lower branch
 * to the upper, where the shares are equal; clear of the crossing the rule is the old one, and
 * the default drive has neither a mixed mode nor a partner. */
static void test_veering(void)
{
    torsio_drive d;
    int found = 0, mixed = 0, jumps = 0, bad_partner = 0, bad_mixed = 0;
    double f_prev = NAN, f_jump_lo = NAN, f_jump_hi = NAN;
    for (int k = 0; k <= 120; k++) {
        drive_veer(k / 120.0, &d);
        torsio_modes m;
        if (torsio_modes_compute(&d, NULL, &m, NULL, 0) != 0 || m.wheelset < 0)
            continue;
        found++;
        const double e = m.mode[m.wheelset].energy[TORSIO_EL_AXLE];
        const int mx = torsio_modes_mixed(&m), pt = torsio_modes_partner(&m);
        bad_mixed += mx != (e <= 0.5);
        if (mx) {
            mixed++;
            const double ep = pt >= 0 ? m.mode[pt].energy[TORSIO_EL_AXLE] : 0.0;
            bad_partner += !(pt >= 0 && pt != m.wheelset && ep <= e && ep > 0.4);
        }
        const double f = m.mode[m.wheelset].freq;
        if (isfinite(f_prev) && f - f_prev > 5.0) {
            jumps++;
            f_jump_lo = f_prev;
            f_jump_hi = f;
        }
        f_prev = f;
    }
    CHECK(found == 121, "a wheelset mode at every wear (%d of 121)", found);
    CHECK(mixed >= 3 && mixed <= 20, "mixed around the crossing only (%d points)", mixed);
    CHECK(bad_mixed == 0, "mixed iff the axle share <= 1/2 (%d points not)", bad_mixed);
    CHECK(bad_partner == 0, "a mixed mode has the other branch as partner (%d points not)",
          bad_partner);
    CHECK(jumps == 1 && f_jump_lo > 59.0 && f_jump_lo < 61.0 && f_jump_hi > 71.0 &&
              f_jump_hi < 73.0,
          "one jump from the lower branch to the upper (%d: %.2f -> %.2f Hz)", jumps, f_jump_lo,
          f_jump_hi);
    torsio_drive_default(&d);
    torsio_modes m;
    CHECK(torsio_modes_compute(&d, NULL, &m, NULL, 0) == 0 && m.wheelset == 1 &&
              !torsio_modes_mixed(&m) && torsio_modes_partner(&m) < 0,
          "default drive: clear wheelset mode, no partner");
}

int main(void)
{
    test_veering();
    test_least_current();
    test_two_disc_decoupled();
    test_two_disc_rigid_drive();
    test_default_and_worn();
    test_zero_damping();
    test_creep_operating_points();
    test_electrical();
    test_no_rigid_body_mode();
    test_adhesion_peaks();
    return check_report();
}
