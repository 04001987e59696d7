/* Tracks of the detector: the peaks of the Goertzel bank inside the band (parabolic
 * interpolation on the log power), the strongest one the interference model does not explain
 * being the candidate; its amplitude (noise-corrected), and the damping or growth of the
 * resonance from the lag correlation of each bin's complex block value between non-overlapping
 * blocks (zeta = -growth / omega, mapped to the contact damping per wheel through the linear
 * model's table). Blocks hit by a gap or a transient never enter the correlation or the history,
 * so a glitch cannot disable the damping estimate. */
#include "det_internal.h"

/* Sustained exponential growth of the amplitude over the last 12 blocks (~0.5 s): the
 * log-amplitude rises with a least-squares slope above g_min [1/s], in both halves above
 * g_min / 2, and stays close to the straight line (rms residual below 0.15). A tone switched on jumps once and stays flat, which
 * the lag correlation alone would read as growth; the residual of that shape is large. */
int det_growth_sustained(const torsio_detector *det, double pn, double g_min)
{
    enum { NG = 12 };
    if (det->hist_n < NG)
        return 0;
    double la[NG], st = 0, sy = 0, stt = 0, sty = 0;
    for (int i = 0; i < NG; i++) {
        int j = (det->hist_i - NG + i + 2 * HIST) % HIST;
        if (!det->hv[j] || (double)det->ha[j] < 2.5 * sqrt(pn))
            return 0;
        la[i] = log((double)det->ha[j]);
        st += i;
        sy += la[i];
        stt += (double)i * i;
        sty += i * la[i];
    }
    double hop_s = det->H / det->fd;
    double b = (NG * sty - st * sy) / (NG * stt - st * st), a = (sy - b * st) / NG, res = 0.0;
    for (int i = 0; i < NG; i++)
        res += (la[i] - a - b * i) * (la[i] - a - b * i);
    res = sqrt(res / NG);
    if (!(b / hop_s > g_min && res < 0.15))
        return 0;
    for (int h = 0; h < 2; h++) { /* slope of each half (6 points at t = -2.5 .. 2.5) */
        const double *y = la + h * (NG / 2);
        double sl = (-2.5 * y[0] - 1.5 * y[1] - 0.5 * y[2] + 0.5 * y[3] + 1.5 * y[4] + 2.5 * y[5]) /
                    17.5 / hop_s;
        if (sl < 0.5 * g_min)
            return 0;
    }
    return 1;
}

/* The guards' power law at f (a straight line in log-log between the two guard bins) */
static double guard_law(const torsio_detector *det, const det_block *bk, double f)
{
    const int M = det->M;
    double g0 = bk->x2[M], g1 = bk->x2[M + 1], f0 = det->bin_f[M], f1 = det->bin_f[M + 1];
    if (!(g0 > 0.0 && g1 > 0.0 && f > 0.0 && f1 > f0))
        return fmax(g0, g1);
    double u = clampd(log(f / f0) / log(f1 / f0), 0.0, 1.0);
    return exp((1.0 - u) * log(g0) + u * log(g1));
}

/* The noise power per bin at frequency f in this block: the white floor pn, and in a block hit
 * by a transient the transient's spectrum, interpolated as a power law in f between the two
 * guard bins (a step falls as 1/f^2, a ramp corner as 1/f^4: a straight line in log-log). */
double det_floor_at(const torsio_detector *det, const det_block *bk, double f)
{
    if (!bk->transient)
        return bk->pn;
    return fmax(bk->pn, guard_law(det, bk, f));
}

static double interp_peak(const double *x2, int b, double *xpk)
{
    double la = log(x2[b - 1] + 1e-30), lb = log(x2[b] + 1e-30), lc = log(x2[b + 1] + 1e-30);
    double den = la - 2 * lb + lc, dl = 0.0;
    *xpk = x2[b];
    if (den < 0) {
        dl = clampd(0.5 * (la - lc) / den, -0.5, 0.5);
        *xpk = exp(lb - 0.25 * (la - lc) * dl);
    }
    return dl;
}

/* |X|^2 at bank index i, the bank's grid continued by the side bins (-n_side <= i < M + n_side) */
static double grid_pow(const torsio_detector *det, const det_block *bk, int i, double *f)
{
    const int M = det->M, ns = det->n_side;
    int j = i < 0 ? ns + i : i >= M ? ns + i - M : -1; /* index into the side bins */
    if (j < 0 || j >= 2 * ns) {
        *f = det->bin_f[i < 0 ? 0 : i >= M ? M - 1 : i];
        return bk->x2[i < 0 ? 0 : i >= M ? M - 1 : i];
    }
    *f = det->side_f[j];
    return bk->xs[j];
}

/* The local floor of every bank bin: the white floor pn, and in a sloped block (a broadband
 * transient: ramp corners, steps, the slip's current dip, whose spectrum across the band falls
 * as a power of f) the power law through the bins 2 resolutions either side, where the Hann main
 * lobe of a tone at the bin has its nulls: the transient's own spectrum at the bin, without the
 * tone. Never below pn. */
static void local_floor(const torsio_detector *det, det_block *bk)
{
    const int M = det->M, ns = det->n_side;
    for (int b = 0; b < M; b++) {
        bk->fl[b] = bk->pn;
        if (!bk->sloped)
            continue;
        double f0, f1, g0 = grid_pow(det, bk, b - ns, &f0), g1 = grid_pow(det, bk, b + ns, &f1);
        double f = det->bin_f[b];
        if (!(g0 > 0.0 && g1 > 0.0 && f0 > 0.0 && f1 > f0))
            continue;
        double u = log(f / f0) / log(f1 / f0);
        /* the smaller of that and the guards' power law (det_floor_at): a transient's spectrum
         * with a ripple (a dip's sidelobes) peaking at one of the two bins would lift the line
         * over the tone */
        double fb = fmin(exp((1.0 - u) * log(g0) + u * log(g1)), guard_law(det, bk, f));
        bk->fl[b] = fmax(bk->pn, fb);
    }
}

void det_track_block(torsio_detector *det, det_block *bk)
{
    const int M = det->M;
    const double *x2 = bk->x2;
    const double complex *z = bk->z;
    const double pn = bk->pn;
    det->nblocks++;
    local_floor(det, bk);
    const double *fl = bk->fl;
    double rbest = 0.0; /* sloped: the best candidate's excess power over the local floor */
    /* the peaks of the bank inside the band (the bins beyond the edges make edge tones
     * interior): the strongest unexplained one is the candidate */
    bk->bp = -1;
    bk->amp_any = 0.0;
    double xbest = 0.0;
    for (int b = det->b_lo; b <= det->b_hi; b++) {
        if (!(x2[b] >= x2[b - 1] && x2[b] > x2[b + 1]))
            continue;
        double xpk, f = det->bin_f[b] + interp_peak(x2, b, &xpk) * det->bin_df;
        if (f < det->band_lo - 0.5 * det->bin_df || f > det->band_hi + 0.5 * det->bin_df)
            continue;
        double a = sqrt(fmax(xpk - pn, 0.0));
        if (a > bk->amp_any) {
            bk->amp_any = a;
            bk->f_any = f;
        }
        if (det_interf_explains_peak(det, f, xpk, pn))
            continue;
        if (xpk > xbest) {
            xbest = xpk;
            bk->bp = b;
            bk->fpk = f;
        }
    }
    /* sloped: the peaks of the power over the local floor (the transient's slope leaves no
     * local maximum of the plain power), the candidate the one with the most excess power */
    if (bk->sloped) {
        double r[MAX_BINS];
        if (bk->bp >= 0) /* the plain power's peak, over the local floor */
            rbest = fmax(xbest - fl[bk->bp], 0.0);
        for (int b = 0; b < M; b++)
            r[b] = x2[b] / fl[b];
        for (int b = det->b_lo; b <= det->b_hi; b++) {
            if (!(r[b] >= r[b - 1] && r[b] > r[b + 1]))
                continue;
            double rpk, f = det->bin_f[b] + interp_peak(r, b, &rpk) * det->bin_df;
            if (f < det->band_lo - 0.5 * det->bin_df || f > det->band_hi + 0.5 * det->bin_df)
                continue;
            double ex = fl[b] * (rpk - 1.0);
            if (!(ex > rbest) || det_interf_explains_peak(det, f, rpk * fl[b], fl[b]))
                continue;
            rbest = ex;
            xbest = x2[b];
            bk->bp = b;
            bk->fpk = f;
        }
    }
    /* broadband transient energy (ramp corners, steps: a spectrum falling as 1/f^2 or 1/f) in
     * the guard bins, unless the candidate stands clear of both sides */
    double gmax = fmax(x2[M], x2[M + 1]);
    int bp = bk->bp;
    int standing = bp >= 3 && bp + 3 < M && xbest > 2.0 * fmax(x2[bp - 3], x2[bp + 3]);
    det->transient = bk->trusted && gmax > 8.0 * bk->pn_tr && gmax > 0.05 * xbest && !standing;
    bk->transient = det->transient;
    /* the candidate's amplitude above the local floor: the white noise, and in a transient
     * block the transient's own spectrum at the candidate (a broadband spectrum has a largest
     * bin too; only a tone standing above it is an oscillation) */
    if (bk->sloped)
        bk->amp = bp >= 0 ? sqrt(fmax(rbest, 0.0)) : 0.0;
    else
        bk->amp = bp >= 0 ? sqrt(fmax(xbest - det_floor_at(det, bk, bk->fpk), 0.0)) : 0.0;

    /* damping: lag-LAG correlation of each bin's complex block value over non-overlapping
     * blocks (white noise does not correlate), only pairs of clean blocks */
    int zi = det->zhist_i, clean = bk->trusted && !det->transient;
    double a_r = fmin(1.0, (det->H / det->fd) / 4.0);
    if (clean && det->zok[zi])
        det->R_w += a_r * (1.0 - det->R_w);
    for (int b = 0; b < M; b++) {
        double complex zo = det->zhist[zi][b];
        if (clean && det->zok[zi]) {
            det->R1[b] += a_r * (z[b] * conj(zo) - det->R1[b]);
            double xo = creal(zo) * creal(zo) + cimag(zo) * cimag(zo);
            det->R0[b] += a_r * (xo - det->R0[b]);
            det->A1[b] += a_r * (sqrt(xo) - det->A1[b]);
        }
        det->zhist[zi][b] = z[b];
    }
    det->zok[zi] = (unsigned char)clean;
    det->zhist_i = (zi + 1) % LAG;
    int bz = bp >= 0 ? bp : det->b_lo;
    double fz = bp >= 0 ? bk->fpk : det->bin_f[bz];
    bk->sig = det->R0[bz] - pn;
    bk->zeta = NAN;
    bk->growth = NAN;
    bk->zeta_known = bp >= 0 && bk->sig > 0.25 * pn;
    if (bk->zeta_known) {
        double rho = cabs(det->R1[bz]) / bk->sig;
        if (rho >= 1.0) /* growing: deterministic, e^{g Delta} */
            bk->growth = log(rho) / (LAG * det->H / det->fd);
        else
            bk->growth = -det_interp1(det->rho_tab, det->sig_tab, N_SIG, rho);
        bk->zeta = -bk->growth / (2.0 * M_PI * fz);
    }
    /* the envelope's spread: the amplitude's variance less the noise's (pn / 2 along the
     * phasor), over its mean, from the same averages as R0 */
    bk->env_cv = 0.0;
    bk->env_p = det->R_w > 0.0 ? fmax(det->R0[bz] / det->R_w - pn, 0.0) : 0.0;
    if (det->R_w > 0.0 && det->A1[bz] > 0.0) {
        double m = det->A1[bz] / det->R_w, v = det->R0[bz] / det->R_w - m * m - 0.5 * pn;
        bk->env_cv = sqrt(fmax(v, 0.0)) / m;
    }
    /* history of the candidate (sustained growth) */
    if (clean) {
        det->hf[det->hist_i] = (float)fz;
        det->ha[det->hist_i] = (float)bk->amp;
        det->hv[det->hist_i] = (unsigned char)(bp >= 0 && xbest > 4.0 * pn);
        det->hist_i = (det->hist_i + 1) % HIST;
        if (det->hist_n < HIST)
            det->hist_n++;
    }
    /* what the tracker shows */
    det->track.freq_hz = bp >= 0 ? bk->fpk : det->f_s; /* else the last candidate's */
    det->track.amp_A = bk->amp;
    det->track.noise_A = sqrt(pn);
    det->track.zeta = bk->zeta;
    det->track.growth_per_s = bk->growth;
    det->track.transient = det->transient;
    det->track.line = bk->amp_any > bk->amp; /* a stronger peak in the band is explained */
    det->track.fft_peak_hz = det->fft_peak_hz;
    double ipa = det_iq_per_axle(det, bp >= 0 ? bk->fpk : det->f_mode);
    det->track.axle_kNm = ipa > 0 ? bk->amp / ipa / 1e3 : NAN;
    det->contact_d = bk->zeta_known ? det_zeta_to_d(det, fz, bk->zeta) : NAN;
    det->track.contact_d = det->contact_d;
}
