/* Phase currents to i1d/i1q without the rotor-flux angle: amplitude-invariant Clarke transform,
 * a phase-locked loop on the stator current space vector, and a Park transform into the frame the
 * PLL tracks, for `torsio detect --phases`.
 *
 * A recorder that stores phase currents does not store the drive controller's flux angle, so the
 * field-oriented i1q cannot be recovered exactly. What this module computes, sample by sample:
 *
 *   1. Clarke (amplitude invariant): i_alpha = (2 ia - ib - ic) / 3, i_beta = (ib - ic) / sqrt(3);
 *      with two phases, ic = -ia - ib (no zero sequence), i.e. i_alpha = ia,
 *      i_beta = (ia + 2 ib) / sqrt(3).
 *   2. A type-2 PLL (PI loop filter, natural frequency pll_hz, damping 1) locked to the angle of the
 *      current space vector i = i_alpha + j i_beta; its phase detector is the exact angle error
 *      atan2, so it does not depend on the current's magnitude. Its frequency is the stator
 *      frequency f1. The PLL is slow (2 Hz) against the wheelset band (45-75 Hz), so it follows
 *      the fundamental and the slow torque changes but hardly the mechanical modulation.
 *   3. Park into the PLL frame, then a rotation by the slowly varying (1st order, slow_hz) mean of
 *      the remaining angle error, which removes the PLL's tracking lag when f1 sweeps. The result
 *      (x, y) has x ~ |i| and y ~ |i| times the fast angle deviation of the current vector.
 *   4. The frame rotating with the current vector is turned into an assumed rotor-flux frame with
 *      a constant magnetising current id0 (the drive's psi2_ref / Lh by default): the current
 *      vector's mean angle to the d axis is phi = atan2(sqrt(|i|_slow^2 - id0^2), id0), and
 *      i1d = x cos phi - y sin phi, i1q = x sin phi + y cos phi (y signed by the direction of
 *      rotation). With id0 = 0 this is i1q = |i|, the current magnitude.
 *
 * Under field orientation with constant flux, an i1q modulation dq changes |i| by dq iq/|i| and the
 * vector's angle by dq id/|i|^2, so step 4 gives back dq times cos(phi_true - phi): exact with the
 * right id0, and with id0 = 0 the fraction iq/|i| (0.94 for the default drive at 860 A). The slow
 * value of i1q depends on id0 directly. Motoring (i1q >= 0) is assumed: the sign of i1q cannot be
 * seen in the phase currents without the flux. */
#ifndef TORSIO_CLI_PHASES_H
#define TORSIO_CLI_PHASES_H

typedef struct torsio_phases {
    double fs;     /* sample rate [Hz] */
    int nphase;    /* 2 (ia, ib) or 3 (ia, ib, ic) */
    double id0;    /* assumed magnetising current [A], >= 0 */
    double kp, ki; /* PLL loop filter: proportional [1/s], integral [1/s^2] */
    double theta;  /* PLL angle [rad], kept in [-pi, pi) */
    double omega;  /* PLL integrator: stator angular frequency [rad/s] */
    double c_slow; /* one-pole coefficient of the slow filters, per sample [-] */
    double err_lp; /* slow mean of the angle error [rad] */
    double mag_lp; /* slow mean of |i| [A] */
    int started;   /* 0 before the first non-zero current vector, 1 after it, 2 running */
    double prev_a; /* angle of the previous vector during start-up [rad] */
    double prev_m; /* its magnitude [A] */
} torsio_phases;

/* Set up: fs [Hz] > 0, nphase 2 or 3, id0 [A] >= 0, pll_hz PLL natural frequency (0: 2 Hz),
 * slow_hz corner of the slow means (0: 1 Hz). Returns 0, or -1 if an argument is out of range. */
int torsio_phases_init(torsio_phases *p, double fs, int nphase, double id0, double pll_hz,
                       double slow_hz);

/* One sample: abc holds nphase phase currents [A]. Writes i1d and i1q [A] (either may be NULL). */
void torsio_phases_step(torsio_phases *p, const double *abc, double *i1d, double *i1q);

/* Tracked stator frequency [Hz] (negative for reverse rotation). */
double torsio_phases_freq(const torsio_phases *p);

#endif
