/* Internal interface of the streaming detector's stages (not installed). The detector is a chain
 * of stages, each in its own file with one job:
 *
 *   det_cond.c    input conditioning: finite check, range check (outliers), single-sample spike
 *                 repair (median of three), gaps held and counted
 *   det_front.c   spectral front end: polyphase decimation to ~500 Hz, the line canceller for
 *                 explained stationary lines, the Goertzel bank per block, noise probes, the
 *                 wideband FFT noise floor
 *   det_track.c   tracks: the peaks of the bank in the band with frequency, amplitude and the
 *                 damping/growth of the strongest one
 *   det_interf.c  interference model: moving lines, harmonic families from the wideband
 *                 spectrum, configured lines
 *   det_decide.c  decisions: torsion (per-bin CUSUM + amplitude limit + hysteresis), warning,
 *                 self-excitation as slip evidence
 *   det_slip.c    slip decision: the 10 ms means of i1q (and i1d) against their recent trend
 *                 (a dip that levels off or passes its inflection; within a slip episode a
 *                 sag of 50 ms means over 18 x the trend fit's residual: the re-slips of the
 *                 protection's ramp up)
 *   det_events.c  events: raise, clear, snapshot of the tracker values
 *   det_plan.c    planning in create: band from the linear model, filters, bins, FFT size
 *
 * The decision model in a few sentences: the noise in each block is the larger of the wideband
 * floor (median of a 0.4 s spectrum, refreshed every 0.2 s, up as fast as down) and the median
 * of out-of-band probe bins of the same block (so a step in broadband noise is seen in the block
 * it happens); each bin of the band runs a CUSUM of the log-likelihood ratio of a sinusoid at the
 * amplitude limit against that noise, with threshold ln(ARL0) from the false-alarm target;
 * torsion is an oscillation at a frequency in the predicted band whose CUSUM crossed the
 * threshold, whose amplitude exceeds the limit for min_duration and that the interference model
 * does not explain; it clears when the amplitude stays below HYST x the limit for min_duration. */
#ifndef TORSIO_DET_INTERNAL_H
#define TORSIO_DET_INTERNAL_H

#include <complex.h>
#include <fftw3.h>
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "torsio/detect.h"
#include "torsio/modes.h"

/* fmax and fmin inline (GCC calls libm for them unless told -ffinite-math-only: a PLT call in
 * every hot function), computing what glibc's x86-64 ones do: with neither a NaN, maxsd / minsd
 * (the second operand where the two compare equal: fmax(0.0, -0.0) is -0.0); with one a NaN,
 * the other; with both, the first. Round 8 (det_front.c's owner); every file of the detector
 * that includes this header gets them, results bit for bit the same. */
static inline double det_fmax(double x, double y)
{
    double r = x > y ? x : y;
    return y != y ? x : r;
}
static inline double det_fmin(double x, double y)
{
    double r = x < y ? x : y;
    return y != y ? x : r;
}
#define fmax(x, y) det_fmax(x, y)
#define fmin(x, y) det_fmin(x, y)

#if defined(__GNUC__)
#define DET_HIDDEN __attribute__((visibility("hidden")))
#else
#define DET_HIDDEN
#endif

#define DEC_K 8 /* polyphase taps per phase */
/* Largest polyphase decimation factor (its half table: 2 KiB). Above, where f_s / FD_TARGET
 * exceeds it (64 kHz at 500 Hz), an exact integer pre-decimation by R (a second-order CIC: the
 * triangle of 2R-1 integer weights, sum R^2, folded into the taps) feeds the polyphase stage at
 * f_s / R, D = R D_p with D_p <= DEC_MAX, so that f_d stays at the target at every rate (the
 * single stage capped at D = 256 let f_d grow with f_s above 128 kHz). Its alias rejection: a
 * line at k f_s / R + df folds onto df attenuated by (pi df / (f_s / R) / (R sin(pi / R)))^2:
 * for df <= f_d / 2 = 250 Hz, -76 dB at worst (64.5 kHz, R = 2, f_s / R = 32 kHz), -83 dB at
 * 96 kHz (the windowed sinc's stop band is -74 dB); its droop below f_d / 2, under 3e-4 in
 * power, is left out of the taps' gains. */
#define DEC_MAX 128
/* Phases of the polyphase table stored for decimation factor D. The windowed sinc is symmetric
 * (h[j] = h[L-1-j]), so phase p's DEC_K taps are phase D-1-p's in reverse order: above
 * DEC_WHOLE phases (2 KiB) only phases 0 .. DEC_PHASES(D) - 1 are kept, at least half and an even
 * count (the decimator's two samples a turn then run whole through both halves at even D), so
 * that no table exceeds 2 KiB up to D = 2 DEC_WHOLE = DEC_MAX. Below, the whole table: the
 * decimator's one forward loop, which the split into two runs slows (5 kHz: D = 10). */
#define DEC_WHOLE     64
#define DEC_PHASES(D) ((D) <= DEC_WHOLE ? (D) : 2 * (((D) + 3) / 4))
#define FD_TARGET     500. /* decimated rate aimed at [Hz] */
#define MAX_BINS      34   /* Goertzel bins across the band, one beyond each edge included */
#define N_GUARD       2    /* guard bins, below and above the band (transient marks) */
#define N_PROBE       8    /* out-of-band noise probes per block */
#define BLOCK_MAX     256  /* decimated samples per analysis block */
#define N_SIDE        8    /* local-floor bins beyond the bank on each side (2 resolutions) */
#define LAG           3    /* hops between the blocks correlated for damping (hop = N / LAG) */
#define HIST          64   /* block history (frequency, amplitude) */
#define NFFT_MAX      256  /* wideband spectrum frame */
#define FFT_S         0.4  /* wideband spectrum frame length [s] (the warm-up) */
#define N_FFTH        6    /* wideband frames kept for the moving-line test */
#define MAX_LINE      (TORSIO_DETECT_MAX_LINES + 4) /* cancellers: configured + family lines */
#define N_F1          4 /* cancellers of the lines at k f1 of a given stator frequency, after those */
#define SLIP_HIST     64 /* 10 ms means kept for the slip baseline */
#define SLIP_RECENT   20 /* the newest means excluded from the baseline fit (0.2 s) */
#define SLIP_SMOOTH   5  /* 10 ms means averaged for the trend-dip cue (50 ms, det_slip.c) */
#define N_WEAR        5
#define N_DAMP        9
#define N_F1TAB       13 /* stator frequencies tabulated for the loop's gain (0 .. F1_TAB_TOP f1_vlim) */
#define N_SIG         48  /* decay rates tabulated for the lag-correlation inverse */
#define COND_CHUNK    256 /* frames conditioned at a time (stack buffer) */
#define DET_RANGE_MAX                                                                              \
    1e30 /* [A]: beyond this a sample is out of range whatever range_A (the decimator and the
            spectra square sums of samples in float and double) */
#define SLIP_CTX_S                                                                                 \
    3.0 /* [s] after slip evidence: the protection's ramp down, hold and ramp up (docs/model.md
           4), during which the wheels re-slip; transients do not hold decisions then */
#define ROUGH_W                                                                                    \
    1024 /* input samples per roughness window (det_cond.c): longer follows a change of the      \
            inverter ripple later, shorter tells fewer glitches from ripple */
#define THR_Q    16 /* pending spike thresholds: COND_CHUNK over the shortest FFT hop (32) */
#define AMP_RING 64 /* longest amplitude average [blocks] (min_duration up to ~2.8 s) */
#define N_UNEX   2  /* unexplained stationary lines followed at once (det_interf.c) */
typedef float v4sf __attribute__((vector_size(16)));  /* 4 float lanes */
typedef double v2df __attribute__((vector_size(16))); /* 2 double lanes */

/* The integer sums of one channel's newest run of 10 ms means within one binade (det_slip.c,
 * xs_*): the means as integers m in units of the binade's ulp, k their place in the run's newest
 * SLIP_HIST - SLIP_RECENT (0 the oldest). */
typedef struct {
    int64_t s1;   /* sum m */
    int64_t st;   /* sum k m */
    int64_t s2;   /* sum m^2 */
    int64_t sd;   /* sum of squared increments (m_k - m_{k-1})^2 */
    unsigned top; /* the binade: sign and exponent field (9 bits) */
    int run;      /* means in the run, at most SLIP_HIST - SLIP_RECENT; 0: none yet */
} det_xsum;
typedef int v4si __attribute__((vector_size(16))); /* 4 int lanes (masks of v4sf compares) */
#define NB_ALL (MAX_BINS + N_GUARD + N_PROBE)
#define NB_PAD ((NB_ALL + 11) / 12 * 12) /* bins padded to whole passes of twelve */
#define NS_PAD 24                        /* local-floor bins (2 N_SIDE) padded to one pass */
#define MAX_CH 2 /* decimated channels: q (i1q or i1q - i1q*), d (i1d or i1d - i1d*) */

/* The loop-open runaway cue's state (det_slip.c runaway_cue, det->run_st) */
enum {
    RUN_IDLE = 0, /* no fall under way */
    RUN_FALL,     /* a fall of |i1q| under way */
    RUN_FALLEN,   /* fallen: waiting for the protection's return */
    RUN_OPEN      /* not returned: the loop open at the voltage limit (slip evidence given) */
};

typedef struct flagstate {
    /* the fall of |i1q| under way when ipa_peak, ipa_rep, ipa_clean were taken (det_fall_snap:
     * its number det->ev_fall_seq; 0: none), so a fall recognised as the loop open later voids
     * those gains too (det_events.c fill_event, round 15); fall_rep, fall_clean at the end */
    uint32_t fall_peak;
    int up;           /* raised */
    uint64_t id;      /* id of the raised event */
    int64_t start;    /* sample index raised */
    int64_t onset;    /* change point */
    int cond;         /* consecutive blocks/steps with the raise condition */
    int off;          /* consecutive blocks/steps with the clear condition */
    double amp_peak;  /* largest amplitude while raised [A] */
    double amp_rep;   /* torsion: peak amplitude at the event's frequency [A] (NaN: none yet) */
    double amp_clean; /* ... over windows clear of transients, oscillation held (NaN: none) */
    double freq_rep;  /* ... frequency of the blocks without a transient [Hz] (NaN: none) */
    double freq_pp;   /* ... from the phase advance over a hop (NaN: none; det_decide.c) */
    /* i1q per axle torque [A/(N m)] when amp_peak, amp_rep, amp_clean were taken, with the
     * stator frequency given then (det_ipa_snap; NaN: the loop open; < 0: no f1 then) */
    double ipa_peak, ipa_rep, ipa_clean;
    double freq, zeta, growth, conf; /* tracker values at the peak amplitude (NaN: unknown) */
    double sum_af, sum_a;            /* amplitude-weighted frequency while raised */
    double sum_aa;                   /* sum of squared amplitudes while raised (stationarity) */
    double sum_pn;                   /* sum of the noise power per bin while raised [A^2] */
    int nblk;                        /* blocks while raised */
    unsigned detail;                 /* TORSIO_EVD_* bits so far */
    uint32_t fall_rep, fall_clean;   /* (fall_peak, above) */
} flagstate;

/* One explained line the front end cancels: its complex amplitude c against a phase reference
 * that runs at the line's frequency, averaged over blocks (a stationary line keeps c; anything
 * at another frequency rotates against the reference and averages out), subtracted from every
 * detrended block. */
typedef struct line_canc {
    int on;    /* 1: active */
    int fixed; /* 1: from the config (never dropped) */
    int given; /* 1: its frequency is known (k f1 of the stator frequency given, a listed line): no
                  tracking */
    double f;  /* current frequency estimate [Hz] */
    double f0; /* configured / detected frequency [Hz] */
    double ph; /* reference phase at the next block's first sample [cycles, 0..1) */
    double complex c;      /* averaged complex amplitude [A] */
    double complex c_last; /* the last block's own estimate (frequency tracking) */
    int64_t seen;          /* wideband frame in which a family line last confirmed it */
    int age;               /* blocks since it was switched on */
    /* appended: 1 + the index of the unexplained stationary line event (det->un) it measures,
     * 0 for an explained line, -1 for a stationary line just outside the band (no event) */
    int unexpl;
    /* appended: an unexplained line's averaged amplitude when its canceller had settled [A]
     * (0: not yet); the line is there while the average keeps half of it (det_interf.c) */
    double a_ref;
    /* appended (lines7): wideband frames in a row a family line was confirmed within STILL_HZ of
     * the canceller's frequency; from N_FFTH - 1 (1 s) on it is known to stand still */
    int nstill;
    /* appended (lines7): a k f1 line's frequency offset from k x the stator frequency given [Hz],
     * tracked from the rotation of c; c at the previous block */
    double df;
    double complex c_prev;
    /* appended (lines8): 1 while the canceller follows the moving line of the wideband spectra
     * (no stator frequency known; det_interf.c moving_canc); the first decimated sample of the
     * block it last cancelled */
    int moving;
    int64_t mv_s0;
    /* appended (lines8): an unexplained line's frequency before the last block's tracking step
     * (restored, with the average, when another tone dominated that block; det_interf.c
     * det_interf_stator) */
    double f_pre;
    double complex c_pre; /* ... and its average then */
} line_canc;

struct torsio_detector {
    torsio_detect_config cfg;
    torsio_drive drive;

    /* plan */
    double fs, fd;             /* input and decimated rates [Hz] */
    int D;                     /* decimation factor, input samples per output */
    int R;                     /* pre-decimation factor ahead of the polyphase stage (1: none) */
    int nin;                   /* interleaved inputs per frame */
    int iq_ref, id_in, id_ref; /* offsets of the optional inputs in a frame, -1 if absent */
    int nch;                   /* decimated channels */
    float *taps; /* [DEC_PHASES(D) * DEC_K] polyphase table, taps[p * DEC_K + k]; phase
                  * p >= DEC_PHASES(D) is phase D-1-p reversed (owned, 16-byte aligned) */
    double band_lo, band_hi, f_mode; /* [Hz] */
    int N, H;                        /* block length and hop [decimated samples] */
    int M;                           /* Goertzel bins: band plus one beyond each edge */
    int b_lo, b_hi;                  /* first and last bin inside [band_lo, band_hi] */
    double bin_f[NB_ALL];            /* [Hz]; M bank bins, N_GUARD guards, N_PROBE probes */
    double bin_c[NB_PAD];            /* 2 cos(omega); padding 0 */
    double bin_g[NB_PAD];            /* |X| -> amplitude [A] at the bin, through |H_dec| */
    double complex bin_e[NB_ALL];    /* exp(-j omega) */
    double bin_df;                   /* bin spacing [Hz] */
    double res;                      /* block resolution fd / N [Hz] */
    float win[BLOCK_MAX];
    double amp2_gain;  /* |X|^2 -> squared amplitude [A^2] of a tone at a bin centre */
    double pn_per_S;   /* noise power per bin [A^2] per two-sided input PSD [A^2/Hz] */
    double ginv[3][3]; /* inverse Gram matrix of 1, t, t^2 over a block */
    /* per guard bin, the most a hinge of unit norm beside the quadratic trend moves the guard's
     * amplitude, over every sample the hinge may start at [A per A of the hinge's norm]
     * (det_front.c hinge_gains, made with the FFT's plan; clean_transient) */
    double tr_kap[N_GUARD];
    /* local floor: the bank's grid continued n_side bins beyond it on each side, so that every
     * bank bin b has bins at b +- n_side (the Hann main lobe's nulls, 2 resolutions) */
    int n_side;
    double side_f[2 * N_SIDE], side_c[NS_PAD], side_g[2 * N_SIDE];
    double complex side_e[2 * N_SIDE];
    int NF;               /* FFT length */
    int fft_lo, fft_hi;   /* bins used for the noise floor and the family peaks */
    int fft_nlo, fft_nhi; /* bins near the band (+-15 Hz), for moving-line tracking */
    float fwin[NFFT_MAX];
    float fginv[NFFT_MAX / 2 + 1]; /* 1 / |H_dec|^2 per FFT bin */
    double fft_norm;               /* fd * sum(fwin^2) */
    double fft_tt;                 /* sum over the frame of (n - (NF - 1) / 2)^2 */
    double *fin;                   /* fftw_malloc, NF */
    fftw_complex *fout;            /* fftw_malloc, NF/2+1 */
    fftw_plan plan;
    /* linear model tables over wear (rows) and contact damping (columns) */
    double wear_f0[N_WEAR], wear_iq[N_WEAR]; /* mode freq at d=0 [Hz], i1q per axle [A/(N m)] */
    double wear_iqo[N_WEAR]; /* ... with the current loop open (det_open_gain) [A/(N m)] */
    double tab_d[N_DAMP], tab_z[N_WEAR][N_DAMP];
    /* the same transfer through the loop at stator frequency f1 = j f1_step (det_plan.c): the
     * limit follows it when f1 is given */
    double wear_iqf1[N_WEAR][N_F1TAB];
    /* the largest |i1q - i1q*| a closed current loop shows, a slip included [A] (det_plan.c) */
    double loop_sag_A;
    double f1_step; /* [Hz] */
    double f1_vlim; /* top of the constant-flux range: the voltage limit at rated flux [Hz] */
    /* decision constants */
    double amp_lim;   /* torsion amplitude limit in A at the mode (0: unused) */
    double h_cusum;   /* CUSUM threshold ln(ARL0) */
    double zeta_warn; /* early warning below this */
    int md_blocks;    /* min_duration in blocks */
    double sig_tab[N_SIG], rho_tab[N_SIG]; /* decay rate [1/s] -> expected lag correlation */
    int warm_dec;                          /* decimated samples before decisions */
    int mper;                              /* decimated samples per 10 ms mean */
    double a_line;                         /* block average weight of the line cancellers */
    int64_t trust_in;                      /* input samples a gap keeps a block untrusted */

    /* ---- stream state (everything below is reset) ----
     * det_reset zeroes the struct from `pos` to its end, so a field set at create time (a plan
     * constant, a table) belongs above this line: appended at the end it would read 0 after the
     * first reset. Stream state may be appended at the end. */
    int64_t pos; /* frames consumed */
    uint64_t overflow;
    uint64_t next_id;
    double f1_hz; /* stator frequency from torsio_detect_set_stator_hz [Hz]; NaN: unknown */
    /* f1 family probes at the input rate (det_interf.c): heterodynes at 3, 6 and 12 x the
     * strongest peak in the band over one hop, to tell an f1 (or 2 f1) sensor line by the
     * inverter's 6 f1 and 12 f1 lines above the decimated band */
    int pr_on;
    double pr_f; /* the peak probed [Hz] */
    double complex pr_ph[3], pr_rot[3], pr_acc[3];
    int64_t pr_n;                /* input samples accumulated */
    double pr_last;              /* the previous input sample (first difference) */
    double complex pr_wq, pr_wr; /* Hann window phasor over the hop, its step */
    double pr_w2;                /* sum of the squared window so far */
    int64_t pr_L;                /* probe length [input samples] */
    double complex pr_half[3];   /* the accumulators at L / 2 (the line's frequency offset) */
    double f1_inf;               /* f1 inferred from a probe [Hz] (0: none) */
    int64_t f1_inf_blk;          /* block of its last confirmation */
    /* conditioning */
    torsio_detect_input_stats in;
    float cq1, cq2, cd1, cd2; /* last two accepted samples of each channel (spike repair) */
    int ncond;                /* samples seen by the spike repair (0, 1, 2+) */
    int in_gap;               /* bad frames in a row up to this one */
    int64_t last_bad;         /* input index of the last gap frame (-1: none) */
    double spike_thr;         /* spike threshold [A] */
    /* thresholds from newer noise floors, each taking effect at a fixed input index (a floor
     * computed at index P applies from P + COND_CHUNK: conditioning runs up to COND_CHUNK frames
     * ahead of the decimator); queued in order, so that none is lost whatever the chunking */
    double thr_qv[THR_Q];   /* [A] */
    int64_t thr_qat[THR_Q]; /* input index from which it applies */
    int thr_qh, thr_qn;     /* head, count */
    int64_t thr_at;         /* the head's index (INT64_MAX: queue empty) */
    /* decimator */
    int phase;            /* decimator phase */
    v4sf acc[MAX_CH][2];  /* decimator accumulators, DEC_K = 8 lanes per channel */
    float pre[MAX_CH][2]; /* pre-decimation (R > 1): the open triangle sums per channel, [0]
                           * complete at the end of the current R samples, [1] at the next */
    int64_t ndec;         /* decimated samples emitted */
    line_canc line[MAX_LINE + N_F1];
    double ring[BLOCK_MAX]; /* last N decimated q samples (lines cancelled), circular */
    int ring_i, hop_cnt;
    double complex zhist[LAG][MAX_BINS]; /* normalised block values, circular over hops */
    unsigned char zok[LAG];              /* that block was clean (no gap, no transient) */
    int zhist_i;
    int64_t nblocks;
    double R0[MAX_BINS];
    double complex R1[MAX_BINS];
    double S[MAX_BINS];       /* CUSUM per bin */
    int64_t S_zero[MAX_BINS]; /* block index where each CUSUM last left zero */
    float hf[HIST], ha[HIST]; /* history: frequency, amplitude */
    unsigned char hv[HIST];   /* history: peak present (above the noise) */
    int hist_i, hist_n;
    float fring[NFFT_MAX]; /* FFT ring of decimated q (before the line cancellers) */
    int fring_i, fft_cnt;
    int64_t nfft;
    double S_in;   /* input-referred two-sided noise PSD [A^2/Hz] */
    double S_prev; /* the frame before */
    double pn_blk; /* noise power per bin used by the last block [A^2] */
    double fft_peak_hz;
    float fft_hist[N_FFTH]; /* strongest peak near the band per FFT frame [Hz], 0: none */
    int fft_hist_i;
    double sweep_hz, sweep_slope; /* a line drifting steadily near the band [Hz], [Hz/s]; 0: none */
    float cand_f[8];              /* in-band family lines of the previous frame [Hz], 0: none */
    int64_t sweep_at;             /* decimated index of the newest frame's centre */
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
    float mu[SLIP_HIST]; /* the 10 ms means smoothed over SLIP_SMOOTH (det_slip.c), same ring */
    /* the slip baseline's fit sums slid along the ring, exact in integers (det_slip.c, xs_*):
     * [0] i1q, [1] the smoothed i1q, [2] i1d */
    det_xsum xs[3];
    int bend_cnt;  /* consecutive means with the trend dip over its threshold */
    double ret_pk; /* peak of the level cue's current drop [A], 0: none (the return test) */
    int ret_age;   /* means since that peak */
    /* tracker outputs */
    torsio_detect_track track;
    double contact_d;
    int transient;
    double amp_s;              /* amplitude at the candidate averaged over min_duration [A] */
    double amp_ring[AMP_RING]; /* the last md_blocks candidate amplitudes [A] */
    double amp_sum;            /* their sum [A] */
    int amp_i;
    double af_ring[AMP_RING]; /* amplitude x frequency of the same blocks [A Hz] */
    double af_sum;            /* their sum [A Hz] */
    double f_s;               /* its frequency, amplitude-weighted over the same blocks [Hz] */
    /* while a torsion flag is up: the amplitude at the event's own frequency in the same blocks
     * (det_decide.c, the hold) [A] */
    double ev_ring[AMP_RING];
    int since_tr; /* blocks since the last transient (or sloped) one (det_decide.c) */
    flagstate fl[3];
    /* conditioning (appended): the input's own roughness, which the decimated spectra cannot
     * see (inverter lines above the decimated band), bounds the spike threshold from below */
    double rough_thr;   /* that bound [A] (0: none) */
    uint64_t rough_n;   /* samples of this window standing out by more than ROUGH_FLOOR_A */
    float rough_max;    /* the most a sample of this window stood out [A] */
    int64_t rough_done; /* input index of the last window end applied */
    /* f1 probes (appended): the fourth probe, at 2 x the peak (det_interf.c) */
    double complex pr2_ph, pr2_rot, pr2_acc;
    /* unexplained stationary lines (appended, det_interf.c): the wideband spectrum's bin powers
     * near the band averaged over frames (a stationary line stands out of the averaged noise;
     * a moving one smears), its median likewise, the frames averaged, the stationary peaks of
     * the previous frame and for how many frames each has stood */
    float st_pow[NFFT_MAX / 2 + 1];
    double st_med;
    int64_t st_n;
    float st_f[8];
    int st_cnt[8];
    flagstate un[N_UNEX];       /* their torsion events (TORSIO_EVD_UNEXPLAINED) */
    double st_sa[8], st_saa[8]; /* each peak's amplitude (three bins) summed, squared, so far */
    int sweep_follow; /* 1: the moving line is followed through a failed fit (det_interf.c) */
    /* the envelope's fluctuation (appended, det_track.c): each bin's block amplitude |z|
     * averaged like R0 (which averages |z|^2) and the weight those averages have gathered, so
     * that mean and spread of the amplitude are known from the first clean pair on */
    double A1[MAX_BINS];
    double R_w;
    /* the torsion flag's frequency (appended, det_decide.c): the raised blocks' candidates by
     * their bin, their excess power summed, and that times their frequency; each bank bin's
     * power over the block's floor summed over the same blocks (the averaged spectrum) */
    double fq_w[MAX_BINS], fq_wf[MAX_BINS], fq_x2[MAX_BINS];
    /* the same over the raised blocks without a transient (the reported frequency) */
    double fc_x2[MAX_BINS];
    /* the torsion flag's phase advance (det_decide.c event_freq_pp): per bank bin the product of
     * a raised block's value with that of the block one hop before, and its magnitude, summed
     * over every pair of trusted blocks (fp_z, fp_m) and over the pairs sharing no sample with
     * a transient block (fp_zc, fp_mc; fp_nc of them; fp_na of every pair); float: a sum of a
     * few hundred products needs no more, and the state stays under its bound */
    float complex fp_z[MAX_BINS], fp_zc[MAX_BINS];
    float fp_m[MAX_BINS], fp_mc[MAX_BINS];
    int fp_nc, fp_na;
    int fp_prev; /* the block before this one was trusted */
    /* appended (det_interf.c stator_line): the narrow in-band peaks of the last N_FFTH - 1
     * wideband frames and f1 then (a ring: kst_hi the next slot, kst_hn frames held); the peaks
     * that stood still while a k f1 line moved (marks), with the bit (1 << i) of each such
     * k_f1[i], and the frames since a peak stood within STILL_HZ of each (kept LINE_HOLD) */
    float kst_hist[N_FFTH - 1][8];
    double kst_f1h[N_FFTH - 1];
    int kst_hi, kst_hn;
    float kst_f[8];
    unsigned kst_k[8];
    int kst_age[8];
    /* appended (det_slip.c return test, round 6): the noise of the 10 ms means */
    double mq_acc2; /* sum of yq^2 over the current 10 ms mean [A^2] */
    double m_var;   /* the variance of yq within the last mean [A^2] */
    double ret_s;   /* rms of the drop 30-100 ms before the drop began [A] */
    double ret_v;   /* largest within-mean variance of yq since the drop began [A^2] */
    /* appended (lines7, det_interf.c moving_line): the power of each fft_hist peak */
    float fft_hist_p[N_FFTH];
    /* appended (det_fslip.c, round 7): the stator frequency given at the last 10 ms means, their
     * positions, ring index and fill, means in a row over the limit, the acceleration per hertz
     * a second of f1 [m/s^2 per Hz/s] and the limit [m/s^2] (0: not derived yet, -1: none) */
    double fsl_f[4];
    int64_t fsl_t[4];
    int fsl_i, fsl_n, fsl_cnt;
    double fsl_k, fsl_lim;
    /* appended (det_slip.c, round 8): the sample until which the protection's ramp down, seen
     * within slip context, holds the slip cues' context (0: none) */
    int64_t slip_cmd_until;
    /* appended (det_fslip.c, round 8): 10 ms means the cue stays disarmed after a torque step */
    int fsl_hold;
    double fsl_ratio; /* the cue's |a| over its limit at the last mean (0 while disarmed) */
    /* appended (perf9, det_front.c): the wideband frame's sum of its samples, built as they
     * arrive: fz the sum from zero of those since the last frame (fz_n of them), fc the sum from
     * zero of the half frame before it continued over them; fc_ok: that half was whole */
    double fz, fc;
    int fz_n, fc_ok;
    /* appended (det_slip.c, round 9): the trend dip of the last 8 means, newest first [A] (the
     * levelled trend-dip cue outside slip context) */
    double du_prev[8];
    /* appended (det_decide.c, round 9): blocks in a row with the torsion candidate over the
     * limit (held over masked blocks) */
    int over_run;
    /* appended (floor9, det_decide.c): the CUSUM per bin on the statistic whose null holds
     * with the block noise estimate's own error (K ln(1 + x / K), K the estimate's degrees of
     * freedom), and where each last left zero; it alone makes the early (fresh) raise */
    double Sf[MAX_BINS];
    int64_t Sf_zero[MAX_BINS];
    /* appended (floor9, det_front.c): bins in the last wideband frame's median */
    int fl_bins;
    /* appended (floor9, det_decide.c): the first block whose noise floor is the mean of two
     * frames, plus one (0: none yet) */
    int64_t blk_est;
    /* appended (det_slip.c, round 10): the levelled trend dip waiting for its hold (the dip at
     * its level-off [A], 0: none) and the means it has held since */
    double lev_d;
    int lev_n;
    /* appended (det_slip.c, round 11): means since the pending levelled dip (SLIP_LEV_WAIT), the
     * largest raw drop of its bump [A], and whether the drop has since fallen under its level */
    int lev_age;
    int lev_tr;
    double lev_pk;
    /* appended (det_slip.c, round 10): 10 ms means in a row a gap has reached (the decimator's
     * memory included), and the sample until which a gap too long to bridge holds the slip
     * decision (0: none) */
    int gap_m;
    int64_t slip_hold_to;
    /* appended (det_plan.c det_loop_mean, round 11): 1 while the reference given shows the current
     * loop open (|i1q - i1q*| over loop_sag_A), and the 10 ms means in a row that disagree with it */
    int loop_open, loop_run;
    /* appended (lines12, det_interf.c family_lines): the rate at which each in-band family line of
     * the previous frame (cand_f) moved since the frame before [Hz/s] (NaN: the record's first
     * frame; 0 in a slip or not seen then) and that frame's centre [decimated sample]: a family
     * line that moves with the speed is explained where it is at the block, not where the frame
     * saw it */
    float cand_r[8];
    int64_t cand_at;
    /* appended (det_slip.c, round 12): means in a row with the trend dip over its threshold on a
     * running ramp up (SLIP_RAMP_SPAN) */
    int ramp_cnt;
    /* appended (fa14, det_interf.c f1_now): the probes' last inferences of the stator frequency
     * (a ring of F1_FIT: f1_fit_i the next slot, f1_fit_n held), each at the centre of its probe
     * window [input sample], the rate fitted through them [Hz/s] and the newest one's centre: an
     * inferred f1 is advanced by that rate to the block it is used in */
    double f1_fit_f[4];
    int64_t f1_fit_t[4];
    int f1_fit_i, f1_fit_n;
    double f1_inf_rate;
    int64_t f1_inf_at;
    /* appended (det_slip.c, round 14): the loop-open runaway (SLIP_RUN_*): its state (RUN_*);
     * the level before the fall and the fall's deepest [A], its steepest three-mean step [A], the
     * means since it settled, and the largest rise within as_hold of the deepest [A] */
    int run_st;
    int run_age;
    double run_pk, run_bot, run_steep;
    double run_reb;
    /* the largest |i1q| of the current and the previous SLIP_RUN_PEAK means (a bound on the
     * fall's start level, so that most means need no search), and the means in the current */
    double run_bm[2];
    int run_bn;
    /* appended (fam14, det_interf.c family_lines): the family line beside the band (6 f1 with
     * its 12 f1, f1 with 2 f1) moving with the speed that the last two frames show [Hz] at the
     * newest frame's centre pair_at [decimated sample], and its rate [Hz/s]; 0: none.
     * moving_canc cancels it until the moving-line fit holds the line */
    double pair_hz, pair_slope;
    int64_t pair_at;
    float pair_prev[8]; /* the previous frame's family lines near the band [Hz], 0: none */
    /* appended (round 15, det_decide.c det_fall_track): the falls of |i1q| the runaway cue has
     * started, numbered from 1 (ev_fall_seq: the current or last one), the number of the last
     * one it recognised as the loop open (0: none), and its state at the previous block */
    uint32_t ev_fall_seq, ev_open_seq;
    int ev_run_prev;
    /* appended (det_fslip.c, round 15): the stator frequency where the present spin-up began
     * [Hz] (0: none), and the least slip velocity at which an adhesion curve of some Level peaks
     * at the train's speed then [m/s] */
    double fsl_base, fsl_wpk;
    /* appended (fam15, det_interf.c stationary_lines): each averaged-spectrum peak's frequency
     * increments summed over its last ST_FRAMES frames [Hz], and the weak line they show moving
     * faster than the mode can: its frequency [Hz] at decimated sample drift_at, rate [Hz/s] and
     * amplitude [A],
     * the frame it was last seen (drift_seen); drift_hz 0: none */
    float st_sd[8];
    float drift_hz, drift_rate, drift_amp;
    int64_t drift_at, drift_seen;
    /* appended (fam18, det_interf.c fam3_add): 1 while the probe runs on the band's peak (not
     * following an inferred f1); the probes on one peak so far (fam3_n; fam3_f0 the first one's
     * frequency [Hz]), the sums of their 3 f and 6 f powers over the noise's and of their
     * frequencies [Hz]; the line whose member at 3 f they showed [Hz] (0: none) and the block of
     * the last showing, or of the last frame that kept the line (fam3_kept: then fam3_hz is
     * where the averaged spectrum put it) */
    int pr_peak, fam3_n;
    float fam3_f0, fam3_hz;
    double fam3_s, fam6_s, fam3_sf, fam3_max; /* (fam3_max: the largest 3 f power summed) */
    int64_t fam3_blk, fam3_kept, fam3_at;     /* (fam3_at: the block of the last probe summed) */
    /* appended (det_slip.c, slip18): the sample until which a protection's fall early in the
     * record holds the slip cues' context (0: none); the protection's later ramp downs do not
     * extend it */
    int64_t slip_fall_until;
    /* appended (det_slip.c, slip20): the running median of the level cue's drop over the fit
     * residual on quiet running (SLIP_WANDER_N; 0: none yet) */
    double wander_z;
    /* appended (est20, det_decide.c): the torsion event's raising blocks without a transient of
     * their own, of the last min_duration candidates before the raise: their amplitude-weighted
     * frequency [Hz] (0: none) and their candidate weight, the sum of their squared amplitudes
     * [A^2] (the reported frequency only, det_events.c fill_event); per amp_ring slot 1 when its
     * block had a transient's (or a sloped) spectrum */
    double ev_fr, ev_wr;
    unsigned char ev_tr_ring[AMP_RING];
};

/* What one block gives the decisions. */
typedef struct det_block {
    double x2[NB_PAD];        /* input-referred |X|^2 per bin [A^2] (bank, guards, probes) */
    double complex z[NB_PAD]; /* complex amplitude per bin [A] */
    double pn;                /* noise power per bin [A^2]: the test's (det_front.c block_noise) */
    double pn_tr;             /* the probes' median of all eight: the transient marks' [A^2] */
    int trusted;              /* 0: a gap lies within the block (decisions hold) */
    int bp;                   /* candidate bin: strongest unexplained peak in the band, -1 */
    double fpk, amp;          /* its frequency [Hz] and amplitude [A] */
    double amp_any;           /* largest amplitude of any peak in the band, explained too [A] */
    double f_any;             /* its frequency [Hz] */
    int transient;            /* broadband transient energy in the guard bins */
    int sloped;               /* slip context, a guard far over the floor: side bins computed */
    double xs[2 * N_SIDE];    /* their |X|^2 [A^2]: n_side below bin 0, n_side above M - 1 */
    double fl[MAX_BINS];      /* the local floor per bank bin [A^2] (pn unless sloped) */
    int zeta_known;           /* damping estimate available */
    double zeta, growth, sig; /* damping ratio, growth [1/s], correlated power [A^2] */
    double env_cv;            /* the candidate bin's amplitude spread over its mean, the noise's
                                 share removed (0: a constant tone; ~0.52: a random resonance) */
    double env_p;             /* that bin's power over those averages, the noise's removed [A^2] */
    double pn_dof;            /* pn's degrees of freedom in exponential bins: an estimate from
                                 K bins' mean has relative variance 1 / K (0: exact) */
} det_block;

typedef struct outbuf {
    torsio_event *ev;
    size_t cap, n;
} outbuf;

static inline int is_fin(double x) { return x == x && fabs(x) <= DBL_MAX; }
static inline double clampd(double x, double lo, double hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* detector.c: frames[0..n) (det->nin per frame) through conditioning and the decimator as
 * torsio_detect_process does, events into o; the decimator in the variant of
 * det_decimate_variant (-1 cannot fail; otherwise -1 where the CPU lacks it). */
DET_HIDDEN int det_process_variant(torsio_detector *det, outbuf *o, const float *frames, size_t n,
                                   int variant);

/* det_plan.c */
DET_HIDDEN int det_validate(const torsio_detect_config *c);
DET_HIDDEN int det_plan_model(torsio_detector *det);
DET_HIDDEN int det_plan_dsp(torsio_detector *det);
DET_HIDDEN double det_interp1(const double *x, const double *y, int n, double xi);
DET_HIDDEN double det_iq_per_axle(const torsio_detector *det, double f);
DET_HIDDEN double det_amp_limit(const torsio_detector *det, double f);
DET_HIDDEN double det_zeta_to_d(const torsio_detector *det, double f, double zeta);

/* det_cond.c */
/* Conditions up to n frames into q, d; stops after the first gap frame (then *bad_last = 1).
 * Returns the frames conditioned. */
DET_HIDDEN void det_spike_thr_push(torsio_detector *det, int64_t at, double thr);
DET_HIDDEN size_t det_condition(torsio_detector *det, const float *frames, size_t n, float *q,
                                float *d, int *bad_last);
/* The median-of-three repair of x[0..n) into q in one variant (-1: the fastest the CPU has; 0:
 * SSE2; 1: AVX2, -1 returned where the CPU lacks it): the same result in every variant. */
DET_HIDDEN int det_spike_repair_variant(float *pa, float *pb, const float *x, size_t n, float thr,
                                        float *q, uint64_t *spikes, uint64_t *n_rough, float *s_max,
                                        int variant);

/* det_front.c */
DET_HIDDEN int det_fft_plan(torsio_detector *det);
DET_HIDDEN void det_fft_unplan(torsio_detector *det);
/* Decimate n conditioned samples of q (and d with two channels) in one variant (-1: the fastest the
 * CPU has; 0: the DEC_K accumulators of a channel in two SSE quads; 1: in one AVX2 vector, -1
 * returned where the CPU lacks it): the same outputs, state and events in every variant. */
DET_HIDDEN int det_decimate_variant(torsio_detector *det, outbuf *o, const float *q, const float *d,
                                    size_t n, int variant);
DET_HIDDEN double det_log_i0(double u);
/* The Goertzel bank's recurrence over v[0..N) for the nb bins with 2 cos(omega) in c (padded with
 * zeros to NB_PAD), s[N-1] into s1 and s[N-2] into s2 (NB_PAD each); variant -1: the fastest the
 * CPU has, 0: SSE2 lanes, 1: AVX lanes (-1 returned where the CPU lacks AVX), all bitwise equal. */
DET_HIDDEN int det_goertzel(const double *v, int N, const double *c, int nb, double *s1, double *s2,
                            int variant);
/* The k-th smallest of v[0..n) (0 <= k < n <= NFFT_MAX / 2; v is scratch), do_fft's noise-floor
 * median, by quickselect: variant -1 the fastest partition the CPU has, 0 the scalar one, 1 AVX2
 * (NaN returned where the CPU lacks AVX2 or POPCNT); all the same bits. */
DET_HIDDEN float det_select_k_variant(float *v, int n, int k, int variant);
/* The block's trend out and its window on: v[n] = (v[n] - c0 - c1 t - c2 t^2) w[n], t = n dt - 1,
 * n < N (detrend_cancel without lines); and the FFT frame's: v[n] = (fr[n] - mean - slope (n -
 * tm)) w[n], tm = (NF - 1) / 2, n < NF (do_fft). Variant -1 the fastest, 0 the scalar loop, 1 AVX
 * quads (-1 returned where the CPU lacks AVX), all bitwise equal. */
DET_HIDDEN int det_trend_out_variant(double *v, const float *w, int N, double dt, double c0,
                                     double c1, double c2, int variant);
DET_HIDDEN int det_frame_out_variant(double *v, const float *fr, const float *w, int NF,
                                     double mean, double slope, int variant);

/* det_front.c: on_block's transient cleaning (the hinges) of the block u[0..det->N) (trend
 * removed, lines cancelled, before the window; tests): its bank and noise into *bk and the
 * windowed block into work[0..N), then, where a guard is over SLOPE_GUARD x the noise (outside a
 * slip), the hinges as on_block fits them (mode 1) or every hinge fitted whatever the guards'
 * bound says (0: round 14's cleaning); mode -1: the bank alone. Returns the hinges fitted, -1
 * where none was tried; modes 0 and 1 leave the same *bk and work. */
DET_HIDDEN int det_clean_block(torsio_detector *det, const double *u, det_block *bk, int mode,
                               double *work);

/* det_front.c: the local-floor bins of a sloped block from its windowed samples work[0..N);
 * det_decide.c: slip context */
DET_HIDDEN void det_side_bank(torsio_detector *det, det_block *bk, const double *work);
DET_HIDDEN int det_slip_context(const torsio_detector *det);
DET_HIDDEN int det_torsion_ctx(const torsio_detector *det);
/* FQ_HALF: the event frequency's window half-width, one block resolution (n_side / 2 bins, at
 * least 1) either side (det_decide.c event_freq_in, det_fq_window; det_events.c raise_window) */
static inline int det_fq_half(const torsio_detector *det)
{
    return det->n_side / 2 > 0 ? det->n_side / 2 : 1;
}
/* the raised blocks' candidate weight within FQ_HALF bins of bank bin c [A^2] (det_decide.c) */
DET_HIDDEN double det_fq_window(const torsio_detector *det, int c);

/* det_track.c */
DET_HIDDEN void det_track_block(torsio_detector *det, det_block *b);
DET_HIDDEN int det_growth_sustained(const torsio_detector *det, double pn, double g_min);
DET_HIDDEN double det_floor_at(const torsio_detector *det, const det_block *b, double f);

/* det_plan.c: once per 10 ms mean mq of the detector's i1q (less i1q* when the reference is an
 * input): is the current loop open? */
DET_HIDDEN void det_loop_mean(torsio_detector *det, double mq);
/* det_interf.c */
DET_HIDDEN void det_interf_frame(torsio_detector *det, double med);
DET_HIDDEN int det_interf_explained(const torsio_detector *det, double f);
/* The same for a bank peak of power xpk [A^2] in a block of noise power pn per bin: a peak near a
 * canceller but over what its residue can be (the line's amplitude, plus the noise) is not
 * explained by it (xpk < 0: no amplitude test, as det_interf_explained). */
DET_HIDDEN int det_interf_explains_peak(const torsio_detector *det, double f, double xpk,
                                        double pn);
DET_HIDDEN void det_lines_reset(torsio_detector *det);
DET_HIDDEN void det_interf_stator(torsio_detector *det);
DET_HIDDEN void det_probe_run(torsio_detector *det, const float *q, size_t m);
/* det_probe_run with its variant chosen (tests): -1 the fastest the CPU has, 0 scalar, 1 AVX (-1
 * returned where the CPU lacks AVX); all give bitwise the same state. */
DET_HIDDEN int det_probe_run_variant(torsio_detector *det, const float *q, size_t m, int variant);
DET_HIDDEN void det_probe_block(torsio_detector *det, const det_block *b);

/* The unexplained stationary lines' events, after the block's cancellers ran (det_interf.c). */
DET_HIDDEN void det_interf_block(torsio_detector *det, outbuf *o, const det_block *b);

/* det_decide.c */
DET_HIDDEN void det_decide_block(torsio_detector *det, outbuf *o, const det_block *b);

/* det_slip.c */
DET_HIDDEN void det_decide_mean(torsio_detector *det, outbuf *o, double mq, double md);
/* The sums of the slip baseline's linear fit over n means of the ring from j (i1q and the
 * smoothed i1q, each less its mean at det->m_i; with sdq, the sum of squares of i1q's increments
 * into *sdq, which holds 0 on entry; the last i1q mean less its z0 into *ylast) in one variant:
 * -1 the fastest, 0 the serial sums, 1 the exact sums in any order (-1 returned where the window
 * is not within one binade or the CPU lacks AVX2); all bitwise equal. */
DET_HIDDEN int det_lane_sums_variant(const torsio_detector *det, int j, int n, v2df *s, v2df *st,
                                     v2df *ss, double *sdq, double *ylast, int variant);
/* One 10 ms mean into the ring as det_decide_mean puts it (mq, and mu for its smoothed slot),
 * the slid exact sums with it; then, with a full ring, the long fit's sums over the oldest
 * SLIP_HIST - SLIP_RECENT means as det_decide_mean takes them, as det_lane_sums_variant's
 * outputs, and pair_fit's sums of the pair means (sum y, sum k y, sum y^2 into pair[0..2]);
 * returned: bit 0 the long fit's sums were the slid ones, bit 1 the pair sums (else serial);
 * -1 while the ring fills. */
DET_HIDDEN int det_slide_sums_variant(torsio_detector *det, float mq, float mu, v2df *s, v2df *st,
                                      v2df *ss, double *sdq, double *ylast, double *pair);

/* det_fslip.c: called once per 10 ms mean; 1 when the stator frequency given says the wheel
 * accelerates faster than the vehicle can (slip evidence now), 0 otherwise or without f1. */
DET_HIDDEN int det_fslip_now(torsio_detector *det);

/* det_events.c */
DET_HIDDEN void det_raise(torsio_detector *det, outbuf *o, int kind, int64_t onset, double amp);
DET_HIDDEN void det_clear(torsio_detector *det, outbuf *o, int kind);
DET_HIDDEN void det_snapshot(torsio_detector *det, flagstate *f, int kind, double amp);
DET_HIDDEN double det_ipa_snap(const torsio_detector *det, double f);
DET_HIDDEN double det_open_gain(const torsio_drive *d, const torsio_modes *m);
DET_HIDDEN uint32_t det_fall_snap(const torsio_detector *det);
DET_HIDDEN void det_fall_track(torsio_detector *det);
/* The same for a given flag state (the unexplained lines' events); kind is its event kind. */
DET_HIDDEN void det_raise_fs(torsio_detector *det, outbuf *o, flagstate *f, int kind, int64_t onset,
                             double amp, double freq, unsigned detail);
DET_HIDDEN void det_clear_fs(torsio_detector *det, outbuf *o, flagstate *f, int kind);

#endif
