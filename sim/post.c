/* Offline post-processing of an integrated run (docs/model.md §5 and §7): what the sensors record
 * (current noise, ADC quantisation, interference lines at multiples of 6 f1 with the stator phase
 * integrated from the frame frequency, pulse-counting encoder behind the measured-speed lag), and
 * the non-causal ground truth: zero-phase band-pass of the axle torque around the predicted
 * wheelset mode (torsio_modes_compute) by FFTW, envelope and instantaneous frequency from the
 * analytic signal, the torsion and slip labels, and the summary figures. */
#include "sim_internal.h"
#include "torsio/modes.h"

#include <complex.h>
#include <fftw3.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define GAP_MERGE 0.020 /* intervals closer than this are one event [s] */

static double bandgain(double f, double f0, double half, double taper)
{
    double x = fabs(f - f0);
    if (x <= half)
        return 1.0;
    if (taper > 0.0 && x < half + taper)
        return 0.5 * (1.0 + cos(M_PI * (x - half) / taper));
    return 0.0;
}

/* Smallest 2^a 3^b 5^c 7^d >= n, even: FFTW is fast on such sizes, slow on large primes. */
static size_t smooth_size(size_t n)
{
    for (size_t m = n + (n & 1u);; m += 2) {
        size_t x = m;
        static const size_t p[4] = {2, 3, 5, 7};
        for (int k = 0; k < 4; k++)
            while (x % p[k] == 0)
                x /= p[k];
        if (x == 1)
            return m;
    }
}

size_t sim_fft_ws_bytes(size_t n, double fs)
{
    size_t N = smooth_size(n + 2 * (size_t)(0.25 * fs));
    return N * sizeof(double) + (N / 2 + 1) * sizeof(fftw_complex) + N * sizeof(fftw_complex) +
           3 * 64;
}

static size_t up64(size_t x) { return (x + 63) & ~(size_t)63; }

void sim_fft_ws_init(sim_fft_ws *w, size_t n, double fs, void *mem)
{
    size_t pad = (size_t)(0.25 * fs);
    w->N = smooth_size(n + 2 * pad);
    char *p = mem;
    w->buf = (double *)p;
    p += up64(w->N * sizeof(double));
    w->X = p;
    p += up64((w->N / 2 + 1) * sizeof(fftw_complex));
    w->Z = p;
}

/* Forward transform of the detrended, zero-padded record into ws->X. */
static int spectrum(const sim_fft_ws *ws, const double *x, size_t n, double fs)
{
    size_t pad = (size_t)(0.25 * fs);
    size_t N = ws->N;
    double *buf = ws->buf;
    fftw_complex *X = ws->X;
    /* Remove the line through the means of the first and last 10 ms: the record then starts and
     * ends near zero and the zero padding adds no step for the band-pass to ring on. */
    size_t m = (size_t)(0.01 * fs);
    if (m < 1)
        m = 1;
    if (m > n)
        m = n;
    double a = 0.0, b = 0.0;
    for (size_t k = 0; k < m; k++) {
        a += x[k];
        b += x[n - 1 - k];
    }
    a /= (double)m;
    b /= (double)m;
    memset(buf, 0, pad * sizeof *buf);
    memset(buf + pad + n, 0, (N - pad - n) * sizeof *buf);
    for (size_t k = 0; k < n; k++)
        buf[pad + k] = x[k] - (a + (b - a) * (double)k / (double)(n - 1));
    fftw_plan fw = sim_cached_plan(SIM_PLAN_R2C, N, buf, X);
    if (!fw)
        return -1;
    fftw_execute_dft_r2c(fw, buf, X);
    return 0;
}

/* Envelope and instantaneous frequency of the band around f0 from the spectrum in ws->X. The
 * analytic signal of the band-passed record (positive frequencies doubled, negative zero; the
 * gain is real and even in f - f0, so the filter is zero-phase) is band-limited to
 * f0 +- (half + taper): it is computed heterodyned to f0 and decimated (an inverse FFT of the
 * band's bins only, M << N points) and interpolated linearly to the sample rate, which is exact
 * to ~0.3 % for a 15 Hz wide envelope at the >= 400 Hz decimated rate. */
static int band_env(const sim_fft_ws *ws, size_t n, double fs, double f0, double half, double taper,
                    double *env, double *freq)
{
    size_t pad = (size_t)(0.25 * fs);
    size_t N = ws->N;
    const fftw_complex *X = ws->X;
    fftw_complex *Z = ws->Z;
    double W = half + taper;
    double fd = 16.0 * W > 400.0 ? 16.0 * W : 400.0;
    size_t M = smooth_size((size_t)ceil((double)N * fd / fs) + 8);
    if (M > N / 2)
        M = N / 2; /* room for the magnitudes and frequencies behind Z */
    long kl = (long)ceil((f0 - W) * (double)N / fs), kh = (long)floor((f0 + W) * (double)N / fs);
    long k0 = lround(f0 * (double)N / fs);
    if (kl < 1)
        kl = 1;
    if (kh > (long)(N / 2) - 1)
        kh = (long)(N / 2) - 1;
    memset(Z, 0, M * sizeof *Z);
    for (long k = kl; k <= kh; k++) {
        double g = 2.0 * bandgain((double)k * fs / (double)N, f0, half, taper) / (double)N;
        long j = ((k - k0) % (long)M + (long)M) % (long)M;
        Z[j] += g * X[k]; /* fftw_complex is C99 complex here (complex.h comes first) */
    }
    fftw_plan bw = sim_cached_plan(SIM_PLAN_C2C_BACKWARD, M, Z, Z);
    if (!bw)
        return -1;
    fftw_execute_dft(bw, Z, Z);
    double ratio = (double)M / (double)N;      /* decimated points per sample */
    double fk0 = (double)k0 * fs / (double)N;  /* heterodyne frequency [Hz] */
    double dtd = (double)N / ((double)M * fs); /* decimated spacing [s] */
    /* Magnitudes and frequencies at the decimated points first (the Z buffer has room for both
     * behind the M complex values: M < N), then linear interpolation to every sample. */
    double *mag = (double *)(Z + M), *fr = mag + M;
    for (size_t q = 0; q < M; q++)
        mag[q] = cabs(Z[q]);
    for (size_t q = 0; q + 1 < M; q++)
        fr[q] = fk0 + carg(Z[q + 1] * conj(Z[q])) / (2.0 * M_PI * dtd);
    fr[M - 1] = fr[M - 2];
    for (size_t k = 0; k < n; k++) {
        double u = (double)(pad + k) * ratio;
        size_t m0 = (size_t)u;
        double f = u - (double)m0;
        size_t m1 = m0 + 1 < M ? m0 + 1 : m0;
        env[k] = (1.0 - f) * mag[m0] + f * mag[m1];
        if (freq) {
            /* the frequency between two decimated points sits at their midpoint */
            double v = u > 0.5 ? u - 0.5 : 0.0;
            size_t q0 = (size_t)v;
            if (q0 + 1 >= M)
                q0 = M - 2;
            double g = v - (double)q0;
            freq[k] = (1.0 - g) * fr[q0] + g * fr[q0 + 1];
        }
    }
    return 0;
}

int sim_bandpass_envelope(const sim_fft_ws *ws, const double *x, size_t n, double fs, double f0,
                          double half, double taper, double *env, double *freq)
{
    if (n < 2 || !ws)
        return -1;
    if (spectrum(ws, x, n, fs) != 0)
        return -1;
    return band_env(ws, n, fs, f0, half, taper, env, freq);
}

/* Append intervals where flag[] is set (gaps < GAP_MERGE merged). */
static int add_intervals(torsio_sim_result *r, const unsigned char *flag, int kind, int *cap)
{
    int64_t n = r->frames, gap = (int64_t)(GAP_MERGE * r->fs);
    int64_t k = 0;
    while (k < n) {
        if (!flag[k]) {
            k++;
            continue;
        }
        int64_t s = k, e = k;
        for (;;) {
            while (e < n && flag[e])
                e++;
            int64_t j = e;
            while (j < n && !flag[j] && j - e < gap)
                j++;
            if (j < n && flag[j] && j - e < gap)
                e = j;
            else
                break;
        }
        if (r->n_labels == *cap) {
            int nc = *cap ? 2 * *cap : 16;
            torsio_sim_label *nl = realloc(r->labels, (size_t)nc * sizeof *nl);
            if (!nl)
                return -1;
            r->labels = nl;
            *cap = nc;
        }
        torsio_sim_label *l = &r->labels[r->n_labels++];
        l->kind = kind;
        l->start_sample = s;
        l->end_sample = e;
        l->start = (double)s / r->fs;
        l->end = (double)e / r->fs;
        k = e;
    }
    return 0;
}

/* The predicted wheelset mode (free wheels, torque-source motor) and the i1q transfer of the
 * electrical model, cached for the last drive: LAPACK (OpenBLAS) wakes its thread pool on every
 * call, which cost as much CPU as the rest of the post-processing. */
static pthread_mutex_t modes_mutex = PTHREAD_MUTEX_INITIALIZER;

/* OpenBLAS (behind LAPACKE) runs dgeev on a pool of spinning worker threads by default: on a
 * two-core machine they took the second core and the first call cost more than the rest of the
 * post-processing. The simulator needs one thread (several runs in parallel are the way to use
 * more cores), so it asks OpenBLAS for one, if OpenBLAS is the LAPACK in the process (a weak
 * reference: with another BLAS, or none linked, nothing is called). OPENBLAS_NUM_THREADS set by
 * the user is respected. */
extern void openblas_set_num_threads(int) __attribute__((weak));
static pthread_once_t blas_once = PTHREAD_ONCE_INIT;
static void blas_one_thread(void)
{
    if (openblas_set_num_threads && !getenv("OPENBLAS_NUM_THREADS"))
        openblas_set_num_threads(1);
}
static struct {
    int valid;
    torsio_drive d;
    double f0, iq;
} modes_cache;

static int predicted_mode(const torsio_drive *d, double *f0, double *iq, char *msg, size_t len)
{
    pthread_mutex_lock(&modes_mutex);
    if (modes_cache.valid && memcmp(&modes_cache.d, d, sizeof *d) == 0) {
        *f0 = modes_cache.f0;
        *iq = modes_cache.iq;
        pthread_mutex_unlock(&modes_mutex);
        return 0;
    }
    pthread_mutex_unlock(&modes_mutex);
    pthread_once(&blas_once, blas_one_thread);
    torsio_modes md;
    if (torsio_modes_compute(d, NULL, &md, msg, len) != 0)
        return -1;
    if (md.wheelset < 0) {
        sim_msg(msg, len, "overdamped or absent");
        return -1;
    }
    *f0 = md.mode[md.wheelset].freq;
    torsio_op op;
    torsio_op_free(&op);
    op.electrical = 1;
    torsio_modes me;
    *iq =
        torsio_modes_compute(d, &op, &me, NULL, 0) == 0 && me.wheelset >= 0 ? me.iq_per_axle : NAN;
    pthread_mutex_lock(&modes_mutex);
    modes_cache.d = *d;
    modes_cache.f0 = *f0;
    modes_cache.iq = *iq;
    modes_cache.valid = 1;
    pthread_mutex_unlock(&modes_mutex);
    return 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int cmp_label(const void *a, const void *b)
{
    const torsio_sim_label *x = a, *y = b;
    if (x->start_sample != y->start_sample)
        return x->start_sample < y->start_sample ? -1 : 1;
    return x->kind - y->kind;
}

static double quantise(double x, int bits, double range)
{
    if (bits <= 0)
        return x;
    double lsb = 2.0 * range / ldexp(1.0, bits);
    double q = nearbyint(x / lsb) * lsb;
    if (q > range - lsb)
        q = range - lsb;
    if (q < -range)
        q = -range;
    return q;
}

/* Extreme deviation of a 10 ms trailing mean within [t0, t0 + 0.15 s] from the mean over the
 * 50 ms before t0. */
static void drop_transient(const double *x, int64_t n, double fs, double t0, double *dev,
                           double *tdev)
{
    *dev = NAN;
    *tdev = NAN;
    int64_t k0 = (int64_t)llround(t0 * fs), nb = (int64_t)(0.05 * fs), na = (int64_t)(0.15 * fs);
    int64_t w = (int64_t)(0.01 * fs);
    if (w < 1)
        w = 1;
    if (k0 - nb < 0 || k0 + na >= n)
        return;
    double base = 0.0;
    for (int64_t k = k0 - nb; k < k0; k++)
        base += x[k];
    base /= (double)nb;
    double best = 0.0;
    int64_t kb = k0;
    for (int64_t k = k0; k <= k0 + na; k++) {
        double s = 0.0;
        for (int64_t j = k - w + 1; j <= k; j++)
            s += x[j];
        double d = s / (double)w - base;
        if (fabs(d) > fabs(best)) {
            best = d;
            kb = k;
        }
    }
    *dev = best;
    *tdev = (double)kb / fs;
}

int sim_postprocess(const sim_model *m, torsio_sim_result *r, sim_raw *raw, char *msg,
                    size_t msg_len)
{
    const torsio_scenario *sc = &m->sc;
    const int64_t n = r->frames;
    const size_t nz = (size_t)n;
    const double fs = r->fs;
    float **D = r->data;
    int rc = 0;
    double *env = raw->scratch[0], *frq = raw->scratch[1];
    double *e2 = raw->scratch[2], *e3 = raw->scratch[3];
    unsigned char *flag = raw->flag;
    const sim_fft_ws *ws = &raw->fft;
    int cap = 0;
    if (!env || !frq || !e2 || !e3 || !flag) {
        rc = TORSIO_SIM_ERR_NOMEM;
        sim_msg(msg, msg_len, "out of memory in post-processing");
        goto done;
    }

    /* The integration left the controller-frame currents in the i1q / i1d channels; take them
     * (and the axle torque) in double precision, and integrate the stator phase and the rotor
     * angle (trapezoidal, at the output rate) for the interference lines and the encoder. */
    {
        const float *iq = D[TORSIO_CH_I1Q], *id = D[TORSIO_CH_I1D], *ms = D[TORSIO_CH_M_S];
        const float *f1 = D[TORSIO_CH_F1], *wR = D[TORSIO_CH_OMEGA_R];
        double g = 0.0, ph = 0.0, dt = 1.0 / fs;
        for (int64_t k = 0; k < n; k++) {
            raw->i1q[k] = iq[k];
            raw->i1d[k] = id[k];
            raw->M_S[k] = ms[k];
            if (k > 0) {
                g += M_PI * dt * ((double)f1[k] + (double)f1[k - 1]);
                ph += 0.5 * dt * ((double)wR[k] + (double)wR[k - 1]);
            }
            raw->gamma[k] = g;
            raw->phi_R[k] = ph;
        }
    }

    /* §5 currents as the controller's ADC records them. */
    {
        sim_rng rn, rl, re;
        sim_rng_seed(&rn, sc->seed, 2);
        sim_rng_seed(&rl, sc->seed, 3);
        sim_rng_seed(&re, sc->seed, 4);
        double ph_q[TORSIO_SIM_MAX_LINES], ph_d[TORSIO_SIM_MAX_LINES];
        for (int j = 0; j < TORSIO_SIM_MAX_LINES; j++) {
            ph_q[j] = 2.0 * M_PI * sim_rng_uniform(&rl);
            ph_d[j] = 2.0 * M_PI * sim_rng_uniform(&rl);
        }
        double complex rq[TORSIO_SIM_MAX_LINES], rd[TORSIO_SIM_MAX_LINES];
        for (int j = 0; j < TORSIO_SIM_MAX_LINES; j++) {
            rq[j] = cexp(I * ph_q[j]);
            rd[j] = cexp(I * ph_d[j]);
        }
        /* Phase sensor errors: rebuild the phase currents from the controller-frame currents and
         * the frame angle, measure each as (1 + g) i + o, transform back (amplitude-invariant
         * Clarke, then Park). Offsets give a stator-frame constant (an f1 line), unequal gains a
         * negative sequence (a 2 f1 line). */
        const double *og = sc->offset_A, *gg = sc->gain_err;
        int sens_err = og[0] != 0.0 || og[1] != 0.0 || og[2] != 0.0 || gg[0] != 0.0 ||
                       gg[1] != 0.0 || gg[2] != 0.0;
        const double h3 = 0.5 * sqrt(3.0);
        /* Stationary lines: fixed frequency in i1q and i1d, phases from their own stream (so
         * adding one changes nothing else of the run). */
        double st_q[TORSIO_SIM_MAX_STAT], st_d[TORSIO_SIM_MAX_STAT];
        {
            sim_rng rs;
            sim_rng_seed(&rs, sc->seed, 5);
            for (int j = 0; j < sc->n_stat; j++) {
                st_q[j] = sim_rng_uniform(&rs);
                st_d[j] = sim_rng_uniform(&rs);
            }
        }
        for (int64_t k = 0; k < n; k++) {
            double iq = raw->i1q[k], id = raw->i1d[k];
            double complex e1 = cexp(I * raw->gamma[k]);
            if (sens_err) {
                double complex ab = (id + I * iq) * e1;
                double ia = creal(ab), ib = -0.5 * creal(ab) + h3 * cimag(ab);
                double ic = -0.5 * creal(ab) - h3 * cimag(ab);
                ia = (1.0 + gg[0]) * ia + og[0];
                ib = (1.0 + gg[1]) * ib + og[1];
                ic = (1.0 + gg[2]) * ic + og[2];
                double complex m2 =
                    ((2.0 / 3.0) * (ia - 0.5 * (ib + ic)) + I * (ib - ic) / sqrt(3.0)) * conj(e1);
                id = creal(m2);
                iq = cimag(m2);
            }
            iq += sc->noise_A * sim_rng_gauss(&rn);
            id += sc->noise_A * sim_rng_gauss(&rn);
            /* line j at (j + 1) 6 f1: powers of e^{j 6 gamma} */
            double complex ez2 = e1 * e1, z1 = ez2 * ez2 * ez2, z = z1;
            for (int j = 0; j < sc->n_lines; j++, z *= z1) {
                iq += sc->line_A[j] * cimag(z * rq[j]);
                id += sc->line_A[j] * cimag(z * rd[j]);
            }
            for (int j = 0; j < sc->n_stat; j++) {
                /* phase in cycles, reduced before scaling: exact over any run length */
                double cyc = fmod(sc->stat_hz[j] * ((double)k / fs), 1.0);
                iq += sc->stat_A[j] * sin(2.0 * M_PI * (cyc + st_q[j]));
                id += sc->stat_A[j] * sin(2.0 * M_PI * (cyc + st_d[j]));
            }
            D[TORSIO_CH_I1Q][k] = (float)quantise(iq, sc->adc_bits, sc->adc_range);
            D[TORSIO_CH_I1D][k] = (float)quantise(id, sc->adc_bits, sc->adc_range);
        }
        /* Encoder: quadrature counts of the rotor angle over a counting window, held, then the
         * controller's first-order speed filter; the count quantisation is what the recording
         * adds to the lagging speed the controller uses. */
        double cpr = 4.0 * sc->enc_ppr; /* counts per revolution */
        double phi0 = 2.0 * M_PI * sim_rng_uniform(&re);
        int64_t W = (int64_t)llround(sc->enc_window * fs);
        if (W < 1)
            W = 1;
        double held = D[TORSIO_CH_OMEGA_R][0];
        double filt = held;
        double a = m->tau > 0.0 ? exp(-1.0 / (fs * m->tau)) : 0.0;
        for (int64_t k = 0; k < n; k++) {
            if (k >= W && k % W == 0) {
                double c1 = floor((raw->phi_R[k] + phi0) * cpr / (2.0 * M_PI));
                double c0 = floor((raw->phi_R[k - W] + phi0) * cpr / (2.0 * M_PI));
                held = (c1 - c0) * 2.0 * M_PI / cpr * fs / (double)W;
            }
            filt = a * filt + (1.0 - a) * held;
            D[TORSIO_CH_OMEGA_R_MEAS][k] = (float)(filt + sc->enc_noise * sim_rng_gauss(&re));
        }
    }

    /* What the sensors added, for oracles and benchmarks. */
    {
        torsio_sim_sensors *ss = &r->sensors;
        memset(ss, 0, sizeof *ss);
        ss->noise_rms = sc->noise_A;
        ss->noise_asd = sc->noise_A * sqrt(2.0 / fs);
        ss->quant_rms =
            sc->adc_bits > 0 ? 2.0 * sc->adc_range / ldexp(1.0, sc->adc_bits) / sqrt(12.0) : 0.0;
        for (int j = 0; j < sc->n_lines; j++)
            ss->line[ss->n_lines++] =
                (torsio_sim_ifline){TORSIO_IFLINE_INVERTER, 6 * (j + 1), sc->line_A[j], 0.0, 0.0};
        const double complex a = cexp(2.0 * M_PI * I / 3.0);
        const double *o = sc->offset_A, *g = sc->gain_err;
        double oa = cabs((2.0 / 3.0) * (o[0] + o[1] * a + o[2] * conj(a)));
        double gn = cabs((g[0] + g[1] * conj(a) + g[2] * a) / 3.0);
        if (oa > 0.0)
            ss->line[ss->n_lines++] = (torsio_sim_ifline){TORSIO_IFLINE_OFFSET, 1, oa, 0.0, 0.0};
        if (gn > 0.0) {
            /* at the run's mean |i1| (a sort for the median cost 2.5 % of a run) */
            double si = 0.0;
            for (int64_t k = 0; k < n; k++)
                si += hypot(raw->i1d[k], raw->i1q[k]);
            ss->line[ss->n_lines++] =
                (torsio_sim_ifline){TORSIO_IFLINE_GAIN, 2, gn * si / (double)n, gn, 0.0};
        }
        for (int j = 0; j < sc->n_stat; j++)
            ss->line[ss->n_lines++] = (torsio_sim_ifline){TORSIO_IFLINE_STATIONARY, 0,
                                                          sc->stat_A[j], 0.0, sc->stat_hz[j]};
    }

    /* §7 torsion: band-pass of M_S around the predicted wheelset mode. */
    {
        double f0, iq_pred;
        char mm[200];
        if (predicted_mode(&m->d, &f0, &iq_pred, mm, sizeof mm) != 0) {
            rc = TORSIO_SIM_ERR_DRIVE;
            sim_msg(msg, msg_len, "no wheelset mode for this drive: %s", mm);
            goto done;
        }
        r->truth.mode_freq_pred = f0;
        r->truth.iq_per_axle_pred = iq_pred;
        if (sim_bandpass_envelope(ws, raw->M_S, nz, fs, f0, sc->torsion_band, 5.0, env, frq) != 0) {
            rc = TORSIO_SIM_ERR_NOMEM;
            sim_msg(msg, msg_len, "out of memory in the band-pass");
            goto done;
        }
        double peak = 0.0;
        int64_t kp = 0;
        for (int64_t k = 0; k < n; k++) {
            D[TORSIO_CH_TORSION_ENV][k] = (float)env[k];
            D[TORSIO_CH_TORSION_FREQ][k] = (float)frq[k];
            flag[k] = env[k] > sc->torsion_threshold;
            if (env[k] > peak) {
                peak = env[k];
                kp = k;
            }
        }
        r->truth.peak_axle_amp = peak;
        r->truth.peak_axle_amp_t = (double)kp / fs;
        if (add_intervals(r, flag, TORSIO_LABEL_TORSION, &cap) != 0) {
            rc = TORSIO_SIM_ERR_NOMEM;
            goto done;
        }
        r->truth.mode_freq = NAN;
        r->truth.iq_per_axle = r->truth.id_per_axle = NAN;
        if (peak > sc->torsion_threshold) {
            size_t cnt = 0;
            for (int64_t k = 0; k < n; k++)
                if (env[k] >= peak / sqrt(2.0))
                    e2[cnt++] = frq[k];
            qsort(e2, cnt, sizeof *e2, cmp_double);
            double fm = cnt ? e2[cnt / 2] : f0;
            r->truth.mode_freq = fm;
            /* Transfer axle torque -> currents at the mode: narrow band around the measured
             * frequency, ratio of the summed envelopes where the torsion label is on. */
            if (band_env(ws, nz, fs, fm, 3.0, 3.0, env, NULL) == 0 && /* X still holds M_S */
                sim_bandpass_envelope(ws, raw->i1q, nz, fs, fm, 3.0, 3.0, e2, NULL) == 0 &&
                sim_bandpass_envelope(ws, raw->i1d, nz, fs, fm, 3.0, 3.0, e3, NULL) == 0) {
                double sm = 0.0, sq = 0.0, sd = 0.0;
                for (int64_t k = 0; k < n; k++)
                    if (flag[k]) {
                        sm += env[k];
                        sq += e2[k];
                        sd += e3[k];
                    }
                if (sm > 0.0) {
                    r->truth.iq_per_axle = sq / sm;
                    r->truth.id_per_axle = sd / sm;
                }
            }
        }
    }

    /* The i1q oscillation amplitude at the mode: the same band on the noise-free controller-frame
     * i1q (i1q - i1q_true is not noise: in a slip the observer's angle error moves current
     * between the axes). After the transfer figures, which need the axle torque's spectrum. */
    if (sim_bandpass_envelope(ws, raw->i1q, nz, fs, r->truth.mode_freq_pred, sc->torsion_band, 5.0,
                              e3, NULL) != 0) {
        rc = TORSIO_SIM_ERR_NOMEM;
        sim_msg(msg, msg_len, "out of memory in the band-pass");
        goto done;
    }
    for (int64_t k = 0; k < n; k++)
        D[TORSIO_CH_I1Q_MODE_ENV][k] = (float)e3[k];

    /* §7 slip: some wheel's creep past the peak of its current mu(s, L). */
    {
        double peak_w = -HUGE_VAL;
        double cL[2] = {NAN, NAN}, cv[2] = {NAN, NAN}, cs[2] = {0, 0};
        for (int64_t k = 0; k < n; k++) {
            flag[k] = 0;
            double v = D[TORSIO_CH_V][k];
            for (int w = 0; w < 2; w++) {
                double wv = D[TORSIO_CH_W_L + w][k];
                if (wv > peak_w)
                    peak_w = wv;
                if (m->adhesion == TORSIO_SIM_ADH_NONE)
                    continue;
                double L = D[TORSIO_CH_LEVEL_L + w][k];
                /* The peak depends on the Level and (Polach) on speed: cache it. */
                if (L != cL[w] || (m->d.law == TORSIO_ADHESION_POLACH && fabs(v - cv[w]) > 0.05)) {
                    torsio_adhesion_peak(&m->d, L, v, &cs[w], NULL);
                    cL[w] = L;
                    cv[w] = v;
                }
                double s = D[TORSIO_CH_S_L + w][k];
                if (fabs(s) > cs[w])
                    flag[k] = 1;
            }
        }
        r->truth.peak_slip_velocity = peak_w;
        if (add_intervals(r, flag, TORSIO_LABEL_SLIP, &cap) != 0) {
            rc = TORSIO_SIM_ERR_NOMEM;
            goto done;
        }
    }

    /* Level drop transient in the controller's (measured) currents, noise free. */
    {
        double td = NAN;
        for (int64_t k = 1; k < n && isnan(td); k++)
            if (D[TORSIO_CH_LEVEL_L][k] != D[TORSIO_CH_LEVEL_L][0] ||
                D[TORSIO_CH_LEVEL_R][k] != D[TORSIO_CH_LEVEL_R][0])
                td = (double)(k - 1) / fs;
        if (sc->level_basis == TORSIO_BASIS_TIME) { /* exact time of the first change */
            for (int w = 0; w < 2; w++)
                for (int k = 1; k < sc->n_points[w]; k++)
                    if (sc->points[w][k].level != sc->points[w][k - 1].level &&
                        (isnan(td) || sc->points[w][k].at < td)) {
                        td = sc->points[w][k].at;
                        break;
                    }
        }
        r->truth.t_drop = td;
        r->truth.diq_drop = r->truth.did_drop = NAN;
        r->truth.t_diq_drop = r->truth.t_did_drop = NAN;
        if (isfinite(td)) {
            drop_transient(raw->i1q, n, fs, td, &r->truth.diq_drop, &r->truth.t_diq_drop);
            drop_transient(raw->i1d, n, fs, td, &r->truth.did_drop, &r->truth.t_did_drop);
        }
    }

    if (r->n_labels > 1)
        qsort(r->labels, (size_t)r->n_labels, sizeof *r->labels, cmp_label);

    /* Lowest torque command after the first detection. */
    if (isfinite(r->antislip_detect_time)) {
        double mn = HUGE_VAL;
        for (int64_t k = (int64_t)(r->antislip_detect_time * fs); k < n; k++)
            if (D[TORSIO_CH_M_REF][k] < mn)
                mn = D[TORSIO_CH_M_REF][k];
        r->antislip_min_torque = mn;
    }

done:
    return rc;
}
