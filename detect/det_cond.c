/* Input conditioning of the detector: every frame is checked before it reaches the decimator.
 * A frame with a NaN or infinite sample, or with a sample beyond the configured range (range_A:
 * the ADC's or the physical range; a misaligned raw stream reads as such garbage), is a gap: it
 * is counted, the last accepted value is held in its place (no step into the filters), and the
 * blocks and spectra that contain it hold their decisions (det_front.c). A single-sample outlier
 * within the range (a glitch up to full scale) is repaired by the median of three: the middle
 * sample is replaced when it stands more than the spike threshold above (or below) both of its
 * neighbours, which a band-limited signal sampled at > 4 x its band never does. This delays the
 * stream by one sample.
 * i1q is not band-limited at the input rate, though: the inverter's lines (6 f1 near 1 kHz, 12 f1,
 * 18 f1 folded, several A each at high speed) make the middle sample stand above both neighbours
 * by several A every few samples. A threshold from the decimated spectra alone (which never see
 * those lines) "repaired" thousands of samples a second, and the clipping intermodulated the
 * lines into the band (24 f1 folded - 6 f1 = 50 Hz at 52 m/s: 2 A "torsion" on quiet runs). So
 * the threshold in use is the larger of the spectra's and a roughness bound set per window of
 * ROUGH_W input samples (at fixed input positions): when more than ROUGH_MAXREP samples of a
 * window stood out of their neighbours by over ROUGH_FLOOR_A (no glitch comes that often: it is
 * the signal's own shape), the bound for the next window is ROUGH_MARGIN x the most any sample
 * of the window stood out; else it is zero. The count and the maximum are exact (integers and a
 * float maximum of the same comparisons in every path): chunk-free. */
#include "det_internal.h"

#define ROUGH_MAXREP                                                                               \
    4 /* samples standing out per window beyond which the input is rough, not glitched (20 per  \
         second at 5 kHz): higher lets more ripple be clipped once, lower takes a burst of      \
         glitches for roughness (they then pass unrepaired for a window) */
#define ROUGH_FLOOR_A                                                                              \
    2.5f /* [A] half the lowest spike threshold the spectra give (SPIKE_MIN_A, det_front.c): an \
            input whose samples often stand out by this would be clipped there */
#define ROUGH_MARGIN                                                                               \
    2.0f /* the bound over the largest stand-out of a rough window: the ripple's peaks vary from \
            window to window (beating lines) */

#define GAP_HOLD_S                                                                                 \
    1e-3 /* [s] a run of bad frames up to this long (at least one frame) is held like a repaired \
            spike, the last accepted value in its place, and only a longer one is a gap whose   \
            blocks hold their decisions (round 12: a logger that drops a row or three now and   \
            then made every block around each dropped row hold, and the slip histories restart: \
            bench/stress x12_rec_csvdrop). What it trades: the held value stands for the signal \
            for at most 1 ms, under 8 % of a period at the band's 75 Hz top (the error energy   \
            of one hold within a 0.13 s block is under 0.1 % of an oscillation's); longer gaps  \
            (4 ms, 50 ms in bench/stress) are gaps as before */

static int bad_value(float x, double range) { return !(fabsf(x) <= range); } /* NaN: bad */

/* Bad frames in a row held like a repaired spike (GAP_HOLD_S): at least one. */
static int gap_hold(double fs)
{
    int n = (int)(GAP_HOLD_S * fs);
    return n > 1 ? n : 1;
}

/* Queue a new spike threshold taking effect at input index at (non-decreasing over calls). A full
 * queue (not reached: the FFT hop is at least 32 input frames) replaces its newest entry. */
void det_spike_thr_push(torsio_detector *det, int64_t at, double thr)
{
    if (det->thr_qn == THR_Q) {
        det->thr_qv[(det->thr_qh + THR_Q - 1) % THR_Q] = thr;
        return;
    }
    int k = (det->thr_qh + det->thr_qn) % THR_Q;
    det->thr_qv[k] = thr;
    det->thr_qat[k] = at;
    if (det->thr_qn++ == 0)
        det->thr_at = at;
}

/* Median-of-three repair of the middle sample b between a and c (float arithmetic, the same as
 * the fast path's, so that how the stream is cut cannot change a result). */
static float repair(float a, float b, float c, float thr, uint64_t *spikes)
{
    float lo = a < c ? a : c, hi = a < c ? c : a;
    if (b - hi > thr) {
        (*spikes)++;
        return hi;
    }
    if (lo - b > thr) {
        (*spikes)++;
        return lo;
    }
    return b;
}

/* The larger of a and b (no NaN reaches here: bad frames are held values; fmaxf may be a call). */
static inline float maxf(float a, float b) { return a > b ? a : b; }

/* How far the middle sample b stands out of its neighbours a and c (negative: between them). */
static inline float standout(float a, float b, float c)
{
    float lo = a < c ? a : c, hi = a < c ? c : a;
    return maxf(b - hi, lo - b);
}

/* Median-of-three repair of x[0..n) into q (delayed by one sample), a and b the two samples
 * before (a repaired). While nothing is repaired the repaired samples are the input ones, so a
 * piece in which no input sample stands out of its input neighbours is the input shifted by one;
 * that is checked (and the shifted input stored) a vector of samples at a time (four in SSE2
 * lanes, eight in AVX2 lanes where the CPU has them), and only a piece with a candidate runs the
 * serial repair over it (the same float comparisons either way, and the count and the maximum do
 * not depend on the order: the same result in every variant). A piece is two samples and then
 * whole vectors of either width. ... and counts into *n_rough the samples standing out by more
 * than ROUGH_FLOOR_A, the most any stood out into *s_max (the same values in the vector and the
 * serial path). */
#define SPIKE_PIECE (2 + COND_CHUNK)
/* VMAX(x, y) is x > y ? x : y per lane and VMIN(x, y) x < y ? x : y: SSE's maxps and minps are
 * exactly these (NaN or equal: y) */
#define SPIKE_REPAIR_BODY(VF, VI, L, VMAX, VMIN)                                                   \
    float a = *pa, b = *pb, smax = *s_max;                                                         \
    const float tl = ROUGH_FLOOR_A;                                                                \
    VF vt, vl;                                                                                     \
    for (int l_ = 0; l_ < (L); l_++)                                                               \
        vt[l_] = thr, vl[l_] = tl;                                                                 \
    for (size_t j = 0; j < n;) {                                                                   \
        size_t m = n - j < SPIKE_PIECE ? n - j : SPIKE_PIECE;                                      \
        const float *y = x + j;                                                                    \
        float *o = q + j;                                                                          \
        float s0 = standout(a, b, y[0]), s1 = m > 1 ? standout(b, y[0], y[1]) : -INFINITY;         \
        int hit = s0 > thr || s1 > thr;                                                            \
        int64_t nl = (s0 > tl) + (s1 > tl);                                                        \
        float sm = maxf(s0, s1);                                                                   \
        o[0] = b;                                                                                  \
        if (m > 1)                                                                                 \
            o[1] = y[0];                                                                           \
        size_t k = 2;                                                                              \
        VI h = {0}, cl = {0};                                                                      \
        VF vm;                                                                                     \
        for (int l_ = 0; l_ < (L); l_++)                                                           \
            vm[l_] = sm;                                                                           \
        for (; k + (L) <= m; k += (L)) {                                                           \
            VF va, vb, vc;                                                                         \
            memcpy(&va, y + k - 2, sizeof va);                                                     \
            memcpy(&vb, y + k - 1, sizeof vb);                                                     \
            memcpy(&vc, y + k, sizeof vc);                                                         \
            VF lo = VMIN(va, vc); /* a < c ? a : c */                                              \
            VF hi = VMAX(vc, va); /* a < c ? c : a */                                              \
            VF d1 = vb - hi, d2 = lo - vb;                                                         \
            VF so = VMAX(d1, d2);                                                                  \
            h |= so > vt;                                                                          \
            cl += so > vl; /* -1 per lane standing out */                                          \
            vm = VMAX(vm, so);                                                                     \
            memcpy(o + k, &vb, sizeof vb);                                                         \
        }                                                                                          \
        for (; k < m; k++) {                                                                       \
            float so = standout(y[k - 2], y[k - 1], y[k]);                                         \
            hit |= so > thr;                                                                       \
            nl += so > tl;                                                                         \
            sm = maxf(sm, so);                                                                     \
            o[k] = y[k - 1];                                                                       \
        }                                                                                          \
        for (int l_ = 0; l_ < (L); l_++) {                                                         \
            hit |= h[l_] != 0;                                                                     \
            nl -= cl[l_];                                                                          \
            sm = maxf(sm, vm[l_]);                                                                 \
        }                                                                                          \
        if (!hit) {                                                                                \
            a = m > 1 ? y[m - 2] : b;                                                              \
            b = y[m - 1];                                                                          \
            *n_rough += (uint64_t)nl;                                                              \
            smax = maxf(smax, sm);                                                                 \
        } else {                                                                                   \
            for (size_t i = 0; i < m; i++) {                                                       \
                float c = y[i], lo = a < c ? a : c, hi = a < c ? c : a, r = b;                     \
                float so = standout(a, b, c);                                                      \
                *n_rough += so > tl;                                                               \
                smax = maxf(smax, so);                                                             \
                if (b - hi > thr) {                                                                \
                    r = hi;                                                                        \
                    (*spikes)++;                                                                   \
                } else if (lo - b > thr) {                                                         \
                    r = lo;                                                                        \
                    (*spikes)++;                                                                   \
                }                                                                                  \
                o[i] = r;                                                                          \
                a = r;                                                                             \
                b = c;                                                                             \
            }                                                                                      \
        }                                                                                          \
        j += m;                                                                                    \
    }                                                                                              \
    *pa = a;                                                                                       \
    *pb = b;                                                                                       \
    *s_max = smax;

#if defined(__SSE2__)
#include <immintrin.h>
#define SSE_MAX(x, y) ((v4sf)_mm_max_ps((__m128)(x), (__m128)(y)))
#define SSE_MIN(x, y) ((v4sf)_mm_min_ps((__m128)(x), (__m128)(y)))
#else /* the same selections as masks */
#define SSE_MAX(x, y) ((v4sf)(((v4si)(x) & ((x) > (y))) | ((v4si)(y) & ~((x) > (y)))))
#define SSE_MIN(x, y) ((v4sf)(((v4si)(x) & ((x) < (y))) | ((v4si)(y) & ~((x) < (y)))))
#endif
static void spike_repair_sse2(float *pa, float *pb, const float *x, size_t n, float thr, float *q,
                              uint64_t *spikes, uint64_t *n_rough, float *s_max)
{
    SPIKE_REPAIR_BODY(v4sf, v4si, 4, SSE_MAX, SSE_MIN)
}

/* Any sample of x[0..n) not within +-range (NaN compares false: bad). */
static int any_bad_plain(const float *x, size_t n, float range)
{
    int bad = 0;
    for (size_t j = 0; j < n; j++)
        bad |= !(fabsf(x[j]) <= range);
    return bad;
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define COND_X86 1
typedef float v8sf __attribute__((vector_size(32)));
typedef int v8si __attribute__((vector_size(32)));
#define AVX_MAX(x, y) ((v8sf)_mm256_max_ps((__m256)(x), (__m256)(y)))
#define AVX_MIN(x, y) ((v8sf)_mm256_min_ps((__m256)(x), (__m256)(y)))
__attribute__((target("avx2"))) static void spike_repair_avx2(float *pa, float *pb, const float *x,
                                                              size_t n, float thr, float *q,
                                                              uint64_t *spikes, uint64_t *n_rough,
                                                              float *s_max)
{
    SPIKE_REPAIR_BODY(v8sf, v8si, 8, AVX_MAX, AVX_MIN)
}

__attribute__((target("avx2"))) static int any_bad_avx2(const float *x, size_t n, float range)
{
    int bad = 0;
    for (size_t j = 0; j < n; j++)
        bad |= !(fabsf(x[j]) <= range);
    return bad;
}
#else
#define COND_X86 0
#endif
#undef SPIKE_REPAIR_BODY

/* variant -1: the fastest the CPU has; 0: SSE2 lanes; 1: AVX2 lanes (-1 returned without AVX2) */
int det_spike_repair_variant(float *pa, float *pb, const float *x, size_t n, float thr, float *q,
                             uint64_t *spikes, uint64_t *n_rough, float *s_max, int variant)
{
#if COND_X86
    if (variant != 0 && __builtin_cpu_supports("avx2")) {
        spike_repair_avx2(pa, pb, x, n, thr, q, spikes, n_rough, s_max);
        return 0;
    }
#endif
    if (variant > 0)
        return -1;
    spike_repair_sse2(pa, pb, x, n, thr, q, spikes, n_rough, s_max);
    return 0;
}

static int any_bad(const float *x, size_t n, float range)
{
#if COND_X86
    if (__builtin_cpu_supports("avx2"))
        return any_bad_avx2(x, n, range);
#endif
    return any_bad_plain(x, n, range);
}

/* The threshold in use: the spectra's, or the roughness bound if higher. */
static inline float thr_now(const torsio_detector *det)
{
    return (float)(det->spike_thr > det->rough_thr ? det->spike_thr : det->rough_thr);
}

/* The end of a roughness window (the sample before input index at completed it): the bound for
 * the next from this window's count and maximum. */
static inline void rough_due(torsio_detector *det, int64_t at)
{
    if ((at & (ROUGH_W - 1)) != 0 || at <= 0 || at == det->rough_done) /* ROUGH_W: 2^k */
        return;
    det->rough_done = at;
    det->rough_thr = det->rough_n > ROUGH_MAXREP ? (double)(ROUGH_MARGIN * det->rough_max) : 0.0;
    det->rough_n = 0;
    det->rough_max = 0.0f;
}

/* Apply the queued spike thresholds due at input index at. */
static void thr_due(torsio_detector *det, int64_t at)
{
    while (at >= det->thr_at) {
        det->spike_thr = det->thr_qv[det->thr_qh];
        det->thr_qh = (det->thr_qh + 1) % THR_Q;
        det->thr_qn--;
        det->thr_at = det->thr_qn > 0 ? det->thr_qat[det->thr_qh] : INT64_MAX;
    }
}

/* The range as a float bound: the largest float f with (double)f <= range, so that |x| <= f
 * decides exactly as the double comparison of the frame-by-frame path (a float rounded up from
 * range, as (float)1e30 is, let the fast path pass samples the other rejects). */
static float range_f(double range)
{
    float f = (float)range;
    return (double)f > range ? nextafterf(f, 0.0f) : f;
}

/* The channels from n frames of nin inputs: q = x[0] (- x[rq]), d = x[di] (- x[rd]) (an index
 * < 0: not given; di < 0: no d), one float subtraction per frame as frame by frame, one pass per
 * channel. */
static inline __attribute__((always_inline)) void
form_channels(const float *x, size_t n, int nin, int rq, int di, int rd, float *q, float *d)
{
    const size_t k = (size_t)nin;
    if (rq >= 0)
        for (size_t j = 0; j < n; j++)
            q[j] = x[j * k] - x[j * k + (size_t)rq];
    else
        for (size_t j = 0; j < n; j++)
            q[j] = x[j * k];
    if (di >= 0) {
        if (rd >= 0)
            for (size_t j = 0; j < n; j++)
                d[j] = x[j * k + (size_t)di] - x[j * k + (size_t)rd];
        else
            for (size_t j = 0; j < n; j++)
                d[j] = x[j * k + (size_t)di];
    }
}

/* The common case, every frame of the piece plausible, in tight loops: i1q alone straight from
 * the frames; with several inputs the channels are formed first (differences to the
 * references, as frame by frame). The piece is cut where a new spike threshold takes effect. */
static int condition_fast(torsio_detector *det, const float *x, size_t n, float *q, float *d)
{
    const int nin = det->nin;
    const float range = range_f(fmin(det->cfg.range_A, DET_RANGE_MAX));
    if (any_bad(x, n * (size_t)nin, range) || det->ncond == 0 || det->in_gap || n > COND_CHUNK)
        return 0;
    float bq[COND_CHUNK], bd[COND_CHUNK];
    const float *xq = x, *xd = bd;
    if (nin > 1) {
        const int rq = det->iq_ref, di = det->nch > 1 ? det->id_in : -1, rd = det->id_ref;
        /* the layouts of the usual input sets with their indices as constants (the compiler
         * then vectorises the strided loads) */
        if (nin == 3 && di == 1 && rq == 2 && rd < 0)
            form_channels(x, n, 3, 2, 1, -1, bq, bd);
        else if (nin == 2 && di < 0 && rq == 1)
            form_channels(x, n, 2, 1, -1, -1, bq, bd);
        else if (nin == 2 && di == 1 && rq < 0)
            form_channels(x, n, 2, -1, 1, -1, bq, bd);
        else if (nin == 4 && di == 1 && rq == 2 && rd == 3)
            form_channels(x, n, 4, 2, 1, 3, bq, bd);
        else
            form_channels(x, n, nin, rq, di, rd, bq, bd);
        xq = bq;
    }
    uint64_t spikes = 0;
    for (size_t j = 0; j < n;) {
        int64_t at = det->pos + (int64_t)j;
        thr_due(det, at);
        rough_due(det, at);
        size_t m = n - j;
        if (det->thr_at - at < (int64_t)m)
            m = (size_t)(det->thr_at - at);
        if (ROUGH_W - at % ROUGH_W < (int64_t)m) /* pieces end with the roughness windows */
            m = (size_t)(ROUGH_W - at % ROUGH_W);
        const float thr = thr_now(det);
        det_spike_repair_variant(&det->cq2, &det->cq1, xq + j, m, thr, q + j, &spikes,
                                 &det->rough_n, &det->rough_max, -1);
        if (det->nch > 1) { /* the roughness bound is i1q's alone, as frame by frame */
            uint64_t rough_d = 0;
            float max_d = 0.0f;
            det_spike_repair_variant(&det->cd2, &det->cd1, xd + j, m, thr, d + j, &spikes, &rough_d,
                                     &max_d, -1);
        }
        j += m;
    }
    det->in.spikes += spikes;
    det->in.frames += n;
    return 1;
}

size_t det_condition(torsio_detector *det, const float *frames, size_t n, float *q, float *d,
                     int *bad_last)
{
    const int nin = det->nin;
    const double range = fmin(det->cfg.range_A, DET_RANGE_MAX);
    size_t j = 0;
    *bad_last = 0;
    if (condition_fast(det, frames, n, q, d))
        return n;
    for (; j < n; j++) {
        /* a new spike threshold takes effect at a fixed position, whatever the chunking */
        thr_due(det, det->pos + (int64_t)j);
        rough_due(det, det->pos + (int64_t)j);
        const float thr = thr_now(det);
        const float *fr = frames + j * (size_t)nin;
        int bad = 0, nonfin = 0;
        for (int c = 0; c < nin; c++) {
            if (bad_value(fr[c], range)) {
                bad = 1;
                nonfin |= !(fabsf(fr[c]) <= FLT_MAX);
            }
        }
        float xq, xd = 0.0f;
        if (bad) {
            det->in.nonfinite += (uint64_t)nonfin;
            det->in.out_of_range += (uint64_t)!nonfin;
            /* a run of bad frames up to GAP_HOLD_S between good ones is held like a repaired
             * spike (a single one at any rate); a longer one makes a gap (counted in the stats
             * from its second frame, as before) */
            if (++det->in_gap == 2)
                det->in.gaps++;
            if (det->in_gap > gap_hold(det->fs))
                *bad_last = 1;
            xq = det->cq1;
            xd = det->cd1;
        } else {
            det->in_gap = 0;
            xq = fr[0];
            if (det->iq_ref >= 0)
                xq -= fr[det->iq_ref];
            if (det->id_in >= 0) {
                xd = fr[det->id_in];
                if (det->id_ref >= 0)
                    xd -= fr[det->id_ref];
            }
        }
        if (det->ncond == 0) { /* the first sample has no left neighbour: passed as it is */
            det->cq2 = det->cq1 = xq;
            det->cd2 = det->cd1 = xd;
            det->ncond = 1;
            q[j] = xq;
            d[j] = xd;
            if (*bad_last) {
                j++;
                break;
            }
            continue;
        }
        /* the median-of-three repair (as repair(), in one comparison) and the roughness */
        float lo = det->cq2 < xq ? det->cq2 : xq, hi = det->cq2 < xq ? xq : det->cq2, mq = det->cq1,
              so = maxf(mq - hi, lo - mq);
        det->rough_n += so > ROUGH_FLOOR_A;
        det->rough_max = maxf(det->rough_max, so);
        if (so > thr) {
            mq = mq > hi ? hi : lo;
            det->in.spikes++;
        }
        q[j] = mq;
        det->cq2 = mq;
        det->cq1 = xq;
        if (det->nch > 1) {
            float md = repair(det->cd2, det->cd1, xd, thr, &det->in.spikes);
            d[j] = md;
            det->cd2 = md;
            det->cd1 = xd;
        }
        if (*bad_last) { /* a gap frame ends the piece: the caller marks it once decimated */
            j++;
            break;
        }
    }
    det->in.frames += j;
    return j;
}
