/* Phase currents to i1d/i1q without the drive's rotor-flux angle: amplitude-invariant Clarke
 * transform, a phase-locked loop on an estimate of the flux angle, and a Park transform into the
 * frame the PLL tracks, for `torsio detect --phases`.
 *
 * A recorder that stores phase currents does not store the drive controller's flux angle, so the
 * field-oriented i1q must be reconstructed. Under field orientation with a constant magnetising
 * current id0 the current space vector i = |i| e^{j(theta_flux + phi)} leads the rotor flux by
 * phi = atan2(iq, id0), and iq = sqrt(|i|^2 - id0^2). Sample by sample:
 *
 *   1. Clarke (amplitude invariant): i_alpha = (2 ia - ib - ic) / 3, i_beta = (ib - ic) / sqrt(3);
 *      with two phases, ic = -ia - ib (no zero sequence): i_alpha = ia,
 *      i_beta = (ia + 2 ib) / sqrt(3).
 *   2. Flux angle estimate: angle(i) - phi(|i|), phi(|i|) = atan2(sqrt(|i|^2 - id0^2), id0). A
 *      torque change or a mechanical i1q modulation moves |i| and angle(i) together; with the
 *      right id0 they cancel here exactly, so the estimate rotates as smoothly as the flux does.
 *   3. A type-2 PLL (PI loop filter, natural frequency pll_hz = 2 Hz, damping 1; atan2 phase
 *      detector, exact for any magnitude) locked to that estimate, plus the slow (slow_hz = 1 Hz)
 *      mean of its error added back to its angle, which removes the PLL's lag when f1 sweeps.
 *      Its frequency is the stator frequency f1.
 *   4. Park into that frame: i1d = |i| cos(angle(i) - frame), i1q = |i| sin(angle(i) - frame)
 *      (signed by the direction of rotation).
 *
 * What the detector gets is this i1q: the slow (torque) component and the 45-75 Hz modulation of
 * the field-oriented i1q, exact with the right id0 (tests/cli/phases_test.c: modulation within
 * 0.4 % for f1 sweeping 10 -> 90 Hz, torque ramps 860 -> 100 A in 0.3 s followed within noise).
 * With id0 off by 20 % the modulation is still within 0.6 %, the slow i1q off by 2.5 %; with
 * id0 = 0, i1q = |i|, whose modulation is iq/|i| of the truth (0.94 for the default drive at
 * 860 A). Motoring (i1q >= 0) is assumed: the sign of i1q cannot be seen in the phase currents
 * without the flux. */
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
    double err_lp; /* slow mean of the PLL's angle error [rad] */
    int started;   /* 0 before the first non-zero current vector, 1 after it, 2 running */
    double prev_a; /* angle of the previous vector during start-up [rad] */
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
