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
 * explanation (the decision ignores it); a lone, unexplained tone over the limit is torsion. */
#include "det_internal.h"

#define SWEEP_MIN_HZ_S  0.7 /* slope that makes a line "moving" [Hz/s]; the mode drifts slower */
#define SWEEP_FAST_HZ_S 5.0 /* a line this fast is known as moving from three frames [Hz/s] */
#define SWEEP_HOLD_S    1.0 /* a moving line is extrapolated this long through failed fits [s] */
#define SWEEP_RES_HZ    0.6 /* rms residual of the straight line allowed [Hz] */
#define SWEEP_TOL_HZ    4.0 /* peaks this close to the extrapolated moving line are explained */
#define PEAK_K                                                                                     \
    30.0               /* narrow line: FFT bin power over PEAK_K x the median (e^-30 by
                               chance for an exponential bin; the median is ln 2 x the mean) */
#define FAM_TOL_HZ 1.0 /* family member within this of f / 2 or 2 f [Hz] */
#define STILL_HZ   0.4 /* a family line moved less than this since the previous frame [Hz] */
#define LINE_HOLD  5   /* frames (1 s) a family line stays cancelled unconfirmed */
#define LINE_SETTLE_S                                                                              \
    1.0 /* while a canceller converges, peaks within a resolution of it are
                               explained [s] */

static double pw(fftw_complex c) { return creal(c) * creal(c) + cimag(c) * cimag(c); }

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

/* A narrow line in the wideband spectrum within tol of f [Hz]. */
static int line_near(const torsio_detector *det, double f, double tol, double med)
{
    double bw = det->fd / det->NF;
    int k0 = (int)floor((f - tol) / bw), k1 = (int)ceil((f + tol) / bw);
    if (k0 < 1)
        k0 = 1;
    if (k1 > det->NF / 2 - 1)
        k1 = det->NF / 2 - 1;
    for (int k = k0; k <= k1; k++) {
        double p = bin_power(det, k);
        if (p > PEAK_K * med && p >= bin_power(det, k - 1) && p >= bin_power(det, k + 1) &&
            fabs(peak_freq(det, k) - f) <= tol)
            return 1;
    }
    return 0;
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
    for (int i = 0; i < det->cfg.n_lines; i++)
        line_on(det, &det->line[i], det->cfg.lines_hz[i], 1);
}

/* The moving line extrapolated to decimated sample k [Hz]; 0 if none. */
static double sweep_at(const torsio_detector *det, int64_t k)
{
    if (!(det->sweep_hz > 0.0))
        return 0.0;
    return det->sweep_hz + det->sweep_slope * (double)(k - det->sweep_at) / det->fd;
}

static void moving_line(torsio_detector *det, double med)
{
    int NF = det->NF, kb = -1;
    double pb = 0.0;
    /* the strongest narrow peak near the band; while a moving line is known, the strongest one
     * near its extrapolation (a torque ramp's leakage or another tone does not break the track) */
    double fpred = sweep_at(det, det->ndec - NF / 2), bw = det->fd / NF;
    for (int pass = fpred > 0.0 ? 0 : 1; pass < 2 && kb < 0; pass++)
        for (int k = det->fft_nlo; k <= det->fft_nhi; k++) {
            if (pass == 0 && fabs(k * bw - fpred) > SWEEP_TOL_HZ)
                continue;
            double p = bin_power(det, k);
            if (p > pb && p > PEAK_K * med) {
                pb = p;
                kb = k;
            }
        }
    float fh = 0.0f;
    if (kb > 0 && kb < NF / 2)
        fh = (float)peak_freq(det, kb);
    det->fft_hist[det->fft_hist_i] = fh;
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
        if (!ok)
            continue;
        double b = (n * stf - st * sf) / (n * stt - st * st), a = (sf - b * st) / n, res = 0;
        for (int i = 0; i < n; i++)
            res += (f[i] - a - b * t[i]) * (f[i] - a - b * t[i]);
        res = sqrt(res / n);
        double smin = n == N_FFTH ? SWEEP_MIN_HZ_S : SWEEP_FAST_HZ_S;
        if (fabs(b) > smin && res < SWEEP_RES_HZ) {
            det->sweep_hz = a + b * t[n - 1];
            det->sweep_slope = b;
            det->sweep_at = det->ndec - NF / 2;
            return;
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
    if (hit)
        hit->seen = det->nfft;
    else if (free_l)
        line_on(det, free_l, f, 0);
}

/* Interpolated frequency of the narrow line within FAM_TOL_HZ of f [Hz], 0 if none. */
static double member_freq(const torsio_detector *det, double f, double med)
{
    double bw = det->fd / det->NF, best = 0.0, fb = 0.0;
    int k0 = (int)floor((f - FAM_TOL_HZ) / bw), k1 = (int)ceil((f + FAM_TOL_HZ) / bw);
    for (int k = k0 < 1 ? 1 : k0; k <= k1 && k < det->NF / 2; k++) {
        double p = bin_power(det, k);
        if (p > PEAK_K * med && p > best && p >= bin_power(det, k - 1) &&
            p >= bin_power(det, k + 1)) {
            best = p;
            fb = peak_freq(det, k);
        }
    }
    return fabs(fb - f) <= FAM_TOL_HZ ? fb : 0.0;
}

static void family_lines(torsio_detector *det, double med)
{
    double bw = det->fd / det->NF;
    int k0 = (int)floor((det->band_lo - det->res) / bw),
        k1 = (int)ceil((det->band_hi + det->res) / bw);
    if (k0 < 1)
        k0 = 1;
    if (k1 > det->NF / 2 - 1)
        k1 = det->NF / 2 - 1;
    float cand[8] = {0};
    int nc = 0;
    for (int k = k0; k <= k1; k++) {
        double p = bin_power(det, k);
        if (!(p > PEAK_K * med && p >= bin_power(det, k - 1) && p >= bin_power(det, k + 1)))
            continue;
        double f = peak_freq(det, k);
        if (det->sweep_hz > 0.0 && fabs(f - det->sweep_hz) < SWEEP_TOL_HZ)
            continue; /* a moving line: masked, not cancelled */
        if (!line_near(det, 0.5 * f, FAM_TOL_HZ, med) && !line_near(det, 2.0 * f, FAM_TOL_HZ, med))
            continue;
        /* stationary: in the previous frame too, within STILL_HZ (a line moving with the speed
         * at more than a few Hz/s never is; it is masked by the moving-line test or not at all) */
        int still = 0;
        for (int j = 0; j < 8; j++)
            still |= det->cand_f[j] > 0.0f && fabs(det->cand_f[j] - f) < STILL_HZ;
        if (nc < 8)
            cand[nc++] = (float)f;
        if (!still)
            continue;
        /* explained: confirm its canceller, or start one; and one on the member, when that lies
         * close enough to leak into the bank (an f1 line below the band, a 12 f1 above) */
        keep_line(det, f);
        double fm = line_near(det, 0.5 * f, FAM_TOL_HZ, med) ? member_freq(det, 0.5 * f, med)
                                                             : member_freq(det, 2.0 * f, med);
        if (fm > 0.0 && fm > det->band_lo - 3.0 * det->res && fm < det->band_hi + 3.0 * det->res)
            keep_line(det, fm);
    }
    memcpy(det->cand_f, cand, sizeof cand);
    for (int i = 0; i < MAX_LINE; i++) {
        line_canc *l = &det->line[i];
        if (l->on && !l->fixed && det->nfft - l->seen > LINE_HOLD) {
            /* the family member is gone: stop cancelling (a cancelled line that is still there
             * shows again as a peak with its member, and comes back) */
            l->on = 0;
        }
    }
}

void det_interf_frame(torsio_detector *det, double med)
{
    moving_line(det, med);
    family_lines(det, med);
}

/* A line of the stator-frequency family k f1 (k = 1, 2, 6, 12) within its tolerance of f:
 * max(FAM_TOL_HZ, a quarter resolution) for the peak's position, plus F1_TOL_HZ per harmonic
 * order for the error of the f1 given. */
#define F1_TOL_HZ 0.05 /* [Hz]: a PLL's or controller's f1 error, multiplied by k */
#define F1_HOLD_S 1.0  /* an f1 inferred from the probes explains its lines this long [s] */

/* The stator frequency: given, else inferred from the probes within F1_HOLD_S; 0 if neither. */
static double f1_now(const torsio_detector *det)
{
    if (det->f1_hz > 0.0)
        return det->f1_hz;
    if (det->f1_inf > 0.0 &&
        (double)(det->nblocks - det->f1_inf_blk) * det->H / det->fd <= F1_HOLD_S)
        return det->f1_inf;
    return 0.0;
}

static int stator_line(const torsio_detector *det, double f)
{
    static const double k_f1[4] = {1.0, 2.0, 6.0, 12.0};
    double f1 = f1_now(det);
    if (!(f1 > 0.0))
        return 0;
    double tol0 = fmax(FAM_TOL_HZ, 0.25 * det->res);
    for (int i = 0; i < 4; i++)
        if (fabs(f - k_f1[i] * f1) <= tol0 + k_f1[i] * F1_TOL_HZ)
            return 1;
    return 0;
}

/* f near the band: within the cancellers' reach (three block resolutions beyond its edges). */
static int near_band(const torsio_detector *det, double f)
{
    return f > det->band_lo - 3.0 * det->res && f < det->band_hi + 3.0 * det->res &&
           f < 0.45 * det->fd;
}

/* f1 family probes. A line at f in the band may be the phase-sensor offset line at f1 (or the
 * gain-mismatch line at 2 f1); the inverter then puts lines at 6 f1 and 12 f1 (in dq currents),
 * far above the decimated band but in the input. Over one block length (Hann window; 7.6 Hz
 * resolution at 5 kHz) the input is heterodyned at 6 f, 12 f and 3 f (= 6 f1 when f is 2 f1),
 * f the strongest peak over half the limit when the probe started; a probe whose power over the
 * hop exceeds PEAK_K x what the white noise gives (a line, e^-30 by chance) makes f (or f / 2)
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
typedef long long v4di __attribute__((vector_size(32)));
/* The same steps with two probes per AVX vector {re, im, re, im} where the CPU has AVX: the
 * product p r as {pr, pr} {rr, ri} + {pi, pi} {-ri, rr} (pi (-ri) = -(pi ri) exactly, and
 * x + (-y) is x - y), x conj(p) as x p with the sign of its imaginary lanes flipped; no FMA. */
__attribute__((target("avx"))) static void probe_steps_avx(probe_regs *s, const float *q, size_t j0,
                                                           size_t j1)
{
    v4df pa = {s->pr[0], s->pi[0], s->pr[1], s->pi[1]},
         pb = {s->pr[2], s->pi[2], s->pr[3], s->pi[3]};
    const v4df ra = {s->rr[0], s->ri[0], s->rr[1], s->ri[1]},
               rb = {s->rr[2], s->ri[2], s->rr[3], s->ri[3]};
    const v4df sa = {-s->ri[0], s->rr[0], -s->ri[1], s->rr[1]},
               sb = {-s->ri[2], s->rr[2], -s->ri[3], s->rr[3]};
    v4df aa = {s->ar[0], s->ai[0], s->ar[1], s->ai[1]},
         ab = {s->ar[2], s->ai[2], s->ar[3], s->ai[3]};
    const v4di neg_im = {0, (long long)0x8000000000000000ull, 0, (long long)0x8000000000000000ull};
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
        aa += (v4df)((v4di)(vx * pa) ^ neg_im);
        ab += (v4df)((v4di)(vx * pb) ^ neg_im);
        pa = __builtin_shufflevector(pa, pa, 0, 0, 2, 2) * ra +
             __builtin_shufflevector(pa, pa, 1, 1, 3, 3) * sa;
        pb = __builtin_shufflevector(pb, pb, 0, 0, 2, 2) * rb +
             __builtin_shufflevector(pb, pb, 1, 1, 3, 3) * sb;
    }
    s->ar[0] = aa[0], s->ai[0] = aa[1], s->ar[1] = aa[2], s->ai[1] = aa[3];
    s->ar[2] = ab[0], s->ai[2] = ab[1], s->ar[3] = ab[2], s->ai[3] = ab[3];
    s->pr[0] = pa[0], s->pi[0] = pa[1], s->pr[1] = pa[2], s->pi[1] = pa[3];
    s->pr[2] = pb[0], s->pi[2] = pb[1], s->pr[3] = pb[2], s->pi[3] = pb[3];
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
    int slip_ctx = det->fl[TORSIO_EV_SLIP - 1].up ||
                   (det->slip_last_evidence >= 0 &&
                    det->pos - det->slip_last_evidence < (int64_t)(SLIP_CTX_S * det->fs));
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
        for (int k = 0; k < 3; k++) {
            /* a line at 6 f is 18 f1, not 6 f1, when 6 f1 stands at 2 f too (f = 3 f1: f1 would
             * be read as 3 f1, its lines explained there and its real f1 line never) */
            if (k == 0 && ratio2 > PEAK_K)
                continue;
            if (ratio[k] > PEAK_K) {
                double F = mult[k] * det->pr_f;
                double complex a = det->pr_acc[k];
                /* the line's offset from F: the phase turned between the two halves of the
                 * window, whose Hann-weighted centres lie 0.2974 L apart (L (1/4 + 1/pi^2)
                 * from either end); F is 6 f1 (12 f1 for the second probe) */
                double complex h1 = det->pr_half[k], h2 = a - h1;
                double res = det->fs / (double)det->pr_L;
                double dF = carg(h2 * conj(h1)) / (2.0 * M_PI * 0.2974) * res;
                det->f1_inf = (F + clampd(dF, -0.5 * res, 0.5 * res)) / (k == 1 ? 12.0 : 6.0);
                det->f1_inf_blk = det->nblocks;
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
void det_interf_stator(torsio_detector *det)
{
    static const double k_f1[N_F1] = {1.0, 2.0, 6.0, 12.0};
    double f1 = f1_now(det);
    for (int i = 0; i < N_F1; i++) {
        line_canc *l = &det->line[MAX_LINE + i];
        double f = k_f1[i] * f1;
        if (!near_band(det, f)) {
            l->on = 0;
            continue;
        }
        if (!l->on) {
            line_on(det, l, f, 0);
            l->given = 1;
        }
        l->f = l->f0 = f;
    }
}

int det_interf_explained(const torsio_detector *det, double f)
{
    if (stator_line(det, f))
        return 1;
    if (det->sweep_hz > 0.0) { /* a moving line seen by the wideband spectra, extrapolated */
        double fl = sweep_at(det, det->ndec);
        /* the line, and the members of its family (6 f1 with 12 f1, f1 with 2 f1) */
        if (fabs(f - fl) < SWEEP_TOL_HZ || fabs(f - 2.0 * fl) < 2.0 * SWEEP_TOL_HZ ||
            fabs(f - 0.5 * fl) < SWEEP_TOL_HZ)
            return 1;
    }
    for (int i = 0; i < MAX_LINE; i++) {
        const line_canc *l = &det->line[i];
        if (!l->on)
            continue;
        int settle = (double)l->age * det->H / det->fd < LINE_SETTLE_S;
        double tol = settle ? det->res : 0.25 * det->res;
        if (fabs(f - l->f) < tol)
            return 1;
    }
    return 0;
}
