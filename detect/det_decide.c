/* Decisions of the detector.
 *
 * Torsion: one CUSUM per bin of the band on the log-likelihood ratio of a sinusoid of the limit
 * amplitude against the block's noise (Rician against exponential power; Page's test), with the
 * threshold h = ln(ARL0), ARL0 = (blocks per hour / false-alarm target) x bins (Lorden's bound,
 * Bonferroni over the bank). Raised when the candidate (the strongest unexplained peak in the
 * band, det_track.c) has its CUSUM over h and its amplitude over the limit for min_duration;
 * held while its amplitude averaged over min_duration stays over HYST x the limit.
 * Blocks with a gap hold every decision as it is; so do blocks hit by a broadband transient
 * (a commanded step or ramp corner), except within SLIP_CTX_S of slip evidence, where the
 * protection's ramps come with the oscillation and their energy is counted into the noise by
 * the probes.
 * Warning: the tracked damping ratio below zeta_warn on a detected resonance.
 * Slip: a dip of the 10 ms means of i1q (or of i1q - i1q*) against the linear extrapolation of
 * its past, of the size and speed the lagging speed feed-forward produces (docs/model.md §4), not a
 * step and not a ramp; a rise of i1d; or the wheelset mode turning self-excited. */
#include "det_internal.h"

/* A raised torsion flag holds while the amplitude averaged over min_duration stays above HYST x
 * the limit: lower holds through amplitude fluctuations, higher clears sooner after the fall.
 * CLEAR_BLOCKS blocks below it clear the flag (one may be a fluke of the noise). */
#define HYST         0.7
#define CLEAR_BLOCKS 3

void det_decide_block(torsio_detector *det, outbuf *o, const det_block *bk)
{
    const int M = det->M;
    flagstate *ft = &det->fl[TORSIO_EV_TORSION - 1], *fw = &det->fl[TORSIO_EV_WARNING - 1];
    if (!bk->trusted) { /* a gap: hold */
        for (int k = 0; k < 3; k++)
            if (det->fl[k].up)
                det->fl[k].detail |= TORSIO_EVD_GAP;
        return;
    }
    /* a transient (commanded torque change, step) holds the decisions, except in a slip: the
     * protection's ramps then hit most blocks while the mode rings (MODEL.md 4) */
    int slip_ctx = det->fl[TORSIO_EV_SLIP - 1].up ||
                   (det->slip_last_evidence >= 0 &&
                    det->pos - det->slip_last_evidence < (int64_t)(SLIP_CTX_S * det->fs));
    if (det->transient && !slip_ctx)
        return;
    const double pn = bk->pn;
    double lam = det->amp_lim > 0 ? det->amp_lim * det->amp_lim / pn : 16.0;
    if (lam < 4.0)
        lam = 4.0; /* at very small limits design for a clearly visible tone */
    int64_t blk = det->nblocks - 1;
    for (int b = 0; b < M; b++) {
        double x = bk->x2[b] / (bk->transient ? det_floor_at(det, bk, det->bin_f[b]) : pn);
        /* ln I0(u) <= u^2 / 4, so below x = 1 the increment is negative: a CUSUM at zero stays
         * there without evaluating it */
        double llr = det->S[b] == 0.0 && x < 1.0 ? -1.0 : -lam + det_log_i0(2.0 * sqrt(lam * x));
        double s = det->S[b] + llr;
        if (s <= 0.0) {
            s = 0.0;
            det->S_zero[b] = blk;
        }
        if (s > 4.0 * det->h_cusum)
            s = 4.0 * det->h_cusum;
        det->S[b] = s;
    }
    const int bp = bk->bp;
    const double amp = bk->amp, fpk = bp >= 0 ? bk->fpk : det->f_mode;
    double stat = bp >= 0 ? det->S[bp] / det->h_cusum : 0.0;
    det->track.torsion_stat = stat;
    /* the candidate's amplitude averaged over min_duration (a boxcar of md_blocks, at most
     * AMP_RING): it falls to the new level md_blocks after a change, whatever the size */
    {
        int nb = det->md_blocks < AMP_RING ? det->md_blocks : AMP_RING;
        det->amp_ring[det->amp_i] = amp;
        det->af_ring[det->amp_i] = bp >= 0 ? amp * fpk : 0.0;
        det->amp_i = (det->amp_i + 1) % nb;
        det->amp_sum = det->af_sum = 0.0; /* summed afresh: no rounding drift over a long run */
        for (int k = 0; k < nb; k++) {
            det->amp_sum += det->amp_ring[k];
            det->af_sum += det->af_ring[k];
        }
        det->amp_s = fmax(det->amp_sum / nb, 0.0);
        /* the frequency over the same blocks, weighted by the amplitude above the local floor
         * (a block whose peak is a transient's weighs little) */
        if (det->amp_sum > 0.0 && det->af_sum > 0.0)
            det->f_s = det->af_sum / det->amp_sum;
        else if (bp >= 0)
            det->f_s = fpk;
    }
    double lim = det_amp_limit(det, fpk);
    int detected = bp >= 0 && stat >= 1.0;
    int over = lim > 0 ? amp >= lim : 1;
    int64_t onset_s = bp >= 0 ? det->S_zero[bp] * det->H * det->D : det->pos;
    if (onset_s > det->pos)
        onset_s = det->pos;
    if (!ft->up) {
        ft->cond = detected && over ? ft->cond + 1 : 0;
        if (ft->cond >= det->md_blocks) {
            det_raise(det, o, TORSIO_EV_TORSION, onset_s, fmax(amp, det->amp_s));
            /* the frequency average starts with the blocks that raised it */
            ft->sum_a = fmax(det->amp_sum, 0.0);
            ft->sum_af = ft->sum_a > 0.0 ? fmax(det->af_sum, 0.0) : 0.0;
            ft->nblk = 0;
            ft->sum_aa = ft->sum_pn = 0.0;
        }
    } else {
        if (bp >= 0) {
            ft->sum_a += amp;
            ft->sum_af += amp * fpk;
            ft->sum_aa += amp * amp;
            ft->sum_pn += pn;
            ft->nblk++;
            if (ft->sum_a > 0.0) /* every block may have zero amplitude: then keep the last */
                ft->freq = ft->sum_af / ft->sum_a;
        }
        if (det->amp_s > ft->amp_peak)
            det_snapshot(det, ft, TORSIO_EV_TORSION, det->amp_s);
        /* damping and growth: the latest estimate while the oscillation is over the limit */
        if (bk->zeta_known && over) {
            ft->zeta = bk->zeta;
            ft->growth = bk->growth;
        }
        int keep = bp >= 0 && (lim <= 0 || det->amp_s >= HYST * lim);
        ft->off = keep ? 0 : ft->off + 1;
        if (ft->off >= CLEAR_BLOCKS)
            det_clear(det, o, TORSIO_EV_TORSION);
    }
    /* early warning: a detected resonance whose damping falls towards zero */
    {
        int warn = detected && bk->zeta_known && bk->zeta < det->zeta_warn && bk->sig > 2.0 * pn;
        if (!fw->up) {
            fw->cond = warn ? fw->cond + 1 : 0;
            if (fw->cond >= det->md_blocks + 2)
                det_raise(det, o, TORSIO_EV_WARNING, onset_s, det->amp_s);
        } else {
            if (bp >= 0) {
                fw->sum_a += amp;
                fw->sum_af += amp * fpk;
                if (fw->sum_a > 0)
                    fw->freq = fw->sum_af / fw->sum_a;
            }
            if (det->amp_s > fw->amp_peak)
                det_snapshot(det, fw, TORSIO_EV_WARNING, det->amp_s);
            if (bk->zeta_known) {
                fw->zeta = bk->zeta;
                fw->growth = bk->growth;
            }
            fw->off = (warn || (stat >= 0.5 && bk->zeta_known && bk->zeta < 2 * det->zeta_warn))
                          ? 0
                          : fw->off + 1;
            if (fw->off >= 2 * det->md_blocks + 4 &&
                fw->off * det->H >= 2.0 * det->fd) /* sticky: 2 s */
                det_clear(det, o, TORSIO_EV_WARNING);
        }
    }
    /* self-excitation is slip evidence: the mode is unstable only past the adhesion peak */
    if (detected && bk->zeta_known && bk->growth > 1.0 && det->amp_s >= 0.5 * lim &&
        det_growth_sustained(det, pn, 1.5))
        det->slip_last_evidence = det->pos;
}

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
