/* Slip from the stator frequency (det_internal.h): when the caller gives f1
 * (torsio_detect_set_stator_hz: the phase transform's PLL through --phases, or a drive's own
 * stator frequency), the rotor's speed is in it. f1 = p_p n_rotor + the slip frequency, and the
 * wheel's circumferential speed is 2 pi r_w / (p_p i) times p_p n_rotor, so the wheel's
 * acceleration is a = 2 pi r_w / (p_p i) df1/dt (the slip frequency follows i1q and moves by a
 * fraction of a hertz at most). A vehicle cannot accelerate faster than its motors can push its
 * lightest form, the locomotive alone at full motor torque without running resistance:
 * a_max = n_ws M_max i / (r_w m_loco) (2.9 m/s^2 for the embedded drive; with coaches it is a
 * fraction of that, and adhesion caps it at mu g). A wheel that accelerates (or, braking,
 * decelerates) faster is spinning up (sliding): slip evidence. Phase currents show this
 * directly, while the controller's i1q sag they cannot rebuild (docs/phases.md): at an adhesion
 * drop the controller's i1d rises 3-5 times more than its i1q sags, so the transform's i1q rises.
 * Measured on our own 8 kHz tune set (40 drops, /work/data/phase7): |a| over a_max for two 10 ms
 * means in a row 57-80 ms after the Level drop on every drop; before the drops (0.2 s .. drop)
 * never. */
#include "det_internal.h"

#include <math.h>

#define FSLIP_SPAN                                                                                 \
    3              /* 10 ms means the acceleration is taken over (30 ms): longer is later,
                        shorter noisier (the PLL's f1 has ~0.01 Hz of noise per mean) */
#define FSLIP_NB 2 /* means in a row over the limit (one: a glitch of f1 raises it) */
#define FSLIP_DQ                                                                                   \
    100.0 /* [A] a change of i1q over the span larger than this is a torque step (or the
             protection's ramp), not a slip's onset: the transform's i1q moves by 10-37 A within
             the first 60 ms of an adhesion drop (the controller's by 3-27 A; our 8 kHz tune set),
             a commanded step through the current loop by its full size within a few ms. At such a
             step the phase transform's f1 swings for tens of ms (its frame and load angle settle,
             below id0 / cos 15 deg the load-angle floor moves the flux estimate by up to 15 deg):
             i1q 600 -> 100 A and back in a 150 Hz loop raised a false slip through f1 */
#define FSLIP_HOLD                                                                                 \
    10 /* 10 ms means the cue stays disarmed after such a step: 100 ms, over 5 time constants
          1 / (zeta omega_n) = 16 ms of the transform's 10 Hz loop */
#define FSLIP_MARGIN                                                                               \
    1.2 /* the limit over a_max: the loop's own overshoot after a torque step moves f1 by up to
           ~10 % of a_max for a mean (lower: earlier and more such flags) */

#define FSLIP_NL                                                                                   \
    8 /* Level steps over 0..1 the least adhesion peak is sought over (on the TUNE drives' curves
         the peak creep falls monotonically with the Level, so the dry end decides; the steps
         only guard a drive whose curves do not) */

/* The least slip velocity [m/s] at which the adhesion curve of some Level peaks at train speed v:
 * min over L of s_peak(L, v) max(|v|, v_min) (docs/model.md §2: the creep is the slip velocity
 * over max(|v|, v_min)); 0 for a drive without adhesion figures (the spin-up alone, as before). */
static double least_peak_w(const torsio_drive *d, double v)
{
    double best = HUGE_VAL, vc = fmax(fabs(v), d->v_min);
    for (int l = 0; l <= FSLIP_NL; l++) {
        double sp = 0.0;
        torsio_adhesion_peak(d, (double)l / FSLIP_NL, fabs(v), &sp, NULL);
        best = fmin(best, sp * vc);
    }
    return isfinite(best) && best > 0.0 ? best : 0.0;
}

int det_fslip_now(torsio_detector *det)
{
    const int R = FSLIP_SPAN + 1;
    int i = det->fsl_i;
    det->fsl_f[i] = det->f1_hz;
    det->fsl_t[i] = det->pos;
    det->fsl_i = (i + 1) % R;
    if (det->fsl_n < R)
        det->fsl_n++;
    if (!(det->fsl_k > 0.0)) {
        const torsio_drive *d = &det->drive;
        double amax = d->n_ws * d->M_max * d->i / (d->r_w * d->m_loco);
        det->fsl_k = 2.0 * M_PI * d->r_w / (d->p_p * d->i);
        det->fsl_lim = FSLIP_MARGIN * amax;
        if (!(det->fsl_k > 0.0 && det->fsl_lim > 0.0 && isfinite(det->fsl_k * det->fsl_lim)))
            det->fsl_k = det->fsl_lim = -1.0; /* a drive without the figures: no cue */
    }
    int j = (i + 1) % R; /* the oldest of the span */
    double f0 = det->fsl_f[j], f1 = det->fsl_f[i];
    int64_t dt = det->fsl_t[i] - det->fsl_t[j];
    det->fsl_ratio = 0.0;
    if (det->fsl_n < R || !(det->fsl_k > 0.0) || !(f0 > 0.0) || !(f1 > 0.0) || dt <= 0) {
        det->fsl_cnt = 0;
        return 0;
    }
    /* i1q's change over the same span (the newest 10 ms mean and the one FSLIP_SPAN before) */
    const float q1 = det->mq[(det->m_i + SLIP_HIST - 1) % SLIP_HIST],
                q0 = det->mq[(det->m_i + SLIP_HIST - 1 - FSLIP_SPAN) % SLIP_HIST];
    if (!(fabs((double)q1 - (double)q0) <= FSLIP_DQ))
        det->fsl_hold = FSLIP_HOLD;
    else if (det->fsl_hold > 0)
        det->fsl_hold--;
    double a = det->fsl_k * (f1 - f0) * det->fs / (double)dt;
    /* Spinning up, not recovering (round 16): a torque that slips the wheel drives it away from
     * the train's speed in its own direction: motoring (i1q > 0) the wheel spins up, f1 rising;
     * braking (i1q < 0) it slides, f1 falling. The opposite acceleration under that torque is the
     * creep coming back (the adhesion returning, the protection's ramp down after the wheel has
     * peaked): the end of a slip or of a micro-slip, no evidence of one. f1 is handed over as
     * |f1| and i1q keeps its sign for either direction of rotation (the phase transform's i1q
     * reads the same for a reversed phase order), so i1q's sign alone says which way counts. */
    const int away = q1 > 0.0f ? a > 0.0 : q1 < 0.0f && a < 0.0;
    det->fsl_cnt = fabs(a) > det->fsl_lim && det->fsl_hold == 0 && away ? det->fsl_cnt + 1 : 0;
    /* A slip label is a creep past its adhesion curve's peak (docs/bench.md), not a spin-up. At
     * an adhesion drop whose new curve still carries the force the wheel spins up to its new
     * stable creep and settles, and a protection that trips at a slip velocity or an acceleration
     * (0.55-1 m/s, 2.2-5 m/s^2 on the TUNE drives) cuts the torque there, short of the peaks at
     * speed (0.036-0.097 of v on the default drive's curves: 0.7-1.9 m/s at 20 m/s). So a spin-up
     * is slip evidence once the wheel has gained, since it began (the oldest mean of its first
     * span over the limit), the least slip velocity at which any Level's curve peaks at the speed
     * it began from (the wheel's, creep neglected): from zero creep no wheel is past a peak
     * before. The creep it had before is not known from f1 and is left out: a wheel creeping near
     * its peak already (a slow Level decline, a torque rise into the limit) is flagged later than
     * its creep passes the peak, or, if its acceleration falls under the limit first, not by
     * this cue. */
    if (det->fsl_cnt == 0) {
        det->fsl_base = 0.0;
    } else if (det->fsl_cnt == 1) {
        det->fsl_base = f0;
        det->fsl_wpk = least_peak_w(&det->drive, det->fsl_k * f0);
    }
    double dw = det->fsl_base > 0.0 ? det->fsl_k * fabs(f1 - det->fsl_base) : 0.0;
    /* the slip statistic's share (threshold-normalised like the i1q cues': >= 1 over the limit
     * and past the least peak), so a slip raised from f1 carries a confidence */
    if (det->fsl_hold == 0 && away && isfinite(a))
        det->fsl_ratio =
            fmin(fabs(a) / det->fsl_lim, det->fsl_wpk > 0.0 ? dw / det->fsl_wpk : HUGE_VAL);
    return det->fsl_cnt >= FSLIP_NB && det->fsl_base > 0.0 && dw >= det->fsl_wpk;
}
