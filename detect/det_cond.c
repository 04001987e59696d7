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
 * by several A every few samples. A threshold from the decimated spectra (which never see those
 * lines) then "repairs" thousands of samples a second, and the clipping intermodulates the lines
 * into the band: 24 f1 (folded) - 6 f1 = 50 Hz at 52 m/s, flagged as a 2 A torsion on quiet runs.
 * So the threshold is also bounded by the input's own roughness: a sample stands out of its
 * neighbours by at most half its second difference d2, so ROUGH_K x the rms of d2 (over the
 * previous ROUGH_W samples, at fixed input positions) is passed by no sum of lines and by no
 * Gaussian noise; d2 enters that rms clipped at ROUGH_GROW x the threshold in use, so that spikes
 * cannot lift it while a real rise of the ripple lifts it by up to ROUGH_GROW per window. */
#include "det_internal.h"

#define ROUGH_K                                                                                    \
    4.0 /* spike threshold over the rms second difference: Gaussian noise passes it with        \
           |d2| > 8 sigma (1e-15), a sum of n lines (crest factor at most sqrt(2 n)) for n > 32; \
           lower repairs smaller glitches on a rough input but clips large ripples */
#define ROUGH_GROW 2.0 /* growth of the threshold per window allowed by the clipping of d2 */

/* One sample into the roughness window: a, m the repaired samples before and at the middle,
 * c the newest; thr the threshold in use. Returns the roughness threshold (updated at the end of
 * a window). */
static inline double rough_step(torsio_detector *det, float a, float m, float c, float thr)
{
    double e = fabs((double)a - 2.0 * (double)m + (double)c),
           clip = ROUGH_GROW * (double)thr / ROUGH_K;
    e = e < clip ? e : clip;
    det->rough_acc += e * e;
    if (++det->rough_n == ROUGH_W) {
        det->rough_thr = ROUGH_K * sqrt(det->rough_acc / ROUGH_W);
        det->rough_acc = 0.0;
        det->rough_n = 0;
    }
    return det->rough_thr;
}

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

/* The common case, i1q alone and every frame of the piece plausible, in one tight loop. */
static int condition_fast(torsio_detector *det, const float *x, size_t n, float *q)
{
    const float range = (float)fmin(det->cfg.range_A, DET_RANGE_MAX);
    int bad = 0;
    for (size_t j = 0; j < n; j++) /* NaN compares false: bad */
        bad |= !(fabsf(x[j]) <= range);
    if (bad || det->ncond == 0 || det->in_gap || det->pos + (int64_t)n > det->thr_at)
        return 0;
    float thr = (float)fmax(det->spike_thr, det->rough_thr);
    float a = det->cq2, b = det->cq1;
    uint64_t spikes = 0;
    for (size_t j = 0; j < n; j++) {
        float c = x[j], lo = a < c ? a : c, hi = a < c ? c : a, m = b;
        if (b - hi > thr) {
            m = hi;
            spikes++;
        } else if (lo - b > thr) {
            m = lo;
            spikes++;
        }
        q[j] = m;
        if (det->rough_n == ROUGH_W - 1) /* the window ends with this sample */
            thr = (float)fmax(det->spike_thr, rough_step(det, a, m, c, thr));
        else
            rough_step(det, a, m, c, thr);
        a = m;
        b = c;
    }
    det->cq2 = a;
    det->cq1 = b;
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
    if (nin == 1 && condition_fast(det, frames, n, q))
        return n;
    for (; j < n; j++) {
        /* a new spike threshold takes effect at a fixed position, whatever the chunking */
        while (det->pos + (int64_t)j >= det->thr_at) {
            det->spike_thr = det->thr_qv[det->thr_qh];
            det->thr_qh = (det->thr_qh + 1) % THR_Q;
            det->thr_qn--;
            det->thr_at = det->thr_qn > 0 ? det->thr_qat[det->thr_qh] : INT64_MAX;
        }
        const float thr = (float)fmax(det->spike_thr, det->rough_thr);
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
        rough_step(det, det->cq2, mq, xq, thr);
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
