/* Interference model of the detector: a tone in the band is explained (not torsion) only when
 *  - it moves in frequency as the wheelset mode cannot (the mode moves only with wear and
 *    adhesion): the strongest narrow peak near the band in the last N_FFTH wideband frames
 *    (1 s) lies on a straight line sloping faster than SWEEP_MIN_HZ_S (inverter lines at 6 f1,
 *    12 f1 follow the speed); peaks within SWEEP_TOL_HZ of the extrapolated line are explained;
 *  - it belongs to a harmonic family whose other member the wideband spectrum shows: in the dq
 *    currents f1 (phase-sensor offsets), 2 f1 (gain mismatch), 6 f1 and 12 f1 (inverter), so a
 *    line at f in the band is explained when a narrow line stands at f / 2 or 2 f too;
 *  - it sits at a frequency the config lists (supply harmonics and the like), or at k f1
 *    (k = 1, 2, 6, 12) of the stator frequency f1 the caller gives (torsio_detect_set_stator_hz).
 * Explained stationary lines (family, configured) get a canceller in the front end, so that a
 * line at one frequency never hides an oscillation at another; a peak within a fraction of a
 * block resolution of an active canceller is explained. A tone below the limit needs no
 * explanation (the decision ignores it); a lone, unexplained tone over the limit is torsion, and
 * when it stays put in frequency and amplitude for ST_FRAMES wideband frames (3 s) it is one
 * torsion event marked TORSIO_EVD_UNEXPLAINED while it lasts (stationary_lines,
 * det_interf_block), with a canceller of its own so that it hides nothing elsewhere. */
#include "det_internal.h"

#define SWEEP_MIN_HZ_S  0.7 /* slope that makes a line "moving" [Hz/s]; the mode drifts slower */
#define SWEEP_FAST_HZ_S 5.0 /* a line this fast is known as moving from three frames [Hz/s] */
#define SWEEP_HOLD_S    1.0 /* a moving line is extrapolated this long through failed fits [s] */
#define SWEEP_RES_HZ    0.6 /* rms residual of the straight line allowed [Hz] */
#define ONSET_P                                                                                    \
    0.5 /* the oldest frame of a fit holds this fraction of the newer frames' peak power: a tone
           switched on at the middle of a Hann window shows about a quarter of its power there */
#define SWEEP_TOL_HZ 4.0 /* peaks this close to the extrapolated moving line are explained */
#define FOLLOW_TOL_HZ                                                                              \
    1.5 /* ... while its peak lies this close to the extrapolation, and peaks only this close to
           it are explained then (an oscillation near a line that no fit holds stays visible) */
#define FOLLOW_SPAN_HZ                                                                             \
    (0.5 * SWEEP_MIN_HZ_S * (N_FFTH - 1) * 0.2) /* a known moving line is followed through a
    failed fit while its last N_FFTH peaks (1 s) span more than half of what the slowest moving
    line covers in that time (0.35 Hz): a tone that stopped moving is let go after SWEEP_HOLD_S */
#define PEAK_K                                                                                     \
    30.0               /* narrow line: FFT bin power over PEAK_K x the median (e^-30 by
                               chance for an exponential bin; the median is ln 2 x the mean) */
#define FAM_TOL_HZ 1.0 /* family member within this of f / 2 or 2 f [Hz] */
#define STILL_HZ   0.4 /* a family line moved less than this since the previous frame [Hz] */
#define LINE_HOLD  5   /* frames (1 s) a family line stays cancelled unconfirmed */
#define REACH_RES  4.5 /* block resolutions beyond the band a line leaks into the bank (below) */
#define LINE_SETTLE_S                                                                              \
    1.0 /* an unexplained line's canceller has settled after this [s]: its average gives the
           event's amplitude and the reference of ST_HOLD (before, every peak within a block
           resolution of a settling canceller was explained: an oscillation 4 Hz from a line
           nominated shortly before it was raised 0.5 s late) */

static double pw(fftw_complex c) { return creal(c) * creal(c) + cimag(c) * cimag(c); }
static double f1_now(const torsio_detector *det);
static const double k_f1[4] = {1.0, 2.0, 6.0, 12.0}; /* the stator-frequency family */
static void stator_still(torsio_detector *det, double med);
static int member_near(const torsio_detector *det, double f);
static int fam3_near(const torsio_detector *det, double f);
static int moved_on(const torsio_detector *det, const line_canc *l, double med);
static void fam3_add(torsio_detector *det, double r3, double r6);
static int near_band(const torsio_detector *det, double f);
static double moving_at(const torsio_detector *det, int64_t k, double *slope);
static int stator_line(const torsio_detector *det, double f, double xpk, double pn);
static int came_with(const torsio_detector *det, double f, double fm, double med);
static int torsion_up_at(const torsio_detector *det, double f);
static int flag_raised_settled(const torsio_detector *det, double f);
static int new_beside(const torsio_detector *det, double f);
static int member_stands(const torsio_detector *det, double fm);
static int st_stood(const torsio_detector *det, double f);
static int member_still(const torsio_detector *det, double fm, int cnt);

static double bin_power(const torsio_detector *det, int k)
{
    return pw(det->fout[k]) * (double)det->fginv[k];
}

/* Interpolated frequency of the FFT peak at bin k [Hz] (parabola on the log power). */
static double peak_freq(const torsio_detector *det, int k)
{
    double la = log(pw(det->fout[k - 1]) + 1e-30), lb = log(pw(det->fout[k]) + 1e-30),
           lc = log(pw(det->fout[k + 1]) + 1e-30);
    double den = la - 2 * lb + lc, dl = den < 0 ? 0.5 * (la - lc) / den : 0.0;
    return (k + clampd(dl, -0.5, 0.5)) * det->fd / det->NF;
}

/* The wideband bins covering [lo, hi] Hz, clamped to 1 .. NF/2 - 1 (a peak test reads k +- 1). */
static void bins_of(const torsio_detector *det, double lo, double hi, int *k0, int *k1)
{
    double bw = det->fd / det->NF;
    *k0 = (int)floor(lo / bw);
    *k1 = (int)ceil(hi / bw);
    if (*k0 < 1)
        *k0 = 1;
    if (*k1 > det->NF / 2 - 1)
        *k1 = det->NF / 2 - 1;
}

/* Bin k of power p is a narrow line: over PEAK_K x the median bin and a local maximum. */
static int narrow_peak(const torsio_detector *det, int k, double p, double med)
{
    return p > PEAK_K * med && p >= bin_power(det, k - 1) && p >= bin_power(det, k + 1);
}

static void line_on(torsio_detector *det, line_canc *l, double f, int fixed)
{
    memset(l, 0, sizeof *l);
    l->on = 1;
    l->fixed = fixed;
    l->f = l->f0 = f;
    l->seen = det->nfft;
}

void det_lines_reset(torsio_detector *det)
{
    memset(det->line, 0, sizeof det->line);
    /* a listed line is at the frequency listed (a supply harmonic, a sensor's own tone): the
     * canceller does not follow it (in noise its frequency estimate wanders by up to the 1 Hz
     * it may, and the line's residue then shows beside it) */
    for (int i = 0; i < det->cfg.n_lines; i++) {
        line_on(det, &det->line[i], det->cfg.lines_hz[i], 1);
        det->line[i].given = 1;
    }
}

/* The moving line extrapolated to decimated sample k [Hz]; 0 if none. */
static double sweep_at(const torsio_detector *det, int64_t k)
{
    if (!(det->sweep_hz > 0.0))
        return 0.0;
    return det->sweep_hz + det->sweep_slope * (double)(k - det->sweep_at) / det->fd;
}

/* Least-squares slope of f over t (n >= 2 points). */
static double slope_of(const double *t, const double *f, int n)
{
    double st = 0, sf = 0, stt = 0, stf = 0;
    for (int i = 0; i < n; i++) {
        st += t[i];
        sf += f[i];
        stt += t[i] * t[i];
        stf += t[i] * f[i];
    }
    return (n * stf - st * sf) / (n * stt - st * st);
}

static void moving_line(torsio_detector *det, double med)
{
    int NF = det->NF, kb = -1;
    double pb = 0.0;
    /* the strongest narrow peak near the band; while a moving line is known, the strongest one
     * near its extrapolation (a torque ramp's leakage or another tone does not break the track) */
    double fpred = sweep_at(det, det->ndec - NF / 2), bw = det->fd / NF;
    int near = 0; /* the peak is the one near the extrapolation */
    for (int pass = fpred > 0.0 ? 0 : 1; pass < 2 && kb < 0; pass++)
        for (int k = det->fft_nlo; k <= det->fft_nhi; k++) {
            if (pass == 0 && fabs(k * bw - fpred) > SWEEP_TOL_HZ)
                continue;
            double p = bin_power(det, k);
            if (p > pb && p > PEAK_K * med) {
                pb = p;
                kb = k;
                near = pass == 0;
            }
        }
    float fh = 0.0f;
    if (kb > 0 && kb < NF / 2)
        fh = (float)peak_freq(det, kb);
    det->fft_hist[det->fft_hist_i] = fh;
    det->fft_hist_p[det->fft_hist_i] = fh > 0.0f ? (float)pb : 0.0f;
    det->fft_hist_i = (det->fft_hist_i + 1) % N_FFTH;
    /* a known line is held (extrapolated) for SWEEP_HOLD_S when the fit fails */
    int hold = det->sweep_hz > 0.0 && (double)(det->ndec - det->sweep_at) / det->fd < SWEEP_HOLD_S;
    if (!hold)
        det->sweep_hz = 0.0;
    /* the last N_FFTH frames (1 s), or for a fast line the last three (0.4 s), all with a peak,
     * on a straight line */
    for (int n = N_FFTH; n >= 3; n -= N_FFTH - 3) {
        if (det->nfft + 1 < n)
            continue;
        double st = 0, sf = 0, stt = 0, stf = 0, t[N_FFTH], f[N_FFTH];
        int ok = 1;
        for (int i = 0; i < n; i++) {
            f[i] = det->fft_hist[(det->fft_hist_i + N_FFTH - n + i) % N_FFTH];
            t[i] = i * 0.5 * NF / det->fd;
            ok &= f[i] > 0.0;
            st += t[i];
            sf += f[i];
            stt += t[i] * t[i];
            stf += t[i] * f[i];
        }
        /* and, for the 1 s fit (a fast line's 3-frame fit needs 5 Hz/s, which an onset's error
         * does not make), the tone already whole in the oldest frame: its peak there holds
         * ONSET_P of the newer frames' mean power at least (a tone that starts inside a frame fills only part
         * of its window and reads off by a Hz or two there, which alone tilts the fit of a
         * stationary tone: 6 f1 + 12 f1 + an oscillation at 1 kHz, the oscillation's first
         * frame read 1 Hz high and the fit took it for a line sweeping 1 Hz/s) */
        double pm = 0.0;
        for (int i = 1; i < n; i++)
            pm += det->fft_hist_p[(det->fft_hist_i + N_FFTH - n + i) % N_FFTH];
        ok &= n < N_FFTH ||
              det->fft_hist_p[(det->fft_hist_i + N_FFTH - n) % N_FFTH] >= ONSET_P * pm / (n - 1);
        if (!ok)
            continue;
        double b = (n * stf - st * sf) / (n * stt - st * st), a = (sf - b * st) / n, res = 0;
        for (int i = 0; i < n; i++)
            res += (f[i] - a - b * t[i]) * (f[i] - a - b * t[i]);
        res = sqrt(res / n);
        double smin = n == N_FFTH ? SWEEP_MIN_HZ_S : SWEEP_FAST_HZ_S;
        /* and moving all along: the fits without the oldest and without the newest frame slope
         * the same way at half the rate at least (a tone switched on inside the oldest frame
         * reads off by a Hz or two there, which alone tilts the fit of a stationary tone) */
        double sg = b > 0.0 ? 1.0 : -1.0;
        int along = sg * slope_of(t, f, n - 1) > 0.5 * smin &&
                    sg * slope_of(t + 1, f + 1, n - 1) > 0.5 * smin;
        if (fabs(b) > smin && res < SWEEP_RES_HZ && along) {
            det->sweep_hz = a + b * t[n - 1];
            det->sweep_slope = b;
            det->sweep_at = det->ndec - NF / 2;
            det->sweep_follow = 0;
            return;
        }
    }
    /* no straight line, but the known moving line still there, near where it was extrapolated,
     * and still moving (its peaks of the last N_FFTH frames span more than FOLLOW_SPAN_HZ): the
     * speed it follows is changing (a slip, the protection's ramps, a change of effort), which a
     * straight line cannot fit; the extrapolation restarts from this frame's peak (slope kept) */
    if (det->sweep_hz > 0.0 && near && fh > 0.0f && det->nfft + 1 >= N_FFTH) {
        float lo = fh, hi = fh;
        int all = 1;
        for (int i = 0; i < N_FFTH; i++) {
            float f = det->fft_hist[i];
            all &= f > 0.0f;
            lo = f < lo ? f : lo;
            hi = f > hi ? f : hi;
        }
        if (all && hi - lo > FOLLOW_SPAN_HZ && fabs(fh - fpred) < FOLLOW_TOL_HZ) {
            /* from this frame's peak, at the slope of the last three */
            double t3[3], f3[3];
            for (int i = 0; i < 3; i++) {
                t3[i] = i * 0.5 * NF / det->fd;
                f3[i] = det->fft_hist[(det->fft_hist_i + N_FFTH - 3 + i) % N_FFTH];
            }
            det->sweep_hz = fh;
            det->sweep_slope = slope_of(t3, f3, 3);
            det->sweep_at = det->ndec - NF / 2;
            det->sweep_follow = 1;
        }
    }
}

/* Confirm the canceller at f [Hz], or start one. */
static void keep_line(torsio_detector *det, double f)
{
    line_canc *free_l = NULL, *hit = NULL;
    for (int i = 0; i < MAX_LINE; i++) {
        line_canc *l = &det->line[i];
        if (!l->on) {
            if (!free_l)
                free_l = l;
        } else if (fabs(l->f - f) < FAM_TOL_HZ) {
            hit = l;
        }
    }
    if (hit) {
        if (hit->seen != det->nfft)
            hit->nstill = fabs(hit->f - f) < STILL_HZ ? hit->nstill + 1 : 0;
        hit->seen = det->nfft;
    } else if (free_l)
        line_on(det, free_l, f, 0);
}

/* Interpolated frequency of the narrow line within FAM_TOL_HZ of f [Hz], 0 if none. */
static double member_freq(const torsio_detector *det, double f, double med)
{
    double best = 0.0, fb = 0.0;
    int k0, k1;
    bins_of(det, f - FAM_TOL_HZ, f + FAM_TOL_HZ, &k0, &k1);
    for (int k = k0; k <= k1; k++) {
        double p = bin_power(det, k);
        if (p > best && narrow_peak(det, k, p, med)) {
            best = p;
            fb = peak_freq(det, k);
        }
    }
    return fabs(fb - f) <= FAM_TOL_HZ ? fb : 0.0;
}

static void family_lines(torsio_detector *det, double med)
{
    int k0, k1;
    bins_of(det, det->band_lo - det->res, det->band_hi + det->res, &k0, &k1);
    float cand[8] = {0}, rate[8] = {0};
    int nc = 0;
    const double hop_s = 0.5 * det->NF / det->fd; /* between frames [s] */
    /* (within a slip episode, SLIP_CTX_S, a family line is not followed where its rate takes it:
     * f1 races with the wheels there, and a tone near it is taken as the mode, as by the f1
     * probes) */
    int slip_ctx = det_slip_context(det);
    double pair_p = 0.0, pair_f = 0.0, pair_r = 0.0;
    float prc[8] = {0};
    int np = 0, kr0, kr1;
    /* the pairs moving_canc may follow: as far as it cancels (near_band) */
    bins_of(det, det->band_lo - 3.0 * det->res, det->band_hi + 3.0 * det->res, &kr0, &kr1);
    for (int k = kr0; k <= kr1; k++) {
        double p = bin_power(det, k);
        if (!narrow_peak(det, k, p, med))
            continue;
        double f = peak_freq(det, k);
        if (det->sweep_hz > 0.0 && fabs(f - det->sweep_hz) < SWEEP_TOL_HZ)
            continue; /* a moving line: masked, not cancelled */
        double fm = member_freq(det, 0.5 * f, med), fp = 2.0 * fm;
        if (!(fm > 0.0)) {
            fm = member_freq(det, 2.0 * f, med);
            fp = 0.5 * fm;
        }
        /* a member at f / 3 (a supply family: 16.7 Hz with 50.1 Hz), for a line in the band
         * only (the moving pairs below are the stator family's, f / 2 and 2 f): explained from
         * the record's first frame, before the averaged spectrum (stationary_lines) could show
         * the member (round 21, ctl21 eval tune: the 50.1 Hz member of a 16.7 Hz pick-up was
         * raised at start-up and flagged for the whole record) */
        int third = 0;
        if (!(fm > 0.0) && k >= k0 && k <= k1) {
            fm = member_freq(det, f / 3.0, med);
            fp = 3.0 * fm;
            third = fm > 0.0;
            /* a supply's harmonic lies at 3 x its fundamental: within what a frame's
             * interpolated peaks read (STILL_HZ, a line's step between frames), not
             * FAM_TOL_HZ (the stator family's f / 2 read beside an oscillation); an
             * oscillation 0.9 Hz from 3 x a still 17.34 Hz line was explained from the first
             * frame (pickup_family 5). The supply's fundamental stands frame after frame, and
             * its harmonics came with it: after the record's first frame the member explains
             * the line only if the
             * previous frames' average shows it (st_stood) and the line is not newer than it
             * (came_with), and a tone a torsion flag is up on only if its member stands still
             * there (member_stands). A narrow peak at f / 3 in one frame (noise, a recording's
             * passing tone) has no business with an oscillation (stress x10_real fw42_osc3x,
             * --phases at 12.8 kHz: a 17.54 Hz peak in one frame explained a flagged 52.9 Hz
             * oscillation for 0.2 s and broke its flag; v8_osc3x: a 17.8 Hz bump beside a
             * 19.4 Hz line explained an oscillation 0.4 s old and delayed its raise 0.3 s) */
            if (third &&
                (!(fabs(f - 3.0 * fm) < STILL_HZ) ||
                 (det->st_n > 0 && (!st_stood(det, fm) || !came_with(det, 3.0 * fm, fm, med))) ||
                 (torsion_up_at(det, 3.0 * fm) && !member_stands(det, fm))))
                fm = 0.0, third = 0;
        }
        if (!(fm > 0.0) || fabs(f - fp) > FAM_TOL_HZ)
            continue;
        /* a member below the line that stands still (member_stands: a pick-up's, or f1 at a
         * steady speed) explains it only when the line came with it (came_with, new_beside),
         * and not a tone a torsion flag raised with the family evidence in view is up on
         * (flag_raised_settled): an oscillation at twice an unrelated pick-up line is no
         * harmonic of it. A moving member passes an oscillation's f / 2 only for a moment, and
         * stator_still tells the two apart (behaviour 34: with these tests on a 2 f1 line
         * drifting 0.47 Hz/s, a raise on it was never explained again) */
        if (fm < f && member_stands(det, fm) &&
            (!came_with(det, fp, fm, med) || flag_raised_settled(det, fp) || new_beside(det, fp)))
            continue;
        /* a pair that moved more than STILL_HZ since the previous frame gets no family canceller
         * (below), and the moving-line fit needs N_FFTH frames (1 s): uncancelled, a 2 A 6 f1
         * line below the worn band (48 Hz, 2.4 Hz/s) marked every block a transient in the
         * guard bins and an oscillation from the first sample was raised at 1.54 s (stress
         * x8_h4_worn start0). So the strongest such pair with a rate (the previous frame's pair
         * nearest to it within SWEEP_TOL_HZ) outside the family test's reach (band +- res) but
         * within the cancellers' (near_band) is the moving canceller's line, at that rate, until
         * the fit holds it (moving_canc). Not a pair inside the band: the frame's peak there is
         * pulled by an oscillation beside it, and the canceller on it cost one oscillation and
         * four false alarms more on std tune (those lines are explained where their rate puts
         * them, det_interf_explains_peak) */
        double dp = INFINITY, pp = 0.0;
        for (int j = 0; j < 8; j++)
            if (det->pair_prev[j] > 0.0f && fabs(det->pair_prev[j] - fp) < dp) {
                dp = fabs(det->pair_prev[j] - fp);
                pp = det->pair_prev[j];
            }
        if (np < 8 && !third)
            prc[np++] = (float)fp;
        if (!third && !(dp < STILL_HZ) && dp < SWEEP_TOL_HZ && !slip_ctx && near_band(det, fp) &&
            (k < k0 || k > k1) && p > pair_p) {
            pair_p = p;
            pair_f = fp;
            pair_r = (fp - pp) / hop_s;
        }
        if (k < k0 || k > k1)
            continue;
        /* the line stands where its member puts it (fp: the harmonics of one stator frequency
         * are exact multiples), not where this frame's peak reads: the member lies outside the
         * band, clear of the oscillation, while an oscillation within the frame's Hann main
         * lobe (+-2 bins, 5 Hz) pulls the in-band peak towards itself (f1 + 2 f1 with an
         * oscillation 5 Hz from 2 f1: the peak read 56.4 instead of 57.9 Hz, a second canceller
         * started there on the oscillation's flank and the line's own expired: the reported
         * frequency was off by 1 Hz and the flag broke); a peak further than FAM_TOL_HZ from
         * fp is not that line (a member at f / 2 within FAM_TOL_HZ puts it within 2 Hz: an
         * oscillation at the mode 1.3 Hz above 2 f1 of an f1 line in a slip was taken for the
         * 2 f1 line and cancelled); a canceller already on the line is confirmed below while
         * an oscillation beside it displaces the peak */
        /* stationary: in the previous frame too, within STILL_HZ (a line moving with the speed
         * at more than a few Hz/s never is; it is masked by the moving-line test or not at all) */
        int still = 0;
        double dmin = INFINITY, prev = 0.0;
        for (int j = 0; j < 8; j++) {
            still |= det->cand_f[j] > 0.0f && fabs(det->cand_f[j] - fp) < STILL_HZ;
            if (det->cand_f[j] > 0.0f && fabs(det->cand_f[j] - fp) < dmin) {
                dmin = fabs(det->cand_f[j] - fp);
                prev = det->cand_f[j];
            }
        }
        if (nc < 8) {
            /* its rate from the previous frame's pair nearest to it, if that lies within the
             * moving-line tolerance SWEEP_TOL_HZ (a pair further away is another line); 0
             * within a slip episode (above); NaN in the record's first frame, which has no
             * previous frame: the rate is not known yet (det_interf_explains_peak). Not for a
             * pair that a later frame shows for the first time: a family line an oscillation
             * beside it had merged into one peak in the previous frame reappears there (stress
             * drive_worn 6f1_2A+12f1_1A+osc3x: 6 f1 at 62.1 Hz, the oscillation at 65.1 Hz
             * explained with it and its flag broken for 0.2 s), and a line coming into reach
             * mid-run is known to the moving-line test already */
            rate[nc] = slip_ctx              ? 0.0f
                       : dmin < SWEEP_TOL_HZ ? (float)((fp - prev) / hop_s)
                       : det->nfft == 0      ? NAN
                                             : 0.0f;
            cand[nc++] = (float)fp;
        }
        if (!still)
            continue;
        /* explained: confirm its canceller, or start one; and one on the member, when that lies
         * close enough to leak into the bank (an f1 line below the band, a 12 f1 above) */
        keep_line(det, fp);
        if (member_near(det, fm))
            keep_line(det, fm);
    }
    memcpy(det->cand_f, cand, sizeof cand);
    memcpy(det->cand_r, rate, sizeof rate);
    det->cand_at = det->ndec - det->NF / 2;
    memcpy(det->pair_prev, prc, sizeof prc);
    det->pair_hz = pair_f;
    det->pair_slope = pair_r;
    det->pair_at = det->cand_at;
    /* a family line's canceller whose member still stands where the family puts it (a narrow
     * line at f / 2 or 2 f, putting it within STILL_HZ of the canceller: a member that moves,
     * an f1 line in a slip, confirms nothing) and whose own frequency still holds a line's power (PEAK_K x the
     * median), although no local maximum lies there: an oscillation beside it has merged the
     * two into one peak of the frame (drive_worn: 2 f1 at 61.1 Hz, the oscillation at 65.1 Hz;
     * the canceller expired and the uncancelled line in the guard bin held the flag up as a
     * transient for 4 s) */
    for (int i = 0; i < MAX_LINE; i++) {
        line_canc *l = &det->line[i];
        if (!l->on || l->fixed || l->unexpl || l->seen == det->nfft)
            continue;
        int k0l, k1l;
        bins_of(det, l->f, l->f, &k0l, &k1l);
        double own = fmax(bin_power(det, k0l), bin_power(det, k1l));
        double fm = member_freq(det, 0.5 * l->f, med), fp = 2.0 * fm;
        if (!(fm > 0.0)) {
            fm = member_freq(det, 2.0 * l->f, med);
            fp = 0.5 * fm;
        }
        if (own > PEAK_K * med && fm > 0.0 && fabs(fp - l->f) < STILL_HZ) {
            l->nstill++;
            l->seen = det->nfft;
            if (member_near(det, fm)) /* and the member's own canceller (as above) */
                keep_line(det, fm);
        }
    }
    for (int i = 0; i < MAX_LINE; i++) {
        line_canc *l = &det->line[i];
        if (l->on && !l->fixed && !l->unexpl && det->nfft - l->seen > LINE_HOLD) {
            /* the family member is gone: stop cancelling (a cancelled line that is still there
             * shows again as a peak with its member, and comes back); an unexplained line's
             * canceller ends in stationary_lines. A line that moved on from its canceller as no
             * mode does (moved_on, on the previous frame's tracks of the averaged spectrum) is
             * still a line: cancelled there without an event */
            int j = slip_ctx ? -1 : moved_on(det, l, med);
            if (j >= 0) {
                line_on(det, l, det->st_f[j], 0);
                l->unexpl = -1;
            } else {
                l->on = 0;
            }
        }
    }
}

/* Unexplained stationary lines. The wideband spectrum's bin powers near the band, averaged over
 * frames with weight ST_ALPHA (time constant ST_TAU_S), against the averaged median: white
 * noise averages to its mean (an exponential bin averaged over ~2 / ST_ALPHA frames stays below
 * ST_K x its mean but for a chance of about 1e-8 per bin and frame), a stationary line keeps its
 * power, a moving one smears over the bins it crosses. A local maximum of the average over
 * ST_K x the mean noise, at the same frequency (within STILL_HZ) for ST_FRAMES frames, that
 * nothing explains (det_interf_explained: moving, family, listed, k f1, another canceller) gets
 * a canceller of its own (so that it hides nothing at another frequency) and an event while its
 * cancelled amplitude is over the limit (det_interf_block). */
#define ST_TAU_S 1.0 /* [s] averaging of the stationary-line spectrum: longer sees weaker lines */
#define ST_K     4.0 /* averaged power over this x the mean noise: a line (see above) */
#define ST_CV                                                                                      \
    0.1 /* a line's amplitude varies less than this over ST_FRAMES (noise removed), as the
           stationary mark of a long torsion flag (det_events.c STAT_CV) */
#define ST_FRAMES                                                                                  \
    12 /* frames (2.4 s) a peak of the average stays put before it is a line: longer than a
          2 s oscillation at constant amplitude (behaviour 10) and than those a slip rings up
          (none is nominated within SLIP_CTX_S of slip evidence); shorter lets fewer flags of a
          line's first seconds break up, and a line from the start is cancelled before an
          oscillation beside it at 4 s (dstress F2: with 15 frames after a 2 s warm-up the
          oscillation was never reported or 2 s late) */
#define ST_SEEN LINE_HOLD /* frames an unexplained canceller lives on without its peak */
#define ST_HOLD                                                                                    \
    0.5 /* ... or longer while its averaged amplitude keeps this fraction of what it settled at:
           a stationary line keeps its amplitude (ST_CV); a line that stopped decays in the
           canceller's average (0.5 s) below half within about 0.35 s */

/* The averaged spectrum of the frames before this one (st_pow) holds a line at f [Hz]: the
 * largest of the three bins about f (a line between two bins) over ST_K x the mean noise. A
 * line standing from the previous frame on reads over a narrow peak's PEAK_K x the median
 * there (its power itself after the record's first frame, then as it averages in); a peak
 * new in this frame reads nothing. */
static int st_stood(const torsio_detector *det, double f)
{
    int k = (int)lround(f * det->NF / det->fd);
    if (k < 1 || k > det->NF / 2 - 1)
        return 0;
    double p = fmax(det->st_pow[k], fmax(det->st_pow[k - 1], det->st_pow[k + 1]));
    return p > ST_K * det->st_med / M_LN2;
}

/* The mean frequency step per frame of an averaged-spectrum peak that has stood cnt frames with
 * its increments summed to sd (over the last ST_FRAMES at most) [Hz]. */
static double st_step(double sd, int cnt)
{
    return cnt > 1 ? sd / (double)((cnt < ST_FRAMES ? cnt : ST_FRAMES) - 1) : 0.0;
}

/* A track of the averaged spectrum stands still in amplitude: the spread of its three-bin
 * amplitude over its cnt frames (sum sa, squares saa), less what the noise in three bins adds
 * (about 3 / 2 x the mean bin power, med / ln 2), under ST_CV of its mean (an oscillation the
 * wheels ring up grows and decays; a line does not) */
static int st_steady(double sa, double saa, int cnt, double med)
{
    double am = sa / cnt, av = saa / cnt - am * am - 1.5 * med / M_LN2;
    return am > 0.0 && sqrt(fmax(av, 0.0)) < ST_CV * am;
}

/* A line moves in frequency as the wheelset mode cannot (round 20). The canceller of an
 * unexplained line, of a family line or of one just outside the band is fixed at the frequency
 * the line stood at; a phase-sensor offset line drifting slowly with the speed (0.08 Hz/s,
 * ctl20 quiet tune 000005 at 2.5 kHz; 0.34 Hz/s, ctl17 quiet tune 000009) leaves it FAM_TOL_HZ
 * behind within 7-15 s, the canceller lapses, and the line,
 * standing on in the averaged spectrum, is nominated again a hertz further on: a new
 * `unexplained` event each time (7 in 150 s). A mode at steady adhesion stays where it is; a
 * line that went on moving the same way for a hertz after it stood still is no mode. So a
 * track of the averaged spectrum that moved on from a canceller's line is that line, cancelled
 * where it is now without an event (as one just outside the band): the canceller is handed to
 * it when it lapses, or when the track would be nominated while the canceller is still on. An
 * unexplained line's event ends there, and a line that came into the band that way raises
 * none. The track (f, its increments summed over its last ST_FRAMES frames sd, cnt frames):
 * - has stood ST_FRAMES and is steady in amplitude (st_steady), as a nominated line must;
 * - lies at least FAM_TOL_HZ from the canceller (it no longer confirms it), on the side its own
 *   increments point to;
 * - moves slowly enough to stay within FAM_TOL_HZ of the canceller it is handed over the
 *   ST_FRAMES frames a line stands before it is nominated (under 0.42 Hz/s at 5 frames/s): a
 *   canceller fixed on a faster line is left behind before the line could stand again (a 2 f1
 *   line rising 0.47 Hz/s, ctl16 quiet tune 000011, raised two more flags between handovers;
 *   its family member explains it where it stands, as before);
 * - came from the canceller: back where its increments put it ST_FRAMES frames ago, it lies
 *   within FAM_TOL_HZ + STILL_HZ (a frame's scatter) of the canceller, so a stationary tone
 *   beside the line is not its continuation;
 * - is not within a slip episode (the mode moves with the adhesion there).
 * Not for a listed line (fixed) or a k f1 canceller. A lone stationary line over the limit is
 * flagged as before, and so is a drifting line's first stand in the band. No new constant or
 * state. */
static int moved_from(const line_canc *l, double f, double sd, int cnt)
{
    double d = f - l->f;
    return l->on && !l->fixed && cnt >= ST_FRAMES && d * sd > 0.0 && fabs(d) >= FAM_TOL_HZ &&
           fabs(st_step(sd, cnt)) * ST_FRAMES < FAM_TOL_HZ &&
           fabs(f - sd - l->f) <= FAM_TOL_HZ + STILL_HZ;
}

/* The steady track of the averaged spectrum (det->st_*) that canceller l's line moved on to
 * (moved_from) and no other canceller holds, -1: none */
static int moved_on(const torsio_detector *det, const line_canc *l, double med)
{
    int best = -1;
    for (int j = 0; j < 8; j++) {
        double f = det->st_f[j];
        if (!moved_from(l, f, det->st_sd[j], det->st_cnt[j]) ||
            !st_steady(det->st_sa[j], det->st_saa[j], det->st_cnt[j], med))
            continue;
        int taken = 0;
        for (int i = 0; i < MAX_LINE + N_F1; i++)
            taken |= &det->line[i] != l && det->line[i].on && fabs(det->line[i].f - f) < FAM_TOL_HZ;
        if (!taken && (best < 0 || fabs(f - l->f) < fabs(det->st_f[best] - l->f)))
            best = j;
    }
    return best;
}

/* Where the weak moving line (det->drift_hz, stationary_lines) stands at decimated sample t,
 * by its rate [Hz] */
static double drift_freq_at(const torsio_detector *det, int64_t t)
{
    return det->drift_hz + det->drift_rate * (double)(t - det->drift_at) / det->fd;
}

#define ST_NB                                                                                      \
    3 /* a family member of the averaged spectrum stands ST_K over the bins this far either side
         (a Hann line's main lobe spans +-2 bins): a line, not the hump of a transient's or a
         slip's low-frequency spectrum */

/* How long a tone near f [Hz] has stood, as the averaged spectrum (st_pow) remembers it: its
 * averaged power over the frame's own, each less the mean noise per bin (the median over ln 2)
 * and each the largest of the three bins about f (a line between two bins, a frame's peak
 * read a bin off), at most 1. With weight a = 0.2 a frame (ST_TAU_S) a tone there for n
 * frames reads 1 - (1 - a)^n: 0.2, 0.36, 0.49 after one, two, three frames. */
static double st_age(const torsio_detector *det, double f, double med)
{
    int k = (int)lround(f * det->NF / det->fd);
    if (k < 2 || k > det->NF / 2 - 2)
        return 1.0;
    double a =
        fmax(det->st_pow[k], fmax(det->st_pow[k - 1], det->st_pow[k + 1])) - det->st_med / M_LN2;
    double p =
        fmax(bin_power(det, k), fmax(bin_power(det, k - 1), bin_power(det, k + 1))) - med / M_LN2;
    return p > 0.0 ? fmin(fmax(a, 0.0) / p, 1.0) : 1.0;
}

/* The line at f came with its family member at fm below it (round 21). A pick-up's harmonics
 * come from one distortion of one source (a transformer's magnetising current, a rectifier),
 * and the stator family's from one stator current: they appear together and stand as long as
 * each other. A line whose age (st_age) is under AGE_NEW of its member's has stood at least two
 * frames (0.4 s) less than the member: a new tone beside a member that stood alone, an
 * oscillation at twice or three times an unrelated line, not the member's harmonic (base21
 * explained such an oscillation at once and missed it in 3 of 4 runs, pickup_family 2). Before
 * the average holds anything (the record's first frame) both are new. */
#define AGE_NEW                                                                                    \
    0.3 /* a tone two frames old reads 0.36: lower leaves a new tone beside a member unexplained
           longer (the raise takes one to two frames, then the flag guards it:
           flag_raised_settled); higher lets a weak old line in noise, whose frame power jumps
           2-3 x its mean now and then, lose its family for a frame and be raised */
static int came_with(const torsio_detector *det, double f, double fm, double med)
{
    if (det->st_n == 0)
        return 1;
    return st_age(det, f, med) >= AGE_NEW * st_age(det, fm, med);
}

/* A torsion flag is up on f (within a block resolution, which the bank cannot split) and was
 * raised once the averaged spectrum had settled (its first ST_TAU_S after the first frame),
 * that is with the family evidence of the averaged spectrum in view: the family explains that
 * tone no more (an oscillation whose frequency is a multiple of a line goes on as before). A
 * flag raised earlier, at start-up, was raised before the evidence could show (a pick-up from
 * the first sample, ctl21 quiet tune 000000 at 0.7 s): its tone is judged by the family. */
/* A torsion flag is up on f [Hz]: within a block resolution, which the bank cannot split. */
static int torsion_up_at(const torsio_detector *det, double f)
{
    const flagstate *fo = &det->fl[TORSIO_EV_TORSION - 1];
    return fo->up && fabs(fo->freq - f) < det->res;
}

static int flag_raised_settled(const torsio_detector *det, double f)
{
    const double hop = 0.5 * det->NF, settle = det->NF + ceil(ST_TAU_S * det->fd / hop) * hop;
    return torsion_up_at(det, f) && (double)det->fl[TORSIO_EV_TORSION - 1].start >= settle * det->D;
}

/* The member at fm [Hz] of an in-band line stands still: a track of the previous frame's
 * averaged spectrum (st_f: the band and beside it, as far as REACH_RES) within STILL_HZ of it
 * that has stood ST_FRAMES (2.4 s) and moved less than STILL_HZ over them (slower than
 * 0.18 Hz/s: a stator frequency at a steady speed, a pick-up's supply) */
static int member_stands(const torsio_detector *det, double fm)
{
    for (int j = 0; j < 8; j++)
        if (det->st_cnt[j] >= ST_FRAMES && fabs(det->st_f[j] - fm) < STILL_HZ &&
            fabs(det->st_sd[j]) < STILL_HZ)
            return 1;
    return 0;
}

/* The member at fm [Hz] of an in-band line whose track of the averaged spectrum has stood cnt
 * frames has stood still as long (within a frame: the line's track is this frame's, the
 * member's the previous frame's) and at least two frames, within STILL_HZ of fm and with a
 * mean step per frame slower than a moving line's (SWEEP_MIN_HZ_S): a supply's fundamental
 * or f1 at a steady speed, there as long as the line. A peak sliding through f / 3 or f / 2 (a
 * PLL's start-up, f1 while the train accelerates) is not. */
static int member_still(const torsio_detector *det, double fm, int cnt)
{
    const double hop_s = 0.5 * det->NF / det->fd;
    const int need = cnt - 1 < 2 ? 2 : cnt - 1 > ST_FRAMES ? ST_FRAMES : cnt - 1;
    for (int j = 0; j < 8; j++)
        if (det->st_cnt[j] >= need && fabs(det->st_f[j] - fm) < STILL_HZ &&
            fabs(st_step(det->st_sd[j], det->st_cnt[j])) < SWEEP_MIN_HZ_S * hop_s)
            return 1;
    return 0;
}

/* A line at f in the band whose member has stood ST_FRAMES (the caller's member_stands) while the
 * line's own track of the averaged spectrum (the previous frame's within FAM_TOL_HZ of f, the
 * oldest) is younger than ST_FRAMES - 1 did not come with the member, however long it has
 * been there (came_with reads only its first frames): a new tone beside a member that stood
 * alone, not its harmonic (pickup_family 2: an oscillation at twice a 29 Hz pick-up line,
 * its raise delayed past its first frames by the line beside the lower guard bin, was
 * explained after two frames and missed) */
static int new_beside(const torsio_detector *det, double f)
{
    int age = 0;
    for (int j = 0; j < 8; j++)
        if (det->st_cnt[j] > age && fabs(det->st_f[j] - f) < FAM_TOL_HZ)
            age = det->st_cnt[j];
    return age < ST_FRAMES - 1;
}

/* a family canceller (not an unexplained line's) already on within FAM_TOL_HZ of f */
static int kept_line_near(const torsio_detector *det, double f)
{
    for (int i = 0; i < MAX_LINE; i++)
        if (det->line[i].on && !det->line[i].unexpl && fabs(det->line[i].f - f) < FAM_TOL_HZ)
            return 1;
    return 0;
}

/* The family member of a line at f [Hz] that the averaged spectrum shows (st_pow): a local
 * maximum at f / k (k = 2, 3) within FAM_TOL_HZ, over ST_K x the mean noise and over ST_K x the
 * geometric mean of the bins ST_NB either side, that puts f within FAM_TOL_HZ of k x itself; its
 * frequency (0: none), and k in *kh. k = 2: the stator family (f1 and 2 f1); k = 3 a pick-up's
 * supply family (16.7 Hz and 50 Hz: the magnetising current of a transformer or a rectifier
 * carries its supply's odd harmonics). Only a member below the line, its fundamental: a
 * distortion of an oscillation puts the oscillation's own harmonics above it, never below (a
 * member at 3 f cancelled a steady oscillation 3 x over the limit from 1.5 s on: the 12-bit
 * quantiser's third harmonic of it, acceptance at 1 kHz). A weak member is not a narrow line of
 * any one frame (a 0.29 A f1 line in 1.67 A of noise at 4 kHz), but stands in the average as a
 * stationary line in the band does. */
static double st_member(const torsio_detector *det, double f, int *kh)
{
    static const double kf[2] = {0.5, 1.0 / 3.0};
    const double bw = det->fd / det->NF, pn = ST_K * det->st_med / M_LN2;
    const float *sp = det->st_pow;
    for (int i = 0; i < 2; i++) {
        int k0, k1;
        bins_of(det, kf[i] * f - FAM_TOL_HZ, kf[i] * f + FAM_TOL_HZ, &k0, &k1);
        /* only where the frame's noise floor is measured (fft_lo .. fft_hi): beyond the
         * decimation filter's cut-off the bins hold its stopband leakage scaled up by fginv
         * (std tune 000144: a 60 Hz line "explained" by a 180.6 Hz member i1q does not hold) */
        if (k0 < det->fft_lo)
            k0 = det->fft_lo;
        if (k1 > det->fft_hi)
            k1 = det->fft_hi;
        for (int k = k0 > ST_NB ? k0 : ST_NB; k <= k1 && k + ST_NB < det->NF / 2; k++) {
            /* the neighbours' level: their geometric mean, the log-linear skirt between the
             * bins ST_NB either side read at k. A transient's or a current ramp's
             * low-frequency skirt falls as a power of f (log-convex in the bin index), a decade
             * or more over 2 ST_NB bins; their arithmetic mean is then about half the larger
             * neighbour and hid a 16.7 Hz or 20 Hz member under it (ctl19 eval tune 000004, 000006). On a
             * flat floor the two means agree. */
            double p = sp[k], nb = sqrt((double)sp[k - ST_NB] * (double)sp[k + ST_NB]);
            if (!(p > pn && p > ST_K * nb && p >= sp[k - 1] && p > sp[k + 1]))
                continue;
            double la = log(sp[k - 1] + 1e-30), lb = log(p + 1e-30), lc = log(sp[k + 1] + 1e-30),
                   den = la - 2 * lb + lc;
            double fm = (k + (den < 0 ? clampd(0.5 * (la - lc) / den, -0.5, 0.5) : 0.0)) * bw;
            if (fabs(fm - kf[i] * f) <= FAM_TOL_HZ && fabs(fm / kf[i] - f) <= FAM_TOL_HZ) {
                *kh = i + 2;
                return fm;
            }
        }
    }
    return 0.0;
}

static void stationary_lines(torsio_detector *det, double med)
{
    double bw = det->fd / det->NF, hop_s = 0.5 * det->NF / det->fd;
    double a = fmin(1.0, hop_s / ST_TAU_S);
    int k0, k1, m0, m1;
    bins_of(det, det->band_lo - det->res, det->band_hi + det->res, &k0, &k1);
    /* averaged as far down as the family members of the band's lines lie (st_member: f / 3) */
    bins_of(det, (det->band_lo - det->res) / 3.0 - FAM_TOL_HZ - ST_NB * bw,
            0.5 * (det->band_hi + det->res) + FAM_TOL_HZ + ST_NB * bw, &m0, &m1);
    if (m0 > k0 - 1)
        m0 = k0 - 1;
    /* and as far as a family member beside the band is cancelled (member_near: REACH_RES block
     * resolutions), where the noise floor is measured (fft_lo .. fft_hi, as st_member): the
     * members' tracks (member_stands) */
    int r0, r1;
    bins_of(det, det->band_lo - REACH_RES * det->res, det->band_hi + REACH_RES * det->res, &r0,
            &r1);
    if (r0 < det->fft_lo)
        r0 = det->fft_lo;
    if (r0 < m0 + 1)
        r0 = m0 + 1;
    if (r1 > det->fft_hi)
        r1 = det->fft_hi;
    if (r1 > det->NF / 2 - 2)
        r1 = det->NF / 2 - 2;
    if (r1 < k1)
        r1 = k1;
    if (m1 < r1 + 1)
        m1 = r1 + 1;
    for (int k = m0; k <= m1; k++) {
        double p = bin_power(det, k);
        det->st_pow[k] =
            det->st_n == 0 ? (float)p : (float)(det->st_pow[k] + a * (p - det->st_pow[k]));
    }
    det->st_med = det->st_n == 0 ? med : det->st_med + a * (med - det->st_med);
    det->st_n++;
    float nf[8] = {0}, nsd[8] = {0};
    int ncnt[8] = {0}, nn = 0;
    double nsa[8] = {0}, nsaa[8] = {0};
    int slip_ctx = det_slip_context(det);
    double drift_p = 0.0; /* the strongest moving track of this frame (below) */
    /* the average lags a moving line: an exponential average of weight a per frame peaks where
     * the line stood (1 / a - 1) frames before the frame's centre [decimated sample] */
    const int64_t t_avg =
        det->ndec - det->NF / 2 - (int64_t)lround((1.0 / a - 1.0) * 0.5 * det->NF);
    /* the band's bins first, then those beside it (far) down to r0 and up to r1 */
    const int nk = (k1 - k0 + 1) + (k0 - r0) + (r1 - k1);
    if ((double)det->st_n * hop_s >= ST_TAU_S) /* the average has settled */
        for (int ik = 0; ik < nk && nn < 8; ik++) {
            const int k = ik <= k1 - k0             ? k0 + ik
                          : ik <= k1 - k0 + k0 - r0 ? k0 - 1 - (ik - (k1 - k0 + 1))
                                                    : k1 + 1 + (ik - (k1 - k0 + 1) - (k0 - r0));
            /* a line beside the band, beyond the edge bins' reach (far): a family member
             * below the band, followed as a track (member_stands) and tested for nothing else */
            const int far = k < k0 || k > k1;
            double p = det->st_pow[k];
            if (!(p > ST_K * det->st_med / M_LN2 && p >= det->st_pow[k - 1] &&
                  p > det->st_pow[k + 1]))
                continue;
            double la = log(det->st_pow[k - 1] + 1e-30), lb = log(p + 1e-30),
                   lc = log(det->st_pow[k + 1] + 1e-30), den = la - 2 * lb + lc;
            double f = (k + (den < 0 ? clampd(0.5 * (la - lc) / den, -0.5, 0.5) : 0.0)) * bw;
            /* outside the band (the mode never goes there) but within a block resolution of
             * it, where its Hann main lobe reaches the edge bins: cancelled without an event
             * (below) */
            int outside =
                f < det->band_lo - 0.5 * det->bin_df || f > det->band_hi + 0.5 * det->bin_df;
            /* and there now: this frame's power at the peak over the same (a line that stopped
             * lingers in the average) */
            double pnow =
                fmax(bin_power(det, k), fmax(bin_power(det, k - 1), bin_power(det, k + 1)));
            if (!(pnow > ST_K * med / M_LN2))
                continue;
            /* the tone's amplitude in this frame: the three bins hold a tone's power wherever it
             * falls between them (Hann) */
            double p3 = bin_power(det, k - 1) + bin_power(det, k) + bin_power(det, k + 1);
            double a3 = sqrt(p3);
            int cnt = 1;
            double sa = a3, saa = p3, sd = 0.0;
            /* over the last ST_FRAMES frames (an exponential window of that length once the
             * peak has stood that long): a line an f1 line crossed in its first seconds is
             * judged on how it stands now, not on the whole record's spread */
            /* (a peak of the previous frame within STILL_HZ, or else where its own motion puts
             * it now: the mean of its increments) */
            int near = 0;
            for (int j = 0; j < 8; j++)
                near |= det->st_cnt[j] > 0 && fabs(det->st_f[j] - f) < STILL_HZ;
            for (int j = 0; j < 8; j++)
                if (det->st_cnt[j] > 0 &&
                    fabs(det->st_f[j] + (near ? 0.0 : st_step(det->st_sd[j], det->st_cnt[j])) - f) <
                        STILL_HZ) {
                    double w =
                        det->st_cnt[j] >= ST_FRAMES ? (ST_FRAMES - 1.0) / det->st_cnt[j] : 1.0;
                    cnt = (det->st_cnt[j] >= ST_FRAMES ? ST_FRAMES - 1 : det->st_cnt[j]) + 1;
                    sa = w * det->st_sa[j] + a3;
                    saa = w * det->st_saa[j] + p3;
                    /* its frequency's increments over the same frames (ST_FRAMES - 1 of them:
                     * the weight sums to that once the window is full, as the amplitude's) */
                    double wd =
                        det->st_cnt[j] >= ST_FRAMES ? (ST_FRAMES - 2.0) / (ST_FRAMES - 1.0) : 1.0;
                    sd = wd * det->st_sd[j] + (f - det->st_f[j]);
                }
            /* a new peak where the weak moving line (below) stands in the average now goes on
             * as that line: a line in the noise drops out of the current frame now and then,
             * and the track would need ST_FRAMES again to show its motion */
            if (cnt == 1 && det->drift_hz > 0.0f &&
                fabs(f - drift_freq_at(det, t_avg)) < STILL_HZ) {
                cnt = ST_FRAMES;
                sa = cnt * a3;
                saa = cnt * p3;
                sd = det->drift_rate * (ST_FRAMES - 1.0) * hop_s;
            }
            nf[nn] = (float)f;
            nsa[nn] = sa;
            nsaa[nn] = saa;
            nsd[nn] = (float)sd;
            ncnt[nn++] = cnt;
            /* stationary in amplitude too: the amplitude's spread over the frames, less what
             * the noise in three bins adds (about 3 / 2 x the mean bin power), under ST_CV of
             * its mean (an oscillation the wheels ring up grows and decays; a line does not) */
            int steady = st_steady(sa, saa, cnt, med);
            /* an unexplained canceller already on it: confirmed */
            int mine = 0;
            for (int i = 0; i < MAX_LINE; i++) {
                line_canc *l = &det->line[i];
                if (l->on && l->unexpl && fabs(l->f - f) < FAM_TOL_HZ) {
                    l->seen = det->nfft;
                    mine = 1;
                }
            }
            /* a steady tone whose frequency moved over its ST_FRAMES frames faster than the
             * mode can (SWEEP_MIN_HZ_S: the mode moves only with wear and adhesion) is a line
             * moving with the speed, not a stationary one: the f1 line of a phase sensor's
             * offset as the train accelerates slowly, too weak in one frame for the moving-line
             * fit (0.3 A in 2.7 A of noise, f1 rising 0.93 Hz/s: ctl15 quiet tune 000001, five
             * unexplained torsion events at 59-69 Hz). The frame's peak passes from frame to
             * frame within STILL_HZ (2 Hz/s), so the track alone does not tell. It is explained
             * where its rate puts it (det_interf_explains_peak) */
            double rate = cnt >= ST_FRAMES ? sd / ((ST_FRAMES - 1.0) * hop_s) : 0.0;
            int drifting = steady && !slip_ctx && fabs(rate) > SWEEP_MIN_HZ_S;
            /* a track beside the band is followed (member_stands reads it) but gets no test
             * of its own */
            if (far)
                continue;
            if (drifting && !mine && a3 * a3 > drift_p) {
                drift_p = a3 * a3;
                det->drift_at = t_avg;
                /* its amplitude [A]: a Hann frame's three bins hold 3 / 32 (A NF)^2 of a tone */
                det->drift_amp = (float)(a3 * sqrt(32.0 / 3.0) / det->NF);
                det->drift_hz = (float)f;
                det->drift_rate = (float)rate;
                det->drift_seen = det->nfft;
            }
            /* the family member the average shows (st_member). A line with its member at f / 3
             * is a pick-up's supply family (16.7 Hz with 50 Hz: the supply's frequency stands
             * still): cancelled (keep_line) from the second frame of the settled average that
             * shows both, the line's mean step slower than a moving line's (SWEEP_MIN_HZ_S),
             * before it has stood ST_FRAMES (ctl16 quiet tune
             * 000002: 16.7 Hz 1.5 A with 50 Hz 0.5 A in 2.6 A of noise, flagged as an
             * unexplained line for the whole record). Not a line an f1 (given or inferred) or
             * the weak moving line explains, and not a k = 2 family this early (std tune
             * 000034: 6 f1 with 2 f1, 3 x apart, rising 8 Hz/s, had split a 60 Hz pick-up
             * line's unexplained event while the track had stood one frame only): the stator
             * family moves with the speed, and a canceller fixed on a line that moves on leaves
             * its residue behind (tried: lead nom tune 000006, 000013, an f1 line of 4 A rising
             * 0.4-0.8 Hz/s, were flagged again and again along its path). A canceller already on
             * it is confirmed by its member alone, within a slip episode too (a canceller that
             * lapses and starts again lets the line raise torsion in between: ctl16 eval tune
             * 000011), but none is started there (the mode moves with the adhesion and f1 with
             * the wheels) */
            /* (not a tone the oscillation's flag is up on, within a block resolution: a member
             * found later does not explain an oscillation already flagged away, it goes on as
             * before; stress --phases from the first sample, 3 x the limit: the flag fell
             * for 1.5 s when the tone was nominated with a member at f / 2 or f / 3) */
            int kh = 0;
            double fmem = mine || flag_raised_settled(det, f) ? 0.0 : st_member(det, f, &kh);
            /* a start-up flag's tone (up on f, raised before the average settled) is judged by
             * a member that has stood still as long as the tone (member_still: a pick-up's
             * supply, a steady stator frequency) and puts it where its harmonic lies within
             * the average's reading, STILL_HZ (the family test's FAM_TOL_HZ is a frame
             * peak's). A member that moves, or a line near f / 3 that is no fundamental of
             * it, has no business with an oscillation present from the start (stress --phases
             * start0_3x: the PLL's start-up left a peak sliding 17.95 -> 17.55 Hz at f / 3 of
             * a 52.9 Hz oscillation, which it cancelled at 1.56 s; small_id40: a still 17.34
             * Hz line, 3 x 17.34 = 52.0 Hz; the tone came back 1-1.2 s later as an
             * unexplained line) */
            if (fmem > 0.0 && torsion_up_at(det, f) &&
                (!member_still(det, fmem, cnt) || !(fabs(f - kh * fmem) < STILL_HZ)))
                fmem = 0.0;
            /* a line with its member at f / 2 that has stood still (member_stands) and that
             * came with it (came_with) is a stationary family's line, a pick-up's (33.4 Hz
             * with 66.8 Hz) or the stator family's at a steady speed: cancelled (keep_line) as
             * one with its member at f / 3 is, once it has stood ST_FRAMES - 1 (as long as its
             * member, within a frame: new_beside), without the amplitude test and the
             * unexplained-line path's other conditions (round 21, ctl21 eval tune 000020:
             * a 0.35 A 66.8 Hz line in 4.1 A of noise at 32 kHz, too weak for the frame's
             * narrow-line test, was raised at 3.97 s and flagged to the end). The line stands
             * still as its member does (moved less than STILL_HZ over its track's frames): a
             * stator family moving with the speed is no such family (behaviour 34: 2 f1
             * drifting 0.47 Hz/s with a weak f1; nom tune: an f1 line
             * of 4 A rising 0.4-0.8 Hz/s, whose canceller fixed on it left its residue behind
             * along its path) */
            int stands2 = fmem > 0.0 && kh == 2 && member_stands(det, fmem);
            if (stands2 && (kept_line_near(det, f) ||
                            (!slip_ctx && cnt >= ST_FRAMES - 1 && fabs(sd) < STILL_HZ &&
                             came_with(det, f, fmem, med) && !stator_line(det, f, -1.0, 0.0) &&
                             !(det->drift_hz > 0.0f && fabs(f - drift_freq_at(det, t_avg)) <
                                                           fmax(FAM_TOL_HZ, 0.25 * det->res))))) {
                keep_line(det, f);
                if (member_near(det, fmem))
                    keep_line(det, fmem);
            }
            if (fmem > 0.0 && kh == 3) {
                if (kept_line_near(det, f) ||
                    (!slip_ctx && cnt >= 2 && fabs(st_step(sd, cnt)) < SWEEP_MIN_HZ_S * hop_s &&
                     !stator_line(det, f, -1.0, 0.0) &&
                     !(det->drift_hz > 0.0f &&
                       fabs(f - drift_freq_at(det, t_avg)) < fmax(FAM_TOL_HZ, 0.25 * det->res)))) {
                    keep_line(det, f);
                    if (member_near(det, fmem))
                        keep_line(det, fmem);
                }
            }
            /* a line whose member at 3 f the probes showed (fam3_add: a supply's odd harmonic
             * above the decimated band) is a supply family's line: cancelled (keep_line) as one
             * with its member at f / 3 is (above), from the second frame of the settled average
             * with the line's mean step slower than a moving line's; from then on the line is
             * where the average puts it, and it stays a family line while it stands within
             * STILL_HZ of there (the probes run only on a peak the cancellers leave over half
             * the limit: on a cancelled line they lapse).
             * Only a line that stands still in amplitude over the frames its track has (steady,
             * ST_CV) starts such a canceller: a distortion of a real oscillation (a converter's
             * steps in little noise) also puts members at 3 f and 5 f, phase-locked to it, but
             * the oscillation grows and decays with the torsion and its members with it, while
             * a supply's line keeps its amplitude (round 18's 3 f rule took a distorted 52 Hz
             * oscillation on held-out data for a supply line; behaviour 37: a quantised 1 A
             * oscillation growing 0.15 /s was flagged 4.7-4.9 s of 12, now 9.7-9.8 s). A
             * canceller already on the line is confirmed by the member alone, as one with its
             * member at f / 3 is (above): a weak line's amplitude in heavy noise spreads over
             * ST_CV now and then (asked on every frame, ctl17 quiet tune 000000's 60 Hz line,
             * 0.8 A in 2.8 A at 8 kHz, was flagged 6 more times from 97 s on). What it trades:
             * an oscillation that stands still in amplitude from its second frame on is still
             * taken for a supply line when its members show */
            if (fam3_near(det, f) && !slip_ctx && cnt >= 2 && (kept_line_near(det, f) || steady) &&
                fabs(st_step(sd, cnt)) < SWEEP_MIN_HZ_S * hop_s &&
                (det->fam3_blk != det->fam3_kept || fabs(f - det->fam3_hz) < STILL_HZ)) {
                keep_line(det, f);
                det->fam3_hz = (float)f;
                det->fam3_blk = det->fam3_kept = det->nblocks;
            }
            if (mine || cnt < ST_FRAMES || !steady || slip_ctx || drifting ||
                det_interf_explained(det, f))
                continue;
            /* a stationary line whose family member the averaged spectrum shows (st_member:
             * f / 2 or f / 3) is a line too, explained by its family: cancelled
             * as one just outside the band is, without an event (ctl16 quiet tune 000011: a
             * 2 f1 line of 1.27 A drifting 0.47 Hz/s through the band, its f1 member 0.29 A in
             * 1.67 A of noise and no inverter line to infer f1 from: three unexplained events
             * of 5 s); a lone one is still flagged */
            if (fmem > 0.0)
                outside = 1;
            /* a line a canceller still holds where it stood, moved on from there (moved_from):
             * that canceller is handed to it, without an event */
            line_canc *from = NULL;
            for (int i = 0; i < MAX_LINE && !from; i++)
                if (moved_from(&det->line[i], f, sd, cnt))
                    from = &det->line[i];
            if (from) {
                line_on(det, from, f, 0);
                from->unexpl = -1;
                continue;
            }
            if (outside) {
                /* a stationary line just outside the band (a 2 A, 60 Hz sensor line 1.4 Hz
                 * below the worn drive's band) is not torsion, but uncancelled it leaks into
                 * the edge bins and is read there as a tone at the band's edge (nominal running,
                 * slip7's nomworn 000009: ten false torsion flags at 60.4-60.8 Hz in 150 s); its
                 * canceller lives as an unexplained line's (its peak in the averaged spectrum),
                 * with no event (unexpl = -1) */
                for (int i = 0; i < MAX_LINE; i++)
                    if (!det->line[i].on) {
                        line_on(det, &det->line[i], f, 0);
                        det->line[i].unexpl = -1;
                        break;
                    }
                continue;
            }
            int u = 0, li = -1;
            while (u < N_UNEX && det->un[u].up)
                u++;
            for (int i = 0; i < MAX_LINE && li < 0; i++)
                if (!det->line[i].on)
                    li = i;
            int busy = 0;
            for (int i = 0; i < MAX_LINE; i++)
                busy |= det->line[i].on && det->line[i].unexpl == u + 1;
            if (u == N_UNEX || li < 0 || busy)
                continue;
            line_on(det, &det->line[li], f, 0);
            det->line[li].unexpl = u + 1;
            flagstate *fu = &det->un[u];
            memset(fu, 0, sizeof *fu);
            fu->zeta = fu->growth = NAN;
            /* the oscillation flag up on this tone goes on as the line's event (one event, no
             * gap): within a block resolution, which the bank cannot split */
            flagstate *ft = &det->fl[TORSIO_EV_TORSION - 1];
            if (ft->up && fabs(ft->freq - f) < det->res) {
                *fu = *ft;
                fu->detail |= TORSIO_EVD_UNEXPLAINED | TORSIO_EVD_STATIONARY;
                fu->freq = f;
                fu->cond = 1; /* amp_peak: the oscillation flag's until the canceller settles */
                memset(ft, 0, sizeof *ft);
                ft->zeta = ft->growth = NAN;
            }
        }
    memcpy(det->st_f, nf, sizeof nf);
    memcpy(det->st_cnt, ncnt, sizeof ncnt);
    memcpy(det->st_sa, nsa, sizeof nsa);
    memcpy(det->st_saa, nsaa, sizeof nsaa);
    memcpy(det->st_sd, nsd, sizeof nsd);
    if (det->drift_hz > 0.0f && det->nfft - det->drift_seen > ST_SEEN)
        det->drift_hz = 0.0f; /* the moving track gone for ST_SEEN frames (1 s) */
    for (int i = 0; i < MAX_LINE; i++) {
        line_canc *l = &det->line[i];
        /* its peak gone from the averaged spectrum for ST_SEEN frames: the line stopped, unless
         * its canceller still holds ST_HOLD of the amplitude it settled at (a stronger tone a
         * few Hz away, an oscillation beside the line, merges both into one peak of the
         * averaged spectrum, dstress F2 on a 40.3 Hz drive: the line's canceller went off and
         * the oscillation's flag carried on as the line's) */
        int held = l->a_ref > 0.0 && cabs(l->c) >= ST_HOLD * l->a_ref;
        if (l->on && l->unexpl && det->nfft - l->seen > ST_SEEN && !held) {
            /* or its line moved on as no mode does (moved_on): a line without an event there */
            int j = slip_ctx ? -1 : moved_on(det, l, med);
            if (j >= 0) {
                line_on(det, l, det->st_f[j], 0);
                l->unexpl = -1;
            } else {
                l->on = 0; /* its event clears in det_interf_block */
            }
        }
    }
}

/* A canceller whose line is known to stand still: a listed line, an unexplained one (it stood
 * within STILL_HZ for ST_FRAMES), or a family line confirmed within STILL_HZ of its canceller
 * for the last N_FFTH - 1 frames (1 s: a line sweeping 0.4 Hz/s or faster is not; a family
 * canceller may sit on a line sweeping slowly, 2 Hz/s moves STILL_HZ a frame); the k f1 lines
 * of a given stator frequency move with the speed. */
static int still_line(const line_canc *l)
{
    return l->on && l->age > 0 && (l->fixed || l->unexpl || (!l->given && l->nstill >= N_FFTH - 1));
}

/* The wideband frame again with the stationary lines the cancellers hold (still_line) taken
 * out, transformed into det->fout (det->fin overwritten). A
 * canceller's line at decimated sample j is Re(c e^{i 2 pi (ph + (j - s0) f / fd)}), ph being
 * its reference phase at the next block's first sample s0 (det_front.c cancel_lines); the
 * frame is detrended and windowed as the front end's own (det_front.c do_fft). */
static void frame_without_lines(torsio_detector *det)
{
    const int NF = det->NF;
    const int64_t k = det->ndec - 1;                       /* the frame's newest sample */
    const int64_t s0 = k - det->hop_cnt + det->H - det->N; /* the next block's first sample */
    double fr[NFFT_MAX];
    /* the ring from its oldest sample in two runs (no division per sample) */
    const int r0 = det->fring_i, n1 = NF - r0;
    for (int n = 0; n < n1; n++)
        fr[n] = (double)det->fring[r0 + n];
    for (int n = n1; n < NF; n++)
        fr[n] = (double)det->fring[n - n1];
    for (int i = 0; i < MAX_LINE; i++) {
        const line_canc *l = &det->line[i];
        if (!still_line(l))
            continue;
        double w = 2.0 * M_PI * l->f / det->fd;
        double complex r = l->c * cexp(I * (2.0 * M_PI * l->ph + w * (double)(k - NF + 1 - s0))),
                       rot = cexp(I * w);
        for (int n = 0; n < NF; n++) {
            fr[n] -= creal(r);
            r *= rot;
        }
    }
    double mean = 0.0, slope = 0.0, tm = 0.5 * (NF - 1), tt = 0.0;
    for (int n = 0; n < NF; n++)
        mean += fr[n];
    mean /= NF;
    for (int n = 0; n < NF; n++) {
        slope += (fr[n] - mean) * (n - tm);
        tt += (n - tm) * (n - tm);
    }
    slope /= tt;
    for (int n = 0; n < NF; n++)
        det->fin[n] = (fr[n] - mean - slope * (n - tm)) * (double)det->fwin[n];
    fftw_execute(det->plan);
}

void det_interf_frame(torsio_detector *det, double med)
{
    /* the moving-line test looks at the frame without the stationary lines already
     * cancelled: a stationary line beside an oscillation (4 Hz apart: the frame's Hann main
     * lobes overlap) moves the strongest peak between the two as their phases turn, which
     * three frames can fit as a line sweeping 5-7 Hz/s (dstress F2/F15: the oscillation's flag
     * then broke for 0.4-0.9 s); the family and stationary-line tests need the lines (they
     * confirm them), so they see the frame as it is */
    fftw_complex keep[NFFT_MAX / 2 + 1];
    const size_t nb = sizeof(fftw_complex) * (size_t)(det->NF / 2 + 1);
    int any = 0;
    for (int i = 0; i < MAX_LINE; i++)
        any |= still_line(&det->line[i]);
    if (any) {
        memcpy(keep, det->fout, nb);
        frame_without_lines(det);
    }
    moving_line(det, med);
    if (any)
        memcpy(det->fout, keep, nb);
    family_lines(det, med);
    stationary_lines(det, med);
    stator_still(det, med);
}

/* The events of the unexplained lines: raised while the cancelled amplitude (the canceller's
 * average over blocks, det_front.c) is over the limit at the line's frequency for min_duration,
 * held while it and the block's own estimate stay over UN_HYST x the limit, cleared UN_CLEAR
 * blocks after one falls below or
 * at once when the line's canceller stops (its peak gone from the averaged spectrum); a gap
 * holds them. */
#define UN_HYST  0.7 /* as the oscillation's flag (det_decide.c HYST) */
#define UN_CLEAR 3

/* What the cancelled lines after an unexplained one (in index order) put into its estimates,
 * taken out again. A canceller's block estimate cb is the block's least-squares amplitude at its
 * own frequency, 2/N sum v[n] conj(r(n)), r(n) = e^{i 2 pi (ph0 + f n / fd)}, made before the
 * lines after it are subtracted (det_front.c): each such line Re(c' r'(n)) (its average c' over
 * its reference r') adds (1/N) [c' e^{i 2 pi (ph0' - ph0)} S(w' - w) + conj(c')
 * e^{-i 2 pi (ph0' + ph0)} S(-(w' + w))] to cb, S(x) = sum_{n<N} e^{i x n} (w = 2 pi f / fd),
 * and a_line of that to the average. An unexplained line was found standing still in frequency
 * and amplitude; a stronger line passing it (the phase-sensor offset line at f1 sweeping with
 * the speed, a moving 6 f1) turned its average by far more than its own amplitude's ST_HOLD
 * margin, and its block estimate (the event's UN_HYST test) by several times the line (nominal
 * running, lead/nom/tune 000001: a 4 A line at f1 sweeping 1.2 Hz/s 3 Hz past a 0.5 A sensor
 * line put 1.7-2.8 A into its block estimates and swung its average over 0.18-0.81 A: the
 * canceller was dropped and the line raised five ordinary torsion events after). Here the block
 * just cancelled is corrected: its estimate less those lines' share, the average by a_line of
 * it (or wholly in the canceller's first block, which starts from its estimate). */
static double complex dirichlet_sum(double x, int N)
{
    double complex e = cexp(I * x);
    if (cabs(1.0 - e) < 1e-12)
        return (double)N;
    return (1.0 - cexp(I * x * N)) / (1.0 - e);
}

static void unexpl_clean(torsio_detector *det)
{
    const int N = det->N;
    const double hop = (double)det->H / det->fd;
    for (int i = 0; i < MAX_LINE; i++) {
        line_canc *l = &det->line[i];
        if (!l->on || !l->unexpl || l->age < 1)
            continue;
        /* the reference phases at the block's first sample (line_update advanced them by the
         * hop at the frequency they ran at) */
        double ph0 = l->ph - l->f * hop, w = 2.0 * M_PI * l->f / det->fd;
        double complex leak = 0.0;
        for (int j = i + 1; j < MAX_LINE + N_F1; j++) {
            const line_canc *o = &det->line[j];
            /* only a line whose canceller holds it: one that has settled (LINE_SETTLE_S; an f1
             * the probes inferred as a 35 A oscillation ended, stress drive_soft40
             * sustain20s_100x, started an f1 canceller on the decay), at a frequency known (a k f1 line, the
             * moving line's, a listed one) or known to stand still (still_line); a family
             * canceller that a slowly moving line keeps restarting holds a fraction of it
             * (lead/nom/tune 000022: 0.4-2.6 A of a 4 A f1 line, and the 1 A sensor line beside
             * it was corrected by the difference) */
            if (!o->on || !(o->given || still_line(o)) ||
                (double)o->age * det->H / det->fd < LINE_SETTLE_S)
                continue;
            double pho = o->ph - o->f * hop, wo = 2.0 * M_PI * o->f / det->fd;
            leak += o->c * cexp(I * 2.0 * M_PI * (pho - ph0)) * dirichlet_sum(wo - w, N) +
                    conj(o->c) * cexp(-I * 2.0 * M_PI * (pho + ph0)) * dirichlet_sum(-(wo + w), N);
        }
        leak /= N;
        l->c_last -= leak;
        l->c -= l->age == 1 ? leak : det->a_line * leak;
    }
}

void det_interf_block(torsio_detector *det, outbuf *o, const det_block *bk)
{
    unexpl_clean(det);
    int live = det->ndec >= det->warm_dec && det->nfft > 0;
    for (int u = 0; u < N_UNEX; u++) {
        flagstate *f = &det->un[u];
        line_canc *l = NULL;
        for (int i = 0; i < MAX_LINE; i++)
            if (det->line[i].on && det->line[i].unexpl == u + 1)
                l = &det->line[i];
        if (!l) {
            det_clear_fs(det, o, f, TORSIO_EV_TORSION);
            f->cond = 0;
            continue;
        }
        if (!bk->trusted) {
            if (f->up)
                f->detail |= TORSIO_EVD_GAP;
            continue;
        }
        if (!live)
            continue;
        double amp = cabs(l->c), lim = det_amp_limit(det, l->f);
        if (l->a_ref == 0.0 && (double)l->age * det->H / det->fd >= LINE_SETTLE_S)
            l->a_ref = amp;
        if (!f->up) {
            f->cond = lim <= 0.0 || amp >= lim ? f->cond + 1 : 0;
            if (f->cond >= det->md_blocks) {
                det_raise_fs(det, o, f, TORSIO_EV_TORSION, det->pos, amp, l->f,
                             TORSIO_EVD_UNEXPLAINED | TORSIO_EVD_STATIONARY);
                f->cond = 0;
                f->nblk = 0;
                f->sum_a = f->sum_af = f->sum_aa = f->sum_pn = 0.0;
            }
            continue;
        }
        f->freq = l->f;
        /* the tone's amplitude: the canceller's average, once it has settled */
        if ((double)l->age * det->H / det->fd >= LINE_SETTLE_S && (f->cond || amp > f->amp_peak)) {
            f->amp_peak = amp;
            f->cond = 0;
        }
        if (lim > 0.0) {
            double conf = 1.0 - exp(-2.0 * amp / lim);
            if (conf > f->conf)
                f->conf = conf;
        }
        /* held on the block's own estimate too: the average lags a tone that stops by its
         * time constant (0.5 s), the block's estimate falls to the noise at once */
        double amp_b = cabs(l->c_last);
        f->off = lim <= 0.0 || (amp >= UN_HYST * lim && amp_b >= UN_HYST * lim) ? 0 : f->off + 1;
        if (f->off >= UN_CLEAR) {
            det_clear_fs(det, o, f, TORSIO_EV_TORSION);
            /* the tone went: its canceller would subtract the average it still holds */
            for (int i = 0; i < MAX_LINE; i++)
                if (det->line[i].on && det->line[i].unexpl == u + 1)
                    det->line[i].on = 0;
        }
    }
}

/* A line of the stator-frequency family k f1 (k = 1, 2, 6, 12) within its tolerance of f:
 * max(FAM_TOL_HZ, a quarter resolution) for the peak's position, plus F1_TOL_HZ per harmonic
 * order for the error of the f1 given. */
#define F1_TOL_HZ 0.05 /* [Hz]: a PLL's or controller's f1 error, multiplied by k */
#define F1_HOLD_S 1.0  /* an f1 inferred from the probes explains its lines this long [s] */

/* An f1 the probes inferred is the stator frequency at the centre of their window, which is the
 * block just completed (one block length of input samples). It is used for the blocks after it,
 * whose centres lie one to LAG hops later (the probes infer again once per block length), while
 * the speed moves f1 on: at 2.6 Hz/s (nominal running, lead/nom/tune 000009) the f1 line stood
 * 0.1-0.35 Hz from its canceller, which left 10-35 % of a 4 A line in the band (with the phase
 * error of det_interf_stator), whose leakage pulled an oscillation's peak 7-14 Hz away by 0.6-2 Hz
 * (behaviour test 31). So the inferred f1 is advanced to the block's centre by the rate of the
 * last inferences (their least-squares line; the inferences lie within 0.03-0.1 Hz of the truth
 * at their own centres there), at most over F1_EXTRAP blocks (no inference since: a slip, the
 * candidate gone; the rate is then stale). An inference further than STILL_HZ from where the rate
 * put it (another line, the 12 f1 probe after the 6 f1 one) starts the fit afresh. */
#define F1_FIT                                                                                     \
    4 /* inferences in the rate's fit (0.4 s at one per block length): more smooths the rate's
         noise (0.05 Hz a window gives 0.4 Hz/s between two), fewer follows a change of the
         acceleration sooner */
#define F1_EXTRAP                                                                                  \
    2 /* block lengths the inferred f1 is advanced at most: the probes infer again after one, so
         a longer gap means no inference (the rate no longer known to hold) */
_Static_assert(F1_FIT <= 4, "the ring det->f1_fit_* holds 4 inferences");

/* The inferred f1 advanced to input sample t [Hz]. */
static double f1_inf_to(const torsio_detector *det, int64_t t)
{
    const double L = (double)det->N * det->D; /* one block [input samples] */
    double dt = clampd((double)(t - det->f1_inf_at), 0.0, F1_EXTRAP * L) / det->fs;
    return det->f1_inf + det->f1_inf_rate * dt;
}

/* A line at f [Hz] whose member at 3 f a probe on the band's peak found within F1_HOLD_S */
static int fam3_near(const torsio_detector *det, double f)
{
    return det->fam3_hz > 0.0f && fabs(f - det->fam3_hz) < fmax(FAM_TOL_HZ, 0.25 * det->res) &&
           (double)(det->nblocks - det->fam3_blk) * det->H / det->fd <= F1_HOLD_S;
}

/* An f1 the probes inferred within F1_HOLD_S */
static int f1_inf_held(const torsio_detector *det)
{
    return det->f1_inf > 0.0 &&
           (double)(det->nblocks - det->f1_inf_blk) * det->H / det->fd <= F1_HOLD_S;
}

/* The rate at which f1_now moves now [Hz/s]: the inferred f1's while it is advanced, else 0. */
static double f1_rate_now(const torsio_detector *det)
{
    if (det->f1_hz > 0.0 || !f1_inf_held(det))
        return 0.0;
    const double L = (double)det->N * det->D;
    double dt = (double)(det->pos - (int64_t)det->N * det->D / 2 - det->f1_inf_at);
    return dt >= 0.0 && dt < F1_EXTRAP * L ? det->f1_inf_rate : 0.0;
}

/* The stator frequency: given, else inferred from the probes within F1_HOLD_S (at the centre of
 * the latest block); 0 if neither. */
static double f1_now(const torsio_detector *det)
{
    if (det->f1_hz > 0.0)
        return det->f1_hz;
    if (f1_inf_held(det))
        return f1_inf_to(det, det->pos - (int64_t)det->N * det->D / 2);
    return 0.0;
}

/* A new inference f [Hz] of the window centred on input sample tc: into the rate's fit. */
static void f1_infer(torsio_detector *det, double f, int64_t tc)
{
    if (!f1_inf_held(det) || !(fabs(f - f1_inf_to(det, tc)) <= STILL_HZ))
        det->f1_fit_n = 0;
    det->f1_fit_f[det->f1_fit_i] = f;
    det->f1_fit_t[det->f1_fit_i] = tc;
    det->f1_fit_i = (det->f1_fit_i + 1) % F1_FIT;
    if (det->f1_fit_n < F1_FIT)
        det->f1_fit_n++;
    double t[F1_FIT], y[F1_FIT];
    for (int i = 0; i < det->f1_fit_n; i++) {
        int j = (det->f1_fit_i + F1_FIT - det->f1_fit_n + i) % F1_FIT;
        t[i] = (double)(det->f1_fit_t[j] - tc) / det->fs;
        y[i] = det->f1_fit_f[j];
    }
    det->f1_inf_rate = det->f1_fit_n >= 2 ? slope_of(t, y, det->f1_fit_n) : 0.0;
    det->f1_inf = f;
    det->f1_inf_at = tc;
    det->f1_inf_blk = det->nblocks;
}

/* A cancelled line's residue is at most the line itself: its average subtracted from a block the
 * line has left (a canceller that follows its line leaves less). A bank peak near a canceller
 * whose amplitude exceeds the canceller's |c| by more than the noise can add (sqrt(PEAK_K pn):
 * e^-30 by chance) holds another tone beside the line and is not explained as its residue
 * (stress drive_worn: a 1.2 A oscillation 2.4 Hz from a 1 A unexplained line, pulled 0.5 Hz
 * towards it, lay within the line's quarter resolution and lost its flag for a block). */
#define RES_READ                                                                                   \
    1.1 /* the bank's peak reads the residue of a line gone from under its canceller up to 5 %
           over the canceller's |c| (Hann, parabolic interpolation: 1.047-1.049 on a 20 A tone
           stopped): twice that; lower raises torsion for a stopped line's last blocks, higher
           explains an oscillation beside a line as the line's residue */
/* A bank peak of power xpk [A^2] (< 0: none given) in a block of noise pn holds more than line l's
 * canceller can leave (RES_READ; once it has an average: age 0 is the block it starts in, from
 * that block's own estimate). */
static int over_residue(const line_canc *l, double xpk, double pn)
{
    return xpk >= 0.0 && l->age > 0 &&
           sqrt(xpk) > RES_READ * cabs(l->c) + sqrt(PEAK_K * fmax(pn, 0.0));
}

/* xpk >= 0: the bank peak's power [A^2] and pn the block's noise. A peak further from k f1 than
 * a line's own peak reads (FAM_TOL_HZ plus the f1 error) but within the quarter resolution
 * another tone can pull the line's peak by, and stronger than the k f1 line's canceller can
 * leave (RES_READ, as for the other cancellers), is another tone, not that line (stress
 * x_phases real-like: an oscillation from the first sample 1.6-2.2 Hz above 6 f1, whose
 * canceller held 0.06-0.34 A, was taken for 6 f1 for 0.3 s). Within FAM_TOL_HZ the peak is the
 * line whatever its amplitude: a k f1 line that f1 moves fast (a start from standstill, 6 f1 at
 * 10 Hz/s) is more than its canceller's 0.5 s average holds. Only for an f1 the caller gives
 * (as the cancellers' hold in det_interf_stator): an f1 the probes inferred came from the
 * in-band peak itself, which then is the line (slip7 nomworn 000020: a 65 Hz sensor line
 * broke into 5 events instead of one). */
static int stator_line(const torsio_detector *det, double f, double xpk, double pn)
{
    double f1 = f1_now(det);
    if (!(f1 > 0.0))
        return 0;
    double tol0 = fmax(FAM_TOL_HZ, 0.25 * det->res);
    unsigned put = 0; /* the k f1 lines this peak stood still beside while they moved */
    for (int j = 0; j < 8; j++)
        if (det->kst_f[j] > 0.0f && fabs(f - det->kst_f[j]) < FAM_TOL_HZ)
            put |= det->kst_k[j];
    for (int i = 0; i < 4; i++) {
        if (put & (1u << i) || !(fabs(f - k_f1[i] * f1) <= tol0 + k_f1[i] * F1_TOL_HZ))
            continue;
        const line_canc *l = &det->line[MAX_LINE + i];
        if (det->f1_hz > 0.0 && l->on && !l->moving &&
            fabs(f - k_f1[i] * f1) > FAM_TOL_HZ + k_f1[i] * F1_TOL_HZ && over_residue(l, xpk, pn))
            continue;
        return 1;
    }
    return 0;
}

/* Once a wideband frame: the narrow in-band peaks that stood still (within STILL_HZ of a peak
 * of each of the last n frames, n = 1 .. N_FFTH - 1: up to 0.8 s) while a k f1 line moved by
 * more than STILL_HZ (plus the error 2 k F1_TOL_HZ of the two f1 values) over those n frames
 * are not that line: an oscillation at the mode that k f1 sweeps past (2 f1 at 4 Hz/s through
 * an oscillation from the first sample, phase6's F11: the flag fell for 1 s while 2 f1 stood
 * within its tolerance; 6 f1 of f1 rising 0.4 Hz/s moves 0.48 Hz a frame, under the 1.0 Hz one
 * frame tells, 1.9 Hz in four: the flag fell for 1.7 s, stress x_phases real-like). Over more
 * than one frame only for an f1 the caller gives (det_interf_stator says why). A marked peak
 * keeps its mark while a peak stands within STILL_HZ of it and LINE_HOLD frames after. */
static void stator_still(torsio_detector *det, double med)
{
    double f1 = f1_now(det);
    int k0, k1;
    bins_of(det, det->band_lo - det->res, det->band_hi + det->res, &k0, &k1);
    float pk[8] = {0};
    int np = 0;
    for (int k = k0; k <= k1 && np < 8; k++) {
        double p = bin_power(det, k);
        if (narrow_peak(det, k, p, med))
            pk[np++] = (float)peak_freq(det, k);
    }
    /* the marks of earlier frames: kept while a peak stands within STILL_HZ of them, and
     * LINE_HOLD frames (1 s) after (the mode stays where it was while a line crosses it and
     * the two merge into one peak of the frame: 6 f1 at 2.4 Hz/s stands within FAM_TOL_HZ of
     * it for 0.8 s) */
    for (int i = 0; i < 8; i++) {
        if (!(det->kst_f[i] > 0.0f))
            continue;
        int seen = 0;
        for (int j = 0; j < np; j++)
            seen |= fabs((double)pk[j] - det->kst_f[i]) < STILL_HZ;
        det->kst_age[i] = seen ? 0 : det->kst_age[i] + 1;
        if (det->kst_age[i] > LINE_HOLD)
            det->kst_f[i] = 0.0f, det->kst_k[i] = 0;
    }
    for (int j = 0; j < np; j++) {
        unsigned m = 0;
        /* (over one frame only for an f1 the probes inferred: see det_interf_stator) */
        int nmax = det->f1_hz > 0.0 ? det->kst_hn : (det->kst_hn < 1 ? det->kst_hn : 1);
        for (int n = 1; n <= nmax; n++) {
            int r = (det->kst_hi + (N_FFTH - 1) - n) % (N_FFTH - 1);
            double dp = INFINITY;
            for (int i = 0; i < 8; i++)
                if (det->kst_hist[r][i] > 0.0f)
                    dp = fmin(dp, fabs((double)pk[j] - det->kst_hist[r][i]));
            if (!(dp < STILL_HZ))
                break; /* it stood still back to frame n - 1 only */
            double f1n = det->kst_f1h[r];
            if (f1 > 0.0 && f1n > 0.0)
                for (int i = 0; i < 4; i++)
                    if (k_f1[i] * fabs(f1 - f1n) > STILL_HZ + 2.0 * k_f1[i] * F1_TOL_HZ)
                        m |= 1u << i;
        }
        if (!m)
            continue;
        int at = -1, free_i = -1;
        for (int i = 0; i < 8; i++) {
            if (det->kst_f[i] > 0.0f && fabs((double)pk[j] - det->kst_f[i]) < STILL_HZ)
                at = i;
            if (!(det->kst_f[i] > 0.0f) && free_i < 0)
                free_i = i;
        }
        if (at < 0 && free_i >= 0) {
            at = free_i;
            det->kst_f[at] = pk[j];
            det->kst_k[at] = 0;
        }
        if (at >= 0) {
            det->kst_k[at] |= m;
            det->kst_age[at] = 0;
        }
    }
    memcpy(det->kst_hist[det->kst_hi], pk, sizeof pk);
    det->kst_f1h[det->kst_hi] = f1;
    det->kst_hi = (det->kst_hi + 1) % (N_FFTH - 1);
    if (det->kst_hn < N_FFTH - 1)
        det->kst_hn++;
}

/* f near the band: within the cancellers' reach (three block resolutions beyond its edges). */
static int near_band(const torsio_detector *det, double f)
{
    return f > det->band_lo - 3.0 * det->res && f < det->band_hi + 3.0 * det->res &&
           f < 0.45 * det->fd;
}

/* A family member seen at f (a narrow line of the wideband frame) leaks into the bank or its
 * guard bins (det_plan.c: 2.5 block resolutions beyond the edges; a Hann main lobe reaches 2
 * resolutions), so it is cancelled: a 2 A f1 line 1.7 resolutions below the worn drive's lower
 * guard marked every block a transient, which held the oscillation's flag up for 4 s after its
 * end. (The k f1 cancellers of a given stator frequency start without a line seen: they keep
 * near_band's reach.) */
static int member_near(const torsio_detector *det, double f)
{
    return f > det->band_lo - REACH_RES * det->res && f < det->band_hi + REACH_RES * det->res &&
           f > 0.0 && f < 0.45 * det->fd;
}

/* f1 family probes. A line at f in the band may be the phase-sensor offset line at f1 (or the
 * gain-mismatch line at 2 f1); the inverter then puts lines at 6 f1 and 12 f1 (in dq currents),
 * far above the decimated band but in the input. Over one block length (Hann window; 7.6 Hz
 * resolution at 5 kHz) the input is heterodyned at 6 f, 12 f and 3 f (= 6 f1 when f is 2 f1),
 * f the strongest peak over half the limit when the probe started; a probe whose power over the
 * hop exceeds PROBE_K x what the white noise gives (a line, e^-20.8 by chance) makes f (or f / 2)
 * the stator frequency for F1_HOLD_S; a fourth probe at 2 f tells 18 f1 from 6 f1 (a line at 2 f
 * makes f three times f1). The probes run
 * only while such a peak exists. */
/* The probes over q[j0, j1): the arithmetic of C99 complex numbers written out (a x b = (ar br -
 * ai bi) + (ar bi + ai br) i, x conj(p) = x pr - x pi i), the same operations in the same order
 * without the compiler's NaN recovery branch after every product (all values here are finite).
 * Index 3 is the fourth probe (pr2_*). */
/* re + im i, both parts exactly as given (CMPLX is C11 but not in every compiler's headers) */
static inline double complex mkc(double re, double im)
{
    double complex z;
    const double p[2] = {re, im};
    memcpy(&z, p, sizeof z);
    return z;
}

typedef struct probe_regs {
    double ar[4], ai[4], pr[4], pi[4], rr[4], ri[4], wqr, wqi, wrr, wri, last, w2;
} probe_regs;

#define PSTEP(K)                                                                                   \
    do {                                                                                           \
        a##K##r += x * p##K##r;                                                                    \
        a##K##i -= x * p##K##i;                                                                    \
        t = p##K##r * r##K##r - p##K##i * r##K##i;                                                 \
        p##K##i = p##K##r * r##K##i + p##K##i * r##K##r;                                           \
        p##K##r = t;                                                                               \
    } while (0)

static inline void probe_steps(probe_regs *s, const float *q, size_t j0, size_t j1)
{
    double a0r = s->ar[0], a0i = s->ai[0], a1r = s->ar[1], a1i = s->ai[1], a2r = s->ar[2],
           a2i = s->ai[2], a3r = s->ar[3], a3i = s->ai[3];
    double p0r = s->pr[0], p0i = s->pi[0], p1r = s->pr[1], p1i = s->pi[1], p2r = s->pr[2],
           p2i = s->pi[2], p3r = s->pr[3], p3i = s->pi[3];
    const double r0r = s->rr[0], r0i = s->ri[0], r1r = s->rr[1], r1i = s->ri[1], r2r = s->rr[2],
                 r2i = s->ri[2], r3r = s->rr[3], r3i = s->ri[3], wrr = s->wrr, wri = s->wri;
    double wqr = s->wqr, wqi = s->wqi, last = s->last, w2 = s->w2;
    for (size_t j = j0; j < j1; j++) {
        double xq = (double)q[j], w = 0.5 - 0.5 * wqr, x = w * (xq - last), t;
        last = xq;
        w2 += w * w;
        t = wqr * wrr - wqi * wri;
        wqi = wqr * wri + wqi * wrr;
        wqr = t;
        PSTEP(0);
        PSTEP(1);
        PSTEP(2);
        PSTEP(3);
    }
    s->ar[0] = a0r, s->ai[0] = a0i, s->ar[1] = a1r, s->ai[1] = a1i, s->ar[2] = a2r, s->ai[2] = a2i,
    s->ar[3] = a3r, s->ai[3] = a3i;
    s->pr[0] = p0r, s->pi[0] = p0i, s->pr[1] = p1r, s->pi[1] = p1i, s->pr[2] = p2r, s->pi[2] = p2i,
    s->pr[3] = p3r, s->pi[3] = p3i;
    s->wqr = wqr, s->wqi = wqi, s->last = last, s->w2 = w2;
}
#undef PSTEP

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define DET_X86 1
typedef double v4df __attribute__((vector_size(32)));
/* The same steps where the CPU has AVX, the four probes' real parts in one vector and their
 * imaginary parts in another: PSTEP's operations lane by lane, in its order (no FMA). The
 * phasors' rotation (a multiply and an add a sample) is the loop's chain; no shuffle on it. */
__attribute__((target("avx"))) static void probe_steps_avx(probe_regs *s, const float *q, size_t j0,
                                                           size_t j1)
{
    v4df ar, ai, pr, pi, rr, ri;
    memcpy(&ar, s->ar, sizeof ar);
    memcpy(&ai, s->ai, sizeof ai);
    memcpy(&pr, s->pr, sizeof pr);
    memcpy(&pi, s->pi, sizeof pi);
    memcpy(&rr, s->rr, sizeof rr);
    memcpy(&ri, s->ri, sizeof ri);
    const double wrr = s->wrr, wri = s->wri;
    double wqr = s->wqr, wqi = s->wqi, last = s->last, w2 = s->w2;
    for (size_t j = j0; j < j1; j++) {
        double xq = (double)q[j], w = 0.5 - 0.5 * wqr, x = w * (xq - last), t;
        last = xq;
        w2 += w * w;
        t = wqr * wrr - wqi * wri;
        wqi = wqr * wri + wqi * wrr;
        wqr = t;
        const v4df vx = {x, x, x, x};
        ar += vx * pr;
        ai -= vx * pi;
        const v4df tr = pr * rr - pi * ri;
        pi = pr * ri + pi * rr;
        pr = tr;
    }
    memcpy(s->ar, &ar, sizeof ar);
    memcpy(s->ai, &ai, sizeof ai);
    memcpy(s->pr, &pr, sizeof pr);
    memcpy(s->pi, &pi, sizeof pi);
    s->wqr = wqr, s->wqi = wqi, s->last = last, s->w2 = w2;
}
#else
#define DET_X86 0
#endif

/* variant -1: the fastest the CPU has; 0: scalar; 1: AVX (-1 returned where the CPU lacks it) */
static int probe_steps_v(probe_regs *s, const float *q, size_t j0, size_t j1, int variant)
{
#if DET_X86
    if (variant != 0 && __builtin_cpu_supports("avx")) {
        probe_steps_avx(s, q, j0, j1);
        return 0;
    }
#endif
    if (variant > 0)
        return -1;
    probe_steps(s, q, j0, j1);
    return 0;
}

void det_probe_run(torsio_detector *det, const float *q, size_t m)
{
    det_probe_run_variant(det, q, m, -1);
}

int det_probe_run_variant(torsio_detector *det, const float *q, size_t m, int variant)
{
#if DET_X86
    if (variant > 0 && !__builtin_cpu_supports("avx"))
        return -1;
#else
    if (variant > 0)
        return -1;
#endif
    probe_regs s;
    for (int k = 0; k < 4; k++) {
        double complex acc = k < 3 ? det->pr_acc[k] : det->pr2_acc;
        double complex ph = k < 3 ? det->pr_ph[k] : det->pr2_ph;
        double complex rot = k < 3 ? det->pr_rot[k] : det->pr2_rot;
        s.ar[k] = creal(acc), s.ai[k] = cimag(acc);
        s.pr[k] = creal(ph), s.pi[k] = cimag(ph);
        s.rr[k] = creal(rot), s.ri[k] = cimag(rot);
    }
    s.wqr = creal(det->pr_wq), s.wqi = cimag(det->pr_wq);
    s.wrr = creal(det->pr_wr), s.wri = cimag(det->pr_wr);
    s.last = det->pr_last, s.w2 = det->pr_w2;
    const int64_t half = det->pr_L / 2 - det->pr_n; /* sample index of the halfway point */
    if (half >= 0 && half < (int64_t)m) {
        probe_steps_v(&s, q, 0, (size_t)half, variant);
        for (int k = 0; k < 3; k++)
            det->pr_half[k] = mkc(s.ar[k], s.ai[k]);
        probe_steps_v(&s, q, (size_t)half, m, variant);
    } else {
        probe_steps_v(&s, q, 0, m, variant);
    }
    for (int k = 0; k < 3; k++) {
        det->pr_acc[k] = mkc(s.ar[k], s.ai[k]);
        det->pr_ph[k] = mkc(s.pr[k], s.pi[k]);
    }
    det->pr2_acc = mkc(s.ar[3], s.ai[3]);
    det->pr2_ph = mkc(s.pr[3], s.pi[3]);
    det->pr_wq = mkc(s.wqr, s.wqi);
    det->pr_last = s.last;
    det->pr_w2 = s.w2;
    det->pr_n += (int64_t)m;
    return 0;
}

/* A probe holds a line when its power over the hop exceeds PROBE_K x what the white noise gives:
 * the chance the wideband frame's narrow-line test takes (PEAK_K x the median bin, PEAK_K ln 2 =
 * 20.8 x the mean: e^-20.8 for an exponential power), not PEAK_K x the mean (e^-30). The 1 A
 * 6 f1 line of a 0.29 A f1 line in 2.8 A of noise at 8 kHz read 18-29 x the noise, and the f1
 * line, drifting 0.23 Hz/s through the band (slower than a moving line), raised torsion 13 times
 * in 150 s (ctl17 quiet tune 000000). */
#define PROBE_K (PEAK_K * M_LN2)
#define FAM3_N                                                                                     \
    256 /* probes summed at most (over 30 s at 5 kHz; then the sums are halved): a member that
           takes longer than that to show is not told from a bias of the noise estimate */
/* The probes on the band's peak add up the evidence of its member at 3 f. A supply family
 * (50 + 150 Hz, 60 + 180 Hz: a transformer's magnetising current or a rectifier carries the odd
 * harmonics of its supply) puts the member above the decimated band, where only the probes at
 * the input rate see it, and a weak one in none of them alone (0.3 A at 150 Hz in 2.8 A of noise
 * at 16 kHz: 3.6 x the noise per probe on average, ctl18 quiet tune 000003).
 * - The test: the probes' 3 f powers over what the white noise gives, r_i, are independent
 *   exponentials of mean 1 without a line (each probe covers its own block), so their sum over
 *   n probes is Gamma(n, 1). A member when P(Gamma(n, 1) > sum) = e^-sum sum_{k < n} sum^k / k!
 *   is under e^-PROBE_K, the chance of the one-probe test, with the largest r_i left out (n - 1
 *   probes then): the member stands in more than one probe. The 2 f1 line of a wheel spinning
 *   up passed 3 f of an oscillation in one probe (ctl15 eval tune 000034: r = 67, the next
 *   probes on the peak 0.02-1.3; a canceller then sat 1.1 Hz from the oscillation).
 * - Nothing may stand at 6 f, the even harmonic a supply's symmetric distortion does not make:
 *   the 6 f sum within 3 standard deviations (sqrt n) of the noise's n. A line with lines at
 *   3 f and 6 f is the stator family's 2 f1 with the inverter's 6 f1 and 12 f1, which moves with
 *   the speed and is left to the inferred f1 (f1_infer), as before.
 * - Probes on one peak: within a quarter of the probe's resolution of the first one (3 f then
 *   within 3 / 4 of it, the probe's Hann main lobe) and within 2 F1_HOLD_S of the one before
 *   (the probe follows an f1 it inferred for F1_HOLD_S in between). A probe on another peak, or
 *   after a longer pause, starts afresh (std tune 000005: the 2 f1 line sweeping past 3 f in one
 *   probe at 3.2 s was summed with the probes on an oscillation at 6.7 s).
 * What it trades: a member at 3 f is also what a distortion of an oscillation makes (a
 * quantiser's third harmonic); the line it explains is cancelled only once it has stood still in
 * the averaged spectrum (stationary_lines), and the stress suite's distorted oscillations keep
 * their flags. */
static void fam3_add(torsio_detector *det, double r3, double r6)
{
    double tol = 0.25 * det->fs / (double)det->pr_L;
    if (!(det->fam3_n > 0 && fabs(det->pr_f - det->fam3_f0) < tol &&
          (double)(det->nblocks - det->fam3_at) * det->H / det->fd <= 2.0 * F1_HOLD_S)) {
        det->fam3_n = 0;
        det->fam3_s = det->fam6_s = det->fam3_sf = det->fam3_max = 0.0;
        det->fam3_f0 = (float)det->pr_f;
    }
    if (det->fam3_n >= FAM3_N) {
        det->fam3_n /= 2;
        det->fam3_s *= 0.5;
        det->fam6_s *= 0.5;
        det->fam3_sf *= 0.5;
    }
    det->fam3_at = det->nblocks;
    det->fam3_n++;
    det->fam3_s += r3;
    det->fam6_s += r6;
    det->fam3_sf += det->pr_f;
    det->fam3_max = fmax(det->fam3_max, r3);
    /* (under its mean n the sum is no member: P > 1 / 2. Over it the series taken from its
     * largest term, k = n - 1, down: each next term is (k / S) x the one before) */
    const int n = det->fam3_n - 1;
    const double S = det->fam3_s - det->fam3_max;
    if (n < 1 || !(S > n) || !(det->fam6_s - (n + 1) < 3.0 * sqrt(n + 1.0)))
        return;
    double sum = 1.0, term = 1.0;
    for (int k = n - 1; k > 0 && term > 1e-12; k--) {
        term *= k / S;
        sum += term;
    }
    if (-S + (n - 1) * log(S) - lgamma((double)n) + log(sum) < -PROBE_K) {
        det->fam3_hz = (float)(det->fam3_sf / det->fam3_n);
        det->fam3_blk = det->nblocks;
    }
}

void det_probe_block(torsio_detector *det, const det_block *bk)
{
    static const double mult[3] = {6.0, 12.0, 3.0};
    const int64_t L = (int64_t)LAG * det->H * det->D; /* one block: 7.6 Hz at 5 kHz */
    double lim = det_amp_limit(det, det->f_mode);
    int peak = bk->trusted && bk->amp_any > 0.0 && bk->amp_any >= 0.5 * lim;
    if (det->pr_on && det->pr_n < L && bk->trusted)
        return; /* the probe runs on over a whole block */
    /* within a slip episode (the protection's ramps, SLIP_CTX_S) a tone in the band is taken as
     * the mode even with an f1 line near it: the torsion labels live there, and with the
     * wheels slipping at 16-21 m/s f1 passes the mode (a protection errs on the safe side) */
    int slip_ctx = det_slip_context(det);
    if (det->pr_on && det->pr_n >= L && det->S_in > 0.0 && !slip_ctx) {
        /* the first difference of the input, Hann-windowed over the hop, heterodyned: the DC
         * current and ramps (constants after the difference) leak nothing, and the candidate
         * itself stays out of the probes at 3, 6 and 12 x its frequency. White noise of
         * variance s2 gives E|acc|^2 = sum(w^2) s2 |2 sin(pi F / fs)|^2 at frequency F; a line
         * goes through the same |2 sin| */
        double s2 = det->S_in * det->fs, ratio[3],
               h2f = 2.0 * sin(M_PI * 2.0 * det->pr_f / det->fs);
        double ratio2 = (creal(det->pr2_acc) * creal(det->pr2_acc) +
                         cimag(det->pr2_acc) * cimag(det->pr2_acc)) /
                        (det->pr_w2 * s2 * h2f * h2f);
        for (int k = 0; k < 3; k++) {
            double F = mult[k] * det->pr_f, h = 2.0 * sin(M_PI * F / det->fs);
            double complex a = det->pr_acc[k];
            ratio[k] = F < 0.45 * det->fs
                           ? (creal(a) * creal(a) + cimag(a) * cimag(a)) / (det->pr_w2 * s2 * h * h)
                           : 0.0;
        }
        /* (only without a stator frequency given: through --phases, with f1 given, the rule
         * cost 6 labels and 2 false flags on ctl18 eval tune, 2 and 2 on ctl17, 1 false flag
         * on ctl16; a canceller on the 50 Hz line took in a 6.4 A oscillation at 49.8 Hz,
         * ctl18 eval tune 000049) */
        if (det->pr_peak && !(det->f1_hz > 0.0))
            fam3_add(det, ratio[2], ratio[0]);
        for (int k = 0; k < 3; k++) {
            /* a line at 6 f is 18 f1, not 6 f1, when 6 f1 stands at 2 f too (f = 3 f1: f1 would
             * be read as 3 f1, its lines explained there and its real f1 line never) */
            if (k == 0 && ratio2 > PROBE_K)
                continue;
            if (ratio[k] > PROBE_K) {
                double F = mult[k] * det->pr_f;
                double complex a = det->pr_acc[k];
                /* the line's offset from F: the phase turned between the two halves of the
                 * window, whose Hann-weighted centres lie 0.2974 L apart (L (1/4 + 1/pi^2)
                 * from either end); F is 6 f1 (12 f1 for the second probe) */
                double complex h1 = det->pr_half[k], h2 = a - h1;
                double res = det->fs / (double)det->pr_L;
                double dF = carg(h2 * conj(h1)) / (2.0 * M_PI * 0.2974) * res;
                f1_infer(det, (F + clampd(dF, -0.5 * res, 0.5 * res)) / (k == 1 ? 12.0 : 6.0),
                         det->pos - det->pr_n / 2);
                break;
            }
        }
    }
    /* while an inferred f1 holds, its line is cancelled: the probe follows it there, as long as
     * f1 or 2 f1 is near the band (the lines the inference explains; beyond, the probe acquires
     * afresh from the band's peak) */
    double f1 = f1_now(det);
    int follow = det->f1_hz != det->f1_hz && f1 > 0.0 && bk->trusted &&
                 (near_band(det, f1) || near_band(det, 2.0 * f1));
    det->pr_on = peak || follow;
    if (!det->pr_on)
        return;
    det->pr_f = follow ? f1 : bk->f_any;
    det->pr_peak = !follow;
    det->pr_L = L;
    det->pr_n = 0;
    det->pr_w2 = 0.0;
    det->pr_wq = 1.0;
    det->pr_wr = cexp(I * 2.0 * M_PI / (double)L);
    for (int k = 0; k < 3; k++) {
        det->pr_acc[k] = 0.0;
        det->pr_ph[k] = 1.0;
        det->pr_rot[k] = cexp(I * 2.0 * M_PI * mult[k] * det->pr_f / det->fs);
    }
    /* (its phasor runs one block from 1, not renormalised: the rounding is the same whatever
     * the chunking) */
    det->pr2_acc = 0.0;
    det->pr2_ph = 1.0;
    det->pr2_rot = cexp(I * 2.0 * M_PI * 2.0 * det->pr_f / det->fs);
}

/* The cancellers of the k f1 lines near the band follow the stator frequency given, block by
 * block (the reference phase runs on continuously, so a line moving with the speed stays
 * coherent with it); switched off while f1 is unknown or the line is away from the band. */
/* Without a stator frequency the moving line the wideband spectra fit (moving_line: the
 * inverter's 6 f1 line sweeping with the speed) is only explained, within SWEEP_TOL_HZ of its
 * extrapolation; uncancelled, a 2 A line's Hann main lobe in the bank (+-2 block resolutions,
 * +-15 Hz) swallows an oscillation 5-10 Hz from it (stress6 H4 through i1q alone: never
 * flagged). So the first stator-frequency slot, free while f1 is unknown, cancels it. Its
 * reference frequency (the line's at the block's centre: over a block a chirp departs from
 * that by s T^2 / 8 cycles, 0.005 at 2.4 Hz/s) starts on the extrapolated line and then runs
 * on at the fit's slope, corrected by the rotation of the canceller's average (a quarter per
 * block, as the k f1 cancellers follow their offsets), within MOVE_TOL_HZ of the
 * extrapolation: the fit's intercept jumps by a tenth of a hertz from frame to frame, and a
 * reference that jumps with it turns against the line, whose 0.5 s average then lags it (the
 * residue of a 2 A line, 0.3 rad behind, is 0.6 A). The reference phase advances by the
 * line's integral over the hop. */
#define MOVE_TOL_HZ                                                                                \
    0.6 /* [Hz] the moving line's canceller stays this close to the fit's extrapolation: the
           fit's rms residual allowed (SWEEP_RES_HZ); wider, an oscillation beside the line
           pulls it over */
#define MOVE_SETTLE_S                                                                              \
    0.5 /* [s] the moving line's canceller has settled after the time constant of its average:
           from then on only peaks within a quarter block resolution of it are its residue */
#define DOMINANT                                                                                   \
    2.0 /* another tone over this x an unexplained line's amplitude in a block stops its
           canceller's frequency tracking (lower stops it on tones that pull it only a little,
           before it has converged; higher lets a strong tone pull it over) */
#define MOVE_PHASE_G 0.25 /* the phase of the moving line's canceller follows the blocks' */
/* The line moving_canc follows at decimated sample k [Hz] and its rate [Hz/s]: the moving-line
 * fit's, or before it holds one (it needs N_FFTH frames, 1 s), a family pair beside the band
 * that moved more than STILL_HZ between the last two frames (family_lines), at that rate; 0:
 * none. */
static double moving_at(const torsio_detector *det, int64_t k, double *slope)
{
    if (det->sweep_hz > 0.0) {
        *slope = det->sweep_slope;
        return sweep_at(det, k);
    }
    *slope = det->pair_slope;
    if (!(det->pair_hz > 0.0))
        return 0.0;
    return det->pair_hz + det->pair_slope * (double)(k - det->pair_at) / det->fd;
}

static void moving_canc(torsio_detector *det, line_canc *l)
{
    const int64_t s0 = det->ndec - det->N; /* this block's first decimated sample */
    double s, fc = moving_at(det, s0 + det->N / 2, &s), hop = det->H / det->fd;
    /* only along a straight-line fit: a line followed through a failed fit restarts from each
     * frame's peak at the slope of its last three, which a transient's peak can make anything
     * (a torque ramp's leakage at 22.5 Hz gave 96 Hz/s, the canceller ran away from the line
     * and the narrowed tolerance left the line's peak unexplained) */
    if (!(fc > 0.0) || !near_band(det, fc) || (det->sweep_hz > 0.0 && det->sweep_follow)) {
        l->on = 0;
        return;
    }
    double f = fc;
    if (!l->on || !l->moving) {
        line_on(det, l, fc, 0);
        l->given = 1;
        l->moving = 1;
    } else {
        /* cancel_lines advanced the reference by f H / fd, f the line's frequency at the
         * previous block's centre; the line advanced by its frequency at the hop's middle,
         * (N - H) / 2 samples earlier */
        l->ph -= s * 0.5 * (det->N - det->H) / det->fd * hop;
        l->ph -= floor(l->ph);
        f = l->f + s * hop;
        /* a block the line does not dominate (a torque step's residue after the detrend, a
         * much stronger tone: its own estimate departs from the average by more than the noise
         * can and by more than DOMINANT x the line, as for the unexplained lines below) leaves
         * the canceller as it was: its average is restored, nothing is corrected from it (a
         * 0.6 A line sweeping 7 Hz/s through a 400 A torque ramp: the turned average was
         * subtracted and its residue raised torsion) */
        double complex e = l->c_last - l->c;
        double e2 = creal(e) * creal(e) + cimag(e) * cimag(e),
               c2 = creal(l->c_pre) * creal(l->c_pre) + cimag(l->c_pre) * cimag(l->c_pre);
        if (l->age > 1 && det->pn_blk > 0.0 && e2 > PEAK_K * det->pn_blk &&
            e2 > DOMINANT * DOMINANT * c2) {
            l->c = l->c_pre;
            l->c_prev = l->c;
            l->mv_s0 = s0;
            l->f = l->f0 = clampd(f, fc - MOVE_TOL_HZ, fc + MOVE_TOL_HZ);
            return;
        }
        /* the average's phase follows the line's own faster than its 0.5 s average would: a
         * quarter of the last block's phase lead per block (an error of a tenth of a hertz
         * turns the line 0.3 rad against that average, a 0.6 A residue of a 2 A line; an
         * oscillation 5 Hz away turns the block's estimate at 5 Hz, which this averages over
         * about four blocks) */
        if (l->age > 1 && cabs(l->c) > 0.0 && cabs(l->c_last) > 0.0)
            l->c *= cexp(I * MOVE_PHASE_G * carg(l->c_last * conj(l->c)));
        if (l->age > 1 && cabs(l->c) > 0.0 && cabs(l->c_prev) > 0.0)
            f += 0.25 * carg(l->c * conj(l->c_prev)) / (2.0 * M_PI) / hop;
        f = clampd(f, fc - MOVE_TOL_HZ, fc + MOVE_TOL_HZ);
    }
    l->c_prev = l->c_pre = l->c;
    l->mv_s0 = s0;
    l->f = l->f0 = f;
}

void det_interf_stator(torsio_detector *det)
{
    /* An unexplained line's canceller follows its line's frequency while it settles
     * (det_front.c, LINE_TRACK_S) from the rotation of its average, and the average follows
     * every block: a much stronger tone in the same block pulls both. An oscillation 2.5 Hz
     * from a line at half the limit (worn drive, the oscillation 6 x the line) drew the
     * canceller 1 Hz towards itself within 0.3 s, where the canceller's residue tolerance then
     * explained the oscillation (its flag fell after 0.3 s), and the turned average left the
     * line uncancelled afterwards (a warning on it). A block whose own estimate departs from
     * the average by more than the noise can (PEAK_K x the noise power per bin: e^-30 by
     * chance) and by more than DOMINANT x the line's amplitude holds another tone that
     * dominates the line's estimate; the line stood within STILL_HZ and steady in amplitude
     * (ST_CV) for ST_FRAMES before its canceller started, so what the canceller held before
     * that block stays (frequency and average), and it stops following the frequency. A tone
     * of the line's order pulls it by a fraction of a hertz the tracking takes back (a 1 A
     * line with a 1.2 A oscillation 2.5 Hz away holds; stopped early, 0.05 Hz off, it leaves
     * a 0.16 A residue that broke the oscillation's flag). */
    for (int i = 0; det->pn_blk > 0.0 && i < MAX_LINE; i++) {
        line_canc *l = &det->line[i];
        if (!l->on || !l->unexpl || l->given)
            continue;
        if (l->age > 1) {
            double complex e = l->c_last - l->c;
            double e2 = creal(e) * creal(e) + cimag(e) * cimag(e),
                   c2 = creal(l->c) * creal(l->c) + cimag(l->c) * cimag(l->c);
            if (e2 > PEAK_K * det->pn_blk && e2 > DOMINANT * DOMINANT * c2) {
                l->given = 1;
                l->f = l->f_pre; /* and what that block did to the canceller is undone */
                l->c = l->c_pre;
            }
        }
        l->f_pre = l->f;
        l->c_pre = l->c;
    }
    double f1 = f1_now(det);
    for (int i = 0; i < N_F1; i++) {
        line_canc *l = &det->line[MAX_LINE + i];
        double f = k_f1[i] * f1;
        if (i == 0 && !(f1 > 0.0)) {
            moving_canc(det, l);
            continue;
        }
        /* nor on a tone an unexplained line's canceller already holds (within a quarter
         * resolution, where that canceller's residue is explained anyway): it would be estimated
         * from what that canceller leaves, its residue, and the two would share the tone (an f1
         * the probes inferred from the tone itself as a 19 A oscillation ended, stress
         * sustain20s_100x: the pair held the average up and the event cleared 1.2 s late) */
        int taken = 0;
        for (int j = 0; j < MAX_LINE; j++)
            taken |= det->line[j].on && det->line[j].unexpl &&
                     fabs(det->line[j].f - f) < 0.25 * det->res;
        if (!near_band(det, f) || taken) {
            l->on = 0;
            continue;
        }
        if (!l->on || l->moving) {
            line_on(det, l, f, 0);
            l->given = 1;
        } else {
            /* cancel_lines advanced the reference by its frequency at the previous block's
             * centre over the hop; a line that moves at the inferred f1's rate advanced by its
             * frequency at the hop's middle, (N - H) / 2 samples earlier (as moving_canc): the
             * difference, k s (N - H) H / (2 fd^2) cycles a hop, is a frequency error of
             * k s (N - H) / (2 fd), 0.1 Hz at 2.6 Hz/s on f1, and the average lags by it */
            l->ph -= k_f1[i] * f1_rate_now(det) * 0.5 * (det->N - det->H) / det->fd *
                     ((double)det->H / det->fd);
            l->ph -= floor(l->ph);
        }
        /* the line's own offset from k f1: a PLL's f1 lags a speed ramp by a few hundredths of
         * a Hz, k times that at k f1, and the canceller's average (0.5 s) of a phasor turning
         * at the offset loses its amplitude and lags its phase (6 f1 of f1 sweeping 0.4 Hz/s:
         * offset 0.25 Hz, the average 0.78 of the line, phase 0.67 rad behind; the residue of a
         * 2 A line hid an oscillation 5-10 Hz away, stress6 H4). The rotation of the average
         * between blocks gives the offset, followed at a quarter per block as the unexplained
         * lines' cancellers follow theirs (det_front.c), within k F1_TOL_HZ (the f1 error the
         * stator_line tolerance allows; wider, an oscillation near k f1 pulls it over) */
        /* a tone that stood still while this line moved (stator_still: the mode, not the line)
         * within the average's bandwidth 1 / tau (tau = 0.5 s, det->a_line: a tone 1 Hz from the
         * reference keeps a third of its amplitude in the average, at 2 Hz a fifth) turns the
         * average towards itself as the line crosses it, and the canceller then removes the
         * oscillation (the flag fell for 0.2-0.3 s after 6 f1 had passed the mode, stress
         * x_phases real-like). There the block's update is undone and the average and offset
         * held while the line crosses (the reference runs on at k f1 + df). Only for an f1 the
         * caller gives: an f1 the probes inferred came from the in-band peak itself (its 6 f and
         * 12 f lines), which then is the line (d7 eval_tune: one oscillation fewer flagged and
         * one false alarm more with the hold on an inferred f1). */
        int hold = 0;
        for (int j = 0; det->f1_hz > 0.0 && j < 8; j++)
            hold |= det->kst_f[j] > 0.0f && (det->kst_k[j] & (1u << i)) &&
                    fabs(l->f - det->kst_f[j]) < det->a_line * det->fd / det->H;
        if (hold && l->age > 1) {
            l->c = l->c_pre;
        } else if (l->age > 1 && cabs(l->c) > 0.0 && cabs(l->c_prev) > 0.0) {
            double rot = carg(l->c * conj(l->c_prev)) / (2.0 * M_PI) * det->fd / det->H,
                   lim = k_f1[i] * F1_TOL_HZ;
            l->df = clampd(l->df + 0.25 * rot, -lim, lim);
        }
        l->c_prev = l->c_pre = l->c;
        l->f = l->f0 = f + l->df;
    }
}

/* The tolerance around a followed line: FOLLOW_TOL_HZ, or what it moves in two frames at its
 * slope if more (the extrapolation restarts once a frame; a fast line's slope from three frames
 * errs by more) */
static double follow_tol(const torsio_detector *det)
{
    return fmax(FOLLOW_TOL_HZ, fabs(det->sweep_slope) * (double)det->NF / det->fd);
}

/* How far from where its rate puts it a block's bank peak of the weak moving line (drift_hz) can
 * lie, in a block of noise pn [A^2] (0: none given) (round 21). The peak of a tone of amplitude A
 * errs in frequency by about sigma_f = 0.4 res sqrt(pn) / A (the Cramer-Rao bound of one block,
 * 0.32 res sqrt(pn) / A for the Hann window, 0.39 for a rectangular one; measured 0.37 below),
 * so a peak within res sqrt(pn) / A (about 2.5 sigma_f) is the line: at least the quarter
 * resolution and FAM_TOL_HZ of a strong line's peak, at most half a resolution (where the
 * line's Hann main lobe still holds 72 % of its power; further out the peak is another tone's).
 * ctl21 quiet tune 000008: the phase-sensor offset line at f1, 0.29 A in 2.68 A rms at 20 kHz
 * (block noise sqrt(pn) 0.12-0.2 A), rising 0.79 Hz/s as the train rolled back down a 3.4 %
 * grade, no inverter line to infer f1 from: the block peaks scattered 1.8 Hz rms about f1
 * (res 9.7 Hz), up to 3.5 Hz from it, beyond the quarter resolution (2.4 Hz), and the torsion
 * test raised four times in 7 s. Only while the latest wideband frame showed the line in the
 * averaged spectrum (not extrapolated through the ST_SEEN frames after) and outside the slip
 * context (the mode moves with the adhesion there, and the oscillation comes with the
 * protection's ramps): d7 eval tune 000061, a slip's oscillation beside where the line had been
 * seen 0.6 s before, was raised 0.7 s later without these two conditions. What it trades: an
 * oscillation within that distance of the moving line and no stronger than the line can read
 * (RES_READ) is taken for the line while the line passes, at 0.7 Hz/s or more: a few seconds. */
static double drift_tol(const torsio_detector *det, double pn)
{
    double r = 0.25;
    if (det->drift_amp > 0.0f && det->drift_seen == det->nfft - 1 && !det_slip_context(det))
        r = clampd(sqrt(fmax(pn, 0.0)) / det->drift_amp, 0.25, 0.5);
    return fmax(FAM_TOL_HZ, r * det->res);
}

int det_interf_explained(const torsio_detector *det, double f)
{
    return det_interf_explains_peak(det, f, -1.0, 0.0);
}

int det_interf_explains_peak(const torsio_detector *det, double f, double xpk, double pn)
{
    if (stator_line(det, f, xpk, pn))
        return 1;
    if (det->sweep_hz > 0.0) { /* a moving line seen by the wideband spectra, extrapolated */
        double fl = sweep_at(det, det->ndec);
        /* the line, and the members of its family (6 f1 with 12 f1, f1 with 2 f1); a line
         * followed through a failed fit only close to where it is */
        double tol = det->sweep_follow ? follow_tol(det) : SWEEP_TOL_HZ;
        /* the line itself, once its canceller (moving_canc) has settled, only where a
         * cancelled line's residue can be: within a quarter block resolution of it, as for the
         * other cancellers (an oscillation 2.7-4 Hz from the line, worn drive, is not masked) */
        const line_canc *mv = &det->line[MAX_LINE];
        if (mv->on && mv->moving && (double)mv->age * det->H / det->fd >= MOVE_SETTLE_S) {
            fl = mv->f;
            tol = fmin(tol, 0.25 * det->res);
        }
        if (fabs(f - fl) < tol || fabs(f - 2.0 * fl) < 2.0 * tol || fabs(f - 0.5 * fl) < tol)
            return 1;
    }
    /* a weak line the averaged spectrum shows moving faster than the mode can
     * (stationary_lines), where its rate puts it at the block's centre, within the k f1 lines'
     * tolerance for a peak's position (a block's peak of a weak line in noise scatters by more
     * than FAM_TOL_HZ: ctl15 quiet 000001, 0.3 A in 2.7 A rms at 16 kHz, up to 1.6 Hz from where
     * the rate put it); not a peak stronger than the line can be (RES_READ, as a cancelled
     * line's residue): an oscillation on the line is another tone */
    if (det->drift_hz > 0.0f) {
        double fw = drift_freq_at(det, det->ndec - det->N / 2);
        if (fabs(f - fw) < drift_tol(det, pn) &&
            !(xpk >= 0.0 && sqrt(xpk) > RES_READ * det->drift_amp + sqrt(PEAK_K * fmax(pn, 0.0))))
            return 1;
    }
    /* a narrow line whose family member (f / 2 or 2 f) the latest wideband frame shows too,
     * before the next frame can tell that it stands still and start its canceller: the first
     * decision comes one block after the first frame (dstress F1: 2 A at 6 f1 = 57.5 Hz with
     * 1 A at 12 f1 raised torsion at 0.54 s on every configuration, cleared at 0.76 s once
     * the second frame had confirmed it) */
    /* where such a line stands now: a family moves with the stator frequency (6 f1 with 12 f1
     * at 2.4 Hz/s while the train accelerates at 3 m/s), and the block's centre lies up to
     * 0.3 s after the frame's (the frame's centre half a frame before its end, the next frame
     * 0.2 s on): the line 0.8 Hz a frame away from where the frame saw it was taken for an
     * oscillation for the 1 s the moving-line fit needs (ctl12 quiet tune 000000: 6 f1 of 2 A
     * flagged 0.59-1.64 s). Its position at the block's centre is the frame's plus its rate
     * since the previous frame times the time between the two centres. */
    /* A pair of the record's first frame has no rate yet: it may stand still or sweep with the
     * speed, and until the next frame (0.2 s on) tells, it explains within the moving line's
     * tolerance SWEEP_TOL_HZ, as an extrapolated moving line does (std tune at start-up: 6 f1
     * of 5-11 A with its 12 f1, f1 rising 1-2.5 Hz/s, stood 1-2 Hz from where the first frame
     * had seen it by the first decisions and raised torsion at 0.5-0.6 s in 11 of 200 traces).
     * An oscillation from the first sample within that of a family line waits for the second
     * frame: 0.2 s. */
    /* the pair moving_canc follows before the moving-line fit holds it (family_lines): it and
     * its members where its rate puts them (std tune 000000: a 7.7 A f1 line below the band
     * sweeping 9.4 Hz/s, its 2 f1 line of 4 A in the band moving 4 Hz a frame, further than
     * an in-band pair's rate reaches; once the canceller had taken the f1 line out of the
     * guard bins the 2 f1 line raised torsion at 0.68 s) */
    double sl, fq = det->sweep_hz > 0.0 ? 0.0 : moving_at(det, det->ndec - det->N / 2, &sl);
    if (fq > 0.0 && (fabs(f - fq) < FAM_TOL_HZ || fabs(f - 2.0 * fq) < 2.0 * FAM_TOL_HZ ||
                     fabs(f - 0.5 * fq) < FAM_TOL_HZ))
        return 1;
    double dt = (double)(det->ndec - det->N / 2 - det->cand_at) / det->fd;
    for (int j = 0; j < 8; j++) {
        double fj = det->cand_f[j], rj = det->cand_r[j];
        if (fj > 0.0 && (fabs(f - fj) < FAM_TOL_HZ || fabs(f - fj - rj * dt) < FAM_TOL_HZ ||
                         (rj != rj && fabs(f - fj) < SWEEP_TOL_HZ)))
            return 1;
    }
    for (int i = 0; i < MAX_LINE; i++) {
        const line_canc *l = &det->line[i];
        if (!l->on)
            continue;
        if (!(fabs(f - l->f) < 0.25 * det->res))
            continue;
        if (over_residue(l, xpk, pn)) /* more than its residue can be */
            continue;
        return 1;
    }
    return 0;
}
