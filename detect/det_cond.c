/* Input conditioning of the detector: every frame is checked before it reaches the decimator.
 * A frame with a NaN or infinite sample, or with a sample beyond the configured range (range_A:
 * the ADC's or the physical range; a misaligned raw stream reads as such garbage), is a gap: it
 * is counted, the last accepted value is held in its place (no step into the filters), and the
 * blocks and spectra that contain it hold their decisions (det_front.c). A single-sample outlier
 * within the range (a glitch up to full scale) is repaired by the median of three: the middle
 * sample is replaced when it stands more than the spike threshold above (or below) both of its
 * neighbours, which a band-limited signal sampled at > 4 x its band never does. This delays the
 * stream by one sample. */
#include "det_internal.h"

static int bad_value(float x, double range) { return !(fabsf(x) <= range); } /* NaN: bad */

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

/* 1 when the middle sample b stands more than thr above or below both neighbours a and c. */
static inline int stands_out(float a, float b, float c, float thr)
{
    float lo = a < c ? a : c, hi = a < c ? c : a;
    return b - hi > thr || lo - b > thr;
}

static inline v4sf load4(const float *p)
{
    v4sf v;
    memcpy(&v, p, sizeof v);
    return v;
}

static inline void store4(float *p, v4sf v) { memcpy(p, &v, sizeof v); }

/* Median-of-three repair of x[0..n) into q (delayed by one sample), a and b the two samples
 * before (a repaired). While nothing is repaired the repaired samples are the input ones, so a
 * piece in which no input sample stands out of its input neighbours is the input shifted by one;
 * that is checked (and the shifted input stored) four samples at a time, and only a piece with a
 * candidate runs the serial repair over it (the same float comparisons either way: the same
 * result). */
#define SPIKE_PIECE 64
static void spike_repair(float *pa, float *pb, const float *x, size_t n, float thr, float *q,
                         uint64_t *spikes)
{
    float a = *pa, b = *pb;
    const v4sf vt = {thr, thr, thr, thr};
    for (size_t j = 0; j < n;) {
        size_t m = n - j < SPIKE_PIECE ? n - j : SPIKE_PIECE;
        const float *y = x + j;
        float *o = q + j;
        int hit = stands_out(a, b, y[0], thr) || (m > 1 && stands_out(b, y[0], y[1], thr));
        o[0] = b;
        if (m > 1)
            o[1] = y[0];
        size_t k = 2;
        v4si h = {0, 0, 0, 0};
        for (; k + 4 <= m; k += 4) {
            v4sf va = load4(y + k - 2), vb = load4(y + k - 1), vc = load4(y + k);
            v4si lt = va < vc;
            v4sf lo = (v4sf)(((v4si)va & lt) | ((v4si)vc & ~lt));
            v4sf hi = (v4sf)(((v4si)vc & lt) | ((v4si)va & ~lt));
            h |= (vb - hi > vt) | (lo - vb > vt);
            store4(o + k, vb);
        }
        for (; k < m; k++) {
            hit |= stands_out(y[k - 2], y[k - 1], y[k], thr);
            o[k] = y[k - 1];
        }
        hit |= (h[0] | h[1] | h[2] | h[3]) != 0;
        if (!hit) {
            a = m > 1 ? y[m - 2] : b;
            b = y[m - 1];
        } else {
            for (size_t i = 0; i < m; i++) {
                float c = y[i], lo = a < c ? a : c, hi = a < c ? c : a, r = b;
                if (b - hi > thr) {
                    r = hi;
                    (*spikes)++;
                } else if (lo - b > thr) {
                    r = lo;
                    (*spikes)++;
                }
                o[i] = r;
                a = r;
                b = c;
            }
        }
        j += m;
    }
    *pa = a;
    *pb = b;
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

/* The common case, every frame of the piece plausible, in tight loops: i1q alone straight from
 * the frames; with several inputs the channels are formed first (differences to the
 * references, as frame by frame). The piece is cut where a new spike threshold takes effect. */
static int condition_fast(torsio_detector *det, const float *x, size_t n, float *q, float *d)
{
    const int nin = det->nin;
    const float range = range_f(fmin(det->cfg.range_A, DET_RANGE_MAX));
    int bad = 0;
    for (size_t j = 0; j < n * (size_t)nin; j++) /* NaN compares false: bad */
        bad |= !(fabsf(x[j]) <= range);
    if (bad || det->ncond == 0 || det->in_gap || n > COND_CHUNK)
        return 0;
    float bq[COND_CHUNK], bd[COND_CHUNK];
    const float *xq = x, *xd = bd;
    if (nin > 1) {
        const size_t k = (size_t)nin;
        for (size_t j = 0; j < n; j++)
            bq[j] = x[j * k];
        if (det->iq_ref >= 0)
            for (size_t j = 0; j < n; j++)
                bq[j] -= x[j * k + (size_t)det->iq_ref];
        if (det->nch > 1) {
            for (size_t j = 0; j < n; j++)
                bd[j] = x[j * k + (size_t)det->id_in];
            if (det->id_ref >= 0)
                for (size_t j = 0; j < n; j++)
                    bd[j] -= x[j * k + (size_t)det->id_ref];
        }
        xq = bq;
    }
    uint64_t spikes = 0;
    for (size_t j = 0; j < n;) {
        thr_due(det, det->pos + (int64_t)j);
        size_t m = n - j;
        int64_t left = det->thr_at - det->pos - (int64_t)j;
        if (left < (int64_t)m)
            m = (size_t)left;
        const float thr = (float)det->spike_thr;
        spike_repair(&det->cq2, &det->cq1, xq + j, m, thr, q + j, &spikes);
        if (det->nch > 1)
            spike_repair(&det->cd2, &det->cd1, xd + j, m, thr, d + j, &spikes);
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
        const float thr = (float)det->spike_thr;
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
            /* a single bad frame between good ones is held like a repaired spike; the second
             * bad frame in a row makes a gap */
            if (++det->in_gap == 2) {
                det->in.gaps++;
                *bad_last = 1;
            } else if (det->in_gap > 2) {
                *bad_last = 1;
            }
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
        float mq = repair(det->cq2, det->cq1, xq, thr, &det->in.spikes);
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
