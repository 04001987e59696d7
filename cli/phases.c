/* Phase currents to i1d/i1q with a PLL on the estimated rotor-flux angle (see phases.h for the
 * method: amplitude-invariant Clarke, the current vector's angle less its angle ahead of the flux
 * at a constant magnetising current, a type-2 PLL with an atan2 phase detector as in
 * grid-synchronisation practice, and Park into the PLL's frame). */
#include "phases.h"

#include <math.h>

static double wrap_pi(double a)
{
    /* Angles here move by far less than 2 pi per sample; one correction step suffices, the loop
     * only guards against a pathological input. */
    while (a >= M_PI)
        a -= 2.0 * M_PI;
    while (a < -M_PI)
        a += 2.0 * M_PI;
    return a;
}

int torsio_phases_init(torsio_phases *p, double fs, int nphase, double id0, double pll_hz,
                       double slow_hz)
{
    if (!p || !(fs > 0.0) || !isfinite(fs) || (nphase != 2 && nphase != 3) || !(id0 >= 0.0) ||
        !isfinite(id0) || !(pll_hz >= 0.0) || !(slow_hz >= 0.0))
        return -1;
    if (pll_hz == 0.0)
        pll_hz = 2.0; /* well below the 45-75 Hz band, fast enough for slip (~10 Hz/s of f1) */
    if (slow_hz == 0.0)
        slow_hz = 1.0;
    if (pll_hz >= fs / 10.0 || slow_hz >= fs / 10.0)
        return -1;
    p->fs = fs;
    p->nphase = nphase;
    p->id0 = id0;
    double wn = 2.0 * M_PI * pll_hz, zeta = 1.0;
    p->kp = 2.0 * zeta * wn;
    p->ki = wn * wn;
    p->theta = 0.0;
    p->omega = 0.0;
    p->c_slow = 1.0 - exp(-2.0 * M_PI * slow_hz / fs);
    p->err_lp = 0.0;
    p->started = 0;
    p->prev_a = 0.0;
    return 0;
}

void torsio_phases_step(torsio_phases *p, const double *abc, double *i1d, double *i1q)
{
    double ia = abc[0], ib = abc[1], al, be;
    if (p->nphase == 3) {
        double ic = abc[2];
        al = (2.0 * ia - ib - ic) / 3.0;
        be = (ib - ic) / sqrt(3.0);
    } else {
        al = ia;
        be = (ia + 2.0 * ib) / sqrt(3.0);
    }
    double m = hypot(al, be), ang = atan2(be, al);
    /* The current vector's angle ahead of the rotor flux under field orientation with the
     * magnetising current id0: phi = atan2(iq, id0), iq = sqrt(|i|^2 - id0^2). Subtracted from
     * the vector's angle this estimates the flux angle itself, which rotates smoothly: torque
     * steps and ramps then hardly disturb the PLL, and the mechanical modulation (which moves
     * |i| and the angle together) cancels out of it, with the right id0 exactly. */
    double q2 = m * m - p->id0 * p->id0;
    double phi = atan2(q2 > 0.0 ? sqrt(q2) : 0.0, p->id0);
    double dir = p->omega < 0.0 ? -1.0 : 1.0; /* motoring: the current leads in rotation */
    double flux = wrap_pi(ang - dir * phi);
    double frame = flux; /* the flux frame this sample is projected into [rad] */

    if (p->started < 2) {
        /* Start-up: the angle of the first non-zero vector, and the frequency from the first two,
         * so the loop starts locked instead of having to pull in from 0 Hz. */
        if (m > 0.0) {
            if (p->started == 0) {
                p->started = 1;
            } else {
                p->omega = wrap_pi(ang - p->prev_a) * p->fs;
                p->started = 2;
                dir = p->omega < 0.0 ? -1.0 : 1.0;
                flux = wrap_pi(ang - dir * phi);
                frame = flux;
            }
            p->prev_a = ang;
            p->theta = wrap_pi(flux + p->omega / p->fs);
        }
    } else {
        double e = wrap_pi(flux - p->theta);
        /* The slow mean of the error is the PLL's lag when f1 sweeps; the frame is corrected by
         * it, so that a frequency ramp does not turn the frame. */
        p->err_lp += p->c_slow * (e - p->err_lp);
        frame = wrap_pi(p->theta + p->err_lp);
        p->omega += p->ki * e / p->fs;
        p->theta = wrap_pi(p->theta + (p->omega + p->kp * e) / p->fs);
    }

    /* Park into the estimated flux frame. */
    double d = wrap_pi(ang - frame);
    if (i1d)
        *i1d = m * cos(d);
    if (i1q)
        *i1q = dir * m * sin(d);
}

/* The integrator lags a frequency ramp by kp times the steady angle error; add it back. */
double torsio_phases_freq(const torsio_phases *p)
{
    return (p->omega + p->kp * p->err_lp) / (2.0 * M_PI);
}
