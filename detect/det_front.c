/* Spectral front end of the detector: polyphase FIR decimation (windowed sinc, DEC_K taps per
 * phase) from f_s to f_d ~ 500 Hz, the cancellers of explained stationary lines (complex LMS on
 * a known phasor, Widrow's adaptive noise canceller with a sinusoidal reference), overlapping
 * blocks (about seven periods of the mode, hop a third) with a quadratic trend removed by least
 * squares (commanded ramps are piecewise linear), Hann-windowed, through a Goertzel bank across
 * the band plus guard bins and out-of-band noise probes (Goertzel state lives within one block,
 * as in spandsp's dtmf.c, so nothing drifts over a 24 h run), and a 0.4 s FFTW r2c spectrum every
 * 0.2 s for the white noise floor (median bin, input-referred through the decimation filter).
 * FFTW's planner is not thread-safe: planning and destroying take the library's planner lock
 * (fftw_lock.h), shared with the phase transform. */
#include "det_internal.h"
#include "fftw_lock.h"

static void hinge_gains(torsio_detector *det);

/* The front end's tables made in create (and clone): the wideband FFT's plan and buffers, and
 * the guards' hinge gains (hinge_gains) */
int det_fft_plan(torsio_detector *det)
{
    hinge_gains(det);
    det->fin = fftw_malloc(sizeof(double) * (size_t)det->NF);
    det->fout = fftw_malloc(sizeof(fftw_complex) * (size_t)(det->NF / 2 + 1));
    if (!det->fin || !det->fout)
        return TORSIO_DETECT_ERR_NOMEM;
    torsio_fftw_lock();
    det->plan = fftw_plan_dft_r2c_1d(det->NF, det->fin, det->fout, FFTW_ESTIMATE);
    torsio_fftw_unlock();
    /* do_fft's sum of (n - tm)^2 over the frame, in the order do_fft summed it */
    const double tm = 0.5 * (det->NF - 1);
    det->fft_tt = 0.0;
    for (int n = 0; n < det->NF; n++)
        det->fft_tt += (n - tm) * (n - tm);
    return det->plan ? 0 : TORSIO_DETECT_ERR_NOMEM;
}

void det_fft_unplan(torsio_detector *det)
{
    torsio_fftw_lock();
    if (det->plan)
        fftw_destroy_plan(det->plan);
    torsio_fftw_unlock();
    det->plan = NULL;
    if (det->fin)
        fftw_free(det->fin);
    if (det->fout)
        fftw_free(det->fout);
    det->fin = NULL;
    det->fout = NULL;
}

/* ln I0(u) (Abramowitz & Stegun 9.8.1, 9.8.2) */
double det_log_i0(double u)
{
    if (u < 3.75) {
        double t = (u / 3.75) * (u / 3.75);
        return log(1.0 +
                   t * (3.5156229 +
                        t * (3.0899424 +
                             t * (1.2067492 + t * (0.2659732 + t * (0.0360768 + t * 0.0045813))))));
    }
    double t = 3.75 / u;
    double p = 0.39894228 +
               t * (0.01328592 +
                    t * (0.00225319 +
                         t * (-0.00157565 +
                              t * (0.00916281 +
                                   t * (-0.02057706 +
                                        t * (0.02635537 + t * (-0.01647633 + t * 0.00392377)))))));
    return u - 0.5 * log(u) + log(p);
}

/* One partition of v[0..n) about p, in index order: those under p into lo, those over into hi
 * (their counts into *nl, *nh; NaN and p itself in neither), without data-dependent branches (a
 * branch on each comparison mispredicts half the time on noise-floor values). */
static void part_plain(const float *v, int n, float p, float *lo, float *hi, int *nl, int *nh)
{
    int a = 0, b = 0;
    for (int i = 0; i < n; i++) {
        float x = v[i];
        lo[a] = x;
        hi[b] = x;
        a += x < p;
        b += x > p;
    }
    *nl = a, *nh = b;
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#include <immintrin.h>
/* The lanes of a mask of 8, in order, as 4-bit indices (lane 0 in the low nibble). */
static const unsigned pack_lanes[256] = {
    0x00000000u, 0x00000000u, 0x00000001u, 0x00000010u, 0x00000002u, 0x00000020u, 0x00000021u,
    0x00000210u, 0x00000003u, 0x00000030u, 0x00000031u, 0x00000310u, 0x00000032u, 0x00000320u,
    0x00000321u, 0x00003210u, 0x00000004u, 0x00000040u, 0x00000041u, 0x00000410u, 0x00000042u,
    0x00000420u, 0x00000421u, 0x00004210u, 0x00000043u, 0x00000430u, 0x00000431u, 0x00004310u,
    0x00000432u, 0x00004320u, 0x00004321u, 0x00043210u, 0x00000005u, 0x00000050u, 0x00000051u,
    0x00000510u, 0x00000052u, 0x00000520u, 0x00000521u, 0x00005210u, 0x00000053u, 0x00000530u,
    0x00000531u, 0x00005310u, 0x00000532u, 0x00005320u, 0x00005321u, 0x00053210u, 0x00000054u,
    0x00000540u, 0x00000541u, 0x00005410u, 0x00000542u, 0x00005420u, 0x00005421u, 0x00054210u,
    0x00000543u, 0x00005430u, 0x00005431u, 0x00054310u, 0x00005432u, 0x00054320u, 0x00054321u,
    0x00543210u, 0x00000006u, 0x00000060u, 0x00000061u, 0x00000610u, 0x00000062u, 0x00000620u,
    0x00000621u, 0x00006210u, 0x00000063u, 0x00000630u, 0x00000631u, 0x00006310u, 0x00000632u,
    0x00006320u, 0x00006321u, 0x00063210u, 0x00000064u, 0x00000640u, 0x00000641u, 0x00006410u,
    0x00000642u, 0x00006420u, 0x00006421u, 0x00064210u, 0x00000643u, 0x00006430u, 0x00006431u,
    0x00064310u, 0x00006432u, 0x00064320u, 0x00064321u, 0x00643210u, 0x00000065u, 0x00000650u,
    0x00000651u, 0x00006510u, 0x00000652u, 0x00006520u, 0x00006521u, 0x00065210u, 0x00000653u,
    0x00006530u, 0x00006531u, 0x00065310u, 0x00006532u, 0x00065320u, 0x00065321u, 0x00653210u,
    0x00000654u, 0x00006540u, 0x00006541u, 0x00065410u, 0x00006542u, 0x00065420u, 0x00065421u,
    0x00654210u, 0x00006543u, 0x00065430u, 0x00065431u, 0x00654310u, 0x00065432u, 0x00654320u,
    0x00654321u, 0x06543210u, 0x00000007u, 0x00000070u, 0x00000071u, 0x00000710u, 0x00000072u,
    0x00000720u, 0x00000721u, 0x00007210u, 0x00000073u, 0x00000730u, 0x00000731u, 0x00007310u,
    0x00000732u, 0x00007320u, 0x00007321u, 0x00073210u, 0x00000074u, 0x00000740u, 0x00000741u,
    0x00007410u, 0x00000742u, 0x00007420u, 0x00007421u, 0x00074210u, 0x00000743u, 0x00007430u,
    0x00007431u, 0x00074310u, 0x00007432u, 0x00074320u, 0x00074321u, 0x00743210u, 0x00000075u,
    0x00000750u, 0x00000751u, 0x00007510u, 0x00000752u, 0x00007520u, 0x00007521u, 0x00075210u,
    0x00000753u, 0x00007530u, 0x00007531u, 0x00075310u, 0x00007532u, 0x00075320u, 0x00075321u,
    0x00753210u, 0x00000754u, 0x00007540u, 0x00007541u, 0x00075410u, 0x00007542u, 0x00075420u,
    0x00075421u, 0x00754210u, 0x00007543u, 0x00075430u, 0x00075431u, 0x00754310u, 0x00075432u,
    0x00754320u, 0x00754321u, 0x07543210u, 0x00000076u, 0x00000760u, 0x00000761u, 0x00007610u,
    0x00000762u, 0x00007620u, 0x00007621u, 0x00076210u, 0x00000763u, 0x00007630u, 0x00007631u,
    0x00076310u, 0x00007632u, 0x00076320u, 0x00076321u, 0x00763210u, 0x00000764u, 0x00007640u,
    0x00007641u, 0x00076410u, 0x00007642u, 0x00076420u, 0x00076421u, 0x00764210u, 0x00007643u,
    0x00076430u, 0x00076431u, 0x00764310u, 0x00076432u, 0x00764320u, 0x00764321u, 0x07643210u,
    0x00000765u, 0x00007650u, 0x00007651u, 0x00076510u, 0x00007652u, 0x00076520u, 0x00076521u,
    0x00765210u, 0x00007653u, 0x00076530u, 0x00076531u, 0x00765310u, 0x00076532u, 0x00765320u,
    0x00765321u, 0x07653210u, 0x00007654u, 0x00076540u, 0x00076541u, 0x00765410u, 0x00076542u,
    0x00765420u, 0x00765421u, 0x07654210u, 0x00076543u, 0x00765430u, 0x00765431u, 0x07654310u,
    0x00765432u, 0x07654320u, 0x07654321u, 0x76543210u,
};

/* part_plain eight at a time: each comparison's lanes packed to the front in order (the same
 * elements in the same order as part_plain writes them; ordered comparisons, so NaN in neither),
 * then the tail one by one. lo and hi have room for 7 floats past n (the packed stores are
 * whole vectors). */
__attribute__((target("avx2,popcnt"))) static void part_avx2(const float *v, int n, float p,
                                                             float *lo, float *hi, int *nl, int *nh)
{
    const __m256 pv = _mm256_set1_ps(p);
    const __m256i sh = _mm256_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28), m7 = _mm256_set1_epi32(7);
    int a = 0, b = 0, i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m256 x = _mm256_loadu_ps(v + i);
        const unsigned ml = (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(x, pv, _CMP_LT_OQ));
        const unsigned mh = (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(x, pv, _CMP_GT_OQ));
        const __m256i il =
            _mm256_and_si256(_mm256_srlv_epi32(_mm256_set1_epi32((int)pack_lanes[ml]), sh), m7);
        const __m256i ih =
            _mm256_and_si256(_mm256_srlv_epi32(_mm256_set1_epi32((int)pack_lanes[mh]), sh), m7);
        _mm256_storeu_ps(lo + a, _mm256_permutevar8x32_ps(x, il));
        _mm256_storeu_ps(hi + b, _mm256_permutevar8x32_ps(x, ih));
        a += __builtin_popcount(ml);
        b += __builtin_popcount(mh);
    }
    for (; i < n; i++) {
        float x = v[i];
        lo[a] = x;
        hi[b] = x;
        a += x < p;
        b += x > p;
    }
    *nl = a, *nh = b;
}
#define SELECT_AVX2 1
#else
#define SELECT_AVX2 0
#endif

/* k-th smallest of v[0..n), n <= NFFT_MAX / 2 (v is used as scratch): quickselect partitioning
 * into two buffers; the pivot is the median of three. variant -1: the fastest partition the CPU
 * has, 0: the scalar one, 1: AVX2 (NaN returned where the CPU lacks it); all the same value. */
float det_select_k_variant(float *v, int n, int k, int variant)
{
    float lo_b[NFFT_MAX / 2 + 8], hi_b[NFFT_MAX / 2 + 8];
    int avx2 = 0;
#if SELECT_AVX2
    avx2 = variant != 0 && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt");
#endif
    if (variant > 0 && !avx2)
        return NAN;
    while (n > 2) {
        float a = v[0], b = v[n / 2], c = v[n - 1];
        float p = a < b ? (b < c ? b : (a < c ? c : a)) : (a < c ? a : (b < c ? c : b));
        int nl, nh, ne;
#if SELECT_AVX2
        if (avx2)
            part_avx2(v, n, p, lo_b, hi_b, &nl, &nh);
        else
#endif
            part_plain(v, n, p, lo_b, hi_b, &nl, &nh);
        ne = n - nl - nh; /* equal to the pivot */
        if (k < nl) {
            memcpy(v, lo_b, sizeof(float) * (size_t)nl);
            n = nl;
        } else if (k < nl + ne) {
            return p;
        } else {
            memcpy(v, hi_b, sizeof(float) * (size_t)nh);
            k -= nl + ne;
            n = nh;
        }
    }
    if (n == 2)
        return k == 0 ? (v[0] < v[1] ? v[0] : v[1]) : (v[0] < v[1] ? v[1] : v[0]);
    return v[0];
}

/* fftw_complex is C99 double complex here (complex.h comes first). */
static double pw(fftw_complex c) { return creal(c) * creal(c) + cimag(c) * cimag(c); }

/* sum: the frame's samples summed from zero in time order when have_sum (else summed here) */
static void do_fft(torsio_detector *det, int have_sum, double sum)
{
    int NF = det->NF;
    double mean = 0.0, slope = 0.0, tm = 0.5 * (NF - 1);
    /* the ring in time order (no index arithmetic per sample) */
    float fr[NFFT_MAX];
    {
        int r0 = det->fring_i, n1 = NF - r0;
        memcpy(fr, det->fring + r0, sizeof(float) * (size_t)n1);
        memcpy(fr + n1, det->fring, sizeof(float) * (size_t)r0);
    }
    if (have_sum) {
        mean = sum;
    } else {
        for (int n = 0; n < NF; n++)
            mean += (double)fr[n];
    }
    mean /= NF;
    /* t = n - tm counted on from -tm: half-integers under 2^52, every step exact */
    double t = -tm;
    for (int n = 0; n < NF; n++, t += 1.0)
        slope += ((double)fr[n] - mean) * t;
    slope /= det->fft_tt;
    (void)det_frame_out_variant(det->fin, fr, det->fwin, NF, mean, slope, -1);
    fftw_execute(det->plan);
    /* noise floor: median of input-referred bin powers, selected on their square roots (the
     * same order; a power of a 1e30 A input would overflow a float) */
    float scratch[NFFT_MAX / 2];
    int cnt = 0, kmax = -1;
    double pmax = 0.0;
    for (int k = det->fft_lo; k <= det->fft_hi && cnt < NFFT_MAX / 2; k++) {
        double p = pw(det->fout[k]) * (double)det->fginv[k];
        scratch[cnt++] = (float)sqrt(p);
        if (p > pmax) {
            pmax = p;
            kmax = k;
        }
    }
    if (cnt < 3)
        return;
    double med = (double)det_select_k_variant(scratch, cnt, cnt / 2, -1);
    med *= med;
    det->fl_bins = cnt;
    /* the floor is the mean of this frame's and the previous frame's median (up as fast as
     * down: a step in the noise is followed within two frames, 0.4 s) */
    double S = med / M_LN2 / det->fft_norm;
    det->S_in = det->nfft == 0 ? S : 0.5 * (S + det->S_prev);
    det->S_prev = S;
    if (kmax > 0 && pmax > 20.0 * med) {
        double a = pw(det->fout[kmax - 1]), b = pw(det->fout[kmax]), c = pw(det->fout[kmax + 1]);
        double la = log(a + 1e-30), lb = log(b + 1e-30), lc = log(c + 1e-30);
        double den = la - 2 * lb + lc, dl = den < 0 ? 0.5 * (la - lc) / den : 0.0;
        det->fft_peak_hz = (kmax + dl) * det->fd / NF;
    } else {
        det->fft_peak_hz = 0.0;
    }
    det_interf_frame(det, med);
    det->nfft++;
}

/* Cancel the explained lines from the detrended block v[0..N): per line, the block's own
 * complex amplitude against the reference (least squares for a block of several periods), its
 * average over blocks, the average subtracted; the frequency follows the rotation of the block
 * estimates against each other (a frequency error df turns them by 2 pi df per second), within
 * 1 Hz of where the line was found. The reference phase advances by one hop per block. */
#define LINE_TRACK_S 2.0 /* a canceller follows its line's frequency this long [s] */

/* re + im i, both parts exactly as given */
static inline double complex mk_cplx(double re, double im)
{
    double complex z;
    const double p[2] = {re, im};
    memcpy(&z, p, sizeof z);
    return z;
}

/* The reference of line l at the block's first sample, r0 = e^{2 pi i ph}, and its rotation per
 * decimated sample, rot = e^{2 pi i f / f_d}. */
static void line_ref(const torsio_detector *det, const line_canc *l, double *r0r, double *r0i,
                     double *qr, double *qi)
{
    /* cexp(I y) as sin y and cos y: its real part is +-0, exp of which is exactly 1, and glibc's
     * cexp returns exp(0) cos y, exp(0) sin y from the same sincos (sin y = y, cos y = 1 for
     * |y| under DBL_MIN, as sincos gives them); the same bits without cexp's classification */
    const double y0 = 2.0 * M_PI * l->ph, y1 = 2.0 * M_PI * l->f / det->fd;
    *r0r = cos(y0), *r0i = sin(y0), *qr = cos(y1), *qi = sin(y1);
}

/* r *= rot, written out as the complex product computes it for finite values (without the
 * compiler's NaN recovery branch: every value here is finite) */
#define LINE_ROT(rr, ri, qr, qi)                                                                   \
    do {                                                                                           \
        double t_ = rr * qr - ri * qi;                                                             \
        ri = rr * qi + ri * qr;                                                                    \
        rr = t_;                                                                                   \
    } while (0)

/* Line l's block estimate from acc = sum v[n] conj(r0 rot^n) (ar + ai i): its average over blocks,
 * the frequency tracking and the phase advance to the next block; returns the average, the
 * amplitude to subtract. */
static double complex line_update(torsio_detector *det, line_canc *l, double ar, double ai, int N)
{
    double complex acc = mk_cplx(ar, ai);
    double complex cb = 2.0 * acc / N, c_old = l->c;
    l->c = l->age == 0 ? cb : l->c + det->a_line * (cb - l->c);
    /* frequency from the rotation of the averaged amplitude (a tone elsewhere in the block
     * turns the block's own estimate quickly, the average hardly) */
    /* ... while the canceller settles (LINE_TRACK_S): the line is stationary, and a tone
     * that appears beside it later must not pull the reference */
    if (!l->given && l->age > 0 && l->age * det->H < LINE_TRACK_S * det->fd && cabs(l->c) > 0.0 &&
        cabs(c_old) > 0.0) {
        double df = carg(l->c * conj(c_old)) / (2.0 * M_PI) * det->fd / det->H;
        l->f = clampd(l->f + 0.25 * df, l->f0 - 1.0, l->f0 + 1.0);
    }
    l->c_last = cb;
    l->age++;
    l->ph += l->f / det->fd * det->H;
    l->ph -= floor(l->ph);
    return l->c;
}

/* The Goertzel bank's input from the ring: the block v[0..N) (on_block's work) with its quadratic trend
 * removed by least squares (t in [-1, 1]), the explained lines cancelled one after the other in
 * index order (each line's estimate from the block as the lines before it left it), windowed.
 * The loops are fused where one does not need another's result: the first lines' reference
 * phasors r0 rot^n (serial chains of complex products, the block's longest; up to PH_AHEAD of
 * them side by side) are generated in the loop of the trend's sums, the first line's estimate
 * in the loop removing the trend, each next line's estimate (and phasors, past PH_AHEAD) in the
 * loop subtracting the line before it, the last line's subtraction in the window's loop. Every value is computed by the same operations in the same order as one
 * stage after the other would (the same bits). */
/* v[n] = (v[n] - c0 - c1 t - c2 t^2) w[n], t = n dt - 1 (detrend_cancel without lines), and
 * x = (fr[n] - mean - slope (n - tm)) w[n] into v (do_fft's frame): four samples a turn in AVX
 * where the CPU has it, each sample by the same operations in the same order as the scalar loop
 * (no FMA: each product and sum rounded on its own; n exact in double), so the same bits. */
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
typedef double v4df_f __attribute__((vector_size(32)));
typedef float v4sf_w __attribute__((vector_size(16)));
__attribute__((target("avx"))) static int trend_out_avx(double *v, const float *w, int N, double dt,
                                                        double c0, double c1, double c2)
{
    const v4df_f four = {4, 4, 4, 4};
    v4df_f nv = {0, 1, 2, 3};
    int n = 0;
    for (; n + 4 <= N; n += 4, nv += four) {
        const v4df_f t = nv * dt - 1.0;
        v4df_f x;
        v4sf_w wf;
        memcpy(&x, v + n, sizeof x);
        memcpy(&wf, w + n, sizeof wf);
        x = (x - c0 - c1 * t - c2 * t * t) * __builtin_convertvector(wf, v4df_f);
        memcpy(v + n, &x, sizeof x);
    }
    return n;
}

__attribute__((target("avx"))) static int frame_out_avx(double *v, const float *fr, const float *w,
                                                        int NF, double mean, double slope,
                                                        double tm)
{
    const v4df_f four = {4, 4, 4, 4};
    v4df_f nv = {0, 1, 2, 3};
    int n = 0;
    for (; n + 4 <= NF; n += 4, nv += four) {
        v4sf_w xf, wf;
        memcpy(&xf, fr + n, sizeof xf);
        memcpy(&wf, w + n, sizeof wf);
        const v4df_f x = __builtin_convertvector(xf, v4df_f) - mean - slope * (nv - tm);
        const v4df_f y = x * __builtin_convertvector(wf, v4df_f);
        memcpy(v + n, &y, sizeof y);
    }
    return n;
}
#define FRONT_AVX 1
#else
#define FRONT_AVX 0
#endif

/* 1: the AVX loop for this variant (-1 the fastest, 0 the scalar loop, 1 AVX), 0: the scalar
 * loop, -1: AVX asked for where the CPU lacks it */
static int out_avx(int variant)
{
#if FRONT_AVX
    if (variant != 0 && __builtin_cpu_supports("avx"))
        return 1;
#endif
    return variant > 0 ? -1 : 0;
}

/* trend_out_avx's loop in one variant (tests/detector/simd.c) */
int det_trend_out_variant(double *v, const float *w, int N, double dt, double c0, double c1,
                          double c2, int variant)
{
    const int avx = out_avx(variant);
    if (avx < 0)
        return -1;
#if FRONT_AVX
    int n = avx ? trend_out_avx(v, w, N, dt, c0, c1, c2) : 0;
#else
    int n = 0;
#endif
    for (; n < N; n++) {
        double t = n * dt - 1.0;
        v[n] = (v[n] - c0 - c1 * t - c2 * t * t) * (double)w[n];
    }
    return 0;
}

/* frame_out_avx's loop in one variant, as det_trend_out_variant */
int det_frame_out_variant(double *v, const float *fr, const float *w, int NF, double mean,
                          double slope, int variant)
{
    const double tm = 0.5 * (NF - 1);
    const int avx = out_avx(variant);
    if (avx < 0)
        return -1;
#if FRONT_AVX
    int n = avx ? frame_out_avx(v, fr, w, NF, mean, slope, tm) : 0;
#else
    int n = 0;
#endif
    for (; n < NF; n++) {
        double x = (double)fr[n] - mean - slope * (n - tm);
        v[n] = x * (double)w[n];
    }
    return 0;
}

/* The lines whose phasors the trend's loop makes, side by side (independent chains of complex
 * products: the loop takes about as long for PH_AHEAD of them as for one, where one line after
 * the other each took a loop as long; round 22); each further line's are made in the loop that
 * subtracts the line before it, into the slot of the line before that (cancelled by then). */
#define PH_AHEAD 4
_Static_assert(PH_AHEAD >= 2, "the further lines take turns in the last two slots");

/* The moments of v[0..N) against 1, t, t^2 (t = n dt - 1) into m, and the phasors r0 rot^n of
 * G lines (G a constant in each instance: their chains in registers) into pr[g], pi[g] */
static inline __attribute__((always_inline)) void
moments_gen(const double *v, int N, double dt, int G, const double *r0r, const double *r0i,
            const double *qr, const double *qi, double (*pr)[BLOCK_MAX], double (*pi)[BLOCK_MAX],
            double *m)
{
    double m0 = 0, m1 = 0, m2 = 0, rr[PH_AHEAD], ri[PH_AHEAD];
    for (int g = 0; g < G; g++)
        rr[g] = r0r[g], ri[g] = r0i[g];
    for (int n = 0; n < N; n++) {
        double x = v[n], t = n * dt - 1.0;
        m0 += x;
        m1 += x * t;
        m2 += x * t * t;
        for (int g = 0; g < G; g++) {
            pr[g][n] = rr[g];
            pi[g][n] = ri[g];
            LINE_ROT(rr[g], ri[g], qr[g], qi[g]);
        }
    }
    m[0] = m0, m[1] = m1, m[2] = m2;
}

__attribute__((noinline)) static void detrend_cancel(torsio_detector *det, double *v, int N)
{
    double m[3], dt = 2.0 / (N - 1);
    {
        int r0 = det->ring_i, n1 = N - r0;
        memcpy(v, det->ring + r0, sizeof(double) * (size_t)n1);
        memcpy(v + n1, det->ring, sizeof(double) * (size_t)r0);
    }
    int on[MAX_LINE + N_F1], L = 0; /* the lines switched on, in index order */
    for (int i = 0; i < MAX_LINE + N_F1; i++)
        if (det->line[i].on)
            on[L++] = i;
    /* line j's phasors in slot j (j < PH_AHEAD), else in PH_AHEAD - 2 + (j - PH_AHEAD) % 2 */
    double pr[PH_AHEAD][BLOCK_MAX], pi[PH_AHEAD][BLOCK_MAX];
    const int G = L < PH_AHEAD ? L : PH_AHEAD;
    {
        double r0r[PH_AHEAD], r0i[PH_AHEAD], qr[PH_AHEAD], qi[PH_AHEAD];
        for (int g = 0; g < G; g++)
            line_ref(det, &det->line[on[g]], &r0r[g], &r0i[g], &qr[g], &qi[g]);
        switch (G) {
        case 0: moments_gen(v, N, dt, 0, r0r, r0i, qr, qi, pr, pi, m); break;
        case 1: moments_gen(v, N, dt, 1, r0r, r0i, qr, qi, pr, pi, m); break;
        case 2: moments_gen(v, N, dt, 2, r0r, r0i, qr, qi, pr, pi, m); break;
        case 3: moments_gen(v, N, dt, 3, r0r, r0i, qr, qi, pr, pi, m); break;
        default: moments_gen(v, N, dt, PH_AHEAD, r0r, r0i, qr, qi, pr, pi, m);
        }
    }
    const double m0 = m[0], m1 = m[1], m2 = m[2];
    double c0 = det->ginv[0][0] * m0 + det->ginv[0][1] * m1 + det->ginv[0][2] * m2;
    double c1 = det->ginv[1][0] * m0 + det->ginv[1][1] * m1 + det->ginv[1][2] * m2;
    double c2 = det->ginv[2][0] * m0 + det->ginv[2][1] * m1 + det->ginv[2][2] * m2;
    if (L == 0) {
        (void)det_trend_out_variant(v, det->win, N, dt, c0, c1, c2, -1);
        return;
    }
    double ar = 0.0, ai = 0.0; /* acc += v[n] conj(r) */
    for (int n = 0; n < N; n++) {
        double t = n * dt - 1.0;
        v[n] = v[n] - c0 - c1 * t - c2 * t * t;
        ar += v[n] * pr[0][n];
        ai -= v[n] * pi[0][n];
    }
    int sa = 0; /* the slot of the line being cancelled */
    for (int j = 0;; j++) {
        const double complex c = line_update(det, &det->line[on[j]], ar, ai, N);
        const double cr = creal(c), ci = cimag(c);
        if (j + 1 == L)
            break;
        /* this line's subtraction and the next line's estimate (and phasors, past PH_AHEAD) */
        const int sb = j + 1 < PH_AHEAD ? j + 1 : PH_AHEAD - 2 + (j + 1 - PH_AHEAD) % 2;
        const double *pra = pr[sa], *pia = pi[sa];
        double *prb = pr[sb], *pib = pi[sb];
        ar = 0.0, ai = 0.0;
        if (j + 1 < PH_AHEAD) {
            for (int n = 0; n < N; n++) {
                v[n] -= cr * pra[n] - ci * pia[n]; /* creal(c r) */
                ar += v[n] * prb[n];
                ai -= v[n] * pib[n];
            }
        } else {
            double rr, ri, qr, qi;
            line_ref(det, &det->line[on[j + 1]], &rr, &ri, &qr, &qi);
            for (int n = 0; n < N; n++) {
                v[n] -= cr * pra[n] - ci * pia[n];
                prb[n] = rr;
                pib[n] = ri;
                ar += v[n] * rr;
                ai -= v[n] * ri;
                LINE_ROT(rr, ri, qr, qi);
            }
        }
        sa = sb;
    }
    {
        const double complex c = det->line[on[L - 1]].c;
        const double cr = creal(c), ci = cimag(c);
        const double *pra = pr[sa], *pia = pi[sa];
        for (int n = 0; n < N; n++) {
            v[n] -= cr * pra[n] - ci * pia[n];
            v[n] *= (double)det->win[n];
        }
    }
}
#undef LINE_ROT

/* The Goertzel recurrence s[n] = (x[n] - s[n-2]) + c s[n-1] (the subtraction does not wait for
 * the product) over v[0..N) for the bins with 2 cos(omega) in c[0..nb) (c padded with zeros to
 * whole passes), s[N-1] into s1, s[N-2] into s2. Several bins side by side in vector lanes, each
 * bin's operations the same in every variant (the same result whichever runs); two samples per
 * turn with the roles of s[n-1] and s[n-2] swapped in the second (no register copies). */
#define GSTEP(P, Q, C) Q = (x - Q) + C * P
#define GSTEP6(P, Q)                                                                               \
    GSTEP(P##0, Q##0, e0);                                                                         \
    GSTEP(P##1, Q##1, e1);                                                                         \
    GSTEP(P##2, Q##2, e2);                                                                         \
    GSTEP(P##3, Q##3, e3);                                                                         \
    GSTEP(P##4, Q##4, e4);                                                                         \
    GSTEP(P##5, Q##5, e5)
#define GOERTZEL_PASS(VT, L)                                                                       \
    for (int k0 = 0; k0 < nb; k0 += 6 * (L)) {                                                     \
        VT e0, e1, e2, e3, e4, e5, zero = {0};                                                     \
        memcpy(&e0, c + k0, sizeof e0);                                                            \
        memcpy(&e1, c + k0 + (L), sizeof e1);                                                      \
        memcpy(&e2, c + k0 + 2 * (L), sizeof e2);                                                  \
        memcpy(&e3, c + k0 + 3 * (L), sizeof e3);                                                  \
        memcpy(&e4, c + k0 + 4 * (L), sizeof e4);                                                  \
        memcpy(&e5, c + k0 + 5 * (L), sizeof e5);                                                  \
        VT p0 = zero, p1 = zero, p2 = zero, p3 = zero, p4 = zero, p5 = zero;                       \
        VT q0 = zero, q1 = zero, q2 = zero, q3 = zero, q4 = zero, q5 = zero;                       \
        int n = 0;                                                                                 \
        for (; n + 2 <= N; n += 2) {                                                               \
            VT x = v[n] - zero;                                                                    \
            GSTEP6(p, q);                                                                          \
            x = v[n + 1] - zero;                                                                   \
            GSTEP6(q, p);                                                                          \
        }                                                                                          \
        if (n < N) { /* odd N: the last sample, then the roles back */                             \
            VT x = v[n] - zero, t0 = p0, t1 = p1, t2 = p2, t3 = p3, t4 = p4, t5 = p5;              \
            GSTEP6(p, q);                                                                          \
            p0 = q0, p1 = q1, p2 = q2, p3 = q3, p4 = q4, p5 = q5;                                  \
            q0 = t0, q1 = t1, q2 = t2, q3 = t3, q4 = t4, q5 = t5;                                  \
        }                                                                                          \
        VT *o1 = (VT *)(void *)(s1 + k0), *o2 = (VT *)(void *)(s2 + k0);                           \
        memcpy(o1, &p0, sizeof p0), memcpy(o1 + 1, &p1, sizeof p1),                                \
            memcpy(o1 + 2, &p2, sizeof p2);                                                        \
        memcpy(o1 + 3, &p3, sizeof p3), memcpy(o1 + 4, &p4, sizeof p4);                            \
        memcpy(o1 + 5, &p5, sizeof p5);                                                            \
        memcpy(o2, &q0, sizeof q0), memcpy(o2 + 1, &q1, sizeof q1),                                \
            memcpy(o2 + 2, &q2, sizeof q2);                                                        \
        memcpy(o2 + 3, &q3, sizeof q3), memcpy(o2 + 4, &q4, sizeof q4);                            \
        memcpy(o2 + 5, &q5, sizeof q5);                                                            \
    }

_Static_assert(NB_PAD % 24 == 0, "the Goertzel passes read whole quads of bins");

/* Twelve bins per pass in six pairs of SSE2 lanes (the x86-64 baseline). */
static void goertzel_sse2(const double *v, int N, const double *c, int nb, double *s1, double *s2)
{
    GOERTZEL_PASS(v2df, 2)
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define DET_X86 1
typedef double v4df __attribute__((vector_size(32)));
/* Twenty-four bins per pass in six AVX quads, where the CPU has AVX (no FMA: the products and
 * sums are rounded one by one as in the SSE2 variant). */
__attribute__((target("avx"))) static void goertzel_avx(const double *v, int N, const double *c,
                                                        int nb, double *s1, double *s2)
{
    GOERTZEL_PASS(v4df, 4)
}
#else
#define DET_X86 0
#endif
#undef GOERTZEL_PASS
#undef GSTEP6
#undef GSTEP

int det_goertzel(const double *v, int N, const double *c, int nb, double *s1, double *s2,
                 int variant)
{
#if DET_X86
    if (variant != 0 && __builtin_cpu_supports("avx")) {
        goertzel_avx(v, N, c, nb, s1, s2);
        return 0;
    }
#endif
    if (variant > 0)
        return -1; /* no AVX here */
    goertzel_sse2(v, N, c, nb, s1, s2);
    return 0;
}

/* Bank bin b's block value from the Goertzel states s[N-1], s[N-2] (its phase and gain made
 * in the plan). */
static inline double complex bin_z(const torsio_detector *det, int b, double s1, double s2)
{
    return (s1 - det->bin_e[b] * s2) * det->bin_g[b];
}

static inline double pow2(double complex z) { return creal(z) * creal(z) + cimag(z) * cimag(z); }

/* The Goertzel bank over the windowed block v (det->N samples) into bk->x2, bk->z. */
static void bank_of(const torsio_detector *det, const double *v, det_block *bk)
{
    double *x2 = bk->x2;
    double complex *z = bk->z;
    const int nb = det->M + N_GUARD + N_PROBE;
    double s1[NB_PAD], s2[NB_PAD]; /* s[N-1], s[N-2] per bin */
    det_goertzel(v, det->N, det->bin_c, nb, s1, s2, -1);
    for (int bb = 0; bb < nb; bb++) {
        z[bb] = bin_z(det, bb, s1[bb], s2[bb]);
        x2[bb] = pow2(z[bb]);
    }
}

/* Goertzel bank over the current block (ring) into bk->x2, bk->z; the windowed block into
 * work[0..N). */
static void block_bank(torsio_detector *det, det_block *bk, double *work)
{
    detrend_cancel(det, work, det->N);
    bank_of(det, work, bk); /* fresh Goertzel state per block */
}

/* A guard bin this many times the white floor marks a sloped block (exponential noise power
 * exceeds it with p = e^-8, the transient test's own factor) */
#define SLOPE_GUARD 8.0

/* A block whose guard bins show a transient: either guard over SLOPE_GUARD x the block's noise
 * (sloped within the slip context, det_side_bank; cleaned outside it, on_block) */
static int guards_hot(const torsio_detector *det, const det_block *bk)
{
    return fmax(bk->x2[det->M], bk->x2[det->M + 1]) > SLOPE_GUARD * bk->pn_tr;
}

/* In a sloped block within the slip context (det_slip_context), the bank's grid continued 2 resolutions beyond each side, over the same
 * windowed block (work, left by block_bank), into bk->xs. */
void det_side_bank(torsio_detector *det, det_block *bk, const double *work)
{
    const int ns = det->n_side;
    bk->sloped = bk->trusted && guards_hot(det, bk) && det_slip_context(det);
    if (!bk->sloped)
        return;
    double s1[NS_PAD], s2[NS_PAD];
    det_goertzel(work, det->N, det->side_c, NS_PAD, s1, s2, -1);
    for (int i = 0; i < 2 * ns; i++) {
        bk->xs[i] = pow2((s1[i] - det->side_e[i] * s2[i]) * det->side_g[i]);
    }
}

/* The spike threshold of the conditioning follows the noise floor: SPIKE_K standard deviations
 * of the input-referred white noise, at least SPIKE_MIN_A. */
#define SPIKE_K     8.0
#define SPIKE_MIN_A 5.0 /* [A]: a few ADC steps of a 12-bit +-2 kA converter */

/* A block or frame ending now is untrusted when a gap frame lies within span input samples. */
static int trusted(const torsio_detector *det, int64_t span)
{
    return det->last_bad < 0 || det->pos - det->last_bad > span + det->trust_in;
}

/* a < b ? a : b and a > b ? a : b, without a branch: SSE2's minsd and maxsd are exactly these
 * (the compiler may branch on the conditional expression, which mispredicts on noise) */
#if defined(__SSE2__)
#include <emmintrin.h>
static inline double min_lt(double a, double b)
{
    return _mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(a), _mm_set_sd(b)));
}
static inline double max_gt(double a, double b)
{
    return _mm_cvtsd_f64(_mm_max_sd(_mm_set_sd(a), _mm_set_sd(b)));
}
#else
static inline double min_lt(double a, double b) { return a < b ? a : b; }
static inline double max_gt(double a, double b) { return a > b ? a : b; }
#endif

/* Sorts eight values ascending: Batcher's odd-even merge network (19 compare-exchanges, no
 * data-dependent branch; the values are finite). */
static void sort8(double *v)
{
    double v0 = v[0], v1 = v[1], v2 = v[2], v3 = v[3], v4 = v[4], v5 = v[5], v6 = v[6], v7 = v[7];
#define CSWAP(a, b)                                                                                \
    do {                                                                                           \
        double lo_ = min_lt(a, b), hi_ = max_gt(b, a);                                             \
        a = lo_;                                                                                   \
        b = hi_;                                                                                   \
    } while (0)
    CSWAP(v0, v1);
    CSWAP(v2, v3);
    CSWAP(v4, v5);
    CSWAP(v6, v7);
    CSWAP(v0, v2);
    CSWAP(v1, v3);
    CSWAP(v4, v6);
    CSWAP(v5, v7);
    CSWAP(v1, v2);
    CSWAP(v5, v6);
    CSWAP(v0, v4);
    CSWAP(v1, v5);
    CSWAP(v2, v6);
    CSWAP(v3, v7);
    CSWAP(v2, v4);
    CSWAP(v3, v5);
    CSWAP(v1, v2);
    CSWAP(v3, v4);
    CSWAP(v5, v6);
#undef CSWAP
    v[0] = v0, v[1] = v1, v[2] = v2, v[3] = v3, v[4] = v4, v[5] = v5, v[6] = v6, v[7] = v7;
}

_Static_assert(offsetof(det_block, z) == sizeof(double) * NB_PAD &&
                   offsetof(det_block, pn) ==
                       offsetof(det_block, z) + sizeof(double complex) * NB_PAD,
               "on_block zeroes a det_block as x2, z, then the fields from pn on");

#define K_PROBE 4.8 /* the probes' median's degrees of freedom, exact for N_PROBE 8 (above) */
_Static_assert(N_PROBE == 8, "K_PROBE is derived for the median of 8 probes");

/* (round 14) A broadband transient outside the mode: the corner of a commanded ramp, the dips of
 * a slip the slip path has not recognised, which put a 1/f^2 .. 1/f^4 spectrum over the guards
 * and the band, so that the decision is held (det_decide.c) or the floor inflated. Such a
 * current is piecewise linear over a block (the controller's ramps and the dip's fall and
 * recovery, each tens of ms long): the block less its quadratic trend is fitted by a hinge
 * (t - t_j)_+ at the sample j that takes the most energy, by least squares beside the trend
 * (matching pursuit: up to TR_HINGES hinges, each on what the one before left), and the hinge is
 * subtracted before the window. A hinge cannot hold a tone: its spectrum falls as 1/f^2, and
 * over a block of seven periods of the mode the hinge fitted takes at most 5 % of a tone's power
 * at the candidate (1.6 % in 99 % of blocks), two hinges at most 11 % (6 %) (the tone's windowed
 * power through the same fits, over 44 000 transient blocks of the tune sets, trans14). The
 * cleaned block replaces the block only when the cleaned block's guards and probes are back at
 * the white floor (TR_WHITE): a transient the hinges do not describe keeps its block as it was,
 * and its hold (det_decide.c). Within the slip context the local floor (det_side_bank) reads the
 * transient's own spectrum instead, and the block is left as it is. */
#define TR_HINGES 2 /* hinges at most: the second takes a dip's fall and recovery in one block */
/* The cleaned block stands for the block when both guards and the probes' median are under
 * TR_WHITE x the white floor: a bin of white noise exceeds it with p = e^-3 (5 %), the probes'
 * median of 8 practically never. The cleaned block's guards under SLOPE_GUARD x its own probes
 * (still lifted by the transient's rest) took blocks whose transient's tail was still in the
 * band (ctl13 tune false alarms 18 -> 25, ctl14 quiet 4 -> 5, std tune 87 -> 89); 4 x the white
 * floor: ctl13 recall 0.392 against 0.416 at 3; 2: 0.424, latency 538 against 357 ms. */
#define TR_WHITE 3.0

/* Fits and subtracts from u[0..N) (orthogonal to 1, t, t^2 up to the line cancellers) the hinge
 * h_j[n] = (n - j)_+, orthogonalised against the quadratic trend, that takes the most energy;
 * returns that energy (the sum of squares taken from u; 0: none fitted). */
static double sub_hinge(const torsio_detector *det, double *u, int N)
{
    const double dt = 2.0 / (N - 1);
    double mu[3] = {0, 0, 0}; /* the block's moments against 1, t, t^2 */
    for (int n = 0; n < N; n++) {
        double t = n * dt - 1.0;
        mu[0] += u[n], mu[1] += u[n] * t, mu[2] += u[n] * t * t;
    }
    /* suffix sums over n > j: of u, n u, t^p and n t^p */
    double a0 = 0, a1 = 0, t0[3] = {0, 0, 0}, t1[3] = {0, 0, 0}, best = 0.0, bc[3] = {0, 0, 0};
    double ba = 0.0;
    int bj = -1;
    for (int j = N - 2; j >= 1; j--) {
        {
            const int n = j + 1;
            const double t = n * dt - 1.0, tp[3] = {1.0, t, t * t};
            a0 += u[n], a1 += n * u[n];
            for (int p = 0; p < 3; p++)
                t0[p] += tp[p], t1[p] += n * tp[p];
        }
        if (j > N - 3)
            continue;
        double m[3], c[3], L = N - 1 - j, hh = L * (L + 1) * (2 * L + 1) / 6.0, ph = 0, pu = 0;
        for (int p = 0; p < 3; p++)
            m[p] = t1[p] - j * t0[p];
        for (int p = 0; p < 3; p++) {
            c[p] = det->ginv[p][0] * m[0] + det->ginv[p][1] * m[1] + det->ginv[p][2] * m[2];
            ph += c[p] * m[p];
            pu += c[p] * mu[p];
        }
        double nrm = hh - ph, cu = (a1 - j * a0) - pu;
        if (!(nrm > 1e-9 * hh))
            continue;
        double sc = cu * cu / nrm;
        if (sc > best) {
            best = sc, bj = j, ba = cu / nrm;
            memcpy(bc, c, sizeof bc);
        }
    }
    if (bj < 0)
        return 0.0;
    for (int n = 0; n < N; n++) {
        double t = n * dt - 1.0, h = n > bj ? (double)(n - bj) : 0.0;
        u[n] -= ba * (h - bc[0] - bc[1] * t - bc[2] * t * t);
    }
    return best;
}

/* The most one hinge of unit norm moves each guard's amplitude (det->tr_kap, in create): for
 * every sample j sub_hinge may fit, h_j less its quadratic trend, windowed, through the guard's
 * Goertzel bin, over the hinge's norm. A hinge's spectrum falls as 1/f^2, so a guard (two
 * resolutions outside the band) takes little of it: on the default drive (N 66) the lower guard
 * 0.043 and the upper 0.0068, against 0.174 for a tone at the guard's own frequency. */
static void hinge_gains(torsio_detector *det)
{
    const int N = det->N, M = det->M;
    const double dt = 2.0 / (N - 1);
    double c[24] = {0}, s1[24], s2[24], h[BLOCK_MAX];
    memcpy(c, det->bin_c + M, sizeof(double) * N_GUARD);
    for (int g = 0; g < N_GUARD; g++)
        det->tr_kap[g] = 0.0;
    for (int j = 1; j <= N - 3; j++) {
        double m[3] = {0, 0, 0}, cc[3], nn = 0.0;
        for (int n = j + 1; n < N; n++) {
            const double t = n * dt - 1.0, x = (double)(n - j);
            m[0] += x, m[1] += x * t, m[2] += x * t * t;
        }
        for (int p = 0; p < 3; p++)
            cc[p] = det->ginv[p][0] * m[0] + det->ginv[p][1] * m[1] + det->ginv[p][2] * m[2];
        for (int n = 0; n < N; n++) {
            const double t = n * dt - 1.0;
            const double x = (n > j ? (double)(n - j) : 0.0) - cc[0] - cc[1] * t - cc[2] * t * t;
            nn += x * x;
            h[n] = x * (double)det->win[n];
        }
        if (!(nn > 0.0))
            continue;
        det_goertzel(h, N, c, 24, s1, s2, -1);
        for (int g = 0; g < N_GUARD; g++) {
            det->tr_kap[g] = fmax(det->tr_kap[g], cabs(bin_z(det, M + g, s1[g], s2[g])) / sqrt(nn));
        }
    }
}

/* The bound's rounding margin (relative): the guards and the norms are sums of at most BLOCK_MAX
 * terms, each good to about 1e-16; 1e-6 covers their error many times over and skips nothing
 * that a bound without it would keep */
#define TR_SLACK 1e-6

/* 1 when no r more hinges fitted to a block whose residual beside the trend has the sum of
 * squares e can bring every guard of power x2g[0..N_GUARD) to lim or under (the cleaned block's
 * first test): each hinge subtracted is the projection of what the ones before it left, so their
 * norms' squares sum to at most e, their norms to at most sqrt(r e), and a guard's amplitude
 * moves by at most tr_kap times that. A necessary condition of the acceptance, not a guess: the
 * cleaning it skips would have left the block as it is. */
static int hinges_hopeless(const torsio_detector *det, const double *x2g, double e, int r,
                           double lim)
{
    const double reach = sqrt(r * fmax(e, 0.0)) * (1.0 + TR_SLACK);
    const double sl = sqrt(lim) * (1.0 + TR_SLACK);
    for (int g = 0; g < N_GUARD; g++)
        if (sqrt(x2g[g]) - det->tr_kap[g] * (1.0 + TR_SLACK) * reach > sl)
            return 1;
    return 0;
}

/* (round 20) Within the slip context a probe over LINE_K x the white floor in its block holds a
 * line: a white-noise bin (exponential) exceeds LINE_K x its mean with p = e^-20. In a slip the
 * wheels run away and the stator frequency with them, so the inverter's 6 f1 and 12 f1 lines and
 * their smear sweep across the probes (ctl20 tune 000007: 6 f1 from 95 to 190 Hz in 0.4 s, lines
 * in four of the eight probes, their median 10-130 x the floor); outside it the lines stand
 * still and the probes' median of all eight is kept (a lower noise there let unexplained
 * in-band lines the line veto does not describe build faster: round 19's P3, ctl15 and ctl17
 * quiet tune 3 more flags each). LINE_K trades a coloured noise read as a line (left out, the
 * noise lower) against a weak line kept in (the noise higher). */
#define LINE_K 20.0

/* The noise per bin of a block from its probes (det_block pn, pn_tr, pn_dof; on_block): the
 * probes' median (pn_tr, the transient marks' reference) and the test's noise pn: the same,
 * and within the slip context the median of the probes no line stands in (LINE_K, above; all
 * eight when every probe is lit: a broadband event), each scaled to the mean of the median of 8
 * under white noise, never under the white floor. Returns the probes' median. */
static double block_noise(const torsio_detector *det, det_block *bk)
{
    /* the median of n exponential bins: scaled to the median of 8's mean (0.7595 of the bins'
     * mean), and the bins it is worth (relative variance 1 / K; order statistics of Exp(1)) */
    static const double sc[N_PROBE + 1] = {0.0,      0.759524, 0.759524, 0.911429, 0.911429,
                                           0.969605, 0.969605, 1.0,      1.0};
    static const double kd[N_PROBE + 1] = {K_PROBE, 1.0,   2.0,   1.923,  2.941,
                                           2.873,   3.882, 3.828, K_PROBE};
    const double pn = det->S_in * det->pn_per_S;
    double pr[N_PROBE], q[N_PROBE];
    int nq = 0;
    for (int k = 0; k < N_PROBE; k++)
        pr[k] = bk->x2[det->M + N_GUARD + k];
    if (det_slip_context(det))
        for (int k = 0; k < N_PROBE; k++)
            if (!(pr[k] > LINE_K * pn))
                q[nq++] = pr[k];
    sort8(pr);
    if (nq > 0) { /* the line-free probes by the same network, the empty places last */
        for (int k = nq; k < N_PROBE; k++)
            q[k] = HUGE_VAL;
        sort8(q);
    }
    double pmed = 0.5 * (pr[N_PROBE / 2 - 1] + pr[N_PROBE / 2]) / M_LN2;
    double pfree = pmed;
    if (nq == 0) /* outside the slip context, or every probe lit */
        nq = N_PROBE;
    else
        pfree = (nq & 1) != 0 ? q[nq / 2] * sc[nq] / M_LN2
                              : 0.5 * (q[nq / 2 - 1] + q[nq / 2]) * sc[nq] / M_LN2;
    if (!bk->trusted)
        pmed = pfree = 0.0;
    bk->pn_tr = fmax(pn, pmed);
    if (!(bk->pn_tr > 0.0))
        bk->pn_tr = 1e-12;
    bk->pn = fmax(pn, pfree);
    if (!(bk->pn > 0.0))
        bk->pn = 1e-12;
    /* the estimate's own error, as the bins of an exponential mean it is worth (relative
     * variance 1 / K): the probes' median (the mean of the 4th and 5th of 8 exponential order
     * statistics) has relative variance 0.207, K_PROBE 4.8 (kd for fewer probes); the floor's
     * median of n bins 2.08 / n (1 / (4 n f(m)^2 m^2), f(m) = 1/2 at m = ln 2 for Exp(1)):
     * K = 0.48 n per frame, twice that once the floor is the mean of two frames */
    bk->pn_dof = pfree > pn ? kd[nq] : 0.48 * det->fl_bins * (det->nfft >= 2 ? 2 : 1);
    return pmed;
}

/* A block whose guards show a transient: the hinges subtracted (above), one after the other; the
 * cleaned block and its bank replace work and bk once its guards and probes' median are
 * under TR_WHITE x the white floor. pretest 1: no hinge is fitted where hinges_hopeless shows
 * that none could pass (on_block); 0: every hinge is fitted (round 14; det_clean_block). Returns
 * the hinges fitted. */
static int clean_transient(torsio_detector *det, det_block *bk, int pretest, double *work)
{
    const int N = det->N;
    double u[BLOCK_MAX], v[BLOCK_MAX], e = 0.0;
    for (int n = 0; n < N; n++) { /* the block before the window (the Hann window has no zero) */
        u[n] = work[n] / (double)det->win[n];
        e += u[n] * u[n];
    }
    /* a line in a guard, or a transient whose guard power the hinges cannot reach: no fit */
    const double lim = TR_WHITE * det->S_in * det->pn_per_S;
    if (pretest && hinges_hopeless(det, bk->x2 + det->M, e, TR_HINGES, lim))
        return 0;
    /* the guards' and probes' coefficients, one pass of the Goertzel kernel (a line in a guard
     * is no transient: the test is done on these alone, the bank only once it passes) */
    const int M = det->M, ng = N_GUARD + N_PROBE;
    double c[24] = {0}, s1[24], s2[24];
    _Static_assert(N_GUARD + N_PROBE <= 24, "the guards and probes in one pass");
    memcpy(c, det->bin_c + M, sizeof(double) * (size_t)ng);
    det_block cb;
    memcpy(&cb, bk, sizeof cb);
    int fitted = 0;
    for (int k = 0; k < TR_HINGES; k++) {
        e -= sub_hinge(det, u, N);
        fitted++;
        for (int n = 0; n < N; n++)
            v[n] = u[n] * (double)det->win[n];
        det_goertzel(v, N, c, 24, s1, s2, -1);
        for (int i = 0; i < ng; i++)
            cb.x2[M + i] = pow2(bin_z(det, M + i, s1[i], s2[i]));
        const double pm = block_noise(det, &cb);
        if (fmax(cb.x2[M], cb.x2[M + 1]) <= lim && pm <= lim) {
            bank_of(det, v, &cb);
            block_noise(det, &cb);
            memcpy(bk, &cb, sizeof cb);
            memcpy(work, v, sizeof(double) * (size_t)N);
            return fitted;
        }
        if (pretest && k + 1 < TR_HINGES &&
            hinges_hopeless(det, cb.x2 + M, e, TR_HINGES - k - 1, lim))
            break;
    }
    return fitted;
}

int det_clean_block(torsio_detector *det, const double *u, det_block *bk, int mode, double *work)
{
    memset(bk, 0, sizeof *bk);
    for (int n = 0; n < det->N; n++)
        work[n] = u[n] * (double)det->win[n];
    bank_of(det, work, bk);
    bk->trusted = 1;
    block_noise(det, bk);
    if (mode < 0 || !guards_hot(det, bk))
        return -1;
    return clean_transient(det, bk, mode, work);
}

static void on_block(torsio_detector *det, outbuf *o)
{
    det_block bk;
    /* zeroed but for the bins the bank writes first (block_bank: x2 and z of bins 0 .. nb - 1) */
    {
        const int nb = det->M + N_GUARD + N_PROBE;
        memset(bk.x2 + nb, 0, sizeof(double) * (size_t)(NB_PAD - nb));
        memset(bk.z + nb, 0, sizeof(double complex) * (size_t)(NB_PAD - nb));
        memset(&bk.pn, 0, sizeof bk - offsetof(det_block, pn));
    }
    double work[BLOCK_MAX]; /* the windowed block the banks read */
    det_interf_stator(det);
    block_bank(det, &bk, work);
    bk.trusted = trusted(det, (int64_t)det->N * det->D);
    /* noise per bin: the wideband floor, or the probes' median if they show more (a step in
     * broadband noise, a transient) */
    block_noise(det, &bk);
    if (bk.trusted && guards_hot(det, &bk) && !det_slip_context(det))
        clean_transient(det, &bk, 1, work);
    det->pn_blk = bk.pn_tr;
    det_side_bank(det, &bk, work);
    det_track_block(det, &bk);
    det_probe_block(det, &bk);
    det_interf_block(det, o, &bk);
    if (det->ndec >= det->warm_dec && det->nfft > 0)
        det_decide_block(det, o, &bk);
}

static inline __attribute__((always_inline)) void on_dec(torsio_detector *det, outbuf *o, double yq,
                                                         double yd)
{
    int64_t k = det->ndec++;
    if (k < DEC_K)
        return; /* decimator still filling */
    const float yf = (float)yq;
    det->fring[det->fring_i] = yf;
    if (++det->fring_i == det->NF)
        det->fring_i = 0;
    /* the frame's sum as its samples arrive (the same additions in the same order as summing
     * the frame at once: frames overlap by half, NF even), off do_fft's serial path */
    det->fz += (double)yf;
    det->fc += (double)yf;
    det->fz_n++;
    if (++det->fft_cnt >= det->NF / 2 && k >= DEC_K + det->NF) {
        det->fft_cnt = 0;
        const int whole = det->fz_n == det->NF / 2, have_sum = whole && det->fc_ok;
        const double sum = det->fc;
        det->fc = det->fz;
        det->fc_ok = whole;
        det->fz = 0.0;
        det->fz_n = 0;
        if (trusted(det, (int64_t)det->NF * det->D)) {
            do_fft(det, have_sum, sum);
            /* frames up to COND_CHUNK ahead may be conditioned already: the new threshold
             * applies from there, so that it does not depend on the chunking */
            double sig = sqrt(det->S_in * det->fs);
            det_spike_thr_push(det, det->pos + COND_CHUNK, fmax(SPIKE_K * sig, SPIKE_MIN_A));
        }
    }
    det->ring[det->ring_i] = yq;
    if (++det->ring_i == det->N)
        det->ring_i = 0;
    if (++det->hop_cnt >= det->H) {
        det->hop_cnt = 0;
        if (k >= DEC_K + det->N)
            on_block(det, o);
    }
    /* slip path: 10 ms means */
    det->mq_acc += yq;
    det->mq_acc2 += yq * yq;
    det->md_acc += yd;
    if (++det->m_cnt >= det->mper) {
        double mq = det->mq_acc / det->m_cnt;
        det->m_var = fmax(det->mq_acc2 / det->m_cnt - mq * mq, 0.0);
        det_decide_mean(det, o, mq, det->md_acc / det->m_cnt);
        det_loop_mean(det, mq);
        det->mq_acc = det->mq_acc2 = det->md_acc = 0.0;
        det->m_cnt = 0;
    }
}

#define PR_RENORM 16 /* decimated outputs between renormalisations of the probe phasors */

/* |z| of a phasor kept near the unit circle (no over- or underflow: hypot's care not needed) */
static inline double unit_norm(double complex z) { return sqrt(pow2(z)); }

/* The f1 probes (det_interf.c) run over q[*done, upto) — in long pieces: their state is read only
 * by det_probe_block (in on_block) and the renormalisation, before which they are brought up to
 * date. */
static void probe_upto(torsio_detector *det, const float *q, size_t *done, size_t upto)
{
    if (upto <= *done)
        return;
    if (det->pr_on)
        det_probe_run(det, q + *done, upto - *done);
    else
        det->pr_last = (double)q[upto - 1]; /* the probes difference from here */
    *done = upto;
}

typedef float v8sf_f __attribute__((vector_size(32))); /* the DEC_K lanes of one channel */

/* Phase t's DEC_K taps, read from the stored table (det_plan_dsp keeps phases 0 .. (D+1)/2 - 1;
 * rev: a mirrored phase D-1-p, whose taps are t's in reverse lane order, exactly: the
 * windowed sinc is symmetric). The permutes are on the taps' loads, off the accumulators' chain. */
static inline __attribute__((always_inline)) void tap8(const float *t, int rev, v8sf_f *w)
{
    memcpy(w, t, sizeof *w);
    if (rev)
        *w = __builtin_shufflevector(*w, *w, 7, 6, 5, 4, 3, 2, 1, 0);
}

static inline __attribute__((always_inline)) void tap4(const float *t, int rev, v4sf *lo, v4sf *hi)
{
    v4sf a, b;
    memcpy(&a, t, sizeof a);
    memcpy(&b, t + 4, sizeof b);
    if (rev) {
        *lo = __builtin_shufflevector(b, b, 3, 2, 1, 0);
        *hi = __builtin_shufflevector(a, a, 3, 2, 1, 0);
    } else {
        *lo = a;
        *hi = b;
    }
}

/* The decimator's accumulators: DEC_K lanes per channel, the oldest output's in lane 0 (of qa,
 * or of qw when wide) */
typedef struct {
    v4sf qa, qb, da, db;
    v8sf_f qw, dw;
} dec_acc;

/* m samples of q (and d) from index i onto the accumulators, the first at the phase whose taps are
 * at t, the next phases' at t + step, t + 2 step ... (step -DEC_K through the mirrored half, rev) */
static inline __attribute__((always_inline)) void dec_run(dec_acc *a, const float *t,
                                                          ptrdiff_t step, int rev, const float *q,
                                                          const float *d, size_t i, size_t m,
                                                          int nch, int wide)
{
    if (wide) {
        if (nch == 1) {
            /* two samples a turn (the same products and sums in the same order: fewer loop
             * instructions on the per-sample path) */
            size_t j = 0;
            for (; j + 2 <= m; j += 2, t += 2 * step) {
                const float x0 = q[i + j], x1 = q[i + j + 1];
                v8sf_f xa = {x0, x0, x0, x0, x0, x0, x0, x0};
                v8sf_f xb = {x1, x1, x1, x1, x1, x1, x1, x1};
                v8sf_f tw0, tw1;
                tap8(t, rev, &tw0);
                tap8(t + step, rev, &tw1);
                a->qw += tw0 * xa;
                a->qw += tw1 * xb;
            }
            if (j < m) {
                const float xq = q[i + j];
                v8sf_f x = {xq, xq, xq, xq, xq, xq, xq, xq}, tw;
                tap8(t, rev, &tw);
                a->qw += tw * x;
            }
        } else {
            for (size_t j = 0; j < m; j++, t += step) {
                float xq = q[i + j], xd = d[i + j];
                v8sf_f vq = {xq, xq, xq, xq, xq, xq, xq, xq};
                v8sf_f vd = {xd, xd, xd, xd, xd, xd, xd, xd}, tw;
                tap8(t, rev, &tw);
                a->qw += tw * vq;
                a->dw += tw * vd;
            }
        }
    } else {
        for (size_t j = 0; j < m; j++, t += step) {
            float xq = q[i + j];
            v4sf vq = {xq, xq, xq, xq}, t0, t1;
            tap4(t, rev, &t0, &t1);
            a->qa += t0 * vq;
            a->qb += t1 * vq;
            if (nch > 1) {
                float xd = d[i + j];
                v4sf vd = {xd, xd, xd, xd};
                a->da += t0 * vd;
                a->db += t1 * vd;
            }
        }
    }
}

/* Pre-decimation (R > 1): m input samples from index i, the first at output phase p (of D = R
 * D_p), through the triangle sums; each completed sum (every R samples) onto the polyphase
 * accumulators at its phase of D_p. */
static inline __attribute__((always_inline)) void pre_run(torsio_detector *det, dec_acc *a,
                                                          const float *q, const float *d, size_t i,
                                                          size_t m, int p, int nch, int wide)
{
    const int R = det->R, Dp = det->D / R, Dh = DEC_PHASES(Dp);
    float q0 = det->pre[0][0], q1 = det->pre[0][1], d0 = det->pre[1][0], d1 = det->pre[1][1];
    size_t j = 0;
    while (j < m) {
        const int r = (p + (int)j) % R; /* place in the current R samples */
        size_t mr = (size_t)(R - r);
        if (mr > m - j)
            mr = m - j;
        /* weights r + 1 onto the next sum, R - 1 - r onto the current (exact in float) */
        float w = (float)(r + 1);
        for (size_t k = 0; k < mr; k++, w += 1.0f) {
            const float xq = q[i + j + k];
            q0 += ((float)R - w) * xq;
            q1 += w * xq;
            if (nch > 1) {
                const float xd = d[i + j + k];
                d0 += ((float)R - w) * xd;
                d1 += w * xd;
            }
        }
        j += mr;
        if ((p + (int)j) % R == 0) {
            const int pp = (p + (int)j) / R - 1; /* the completed sum's polyphase phase */
            const float yq[1] = {q0}, yd[1] = {d0};
            q0 = q1, q1 = 0.0f, d0 = d1, d1 = 0.0f;
            if (pp < Dh)
                dec_run(a, det->taps + (size_t)pp * DEC_K, DEC_K, 0, yq, yd, 0, 1, nch, wide);
            else
                dec_run(a, det->taps + (size_t)(Dp - 1 - pp) * DEC_K, -DEC_K, 1, yq, yd, 0, 1, nch,
                        wide);
        }
    }
    det->pre[0][0] = q0, det->pre[0][1] = q1, det->pre[1][0] = d0, det->pre[1][1] = d1;
}

/* Decimate n conditioned samples of q (and d when nch = 2); positions advance with them. wide: the
 * DEC_K accumulators of a channel in one 8-lane vector (AVX2) instead of two quads: the same
 * products and sums lane by lane (the same bits), half the vector instructions on the
 * decimator's chain, which shares the core with on_dec's work. */
/* The decimator's three paths, a constant in each instance of decimate_body (dec_path): the whole
 * table read forwards (D <= DEC_WHOLE: the code of the common rates as before the half table),
 * the half table (DEC_WHOLE < D <= DEC_MAX), the pre-decimation (R > 1) */
enum { DEC_PATH_WHOLE, DEC_PATH_HALF, DEC_PATH_PRE };

static int dec_path(const torsio_detector *det)
{
    if (det->R > 1)
        return DEC_PATH_PRE;
    return DEC_PHASES(det->D) < det->D ? DEC_PATH_HALF : DEC_PATH_WHOLE;
}

static inline __attribute__((always_inline)) void decimate_body(torsio_detector *det, outbuf *o,
                                                                const float *q, const float *d,
                                                                size_t n, int wide, int path)
{
    const int D = det->D, Dh = DEC_PHASES(D);
    const int nch = det->nch;
    int p = det->phase;
    size_t i = 0;
    const int64_t base = det->pos;
    size_t pdone = 0; /* samples of q the probes have seen */
    /* the accumulators in registers for the whole call (nothing else reads det->acc) */
    dec_acc a = {
        .qa = det->acc[0][0], .qb = det->acc[0][1], .da = det->acc[1][0], .db = det->acc[1][1]};
    const v4sf zero = {0, 0, 0, 0};
    const v8sf_f zero8 = {0};
    if (wide) {
        memcpy(&a.qw, det->acc[0], sizeof a.qw);
        memcpy(&a.dw, det->acc[1], sizeof a.dw);
    }
    while (i < n) {
        /* the samples up to the end of the current decimation phase: DEC_K independent
         * multiply-add chains per channel; each output's sum restarts from zero, so float
         * precision does not accumulate over a run. Phases below Dh read the table forwards,
         * the rest their mirrors backwards. */
        size_t m = (size_t)(D - p);
        if (m > n - i)
            m = n - i;
        if (path == DEC_PATH_PRE) {
            pre_run(det, &a, q, d, i, m, p, nch, wide);
        } else if (path == DEC_PATH_WHOLE) {
            dec_run(&a, det->taps + (size_t)p * DEC_K, DEC_K, 0, q, d, i, m, nch, wide);
        } else {
            size_t m1 = p < Dh ? (size_t)(Dh - p) : 0;
            if (m1 > m)
                m1 = m;
            if (m1 > 0)
                dec_run(&a, det->taps + (size_t)p * DEC_K, DEC_K, 0, q, d, i, m1, nch, wide);
            if (m > m1) {
                const int pm = p + (int)m1; /* first mirrored phase of the run */
                dec_run(&a, det->taps + (size_t)(D - 1 - pm) * DEC_K, -DEC_K, 1, q, d, i + m1,
                        m - m1, nch, wide);
            }
        }
        i += m;
        p += (int)m;
        if (p == D) {
            /* the probes' phasors back onto the unit circle every PR_RENORM outputs, at fixed
             * output indices (chunk-free; between two, |p| drifts by about 1e-15) */
            int renorm = det->ndec % PR_RENORM == 0;
            if (renorm || det->hop_cnt + 1 >= det->H)
                probe_upto(det, q, &pdone, i);
            if (det->pr_on && renorm) {
                for (int k = 0; k < 3; k++)
                    det->pr_ph[k] /= unit_norm(det->pr_ph[k]);
                det->pr_wq /= unit_norm(det->pr_wq);
            }
            /* output complete: emit, shift the accumulators, start the newest at zero (i1d's
             * stay zero with i1q alone) */
            p = 0;
            det->pos = base + (int64_t)i;
            double yq, yd;
            if (wide) {
                yq = (double)a.qw[0], yd = (double)a.dw[0];
                a.qw = __builtin_shufflevector(a.qw, zero8, 1, 2, 3, 4, 5, 6, 7, 8);
                if (nch > 1)
                    a.dw = __builtin_shufflevector(a.dw, zero8, 1, 2, 3, 4, 5, 6, 7, 8);
            } else {
                yq = (double)a.qa[0], yd = (double)a.da[0];
                a.qa = __builtin_shufflevector(a.qa, a.qb, 1, 2, 3, 4);
                a.qb = __builtin_shufflevector(a.qb, zero, 1, 2, 3, 4);
                if (nch > 1) {
                    a.da = __builtin_shufflevector(a.da, a.db, 1, 2, 3, 4);
                    a.db = __builtin_shufflevector(a.db, zero, 1, 2, 3, 4);
                }
            }
            det->phase = 0;
            on_dec(det, o, yq, yd);
        }
    }
    if (wide) {
        memcpy(det->acc[0], &a.qw, sizeof a.qw);
        memcpy(det->acc[1], &a.dw, sizeof a.dw);
    } else {
        det->acc[0][0] = a.qa, det->acc[0][1] = a.qb, det->acc[1][0] = a.da, det->acc[1][1] = a.db;
    }
    probe_upto(det, q, &pdone, n);
    det->pos = base + (int64_t)i;
    det->phase = p;
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
__attribute__((target("avx2"))) static void decimate_avx2(torsio_detector *det, outbuf *o,
                                                          const float *q, const float *d, size_t n)
{
    switch (dec_path(det)) {
    case DEC_PATH_WHOLE: decimate_body(det, o, q, d, n, 1, DEC_PATH_WHOLE); break;
    case DEC_PATH_HALF: decimate_body(det, o, q, d, n, 1, DEC_PATH_HALF); break;
    default: decimate_body(det, o, q, d, n, 1, DEC_PATH_PRE);
    }
}
#endif

int det_decimate_variant(torsio_detector *det, outbuf *o, const float *q, const float *d, size_t n,
                         int variant)
{
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    if (variant != 0 && __builtin_cpu_supports("avx2")) {
        decimate_avx2(det, o, q, d, n);
        return 0;
    }
#endif
    if (variant > 0)
        return -1; /* no AVX2 here */
    switch (dec_path(det)) {
    case DEC_PATH_WHOLE: decimate_body(det, o, q, d, n, 0, DEC_PATH_WHOLE); break;
    case DEC_PATH_HALF: decimate_body(det, o, q, d, n, 0, DEC_PATH_HALF); break;
    default: decimate_body(det, o, q, d, n, 0, DEC_PATH_PRE);
    }
    return 0;
}
