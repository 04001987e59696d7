/* torsio linearised wheelset (docs/model.md §6): the drive chain of §1 linearised around an operating
 * point, each wheel a viscous damper to the rail d = Q (dmu/ds) r_w^2 / v, the motor a torque
 * source or, as an option, a current-controlled machine whose loop lets through the back-EMF that
 * the lagging speed feed-forward does not cancel. Eigenvalues and vectors by LAPACKE (dgeev). */
#ifndef TORSIO_MODES_H
#define TORSIO_MODES_H

#include "torsio/drive.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Degrees of freedom, in this order, in mode shapes. */
enum torsio_dof {
    TORSIO_DOF_R,
    TORSIO_DOF_G,
    TORSIO_DOF_HS,
    TORSIO_DOF_WL,
    TORSIO_DOF_WR,
    TORSIO_NDOF
};

/* Elastic elements, in this order, in strain-energy shares. */
enum torsio_elem {
    TORSIO_EL_GEAR,
    TORSIO_EL_CLUTCH_R,
    TORSIO_EL_CLUTCH_L,
    TORSIO_EL_AXLE,
    TORSIO_NELEM
};

typedef struct torsio_op {
    double v0;         /* vehicle speed [m/s], used with creep */
    double level[2];   /* adhesion Level per wheel (left, right), [0, 1] */
    double creep[2];   /* creep per wheel [-] */
    int damping_given; /* 1: use d_w below and ignore level/creep */
    double d_w[2];     /* contact damping per wheel [N m s/rad], may be negative */
    int electrical;    /* 1: include the current loop and lagging feed-forward as states */
} torsio_op;

/* Free wheels (d_w = 0), torque-source motor, 10 m/s. */
void torsio_op_free(torsio_op *op);

#define TORSIO_MODES_MAX 8

typedef struct torsio_mode {
    double freq;                   /* damped frequency omega/2pi [Hz] */
    double sigma;                  /* real part of the eigenvalue [1/s] */
    double zeta;                   /* damping ratio -sigma/|lambda| [-] */
    double shape_abs[TORSIO_NDOF]; /* angle amplitudes, largest = 1, gear angle motor side */
    double shape_arg[TORSIO_NDOF]; /* phase relative to the largest [rad] */
    double energy[TORSIO_NELEM];   /* share of peak strain energy per element, sums to 1 */
} torsio_mode;

typedef struct torsio_modes {
    int n; /* oscillatory modes, ascending frequency */
    torsio_mode mode[TORSIO_MODES_MAX];
    int wheelset;  /* index of the wheelset torsional mode: of the modes whose largest
                      strain-energy element is the axle, the one with the largest axle
                      share; -1 if there is none (overdamped, held by the rail, or
                      absent); docs/model.md §6.1 */
    double d_w[2]; /* contact damping used per wheel [N m s/rad] */
    /* Transfers at the wheelset mode's frequency (0 when wheelset < 0): */
    double rotor_per_axle; /* rotor-speed amplitude per axle-torque amplitude [rad/s per N m] */
    double iq_per_axle;    /* i1q amplitude per axle-torque amplitude [A per N m], through the
                              current loop with the drive's feed-forward and speed lag at
                              standstill (no cross-coupling; torsio_modes_current_at for a speed) */
} torsio_modes;

/* Compute the modes at an operating point. Returns 0, or -1 with a message (NULL op means
 * torsio_op_free). */
int torsio_modes_compute(const torsio_drive *d, const torsio_op *op, torsio_modes *out, char *msg,
                         size_t msg_len);

/* Near an avoided crossing (docs/model.md §6.1): 1 if the wheelset mode of m holds at most 1/2
 * of its strain energy in the axle (mixed with another mode), else 0. */
int torsio_modes_mixed(const torsio_modes *m);

/* The other branch of a crossing: of the modes other than the wheelset mode whose largest
 * strain-energy element is the axle, the one with the largest axle share; -1 if none. */
int torsio_modes_partner(const torsio_modes *m);

/* Contact damping per wheel that the operating point implies [N m s/rad]. */
void torsio_op_damping(const torsio_drive *d, const torsio_op *op, double d_w[2]);

/* i1q amplitude per rotor-speed amplitude at frequency f [A per rad/s] through the closed current
 * loop (docs/model.md §4) at vehicle speed v [m/s] (wheels rolling) and motor torque demand M
 * [N m]: the back-EMF the lagged feed-forward leaves, k_e = p_p (Lh/L2) psi2 with the rotor flux
 * of the operating point (psi2_ref, or weakened on the voltage ellipse: torsio_drive_fw_refs,
 * docs/model.md §4.3), the references following the measured speed in field weakening and on the
 * power limit P_max / w, the current-model observer's frame error (d axis) and the
 * cross-coupling that decoupling from the references leaves. id_per (may be NULL) receives the
 * i1d amplitude per rotor-speed amplitude. */
double torsio_iq_per_rotor_speed_at(const torsio_drive *d, double f, double v, double M,
                                    double *id_per);

/* The same at standstill without torque (the speed-independent part: no cross-coupling, no
 * observer frame error), which torsio_modes_compute's iq_per_axle uses. */
double torsio_iq_per_rotor_speed(const torsio_drive *d, double f);

/* i1q and i1d amplitude per axle-torque amplitude [A per N m] at the wheelset mode of m (computed
 * by torsio_modes_compute for d) through the current loop at vehicle speed v [m/s] and motor
 * torque M [N m], evaluated at the mode's eigenvalue. Returns the i1q one, NaN without a wheelset
 * mode; id_per_axle (may be NULL) receives the i1d one. */
double torsio_modes_current_at(const torsio_drive *d, const torsio_modes *m, double v, double M,
                               double *id_per_axle);

/* The same at a known stator frequency f1 [Hz] (what --phases or torsio_detect_set_stator_hz
 * give a detector; it holds the speed and the slip frequency) and q current i1q [A] (the level
 * the detector measures), independent of the wheels' speed: the rotor flux is the one the
 * controller's field weakening sets at that f1 and i1q (torsio_drive_fw_id_at_f1; rated below
 * torsio_drive_fw_onset_hz), the torque demand K i1d i1q held unless it is the drive's P_max at
 * that speed. E.g. for a limit in A that stays the limit in kN m. */
double torsio_modes_current_at_f1_iq(const torsio_drive *d, const torsio_modes *m, double f1_hz,
                                     double i1q, double *id_per_axle);

/* torsio_modes_current_at_f1_iq without torque (i1q = 0): rated flux up to the no-torque onset
 * of field weakening (96 Hz for the default drive), the flux U_fw / (w_e L1) above it. Torque
 * weakens the flux further: at a given f1 this is the largest of the field-weakened gains. */
double torsio_modes_current_at_f1(const torsio_drive *d, const torsio_modes *m, double f1_hz,
                                  double *id_per_axle);

/* The least i1q per axle torque [A per N m] over the drive's operating envelope (docs/model.md
 * §4.3): rotor speeds from 0 to that of a wheel running fw_slip_allow faster than v_top [m/s]
 * (the slip the field weakening plans voltage for; v_top <= 0 or NaN: torsio_drive_top_speed,
 * the balance speed on level track), torque demands from 0 to min(M_max, P_max / w, share x the
 * ellipse's maximum torque) held, plus the full demand where the drive then sits on its power or
 * torque limit or at the ellipse's maximum-torque point. share in (0, 1] (else
 * TORSIO_ENV_SHARE): held within (share, 1) of the maximum-torque point, the references' speed
 * slope (a square-root singularity of the ellipse's root) cancels the back-EMF and the gain falls
 * toward zero (simulated: 0.0042 A per kN m at 58.5 m/s on the default drive, 0.11 x standstill):
 * a band no limit in A through i1q covers, left out and to be said. What a detector fed i1q alone,
 * which knows neither speed nor flux, should take for its limit in A. f1_at, i1q_at (may be
 * NULL) receive the stator frequency [Hz] and i1q [A] where it is least. NaN without a wheelset
 * mode. */
#define TORSIO_ENV_SHARE 0.9
double torsio_modes_least_current(const torsio_drive *d, const torsio_modes *m, double v_top,
                                  double share, double *f1_at, double *i1q_at);

/* The contact damping per wheel at which the wheelset mode's damping ratio crosses zero, found by
 * bisection in [lo, hi] (lo < hi, zeta(lo) < 0 < zeta(hi)); NaN if not bracketed. */
double torsio_modes_zero_damping(const torsio_drive *d, int electrical, double lo, double hi);

#ifdef __cplusplus
}
#endif
#endif
