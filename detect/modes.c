/* Linearised drive chain and its modes (docs/model.md §6). The five inertias of docs/model.md §1 give
 * M q'' + C q' + K q = 0 in q = (phi_R, phi_G, phi_HS, phi_Wl, phi_Wr); the clutch between the
 * gear (motor side) and the hollow shaft sees phi_G / i, which puts 1/i and 1/i^2 into K and C.
 * Each wheel's contact is a damper d_W to the rail. With the electrical option, three states are
 * appended: the measured speed (first-order lag tau), and the two states of the closed current
 * loop's response to the back-EMF voltage the feed-forward leaves uncancelled,
 *   i1q / e = -s / ((sigma L1 s + R1) (s + w_c)),   e = k_e (w_R - w_meas) (or k_e w_R without
 * feed-forward), so that the motor torque k i1q feeds back on the rotor. The first-order state
 * matrix is handed to LAPACKE_dgeev. */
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

static double strain(int e, const double complex *q, double i_gear)
{
    switch (e) {
    case TORSIO_EL_GEAR: return cabs(q[0] - q[1]);
    case TORSIO_EL_CLUTCH_R: return cabs(q[1] / i_gear - q[2]);
    case TORSIO_EL_CLUTCH_L: return cabs(q[2] - q[3]);
    default: return cabs(q[3] - q[4]);
    }
}

double torsio_iq_per_rotor_speed(const torsio_drive *d, double f)
{
    double complex s = I * 2.0 * M_PI * f;
    double ke = d->p_p * d->Lh / (d->Lh + d->L2s) * d->psi2_ref;
    double wc = 2.0 * M_PI * d->f_bw_i;
    double sl = torsio_drive_sigma_L1(d);
    double complex left = d->speed_ff ? 1.0 - 1.0 / (1.0 + s * d->tau_speed) : 1.0;
    double complex g = -s / ((sl * s + d->R1) * (s + wc));
    return cabs(ke * left * g);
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
    double best = 0.5;
    for (int k = 0; k < out->n; k++)
        if (out->mode[k].energy[TORSIO_EL_AXLE] > best) {
            best = out->mode[k].energy[TORSIO_EL_AXLE];
            out->wheelset = k;
        }
    if (out->wheelset >= 0) {
        const torsio_mode *m = &out->mode[out->wheelset];
        double w = 2.0 * M_PI * m->freq;
        /* Axle torque amplitude per unit twist amplitude includes its damping term. */
        double twist = cabs(m->shape_abs[TORSIO_DOF_WL] * cexp(I * m->shape_arg[TORSIO_DOF_WL]) -
                            m->shape_abs[TORSIO_DOF_WR] * cexp(I * m->shape_arg[TORSIO_DOF_WR]));
        double axle = twist * cabs(d->c_S + I * w * d->b_S);
        double rotor = m->shape_abs[TORSIO_DOF_R] * w;
        out->rotor_per_axle = axle > 0.0 ? rotor / axle : 0.0;
        out->iq_per_axle = out->rotor_per_axle * torsio_iq_per_rotor_speed(d, m->freq);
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
