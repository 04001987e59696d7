/* Linearised drive chain and its modes (docs/model.md §6). The five inertias of docs/model.md §1 give
 * M q'' + C q' + K q = 0 in q = (phi_R, phi_G, phi_HS, phi_Wl, phi_Wr); the clutch between the
 * gear (motor side) and the hollow shaft sees phi_G / i, which puts 1/i and 1/i^2 into K and C.
 * Each wheel's contact is a damper d_W to the rail. With the electrical option, three states are
 * appended: the measured speed (first-order lag tau), and the two states of the closed current
 * loop's response to the back-EMF voltage the feed-forward leaves uncancelled,
 *   i1q / e = -s / ((sigma L1 s + R1) (s + w_c)),   e = k_e (w_R - w_meas) (or k_e w_R without
 * feed-forward), so that the motor torque k i1q feeds back on the rotor (a single-axis model of
 * the loop: it sets the modes' electrical damping only). The first-order state matrix is handed to
 * LAPACKE_dgeev. The i1q and i1d per axle torque at the wheelset mode come from the full two-axis
 * loop response below (loop_response), validated against the simulator, field weakening included. */
#include "torsio/modes.h"

#include <complex.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define NQ     TORSIO_NDOF
#define NX_MAX (2 * NQ + 3)

void torsio_op_free(torsio_op *op)
{
    memset(op, 0, sizeof *op);
    op->v0 = 10.0;
    op->level[0] = op->level[1] = 1.0;
    op->damping_given = 1;
}

void torsio_op_damping(const torsio_drive *d, const torsio_op *op, double d_w[2])
{
    for (int w = 0; w < 2; w++)
        d_w[w] = op->damping_given ? op->d_w[w]
                                   : torsio_contact_damping(d, op->level[w], op->creep[w], op->v0);
}

/* Mass, damping and stiffness matrices (row-major NQ x NQ). */
static void mck(const torsio_drive *d, const double d_w[2], double M[NQ * NQ], double C[NQ * NQ],
                double K[NQ * NQ])
{
    memset(M, 0, sizeof(double) * NQ * NQ);
    memset(C, 0, sizeof(double) * NQ * NQ);
    memset(K, 0, sizeof(double) * NQ * NQ);
    M[0 * NQ + 0] = d->J_R;
    M[1 * NQ + 1] = d->J_G;
    M[2 * NQ + 2] = d->J_HS;
    M[3 * NQ + 3] = torsio_drive_J_left(d);
    M[4 * NQ + 4] = torsio_drive_J_right(d);
    /* Element e connects dofs a, b with strain = ga*q_a - gb*q_b; adds g g^T scaled. */
    struct {
        int a, b;
        double ga, gb, c, bd;
    } el[TORSIO_NELEM] = {
        {0, 1, 1.0, 1.0, d->c_G, d->b_G},
        {1, 2, 1.0 / d->i, 1.0, d->c_Cr, d->b_Cr},
        {2, 3, 1.0, 1.0, d->c_Cl, d->b_Cl},
        {3, 4, 1.0, 1.0, d->c_S, d->b_S},
    };
    for (int e = 0; e < TORSIO_NELEM; e++) {
        int a = el[e].a, b = el[e].b;
        double g[2] = {el[e].ga, -el[e].gb};
        int idx[2] = {a, b};
        for (int r = 0; r < 2; r++)
            for (int c = 0; c < 2; c++) {
                K[idx[r] * NQ + idx[c]] += el[e].c * g[r] * g[c];
                C[idx[r] * NQ + idx[c]] += el[e].bd * g[r] * g[c];
            }
    }
    C[3 * NQ + 3] += d_w[0];
    C[4 * NQ + 4] += d_w[1];
}

/* Of the modes other than skip whose largest strain-energy element is the axle, the one with the
 * largest axle share (the first of equals), or -1. */
static int axle_mode(const torsio_modes *m, int skip)
{
    int best = -1;
    for (int k = 0; k < m->n; k++) {
        const double *e = m->mode[k].energy;
        int top = k != skip;
        for (int j = 0; j < TORSIO_NELEM; j++)
            if (j != TORSIO_EL_AXLE && e[j] >= e[TORSIO_EL_AXLE])
                top = 0;
        if (top && (best < 0 || e[TORSIO_EL_AXLE] > m->mode[best].energy[TORSIO_EL_AXLE]))
            best = k;
    }
    return best;
}

int torsio_modes_mixed(const torsio_modes *m)
{
    return m && m->wheelset >= 0 && m->wheelset < m->n &&
           m->mode[m->wheelset].energy[TORSIO_EL_AXLE] <= 0.5;
}

int torsio_modes_partner(const torsio_modes *m)
{
    return m && m->wheelset >= 0 ? axle_mode(m, m->wheelset) : -1;
}

static double strain(int e, const double complex *q, double i_gear)
{
    switch (e) {
    case TORSIO_EL_GEAR: return cabs(q[0] - q[1]);
    case TORSIO_EL_CLUTCH_R: return cabs(q[1] / i_gear - q[2]);
    case TORSIO_EL_CLUTCH_L: return cabs(q[2] - q[3]);
    default: return cabs(q[3] - q[4]);
    }
}

/* The current loop's operating point: the stator-frame frequency W_k [rad/s], the rotor flux psi
 * [Wb] (psi2_ref below field weakening, Lh i1d on the voltage ellipse), and how the controller's
 * references move with the measured rotor speed, g_d = d i1d* / d w_m and g_q = d i1q* / d w_m
 * [A per rad/s] (0 below field weakening and the power limit). */
struct loop_op {
    double Wk, psi, gd, gq;
};

/* The current loop's response to a rotor-speed oscillation w_R at s (docs/model.md §4), linearised
 * around the operating point o: stator-frame frequency W_k = p_p w_R0 + Lh i1q0 / (T2 psi),
 * measured speed w_m = w_R / (1 + s tau). With the PI gains sigma L1 w_c, Rs w_c each axis's loop
 * is Z i = C i* - (uncompensated voltage),
 *   Z = (sigma L1 s + Rs) (s + w_c) / s,   C = w_c (sigma L1 s + Rs) / s,   Rs = R1 + (Lh / L2)^2 R2
 * (the rotor flux held, the slip-frequency term Lh i1q / (T2 psi) times (Lh/L2) psi is the rotor
 * resistance referred: Rs, not R1). The uncompensated voltages per unit w_R:
 *   q: k_e (1 - ff H) (ideal orientation) or k_e ((1 - ff) H + (1 - H) s / (s + 1/T2)) (observer),
 *      H = 1 / (1 + s tau), k_e = p_p (Lh/L2) psi (the operating point's flux: weakened above the
 *      voltage limit, docs/model.md §4.3);
 *   d: the current-model observer runs on w_m, so its frame turns away from the rotor flux by
 *      p_p (w_m - w_R) / (s + 1/T2) and the flux's q component -psi times that puts
 *      D = W_k k_e (H - 1) / (s + 1/T2) into the d axis (0 with ideal orientation).
 * Decoupling from the references leaves the cross-coupling X = W_k sigma L1 of the current errors
 * (the measured currents cancel it exactly); without the feed-forward the d current's rotor flux
 * W_k (Lh^2/L2) / (1 + s T2) reaches the q axis uncancelled. In field weakening and on the power
 * limit the references follow the measured speed, i* = g H w_R (the rotor flux, T2 = 0.46 s, does
 * not follow at the mode). So, c = 1 decoupling from the references, 0 from the measured currents,
 *   Z i_d - c X i_q = R_d = C g_d H - c X g_q H - D,
 *   (c X + (1 - ff) Y) i_d + Z i_q = R_q = C g_q H + c X g_d H - e_q,
 *   i_q = (Z R_q - (c X + (1 - ff) Y) R_d) / (Z^2 + c X (c X + (1 - ff) Y)).
 * Below field weakening (g = 0) equal to the numerical linearisation of sim/model.c within 1e-4
 * without torque and 2 % at 8 kN m (terms in the slip frequency dropped), and to simulated free
 * oscillations within 0.5 % (tests/sim/sim_iq_gain.c); in field weakening to simulated ringing
 * oscillations at 25-40 m/s (tests/detect/test_fw_gain.c). */
static void loop_response(const torsio_drive *d, double complex s, const struct loop_op *o,
                          double complex *iq, double complex *id)
{
    double L2 = d->Lh + d->L2s, T2 = L2 / d->R2, psi = o->psi, Wk = o->Wk;
    double ke = d->p_p * d->Lh / L2 * psi;
    double Rs = d->R1 + (d->Lh / L2) * (d->Lh / L2) * d->R2;
    double wc = 2.0 * M_PI * d->f_bw_i;
    double sl = torsio_drive_sigma_L1(d);
    double complex H = d->tau_speed > 1e-6 ? 1.0 / (1.0 + s * d->tau_speed) : 1.0;
    double ff = d->speed_ff ? 1.0 : 0.0, c = d->decouple_measured ? 0.0 : 1.0;
    double complex Z = (sl * s + Rs) * (s + wc) / s, C = wc * (sl * s + Rs) / s;
    double complex X = Wk * sl, Y = Wk * d->Lh * d->Lh / L2 / (1.0 + s * T2);
    double complex eq, D;
    if (d->ideal_orient) {
        eq = ke * (1.0 - ff * H);
        D = 0.0;
    } else {
        eq = ke * ((1.0 - ff) * H + (1.0 - H) * s / (s + 1.0 / T2));
        D = Wk * ke * (H - 1.0) / (s + 1.0 / T2);
    }
    double complex A = c * X + (1.0 - ff) * Y;
    double complex Rd = C * o->gd * H - c * X * o->gq * H - D;
    double complex Rq = C * o->gq * H + c * X * o->gd * H - eq;
    double complex det = Z * Z + c * X * A;
    *iq = (Z * Rq - A * Rd) / det;
    *id = (Z * Rd + c * X * Rq) / det;
}

/* The references (i1d*, i1q*) at measured rotor speed w for a torque demand M: the power limit
 * M <= P_max / |w| as the simulator's demand, then the voltage ellipse (torsio_drive_fw_refs). */
static void refs_at(const torsio_drive *d, double w, double M, double *id, double *iq)
{
    double aw = fabs(w);
    if (M > 0.0 && aw > 0.0 && M > d->P_max / aw)
        M = d->P_max / aw;
    torsio_drive_fw_refs(d, w, M, id, iq, NULL);
}

/* Operating point at rotor speed w [rad/s] (mechanical) and torque demand M [N m]; the slopes of
 * the references by a central difference over +-1e-4 of the speed (the law is continuous, with
 * kinks only where a regime starts). */
static void op_at_speed(const torsio_drive *d, double w, double M, struct loop_op *o)
{
    double id, iq, L2 = d->Lh + d->L2s, T2 = L2 / d->R2;
    refs_at(d, w, M, &id, &iq);
    o->psi = d->Lh * id;
    o->Wk = d->p_p * w + (id > 0.0 ? iq / (T2 * id) : 0.0);
    double h = 1e-4 * (fabs(w) + 1.0), idp, iqp, idm, iqm;
    refs_at(d, w + h, M, &idp, &iqp);
    refs_at(d, w - h, M, &idm, &iqm);
    o->gd = (idp - idm) / (2.0 * h);
    o->gq = (iqp - iqm) / (2.0 * h);
}

/* Operating point at stator frequency f1 [Hz] and q current i1q [A]: the flux from the ellipse at
 * that i1q (torsio_drive_fw_id_at_f1) and a torque demand: the drive's full demand M_max where
 * the torque K i1d i1q is within FULL_DEMAND of what the drive gives at this speed (the power
 * limit or the ellipse's maximum-torque point, whose references follow the speed), else that
 * torque held. Held just below the maximum-torque point the ellipse root's slope has a
 * square-root singularity: the gain falls there (simulated at 40 m/s: 0.0274 A per kN m at 0.85
 * of the maximum torque, 0.0250 at 0.99, the model within 4 %), so only an i1q that is the
 * maximum-torque point's to FULL_DEMAND counts as the full demand (read as held at 0.984 it came
 * out 15 % high). */
#define FULL_DEMAND 0.998
static void op_at_f1(const torsio_drive *d, double f1_hz, double i1q, struct loop_op *o)
{
    double w, id = torsio_drive_fw_id_at_f1(d, f1_hz, i1q, &w);
    double K = 1.5 * d->p_p * d->Lh * d->Lh / (d->Lh + d->L2s);
    double M = K * id * i1q;
    if (M > 0.0 && M >= FULL_DEMAND * torsio_drive_torque_avail(d, w))
        M = d->M_max;
    op_at_speed(d, w, M, o);
    o->Wk = 2.0 * M_PI * f1_hz; /* the stator frequency given, slip included */
}

double torsio_iq_per_rotor_speed_at(const torsio_drive *d, double f, double v, double M,
                                    double *id_per)
{
    double complex iq, id;
    struct loop_op o;
    op_at_speed(d, v * d->i / d->r_w, M, &o);
    loop_response(d, I * 2.0 * M_PI * f, &o, &iq, &id);
    if (id_per)
        *id_per = cabs(id);
    return cabs(iq);
}

double torsio_iq_per_rotor_speed(const torsio_drive *d, double f)
{
    return torsio_iq_per_rotor_speed_at(d, f, 0.0, 0.0, NULL);
}

/* i1q (returned) and i1d per axle torque at the wheelset mode's eigenvalue at the loop's
 * operating point o; NaN without a wheelset mode or with a non-finite operating point. */
static double mode_current(const torsio_drive *d, const torsio_modes *m, const struct loop_op *o,
                           double *id_per_axle)
{
    if (id_per_axle)
        *id_per_axle = NAN;
    if (!d || !m || m->wheelset < 0 || !isfinite(o->Wk) || !isfinite(o->psi) || !isfinite(o->gd) ||
        !isfinite(o->gq))
        return NAN;
    const torsio_mode *ws = &m->mode[m->wheelset];
    double complex iq, id;
    loop_response(d, ws->sigma + I * 2.0 * M_PI * ws->freq, o, &iq, &id);
    if (id_per_axle)
        *id_per_axle = m->rotor_per_axle * cabs(id);
    return m->rotor_per_axle * cabs(iq);
}

double torsio_modes_current_at(const torsio_drive *d, const torsio_modes *m, double v, double M,
                               double *id_per_axle)
{
    struct loop_op o = {NAN, NAN, NAN, NAN};
    if (d && isfinite(v) && isfinite(M))
        op_at_speed(d, v * d->i / d->r_w, M, &o);
    return mode_current(d, m, &o, id_per_axle);
}

double torsio_modes_current_at_f1_iq(const torsio_drive *d, const torsio_modes *m, double f1_hz,
                                     double i1q, double *id_per_axle)
{
    struct loop_op o = {NAN, NAN, NAN, NAN};
    if (d && isfinite(f1_hz) && isfinite(i1q))
        op_at_f1(d, fabs(f1_hz), f1_hz < 0.0 ? -i1q : i1q, &o);
    return mode_current(d, m, &o, id_per_axle);
}

double torsio_modes_current_at_f1(const torsio_drive *d, const torsio_modes *m, double f1_hz,
                                  double *id_per_axle)
{
    return torsio_modes_current_at_f1_iq(d, m, f1_hz, 0.0, id_per_axle);
}

/* Grid of the envelope scan: rotor speeds and torque levels per speed. The least sits where the
 * gain falls steepest, mostly at the top of the held demands (share x the ellipse's maximum,
 * which the levels include exactly); between speeds it is resolved to a few per cent. */
#define ENV_NW 160
#define ENV_NM 24
double torsio_modes_least_current(const torsio_drive *d, const torsio_modes *m, double v_top,
                                  double share, double *f1_at, double *i1q_at)
{
    if (f1_at)
        *f1_at = NAN;
    if (i1q_at)
        *i1q_at = NAN;
    if (!d || !m || m->wheelset < 0)
        return NAN;
    if (!(v_top > 0.0) || !isfinite(v_top))
        v_top = torsio_drive_top_speed(d);
    if (!(share > 0.0 && share <= 1.0))
        share = TORSIO_ENV_SHARE;
    if (!isfinite(v_top))
        return NAN;
    double w_top = (v_top + d->fw_slip_allow) * d->i / d->r_w, best = HUGE_VAL;
    for (int j = 0; j <= ENV_NW; j++) {
        double w = w_top * j / ENV_NW, aw = w > 0.0 ? w : 1e-9;
        double Mv = torsio_drive_fw_max_torque(d, w); /* the ellipse's most */
        double Mlim = d->P_max / aw < d->M_max ? d->P_max / aw : d->M_max;
        double Mtop = Mlim < share * Mv ? Mlim : share * Mv;
        /* levels 0 .. Mtop held; then the full demand where the drive sits on its power limit or
         * torque limit outside the band, or at the maximum-torque point above it */
        for (int k = 0; k <= ENV_NM + 1; k++) {
            double M = k <= ENV_NM ? Mtop * k / ENV_NM : d->M_max;
            if (k > ENV_NM && Mlim > share * Mv && Mlim < Mv)
                continue; /* full demand inside the band below the maximum-torque point */
            struct loop_op o;
            op_at_speed(d, w, M, &o);
            double g = mode_current(d, m, &o, NULL);
            if (isfinite(g) && g < best) {
                double iq;
                refs_at(d, w, M, NULL, &iq);
                best = g;
                if (f1_at)
                    *f1_at = o.Wk / (2.0 * M_PI);
                if (i1q_at)
                    *i1q_at = iq;
            }
        }
    }
    return isfinite(best) ? best : NAN;
}

int torsio_modes_compute(const torsio_drive *d, const torsio_op *op_in, torsio_modes *out,
                         char *msg, size_t msg_len)
{
    torsio_op op_free;
    const torsio_op *op = op_in;
    if (!op) {
        torsio_op_free(&op_free);
        op = &op_free;
    }
    if (!d || !out) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "NULL argument");
        return -1;
    }
    memset(out, 0, sizeof *out);
    out->wheelset = -1;
    double dw[2];
    torsio_op_damping(d, op, dw);
    if (!isfinite(dw[0]) || !isfinite(dw[1])) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "contact damping is not finite");
        return -1;
    }
    out->d_w[0] = dw[0];
    out->d_w[1] = dw[1];

    double M[NQ * NQ], C[NQ * NQ], K[NQ * NQ];
    mck(d, dw, M, C, K);
    int ne = op->electrical ? 3 : 0;
    int n = 2 * NQ + ne;
    double A[NX_MAX * NX_MAX];
    memset(A, 0, sizeof A);
    /* x = (q, q', [w_meas, z1, z2]) ; q'' = -M^-1 (K q + C q') + e_R M^-1 k i1q */
    for (int r = 0; r < NQ; r++) {
        A[r * n + NQ + r] = 1.0;
        double m = M[r * NQ + r];
        for (int c = 0; c < NQ; c++) {
            A[(NQ + r) * n + c] = -K[r * NQ + c] / m;
            A[(NQ + r) * n + NQ + c] = -C[r * NQ + c] / m;
        }
    }
    if (ne) {
        int wm = 2 * NQ, z1 = wm + 1, z2 = wm + 2, wR = NQ + TORSIO_DOF_R;
        double ke = d->p_p * d->Lh / (d->Lh + d->L2s) * d->psi2_ref;
        double kt = torsio_drive_torque_const(d);
        double sl = torsio_drive_sigma_L1(d);
        double a = d->R1 / sl, wc = 2.0 * M_PI * d->f_bw_i;
        if (d->speed_ff && d->tau_speed > 0.0) {
            A[wm * n + wR] = 1.0 / d->tau_speed;
            A[wm * n + wm] = -1.0 / d->tau_speed;
        } else {
            A[wm * n + wm] = -1.0; /* decoupled: measured speed unused */
        }
        /* e = ke (w_R - w_meas) with feed-forward, ke w_R without; a zero lag cancels it. */
        double e_R = d->speed_ff ? (d->tau_speed > 0.0 ? ke : 0.0) : ke;
        double e_m = d->speed_ff && d->tau_speed > 0.0 ? -ke : 0.0;
        A[z1 * n + z1] = -a;
        A[z1 * n + wR] += e_R / sl;
        A[z1 * n + wm] += e_m / sl;
        A[z2 * n + z1] = wc;
        A[z2 * n + z2] = -wc;
        /* i1q = -(z1 - z2); rotor torque k i1q */
        A[wR * n + z1] += -kt / d->J_R;
        A[wR * n + z2] += kt / d->J_R;
    }

    double wr[NX_MAX], wi[NX_MAX], vr[NX_MAX * NX_MAX], vl[1];
    lapack_int info = LAPACKE_dgeev(LAPACK_ROW_MAJOR, 'N', 'V', n, A, n, wr, wi, vl, 1, vr, n);
    if (info != 0) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "LAPACKE_dgeev failed (info %d)", (int)info);
        return -1;
    }
    /* Collect oscillatory modes (one of each conjugate pair) with their energy shares. */
    double scale = sqrt(d->c_S / torsio_drive_J_right(d));
    for (int k = 0; k < n && out->n < TORSIO_MODES_MAX; k++) {
        if (!(wi[k] > 1e-9 * scale))
            continue;
        double complex q[NQ];
        for (int r = 0; r < NQ; r++)
            q[r] = vr[r * n + k] + I * vr[r * n + k + 1];
        double Ee[TORSIO_NELEM], Et = 0.0;
        double cs[TORSIO_NELEM] = {d->c_G, d->c_Cr, d->c_Cl, d->c_S};
        for (int e = 0; e < TORSIO_NELEM; e++) {
            double st = strain(e, q, d->i);
            Ee[e] = 0.5 * cs[e] * st * st;
            Et += Ee[e];
        }
        /* A vibration mode stores as much strain energy as kinetic energy (Rayleigh); the rigid
         * rotation of the free chain (a double eigenvalue at 0, which dgeev may return as a
         * complex pair of tiny frequency) stores almost none: it is not a mode of the chain. */
        double Mq[NQ] = {d->J_R, d->J_G, d->J_HS, torsio_drive_J_left(d), torsio_drive_J_right(d)};
        double Ek = 0.0, lam2 = wr[k] * wr[k] + wi[k] * wi[k];
        for (int r = 0; r < NQ; r++)
            Ek += 0.5 * lam2 * Mq[r] * cabs(q[r]) * cabs(q[r]);
        if (!(Et > 0.0) || Et < 0.05 * Ek)
            continue;
        torsio_mode *m = &out->mode[out->n++];
        double mag = sqrt(wr[k] * wr[k] + wi[k] * wi[k]);
        m->freq = wi[k] / (2.0 * M_PI);
        m->sigma = wr[k];
        m->zeta = -wr[k] / mag;
        int big = 0;
        for (int r = 1; r < NQ; r++)
            if (cabs(q[r]) > cabs(q[big]))
                big = r;
        double complex ref = q[big];
        for (int r = 0; r < NQ; r++) {
            double complex z = q[r] / ref;
            m->shape_abs[r] = cabs(z);
            m->shape_arg[r] = carg(z);
        }
        for (int e = 0; e < TORSIO_NELEM; e++)
            m->energy[e] = Ee[e] / Et;
    }
    /* Ascending frequency (insertion sort on a handful). */
    for (int a = 1; a < out->n; a++) {
        torsio_mode t = out->mode[a];
        int b = a - 1;
        while (b >= 0 && out->mode[b].freq > t.freq) {
            out->mode[b + 1] = out->mode[b];
            b--;
        }
        out->mode[b + 1] = t;
    }
    /* The wheelset mode: of the modes whose largest strain-energy element is the axle, the one
     * holding the largest share in it (docs/model.md §6.1). Clear of other modes it holds most of
     * its energy there (the default drive 0.956). Where the hollow-shaft mode lies close to it,
     * the two veer (an avoided crossing, e.g. over wheel wear): the axle's energy passes from one
     * branch to the other, both hold a part, and at the crossing neither holds over 1/2; the rule
     * follows the branch holding more, so the wheelset frequency jumps from one branch to the other
     * where their axle shares are equal, and the other branch is the partner. A mode whose axle
     * is not its largest element is no wheelset mode (a chain held by the rail): -1. */
    out->wheelset = axle_mode(out, -1);
    if (out->wheelset >= 0) {
        const torsio_mode *m = &out->mode[out->wheelset];
        double w = 2.0 * M_PI * m->freq;
        /* Axle torque amplitude per unit twist amplitude includes its damping term. */
        double twist = cabs(m->shape_abs[TORSIO_DOF_WL] * cexp(I * m->shape_arg[TORSIO_DOF_WL]) -
                            m->shape_abs[TORSIO_DOF_WR] * cexp(I * m->shape_arg[TORSIO_DOF_WR]));
        double axle = twist * cabs(d->c_S + I * w * d->b_S);
        double rotor = m->shape_abs[TORSIO_DOF_R] * w;
        out->rotor_per_axle = axle > 0.0 ? rotor / axle : 0.0;
        /* the loop's response at the mode's own eigenvalue, at standstill (the detector knows no
         * speed; torsio_modes_current_at gives it at one) */
        out->iq_per_axle = torsio_modes_current_at(d, out, 0.0, 0.0, NULL);
    }
    return 0;
}

static double ws_zeta(const torsio_drive *d, int electrical, double dw)
{
    torsio_op op;
    torsio_op_free(&op);
    op.d_w[0] = op.d_w[1] = dw;
    op.electrical = electrical;
    torsio_modes m;
    if (torsio_modes_compute(d, &op, &m, NULL, 0) != 0 || m.wheelset < 0)
        return NAN;
    return m.mode[m.wheelset].zeta;
}

double torsio_modes_zero_damping(const torsio_drive *d, int electrical, double lo, double hi)
{
    double zlo = ws_zeta(d, electrical, lo), zhi = ws_zeta(d, electrical, hi);
    if (!(lo < hi) || !(zlo < 0.0) || !(zhi > 0.0))
        return NAN;
    for (int it = 0; it < 80 && hi - lo > 1e-9 * (fabs(lo) + fabs(hi) + 1.0); it++) {
        double mid = 0.5 * (lo + hi);
        double z = ws_zeta(d, electrical, mid);
        if (!isfinite(z))
            return NAN;
        if (z < 0.0)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}
