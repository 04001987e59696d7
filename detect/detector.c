/* torsio streaming detector (issue 4): wheelset torsional oscillation and wheel slip from the
 * traction motor's q-axis current i1q (optionally i1d and the references i1q*, i1d*).
 *
 * Signal path, all fixed-size state planned in create:
 *  1. Polyphase FIR decimation (windowed-sinc, DEC_K taps per phase) from f_s to f_d ~ 500 Hz:
 *     every input sample costs DEC_K multiply-adds into DEC_K independent accumulators, each
 *     reset when its output is emitted, so nothing grows or drifts over a 24 h run.
 *  2. Band analysis at f_d: overlapping blocks of N samples (about seven periods of the predicted
 *     mode, hop N/3); each block has its quadratic trend removed by least squares (commanded
 *     torque ramps are piecewise linear), is Hann-windowed and goes through a Goertzel bank
 *     across the predicted band plus two guard bins outside it. Goertzel state lives only within
 *     one block (spandsp's dtmf.c resets per block the same way). Guard-bin energy marks blocks
 *     hit by broadband transients (ramp corners, steps), whose in-band values are not trusted.
 *  3. Every half second an FFTW r2c spectrum (1 s Hann frame) gives the white noise floor (median
 *     bin, input-referred through the decimation filter's response) and the strongest peak over a
 *     wide range (tracking outside the predicted band).
 *  4. Tracking: peak bin with parabolic interpolation on the log power; amplitude noise-corrected;
 *     modal decay or growth rate from the lag-N correlation of each bin's complex block value
 *     (non-overlapping blocks, so white noise does not correlate); zeta = -growth / omega, mapped
 *     to the contact damping per wheel and the i1q amplitude to the axle torque through tables
 *     of the linear model (torsio_modes_compute) over wheel wear and contact damping.
 *  5. Decisions: a bank of CUSUM tests, one per bin, on the log-likelihood ratio of a sinusoid of
 *     the limit amplitude against the measured noise floor (Rician against exponential power),
 *     with threshold ln(ARL0) from the false-alarm target (Lorden's bound); lines (constant
 *     amplitude and frequency either stationary or drifting steadily, as inverter harmonics at
 *     6 f1 do) and stationary background tones are vetoed; torsion needs the amplitude limit (or
 *     self-excited growth) and light damping for min_duration. Slip: a dip of the 10 ms means of
 *     i1q (or of i1q - i1q*) against the linear extrapolation of its past, of the size and
 *     speed the lagging speed feed-forward produces (MODEL.md §4), not a step and not a ramp;
 *     a rise of i1d; or the wheelset mode turning self-excited. */
#include "torsio/detect.h"

#include <complex.h>
#include <fftw3.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "torsio/modes.h"

#define DEC_K       8    /* polyphase taps per phase */
#define DEC_MAX     256  /* largest decimation factor */
#define FD_TARGET   500. /* decimated rate aimed at [Hz] */
#define MAX_BINS    32   /* Goertzel bins across the band */
#define N_GUARD     2    /* guard bins, below and above the band */
#define BLOCK_MAX   256  /* decimated samples per analysis block */
#define LAG         3    /* hops between the blocks correlated for damping (hop = N / LAG) */
#define HIST        64   /* block history for the line test */
#define NFFT_MAX    512  /* wideband spectrum frame */
#define SLIP_HIST   64   /* 10 ms means kept for the slip baseline */
#define SLIP_RECENT 20   /* the newest means excluded from the baseline fit (0.2 s) */
#define SLIP_CTX_S  3.0  /* low-adhesion context after the last slip evidence [s] */
#define NOVEL_K     10.0 /* a new oscillation: block power over NOVEL_K x its bin's background */
#define NOVEL_DECAY 0.7  /* ... and not decaying: amplitude >= this x the two blocks before */
#define N_WEAR      5
#define N_DAMP      9
#define N_SIG       48 /* decay rates tabulated for the lag-correlation inverse */
typedef float v4sf __attribute__((vector_size(16)));  /* 4 float lanes */
typedef double v2df __attribute__((vector_size(16))); /* 2 double lanes */
#define NB_PAD (((MAX_BINS + N_GUARD) + 3) / 4 * 4)   /* bins padded to whole quads */
#define MAX_CH 2 /* decimated channels: q (i1q or i1q - i1q*), d (i1d or i1d - i1d*) */

/* ---- errors ------------------------------------------------------------------------------ */

const char *torsio_detect_strerror(int err)
{
    switch (err) {
    case TORSIO_DETECT_OK: return "success";
    case TORSIO_DETECT_ERR_NULL: return "a required pointer argument is NULL";
    case TORSIO_DETECT_ERR_RATE: return "sample rate not finite or too low for the band";
    case TORSIO_DETECT_ERR_DRIVE: return "the drive description does not validate";
    case TORSIO_DETECT_ERR_BAND: return "band limits invalid (need 0 < lo < hi < Nyquist)";
    case TORSIO_DETECT_ERR_FALARM: return "false-alarm target not in (0, 3600] per hour";
    case TORSIO_DETECT_ERR_AMPLITUDE: return "minimum amplitude negative or not finite";
    case TORSIO_DETECT_ERR_NOMEM: return "out of memory";
    case TORSIO_DETECT_ERR_MODEL: return "the linear model found no wheelset torsional mode";
    case TORSIO_DETECT_ERR_INPUTS: return "input mask lacks i1q or has unknown bits";
    case TORSIO_DETECT_ERR_SAMPLE: return "a sample is NaN or infinite";
    case TORSIO_DETECT_ERR_DURATION: return "minimum duration negative, not finite or over 60 s";
    default: return "unknown torsio_detect error code";
    }
}

void torsio_detect_config_default(torsio_detect_config *cfg)
{
    if (!cfg)
        return;
    memset(cfg, 0, sizeof *cfg);
    cfg->sample_rate = 5000.0;
    cfg->inputs = TORSIO_IN_IQ;
    cfg->drive = NULL;
    cfg->band_lo = cfg->band_hi = 0.0;
    cfg->false_alarm_per_h = 0.1;
    cfg->min_amp_A = 0.0;
    cfg->min_axle_kNm = 5.0;
    cfg->min_duration = 0.1;
}

/* ---- state ------------------------------------------------------------------------------- */

typedef struct flagstate {
    int up;                          /* raised */
    uint64_t id;                     /* id of the raised event */
    int64_t start;                   /* sample index raised */
    int64_t onset;                   /* change point */
    int cond;                        /* consecutive blocks/steps with the raise condition */
    int off;                         /* consecutive blocks/steps with the clear condition */
    double amp_peak;                 /* largest amplitude while raised [A] */
    double freq, zeta, growth, conf; /* tracker values at the peak amplitude */
    double sum_af, sum_a;            /* amplitude-weighted frequency while raised */
} flagstate;

struct torsio_detector {
    torsio_detect_config cfg;
    torsio_drive drive;

    /* plan */
    double fs, fd;             /* input and decimated rates [Hz] */
    int D;                     /* decimation factor */
    int nin;                   /* interleaved inputs per frame */
    int iq_ref, id_in, id_ref; /* offsets of the optional inputs in a frame, -1 if absent */
    int nch;                   /* decimated channels */
    float *taps; /* [D * DEC_K] polyphase table, taps[p * DEC_K + k] (owned, 16-byte aligned) */
    double band_lo, band_hi, f_mode;          /* [Hz] */
    int N, H;                                 /* block length and hop [decimated samples] */
    int M;                                    /* Goertzel bins */
    double bin_f[MAX_BINS + N_GUARD];         /* [Hz]; guards last */
    double bin_c[NB_PAD];                     /* 2 cos(omega); padding 0 */
    double bin_g[NB_PAD];                     /* |X| -> amplitude [A] at the bin, through |H_dec| */
    double complex bin_e[MAX_BINS + N_GUARD]; /* exp(-j omega) */
    double bin_df;                            /* bin spacing [Hz] */
    float win[BLOCK_MAX];
    double amp2_gain;  /* |X|^2 -> squared amplitude [A^2] of a tone at a bin centre */
    double pn_per_S;   /* noise power per bin [A^2] per two-sided input PSD [A^2/Hz] */
    double ginv[3][3]; /* inverse Gram matrix of 1, t, t^2 over a block */
    double hdec2[MAX_BINS + N_GUARD]; /* |H_dec(f)|^2 at each bin */
    int NF;                           /* FFT length */
    int fft_lo, fft_hi;               /* bins used for the noise floor */
    int fft_nlo, fft_nhi;             /* bins near the band (+-15 Hz), for line tracking */
    float fwin[NFFT_MAX];
    float fginv[NFFT_MAX / 2 + 1]; /* 1 / |H_dec|^2 per FFT bin */
    double fft_norm;               /* fd * sum(fwin^2) */
    double *fin;                   /* fftw_malloc, NF */
    fftw_complex *fout;            /* fftw_malloc, NF/2+1 */
    fftw_plan plan;
    /* linear model tables over wear (rows) and contact damping (columns) */
    double wear_f0[N_WEAR], wear_iq[N_WEAR]; /* mode freq at d=0 [Hz], i1q per axle [A/(N m)] */
    double tab_d[N_DAMP], tab_z[N_WEAR][N_DAMP];
    /* decision constants */
    double amp_lim;   /* torsion amplitude limit in A at the mode (0: unused) */
    double h_cusum;   /* CUSUM threshold */
    double zeta_max;  /* torsion needs a damping ratio below this */
    double zeta_warn; /* early warning below this */
    int md_blocks;    /* min_duration in blocks */
    double sig_tab[N_SIG], rho_tab[N_SIG]; /* decay rate [1/s] -> expected lag correlation */
    int warm_dec;                          /* decimated samples before decisions */
    int mper;                              /* decimated samples per 10 ms mean */

    /* ---- stream state (everything below is reset) ---- */
    int64_t pos; /* frames consumed */
    uint64_t overflow;
    uint64_t next_id;
    int phase;              /* decimator phase */
    v4sf acc[MAX_CH][2];    /* decimator accumulators, DEC_K = 8 lanes per channel */
    int64_t ndec;           /* decimated samples emitted */
    double ring[BLOCK_MAX]; /* last N decimated q samples, circular */
    int ring_i, hop_cnt;
    double work[BLOCK_MAX];
    double complex zhist[LAG][MAX_BINS]; /* normalised block values, circular over hops */
    int zhist_i;
    int64_t nblocks;
    double R0[MAX_BINS], bg[MAX_BINS];
    double complex R1[MAX_BINS];
    double S[MAX_BINS];       /* CUSUM per bin */
    int64_t S_zero[MAX_BINS]; /* block index where each CUSUM last left zero */
    float hf[HIST], ha[HIST]; /* history: frequency, amplitude */
    unsigned char hv[HIST];   /* history: peak present (above the noise) */
    int hist_i, hist_n;
    float fring[NFFT_MAX];       /* FFT ring of decimated q */
    float scratch[NFFT_MAX / 2]; /* noise-floor selection */
    int fring_i, fft_cnt;
    int64_t nfft;
    double S_in; /* input-referred two-sided noise PSD [A^2/Hz] */
    double fft_peak_hz;
    float fft_hist[6]; /* strongest peak near the band per FFT frame [Hz], 0: none */
    int fft_hist_i;
    double sweep_hz,
        sweep_slope;  /* a line drifting steadily near the band [Hz], [Hz/s]; 0 if none */
    int64_t sweep_at; /* decimated index of the newest frame's centre */
    int64_t nbg;      /* background updates */
    /* slip */
    double mq_acc, md_acc;
    int m_cnt;
    float mq[SLIP_HIST], mdd[SLIP_HIST];
    int m_i, m_n;
    double drop_prev[16]; /* drop of the 10 ms means below the extrapolated trend, newest first */
    int drop_ep;          /* current drop episode: 0 none, 1 slip-like, 2 commanded (a step) */
    int slip_cue_cnt;
    int slip_q_cnt;             /* consecutive means with the i1q drop in range */
    int64_t slip_last_evidence; /* sample of the last slip evidence */
    int64_t slip_onset;
    /* tracker outputs */
    torsio_detect_track track;
    double contact_d;
    int is_line, transient;
    double amp_s; /* amplitude averaged over min_duration */
    flagstate fl[3];
};

/* ---- helpers ----------------------------------------------------------------------------- */

static int is_fin(double x) { return x == x && fabs(x) <= DBL_MAX; }

/* ln I0(u) (Abramowitz & Stegun 9.8.1, 9.8.2) */
static double log_i0(double u)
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

static double interp1(const double *x, const double *y, int n, double xi)
{
    /* x ascending or descending; clamps at the ends */
    int asc = x[n - 1] > x[0];
    for (int i = 0; i + 1 < n; i++) {
        double a = x[i], b = x[i + 1];
        if ((asc && xi <= b) || (!asc && xi >= b) || i + 2 == n) {
            double t = (b != a) ? (xi - a) / (b - a) : 0.0;
            if (t < 0.0 && i == 0)
                t = 0.0;
            if (t > 1.0)
                t = 1.0;
            return y[i] + t * (y[i + 1] - y[i]);
        }
    }
    return y[0];
}

/* Frequency response magnitude squared of the decimation FIR at f. */
static double hdec2_at(const double *h, int L, double fs, double f)
{
    double complex s = 0;
    for (int j = 0; j < L; j++)
        s += h[j] * cexp(-I * 2.0 * M_PI * f / fs * j);
    double a = cabs(s);
    return a * a;
}

/* ---- create ------------------------------------------------------------------------------ */

/* Wheel wear sweep. Wear only goes one way: the sweep starts at the given drive's wheels (x = 0)
 * and ends (x = 1) at the embedded worn wheels of MODEL.md §6 (J_W 95 kg m^2, r_w 0.585 m) when
 * the given drive lies between the embedded new and worn wheels, i.e. it interpolates between the
 * given drive and the worn limit: the default drive sweeps 150 -> 95 kg m^2, J_W 120 sweeps
 * 120 -> 95, the worn drive does not sweep at all. A drive with heavier wheels than the embedded
 * new ones (another locomotive class) sweeps by the embedded ratios (95/150, 0.585/0.625); one
 * already lighter than the worn limit does not sweep. Scaling a worn drive by the ratios again
 * gave wheels (J_W 60 kg m^2) past any wear limit, where the model's wheelset mode merges with
 * the hollow-shaft mode near 80 Hz. */
typedef struct wear_end {
    double jw, rw; /* ratios of the most worn wheels to the given ones, in (0, 1] */
} wear_end;

static double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

static wear_end wear_end_of(const torsio_drive *base)
{
    torsio_drive n, w;
    torsio_drive_default(&n);
    torsio_drive_default_worn(&w);
    double jn = 0.5 * (n.J_Wl + n.J_Wr), jw = 0.5 * (w.J_Wl + w.J_Wr);
    double jb = 0.5 * (base->J_Wl + base->J_Wr);
    wear_end e;
    e.jw = clamp(jw / jb, jw / jn, 1.0);
    e.rw = clamp(w.r_w / base->r_w, w.r_w / n.r_w, 1.0);
    return e;
}

static void drive_at_wear(const torsio_drive *base, wear_end e, double x, torsio_drive *d)
{
    *d = *base;
    double jw = 1.0 - x * (1.0 - e.jw), rw = 1.0 - x * (1.0 - e.rw);
    d->J_Wl = base->J_Wl * jw;
    d->J_Wr = base->J_Wr * jw;
    d->r_w = base->r_w * rw;
}

/* The wheelset mode of the linear model at contact damping dw, or NULL. At dw = 0 the chain is
 * free (rigid-body eigenvalue pair at 0), and dgeev may return it as a complex pair of a few
 * 1e-7 Hz that carries most axle energy and is then taken for the wheelset mode, with a
 * meaningless i1q-per-axle transfer (3e-10 A/(N m)). A mode below MODE_FMIN is no torsional
 * mode: then the model is evaluated at a physically negligible damping instead. */
#define MODE_FMIN 1.0 /* [Hz] */
static const torsio_mode *wheelset_at(const torsio_drive *d, double dw, torsio_modes *m)
{
    char msg[128];
    for (int attempt = 0; attempt < 2; attempt++) {
        torsio_op op;
        torsio_op_free(&op);
        op.electrical = 1;
        op.d_w[0] = op.d_w[1] = dw + (attempt ? 1.0 : 0.0);
        if (torsio_modes_compute(d, &op, m, msg, sizeof msg) != 0 || m->wheelset < 0)
            return NULL;
        const torsio_mode *ws = &m->mode[m->wheelset];
        if (ws->freq >= MODE_FMIN && m->iq_per_axle > 0.0)
            return ws;
    }
    return NULL;
}

static int plan_model(torsio_detector *det)
{
    static const double dgrid[N_DAMP] = {2e4, 1e4, 5e3, 2e3, 0.0, -500., -1e3, -2e3, -4e3};
    double flo = 1e9, fhi = 0.0;
    wear_end we = wear_end_of(&det->drive);
    for (int w = 0; w < N_WEAR; w++) {
        torsio_drive d;
        drive_at_wear(&det->drive, we, (double)w / (N_WEAR - 1), &d);
        for (int k = 0; k < N_DAMP; k++) {
            torsio_modes m;
            det->tab_d[k] = dgrid[k];
            const torsio_mode *ws = wheelset_at(&d, dgrid[k], &m);
            if (!ws) {
                det->tab_z[w][k] = k > 0 ? det->tab_z[w][k - 1] : 1.0;
                continue;
            }
            det->tab_z[w][k] = ws->zeta;
            if (dgrid[k] == 0.0) {
                det->wear_f0[w] = ws->freq;
                det->wear_iq[w] = m.iq_per_axle;
            }
            if (ws->zeta < 0.15) { /* lightly damped enough to ring */
                if (ws->freq < flo)
                    flo = ws->freq;
                if (ws->freq > fhi)
                    fhi = ws->freq;
            }
        }
        if (!(det->wear_f0[w] > 0.0) || !(det->wear_iq[w] > 0.0))
            return TORSIO_DETECT_ERR_MODEL;
    }
    if (!(fhi > 0.0))
        return TORSIO_DETECT_ERR_MODEL;
    det->f_mode = det->wear_f0[0];
    if (det->cfg.band_lo == 0.0 && det->cfg.band_hi == 0.0) {
        det->band_lo = flo - fmax(2.5, 0.05 * flo);
        det->band_hi = fhi + fmax(2.5, 0.05 * fhi);
    } else {
        det->band_lo = det->cfg.band_lo;
        det->band_hi = det->cfg.band_hi;
        if (det->f_mode < det->band_lo || det->f_mode > det->band_hi)
            det->f_mode = 0.5 * (det->band_lo + det->band_hi);
    }
    return 0;
}

static int plan_dsp(torsio_detector *det)
{
    double fs = det->fs;
    double target = fmax(FD_TARGET, 4.5 * det->band_hi);
    int D = (int)floor(fs / target);
    if (D < 1)
        D = 1;
    if (D > DEC_MAX)
        D = DEC_MAX;
    det->D = D;
    det->fd = fs / D;
    double fd = det->fd;
    /* decimation FIR: Blackman-windowed sinc, cutoff 0.3 f_d, DC gain 1 */
    int L = D * DEC_K;
    double *h = malloc(sizeof(double) * (size_t)L);
    det->taps = aligned_alloc(16, sizeof(float) * (size_t)L);
    if (!h || !det->taps) {
        free(h);
        return TORSIO_DETECT_ERR_NOMEM;
    }
    double fc = (D == 1) ? 0.45 * fs : 0.3 * fd, sum = 0.0;
    for (int j = 0; j < L; j++) {
        double t = j - 0.5 * (L - 1);
        double x = 2.0 * fc / fs * t;
        double sinc = fabs(x) < 1e-12 ? 1.0 : sin(M_PI * x) / (M_PI * x);
        double w = (L == 1) ? 1.0
                            : 0.42 - 0.5 * cos(2 * M_PI * j / (L - 1)) +
                                  0.08 * cos(4 * M_PI * j / (L - 1));
        h[j] = sinc * w;
        sum += h[j];
    }
    for (int j = 0; j < L; j++)
        h[j] /= sum;
    for (int p = 0; p < D; p++)
        for (int k = 0; k < DEC_K; k++)
            det->taps[p * DEC_K + k] = (float)h[k * D + D - 1 - p];

    /* analysis block: about seven periods of the mode, a multiple of LAG */
    double periods = fmax(4.0, round(0.13 * det->f_mode));
    int N = (int)lround(periods * fd / det->f_mode);
    N = (N / LAG) * LAG;
    if (N > BLOCK_MAX)
        N = (BLOCK_MAX / LAG) * LAG;
    if (N < 4 * LAG)
        N = 4 * LAG;
    det->N = N;
    det->H = N / LAG;
    double sw = 0.0, sw2 = 0.0;
    for (int n = 0; n < N; n++) {
        double w = 0.5 - 0.5 * cos(2.0 * M_PI * (n + 0.5) / N);
        det->win[n] = (float)w;
        sw += (double)det->win[n];
        sw2 += (double)det->win[n] * (double)det->win[n];
    }
    det->amp2_gain = 4.0 / (sw * sw);
    /* Lag correlation a resonance of decay rate sigma gives between blocks LAG hops apart,
     * through the window: sum_k a_w(k) e^{-sigma |Delta + k|} / sum_k a_w(k) e^{-sigma |k|},
     * a_w the window's autocorrelation (narrowband approximation at the peak bin). */
    for (int q = 0; q < N_SIG; q++) {
        double sg = 0.25 * pow(1.17, q) - 0.25; /* 0 .. ~400 1/s */
        double num = 0.0, den = 0.0;
        for (int k = -(N - 1); k <= N - 1; k++) {
            double aw = 0.0;
            for (int n = 0; n < N; n++)
                if (n + k >= 0 && n + k < N)
                    aw += (double)det->win[n] * (double)det->win[n + k];
            num += aw * exp(-sg * fabs((double)(N + k)) / fd);
            den += aw * exp(-sg * fabs((double)k) / fd);
        }
        det->sig_tab[q] = sg;
        det->rho_tab[q] = num / den;
    }
    det->pn_per_S = fd * sw2 * det->amp2_gain;
    /* Gram matrix of 1, t, t^2 with t in [-1, 1] */
    double G[3][3] = {{0}};
    for (int n = 0; n < N; n++) {
        double t = 2.0 * n / (N - 1) - 1.0, b[3] = {1.0, t, t * t};
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                G[i][j] += b[i] * b[j];
    }
    {
        double a = G[0][0], b = G[0][1], c = G[0][2], d = G[1][0], e = G[1][1], f = G[1][2],
               g = G[2][0], hh = G[2][1], k = G[2][2];
        double det3 = a * (e * k - f * hh) - b * (d * k - f * g) + c * (d * hh - e * g);
        det->ginv[0][0] = (e * k - f * hh) / det3;
        det->ginv[0][1] = (c * hh - b * k) / det3;
        det->ginv[0][2] = (b * f - c * e) / det3;
        det->ginv[1][0] = (f * g - d * k) / det3;
        det->ginv[1][1] = (a * k - c * g) / det3;
        det->ginv[1][2] = (c * d - a * f) / det3;
        det->ginv[2][0] = (d * hh - e * g) / det3;
        det->ginv[2][1] = (b * g - a * hh) / det3;
        det->ginv[2][2] = (a * e - b * d) / det3;
    }
    /* Goertzel bins: a quarter of the block resolution apart across the band */
    double res = fd / N, df = 0.25 * res;
    int M = (int)floor((det->band_hi - det->band_lo) / df) + 1;
    if (M > MAX_BINS) {
        M = MAX_BINS;
        df = (det->band_hi - det->band_lo) / (M - 1);
    }
    if (M < 3) {
        M = 3;
        df = (det->band_hi - det->band_lo) / 2.0;
    }
    det->M = M;
    det->bin_df = df;
    for (int b = 0; b < M; b++)
        det->bin_f[b] = det->band_lo + b * df;
    /* guards: two block resolutions outside the band, kept above 5 Hz and below 0.45 f_d */
    det->bin_f[M] = fmax(5.0, det->band_lo - 2.5 * res);
    det->bin_f[M + 1] = fmin(0.45 * fd, det->band_hi + 2.5 * res);
    for (int b = 0; b < M + N_GUARD; b++) {
        double om = 2.0 * M_PI * det->bin_f[b] / fd;
        det->bin_c[b] = 2.0 * cos(om);
        det->bin_e[b] = cexp(-I * om);
        det->hdec2[b] = hdec2_at(h, L, fs, det->bin_f[b]);
        det->bin_g[b] = sqrt(det->amp2_gain / det->hdec2[b]);
    }
    /* wideband FFT: about 1 s, power of two */
    int NF = 64;
    while (NF < NFFT_MAX && NF < fd)
        NF *= 2;
    det->NF = NF;
    double sf2 = 0.0;
    for (int n = 0; n < NF; n++) {
        det->fwin[n] = (float)(0.5 - 0.5 * cos(2.0 * M_PI * (n + 0.5) / NF));
        sf2 += (double)det->fwin[n] * (double)det->fwin[n];
    }
    det->fft_norm = fd * sf2;
    for (int k = 0; k <= NF / 2; k++) {
        double g2 = hdec2_at(h, L, fs, k * fd / NF);
        det->fginv[k] = (float)(g2 > 1e-3 ? 1.0 / g2 : 0.0);
    }
    det->fft_lo = (int)ceil(10.0 * NF / fd);
    det->fft_hi = (int)floor(fmin(0.35 * fd, 2.5 * det->band_hi) * NF / fd);
    det->fft_nlo = (int)fmax(1.0, floor((det->band_lo - 15.0) * NF / fd));
    det->fft_nhi = (int)fmin(NF / 2 - 1, ceil((det->band_hi + 15.0) * NF / fd));
    free(h);
    return 0;
}

static int make_plan(torsio_detector *det)
{
    det->fin = fftw_malloc(sizeof(double) * (size_t)det->NF);
    det->fout = fftw_malloc(sizeof(fftw_complex) * (size_t)(det->NF / 2 + 1));
    if (!det->fin || !det->fout)
        return TORSIO_DETECT_ERR_NOMEM;
    det->plan = fftw_plan_dft_r2c_1d(det->NF, det->fin, det->fout, FFTW_ESTIMATE);
    return det->plan ? 0 : TORSIO_DETECT_ERR_NOMEM;
}

static int validate(const torsio_detect_config *c, double *lo, double *hi)
{
    if ((c->inputs & TORSIO_IN_IQ) == 0 ||
        (c->inputs &
         ~(unsigned)(TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF | TORSIO_IN_ID_REF)))
        return TORSIO_DETECT_ERR_INPUTS;
    if (!is_fin(c->sample_rate) || c->sample_rate < 200.0 || c->sample_rate > 1e7)
        return TORSIO_DETECT_ERR_RATE;
    if (!is_fin(c->band_lo) || !is_fin(c->band_hi))
        return TORSIO_DETECT_ERR_BAND;
    if (!(c->band_lo == 0.0 && c->band_hi == 0.0)) {
        if (c->band_lo <= 0.0 || c->band_hi <= c->band_lo || c->band_hi >= 0.5 * c->sample_rate)
            return TORSIO_DETECT_ERR_BAND;
        if (c->sample_rate <= 4.0 * c->band_hi)
            return TORSIO_DETECT_ERR_RATE;
    }
    *lo = c->band_lo;
    *hi = c->band_hi;
    if (!is_fin(c->false_alarm_per_h) || c->false_alarm_per_h <= 0.0 ||
        c->false_alarm_per_h > 3600.0)
        return TORSIO_DETECT_ERR_FALARM;
    if (!is_fin(c->min_amp_A) || c->min_amp_A < 0.0 || !is_fin(c->min_axle_kNm) ||
        c->min_axle_kNm < 0.0)
        return TORSIO_DETECT_ERR_AMPLITUDE;
    if (!is_fin(c->min_duration) || c->min_duration < 0.0 || c->min_duration > 60.0)
        return TORSIO_DETECT_ERR_DURATION;
    return 0;
}

static double iq_per_axle_at(const torsio_detector *det, double f)
{
    return interp1(det->wear_f0, det->wear_iq, N_WEAR, f);
}

/* Amplitude limit in A at frequency f. */
static double amp_limit(const torsio_detector *det, double f)
{
    double a = 0.0, b = 0.0;
    if (det->cfg.min_amp_A > 0.0)
        a = det->cfg.min_amp_A;
    if (det->cfg.min_axle_kNm > 0.0)
        b = det->cfg.min_axle_kNm * 1e3 * iq_per_axle_at(det, f);
    if (a > 0.0 && b > 0.0)
        return fmin(a, b);
    return a > 0.0 ? a : b;
}

static void det_reset(torsio_detector *det)
{
    size_t off = offsetof(torsio_detector, pos);
    memset((char *)det + off, 0, sizeof *det - off);
    det->next_id = 1;
    det->slip_last_evidence = -1;
    det->S_in = 0.0;
}

torsio_detector *torsio_detect_create(const torsio_detect_config *cfg, int *err)
{
    int e = 0;
    double lo, hi;
    torsio_detector *det = NULL;
    if (!cfg) {
        e = TORSIO_DETECT_ERR_NULL;
        goto fail;
    }
    if ((e = validate(cfg, &lo, &hi)) != 0)
        goto fail;
    det = calloc(1, sizeof *det);
    if (!det) {
        e = TORSIO_DETECT_ERR_NOMEM;
        goto fail;
    }
    det->cfg = *cfg;
    if (cfg->drive)
        det->drive = *cfg->drive;
    else
        torsio_drive_default(&det->drive);
    det->cfg.drive = NULL; /* no caller pointer kept */
    if (torsio_drive_validate(&det->drive, NULL, 0) != 0) {
        e = TORSIO_DETECT_ERR_DRIVE;
        goto fail;
    }
    det->fs = cfg->sample_rate;
    unsigned in = cfg->inputs;
    int idx = 1;
    det->id_in = det->iq_ref = det->id_ref = -1;
    if (in & TORSIO_IN_ID)
        det->id_in = idx++;
    if (in & TORSIO_IN_IQ_REF)
        det->iq_ref = idx++;
    if (in & TORSIO_IN_ID_REF)
        det->id_ref = idx++;
    det->nin = idx;
    det->nch = det->id_in >= 0 ? 2 : 1;
    if ((e = plan_model(det)) != 0)
        goto fail;
    if (det->band_hi >= 0.5 * det->fs || det->fs <= 4.0 * det->band_hi) {
        e = TORSIO_DETECT_ERR_RATE;
        goto fail;
    }
    if ((e = plan_dsp(det)) != 0)
        goto fail;
    if ((e = make_plan(det)) != 0)
        goto fail;
    det->amp_lim = amp_limit(det, det->f_mode);
    {
        double hop_s = det->H / det->fd;
        double arl = 3600.0 / hop_s / cfg->false_alarm_per_h * det->M;
        det->h_cusum = log(arl);
    }
    det->zeta_max = 0.02;
    det->zeta_warn = 0.006;
    det->md_blocks = (int)ceil(cfg->min_duration * det->fd / det->H - 1e-9);
    if (det->md_blocks < 1)
        det->md_blocks = 1;
    det->warm_dec = det->NF + DEC_K;
    det->mper = (int)lround(0.01 * det->fd);
    if (det->mper < 1)
        det->mper = 1;
    det_reset(det);
    if (err)
        *err = 0;
    return det;
fail:
    torsio_detect_destroy(det);
    if (err)
        *err = e;
    return NULL;
}

void torsio_detect_destroy(torsio_detector *det)
{
    if (!det)
        return;
    if (det->plan)
        fftw_destroy_plan(det->plan);
    if (det->fin)
        fftw_free(det->fin);
    if (det->fout)
        fftw_free(det->fout);
    free(det->taps);
    free(det);
}

void torsio_detect_reset(torsio_detector *det)
{
    if (det)
        det_reset(det);
}

torsio_detector *torsio_detect_clone(const torsio_detector *src)
{
    if (!src)
        return NULL;
    torsio_detector *det = malloc(sizeof *det);
    if (!det)
        return NULL;
    memcpy(det, src, sizeof *det);
    det->taps = NULL;
    det->fin = NULL;
    det->fout = NULL;
    det->plan = NULL;
    size_t nt = sizeof(float) * (size_t)(src->D * DEC_K);
    det->taps = aligned_alloc(16, nt);
    if (!det->taps || make_plan(det) != 0) {
        torsio_detect_destroy(det);
        return NULL;
    }
    memcpy(det->taps, src->taps, nt);
    return det;
}

uint64_t torsio_detect_overflow(const torsio_detector *det) { return det ? det->overflow : 0; }

int64_t torsio_detect_position(const torsio_detector *det) { return det ? det->pos : 0; }

int64_t torsio_detect_warmup(const torsio_detector *det)
{
    return det ? (int64_t)(det->warm_dec + HIST * det->H + DEC_K) * det->D : 0;
}

size_t torsio_detect_state_bytes(const torsio_detector *det)
{
    if (!det)
        return 0;
    return sizeof *det + sizeof(float) * (size_t)(det->D * DEC_K) +
           sizeof(double) * (size_t)det->NF + sizeof(fftw_complex) * (size_t)(det->NF / 2 + 1);
}

int torsio_detect_get_track(const torsio_detector *det, torsio_detect_track *out)
{
    if (!det || !out)
        return TORSIO_DETECT_ERR_NULL;
    *out = det->track;
    return 0;
}

int torsio_detect_band(const torsio_detector *det, double *lo_hz, double *hi_hz, double *f_mode_hz)
{
    if (!det)
        return TORSIO_DETECT_ERR_NULL;
    if (lo_hz)
        *lo_hz = det->band_lo;
    if (hi_hz)
        *hi_hz = det->band_hi;
    if (f_mode_hz)
        *f_mode_hz = det->f_mode;
    return 0;
}

/* ---- events ------------------------------------------------------------------------------ */

typedef struct outbuf {
    torsio_event *ev;
    size_t cap, n;
} outbuf;

static void emit(torsio_detector *det, outbuf *o, const torsio_event *e)
{
    if (o->n < o->cap)
        o->ev[o->n++] = *e;
    else
        det->overflow++;
}

static void fill_event(const torsio_detector *det, torsio_event *e, int kind, const flagstate *f)
{
    memset(e, 0, sizeof *e);
    e->id = f->id;
    e->kind = kind;
    e->start = f->start;
    e->end = -1;
    e->onset = f->onset <= f->start ? f->onset : f->start;
    e->freq_hz = f->freq;
    e->amp_A = f->amp_peak;
    double ipa = iq_per_axle_at(det, f->freq > 0 ? f->freq : det->f_mode);
    e->axle_kNm = ipa > 0 ? f->amp_peak / ipa / 1e3 : 0.0;
    e->zeta = f->zeta;
    e->growth_per_s = f->growth;
    e->confidence = f->conf;
    if (kind == TORSIO_EV_SLIP) {
        e->freq_hz = 0.0;
        e->amp_A = 0.0;
        e->axle_kNm = 0.0;
    }
}

/* Keep the tracker's values at the largest amplitude seen while a flag is up. */
static void snapshot(torsio_detector *det, flagstate *f, int kind, double amp)
{
    f->amp_peak = amp;
    f->freq = f->sum_a > 0 ? f->sum_af / f->sum_a : det->track.freq_hz;
    f->zeta = det->track.zeta;
    f->growth = det->track.growth_per_s;
    double c = kind == TORSIO_EV_SLIP ? det->track.slip_stat : det->track.torsion_stat;
    double conf = c > 0 ? 1.0 - exp(-2.0 * c) : 0.0;
    if (conf > f->conf)
        f->conf = conf;
}

static void raise_flag(torsio_detector *det, outbuf *o, int kind, int64_t onset, double amp)
{
    flagstate *f = &det->fl[kind - 1];
    if (f->up)
        return;
    f->conf = 0.0;
    f->sum_a = f->sum_af = 0.0;
    snapshot(det, f, kind, amp);
    f->up = 1;
    f->id = det->next_id++;
    f->start = det->pos;
    f->onset = onset;
    f->off = 0;
    det->track.flags |= 1u << (kind - 1);
    torsio_event e;
    fill_event(det, &e, kind, f);
    e.phase = TORSIO_EV_RAISED;
    emit(det, o, &e);
}

static void clear_flag(torsio_detector *det, outbuf *o, int kind)
{
    flagstate *f = &det->fl[kind - 1];
    if (!f->up)
        return;
    torsio_event e;
    fill_event(det, &e, kind, f);
    e.phase = TORSIO_EV_CLEARED;
    e.end = det->pos;
    emit(det, o, &e);
    f->up = 0;
    f->cond = 0;
    f->off = 0;
    det->track.flags &= ~(1u << (kind - 1));
}

/* ---- wideband spectrum ------------------------------------------------------------------- */

static void swapf(float *a, float *b)
{
    float t = *a;
    *a = *b;
    *b = t;
}

/* k-th smallest of v[0..n) (Hoare's selection), v reordered. */
static float select_k(float *v, int n, int k)
{
    int lo = 0, hi = n - 1;
    while (lo < hi) {
        float p = v[(lo + hi) / 2];
        int i = lo, j = hi;
        while (i <= j) {
            while (v[i] < p)
                i++;
            while (v[j] > p)
                j--;
            if (i <= j)
                swapf(&v[i++], &v[j--]);
        }
        if (k <= j)
            hi = j;
        else if (k >= i)
            lo = i;
        else
            break;
    }
    return v[k];
}

/* fftw_complex is C99 double complex here (complex.h comes first). */
static double pw(fftw_complex c) { return creal(c) * creal(c) + cimag(c) * cimag(c); }

static void do_fft(torsio_detector *det)
{
    int NF = det->NF;
    double mean = 0.0, slope = 0.0, tm = 0.5 * (NF - 1), tt = 0.0;
    for (int n = 0; n < NF; n++) {
        double x = det->fring[(det->fring_i + n) % NF];
        mean += x;
    }
    mean /= NF;
    for (int n = 0; n < NF; n++) {
        double x = det->fring[(det->fring_i + n) % NF] - mean, t = n - tm;
        slope += x * t;
        tt += t * t;
    }
    slope /= tt;
    for (int n = 0; n < NF; n++) {
        double x = det->fring[(det->fring_i + n) % NF] - mean - slope * (n - tm);
        det->fin[n] = x * (double)det->fwin[n];
    }
    fftw_execute(det->plan);
    /* noise floor: median of input-referred bin powers (reuse work as scratch) */
    float *scratch = det->scratch;
    int cnt = 0, kmax = -1;
    double pmax = 0.0;
    for (int k = det->fft_lo; k <= det->fft_hi && cnt < NFFT_MAX / 2; k++) {
        double p = pw(det->fout[k]) * (double)det->fginv[k];
        scratch[cnt++] = (float)p;
        if (p > pmax) {
            pmax = p;
            kmax = k;
        }
    }
    if (cnt < 3)
        return;
    double med = (double)select_k(scratch, cnt, cnt / 2);
    double S = med / M_LN2 / det->fft_norm;
    if (det->nfft == 0 || S < det->S_in)
        det->S_in = S;
    else
        det->S_in += 0.1 * (S - det->S_in);
    if (kmax > 0 && pmax > 20.0 * med) {
        double a = pw(det->fout[kmax - 1]), b = pw(det->fout[kmax]), c = pw(det->fout[kmax + 1]);
        double la = log(a + 1e-30), lb = log(b + 1e-30), lc = log(c + 1e-30);
        double den = la - 2 * lb + lc, dl = den < 0 ? 0.5 * (la - lc) / den : 0.0;
        det->fft_peak_hz = (kmax + dl) * det->fd / NF;
    } else {
        det->fft_peak_hz = 0.0;
    }
    /* line tracking near the band: the strongest narrow peak there, frame by frame */
    {
        int kb = -1;
        double pb = 0.0;
        for (int k = det->fft_nlo; k <= det->fft_nhi; k++) {
            double p = pw(det->fout[k]) * (double)det->fginv[k];
            if (p > pb) {
                pb = p;
                kb = k;
            }
        }
        float fh = 0.0f;
        if (kb > 0 && kb < NF / 2 && pb > 30.0 * med) {
            double la = log(pw(det->fout[kb - 1]) + 1e-30), lb = log(pw(det->fout[kb]) + 1e-30),
                   lc = log(pw(det->fout[kb + 1]) + 1e-30);
            double den = la - 2 * lb + lc, dl = den < 0 ? 0.5 * (la - lc) / den : 0.0;
            fh = (float)((kb + dl) * det->fd / NF);
        }
        det->fft_hist[det->fft_hist_i] = fh;
        det->fft_hist_i = (det->fft_hist_i + 1) % 6;
        det->sweep_hz = 0.0;
        /* the last 4 frames (1.5 s apart at the ends), all with a peak, on a straight line */
        double t[4], f[4], st = 0, sf = 0, stt = 0, stf = 0;
        int ok = det->nfft >= 3;
        for (int i = 0; ok && i < 4; i++) {
            f[i] = det->fft_hist[(det->fft_hist_i + 2 + i) % 6];
            t[i] = i * 0.5 * NF / det->fd;
            ok = f[i] > 0.0f;
            st += t[i];
            sf += f[i];
            stt += t[i] * t[i];
            stf += t[i] * f[i];
        }
        if (ok) {
            double b = (4 * stf - st * sf) / (4 * stt - st * st), a = (sf - b * st) / 4, res = 0;
            for (int i = 0; i < 4; i++)
                res += (f[i] - a - b * t[i]) * (f[i] - a - b * t[i]);
            res = sqrt(res / 4);
            if (fabs(b) > 0.7 && res < 0.6) {
                det->sweep_hz = a + b * t[3];
                det->sweep_slope = b;
                det->sweep_at = det->ndec - NF / 2;
            }
        }
    }
    det->nfft++;
}

/* ---- block analysis ---------------------------------------------------------------------- */

/* Linear fit of the frequency history over the last n blocks, only blocks with a peak present:
 * slope [Hz/block], its standard error, residual rms [Hz], points used; amplitude mean, cv. */
typedef struct histfit {
    int n;
    double slope, se, res, amean, acv, trend;
} histfit;

static histfit hist_fit(const torsio_detector *det, int n, double pn)
{
    histfit h = {0, 0, 1e9, 1e9, 0, 1, 1};
    if (n > det->hist_n)
        n = det->hist_n > HIST ? HIST : (int)det->hist_n;
    double st = 0, sf = 0, stt = 0, stf = 0, sa = 0, saa = 0, a1 = 0, a2 = 0;
    int c = 0, c1 = 0, c2 = 0;
    for (int i = 0; i < n; i++) {
        int j = (det->hist_i - n + i + 2 * HIST) % HIST;
        if (!det->hv[j])
            continue;
        double t = i, f = det->hf[j], a = det->ha[j];
        st += t;
        sf += f;
        stt += t * t;
        stf += t * f;
        sa += a;
        saa += a * a;
        c++;
        if (i < n / 2) {
            a1 += a;
            c1++;
        } else {
            a2 += a;
            c2++;
        }
    }
    h.n = c;
    if (c < 4)
        return h;
    double den = c * stt - st * st;
    h.slope = (c * stf - st * sf) / den;
    double icpt = (sf - h.slope * st) / c, res = 0.0;
    for (int i = 0; i < n; i++) {
        int j = (det->hist_i - n + i + 2 * HIST) % HIST;
        if (!det->hv[j])
            continue;
        double r = det->hf[j] - (icpt + h.slope * i);
        res += r * r;
    }
    h.res = sqrt(res / c);
    double sxx = stt - st * st / c;
    h.se = sxx > 0 ? h.res / sqrt(sxx) : 1e9;
    h.amean = sa / c;
    double va = saa / c - h.amean * h.amean - 0.5 * pn; /* less what the white floor adds */
    h.acv = h.amean > 0 ? sqrt(fmax(va, 0.0)) / h.amean : 1.0;
    h.trend = (c1 > 0 && c2 > 0 && a1 > 0 && a2 > 0) ? fabs(log((a2 / c2) / (a1 / c1))) : 1.0;
    return h;
}

/* Returns the number of recent (12) blocks with a peak present. */
static int line_test(torsio_detector *det, double pn)
{
    /* A line has a constant amplitude and a frequency either fixed or moving steadily (inverter
     * harmonics follow the speed); a resonance's amplitude moves (grows, decays, or fluctuates
     * with the random excitation) while its frequency stays pinned to the mode. */
    double hop_s = det->H / det->fd;
    det->is_line = 0;
    histfit s = hist_fit(det, 12, pn); /* ~0.5 s: sweeping lines */
    if (s.n >= 5 && fabs(s.slope) / hop_s > 1.5 && fabs(s.slope) > 5.0 * s.se && s.res < 0.35)
        det->is_line = 1;
    histfit l = hist_fit(det, HIST, pn); /* ~2.8 s: constant lines */
    if (l.n >= HIST - 2 && l.acv < 0.12 && l.trend < 0.15 && l.res < 0.5)
        det->is_line = 1;
    return s.n;
}

/* Sustained exponential growth of the amplitude over the last 12 blocks (~0.5 s): the
 * log-amplitude rises with a least-squares slope above g_min [1/s], in both halves above
 * g_min / 2, and stays close to the straight line (rms residual below 0.15). A tone switched on jumps once and stays flat, which
 * the lag correlation alone would read as growth; the residual of that shape is large. */
static int growth_sustained(const torsio_detector *det, double pn, double g_min)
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

/* Frequency pinned: the last k blocks all have a peak and their frequencies scatter by less
 * than tol [Hz] (rms). A lightly damped mode, or a growing one, holds its frequency; the peak of
 * a randomly excited well-damped resonance wanders across its bandwidth 2 zeta f. */
static int freq_pinned(const torsio_detector *det, int k, double tol)
{
    if (det->hist_n < k)
        return 0;
    double s = 0, ss = 0;
    for (int i = 0; i < k; i++) {
        int j = (det->hist_i - 1 - i + 2 * HIST) % HIST;
        if (!det->hv[j])
            return 0;
        s += det->hf[j];
        ss += (double)det->hf[j] * det->hf[j];
    }
    double m = s / k;
    return sqrt(fmax(0.0, ss / k - m * m)) < tol;
}

static double zeta_from_d(const torsio_detector *det, double f, double zeta)
{
    int w = 0;
    double best = 1e9;
    for (int i = 0; i < N_WEAR; i++)
        if (fabs(det->wear_f0[i] - f) < best) {
            best = fabs(det->wear_f0[i] - f);
            w = i;
        }
    return interp1(det->tab_z[w], det->tab_d, N_DAMP, zeta);
}

static void on_block(torsio_detector *det, outbuf *o)
{
    int N = det->N, M = det->M;
    double *v = det->work;
    /* quadratic detrend by least squares, t in [-1, 1] */
    double m0 = 0, m1 = 0, m2 = 0, dt = 2.0 / (N - 1);
    {
        int r0 = det->ring_i, n1 = N - r0;
        memcpy(v, det->ring + r0, sizeof(double) * (size_t)n1);
        memcpy(v + n1, det->ring, sizeof(double) * (size_t)r0);
    }
    for (int n = 0; n < N; n++) {
        double x = v[n], t = n * dt - 1.0;
        m0 += x;
        m1 += x * t;
        m2 += x * t * t;
    }
    double c0 = det->ginv[0][0] * m0 + det->ginv[0][1] * m1 + det->ginv[0][2] * m2;
    double c1 = det->ginv[1][0] * m0 + det->ginv[1][1] * m1 + det->ginv[1][2] * m2;
    double c2 = det->ginv[2][0] * m0 + det->ginv[2][1] * m1 + det->ginv[2][2] * m2;
    for (int n = 0; n < N; n++) {
        double t = n * dt - 1.0;
        v[n] = (v[n] - c0 - c1 * t - c2 * t * t) * (double)det->win[n];
    }
    /* Goertzel bank, fresh state per block; four bins at a time so that the recurrences, each
     * bound by its own latency, run side by side */
    double x2[NB_PAD];
    double complex z[NB_PAD];
    {
        enum { NQ = NB_PAD / 2 };
        int nq = (M + N_GUARD + 1) / 2;
        v2df cq[NQ], pq[NQ], qq[NQ]; /* 2 cos(omega); s[n-1]; s[n-2] for two bins per lane pair */
        for (int k = 0; k < NQ; k++) {
            v2df c = {det->bin_c[2 * k], det->bin_c[2 * k + 1]}, zero = {0.0, 0.0};
            cq[k] = c;
            pq[k] = qq[k] = zero;
        }
        /* six lane pairs (twelve bins) per pass with the state in registers; s[n] =
         * (x[n] - s[n-2]) + c s[n-1], so that the subtraction does not wait for the product */
        for (int k0 = 0; k0 < nq; k0 += 6) {
            const v2df e0 = cq[k0], e1 = cq[k0 + 1], e2 = cq[k0 + 2], e3 = cq[k0 + 3],
                       e4 = cq[k0 + 4], e5 = cq[k0 + 5];
            v2df p0 = pq[k0], p1 = p0, p2 = p0, p3 = p0, p4 = p0, p5 = p0;
            v2df q0 = p0, q1 = p0, q2 = p0, q3 = p0, q4 = p0, q5 = p0;
            for (int n = 0; n < N; n++) {
                v2df x = {v[n], v[n]}, t;
#define GSTEP(P, Q, C)                                                                             \
    t = (x - Q) + C * P;                                                                           \
    Q = P;                                                                                         \
    P = t
                GSTEP(p0, q0, e0);
                GSTEP(p1, q1, e1);
                GSTEP(p2, q2, e2);
                GSTEP(p3, q3, e3);
                GSTEP(p4, q4, e4);
                GSTEP(p5, q5, e5);
#undef GSTEP
            }
            pq[k0] = p0, pq[k0 + 1] = p1, pq[k0 + 2] = p2, pq[k0 + 3] = p3, pq[k0 + 4] = p4,
            pq[k0 + 5] = p5;
            qq[k0] = q0, qq[k0 + 1] = q1, qq[k0 + 2] = q2, qq[k0 + 3] = q3, qq[k0 + 4] = q4,
            qq[k0 + 5] = q5;
        }
        for (int bb = 0; bb < M + N_GUARD; bb++) {
            double s1 = pq[bb / 2][bb % 2], s2 = qq[bb / 2][bb % 2];
            double complex X = s1 - det->bin_e[bb] * s2;
            z[bb] = X * det->bin_g[bb];
            x2[bb] = creal(z[bb]) * creal(z[bb]) + cimag(z[bb]) * cimag(z[bb]);
        }
    }
    int64_t blk = det->nblocks++;
    int zi = det->zhist_i;
    double complex zold[MAX_BINS];
    for (int b = 0; b < M; b++) {
        zold[b] = det->zhist[zi][b];
        det->zhist[zi][b] = z[b];
    }
    det->zhist_i = (zi + 1) % LAG;
    if (det->ndec < det->warm_dec || det->nfft == 0)
        return;

    double pn = det->S_in * det->pn_per_S; /* noise power per bin [A^2] */
    if (!(pn > 0.0))
        pn = 1e-12;
    /* peak */
    int bp = 0;
    for (int b = 1; b < M; b++)
        if (x2[b] > x2[bp])
            bp = b;
    double fpk = det->bin_f[bp], xpk = x2[bp];
    if (bp > 0 && bp < M - 1) {
        double la = log(x2[bp - 1] + 1e-30), lb = log(x2[bp] + 1e-30), lc = log(x2[bp + 1] + 1e-30);
        double den = la - 2 * lb + lc;
        if (den < 0) {
            double dl = 0.5 * (la - lc) / den;
            if (dl > 0.5)
                dl = 0.5;
            if (dl < -0.5)
                dl = -0.5;
            fpk += dl * det->bin_df;
            xpk = exp(lb - 0.25 * (la - lc) * dl);
        }
    }
    double gmax = fmax(x2[M], x2[M + 1]);
    /* broadband transient energy (ramp corners, steps: a spectrum falling as 1/f^2 or 1/f) in the
     * guard bins, unless an interior peak stands clear of both sides: a resonance seen through
     * a transient still counts */
    int interior = bp > 0 && bp < M - 1;
    int standing = interior && bp >= 3 && bp + 3 < M && xpk > 2.0 * fmax(x2[bp - 3], x2[bp + 3]);
    det->transient = gmax > 8.0 * pn && gmax > 0.05 * xpk && !standing;
    double amp = sqrt(fmax(xpk - pn, 0.0));

    /* background per bin (stationary lines), CUSUM bank and damping correlation */
    double lam = det->amp_lim > 0 ? det->amp_lim * det->amp_lim / pn : 16.0;
    if (lam < 4.0)
        lam = 4.0; /* at very small limits design for a clearly visible tone */
    double a_bg = fmax(1.0 / (double)(det->nbg + 1), (det->H / det->fd) / 30.0);
    if (!det->transient)
        det->nbg++;
    double a_r = fmin(1.0, (det->H / det->fd) / 4.0);
    int any_line_masked = 0;
    /* low-adhesion context (see the decisions below) */
    int slip_ctx = det->fl[TORSIO_EV_SLIP - 1].up ||
                   (det->slip_last_evidence >= 0 &&
                    det->pos - det->slip_last_evidence < (int64_t)(SLIP_CTX_S * det->fs));
    /* the CUSUMs skip blocks hit by a transient, except in a slip, where the protection's ramps
     * hit most blocks while the mode rings (an interior peak is taken as the mode there); the
     * backgrounds and the damping correlation skip them always */
    int cus_ok = !det->transient || (slip_ctx && interior);
    for (int b = 0; b < M; b++) {
        double x = x2[b] / pn;
        int masked = det->bg[b] > 6.0 * pn && x2[b] < 2.5 * det->bg[b];
        if (masked && b == bp)
            any_line_masked = 1;
        if (cus_ok) {
            /* ln I0(u) <= u^2 / 4, so below x = 1 the increment is negative: a CUSUM at zero
             * stays there without evaluating it */
            double llr =
                masked ? -lam
                       : (det->S[b] == 0.0 && x < 1.0 ? -1.0 : -lam + log_i0(2.0 * sqrt(lam * x)));
            double s = det->S[b] + llr;
            if (s <= 0.0) {
                s = 0.0;
                det->S_zero[b] = blk;
            }
            if (s > 4.0 * det->h_cusum)
                s = 4.0 * det->h_cusum;
            det->S[b] = s;
        }
        if (!det->transient) {
            det->bg[b] += a_bg * (x2[b] - det->bg[b]);
            if (blk >= LAG) {
                det->R1[b] += a_r * (z[b] * conj(zold[b]) - det->R1[b]);
                /* normalised by the older block's power: e^{g Delta} for a growing oscillation */
                double xo = creal(zold[b]) * creal(zold[b]) + cimag(zold[b]) * cimag(zold[b]);
                det->R0[b] += a_r * (xo - det->R0[b]);
            }
        }
    }
    /* tracker */
    det->track.freq_hz =
        det->fft_peak_hz > 0 && (det->fft_peak_hz < det->band_lo || det->fft_peak_hz > det->band_hi)
            ? fpk
            : fpk;
    det->track.amp_A = amp;
    det->track.noise_A = sqrt(pn);
    double sig = det->R0[bp] - pn;
    double zeta = 1.0;
    double growth = 0.0;
    int zeta_known = sig > 0.25 * pn;
    if (zeta_known) {
        double rho = cabs(det->R1[bp]) / sig;
        if (rho >= 1.0) /* growing: deterministic, e^{g Delta} */
            growth = log(rho) / (LAG * det->H / det->fd);
        else
            growth = -interp1(det->rho_tab, det->sig_tab, N_SIG, rho);
        zeta = -growth / (2.0 * M_PI * fpk);
    }
    det->track.zeta = zeta;
    det->track.growth_per_s = growth;
    det->track.line = det->is_line;
    det->track.transient = det->transient;
    det->track.fft_peak_hz = det->fft_peak_hz;
    double ipa = iq_per_axle_at(det, fpk);
    det->track.axle_kNm = ipa > 0 ? amp / ipa / 1e3 : 0.0;
    det->contact_d = zeta_from_d(det, fpk, zeta);
    det->track.contact_d = det->contact_d;
    det->hf[det->hist_i] = (float)fpk;
    det->ha[det->hist_i] = (float)amp;
    det->hv[det->hist_i] = (unsigned char)(interior && xpk > 4.0 * pn);
    det->hist_i = (det->hist_i + 1) % HIST;
    if (det->hist_n < HIST)
        det->hist_n++;
    int recent = line_test(det, pn);
    if (det->sweep_hz > 0.0) { /* a drifting line seen by the wideband spectra, extrapolated */
        double fl =
            det->sweep_hz + det->sweep_slope * (double)(det->ndec - det->sweep_at) / det->fd;
        if (fabs(fpk - fl) < 4.0)
            det->is_line = 1;
    }
    if (any_line_masked)
        det->is_line = 1;
    /* amplitude over min_duration */
    double a_md = 1.0 / det->md_blocks;
    det->amp_s += a_md * (amp - det->amp_s);

    /* decisions */
    double stat = det->S[bp] / det->h_cusum;
    det->track.torsion_stat = stat;
    /* in a slip the protection's ramps put transients into the blocks; an interior peak there
     * is taken as the mode, and the line tests need fewer blocks of history */
    int transient = det->transient && !(slip_ctx && interior);
    /* and a peak at the band's edge there is the leakage of the slip's current dip and the
     * ramps, not the mode: the raise count is kept as for a transient, not reset (a raised flag
     * clears as usual) */
    int edge_hold = slip_ctx && !interior;
    int detected = stat >= 1.0 && !det->is_line && interior && recent >= (slip_ctx ? 1 : 3) &&
                   det->ndec >= det->warm_dec + HIST * det->H;
    double lim = amp_limit(det, fpk);
    int pinned = freq_pinned(det, det->md_blocks + 3, 0.4);
    int big = lim > 0 && amp >= 2.0 * lim;
    /* light damping; or an oscillation so large (2.5 x the limit) that it is torsion by the
     * definition of MODEL.md §7 whatever its damping; or a large one holding its frequency
     * before the lag correlation has caught up */
    /* while a slip is flagged or was seen within the last SLIP_CTX_S (3 s: the protection's
     * ramp down, hold and ramp back up, during which the wheels re-slip on the low adhesion,
     * MODEL.md §4, and i1q alone often misses the re-slip behind the ramp's end) the creep is
     * past (or near) the adhesion peak, where the mode is lightly damped or unstable (MODEL.md
     * §2, §9): an oscillation over the limit then is torsion without waiting for the damping
     * estimate */
    /* A new oscillation: the block power at the peak stands far above that bin's slow (30 s)
     * background and is not decaying. In the simulated slips the lag correlation, smeared by the
     * protection's ramps and the peak moving between blocks, reads zeta 0.04-0.09 although the
     * mode is near or past instability; a randomly excited healthy resonance is stationary, its
     * background holds its own power (an excursion 10 x the mean power has probability e^-10
     * per block), and a well-damped ring struck once decays from its first block. */
    int novel = 0;
    if (det->hist_n >= 3 && lim > 0) {
        int j1 = (det->hist_i - 2 + HIST) % HIST, j2 = (det->hist_i - 3 + HIST) % HIST;
        double a_prev = fmax((double)det->ha[j1], (double)det->ha[j2]);
        novel = x2[bp] > NOVEL_K * fmax(det->bg[bp], pn) && amp >= NOVEL_DECAY * a_prev;
    }
    int light = (zeta_known && zeta < det->zeta_max) || (pinned && big) ||
                (lim > 0 && amp >= 2.5 * lim) || (!zeta_known && big) || slip_ctx || novel;
    int growing = growth > 1.0 && zeta < 0.0 && growth_sustained(det, pn, 1.5);
    int over = lim > 0 ? amp >= lim : 1;
    int64_t onset_s = (det->S_zero[bp] * det->H + det->warm_dec * 0) * det->D;
    if (onset_s > det->pos)
        onset_s = det->pos;
    flagstate *ft = &det->fl[TORSIO_EV_TORSION - 1];
    if (transient || (edge_hold && !ft->up)) {
        /* keep the decision state as it is */
    } else if (!ft->up) {
        /* the duration counts blocks over the limit (or growing) from the first one; while the
         * lag correlation has not seen the new oscillation yet (zeta unknown) they count too,
         * the raise itself needs the damping light (or the amplitude large) */
        if (detected && (light || !zeta_known) && (over || (growing && amp >= 0.5 * lim)))
            ft->cond++;
        else
            ft->cond = 0;
        if (ft->cond >= det->md_blocks && light)
            raise_flag(det, o, TORSIO_EV_TORSION, onset_s, fmax(amp, det->amp_s));
    } else {
        ft->sum_a += amp;
        ft->sum_af += amp * fpk;
        if (det->amp_s > ft->amp_peak)
            snapshot(det, ft, TORSIO_EV_TORSION, det->amp_s);
        ft->freq = ft->sum_af / ft->sum_a;
        /* damping and growth: the latest estimate while the oscillation is over the limit (the
         * lag correlation needs a few blocks after the onset, which itself looks like growth) */
        if (zeta_known && (lim <= 0 || amp >= lim)) {
            ft->zeta = zeta;
            ft->growth = growth;
        }
        int keep = stat >= 0.5 && !det->is_line && (lim <= 0 || det->amp_s >= 0.7 * lim);
        ft->off = keep ? 0 : ft->off + 1;
        if (ft->off >= det->md_blocks + 2)
            clear_flag(det, o, TORSIO_EV_TORSION);
    }
    flagstate *fw = &det->fl[TORSIO_EV_WARNING - 1];
    if (!det->transient) {
        int warn = detected && zeta < det->zeta_warn && sig > 2.0 * pn;
        if (!fw->up) {
            fw->cond = warn ? fw->cond + 1 : 0;
            if (fw->cond >= det->md_blocks + 2)
                raise_flag(det, o, TORSIO_EV_WARNING, onset_s, det->amp_s);
        } else {
            fw->sum_a += amp;
            fw->sum_af += amp * fpk;
            if (det->amp_s > fw->amp_peak)
                snapshot(det, fw, TORSIO_EV_WARNING, det->amp_s);
            if (fw->sum_a > 0)
                fw->freq = fw->sum_af / fw->sum_a;
            fw->off = (warn || (stat >= 0.5 && zeta < 2 * det->zeta_warn)) ? 0 : fw->off + 1;
            if (fw->off >= 2 * det->md_blocks + 4 &&
                fw->off * det->H >= 2.0 * det->fd) /* sticky: 2 s */
                clear_flag(det, o, TORSIO_EV_WARNING);
        }
    }
    /* self-excitation is slip evidence: the mode is unstable only past the adhesion peak */
    if (detected && growing && det->amp_s >= 0.5 * lim && !det->transient)
        det->slip_last_evidence = det->pos;
}

/* ---- slip (10 ms means) ------------------------------------------------------------------ */

static void on_mean(torsio_detector *det, outbuf *o, double mq, double md)
{
    int i = det->m_i;
    det->mq[i] = (float)mq;
    det->mdd[i] = (float)md;
    det->m_i = (i + 1) % SLIP_HIST;
    det->m_n++;
    det->track.slip_stat = 0.0;
    if (det->m_n < SLIP_HIST || det->ndec < DEC_K)
        return;
    /* linear fit over the older part of the window, extrapolated to now */
    int nb = SLIP_HIST - SLIP_RECENT;
    double dq = 0.0, dd = 0.0, rq = 0.0;
    for (int c = 0; c < det->nch; c++) {
        const float *m = c == 0 ? det->mq : det->mdd;
        /* one pass: sums of y, t y, y^2 with y taken relative to the oldest mean (no
         * cancellation at 860 A), residual from the normal equations */
        double y0 = m[det->m_i], sy = 0, sty = 0, syy = 0;
        for (int k = 0, j = det->m_i; k < nb; k++) {
            double y = m[j] - y0;
            sy += y;
            sty += k * y;
            syy += y * y;
            if (++j == SLIP_HIST)
                j = 0;
        }
        const double st = 0.5 * nb * (nb - 1), stt = (nb - 1.0) * nb * (2.0 * nb - 1.0) / 6.0;
        double den = nb * stt - st * st;
        double b = (nb * sty - st * sy) / den, a = (sy - b * st) / nb;
        double res = sqrt(fmax(0.0, (syy - a * sy - b * sty) / nb));
        double pred = y0 + a + b * (SLIP_HIST - 1);
        double now = m[(det->m_i + SLIP_HIST - 1) % SLIP_HIST];
        if (c == 0) {
            dq = pred - now;
            rq = res;
        } else {
            dd = now - pred;
        }
    }
    /* shift the drop history (newest first) */
    for (int k = 15; k > 0; k--)
        det->drop_prev[k] = det->drop_prev[k - 1];
    det->drop_prev[0] = dq;
    /* [A]: MODEL.md §4 gives ~5 A and ~26 A for a slip; the adhesion drop without slip
     * (Level 1 -> 0.5 in the seed scenario) moves i1q by ~4 A and i1d by ~14 A */
    const double q_lo = 4.5, q_hi = 20.0, d_lo = 20.0;
    /* the drop must stand out of a quiet trend (8 x its rms residual: after an adhesion change
     * without slip the drive rings for a second with a few A), and with i1d given the flux-angle
     * error must show it too */
    int level_q =
        dq >= fmax(q_lo, 8.0 * rq) && dq <= q_hi && rq < 1.5 && (det->nch < 2 || dd >= 0.4 * d_lo);
    if (dq < 0.3 * q_lo)
        det->drop_ep = 0;
    int cue_q = 0;
    if (level_q) {
        det->slip_q_cnt++;
        /* From 20 to 60 ms into the drop: its rise from 10 % to 90 % must span at least two
         * 10 ms means (a commanded step through a ~150 Hz current loop settles within one; the
         * slip dip of the lagging speed feed-forward takes 20-100 ms, MODEL.md §4), and it must
         * level off (the end of a commanded ramp leaves a drop against the extrapolated trend
         * that keeps growing at the ramp's rate). */
        if (det->slip_q_cnt >= 2 && det->slip_q_cnt <= 6 && det->drop_ep == 0) {
            int j10 = 15, j90 = 15;
            for (int j = 15; j >= 0; j--) {
                if (det->drop_prev[j] < 0.1 * dq)
                    j10 = j;
                if (det->drop_prev[j] < 0.9 * dq)
                    j90 = j;
            }
            /* levelling: the last 10 ms added little, both absolutely and against the mean rate
             * of the rise (a ramp's end keeps its rate, so it never passes) */
            double inc = dq - det->drop_prev[1];
            double rate = j10 > 0 ? (dq - det->drop_prev[j10]) / j10 : dq;
            int level_off = inc < fmin(0.2 * dq, 2.0) && inc < 0.3 * rate;
            if (j10 - j90 >= 2 && level_off)
                det->drop_ep = 1;
            else if (det->slip_q_cnt == 6)
                det->drop_ep = 2;
        }
        cue_q = det->drop_ep == 1;
    } else {
        det->slip_q_cnt = 0;
    }
    int cue_d = det->nch > 1 && dd >= d_lo && dd <= 120.0;
    det->track.slip_stat = fmax(dq / q_lo, det->nch > 1 ? dd / d_lo : 0.0);
    int cue = cue_q || cue_d;
    det->slip_cue_cnt = cue ? det->slip_cue_cnt + 1 : 0;
    if (det->slip_cue_cnt == 1)
        det->slip_onset = det->pos - (int64_t)(0.05 * det->fs);
    flagstate *fs = &det->fl[TORSIO_EV_SLIP - 1];
    if ((cue_q || det->slip_cue_cnt >= 3) && det->ndec >= det->warm_dec)
        det->slip_last_evidence = det->pos;
    if (!fs->up) {
        if (det->slip_last_evidence >= 0 && det->pos - det->slip_last_evidence < det->fs * 0.02)
            raise_flag(det, o, TORSIO_EV_SLIP, det->slip_onset > 0 ? det->slip_onset : det->pos,
                       0.0);
    } else if (det->pos - det->slip_last_evidence > (int64_t)(0.5 * det->fs)) {
        clear_flag(det, o, TORSIO_EV_SLIP);
    }
}

/* ---- decimated sample -------------------------------------------------------------------- */

static void on_dec(torsio_detector *det, outbuf *o, double yq, double yd)
{
    int64_t k = det->ndec++;
    if (k < DEC_K)
        return; /* decimator still filling */
    det->ring[det->ring_i] = yq;
    if (++det->ring_i == det->N)
        det->ring_i = 0;
    det->fring[det->fring_i] = (float)yq;
    if (++det->fring_i == det->NF)
        det->fring_i = 0;
    if (++det->fft_cnt >= det->NF / 2 && k >= DEC_K + det->NF) {
        det->fft_cnt = 0;
        do_fft(det);
    }
    if (++det->hop_cnt >= det->H && k >= DEC_K + det->N) {
        det->hop_cnt = 0;
        on_block(det, o);
    }
    /* slip path: 10 ms means */
    det->mq_acc += yq;
    det->md_acc += yd;
    if (++det->m_cnt >= det->mper) {
        on_mean(det, o, det->mq_acc / det->m_cnt, det->md_acc / det->m_cnt);
        det->mq_acc = det->md_acc = 0.0;
        det->m_cnt = 0;
    }
}

/* ---- process ----------------------------------------------------------------------------- */

typedef int v4si __attribute__((vector_size(16)));

/* Index of the first NaN or infinite value in x[0..n), or n. */
static size_t first_nonfinite(const float *x, size_t n)
{
    size_t i = 0;
    for (; i + 16 <= n; i += 16) {
        v4si acc = {0, 0, 0, 0};
        for (int k = 0; k < 4; k++) {
            v4si b;
            memcpy(&b, x + i + 4 * k, sizeof b);
            /* exponent all ones (inf, NaN): |bits| > largest finite float's bits */
            acc |= (b & 0x7fffffff) > 0x7f7fffff;
        }
        if (acc[0] | acc[1] | acc[2] | acc[3])
            break;
    }
    for (; i < n; i++)
        if (!(fabsf(x[i]) <= FLT_MAX))
            return i;
    return n;
}

int torsio_detect_process(torsio_detector *det, const float *frames, size_t n, torsio_event *events,
                          size_t cap, size_t *count)
{
    if (count)
        *count = 0;
    if (!det || (!frames && n > 0) || (!events && cap > 0))
        return TORSIO_DETECT_ERR_NULL;
    outbuf o = {events, cap, 0};
    const int D = det->D, nin = det->nin;
    int p = det->phase;
    int rc = 0;
    size_t i = 0;
    const int64_t base = det->pos;
    {
        /* non-finite samples: one vectorised pass, then the frame of the first one */
        size_t nf = n * (size_t)nin, bad = first_nonfinite(frames, nf);
        if (bad < nf) {
            n = bad / (size_t)nin;
            rc = TORSIO_DETECT_ERR_SAMPLE;
        }
    }
    while (i < n) {
        /* the frames up to the end of the current decimation phase run with the accumulators in
         * registers: DEC_K independent multiply-add chains per channel */
        size_t m = (size_t)(D - p);
        if (m > n - i)
            m = n - i;
        const float *f = frames + i * (size_t)nin;
        /* two 4-lane float vectors per channel (GCC/Clang vector extension): accumulators stay
         * in registers; each output's sum restarts from zero, so float precision does not
         * accumulate over a run (80 terms, relative error ~1e-6 of 860 A) */
        const v4sf *t = (const v4sf *)(det->taps + p * DEC_K);
        v4sf qa = det->acc[0][0], qb = det->acc[0][1];
        if (nin == 1) {
            for (size_t j = 0; j < m; j++, t += 2) {
                v4sf x = {f[j], f[j], f[j], f[j]};
                qa += t[0] * x;
                qb += t[1] * x;
            }
        } else {
            v4sf da = det->acc[1][0], db = det->acc[1][1];
            for (size_t j = 0; j < m; j++, t += 2) {
                const float *fr = f + j * (size_t)nin;
                float xq = fr[0], xd = 0.0f;
                if (det->iq_ref >= 0)
                    xq -= fr[det->iq_ref];
                if (det->id_in >= 0) {
                    xd = fr[det->id_in];
                    if (det->id_ref >= 0)
                        xd -= fr[det->id_ref];
                }
                v4sf vq = {xq, xq, xq, xq}, vd = {xd, xd, xd, xd};
                qa += t[0] * vq;
                qb += t[1] * vq;
                da += t[0] * vd;
                db += t[1] * vd;
            }
            det->acc[1][0] = da;
            det->acc[1][1] = db;
        }
        det->acc[0][0] = qa;
        det->acc[0][1] = qb;
        i += m;
        p += (int)m;
        if (p == D) {
            /* output complete: emit, shift the accumulators, start the newest at zero */
            p = 0;
            det->pos = base + (int64_t)i;
            double yq = (double)det->acc[0][0][0], yd = (double)det->acc[1][0][0];
            for (int c = 0; c < MAX_CH; c++) { /* shift lanes down by one, newest at zero */
                v4sf lo = det->acc[c][0], hi = det->acc[c][1];
                v4sf nlo = {lo[1], lo[2], lo[3], hi[0]}, nhi = {hi[1], hi[2], hi[3], 0.0f};
                det->acc[c][0] = nlo;
                det->acc[c][1] = nhi;
            }
            det->phase = 0;
            on_dec(det, &o, yq, yd);
        }
    }
    det->pos = base + (int64_t)i;
    det->phase = p;
    if (count)
        *count = o.n;
    return rc;
}

int torsio_detect_flush(torsio_detector *det, torsio_event *events, size_t cap, size_t *count)
{
    if (count)
        *count = 0;
    if (!det || (!events && cap > 0))
        return TORSIO_DETECT_ERR_NULL;
    outbuf o = {events, cap, 0};
    for (int k = 1; k <= 3; k++)
        clear_flag(det, &o, k);
    if (count)
        *count = o.n;
    return 0;
}
