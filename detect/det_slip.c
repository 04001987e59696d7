/* Slip decision of the detector (fed every 10 ms mean of the decimated channels by det_front.c).
 *
 * Slip: a dip of the 10 ms means of i1q (or of i1q - i1q*) against the linear extrapolation of
 * its past, of the size and speed the lagging speed feed-forward produces (docs/model.md §4), not a
 * step and not a ramp; a rise of i1d; or the wheelset mode turning self-excited (that evidence is
 * set by the torsion decision, det_decide.c). */
#include "det_internal.h"

void det_decide_mean(torsio_detector *det, outbuf *o, double mq, double md)
{
    int i = det->m_i;
    det->mq[i] = (float)mq;
    det->mdd[i] = (float)md;
    det->m_i = (i + 1) % SLIP_HIST;
    det->m_n++;
    det->track.slip_stat = 0.0;
    if (det->m_n < SLIP_HIST || det->ndec < DEC_K)
        return;
    /* a gap within the window: hold the decision (the held samples are no baseline) */
    if (det->last_bad >= 0 &&
        det->pos - det->last_bad < (int64_t)(SLIP_HIST * det->mper) * det->D + det->trust_in)
        return;
    /* linear fit over the older part of the window, extrapolated to now */
    int nb = SLIP_HIST - SLIP_RECENT;
    double dq = 0.0, dd = 0.0, rq = 0.0;
    for (int c = 0; c < det->nch; c++) {
        const float *m = c == 0 ? det->mq : det->mdd;
        /* one pass: sums of y, t y, y^2 with y taken relative to the oldest mean (no
         * cancellation at 860 A), residual from the normal equations */
        double y0 = m[det->m_i], sy = 0, sty = 0, syy = 0;
        for (int k = 0, j = det->m_i; k < nb; k++) {
            double y = m[j] - y0;
            sy += y;
            sty += k * y;
            syy += y * y;
            if (++j == SLIP_HIST)
                j = 0;
        }
        const double st = 0.5 * nb * (nb - 1), stt = (nb - 1.0) * nb * (2.0 * nb - 1.0) / 6.0;
        double den = nb * stt - st * st;
        double b = (nb * sty - st * sy) / den, a = (sy - b * st) / nb;
        double res = sqrt(fmax(0.0, (syy - a * sy - b * sty) / nb));
        double pred = y0 + a + b * (SLIP_HIST - 1);
        double now = m[(det->m_i + SLIP_HIST - 1) % SLIP_HIST];
        if (c == 0) {
            dq = pred - now;
            rq = res;
        } else {
            dd = now - pred;
        }
    }
    /* shift the drop history (newest first) */
    for (int k = 15; k > 0; k--)
        det->drop_prev[k] = det->drop_prev[k - 1];
    det->drop_prev[0] = dq;
    /* [A]: docs/model.md §4 gives ~5 A and ~26 A for a slip; the adhesion drop without slip
     * (Level 1 -> 0.5 in the seed scenario) moves i1q by ~4 A and i1d by ~14 A */
    const double q_lo = 4.5, q_hi = 20.0, d_lo = 20.0;
    /* the drop must stand out of a quiet trend (8 x its rms residual: after an adhesion change
     * without slip the drive rings for a second with a few A), and with i1d given the flux-angle
     * error must show it too */
    int level_q =
        dq >= fmax(q_lo, 8.0 * rq) && dq <= q_hi && rq < 1.5 && (det->nch < 2 || dd >= 0.4 * d_lo);
    if (dq < 0.3 * q_lo)
        det->drop_ep = 0;
    int cue_q = 0;
    if (level_q) {
        det->slip_q_cnt++;
        /* From 20 to 60 ms into the drop: its rise from 10 % to 90 % must span at least two
         * 10 ms means (a commanded step through a ~150 Hz current loop settles within one; the
         * slip dip of the lagging speed feed-forward takes 20-100 ms, docs/model.md §4), and it must
         * level off (the end of a commanded ramp leaves a drop against the extrapolated trend
         * that keeps growing at the ramp's rate). */
        if (det->slip_q_cnt >= 2 && det->slip_q_cnt <= 6 && det->drop_ep == 0) {
            int j10 = 15, j90 = 15;
            for (int j = 15; j >= 0; j--) {
                if (det->drop_prev[j] < 0.1 * dq)
                    j10 = j;
                if (det->drop_prev[j] < 0.9 * dq)
                    j90 = j;
            }
            /* levelling: the last 10 ms added little, both absolutely and against the mean rate
             * of the rise (a ramp's end keeps its rate, so it never passes) */
            double inc = dq - det->drop_prev[1];
            double rate = j10 > 0 ? (dq - det->drop_prev[j10]) / j10 : dq;
            int level_off = inc < fmin(0.2 * dq, 2.0) && inc < 0.3 * rate;
            if (j10 - j90 >= 2 && level_off)
                det->drop_ep = 1;
            else if (det->slip_q_cnt == 6)
                det->drop_ep = 2;
        }
        cue_q = det->drop_ep == 1;
    } else {
        det->slip_q_cnt = 0;
    }
    int cue_d = det->nch > 1 && dd >= d_lo && dd <= 120.0;
    det->track.slip_stat = fmax(dq / q_lo, det->nch > 1 ? dd / d_lo : 0.0);
    int cue = cue_q || cue_d;
    det->slip_cue_cnt = cue ? det->slip_cue_cnt + 1 : 0;
    if (det->slip_cue_cnt == 1)
        det->slip_onset = det->pos - (int64_t)(0.05 * det->fs);
    flagstate *fs = &det->fl[TORSIO_EV_SLIP - 1];
    if ((cue_q || det->slip_cue_cnt >= 3) && det->ndec >= det->warm_dec)
        det->slip_last_evidence = det->pos;
    if (!fs->up) {
        if (det->slip_last_evidence >= 0 && det->pos - det->slip_last_evidence < det->fs * 0.02)
            det_raise(det, o, TORSIO_EV_SLIP, det->slip_onset > 0 ? det->slip_onset : det->pos,
                      0.0);
    } else if (det->pos - det->slip_last_evidence > (int64_t)(0.5 * det->fs)) {
        det_clear(det, o, TORSIO_EV_SLIP);
    }
}
