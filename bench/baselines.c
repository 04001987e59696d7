/* Baseline detectors run beside torsio's, on the same data, with thresholds set by the same
 * false-alarm budget. (1) What drive manufacturers fit today: a band-pass around the predicted
 * wheelset mode, an RMS envelope over 50 ms and a threshold (two cascaded RBJ "cookbook"
 * band-pass biquads, constant 0 dB peak gain). (2) A short-time Fourier transform peak picker
 * (FFTW r2c, Hann window) that knows only a frequency band, not the linear model. Both give an
 * amplitude track in A; flags need the track above the threshold for a hold time (the
 * detector's minimum duration), which a running minimum expresses exactly, so that false-alarm
 * rates are up-crossing rates of one held track (Rice 1944). */
#include "torsio/bench.h"

#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void torsio_bench_biquad_bandpass(torsio_bench_biquad *q, double fs, double f0, double Q)
{
    double w = 2 * M_PI * f0 / fs, al = sin(w) / (2 * Q), a0 = 1 + al;
    q->b0 = al / a0;
    q->b1 = 0;
    q->b2 = -al / a0;
    q->a1 = -2 * cos(w) / a0;
    q->a2 = (1 - al) / a0;
    q->z1 = q->z2 = 0;
}

double torsio_bench_biquad_run(torsio_bench_biquad *q, double x)
{
    double y = q->b0 * x + q->z1;
    q->z1 = q->b1 * x - q->a1 * y + q->z2;
    q->z2 = q->b2 * x - q->a2 * y;
    return y;
}

int torsio_bench_bandpass_env(const float *x, int64_t n, double fs, double lo, double hi,
                              double rms_s, float *out)
{
    if (!x || !out || n <= 0 || !(fs > 0) || !(lo > 0) || !(hi > lo) || !(hi < fs / 2) ||
        !(rms_s > 0))
        return -1;
    double f0 = sqrt(lo * hi), Q = f0 / (hi - lo);
    torsio_bench_biquad a, b;
    torsio_bench_biquad_bandpass(&a, fs, f0, Q);
    torsio_bench_biquad_bandpass(&b, fs, f0, Q);
    int64_t m = (int64_t)llround(rms_s * fs);
    if (m < 1)
        m = 1;
    double *sq = malloc(sizeof(double) * (size_t)m);
    if (!sq)
        return -1;
    memset(sq, 0, sizeof(double) * (size_t)m);
    double sum = 0, x0 = x[0];
    for (int64_t i = 0; i < n; i++) {
        double y = torsio_bench_biquad_run(&b, torsio_bench_biquad_run(&a, (double)x[i] - x0));
        double s = y * y;
        int64_t k = i % m;
        sum += s - sq[k];
        sq[k] = s;
        if (sum < 0)
            sum = 0;
        int64_t cnt = i + 1 < m ? i + 1 : m;
        out[i] = (float)sqrt(2.0 * sum / (double)cnt);
    }
    free(sq);
    return 0;
}

int torsio_bench_stft_peak(const float *x, int64_t n, double fs, double lo, double hi, double win_s,
                           double hop_s, float *amp, float *freq)
{
    if (!x || !amp || n <= 0 || !(fs > 0) || !(lo >= 0) || !(hi > lo) || !(hi <= fs / 2) ||
        !(win_s > 0) || !(hop_s > 0))
        return -1;
    int N = (int)lround(win_s * fs), H = (int)lround(hop_s * fs);
    if (N < 8 || H < 1)
        return -1;
    double *w = fftw_malloc(sizeof(double) * (size_t)N),
           *buf = fftw_malloc(sizeof(double) * (size_t)N);
    fftw_complex *X = fftw_malloc(sizeof(fftw_complex) * (size_t)(N / 2 + 1));
    fftw_plan p = (w && buf && X) ? fftw_plan_dft_r2c_1d(N, buf, X, FFTW_ESTIMATE) : NULL;
    if (!p) {
        fftw_free(w);
        fftw_free(buf);
        fftw_free(X);
        return -1;
    }
    double cg = 0;
    for (int i = 0; i < N; i++) {
        w[i] = 0.5 - 0.5 * cos(2 * M_PI * (i + 0.5) / N);
        cg += w[i];
    }
    int klo = (int)ceil(lo * N / fs), khi = (int)floor(hi * N / fs);
    if (klo < 1)
        klo = 1;
    if (khi > N / 2 - 1)
        khi = N / 2 - 1;
    double a_cur = 0, f_cur = 0;
    int64_t next = N - 1; /* sample at which the next window ends */
    for (int64_t i = 0; i < n; i++) {
        if (i == next) {
            const float *s = x + (i - N + 1);
            double mean = 0;
            for (int k = 0; k < N; k++)
                mean += s[k];
            mean /= N;
            for (int k = 0; k < N; k++)
                buf[k] = ((double)s[k] - mean) * w[k];
            fftw_execute(p);
            int kb = klo;
            double best = -1;
            for (int k = klo; k <= khi; k++) {
                double m2 = X[k][0] * X[k][0] + X[k][1] * X[k][1];
                if (m2 > best) {
                    best = m2;
                    kb = k;
                }
            }
            /* parabolic interpolation on log magnitude; amplitude at the interpolated peak */
            double am =
                       log(sqrt(X[kb - 1][0] * X[kb - 1][0] + X[kb - 1][1] * X[kb - 1][1]) + 1e-30),
                   a0 = log(sqrt(best) + 1e-30),
                   ap =
                       log(sqrt(X[kb + 1][0] * X[kb + 1][0] + X[kb + 1][1] * X[kb + 1][1]) + 1e-30);
            double den = am - 2 * a0 + ap, d = den < 0 ? 0.5 * (am - ap) / den : 0.0;
            if (d > 0.5 || d < -0.5)
                d = 0;
            double peak = exp(a0 - 0.25 * (am - ap) * d);
            a_cur = 2.0 * peak / cg;
            f_cur = (kb + d) * fs / N;
            next += H;
        }
        amp[i] = (float)a_cur;
        if (freq)
            freq[i] = (float)f_cur;
    }
    fftw_destroy_plan(p);
    fftw_free(w);
    fftw_free(buf);
    fftw_free(X);
    return 0;
}

void torsio_bench_hold_min(const float *stat, int64_t n, int64_t hold, float *held)
{
    if (hold < 1)
        hold = 1;
    /* monotone deque of indices (van Herk/Gil-Werman would do too); O(n) */
    int64_t *dq = malloc(sizeof(int64_t) * (size_t)(hold + 1));
    float *tmp = held == stat ? malloc(sizeof(float) * (size_t)n) : NULL;
    const float *s = stat;
    if (held == stat && tmp) {
        memcpy(tmp, stat, sizeof(float) * (size_t)n);
        s = tmp;
    }
    if (!dq || (held == stat && !tmp)) { /* no memory: the plain O(n hold) form */
        for (int64_t i = n - 1; i >= 0; i--) {
            float m = stat[i];
            for (int64_t k = i - hold + 1 < 0 ? 0 : i - hold + 1; k < i; k++)
                m = stat[k] < m ? stat[k] : m;
            held[i] = m;
        }
        free(dq);
        free(tmp);
        return;
    }
    int64_t head = 0, tail = 0, cap = hold + 1; /* ring buffer [head, tail) */
    for (int64_t i = 0; i < n; i++) {
        while (tail > head && s[dq[(tail - 1) % cap]] >= s[i])
            tail--;
        dq[tail % cap] = i;
        tail++;
        if (dq[head % cap] <= i - hold)
            head++;
        held[i] = s[dq[head % cap]];
    }
    free(dq);
    free(tmp);
}

int torsio_bench_flags_from(const float *held, const float *stat, const float *freq, int64_t n,
                            int64_t hold, double th, int kind, torsio_bench_flag *out, int cap,
                            int *dropped)
{
    int nf = 0, drop = 0, up = 0;
    int64_t below = 0;
    double peak = 0;
    torsio_bench_flag cur = {0};
    for (int64_t i = 0; i < n; i++) {
        if (!up) {
            if (held[i] > th) {
                up = 1;
                below = 0;
                cur.kind = kind;
                cur.start = i + 1;
                cur.end = -1;
                cur.amp_A = stat[i];
                cur.freq_hz = freq ? freq[i] : NAN;
                cur.axle_kNm = NAN;
                peak = stat[i];
            }
            continue;
        }
        if (stat[i] > peak) {
            peak = stat[i];
            cur.amp_A = peak;
            if (freq)
                cur.freq_hz = freq[i];
        }
        below = stat[i] > th ? 0 : below + 1;
        if (below >= hold) {
            cur.end = i + 1;
            up = 0;
            if (nf < cap)
                out[nf++] = cur;
            else
                drop++;
        }
    }
    if (up) {
        if (nf < cap)
            out[nf++] = cur;
        else
            drop++;
    }
    if (dropped)
        *dropped = drop;
    return nf;
}

void torsio_bench_upcross(const float *held, int64_t n, const double *lv, int nl, double *cnt)
{
    /* a raise at level u happens where held[i-1] <= u < held[i]; with lv ascending that is the
     * index range [first lv >= held[i-1], first lv >= held[i]) -- added by a difference array */
    double *d = calloc((size_t)nl + 1, sizeof(double));
    if (!d)
        return;
    for (int64_t i = 0; i < n; i++) {
        double a = i ? held[i - 1] : -INFINITY, b = held[i];
        if (!(b > a))
            continue;
        int lo = 0, hi = nl; /* first index with lv >= a */
        while (lo < hi) {
            int m = (lo + hi) / 2;
            if (lv[m] >= a)
                hi = m;
            else
                lo = m + 1;
        }
        int ja = lo;
        lo = ja;
        hi = nl; /* first index with lv >= b */
        while (lo < hi) {
            int m = (lo + hi) / 2;
            if (lv[m] >= b)
                hi = m;
            else
                lo = m + 1;
        }
        d[ja] += 1;
        d[lo] -= 1;
    }
    double run = 0;
    for (int j = 0; j < nl; j++) {
        run += d[j];
        cnt[j] += run;
    }
    free(d);
}

double torsio_bench_threshold(const double *lv, const double *cnt, int nl, double hours,
                              double budget)
{
    if (!(hours > 0) || nl < 2 || !(budget > 0))
        return NAN;
    int top = -1; /* highest level crossed */
    for (int j = 0; j < nl; j++)
        if (cnt[j] > 0)
            top = j;
    if (top < 0)
        return NAN;
    double need = budget * hours; /* crossings the budget allows in these hours */
    for (int j = 1; j <= top; j++)
        if (cnt[j - 1] > need && cnt[j] <= need && cnt[j] >= 3) {
            /* interpolate ln(count) linearly in the level */
            double l0 = log(cnt[j - 1]), l1 = log(cnt[j]);
            return lv[j - 1] + (lv[j] - lv[j - 1]) * (l0 - log(need)) / (l0 - l1);
        }
    /* extrapolate the tail: ln(cnt) = c0 + c1 u^2 over the levels with >= 3 crossings, from the
     * level where the count is at most a tenth of its first value (the tail, not the bulk) */
    double c_first = 0;
    for (int j = 0; j < nl; j++)
        if (cnt[j] > 0) {
            c_first = cnt[j];
            break;
        }
    double su = 0, sy = 0, suu = 0, suy = 0;
    int m = 0;
    for (int j = 0; j < nl; j++) {
        if (cnt[j] < 3 || cnt[j] > 0.1 * c_first)
            continue;
        double u = lv[j] * lv[j], y = log(cnt[j]);
        su += u;
        sy += y;
        suu += u * u;
        suy += u * y;
        m++;
    }
    double floor_lv = lv[top];
    if (m < 3)
        return floor_lv;
    double c1 = (m * suy - su * sy) / (m * suu - su * su), c0 = (sy - c1 * su) / m;
    if (!(c1 < 0))
        return floor_lv;
    double u2 = (log(need) - c0) / c1;
    double th = u2 > 0 ? sqrt(u2) : 0;
    return th > floor_lv ? th : floor_lv;
}
