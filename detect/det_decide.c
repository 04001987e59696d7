/* Decisions of the detector.
 *
 * Torsion: one CUSUM per bin of the band on the log-likelihood ratio of a sinusoid of the limit
 * amplitude against the block's noise (Rician against exponential power; Page's test), with the
 * threshold h = ln(ARL0), ARL0 = (blocks per hour / false-alarm target) x bins (Lorden's bound,
 * Bonferroni over the bank). Raised when the candidate (the strongest unexplained peak in the
 * band, det_track.c) has its CUSUM over h and its amplitude over the limit for min_duration,
 * or, in a clean block, as soon as its amplitude has been over the limit for min_duration with
 * its CUSUM over h on fresh evidence (younger than a tone at the limit needs to cross); held
 * while its amplitude averaged over min_duration stays over HYST x the limit.
 * Blocks with a gap hold every decision as it is; so do blocks hit by a broadband transient
 * (a commanded step or ramp corner), except within SLIP_CTX_S of slip evidence, where the
 * protection's ramps come with the oscillation and their energy is counted into the noise by
 * the probes.
 * Warning: the tracked damping ratio below zeta_warn on a detected resonance.
 * Slip evidence from the torsion side: the wheelset mode turning self-excited (the slip decision
 * itself is det_slip.c). */
#include "det_internal.h"

/* A raised torsion flag holds while the amplitude averaged over min_duration stays above HYST x
 * the limit: lower holds through amplitude fluctuations, higher clears sooner after the fall.
 * CLEAR_BLOCKS blocks below it clear the flag (one may be a fluke of the noise). */
#define HYST         0.7
#define CLEAR_BLOCKS 3

/* D1(lam) = E[ln I0(2 sqrt(lam x))] - lam for x the power of a tone at the design SNR lam in
 * unit noise (the CUSUM's drift under a tone at the limit): lam + 1/2 - ln(4 pi lam) / 2, from
 * ln I0(u) ~ u - ln(2 pi u) / 2; within 0.5 % of a Monte Carlo mean for lam 4-64 (2.57 at 4) */
static double cusum_drift1(double lam) { return lam + 0.5 - 0.5 * log(4.0 * M_PI * lam); }

/* The warning's resonance must fluctuate: a randomly excited mode's envelope is Rayleigh
 * (spread sqrt(4 / pi - 1) = 0.52 of its mean), a growing or decaying one changes, while a
 * stationary tone of constant amplitude (an interference line, or a limit cycle already at its
 * level) has no spread once the noise's share is removed, and its lag correlation reads as zero
 * damping. ENV_CV is the detector's own "stationary" bound (det_events.c STAT_CV, det_interf.c
 * ST_CV): lower lets the noise in the spread of a line's envelope through, higher needs a
 * resonance well above the noise. */
#define ENV_CV 0.1
/* ... and ring now: its amplitude over min_duration squared at least ENV_NOW of the bin's power
 * over the damping estimate's 4 s memory. An oscillation that has ended leaves that memory
 * decaying, with a spread and a lag correlation near one, while the bin holds the noise (a
 * warning 0.5 s after a constant 3 x oscillation ended, stress6 H5); a randomly excited mode's
 * power falls below a tenth of its mean in one block of ten (exponential), and the raise needs
 * min_duration + 2 blocks in a row. Higher: fewer warnings of a real resonance in its quiet
 * spells; lower: the memory of an ended oscillation warns longer. */
#define ENV_NOW 0.1

/* the raised blocks' candidate weight in the window of FQ_HALF bins either side of bank bin c
 * (event_freq_in, below; the report's raise_window, det_events.c) */
double det_fq_window(const torsio_detector *det, int c)
{
    const int M = det->M, K = det_fq_half(det);
    double s = 0.0;
    for (int b = c - K; b <= c + K; b++)
        if (b >= 0 && b < M)
            s += det->fq_w[b];
    return s;
}

/* The torsion event's frequency. Every raised block's candidate is binned at its bank bin with
 * its excess power (amplitude squared) as weight, and every bank bin's power over the block's
 * floor (the white floor; in a transient block the transient's own spectrum, as the candidate's
 * amplitude is measured) is summed: the event's averaged spectrum. The oscillation is where the
 * candidates' weight gathers: the window of one block resolution either side (FQ_HALF = n_side
 * / 2 bins) that holds the most. Its frequency is the peak of the averaged spectrum inside that
 * window (parabolic interpolation on the log power), where the tone's power adds up while the
 * noise averages flat; without a local maximum there, the weighted mean of the candidates in
 * the window. Noise peaks that are the candidate of a block elsewhere in the band (at low SNR
 * about one block in four at 1 kHz) and the per-block interpolation error no longer pull the
 * frequency as they did in the plain amplitude-weighted mean of every block's candidate, and an
 * explained line outside the window does not enter. 0: none yet. The block is added to the
 * averaged spectrum fq_x2 (the hold's, or the clean blocks' fc_x2), and with add_w its candidate
 * to the weights, which both spectra share. */
static double event_freq_in(torsio_detector *det, const det_block *bk, double *fq_x2, int add_w)
{
    double *fq_w = det->fq_w, *fq_wf = det->fq_wf;
    const int M = det->M, K = det_fq_half(det);
    for (int b = 0; b < M; b++) {
        double fl = bk->sloped      ? bk->fl[b]
                    : bk->transient ? det_floor_at(det, bk, det->bin_f[b])
                                    : bk->pn;
        fq_x2[b] += fmax(bk->x2[b] - fl, 0.0) + bk->pn;
    }
    if (add_w && bk->bp >= 0) {
        double w = bk->amp * bk->amp;
        fq_w[bk->bp] += w;
        fq_wf[bk->bp] += w * bk->fpk;
    }
    int bc = -1;
    double best = 0.0;
    for (int c = 0; c < M; c++) {
        double s = det_fq_window(det, c);
        if (s > best) {
            best = s;
            bc = c;
        }
    }
    if (bc < 0)
        return 0.0;
    const double *a = fq_x2;
    int bb = -1;
    for (int b = bc - K; b <= bc + K; b++)
        if (b >= det->b_lo && b <= det->b_hi && a[b] >= a[b - 1] && a[b] > a[b + 1] &&
            (bb < 0 || a[b] > a[bb]))
            bb = b;
    if (bb >= 0) {
        double la = log(a[bb - 1]), lb = log(a[bb]), lc = log(a[bb + 1]);
        double den = la - 2.0 * lb + lc;
        double dl = den < 0.0 ? clampd(0.5 * (la - lc) / den, -0.5, 0.5) : 0.0;
        return det->bin_f[bb] + dl * det->bin_df;
    }
    double sf = 0.0;
    for (int b = bc - K; b <= bc + K; b++)
        if (b >= 0 && b < M)
            sf += fq_wf[b];
    return sf / best;
}

/* The event's frequency from the phase advance over one hop (round 14): a tone at f turns every
 * bin's block value by 2 pi f H / fd per hop, whatever the bin, so the products of consecutive
 * blocks' values, summed over the bins within one bin of the spectral estimate f0 (where the
 * tone's power is), turn by that angle; the ambiguity of one hop (fd / H, three resolutions) is
 * resolved by the alias nearest f0. The tone's frequency is then read from its phase over the
 * whole event, not from the shape of an averaged spectrum of short blocks (resolution fd / N:
 * 7.6 Hz for the default drive), whose peak a sloping floor or the sag's spectrum shifts. A
 * transient turns a bin by that bin's own frequency per hop (its position is fixed in time): a
 * commanded ramp's pairs pulled 52.9 Hz to 51.6 (tests/detector/amplitude.c). So the pairs
 * clear of transients first, when there are min_duration of them, then every pair (in a runaway
 * slip most blocks carry the sag), each taken only when its products turn together, |sum| >=
 * FP_COH x sum |.|: a second component holding a share e of the bins' power pulls the angle by
 * about e x its offset and lowers that ratio by about e (e = 0.1 at 5 Hz: 0.4 Hz, ratio 0.92;
 * lower FP_COH lets larger pulls through, higher falls back to f0 more often), and noise lowers
 * it as the SNR falls. A coherent phase more than half a resolution from f0 is another tone's
 * whose main lobe reaches the bins (the f1 line 7 Hz below the band's edge, d7 tune): not
 * taken either. Else f0: 0 returned. */
#define FP_COH 0.9
/* Whether the products' coherence r = |sum| / sum |.| over n pairs holds the angle: FP_COH read
 * as a bound on the angle's standard error (est18). A pair's product is the tone's phasor plus a
 * disturbance holding about 1 / r^2 - 1 of its power, so the angle of the sum of n of them errs
 * by about sqrt((1 / r^2 - 1) / (2 n)) rad; FP_COH over min_duration of pairs (the fewest an
 * event's estimate is taken from) is the error round 14 accepted, and the same error is accepted
 * over more pairs. Where the disturbance is noise it averages out of a long event's angle (ctl16
 * tune 000065: r = 0.88 over 6 clean pairs, the angle 0.17 Hz off where the averaged spectrum's
 * peak was 0.93 Hz off); a second component's or a transient's pull does not, and is still
 * bounded only by the estimate staying within half a resolution of the spectral one (tune: of
 * the labels of 0.5 s or more 53 -> 55 of 118 within 0.5 Hz, some others worse). No new
 * constant. */
static int fp_coherent(const torsio_detector *det, double r, int n)
{
    if (r >= FP_COH)
        return 1;
    const double md = det->md_blocks > 0 ? det->md_blocks : 1;
    return r > 0.0 && n > 0 && (1.0 / (r * r) - 1.0) * md <= (1.0 / (FP_COH * FP_COH) - 1.0) * n;
}

static double event_freq_pp(const torsio_detector *det, double f0)
{
    const int M = det->M;
    double u = det->bin_df > 0.0 ? (f0 - det->band_lo) / det->bin_df + 1.0 : NAN;
    if (!(u >= 0.0 && u <= M - 1.0)) /* NaN (no estimate yet) too */
        return 0.0;
    const int b0 = (int)floor(u + 0.5);
    const double fa = det->fd / det->H;
    for (int k = det->fp_nc >= det->md_blocks ? 0 : 1; k < 2; k++) {
        const float complex *z = k == 0 ? det->fp_zc : det->fp_z;
        const float *m = k == 0 ? det->fp_mc : det->fp_m;
        double complex s = 0.0;
        double sm = 0.0;
        for (int b = b0 - 1; b <= b0 + 1; b++)
            if (b >= 0 && b < M) {
                s += z[b];
                sm += m[b];
            }
        if (!(sm > 0.0 && fp_coherent(det, cabs(s) / sm, k == 0 ? det->fp_nc : det->fp_na)))
            continue;
        double f = carg(s) / (2.0 * M_PI) * fa;
        f += fa * floor((f0 - f) / fa + 0.5);
        if (fabs(f - f0) <= 0.5 * det->res)
            return f;
    }
    return 0.0;
}

/* ... over every raised block (the hold's frequency) */
static double event_freq(torsio_detector *det, const det_block *bk)
{
    return event_freq_in(det, bk, det->fq_x2, 1);
}

/* The raised event's amplitude at its own frequency f: the largest power over the floor of the
 * bank bins within one bin of f (a quarter resolution either side: the tone's peak wherever it
 * sits between two bins), as the candidate's amplitude is measured. The hold asks whether the
 * oscillation the event raised goes on, at the frequency it was raised at. The candidate is the
 * band's strongest unexplained peak, which under noise alone is the largest of the band's
 * independent resolution cells (about M / 4 of them: its mean power (H_M/4 - 1) pn over the
 * floor), so a hold on the candidate is kept by the noise whenever the limit nears it (2 A rms:
 * the band maximum's mean amplitude is about the default drive's limit itself) and, at low SNR,
 * dropped when a noise peak elsewhere outgrows the oscillation; at the event's frequency the
 * noise keeps it only as often as one cell exceeds HYST x the limit, and the oscillation counts
 * wherever the band's maximum is. */
static double event_amp(const torsio_detector *det, const det_block *bk, double f)
{
    const int M = det->M;
    double u = det->bin_df > 0.0 ? (f - det->band_lo) / det->bin_df + 1.0 : NAN;
    if (!(u >= 0.0 && u <= M - 1.0)) /* NaN (no frequency yet) too */
        return bk->amp;
    int b0 = (int)floor(u + 0.5);
    double best = 0.0;
    /* in the slip context the Hann main lobe (n_side / 2 bins, one resolution, either side), as
     * the candidate's statistic there: the mode moves with the adhesion in a slip */
    const int w = det_torsion_ctx(det) && det->n_side / 2 > 1 ? det->n_side / 2 : 1;
    for (int b = b0 - w; b <= b0 + w; b++) {
        if (b < 0 || b >= M)
            continue;
        double fl = bk->sloped      ? bk->fl[b]
                    : bk->transient ? det_floor_at(det, bk, det->bin_f[b])
                                    : bk->pn;
        best = fmax(best, bk->x2[b] - fl);
    }
    return sqrt(best);
}

/* The slip context: the slip flag up or slip evidence within SLIP_CTX_S */
int det_slip_context(const torsio_detector *det)
{
    return det->fl[TORSIO_EV_SLIP - 1].up ||
           (det->slip_last_evidence >= 0 &&
            det->pos - det->slip_last_evidence < (int64_t)(SLIP_CTX_S * det->fs));
}

/* The torsion decision's slip context: the slip context, or a fall of |i1q| the runaway cue
 * holds (det_slip.c runaway_cue, RUN_FALLEN: |i1q| fell by more than the closed loop's sag in a
 * slip, faster than the demand ramp can command it, and is not back by half the fall). Such a
 * fall is a slip's, the wheels running away or the protection cutting the torque, and the mode
 * rings in it: the decision then reads the band as in a slip (a transient block measured over
 * the transient's spectrum instead of held, the candidate's statistic over its main lobe, the
 * raise on S) before the slip path has the evidence to flag it. ctl20 tune: 29 of 30 reachable
 * torsion labels the detector missed lay outside the slip context, in slips the slip path had not
 * flagged (slip recall 0.10). The front end (sloped blocks, the line-free probes, the hinge
 * cleaning), the slip path and the interference model keep det_slip_context: with the front end
 * in it too, ctl14_quiet tune's torsion FA rose 3 -> 4 and the eval sets' by 22 (round 21). No
 * new constant. */
int det_torsion_ctx(const torsio_detector *det)
{
    return det_slip_context(det) || det->run_st == RUN_FALLEN;
}

void det_decide_block(torsio_detector *det, outbuf *o, const det_block *bk)
{
    const int M = det->M;
    flagstate *ft = &det->fl[TORSIO_EV_TORSION - 1], *fw = &det->fl[TORSIO_EV_WARNING - 1];
    /* the runaway cue's falls numbered for the event figures (det_events.c) */
    det_fall_track(det);
    if (!bk->trusted) { /* a gap: hold */
        det->fp_prev = 0;
        for (int k = 0; k < 3; k++)
            if (det->fl[k].up)
                det->fl[k].detail |= TORSIO_EVD_GAP;
        return;
    }
    /* blocks since the last one with a transient's spectrum (the event's reported figures) */
    det->since_tr = bk->transient || bk->sloped ? 0 : det->since_tr + 1;
    const int fp_prev = det->fp_prev;
    det->fp_prev = 1;
    /* a transient (commanded torque change, step) holds the decisions, except in a slip: the
     * protection's ramps then hit most blocks while the mode rings (docs/model.md §4) */
    if (det->transient && !det_torsion_ctx(det))
        return;
    const double pn = bk->pn;
    double lam = det->amp_lim > 0 ? det->amp_lim * det->amp_lim / pn : 16.0;
    if (lam < 4.0)
        lam = 4.0; /* at very small limits design for a clearly visible tone */
    int64_t blk = det->nblocks - 1;
    if (det->blk_est == 0 && det->nfft >= 2)
        det->blk_est = blk + 1;
    /* in the slip context a transient block without a candidate holds every CUSUM, as a
     * transient outside it holds every decision: the band shows the transient, not the mode */
    int hold_s = bk->transient && bk->bp < 0;
    for (int b = 0; b < M && !hold_s; b++) {
        /* a transient block's noise is the transient's spectrum: in a sloped one (the slip
         * context) each bin against the local floor the candidate's amplitude is measured over
         * (det_track.c: through the bins two resolutions either side), not the guards' power
         * law, which a component below the band (a slip's sag or stator-frequency line lighting
         * the lower guard) puts far over the band's floor: there a tone at 4-9 x the limit over
         * the local floor left the CUSUM at zero (ctl15 tune 000067; round 15). A block clean
         * of a transient (the candidate standing clear) against the white floor, as before */
        double x = bk->x2[b] / (!bk->transient ? pn
                                : bk->sloped   ? bk->fl[b]
                                               : det_floor_at(det, bk, det->bin_f[b]));
        /* ln I0(u) <= u, so for x <= lam / 4 (2 sqrt(lam x) <= lam) the increment is not
         * positive: a CUSUM at zero stays there without evaluating it (lam >= 4, so this holds
         * the old bound ln I0(u) <= u^2 / 4, x < 1, too) */
        double llr =
            det->S[b] == 0.0 && x <= 0.25 * lam ? -1.0 : -lam + det_log_i0(2.0 * sqrt(lam * x));
        double s = det->S[b] + llr;
        if (s <= 0.0) {
            s = 0.0;
            det->S_zero[b] = blk;
        }
        if (s > 4.0 * det->h_cusum)
            s = 4.0 * det->h_cusum;
        det->S[b] = s;
        /* the same test on K ln(1 + x / K): x over an estimate of K exponential bins is F
         * distributed, P(x > t) = (1 + t / K)^-K, so this statistic is exponential under the
         * null with the estimate's error in it (x itself is only for a known noise); never
         * above x, so a CUSUM at zero that skipped x stays at zero on it too */
        double sf = det->Sf[b];
        if (sf > 0.0 || x > 0.25 * lam) {
            const double K = bk->pn_dof;
            double xf = K > 0.0 ? K * log1p(x / K) : x;
            sf += -lam + det_log_i0(2.0 * sqrt(lam * xf));
            if (sf > 4.0 * det->h_cusum)
                sf = 4.0 * det->h_cusum;
        }
        if (sf <= 0.0) {
            sf = 0.0;
            det->Sf_zero[b] = blk;
        }
        det->Sf[b] = sf;
    }
    const int bp = bk->bp;
    const double amp = bk->amp, fpk = bp >= 0 ? bk->fpk : det->f_mode;
    /* the candidate's statistic; in the slip context the largest CUSUM within its Hann main
     * lobe (2 resolutions, n_side bins either side): the mode moves across bins with the
     * adhesion in a slip, every bin of the main lobe sees the same tone, and h already bounds
     * any bin of the bank crossing (Bonferroni) */
    int bs = bp;
    const int nw = det->n_side;
    if (bp >= 0 && det_torsion_ctx(det))
        for (int b = bp - nw; b <= bp + nw; b++)
            if (b >= 0 && b < M && det->S[b] > det->S[bs])
                bs = b;
    double stat = bp >= 0 ? det->S[bs] / det->h_cusum : 0.0;
    det->track.torsion_stat = stat;
    /* the candidate's amplitude averaged over min_duration (a boxcar of md_blocks, at most
     * AMP_RING): it falls to the new level md_blocks after a change, whatever the size */
    {
        int nb = det->md_blocks < AMP_RING ? det->md_blocks : AMP_RING;
        det->amp_ring[det->amp_i] = amp;
        det->ev_tr_ring[det->amp_i] = (unsigned char)(bk->transient || bk->sloped);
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
    int64_t onset_s = bp >= 0 ? det->S_zero[bs] * det->H * det->D : det->pos;
    if (onset_s > det->pos)
        onset_s = det->pos;
    /* a transient block (only reached in the slip context) whose evidence falls short: its
     * band holds the transient's spectrum, which hides the mode as much as a gap does */
    int masked = bk->transient && !(detected && over);
    det->over_run = over ? det->over_run + 1 : masked ? det->over_run : 0;
    if (!ft->up) {
        ft->cond = detected && over ? ft->cond + 1 : masked ? ft->cond : 0;
        /* the test and the amplitude side by side: once the amplitude has been over the limit
         * for min_duration, the test over its threshold raises at once if its evidence is
         * fresh: the CUSUM left zero no longer ago than a tone at the limit needs to cross
         * (Wald: h / D1(lam) blocks) or min_duration, whichever is longer, plus one block
         * length (the block filling with the oscillation). Evidence gathered more slowly
         * (in-band noise over the noise estimate, coloured noise at the band's edges: noise
         * the test's model does not have; in quiet running it crept to h over 0.6-1.4 s) still
         * needs the test over its threshold for min_duration of blocks, as before; so does a
         * block hit by a transient (in a slip the band's strongest peak over the local floor
         * is often the transient: raised at once, a slip-like sag with no oscillation was
         * flagged as torsion in the stress harness's 60 s runs). (floor9) The test here is
         * the one on the noise estimate's error (Sf), and its evidence must be gathered on a
         * whole estimate (the floor a mean of two frames): at start-up a run from the first
         * block raised outside any label in the d7 tune set. Nor within the slip context: the
         * band's noise there holds the protection's ramps (counted into the noise by the local
         * floor), which the estimate's K does not describe; raised early there, a flag came
         * 0.54 s before a torsion label in a slip (d7 tune trace 58), and the d7 tune set's
         * recall and coverage owe nothing to it */
        /* lam infinite (a block of zero noise, e.g. a constant input) makes the drift infinite
         * (inf - inf in cusum_drift1: NaN) and the crossing immediate: min_duration. The ratio
         * is compared before the cast, which a NaN or a huge value would make undefined. */
        const double cross = det->h_cusum / cusum_drift1(lam);
        int age = det->md_blocks;
        if (cross > det->md_blocks && cross < 1e6)
            age = (int)ceil(cross);
        int fresh = bp >= 0 && !bk->transient && !det_torsion_ctx(det) &&
                    det->over_run >= det->md_blocks && detected && det->Sf[bs] >= det->h_cusum &&
                    det->Sf_zero[bs] >= blk - age - det->N / det->H && det->blk_est > 0 &&
                    det->Sf_zero[bs] >= det->blk_est - 1;
        /* (round 13) Within the slip context the same side-by-side raise, on the test the
         * count above asks too (S: the floor there holds the protection's ramps, which Sf's K
         * does not describe), in a block clean of a transient: once the amplitude has been
         * over the limit for min_duration (over_run, held over masked blocks), the test over
         * h raises at once. The count asks the test over h in min_duration of blocks in a row
         * besides, which added min_duration to the test's own delay in a slip: the same
         * evidence (one CUSUM over h = ln ARL0, the amplitude over the limit for min_duration)
         * raises here a block or two sooner, and also when the run of blocks with the test
         * over h is cut short by a block whose candidate is a noise peak elsewhere. No
         * freshness bound on the evidence as the early raise's: a stale CUSUM over h in every
         * block makes the count raise in the same block anyway. d7 tune: latency median 241
         * -> 212 ms, 48 -> 49 of 74; std tune latency / oracle 3.26 -> 2.41 */
        int fresh_slip = bp >= 0 && !bk->transient && det_torsion_ctx(det) &&
                         det->over_run >= det->md_blocks && detected && det->blk_est > 0;
        if (ft->cond >= det->md_blocks || fresh || fresh_slip) {
            /* the raising blocks' frequency and candidate weight (the reported frequency:
             * det_events.c fill_event), over those without a transient of their own: a
             * transient block's candidate is the transient's spectrum over the local floor, not
             * a tone's (ctl15 tune 000070 --phases: three transient blocks at the band's edge,
             * 58 Hz, raised a 64.2 Hz label's flag; ctl18 000058 two at 54-55 Hz for 42.9),
             * as the clean blocks' averaged spectrum (freq_rep) leaves them out */
            {
                const int nr = det->md_blocks < AMP_RING ? det->md_blocks : AMP_RING;
                double wr = 0.0, sa = 0.0, saf = 0.0;
                for (int k = 0; k < nr; k++)
                    if (!det->ev_tr_ring[k]) {
                        wr += det->amp_ring[k] * det->amp_ring[k];
                        sa += det->amp_ring[k];
                        saf += det->af_ring[k];
                    }
                det->ev_wr = wr;
                det->ev_fr = sa > 0.0 && saf > 0.0 ? saf / sa : 0.0;
            }
            det_raise(det, o, TORSIO_EV_TORSION, onset_s, fmax(amp, det->amp_s));
            /* the frequency average starts with the blocks that raised it */
            memcpy(det->ev_ring, det->amp_ring, sizeof det->ev_ring);
            ft->sum_a = fmax(det->amp_sum, 0.0);
            ft->sum_af = ft->sum_a > 0.0 ? fmax(det->af_sum, 0.0) : 0.0;
            memset(det->fq_w, 0, sizeof det->fq_w);
            memset(det->fq_wf, 0, sizeof det->fq_wf);
            memset(det->fq_x2, 0, sizeof det->fq_x2);
            memset(det->fc_x2, 0, sizeof det->fc_x2);
            memset(det->fp_z, 0, sizeof det->fp_z);
            memset(det->fp_zc, 0, sizeof det->fp_zc);
            memset(det->fp_m, 0, sizeof det->fp_m);
            memset(det->fp_mc, 0, sizeof det->fp_mc);
            det->fp_nc = det->fp_na = 0;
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
        /* the frequency: the peak of the event's averaged spectrum (event_freq), set after the
         * snapshot, which takes the amplitude-weighted mean */
        double f_ev = event_freq(det, bk);
        if (f_ev > 0.0)
            ft->freq = f_ev;
        /* damping and growth: the latest estimate while the oscillation is over the limit */
        if (bk->zeta_known && over) {
            ft->zeta = bk->zeta;
            ft->growth = bk->growth;
        }
        /* the hold: the amplitude at the event's frequency over min_duration, against HYST x
         * the limit there */
        int nb = det->md_blocks < AMP_RING ? det->md_blocks : AMP_RING;
        double f_ev_now = ft->freq > 0.0 ? ft->freq : fpk;
        det->ev_ring[(det->amp_i + nb - 1) % nb] = event_amp(det, bk, f_ev_now);
        double ev_s = 0.0;
        for (int k = 0; k < nb; k++)
            ev_s += det->ev_ring[k];
        ev_s /= nb;
        double lim_ev = det_amp_limit(det, f_ev_now);
        int keep = bp >= 0 && (lim_ev <= 0 || ev_s >= HYST * lim_ev);
        /* the reported figures (det_events.c fill_event; round 13), beside the decision. The
         * amplitude at the event's own frequency, not the band's strongest peak anywhere (a
         * noise peak or another tone elsewhere in the band); its peak over the windows whose
         * blocks share no sample with a transient block (the N / H - 1 blocks after one still
         * hold its tail) and where the hold sees the oscillation: a transient's spectrum over
         * the local floor is not the mode's (a torque cut, the runaway's sag of i1q: d7 tune,
         * base13 1.4 x the label's peak below the voltage limit), and an event whose clean
         * windows come only after the oscillation has ended would read them. The frequency of
         * the averaged spectrum of the blocks without a transient of their own: the ramp's
         * spectrum sloping over the band pulled it towards an edge (50.2 Hz for a 52.9 Hz
         * mode, tests/detector/amplitude.c); requiring the whole window clean here lost more
         * than it gained (ctl13 tune 0.74 -> 1.11 Hz: an event's few clean blocks at its end). */
        if (!(ev_s <= ft->amp_rep)) { /* NaN: the first raised block */
            ft->amp_rep = ev_s;
            ft->ipa_rep = det_ipa_snap(det, f_ev_now);
            ft->fall_rep = det_fall_snap(det);
        }
        if (keep && det->since_tr >= det->N / det->H + nb - 1 && !(ev_s <= ft->amp_clean)) {
            ft->amp_clean = ev_s;
            ft->ipa_clean = det_ipa_snap(det, f_ev_now);
            ft->fall_clean = det_fall_snap(det);
        }
        if (det->since_tr > 0) {
            double f_cl = event_freq_in(det, bk, det->fc_x2, 0);
            if (f_cl > 0.0)
                ft->freq_rep = f_cl;
        }
        /* the phase advance over the hop to this block (event_freq_pp); the pair is clear of
         * transients when the block before shares no sample with one (N / H blocks since) */
        if (fp_prev) {
            const double complex *zc = det->zhist[(det->zhist_i + LAG - 1) % LAG];
            const double complex *zp = det->zhist[(det->zhist_i + LAG - 2) % LAG];
            const int clear = det->since_tr >= det->N / det->H + 1;
            for (int b = 0; b < M; b++) {
                double complex q = zc[b] * conj(zp[b]);
                float qm = (float)cabs(q);
                det->fp_z[b] += (float complex)q;
                det->fp_m[b] += qm;
                if (clear) {
                    det->fp_zc[b] += (float complex)q;
                    det->fp_mc[b] += qm;
                }
            }
            det->fp_nc += clear;
            det->fp_na++;
            double f0 = ft->freq_rep > 0.0 ? ft->freq_rep : ft->freq;
            double fp = event_freq_pp(det, f0);
            ft->freq_pp = fp > 0.0 ? fp : NAN;
        }
        ft->off = keep ? 0 : masked ? ft->off : ft->off + 1;
        if (ft->off >= CLEAR_BLOCKS)
            det_clear(det, o, TORSIO_EV_TORSION);
    }
    /* early warning: a detected resonance whose damping falls towards zero */
    {
        int fluct = bk->env_cv >= ENV_CV && det->amp_s * det->amp_s >= ENV_NOW * bk->env_p;
        int warn =
            detected && bk->zeta_known && bk->zeta < det->zeta_warn && bk->sig > 2.0 * pn && fluct;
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
            fw->off =
                (warn || (stat >= 0.5 && bk->zeta_known && bk->zeta < 2 * det->zeta_warn && fluct))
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
