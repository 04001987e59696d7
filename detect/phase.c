/* Phase currents to field-oriented i1d, i1q and f1 (torsio/phase.h has the method): Clarke, a
 * rotor-flux angle estimate from the current vector and an assumed magnetising current, an
 * FFT-based acquisition of frequency, angle and ramp, a type-2 PLL with an atan2 phase detector
 * as in grid-synchronisation practice, and Park into the PLL's frame. */
#include "torsio/phase.h"

#include "torsio/drive.h"

#include "fftw_lock.h"

#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define N_SUB  10  /* sub-blocks of the acquisition's phase fit */
#define COH_OK 0.5 /* coherence an acquisition window needs (a tone: ~1, noise: ~1/sqrt(N)) */
#define E_STEP                                                                                     \
    0.1 /* largest change of the loop's phase error per sample [rad]: the inverter's switching
           ripple moves it by up to ~0.07 rad a sample at 5 kHz (10 A sidebands at ~1 kHz on
           680 A); 0.02 clipped that and folded it into the band (3 f1, 0.5 A: stress H2) */
#define E_JUMP                                                                                     \
    0.3 /* a change beyond this is an outlier (a glitch sample: 2000 A on one phase moves the
           error by ~1 rad): the loop holds its last error, for up to E_OUT_N frames in a row */
#define E_OUT_N 2
/* smallest |i| / id0 given the magnitude-only i1q while acquiring (less: no drive at work,
 * noise alone: a gap) */
#define MAG_MIN 0.05
/* Sensor calibration (torsio/phase.h, 1b): each revolution of the current vector is fitted. */
#define REV_MAX_S 2.0 /* a revolution slower than this (f1 below 0.5 Hz) is not used [s] */
#define REV_MIN_N 8   /* ... nor one of fewer frames (f1 above fs / 8: too coarse to fit) */
#define RES_MAX                                                                                    \
    0.1 /* largest rms residual of the magnitude fit, relative to the magnitude: a revolution
           that is no circle (noise alone, a current changing faster than a straight trend) */
#define CAL_F1_REVS                                                                                \
    3 /* revolutions the calibration has used before f1 is given out: until then the output
         carries the sensors' lines at f1 and 2 f1 as they come out of the sensors, which then go
         within a few revolutions, and a detector told f1 explains (and cancels) lines at k f1 as
         stationary (a 3x-limit oscillation from the first sample with 2 A offsets and 1 % gains:
         flagged 1.03 s after the start with f1 given at once, 0.59 s with it held back) */
#define CAL_F1_WAIT                                                                                \
    8 /* revolutions of the loop after which f1 is given out even so (the calibration uses no
         revolution: f1 under 0.5 Hz, no circle, a broken sensor) */
#define ACQ_FMIN                                                                                   \
    0.5 /* [Hz] slowest rotation an acquisition locks to (the calibration's floor too: slower
           revolutions are left out) */
#define KAPPA_MAX 0.1 /* largest negative-sequence ratio accepted (10 %: a broken sensor) */
#define JUMP_REL                                                                                   \
    0.2 /* a magnitude step of more than this fraction, or an angle step of more than JUMP_RAD,
           from the last frame used is no current (a glitch): the frame is left out */
#define JUMP_RAD  0.5
#define JUMP_SKIP 2 /* frames (glitches, gap frames) a revolution bridges; more: it is dropped */
#define HOLD_RAD                                                                                   \
    0.01 /* a frame equal to the one before in every channel while the loop has turned the
            current vector by more than this since the last change is a recorder's held sample
            (a dropout it filled with its last value), a gap: a move of 1 % of |i| (9 A at full
            torque) is tens of steps of any converter that is not broken */
#define RAIL_RUN                                                                                   \
    2 /* a phase current repeated this many frames in a row at the largest (smallest) value its
         channel has had, while the current vector turned RAIL_Q x as far as a quantised peak
         repeats, is at the converter's range (clipped) */
#define RAIL_Q                                                                                     \
    4.0 /* a quantised sine repeats its peak value while it is within one step q of it, a turn of
           2 sqrt(2 q / |x|); a run at the extreme is a clip once the current vector has turned
           RAIL_Q times that (q the channel's smallest step seen; a float recording's is tiny) */
#define RAIL_FLOAT                                                                                 \
    (1.0 / 1048576.0) /* a float recording (its values are not whole multiples of its smallest
                         step, or that step is below 2^-20 of them: no converter of 20 bits or
                         fewer) repeats no value by chance: its extreme met RAIL_RUN times again,
                         in a row or not, is the range (the PWM ripple on the clip level touches
                         it in single frames at first, a clip a run in a row waits for) */
#define STUCK_S                                                                                    \
    1e-3 /* [s] ... and lasts this long at least (the detector holds a bad run that short like a
            repaired spike, det_cond.c GAP_HOLD_S; FILL_S): the inverter's ripple and noise make
            local extrema where a quantised phase repeats a value far from its peak, 0.6 ms at
            most (3 frames at 5 kHz) on the 24 quiet and 90 eval phase-current TUNE traces of
            ctl17 and ctl18 looked at */
#define ZS_TAU_S 1.0 /* [s] time constant of the zero sequence's mean (the offsets' sum) */
#define HUM_PERIOD_S                                                                               \
    0.1 /* [s] the pick-up canceller (1c) takes the zero sequence's residual as periodic with this
           period: the common period of 50 and 60 Hz mains, their harmonics and 400 Hz (what is
           not periodic there, broadband noise above all, averages out of its mean: a pick-up
           rebuilt from the raw residual would add the three sensors' noise in its place) */
#define HUM_TAU_S                                                                                  \
    4.0 /* [s] the canceller's means reach back this long (40 periods: the noise left in the
           periodic mean is 1/79 of the residual's power; a mains frequency 0.02 / 0.05 Hz off its
           nominal turns the hum by 0.5 / 1.3 rad over it, which the mean follows at 0.89 / 0.62
           of its size); a content of the current a frequency f away from the pick-up's moves
           the ratio's estimate by about 1 / (2 pi f HUM_TAU_S) of the content's size relative
           to the pick-up's (a 4 A line 10 Hz away from 1 A of hum: 1.6 %) */
#define HUM_SETTLE_S                                                                               \
    0.5 /* [s] of means before anything is subtracted (5 periods: the noise in the periodic mean
           down to a fifth of the residual's) */
#define HUM_WAIT_S 0.2 /* [s] of the plane's fit before its residual enters the periodic mean */
#define HUM_SIG0                                                                                   \
    2.0 /* the periodic mean is subtracted only while its mean power is over this many times what
           the residual's noise leaves in it (each frame's raw residual squared times the mean's
           noise share then, 1/k over k periods, w / (2 - w) for the exponential mean, averaged
           alike): noise alone gives 1 (0.92-1.57 on the 24 quiet phase-current TUNE traces of
           ctl17/ctl18 with HUM_TAU_S 2 s), so a clean recording goes through untouched ... */
#define HUM_SIG1                                                                                   \
    4.0 /* ... and in full from this many times on, in proportion between (no step where the
           ratio crosses the bound) */
#define N_MULT 4
#define N_HARM (2 * N_MULT)
#define HARM_FMIN                                                                                  \
    10.0 /* [Hz]: an order is cancelled only while |order x f1| is at least this (2 x HARM_DC: the
            tracker's residual still holds 80 % of a line there; its response is divided out) */
#define HARM_FMAX                                                                                  \
    300.0 /* [Hz]: ... and at most this: the detector decimates to about 500 Hz, so a line higher
             up never reaches its band (and is not worth the arithmetic) */
#define HARM_SETTLE                                                                                \
    4.0 /* periods of 6 f1 (the spacing of the orders) a phasor's mean must span before it is
           subtracted: a tone at that spacing leaves at most 1 / (pi x 4) = 8 % of itself in it */
#define HARM_MEM                                                                                   \
    0.5 /* until harm_tau, a phasor's mean reaches back over this fraction of the time it has run
           (1: a plain running mean), so the loop's settling after the acquisition fades */
#define HARM_GATE_K                                                                                \
    4.0 /* a frame whose residual (what the tracker and the phasors leave) is over this many rms
           of it (complex Gaussian noise: probability e^-16) is a transient: a torque step, a
           slip's sag, the protection's ramps, with content at every frequency (1 / (2 pi f) of
           the step at f); the phasors are held over it and HARM_HOLD_S after */
#define HARM_GATE 2.0 /* [A] floor of that bound (a clean recording's rms is noise alone) */
#define HARM_HOLD_S                                                                                \
    0.3 /* [s]: the tracker (HARM_DC) settles a step to 1e-3 of itself in this long */
#define HARM_FRAME_HZ                                                                              \
    1.0 /* [Hz] corner of the harmonics' frame: the loop's frequency integrated, pulled to the
           loop's frame by a first-order correction at this corner (6 f1 is at least 10 Hz where
           a harmonic is cancelled, HARM_FMIN: a frame swing there is damped 10 times) */
#define HS_SERIES                                                                                  \
    0.01 /* [rad] largest difference of the harmonics' frame from the loop's given by its series */
#define FP_SERIES                                                                                  \
    0.15 /* [rad] largest step of the loop's frame from one frame to the next turned by its series
            (to the 9th power: error 0.15^10 / 10! = 1.6e-15); a larger one (f1 over 0.024 fs)
            takes a sincos, as does every 10 ms' frame (what the series and the renormalisation
            leave, ~1e-16 a frame, never adds up) */
#define HARM_MS_S 0.1 /* [s] time constant of the residual's mean square */
#define HARM_DC                                                                                    \
    5.0 /* [Hz] natural frequency of the tracker (critically damped, type 2: a ramp of the dq
           current is followed without lag) whose residual the harmonics are estimated from; its
           known response at each order's frequency is divided out */
#define FILL_S                                                                                     \
    1e-3 /* [s] a gap of up to this long (at least one frame: a row or three a CSV logger dropped,
            a recorder's short dropout) is output as the output's band-limited value at the last
            good frame (FILL_HZ), not NaN: the same length the detector holds a bad run over as a
            repaired spike (det_cond.c GAP_HOLD_S), which there holds the last sample, and the
            transform's last sample carries the inverter's PWM ripple (8 A rms at 0.7-2 kHz in
            bench/stress x10_real at 4 kHz): a held ripple sample is a step of that size, and 30
            of them in 11 s (x12_rec_csvdrop fw42, 0.57 A at the mode) read 0.763 A. A longer
            gap is NaN from its next frame on, a gap the detector holds its decisions over */
#define FILL_HZ                                                                                    \
    200.0 /* [Hz] corner of each of the two one-pole stages that band-limit the output for
             FILL_S: over twice the wheelset bands (40-85 Hz on every drive here: at 53 Hz 0.94
             of the amplitude, 1.6 ms late), under the PWM ripple (fsw -+ k f1, 0.7 kHz and up:
             -22 dB and more); measured on x12_rec_csvdrop fw42 #0 (0.57 A): 100 Hz 0.595 A,
             200 Hz 0.597, 400 Hz 0.610, 1 kHz 0.684, the last sample held (NaN) 0.763 */

struct torsio_phase {
    torsio_phase_config cfg;
    /* derived in create */
    double kp, ki;           /* loop filter: proportional [1/s], integral [1/s^2] */
    double inv_fs;           /* 1 / sample_rate [s] */
    double fp_c, fp_s, fp_a; /* e^{j fp} of the last locked frame and the step to the next */
    int fp_ok;               /* they are valid (a locked frame was the last one) */
    double ki_fs;            /* ki / sample_rate [1/s] */
    double c_slow;           /* one-pole coefficient of the slow means, per sample */
    double c_frame;  /* one-pole coefficient of the frame correction's two stages, per sample */
    double min_load; /* min_load_deg [rad] */
    int N, L, NF;    /* acquisition frames, sub-block length, FFT size */
    double *acq;     /* N (alpha, beta) pairs of the window being acquired */
    fftw_complex *fin, *fout;
    fftw_plan plan;
    /* state */
    uint64_t frames, gap_frames, unlocked, acquisitions;
    uint64_t held_frames, railed[3], repaired; /* held samples; clipped samples per phase; and
                                                  how many of those were rebuilt (0a) */
    float x_prev[3];                           /* the frame before, as recorded */
    float x_hi[3], x_lo[3];       /* each channel's largest and smallest value so far */
    int rail_run[3];              /* frames in a row a channel repeated its extreme */
    double rail_rot[3];           /* the loop's turn over that run [rad] */
    float q_step[3];              /* each channel's smallest change between frames (its step) */
    int hit_hi[3], hit_lo[3];     /* frames a float channel met its extreme again (RAIL_FLOAT) */
    float rail_hi[3], rail_lo[3]; /* the range found (NaN: none yet): a sample there is clipped */
    double held_rot;              /* the loop's turn since the recorded frame last changed [rad] */
    int64_t st_run[3], stuck_n;   /* frames each channel repeated its value; STUCK_S in frames */
    double st_rot[3];             /* the loop's turn since each channel's value last changed */
    double ml_al, ml_be; /* the Clarke vector of the last frame that had one, as measured (0: none
                            yet) [A]: its |i| is the stuck test's scale, taken only when a phase
                            has repeated its value for STUCK_S (one sqrt a frame less) */
    uint64_t stuck;      /* frames with one phase stuck (rebuilt, 0a) */
    double zm[10], c_zs; /* exponential means over unclipped frames of 1, alpha, beta, alpha^2,
                           alpha beta, beta^2, z, z alpha, z beta (z = ia + ib + ic, alpha and
                           beta of the Clarke vector as measured); their coefficient */
    double zp[3];        /* the plane z = o + u alpha + v beta solved from them every 10 ms (1c) */
    int zp_ok;           /* it is (at least one frame of three phases was unclipped) */
    /* the pick-up canceller (1c): the residual r of z about the plane this frame, the means of
     * the tracker's residual (calibrated, stator frame, the pick-up put back) times r and of r^2,
     * their frames, and the ratio subtracted (calibrated coordinates) */
    double hu_r, hu_er, hu_ei, hu_rr, hu_n, hu_dr, hu_di;
    int hu_dnew;              /* 1: d is hu_er / hu_rr, hu_ei / hu_rr of the means now, not yet
                                 divided out (hu_dr, hu_di then stale): d is needed only while
                                 the share subtracted is over 0 (two divisions a frame less) */
    double hu_wtau;           /* 1 / hu_tau: the ratio's mean's weight once exponential */
    double hu_nf;             /* the periodic mean's noise share (of the raw residual's power) */
    double hu_nr, hu_nn;      /* this frame's noise power in the periodic mean (hu_nf x raw^2) and
                            its mean with hu_rr's weights (what noise alone gives hu_rr) */
    double hu_ms, hu_msn;     /* the raw residual's mean square over HARM_MS_S (the glitch gate);
                             frames in it */
    int hu_skip;              /* this frame's residual is a glitch: out of the means */
    int64_t zs_n, hu_wait;    /* frames in the plane's fit; HUM_WAIT_S in frames */
    double hu_g;              /* the share of d r subtracted from this frame (HUM_SIG0, 1) */
    int hu_on;                /* three phases, the calibration and the harmonics' tracker on */
    double hu_tau, hu_settle; /* HUM_TAU_S, HUM_SETTLE_S [frames] */
    float *hu_buf;            /* the residual's periodic mean: one value per frame of a period */
    int64_t hu_P, hu_i;       /* HUM_PERIOD_S [frames]; this frame's place in it */
    double hu_cn;             /* frames the periodic mean has taken */
    int64_t hu_cr;            /* hu_cn modulo hu_P: the periods' count k = floor(hu_cn / hu_P) + 1
                                 and the weights it sets change once a period only */
    double hu_k, hu_w, hu_wn; /* k, the periodic mean's weight 1 / k (HUM_PERIOD_S / HUM_TAU_S
                                 past HUM_TAU_S) and its noise share (w / (2 - w) then) */
    int hu_run; /* k HUM_PERIOD_S < HUM_TAU_S: the periodic mean still a running one */
    /* a multiplexed converter (0b, skew_s): each later phase k interpolated back by k skew_s,
     * a quadratic through its last three recorded values (sk_w[k]: their weights) */
    int sk_on;
    int sk_n;          /* recorded frames behind this one since create, reset or a gap (0-2) */
    double sk_w[3][3]; /* phase k's weights of the values 0, 1 and 2 frames back */
    double sk_u[3];    /* k skew_s fs: phase k's lag [frames] (the linear weight, 1 frame) */
    double sk_h[2][3]; /* the values 1 and 2 frames back, as recorded (after 0a's repair) */
    int locked;
    int nacq;        /* frames collected in the acquisition window */
    int64_t gap_run; /* consecutive gap frames */
    double dir;      /* +1 forward, -1 reverse rotation (from the acquisition) */
    double lsign;    /* the load angle's sign along the rotation: +1 motoring, -1 braking */
    double theta;    /* loop angle, the prediction for the next sample [rad] */
    double omega;    /* loop integrator [rad/s] */
    double err_lp;   /* slow mean of the loop's phase error [rad] (f1's ramp correction) */
    double err_f1;   /* the error low-passed at frame_hz, first stage [rad] */
    double err_f2;   /* second stage: the frame correction [rad] */
    double e_prev;   /* phase error the loop acted on last [rad] */
    int e_out;       /* frames in a row the loop held its error (outliers, E_JUMP) */
    int mag_ok;      /* while acquiring, output the magnitude-only estimate (the stream's first
                        window, and re-acquisitions after a lock; not after a failed window) */
    /* sensor calibration: c = ((v - o) - kappa conj(v - o)) / (1 - |kappa|^2) */
    double cal_tau;          /* cal_tau_s [frames]; 0: off */
    double o_re, o_im;       /* offset of the Clarke vector [A] */
    double k_re, k_im, kinv; /* negative-sequence ratio kappa, 1 / (1 - |kappa|^2) */
    double cal_t;            /* frames of accepted revolutions, capped at cal_tau */
    uint64_t cal_revs;       /* accepted revolutions */
    double lk_revs;          /* revolutions the loop has turned while locked (to CAL_F1_WAIT) */
    /* the revolution being traced (integrals over its angle u, signed; see cal_step) */
    int rv_on;                          /* a previous sample of it exists */
    int rv_skip;                        /* frames left out since the last one used */
    double rv_th, rv_m, rv_er, rv_ei;   /* the previous sample: angle, |c|, e^{-j angle} */
    double rv_th0, rv_u, rv_n;          /* angle at its start, angle traversed, frames */
    double s0, s1r, s1i, s2r, s2i, s00; /* integrals of |c|, |c| e^-ju, |c| e^-2ju, |c|^2 */
    /* the chain of contiguous accepted revolutions: ch_n of them (up to 2), the mean magnitude
     * of the one before the pending one, and the pending one (used when its successor ends) */
    int ch_n;
    double ch_prev, pd_m, pd_n, pd_d, pd_th0, pd_a1r, pd_a1i, pd_a2r, pd_a2i;
    double pd_or, pd_oi, pd_kr, pd_ki; /* the offset and ratio it was corrected with */
    /* inverter harmonics (5b): the tracker of the dq current (value, step per frame), the
     * inverse of its residual's response at +6 m f1 (m = 1 .. N_MULT; at -6 m f1 the conjugate),
     * each order's phasor [A] and the frames in its mean (capped at hm_tau) */
    double hm_tau;     /* harm_tau_s [frames]; 0: off */
    double hm_itau;    /* 1 / hm_tau */
    double hm_a, hm_b; /* the tracker's gains alpha, beta */
    int64_t hm_step;   /* frames between updates of the responses (10 ms) */
    int64_t fr_mod;    /* frames % hm_step */
    int hm_on;         /* the tracker has a value */
    double tx_r, tx_i, tv_r, tv_i;
    double c_ms, hm_ms;         /* the residual's mean square (the gate) and its coefficient */
    int64_t hm_hold, hm_hold_n; /* frames the phasors are still held; HARM_HOLD_S in frames */
    int64_t hm_t;               /* frames the gate has seen (ungated for the first hm_hold_n) */
    double hs_d, c_hs; /* the harmonics' own frame (HARM_FRAME_HZ): its angle less the loop's
                          frame angle the next frame starts from [rad]; the pull's coefficient */
    double hs_a, hs_b; /* 1 - c_hs and (1 - c_hs) kp / fs: the difference's update */
    int hs_on;
    double hv_r[N_MULT], hv_i[N_MULT];
    double hr[N_HARM], hi[N_HARM], hn[N_HARM];
    /* field weakening: the drive's law (cfg.drive, copied), the i1d the load angle assumes and
     * the sum and count of the output's i1q over the current 10 ms (its mean feeds the law) */
    torsio_drive drv;
    int have_drv;
    double id_cur, fw_q;
    int64_t fw_n;
    /* the output band-limited at FILL_HZ (two stages, i1d and i1q) for a short gap (FILL_S) */
    double c_fill;         /* one-pole coefficient per frame */
    double fl1[2], fl2[2]; /* the stages' values [A] */
    int fill_on;           /* they hold a value of the current lock */
    int64_t fill_n;        /* FILL_S in frames, at least 1 */
};

const char *torsio_phase_strerror(int err)
{
    switch (err) {
    case TORSIO_PHASE_OK: return "success";
    case TORSIO_PHASE_ERR_NULL: return "a required pointer argument is NULL";
    case TORSIO_PHASE_ERR_RATE:
        return "sample rate not finite, or below 10 x the loop's natural frequency or slow corner";
    case TORSIO_PHASE_ERR_PHASES: return "the number of phases must be 2 or 3";
    case TORSIO_PHASE_ERR_ID0: return "magnetising current id0 negative or not finite";
    case TORSIO_PHASE_ERR_LOOP:
        return "loop frequency, frame corner or slow corner not in (0, 100] Hz";
    case TORSIO_PHASE_ERR_ACQUIRE:
        return "acquisition window not in [0.02, 2] s or shorter than 20 samples";
    case TORSIO_PHASE_ERR_ANGLE: return "minimum load angle not in [0, 60] degrees";
    case TORSIO_PHASE_ERR_RANGE: return "plausible current range not finite or <= 0";
    case TORSIO_PHASE_ERR_NOMEM: return "out of memory (or FFTW planning failed)";
    case TORSIO_PHASE_ERR_CAL:
        return "sensor calibration time constant not 0 (off) or in [0.1, 3600] s";
    case TORSIO_PHASE_ERR_HARM:
        return "inverter-harmonic canceller time constant not 0 (off) or in [0.1, 3600] s";
    case TORSIO_PHASE_ERR_SKEW:
        return "multiplexed converter's skew not finite, negative, or over one frame across the "
               "phases";
    default: return "unknown phase-transform error code";
    }
}

void torsio_phase_config_default(torsio_phase_config *cfg)
{
    if (!cfg)
        return;
    memset(cfg, 0, sizeof *cfg);
    cfg->sample_rate = 5000.0;
    cfg->n_phases = 3;
    cfg->id0_A = 2.7 / 8.43e-3; /* psi2_ref / Lh of the embedded drive, 320 A */
    cfg->min_load_deg = 15.0;
    cfg->pll_hz = 10.0;
    cfg->slow_hz = 1.0;
    cfg->frame_hz = 20.0;
    cfg->acquire_s = 0.1;
    cfg->range_A = 1e4;
    cfg->cal_tau_s = 4.0;
    cfg->harm_tau_s = 1.0;
}

static double wrap_pi(double a)
{
    /* angles here move by far less than 2 pi per step; the loop only guards odd input */
    while (a >= M_PI)
        a -= 2.0 * M_PI;
    while (a < -M_PI)
        a += 2.0 * M_PI;
    return a;
}

static int validate(const torsio_phase_config *c)
{
    if (!(c->n_phases == 2 || c->n_phases == 3))
        return TORSIO_PHASE_ERR_PHASES;
    if (!isfinite(c->id0_A) || c->id0_A < 0.0)
        return TORSIO_PHASE_ERR_ID0;
    if (!(c->pll_hz > 0.0 && c->pll_hz <= 100.0) || !(c->slow_hz > 0.0 && c->slow_hz <= 100.0) ||
        !(c->frame_hz > 0.0 && c->frame_hz <= 100.0))
        return TORSIO_PHASE_ERR_LOOP;
    if (!isfinite(c->sample_rate) || !(c->sample_rate >= 10.0 * c->pll_hz) ||
        !(c->sample_rate >= 10.0 * c->slow_hz) || !(c->sample_rate >= 10.0 * c->frame_hz))
        return TORSIO_PHASE_ERR_RATE;
    if (!(c->acquire_s >= 0.02 && c->acquire_s <= 2.0) || c->acquire_s * c->sample_rate < 20.0)
        return TORSIO_PHASE_ERR_ACQUIRE;
    if (!(c->min_load_deg >= 0.0 && c->min_load_deg <= 60.0))
        return TORSIO_PHASE_ERR_ANGLE;
    if (!isfinite(c->range_A) || !(c->range_A > 0.0))
        return TORSIO_PHASE_ERR_RANGE;
    if (!(c->cal_tau_s == 0.0 || (c->cal_tau_s >= 0.1 && c->cal_tau_s <= 3600.0)))
        return TORSIO_PHASE_ERR_CAL;
    if (!(c->harm_tau_s == 0.0 || (c->harm_tau_s >= 0.1 && c->harm_tau_s <= 3600.0)))
        return TORSIO_PHASE_ERR_HARM;
    if (!(c->skew_s >= 0.0) || !isfinite(c->skew_s) ||
        (c->n_phases - 1) * c->skew_s * c->sample_rate > 1.0)
        return TORSIO_PHASE_ERR_SKEW;
    return 0;
}

static int alloc_buffers(torsio_phase *p)
{
    p->acq = malloc(2 * (size_t)p->N * sizeof *p->acq);
    p->fin = fftw_malloc(sizeof(fftw_complex) * (size_t)p->NF);
    p->fout = fftw_malloc(sizeof(fftw_complex) * (size_t)p->NF);
    p->hu_buf = calloc((size_t)p->hu_P, sizeof *p->hu_buf);
    if (!p->acq || !p->fin || !p->fout || !p->hu_buf)
        return -1;
    torsio_fftw_lock();
    p->plan = fftw_plan_dft_1d(p->NF, p->fin, p->fout, FFTW_FORWARD, FFTW_ESTIMATE);
    torsio_fftw_unlock();
    return p->plan ? 0 : -1;
}

void torsio_phase_destroy(torsio_phase *p)
{
    if (!p)
        return;
    if (p->plan) {
        torsio_fftw_lock();
        fftw_destroy_plan(p->plan);
        torsio_fftw_unlock();
    }
    if (p->fin)
        fftw_free(p->fin);
    if (p->fout)
        fftw_free(p->fout);
    free(p->acq);
    free(p->hu_buf);
    free(p);
}

static void harm_reset(torsio_phase *p)
{
    p->hm_on = 0;
    p->tx_r = p->tx_i = p->tv_r = p->tv_i = 0.0;
    p->hm_ms = 0.0;
    p->hm_hold = 0;
    p->hm_t = 0;
    p->hs_on = 0;
    p->hs_d = 0.0;
    for (int h = 0; h < N_MULT; h++) {
        p->hv_r[h] = 1.0;
        p->hv_i[h] = 0.0;
    }
    for (int h = 0; h < N_HARM; h++)
        p->hr[h] = p->hi[h] = p->hn[h] = 0.0;
}

/* The pick-up canceller's ratio d (1c) from its means, once they have moved since it was last
 * divided out (hum_step). */
static void hum_ratio(torsio_phase *p)
{
    if (p->hu_dnew) {
        p->hu_dr = p->hu_er / p->hu_rr;
        p->hu_di = p->hu_ei / p->hu_rr;
        p->hu_dnew = 0;
    }
}

/* The periodic mean's weight and noise share over its k-th period (1c): a running mean over the
 * periods up to HUM_TAU_S, exponential afterwards. */
static void hum_weights(torsio_phase *p, double k)
{
    p->hu_k = k;
    p->hu_run = k * HUM_PERIOD_S < HUM_TAU_S;
    p->hu_w = p->hu_run ? 1.0 / k : HUM_PERIOD_S / HUM_TAU_S;
    p->hu_wn = p->hu_run ? p->hu_w : p->hu_w / (2.0 - p->hu_w);
}

void torsio_phase_reset(torsio_phase *p)
{
    if (!p)
        return;
    p->frames = p->gap_frames = p->unlocked = p->acquisitions = 0;
    p->fr_mod = 0;
    p->held_frames = p->repaired = 0;
    for (int k = 0; k < 3; k++) {
        p->railed[k] = 0;
        p->x_prev[k] = NAN;
        p->x_hi[k] = p->x_lo[k] = 0.0f;
        p->rail_run[k] = 0;
        p->rail_rot[k] = 0.0;
        p->q_step[k] = INFINITY;
        p->hit_hi[k] = p->hit_lo[k] = 0;
        p->rail_hi[k] = p->rail_lo[k] = NAN;
    }
    p->held_rot = 0.0;
    p->st_rot[0] = p->st_rot[1] = p->st_rot[2] = 0.0;
    p->st_run[0] = p->st_run[1] = p->st_run[2] = 0;
    p->ml_al = p->ml_be = 0.0;
    p->stuck = 0;
    for (int k = 0; k < 10; k++)
        p->zm[k] = 0.0;
    p->zp[0] = p->zp[1] = p->zp[2] = 0.0;
    p->zp_ok = 0;
    p->hu_r = p->hu_er = p->hu_ei = p->hu_rr = p->hu_n = p->hu_dr = p->hu_di = 0.0;
    p->hu_nf = p->hu_nr = p->hu_nn = 0.0;
    p->hu_g = 0.0;
    p->zs_n = 0;
    p->hu_ms = p->hu_msn = 0.0;
    p->hu_skip = 0;
    p->hu_i = 0;
    p->hu_cn = 0.0;
    p->hu_dnew = 0;
    p->hu_cr = 0;
    p->sk_n = 0;
    hum_weights(p, 1.0);
    for (int64_t k = 0; k < p->hu_P; k++)
        p->hu_buf[k] = 0.0f;
    p->locked = 0;
    p->fp_ok = 0;
    p->nacq = 0;
    p->gap_run = 0;
    p->dir = 1.0;
    p->lsign = p->cfg.braking ? -1.0 : 1.0;
    p->mag_ok = 1;
    p->theta = p->omega = p->err_lp = p->err_f1 = p->err_f2 = p->e_prev = 0.0;
    p->e_out = 0;
    p->o_re = p->o_im = p->k_re = p->k_im = 0.0;
    p->kinv = 1.0;
    p->cal_t = 0.0;
    p->cal_revs = 0;
    p->lk_revs = 0.0;
    p->rv_on = 0;
    p->ch_n = 0;
    harm_reset(p);
    p->id_cur = p->cfg.id0_A;
    p->fw_q = 0.0;
    p->fw_n = 0;
    p->fill_on = 0;
    p->fl1[0] = p->fl1[1] = p->fl2[0] = p->fl2[1] = 0.0;
}

torsio_phase *torsio_phase_create(const torsio_phase_config *cfg, int *err)
{
    int e = cfg ? validate(cfg) : TORSIO_PHASE_ERR_NULL;
    torsio_phase *p = NULL;
    if (!e) {
        p = calloc(1, sizeof *p);
        if (!p)
            e = TORSIO_PHASE_ERR_NOMEM;
    }
    if (!e) {
        p->cfg = *cfg;
        p->have_drv = cfg->drive != NULL;
        if (cfg->drive)
            p->drv = *cfg->drive;
        p->cfg.drive = NULL; /* the copy is used */
        double fs = cfg->sample_rate, wn = 2.0 * M_PI * cfg->pll_hz;
        p->kp = 2.0 * wn; /* damping 1 */
        p->inv_fs = 1.0 / fs;
        p->ki = wn * wn;
        p->ki_fs = p->ki / fs;
        p->c_slow = 1.0 - exp(-2.0 * M_PI * cfg->slow_hz / fs);
        p->c_zs = 1.0 - exp(-1.0 / (ZS_TAU_S * fs));
        p->c_hs = 1.0 - exp(-2.0 * M_PI * HARM_FRAME_HZ / fs);
        p->hs_a = 1.0 - p->c_hs;
        p->hs_b = p->hs_a * p->kp / fs;
        /* two equal one-pole stages with a -3 dB corner at frame_hz: each at frame_hz / 0.644 */
        p->c_frame = 1.0 - exp(-2.0 * M_PI * cfg->frame_hz / 0.6436 / fs);
        p->min_load = cfg->min_load_deg * M_PI / 180.0;
        p->cal_tau = cfg->cal_tau_s * fs;
        p->hm_tau = cfg->harm_tau_s * fs;
        p->hm_itau = p->hm_tau > 0.0 ? 1.0 / p->hm_tau : 0.0;
        double wt = 2.0 * M_PI * HARM_DC / fs;
        p->hm_a = 2.0 * wt; /* damping 1 */
        p->hm_b = wt * wt;
        p->c_ms = 1.0 - exp(-1.0 / (HARM_MS_S * fs));
        p->hm_hold_n = (int64_t)(HARM_HOLD_S * fs);
        p->hu_on = cfg->n_phases == 3 && p->cal_tau > 0.0 && p->hm_tau > 0.0;
        p->hu_tau = HUM_TAU_S * fs;
        p->hu_wtau = 1.0 / p->hu_tau;
        p->stuck_n = (int64_t)(STUCK_S * fs);
        if (p->stuck_n < 2)
            p->stuck_n = 2;
        p->hu_settle = HUM_SETTLE_S * fs;
        p->hu_wait = (int64_t)(HUM_WAIT_S * fs);
        p->hu_P = (int64_t)(HUM_PERIOD_S * fs + 0.5);
        if (p->hu_P < 1)
            p->hu_P = 1;
        /* 0b: phase k was sampled u = k skew_s fs frames after the first; its value then is
         * the quadratic through its values 0, 1, 2 frames back taken u frames back (Lagrange:
         * an error of u (1 - u) (2 - u) / 6 (2 pi f / fs)^3 of a sine at f, 0.1 % at f1 200 Hz,
         * 4 kHz, against the skew's own 2 pi f u / fs, 10 % of the phase there for u = 2/3) */
        p->sk_on = cfg->skew_s > 0.0;
        for (int k = 0; k < 3; k++) {
            double u = k * cfg->skew_s * fs;
            p->sk_u[k] = u;
            p->sk_w[k][0] = (1.0 - u) * (2.0 - u) / 2.0;
            p->sk_w[k][1] = u * (2.0 - u);
            p->sk_w[k][2] = -u * (1.0 - u) / 2.0;
        }
        p->c_fill = 1.0 - exp(-2.0 * M_PI * FILL_HZ / fs);
        p->fill_n = (int64_t)(FILL_S * fs);
        if (p->fill_n < 1)
            p->fill_n = 1;
        p->hm_step = (int64_t)(fs / 100.0);
        if (p->hm_step < 1)
            p->hm_step = 1;
        p->L = (int)(cfg->acquire_s * fs / N_SUB);
        if (p->L < 2)
            p->L = 2;
        p->N = p->L * N_SUB;
        p->NF = 1;
        while (p->NF < 2 * p->N)
            p->NF *= 2;
        if (alloc_buffers(p) != 0) {
            torsio_phase_destroy(p);
            p = NULL;
            e = TORSIO_PHASE_ERR_NOMEM;
        } else {
            torsio_phase_reset(p);
        }
    }
    if (err)
        *err = e;
    return p;
}

torsio_phase *torsio_phase_clone(const torsio_phase *src)
{
    if (!src)
        return NULL;
    torsio_phase *p = malloc(sizeof *p);
    if (!p)
        return NULL;
    *p = *src;
    p->acq = NULL;
    p->hu_buf = NULL;
    p->fin = p->fout = NULL;
    p->plan = NULL;
    if (alloc_buffers(p) != 0) {
        torsio_phase_destroy(p);
        return NULL;
    }
    memcpy(p->acq, src->acq, 2 * (size_t)p->N * sizeof *p->acq);
    memcpy(p->hu_buf, src->hu_buf, (size_t)p->hu_P * sizeof *p->hu_buf);
    return p;
}

int64_t torsio_phase_warmup(const torsio_phase *p) { return p ? p->N : 0; }

int torsio_phase_get_stats(const torsio_phase *p, torsio_phase_stats *out)
{
    if (!p || !out)
        return TORSIO_PHASE_ERR_NULL;
    out->frames = p->frames;
    out->gap_frames = p->gap_frames;
    out->held_frames = p->held_frames;
    for (int k = 0; k < 3; k++)
        out->clipped[k] = p->railed[k];
    out->repaired = p->repaired;
    out->stuck = p->stuck;
    out->pickup_rms_A = sqrt(p->hu_rr);
    out->pickup_noise_A = sqrt(p->hu_nn);
    out->pickup_on = p->hu_g;
    out->pickup_re = p->hu_dnew ? p->hu_er / p->hu_rr : p->hu_dr;
    out->pickup_im = p->hu_dnew ? p->hu_ei / p->hu_rr : p->hu_di;
    out->unlocked = p->unlocked;
    out->acquisitions = p->acquisitions;
    out->locked = p->locked;
    out->f1_hz = p->locked ? (p->omega + p->kp * p->err_lp) / (2.0 * M_PI) : NAN;
    out->offset_alpha_A = p->o_re;
    out->offset_beta_A = p->o_im;
    out->neg_seq_re = p->k_re;
    out->neg_seq_im = p->k_im;
    out->cal_revolutions = p->cal_revs;
    return 0;
}

/* The load angle the current vector leads the rotor flux by, for magnitude m [A]: acos(id0 / m)
 * under field orientation with i1d = id0, but never less than min_load_deg (where m is below
 * id0 / cos(min_load_deg) the split is assumed, not known: no clamp to the current vector). */
static double load_angle(const torsio_phase *p, double m)
{
    double r = m > 0.0 ? p->id_cur / m : 1.0;
    double a = r < 1.0 ? acos(r) : 0.0;
    return a > p->min_load ? a : p->min_load;
}

/* load_angle(p, m) and its derivative by m (0 where the floor holds): d acos(id0 / m) / dm =
 * r / (m sqrt(1 - r^2)), r = id0 / m */
static double load_angle_d(const torsio_phase *p, double m, double *dla)
{
    double r = m > 0.0 ? p->id_cur / m : 1.0;
    double a = r < 1.0 ? acos(r) : 0.0;
    if (a > p->min_load) {
        *dla = r / (m * sqrt(1.0 - r * r));
        return a;
    }
    *dla = 0.0;
    return p->min_load;
}

/* Solve the 3x3 system a x = b (Gaussian elimination with partial pivoting); -1 if singular. */
static int solve3(double a[3][3], double b[3], double x[3])
{
    for (int c = 0; c < 3; c++) {
        int piv = c;
        for (int r = c + 1; r < 3; r++)
            if (fabs(a[r][c]) > fabs(a[piv][c]))
                piv = r;
        if (!(fabs(a[piv][c]) > 1e-300))
            return -1;
        for (int k = 0; k < 3; k++) {
            double t = a[c][k];
            a[c][k] = a[piv][k];
            a[piv][k] = t;
        }
        double t = b[c];
        b[c] = b[piv];
        b[piv] = t;
        for (int r = c + 1; r < 3; r++) {
            double f = a[r][c] / a[c][c];
            for (int k = c; k < 3; k++)
                a[r][k] -= f * a[c][k];
            b[r] -= f * b[c];
        }
    }
    for (int r = 2; r >= 0; r--) {
        double s = b[r];
        for (int k = r + 1; k < 3; k++)
            s -= a[r][k] * x[k];
        x[r] = s / a[r][r];
    }
    return 0;
}

/* Analyse the full acquisition window; on success the loop starts locked at its end. */
static int acquire(torsio_phase *p)
{
    const int N = p->N, L = p->L, NF = p->NF;
    const double fs = p->cfg.sample_rate;
    /* 1. Coarse frequency and direction: the strongest bin of the Hann-windowed current vector. */
    double msum = 0.0;
    for (int k = 0; k < NF; k++) {
        double w = 0.0, al = 0.0, be = 0.0;
        if (k < N) {
            w = 0.5 - 0.5 * cos(2.0 * M_PI * (k + 0.5) / N);
            al = p->acq[2 * k];
            be = p->acq[2 * k + 1];
            msum += hypot(al, be);
        }
        p->fin[k][0] = w * al;
        p->fin[k][1] = w * be;
    }
    if (!(msum > 0.0))
        return -1;
    fftw_execute(p->plan);
    int kb = 0;
    double best = -1.0;
    for (int k = 0; k < NF; k++) {
        double v = p->fout[k][0] * p->fout[k][0] + p->fout[k][1] * p->fout[k][1];
        if (v > best) {
            best = v;
            kb = k;
        }
    }
    double ya = hypot(p->fout[(kb + NF - 1) % NF][0], p->fout[(kb + NF - 1) % NF][1]);
    double yb = hypot(p->fout[kb][0], p->fout[kb][1]);
    double yc = hypot(p->fout[(kb + 1) % NF][0], p->fout[(kb + 1) % NF][1]);
    double den = ya - 2.0 * yb + yc, delta = den < 0.0 ? 0.5 * (ya - yc) / den : 0.0;
    double kf = (kb < NF / 2 ? kb : kb - NF) + delta;
    double wc = 2.0 * M_PI * kf / NF; /* [rad/sample] */
    double dir = wc < 0.0 ? -1.0 : 1.0;

    /* 2. The flux-angle estimate demodulated by wc, summed per sub-block. */
    double zr[N_SUB], zi[N_SUB], tot_r = 0.0, tot_i = 0.0;
    for (int s = 0; s < N_SUB; s++) {
        double sr = 0.0, si = 0.0;
        for (int k = s * L; k < (s + 1) * L; k++) {
            double al = p->acq[2 * k], be = p->acq[2 * k + 1], m = hypot(al, be);
            if (!(m > 0.0))
                continue;
            double a = atan2(be, al) - dir * p->lsign * load_angle(p, m) - wc * k;
            sr += m * cos(a);
            si += m * sin(a);
        }
        zr[s] = sr;
        zi[s] = si;
        tot_r += sr;
        tot_i += si;
    }
    if (hypot(tot_r, tot_i) < COH_OK * msum)
        return -1; /* no steadily rotating current in this window */

    /* 3. Quadratic fit of the unwrapped sub-block phases against time from the window's end,
     * x in units of the window (well conditioned). */
    double ata[3][3] = {{0}}, atb[3] = {0}, x[3];
    double prev = 0.0;
    for (int s = 0; s < N_SUB; s++) {
        double ph = atan2(zi[s], zr[s]);
        if (s > 0)
            ph = prev + wrap_pi(ph - prev);
        prev = ph;
        double t = ((double)s * L + 0.5 * (L - 1) - (N - 1)) / N;
        double v[3] = {1.0, t, t * t};
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++)
                ata[i][j] += v[i] * v[j];
            atb[i] += v[i] * ph;
        }
    }
    if (solve3(ata, atb, x) != 0)
        return -1;
    double th_end = wc * (N - 1) + x[0];                  /* [rad] at the last frame */
    double w_end = (wc + x[1] / N) * fs;                  /* [rad/s] */
    double wdot = 2.0 * x[2] / ((double)N * N) * fs * fs; /* [rad/s^2] */
    double e_ss = wdot / p->ki;                           /* the loop's steady ramp error */
    /* A vector turning slower than ACQ_FMIN along the direction the spectrum gave tells no
     * direction: a machine magnetised at standstill (i1d alone, f1 = 0), the sensors' offsets
     * alone; locked there, the direction was a coin toss and a wrong one is kept for good
     * (the load angle then on the wrong side of the current: i1q and the harmonics wrong) */
    if (!(dir * w_end >= 2.0 * M_PI * ACQ_FMIN))
        return -2;

    p->dir = dir;
    p->omega = w_end - p->kp * e_ss;
    p->theta = wrap_pi(th_end + w_end / fs - e_ss);
    p->err_lp = p->err_f1 = p->err_f2 = e_ss;
    p->e_prev = e_ss;
    return 0;
}

/* Sensor calibration (torsio/phase.h, 1b). The current vector of a machine with balanced,
 * calibrated sensors traces a circle about the origin within a revolution (its magnitude, as a
 * function of its own angle, constant but for the torque's changes); an offset of the Clarke
 * vector shifts the circle, which puts the first harmonic Re(conj(o) e^{j angle}) into the
 * magnitude, and a gain mismatch squeezes it into an ellipse, the second harmonic
 * |c| Re(conj(kappa) e^{2 j angle}) (both to first order in o / |c| and kappa). Over each
 * revolution of the corrected vector c, with u' in [0, 2 pi] the angle traversed along the
 * rotation, the first and second Fourier coefficients M1, M2 of the magnitude are taken
 * (integrals exact for a magnitude constant over a sample step: a circle gives 0 at any sample
 * rate and any start). A magnitude that rises or falls (a torque ramp, a slip) has harmonics of
 * its own within one revolution, a sawtooth's; it is known from the means of the revolutions
 * before and after, A + B u' + C u'^2 through the three (in angle), and taken out of M1, M2
 * exactly (the inverter's 6 f1 lines, harmonics 6 and 12 of the magnitude, then leave the
 * estimates alone, as a trend fitted inside the revolution would not). The residual offset and
 * ratio are conj(X1), conj(X2) / A (rotated back to absolute angles); added to the correction
 * the revolution had, they are what it measured, and the estimates move towards that by
 * w = frames / min(frames so far, cal_tau): the running mean of every revolution up to cal_tau,
 * an exponential mean over cal_tau after it. Each revolution is used one revolution after its
 * end. */
static void cal_use(torsio_phase *p, double m_prev, double m_next)
{
    const double pi = M_PI, pi2 = pi * pi;
    const double m0 = p->pd_m, n = p->pd_n, d = p->pd_d;
    double B = (m0 - m_prev) / (2.0 * pi), C = (m_next - 2.0 * m0 + m_prev) / (8.0 * pi2);
    double A = m0 - B * pi - C * 4.0 * pi2 / 3.0;
    /* M1 = 2 pi j B + C (4 pi + 4 pi^2 j) + pi X1, M2 = pi j B + C (pi + 2 pi^2 j) + pi X2 */
    double x1r = (p->pd_a1r - 4.0 * pi * C) / pi,
           x1i = (p->pd_a1i - 2.0 * pi * B - 4.0 * pi2 * C) / pi;
    double x2r = (p->pd_a2r - pi * C) / pi, x2i = (p->pd_a2i - pi * B - 2.0 * pi2 * C) / pi;
    if (!(A > 0.0))
        return;
    /* back to absolute angles: Y = conj_d(X) e^{-j k th0}; the residual offset conj(Y1), ratio
     * conj(Y2) / A */
    double cs = cos(p->pd_th0), sn = sin(p->pd_th0), c2 = cs * cs - sn * sn, s2 = 2.0 * cs * sn;
    x1i *= d;
    x2i *= d;
    double y1r = x1r * cs + x1i * sn, y1i = x1i * cs - x1r * sn;
    double y2r = x2r * c2 + x2i * s2, y2i = x2i * c2 - x2r * s2;
    /* what the revolution measured: the correction it had plus what it left */
    double mor = p->pd_or + y1r, moi = p->pd_oi - y1i;
    double mkr = p->pd_kr + y2r / A, mki = p->pd_ki - y2i / A;
    if (!(mkr * mkr + mki * mki <= KAPPA_MAX * KAPPA_MAX))
        return;
    double t = fmin(p->cal_t + n, p->cal_tau), w = n / fmax(t, n);
    p->cal_t = t;
    p->o_re += w * (mor - p->o_re);
    p->o_im += w * (moi - p->o_im);
    p->k_re += w * (mkr - p->k_re);
    p->k_im += w * (mki - p->k_im);
    p->kinv = 1.0 / (1.0 - (p->k_re * p->k_re + p->k_im * p->k_im));
    p->cal_revs++;
}

/* A revolution traced to its end (d = +1 along increasing angle, -1 against): its coefficients
 * in its own frame; the one before it is used now that its successor's mean is known. */
static void cal_finish(torsio_phase *p, double d)
{
    const double pi = M_PI;
    double n = p->rv_n;
    p->rv_on = 0;
    int ok = n >= REV_MIN_N && n <= REV_MAX_S * p->cfg.sample_rate;
    /* to the measure |du| along the rotation: m0 = d S0; M1 = conj_d(e^{j th0} d S1), M2 the
     * same with e^{2 j th0} */
    double m0 = d * p->s0, m00 = d * p->s00;
    double cs = cos(p->rv_th0), sn = sin(p->rv_th0), c2 = cs * cs - sn * sn, s2 = 2.0 * cs * sn;
    double a1r = d * (cs * p->s1r - sn * p->s1i), a1i = cs * p->s1i + sn * p->s1r;
    double a2r = d * (c2 * p->s2r - s2 * p->s2i), a2i = c2 * p->s2i + s2 * p->s2r;
    double mean = m0 / (2.0 * pi);
    /* what the constant and the two harmonics leave of the magnitude (mean square) */
    double res =
        (m00 - m0 * mean - (a1r * a1r + a1i * a1i + a2r * a2r + a2i * a2i) / pi) / (2.0 * pi);
    ok = ok && mean > 0.0 && res <= RES_MAX * RES_MAX * mean * mean;
    if (!ok) {
        p->ch_n = 0;
        return;
    }
    double o_re = p->o_re, o_im = p->o_im, k_re = p->k_re, k_im = p->k_im; /* it had these */
    if (p->ch_n >= 2)
        cal_use(p, p->ch_prev, mean);
    p->pd_or = o_re;
    p->pd_oi = o_im;
    p->pd_kr = k_re;
    p->pd_ki = k_im;
    p->ch_prev = p->pd_m;
    p->pd_m = mean;
    p->pd_n = n;
    p->pd_d = d;
    p->pd_th0 = p->rv_th0;
    p->pd_a1r = a1r;
    p->pd_a1i = a1i;
    p->pd_a2r = a2r;
    p->pd_a2i = a2i;
    p->ch_n = p->ch_n < 2 ? p->ch_n + 1 : 2;
}

/* A frame the revolution leaves out (a glitch, a gap frame): bridged up to JUMP_SKIP in a row
 * (1 returned), else the revolution is dropped and the chain broken (0). */
static int cal_skip(torsio_phase *p)
{
    if (!p->rv_on)
        return 0;
    if (++p->rv_skip > JUMP_SKIP) {
        p->rv_on = 0;
        return 0;
    }
    p->rv_n += 1.0;
    return 1;
}

/* One corrected sample (magnitude m > 0, angle th, e^{-j th} = (er, ei)) into the revolution. */
static void cal_step(torsio_phase *p, double m, double th, double er, double ei)
{
    if (p->rv_on && (fabs(m - p->rv_m) > JUMP_REL * (m > p->rv_m ? m : p->rv_m) ||
                     fabs(wrap_pi(th - p->rv_th)) > JUMP_RAD)) {
        if (cal_skip(p))
            return; /* bridged: the next step spans it */
    }
    if (!p->rv_on) {
        p->rv_on = 1;
        p->rv_th0 = th;
        p->rv_u = p->rv_n = 0.0;
        p->s0 = p->s1r = p->s1i = p->s2r = p->s2i = p->s00 = 0.0;
        p->ch_n = 0; /* not contiguous with a revolution before */
        p->rv_skip = 0;
    } else {
        p->rv_skip = 0;
        double du = wrap_pi(th - p->rv_th), u1 = p->rv_u + du, lam = 1.0;
        double mb = m, ebr = er, ebi = ei;
        int done = fabs(u1) >= 2.0 * M_PI;
        if (done) {
            /* the revolution ends inside this step: at u = +-2 pi, angle th0, magnitude
             * interpolated */
            lam = (2.0 * M_PI - fabs(p->rv_u)) / fabs(du);
            u1 = u1 > 0.0 ? 2.0 * M_PI : -2.0 * M_PI;
            mb = p->rv_m + lam * (m - p->rv_m);
            ebr = cos(p->rv_th0);
            ebi = -sin(p->rv_th0);
        }
        /* over the step the magnitude is its mean mm, the angle moves linearly: the integrals
         * of e^{-ju} and e^{-2ju} are exact differences */
        double mm = 0.5 * (p->rv_m + mb), h = u1 - p->rv_u;
        double dr = ebr - p->rv_er, di = ebi - p->rv_ei;
        double qr = ebr * ebr - ebi * ebi - (p->rv_er * p->rv_er - p->rv_ei * p->rv_ei);
        double qi = 2.0 * ebr * ebi - 2.0 * p->rv_er * p->rv_ei;
        p->s0 += mm * h;
        p->s1r -= mm * di; /* mm j (eb - ea) */
        p->s1i += mm * dr;
        p->s2r -= 0.5 * mm * qi;
        p->s2i += 0.5 * mm * qr;
        p->s00 += 0.5 * (p->rv_m * p->rv_m + mb * mb) * h;
        p->rv_n += lam;
        p->rv_u = u1;
        if (done) {
            double th0 = p->rv_th0, n_rest = 1.0 - lam;
            cal_finish(p, u1 > 0.0 ? 1.0 : -1.0);
            /* the next revolution starts at the interpolated point */
            p->rv_on = 1;
            p->rv_th0 = th0;
            p->rv_u = p->rv_n = 0.0;
            p->s0 = p->s1r = p->s1i = p->s2r = p->s2i = p->s00 = 0.0;
            p->rv_m = mb;
            p->rv_er = ebr;
            p->rv_ei = ebi;
            p->rv_th = th0;
            cal_step(p, m, th, er, ei);
            p->rv_n += n_rest - 1.0; /* the step's rest, not a whole frame */
            return;
        }
        if (p->rv_n > REV_MAX_S * p->cfg.sample_rate)
            p->rv_on = 0; /* too slow to be a revolution: start again */
    }
    p->rv_m = m;
    p->rv_th = th;
    p->rv_er = er;
    p->rv_ei = ei;
}

/* Inverter harmonics (torsio/phase.h, 5b). z = (zr, zi): i1d + j i1q along the rotation, (cr, sr)
 * = e^{j psi}, psi the frame's angle along the rotation, f1 [Hz]. Dead time and the like put
 * space-vector harmonics of the orders 6 m -+ 1 into the stator currents, locked to the
 * fundamental's angle: in the frame they are phasors at the orders -+6 m of psi, constant while
 * the drive's state is. The dq current's slow part is followed by a type-2 tracker (alpha-beta,
 * critically damped at HARM_DC: a ramp is followed without lag, so a torque ramp leaves nothing
 * in its residual); each order's phasor is the mean of that residual demodulated by
 * e^{-j k psi} and divided by the tracker's residual response at k f1 (a running mean up to
 * harm_tau, an exponential one after); the sum of phasor x e^{j k psi} is taken out of z.
 * Content at another frequency f leaves about 1 / (2 pi |f - k f1| harm_tau) of itself in a
 * phasor. */
static void harm_resp(torsio_phase *p, double f1)
{
    /* the residual r = z - prediction of the alpha-beta tracker: R / Z = (1 - q)^2 / (1 - (2 -
     * a - b) q + (1 - a) q^2), q = e^{-j w}; its inverse at w = 2 pi 6 m f1 / fs */
    const double a = p->hm_a, b = p->hm_b;
    for (int h = 0; h < N_MULT; h++) {
        double w = 2.0 * M_PI * 6.0 * (h + 1) * f1 / p->cfg.sample_rate;
        double qr = cos(w), qi = -sin(w), q2r = qr * qr - qi * qi, q2i = 2.0 * qr * qi;
        double nr = 1.0 - 2.0 * qr + q2r, ni = -2.0 * qi + q2i;
        double dr = 1.0 - (2.0 - a - b) * qr + (1.0 - a) * q2r,
               di = -(2.0 - a - b) * qi + (1.0 - a) * q2i;
        double nn = nr * nr + ni * ni;
        if (!(nn > 0.0)) {
            p->hv_r[h] = 1.0;
            p->hv_i[h] = 0.0;
            continue;
        }
        p->hv_r[h] = (dr * nr + di * ni) / nn; /* d / n */
        p->hv_i[h] = (di * nr - dr * ni) / nn;
    }
}

static void harm_step(torsio_phase *p, double zr, double zi, double cr, double sr, double f1,
                      double *out_r, double *out_i)
{
    /* The response at the frequency along the frame (mirrored for dir < 0): dir f1, signed. It
     * is |f1| but when the rotation turned after the acquisition: a braking start from
     * standstill locks on the slip's backward turn (dir -1) and then turns forward; |f1| there
     * took the conjugate response and left 0.6-0.9 A of the 6 f1 line in i1q for seconds. */
    if (!p->hm_on) {
        p->tx_r = zr;
        p->tx_i = zi;
        p->tv_r = p->tv_i = 0.0;
        p->hm_on = 1;
        harm_resp(p, p->dir * f1);
    } else if (p->fr_mod == 0) {
        harm_resp(p, p->dir * f1);
    }
    double pr = p->tx_r + p->tv_r, pi = p->tx_i + p->tv_i;
    double rr = zr - pr, ri = zi - pi;
    p->tx_r = pr + p->hm_a * rr;
    p->tx_i = pi + p->hm_a * ri;
    p->tv_r += p->hm_b * rr;
    p->tv_i += p->hm_b * ri;
    /* e^{j 6 m psi}, m = 1 .. 4 */
    double c2 = cr * cr - sr * sr, s2 = 2.0 * cr * sr;
    double c3 = c2 * cr - s2 * sr, s3 = c2 * sr + s2 * cr;
    double ec[N_MULT], es[N_MULT];
    ec[0] = c3 * c3 - s3 * s3;
    es[0] = 2.0 * c3 * s3;
    for (int m = 1; m < N_MULT; m++) {
        ec[m] = ec[m - 1] * ec[0] - es[m - 1] * es[0];
        es[m] = ec[m - 1] * es[0] + es[m - 1] * ec[0];
    }
    /* the phasors as they are: what is subtracted now */
    double af1 = fabs(f1), sub_r = 0.0, sub_i = 0.0;
    int on[N_MULT];
    for (int m = 0; m < N_MULT; m++) {
        double fk = 6.0 * (m + 1) * af1;
        on[m] = fk >= HARM_FMIN && fk <= HARM_FMAX;
        for (int sgn = 0; sgn < 2; sgn++) {
            int h = 2 * m + sgn;
            if (!on[m]) {
                p->hr[h] = p->hi[h] = p->hn[h] = 0.0;
                continue;
            }
            if (p->hn[h] * 6.0 * af1 < HARM_SETTLE * p->cfg.sample_rate)
                continue; /* too short a mean to tell the orders apart yet */
            double kc = ec[m], ks = sgn ? -es[m] : es[m];
            sub_r += p->hr[h] * kc - p->hi[h] * ks;
            sub_i += p->hr[h] * ks + p->hi[h] * kc;
        }
    }
    *out_r = sub_r;
    *out_i = sub_i;
    /* The gate: what the tracker and the phasors leave, against its own mean square. */
    double er = rr - sub_r, ei = ri - sub_i, e2 = er * er + ei * ei;
    double g2 = HARM_GATE_K * HARM_GATE_K * p->hm_ms;
    if (g2 < HARM_GATE * HARM_GATE)
        g2 = HARM_GATE * HARM_GATE;
    if (e2 > g2 && p->hm_t >= p->hm_hold_n) {
        p->hm_hold = p->hm_hold_n;
        return;
    }
    p->hm_t++; /* the first HARM_HOLD_S learn the mean square ungated */
    p->hm_ms += p->c_ms * (e2 - p->hm_ms);
    if (p->hm_hold > 0) {
        p->hm_hold--;
        return;
    }
    for (int m = 0; m < N_MULT; m++) {
        if (!on[m])
            continue;
        /* both orders of a multiple have run as long (hn): one reciprocal of the mean's weight */
        double n = p->hn[2 * m] + 1.0, w = HARM_MEM * n;
        w = w < 1.0 ? 1.0 : w < p->hm_tau ? w : p->hm_tau;
        const double iw = w == p->hm_tau ? p->hm_itau : 1.0 / w;
        for (int sgn = 0; sgn < 2; sgn++) {
            int h = 2 * m + sgn;
            /* e^{j k psi}, k = +6 (m + 1) (sgn 0) or -6 (m + 1) (sgn 1); the inverse response
             * at -k f1 is the conjugate of that at +k f1; y = r e^{-j k psi} / R(k f1) */
            double kc = ec[m], ks = sgn ? -es[m] : es[m];
            double vr = p->hv_r[m], vi = sgn ? -p->hv_i[m] : p->hv_i[m];
            double yr0 = rr * kc + ri * ks, yi0 = ri * kc - rr * ks;
            double yr = yr0 * vr - yi0 * vi, yi = yr0 * vi + yi0 * vr;
            p->hn[h] = n;
            p->hr[h] += (yr - p->hr[h]) * iw;
            p->hi[h] += (yi - p->hi[h]) * iw;
        }
    }
}

/* The stator frequency given out with a locked frame: f1 once the output's k f1 lines are the
 * calibrated ones (CAL_F1_REVS, CAL_F1_WAIT), NaN before. */
static float f1_out(torsio_phase *p, double f1)
{
    if (p->cal_tau > 0.0 && p->cal_revs < CAL_F1_REVS && p->lk_revs < CAL_F1_WAIT)
        return NAN;
    return (float)f1;
}

static void coast(torsio_phase *p)
{
    p->fp_ok = 0; /* the next frame's e^{j fp} from its angle */
    p->theta = wrap_pi(p->theta + (p->omega + p->kp * p->err_lp) / p->cfg.sample_rate);
    /* the harmonics' frame coasts with it (hs_d unchanged) */
}

/* x is a float recording's value, not a converter's step count (RAIL_FLOAT): a quantised
 * channel's values differ from each other by whole multiples of its step q (to float rounding),
 * here from x0, the frame before. Differences, not the values: a logger that takes a calibrated
 * offset off the converter's counts (or adds the sensor's) records n q + o, still quantised
 * (round 16: with o = 0.25 A on 1 A steps the values were not multiples of q, the channel read as
 * float, and the peak met again by chance, not in a row, was taken for the range: 13-56 samples
 * "clipped" and rebuilt on the simulator's 12-bit currents). */
static int float_value(float q, float x, float x0)
{
    if (!(q > 0.0f) || isinf(q))
        return 0; /* no step seen yet: no decision */
    if (fabs((double)x) / (double)q * RAIL_FLOAT > 1.0)
        return 1;
    double r = fabs((double)x - (double)x0) / (double)q;
    return fabs(r - rint(r)) > 0.01;
}

/* The zero-sequence plane z = o + u alpha + v beta of the unclipped frames (0a, 1c): the least
 * squares fit of the means in zm. */
static void zs_plane(const torsio_phase *p, double *po, double *pu, double *pv)
{
    const double *m = p->zm;
    /* normal equations of the fit, in means: [1 a b; a aa ab; b ab bb] (o u v) = (z za zb) */
    double a11 = m[0], a12 = m[1], a13 = m[2], a22 = m[3], a23 = m[4], a33 = m[5];
    double det = a11 * (a22 * a33 - a23 * a23) - a12 * (a12 * a33 - a23 * a13) +
                 a13 * (a12 * a23 - a22 * a13);
    double o = m[6], u = 0.0, v = 0.0;
    /* a fit only once the current has turned through enough of a revolution to tell the
     * three apart (the determinant is the spread of the current vector, |i|^4 / 4 for a
     * circle: 1e-6 of that is about 1/30 of a revolution) */
    double sp = (a22 + a33) * (a22 + a33);
    if (m[0] > 0.0 && det > 1e-6 * sp * a11 && sp > 0.0) {
        double b1 = m[6], b2 = m[7], b3 = m[8];
        o = (b1 * (a22 * a33 - a23 * a23) - a12 * (b2 * a33 - a23 * b3) +
             a13 * (b2 * a23 - a22 * b3)) /
            det;
        u = (a11 * (b2 * a33 - a23 * b3) - b1 * (a12 * a33 - a23 * a13) +
             a13 * (a12 * b3 - b2 * a13)) /
            det;
        v = (a11 * (a22 * b3 - b2 * a23) - a12 * (a12 * b3 - b2 * a13) +
             b1 * (a12 * a23 - a22 * a13)) /
            det;
    } else if (m[0] > 0.0) {
        o = m[6] / m[0];
    }
    *po = o;
    *pu = u;
    *pv = v;
}

/* Rebuild phase k of a frame (three phases, the others unclipped) on the zero-sequence plane z =
 * o + u alpha + v beta of the unclipped frames (0a): z, alpha and beta are linear in x_k. */
static void zs_repair(const torsio_phase *p, float *x, int k)
{
    double o, u, v;
    zs_plane(p, &o, &u, &v);
    static const double da[3] = {2.0 / 3.0, -1.0 / 3.0, -1.0 / 3.0};
    static const double db[3] = {0.0, 0.5773502691896258, -0.5773502691896258};
    double so = 0.0, ao = 0.0, bo = 0.0;
    for (int j = 0; j < 3; j++) {
        if (j == k)
            continue;
        so += x[j];
        ao += da[j] * x[j];
        bo += db[j] * x[j];
    }
    /* x_k + so = o + u (ao + da_k x_k) + v (bo + db_k x_k) */
    double den = 1.0 - u * da[k] - v * db[k];
    if (fabs(den) < 0.5)
        den = 1.0; /* |u|, |v| are gain errors (< 0.1): never so large for working sensors */
    x[k] = (float)((o + u * ao + v * bo - so) / den);
}

/* The pick-up canceller's estimate (1c): (er, ei) is what the tracker of the dq current and the
 * harmonics leave of this frame, in the harmonics' frame (e^{j psi} = cr + j sr, sr signed along
 * the rotation), p->hu_r the frame's zero-sequence residual r. The residual has no fundamental (the
 * tracker follows it), so the pick-up's d r, put back where it was subtracted, is the only part of
 * it that moves with r but for the blind spots: a content of the current at the pick-up's
 * frequency (f1 within about HARM_DC of it: the tracker takes half the pick-up into its slow
 * part; an oscillation at f1 -+ the pick-up's frequency), which a mean over HUM_TAU_S dilutes.
 * The ratio d = E[e r] / E[r^2]: a running mean up to HUM_TAU_S, exponential afterwards; frames
 * the harmonics' gate holds (transients: content at every frequency) are left out. */
static void hum_step(torsio_phase *p, double er, double ei, double cr, double sr)
{
    const double r = p->hu_r;
    /* back to the stator frame: alpha = er cos psi - ei sr, beta = dir (er sr + ei cos psi) */
    double ea = er * cr - ei * sr, eb = p->dir * (er * sr + ei * cr);
    if (p->hu_g > 0.0) { /* (0 otherwise: nothing was subtracted) */
        hum_ratio(p);
        ea += p->hu_g * p->hu_dr * r;
        eb += p->hu_g * p->hu_di * r;
    }
    double n = p->hu_n + 1.0, w = n < p->hu_tau ? 1.0 / n : p->hu_wtau;
    p->hu_n = n;
    double rr = p->hu_rr + (r * r - p->hu_rr) * w;
    if (!(rr > 1e-6))
        hum_ratio(p); /* a pick-up under 1 mA rms is none (a recording of exact currents): d
                         stays at the last means' */
    p->hu_er += (ea * r - p->hu_er) * w;
    p->hu_ei += (eb * r - p->hu_ei) * w;
    p->hu_rr = rr;
    p->hu_nn += (p->hu_nr - p->hu_nn) * w;
    p->hu_dnew = rr > 1e-6;
}

int torsio_phase_process(torsio_phase *p, const float *abc, size_t n, float *dq, float *f1_hz)
{
    if (!p || (n > 0 && (!abc || !dq)))
        return TORSIO_PHASE_ERR_NULL;
    const int np = p->cfg.n_phases;
    const double fs = p->cfg.sample_rate, range = p->cfg.range_A;
    for (size_t j = 0; j < n; j++) {
        const float *x = abc + j * (size_t)np;
        float *o = dq + 2 * j;
        p->frames++;
        p->fr_mod = p->fr_mod + 1 < p->hm_step ? p->fr_mod + 1 : 0; /* frames % hm_step */
        const int64_t hu_i = p->hu_i; /* frames % hu_P, the periodic mean's place */
        p->hu_i = hu_i + 1 < p->hu_P ? hu_i + 1 : 0;
        if (p->fr_mod == 0 && p->fw_n > 0) {
            /* every 10 ms, the i1d the drive's field weakening sets at the loop's f1 and the
             * output's mean i1q over the last 10 ms (fw_id_at_f1: its rated psi2_ref / Lh below
             * the onset); the i1q it gives back moves the load angle toward the true one, and the
             * next mean with it (a fixed point: on lead/ctl13 eval tune the law fed the
             * transform's own f1 and i1q matched the controller's i1d to 6 A rms in field
             * weakening, where id0 was 116 A off) */
            double f1 = fabs(p->omega + p->kp * p->err_lp) * (0.5 / M_PI);
            double id = torsio_drive_fw_id_at_f1(&p->drv, f1, p->fw_q / (double)p->fw_n, NULL);
            if (id > 0.0) /* NaN (no law for these figures): the last holds; never over id0 */
                p->id_cur = id < p->cfg.id0_A ? id : p->cfg.id0_A;
            p->fw_q = 0.0;
            p->fw_n = 0;
        }
        /* 0a. What the recorder did to the currents. A frame equal to the one before in every
         * channel while the current vector turned by more than HOLD_RAD is a held sample (a
         * dropout filled with the last value): a gap. A phase repeated RAIL_RUN frames at the
         * largest (smallest) value its channel has had is clipped at the converter's range;
         * with three phases it is rebuilt from the other two, whose sum with it is the zero
         * sequence (the sensors' offsets: the machine's currents sum to zero). */
        float xr[3];
        int bad = 0, same = 1, nrail = 0, krail = -1, inside = 1;
        for (int k = 0; k < np; k++) {
            /* strictly between the channel's extremes so far (finite and in range then: they
             * are values that were): no run at an extreme, no clip (a range found is one) */
            inside &= (x[k] < p->x_hi[k]) & (x[k] > p->x_lo[k]);
            same &= x[k] == p->x_prev[k];
        }
        if (inside) {
            /* the common frame: only each channel's smallest step to follow */
            for (int k = 0; k < np; k++) {
                float dx = fabsf(x[k] - p->x_prev[k]);
                p->q_step[k] = ((dx > 0.0f) & (dx < p->q_step[k])) ? dx : p->q_step[k];
                p->rail_run[k] = 0;
                p->rail_rot[k] = 0.0;
            }
        } else {
            for (int k = 0; k < np; k++)
                if (!(fabsf(x[k]) <= range)) /* NaN too */
                    bad = 1;
        }
        /* the loop's turn over this frame [rad] (0 before it has locked: no held sample and no
         * clip is found then) */
        const double turn = p->locked ? fabs(p->omega + p->kp * p->err_lp) * p->inv_fs : 0.0;
        for (int k = 0; k < np && !inside && !bad; k++) {
            int ext = x[k] >= p->x_hi[k] || x[k] <= p->x_lo[k];
            int again_hi = x[k] == p->x_hi[k], again_lo = x[k] == p->x_lo[k];
            if (x[k] > p->x_hi[k]) {
                p->x_hi[k] = x[k];
                p->rail_hi[k] = NAN; /* a larger value: what looked like the range was not */
                p->hit_hi[k] = 0;
            }
            if (x[k] < p->x_lo[k]) {
                p->x_lo[k] = x[k];
                p->rail_lo[k] = NAN;
                p->hit_lo[k] = 0;
            }
            if ((again_hi | again_lo) && p->locked && x[k] != 0.0f &&
                float_value(p->q_step[k], x[k], p->x_prev[k])) {
                if (again_hi && ++p->hit_hi[k] >= RAIL_RUN)
                    p->rail_hi[k] = x[k];
                if (again_lo && ++p->hit_lo[k] >= RAIL_RUN)
                    p->rail_lo[k] = x[k];
            }
            float dx = fabsf(x[k] - p->x_prev[k]);
            if (dx > 0.0f && dx < p->q_step[k])
                p->q_step[k] = dx;
            if (ext && x[k] == p->x_prev[k] && x[k] != 0.0f) {
                p->rail_run[k]++;
                p->rail_rot[k] += turn;
            } else {
                p->rail_run[k] = 0;
                p->rail_rot[k] = 0.0;
            }
            if (p->rail_run[k] >= RAIL_RUN &&
                p->rail_rot[k] > RAIL_Q * 2.0 * sqrt(2.0 * p->q_step[k] / fabsf(x[k]))) {
                if (x[k] > 0.0f)
                    p->rail_hi[k] = x[k];
                else
                    p->rail_lo[k] = x[k];
            }
            /* once the range is known, a sample at it is clipped from its first frame on */
            if (x[k] == p->rail_hi[k] || x[k] == p->rail_lo[k]) {
                nrail++;
                krail = k;
                p->railed[k]++;
            }
        }
        if (!bad) {
            if (same && p->locked && (x[0] != 0.0f || x[1] != 0.0f)) {
                p->held_rot += turn;
                if (p->held_rot > HOLD_RAD) {
                    bad = 1;
                    p->held_frames++;
                }
            } else {
                p->held_rot = 0.0;
            }
        }
        if (!bad && np == 3) {
            /* A phase stuck at one value while the others move (a sensor's lead off: it reads
             * 0; a logger's channel frozen at its last value). A live sine of amplitude A (|i|,
             * the last frame's) passes a value within A / 2 of zero at a slope of at least
             * A cos 30 deg a radian, so a quantised one (step q) stays there for at most
             * q / (A cos 30 deg) of a turn, taken as 2 q / A (a phase's own amplitude and offset
             * may differ from |i| by a few %); over RAIL_Q times that, and for STUCK_S at least
             * (ripple and noise make local extrema), the channel is no current and is rebuilt
             * like a clipped one (one at a time); the first STUCK_S of the run pass as recorded.
             * Nearer its peak the sine is flat and nothing is decided: a phase clipped there
             * below its largest value so far (a range the clip rule does not know) was found
             * stuck half a radian into each flat top, and the switch to the rebuilt value was a
             * step (slip false alarms on lead/ctl18 quiet tune clipped at 0.8 of the peak). */
            int nst = 0, kst = -1;
            for (int k = 0; k < 3; k++) {
                int rep = x[k] == p->x_prev[k];
                p->st_rot[k] = rep ? p->st_rot[k] + turn : 0.0;
                p->st_run[k] = rep ? p->st_run[k] + 1 : 0;
                if (same || p->st_run[k] < p->stuck_n)
                    continue;
                double q = p->q_step[k], a = sqrt(p->ml_al * p->ml_al + p->ml_be * p->ml_be);
                if (!(a > 0.0))
                    continue;
                if (fabs((double)x[k]) <= 0.5 * a && p->st_rot[k] > RAIL_Q * 2.0 * q / a) {
                    nst++;
                    kst = k;
                }
            }
            if (nst == 1 && nrail == 0) {
                nrail = 1;
                krail = kst;
                p->stuck++;
            }
        }
        for (int k = 0; k < np; k++)
            p->x_prev[k] = x[k];
        if (!bad && np == 3 && nrail == 1) {
            /* the machine's phase currents sum to zero; the sensors' offsets and gain errors
             * make the recorded sum z = o + u alpha + v beta (linear in the current: the gains'
             * share of each phase), fitted over the unclipped frames (below); a clipped phase
             * is the value that puts its frame on that plane */
            for (int k = 0; k < 3; k++)
                xr[k] = x[k];
            zs_repair(p, xr, krail);
            p->repaired++;
            x = xr;
        }
        if (bad) {
            cal_skip(p); /* a short gap is bridged, a longer one ends the revolution */
            p->sk_n = 0; /* no value across a gap to interpolate from */
            p->gap_frames++;
            p->gap_run++;
            o[0] = o[1] = NAN;
            if (f1_hz)
                f1_hz[j] = NAN;
            if (p->locked && p->fill_on && p->gap_run <= p->fill_n) {
                /* a short gap (FILL_S): the band-limited output of the last good frame, with the
                 * coasting loop's f1 */
                o[0] = (float)p->fl2[0];
                o[1] = (float)p->fl2[1];
                if (f1_hz)
                    f1_hz[j] = f1_out(p, (p->omega + p->kp * p->err_lp) * (0.5 / M_PI));
            }
            if (p->locked) {
                coast(p);
                if (p->gap_run > p->N) /* too long to coast: acquire again */
                    p->locked = 0;
            } else {
                p->nacq = 0; /* the window must be whole */
            }
            if (!p->locked)
                p->unlocked++;
            continue;
        }
        p->gap_run = 0;
        double ia = x[0], ib = x[1], al, be, skc = 0.0;
        if (p->sk_on) {
            /* 0b. One converter multiplexed over the phases took phase k k skew_s after the
             * first: its value at the first's instant, from its last three values (the first
             * frame after the start or a gap as recorded, the second on the line through two) */
            double xs[3] = {ia, ib, np == 3 ? (double)x[2] : 0.0};
            for (int k = 1; k < np; k++) {
                double v = xs[k], h1 = p->sk_h[0][k], h2 = p->sk_h[1][k];
                if (p->sk_n >= 2)
                    xs[k] = p->sk_w[k][0] * v + p->sk_w[k][1] * h1 + p->sk_w[k][2] * h2;
                else if (p->sk_n == 1)
                    xs[k] = v + p->sk_u[k] * (h1 - v);
                p->sk_h[1][k] = h1;
                p->sk_h[0][k] = v;
            }
            p->sk_n = p->sk_n < 2 ? p->sk_n + 1 : 2;
            ib = xs[1];
            skc = xs[2];
        }
        if (np == 3) {
            double ic = p->sk_on ? skc : x[2];
            al = (2.0 * ia - ib - ic) / 3.0;
            be = (ib - ic) / sqrt(3.0);
            const double z = ia + ib + ic;
            if (nrail == 0 && inside && p->locked) {
                p->zs_n++;
                /* the zero sequence's means over the unclipped frames (the plane's fit), locked
                 * ones only (round 18: while acquiring, torsio detect may still be finding an
                 * inverted phase, whose z = -2 ib, 1000 A, in the first 6 ms of ph_inv.csv put
                 * the plane off for seconds; no clip or stuck phase is found before the lock),
                 * and only frames whose every phase is strictly between its extremes so far
                 * (round 22: a phase at its largest or smallest value yet may sit at a range not
                 * yet known. Phase a clipped at 2/3 of its peak at crawl put its clipped frames
                 * of the first revolution, z some 300 A off, into the means before its range
                 * was found: o = 295 A at 0.1 s, still 4 A over the truth at 1.9 s with a gain
                 * term u = -0.007, the rebuilt phase 20-300 A off and i1q 14-157 A rms off the
                 * unclipped run (tests/detector/phase_record.c clipped_crawl; bench/stress
                 * x22_veh_clipa600 crawl: a false slip at 1 s). A phase at a new extreme is a
                 * few frames a revolution once the first has passed; within the first, most
                 * frames are left out and the plane is fitted over the rest) */
                double v[10] = {1.0, al, be, al * al, al * be, be * be, z, z * al, z * be, 0.0};
                const double c = p->c_zs;
                double *zm = p->zm;
                for (int k = 0; k < 10; k += 2) { /* in pairs: two lanes of a vector unit */
                    zm[k] += c * (v[k] - zm[k]);
                    zm[k + 1] += c * (v[k + 1] - zm[k + 1]);
                }
            }
            /* 1c. A pick-up in the sensors (mains hum in one phase's wiring): the machine's
             * currents sum to zero, so what z has beyond the sensors' plane is the pick-ups'
             * sum r; in the Clarke vector the same pick-ups are d r, d = (2/3) (w_a + w_b a +
             * w_c a^2) / (w_a + w_b + w_c) for pick-ups w_k h(t) of one waveform (2/3 along
             * phase a's axis for a's alone). d is the regression of the tracker's residual on r
             * (estimated in 5b's block); subtracted here, before everything else sees the
             * frame. A clipped frame is on the plane by its repair: r = 0. */
            if (p->hu_on) {
                if (p->fr_mod == 0 || !p->zp_ok) {
                    zs_plane(p, &p->zp[0], &p->zp[1], &p->zp[2]);
                    p->zp_ok = p->zm[0] > 0.0;
                }
                double r = 0.0;
                if (nrail == 0 && p->zp_ok && p->locked && p->zs_n >= p->hu_wait) {
                    /* its periodic mean (HUM_PERIOD_S): a running mean over the periods up to
                     * HUM_TAU_S, exponential afterwards, over locked frames only (while
                     * acquiring, torsio detect may still be finding an inverted phase), once the
                     * plane's fit has HUM_WAIT_S of them (its first estimates' error, at f1,
                     * would stay in the running mean for seconds) */
                    const double w = p->hu_w;
                    double raw = z - (p->zp[0] + p->zp[1] * al + p->zp[2] * be), r2 = raw * raw;
                    float *b = p->hu_buf + hu_i;
                    /* a glitch in one phase (2000 A in a frame: tests/detector/phase.c outliers)
                     * is all in z: a frame whose residual is over HARM_GATE_K rms of it (its
                     * mean square over HARM_MS_S, each frame's share capped there, so a pick-up
                     * that starts is followed within tens of ms) is left out of the means (in
                     * them, 2000 A moved i1q by 0.76 A in every period for seconds) */
                    double lim = HARM_GATE_K * HARM_GATE_K * p->hu_ms;
                    p->hu_msn += 1.0; /* a running mean over the first HARM_MS_S, ungated */
                    p->hu_skip = p->hu_msn * p->c_ms > 1.0 && r2 > lim;
                    double cm = p->hu_msn * p->c_ms > 1.0 ? p->c_ms : 1.0 / p->hu_msn;
                    p->hu_ms += cm * ((p->hu_skip ? lim : r2) - p->hu_ms);
                    if (!p->hu_skip) {
                        *b += (float)(w * (raw - *b));
                        p->hu_cn += 1.0;
                        p->hu_nf = p->hu_wn;
                        p->hu_nr = p->hu_nf * r2;
                        if (++p->hu_cr == p->hu_P) { /* a period more: k + 1 */
                            p->hu_cr = 0;
                            hum_weights(p, p->hu_k + 1.0);
                        }
                    }
                    r = *b;
                }
                p->hu_r = r;
                double g = 0.0;
                if (p->hu_n >= p->hu_settle && p->hu_rr > HUM_SIG0 * p->hu_nn) {
                    g = (p->hu_rr / p->hu_nn - HUM_SIG0) / (HUM_SIG1 - HUM_SIG0);
                    g = g < 1.0 ? g : 1.0;
                }
                p->hu_g = g;
                if (g > 0.0) {
                    /* d in the sensors' coordinates: the calibration below maps w to (w - kappa
                     * conj w) / (1 - |kappa|^2), whose inverse is c + kappa conj c */
                    hum_ratio(p);
                    double dr = p->hu_dr + (p->k_re * p->hu_dr + p->k_im * p->hu_di);
                    double di = p->hu_di + (p->k_im * p->hu_dr - p->k_re * p->hu_di);
                    al -= g * dr * r;
                    be -= g * di * r;
                }
            }
        } else {
            al = ia;
            be = (ia + 2.0 * ib) / sqrt(3.0);
        }
        double m, ang;
        p->ml_al = al; /* as measured (the stuck test's scale) */
        p->ml_be = be;
        if (p->cal_tau > 0.0) {
            /* the sensors' offset and gain mismatch out (1b): c = (w - kappa conj w) / (1 -
             * |kappa|^2), w = v - o */
            double wr = al - p->o_re, wi = be - p->o_im;
            al = p->kinv * (wr - (p->k_re * wr + p->k_im * wi));
            be = p->kinv * (wi - (p->k_im * wr - p->k_re * wi));
            m = sqrt(al * al + be * be); /* |al|, |be| <= range_A: no overflow (perf7) */
            ang = atan2(be, al);
            if (m > 0.0)
                cal_step(p, m, ang, al / m, -be / m);
            else
                p->rv_on = 0;
        } else {
            m = sqrt(al * al + be * be);
            ang = atan2(be, al);
        }
        if (!p->locked) {
            p->unlocked++;
            /* While the angle is acquired, i1d and i1q from the magnitude alone: under field
             * orientation with i1d = id0, i1q = sqrt(|i|^2 - id0^2) needs no angle (the load
             * angle's floor as in the loop). Only for a current of at least MAG_MIN id0 (a drive
             * at work), so that no current, or noise alone, stays a gap. */
            if (p->mag_ok && m > 0.0 && m >= MAG_MIN * p->cfg.id0_A) {
                double la = load_angle(p, m);
                o[0] = (float)(m * cos(la));
                o[1] = (float)(p->lsign * m * sin(la));
            } else {
                o[0] = o[1] = NAN;
            }
            if (f1_hz)
                f1_hz[j] = NAN;
            p->acq[2 * p->nacq] = al;
            p->acq[2 * p->nacq + 1] = be;
            if (++p->nacq == p->N) {
                p->nacq = 0;
                int r = acquire(p);
                if (r == 0) {
                    p->locked = 1;
                    p->fp_ok = 0;
                    p->fill_on = 0; /* a new lock: the band-limited output starts again */
                    harm_reset(p);  /* a new frame: the phasors start again */
                    p->acquisitions++;
                    p->mag_ok = 1;
                } else if (r == -2) {
                    /* a current, but turning too slowly to lock yet (standstill): i1q from
                     * its magnitude meanwhile, as before the first window */
                } else {
                    p->mag_ok = 0; /* no rotating current: the next windows are gaps */
                }
            }
            continue;
        }
        if (!(m > 0.0)) {
            /* no current vector: nothing to lock to, the loop coasts */
            coast(p);
            o[0] = o[1] = 0.0f;
            double f1 = (p->omega + p->kp * p->err_lp) / (2.0 * M_PI);
            if (p->lk_revs < CAL_F1_WAIT)
                p->lk_revs += fabs(f1) / fs;
            if (f1_hz)
                f1_hz[j] = f1_out(p, f1);
            continue;
        }
        /* The frame this frame will have, but for this frame's (small) update of the loop's
         * error filters: e^{j fp} is the one sincos of the frame (Park below rotates on by the
         * update). */
        double fp = p->theta + p->err_f2, cp, sp;
        if (p->fp_ok && p->fr_mod != 0 && fabs(p->fp_a) <= FP_SERIES) {
            /* the frame before's e^{j fp} turned by its step (FP_SERIES): one sincos a frame
             * less; from the angle every 10 ms, after a gap or an acquisition, for large steps */
            const double a = p->fp_a, a2 = a * a;
            double ca = 1.0 - a2 * (1.0 / 2) *
                                  (1.0 - a2 * (1.0 / 12) *
                                             (1.0 - a2 * (1.0 / 30) * (1.0 - a2 * (1.0 / 56))));
            double sa =
                a * (1.0 - a2 * (1.0 / 6) *
                               (1.0 - a2 * (1.0 / 20) *
                                          (1.0 - a2 * (1.0 / 42) * (1.0 - a2 * (1.0 / 72)))));
            double c = p->fp_c * ca - p->fp_s * sa, sn = p->fp_s * ca + p->fp_c * sa;
            double g = 1.5 - 0.5 * (c * c + sn * sn); /* back onto the unit circle (Newton) */
            cp = c * g;
            sp = sn * g;
        } else {
            cp = cos(fp);
            sp = sin(fp);
        }
        /* The load angle of the measured magnitude: it does not wait for the loop's angle (the
         * harmonics' correction below, which does, moves it along its slope). */
        double dla, la = load_angle_d(p, m, &dla), hs_d = 0.0;
        if (p->hm_tau > 0.0) {
            /* the inverter harmonics (5b) out of the stator vector, before the loop sees it; in
             * their own slow frame (HARM_FRAME_HZ), which the residue of a harmonic does not move:
             * in the loop's frame, which follows the angle up to frame_hz, the frame's swing at
             * 6 f1 (times |i|) hid part of a phasor's error from its own mean at low f1, so a
             * start from standstill left the 6 f1 line (over the limit) in i1q for seconds */
            double w1 = p->omega + p->kp * p->err_lp;
            /* its angle psi_h = fp + d: advanced by w1 / fs and pulled to fp by c_hs, kept as
             * the small difference d, whose sine and cosine a series gives (error d^6 / 720,
             * 1.4e-15 at HS_SERIES): e^{j psi_h} = e^{j fp} e^{j d} costs no sincos */
            if (!p->hs_on) {
                hs_d = 0.0;
                p->hs_on = 1;
            } else {
                hs_d = p->hs_d;
            }
            double hc, hsn;
            if (fabs(hs_d) <= HS_SERIES) {
                double d2 = hs_d * hs_d, cd = 1.0 - 0.5 * d2 * (1.0 - d2 * (1.0 / 12.0)),
                       sd = hs_d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0)));
                hc = cp * cd - sp * sd;
                hsn = sp * cd + cp * sd;
            } else {
                hc = cos(fp + hs_d);
                hsn = sin(fp + hs_d);
            }
            double zr = al * hc + be * hsn, zi = p->dir * (be * hc - al * hsn), hr, hi;
            /* the tracker's prediction of this frame (its value when it starts: no residual) */
            double pr0 = p->hm_on ? p->tx_r + p->tv_r : zr, pi0 = p->hm_on ? p->tx_i + p->tv_i : zi;
            harm_step(p, zr, zi, hc, p->dir * hsn, w1 * (0.5 / M_PI), &hr, &hi);
            if (p->hu_on && p->hu_r != 0.0 && !p->hu_skip && p->hm_hold == 0 &&
                p->hu_cn >= p->hu_settle)
                hum_step(p, zr - pr0 - hr, zi - pi0 - hi, hc, p->dir * hsn);
            /* s conj(c) = (hr + j dir hi) conj(zr + j dir zi), s = (hr + j dir hi) e^{j fp}
             * (from the frame's values, which wait for the loop's angle one product less): the
             * magnitude and angle of c - s to first order in |s| / |c| (exact beyond 10 %) */
            double re = hr * zr + hi * zi, im = p->dir * (hi * zr - hr * zi);
            hi *= p->dir;
            double dal = hr * hc - hi * hsn, dbe = hr * hsn + hi * hc; /* (hr + j hi) e^{j psi_h} */
            al -= dal;
            be -= dbe;
            if (re * re + im * im <= 0.01 * m * m * m * m) {
                /* m -= re / m moves the load angle by -dla re / m: to first order, as the
                 * magnitude and angle themselves (it is the frame-to-frame chain's shortcut:
                 * acos and two divisions off it) */
                double inv_m = 1.0 / m;
                ang -= im * inv_m * inv_m;
                la -= dla * re * inv_m;
            } else {
                m = hypot(al, be);
                ang = atan2(be, al);
                if (!(m > 0.0))
                    m = 1e-300; /* a harmonic estimate the size of the current: no angle to lose */
                la = load_angle(p, m);
            }
        }
        double flux = wrap_pi(ang - p->dir * p->lsign * la);
        double e = wrap_pi(flux - p->theta), de = e - p->e_prev;
        if (fabs(de) > E_JUMP && p->e_out < E_OUT_N) {
            e = p->e_prev;
            p->e_out++;
        } else if (de > E_STEP)
            e = p->e_prev + E_STEP;
        else if (de < -E_STEP)
            e = p->e_prev - E_STEP;
        if (!(fabs(de) > E_JUMP))
            p->e_out = 0;
        p->e_prev = e;
        /* The frame is the loop's angle plus its error low-passed at frame_hz (second order):
         * it follows the flux estimate below frame_hz (frequency ramps, slip, torque changes:
         * the loop's lag is added back) and not the 45-75 Hz band (-17 dB at 53 Hz with the
         * default 15 Hz). The slow mean of the error corrects f1 for the loop's ramp lag. */
        p->err_lp += p->c_slow * (e - p->err_lp);
        p->err_f1 += p->c_frame * (e - p->err_f1);
        double df = p->c_frame * (p->err_f1 - p->err_f2); /* frame - fp */
        p->err_f2 += df;
        p->omega += p->ki_fs * e;
        const double step = (p->omega + p->kp * e) * p->inv_fs;
        p->theta = wrap_pi(p->theta + step);
        p->fp_c = cp; /* the next frame's fp is this one's + step + df */
        p->fp_s = sp;
        p->fp_a = step + df;
        p->fp_ok = 1;
        if (p->hs_on) {
            /* the next frame's fp is this one's + step + df, the harmonics' frame advances by
             * (omega + kp err_lp) / fs and is pulled to it by c_hs */
            p->hs_d = p->hs_a * (hs_d - df) + p->hs_b * (p->err_lp - e);
            if (!(fabs(p->hs_d) <= HS_SERIES))
                p->hs_d = wrap_pi(p->hs_d);
        }
        /* Park: (al + j be) e^{-j frame}, e^{j frame} = e^{j fp} e^{j df}, i1q along the
         * rotation; for |df| <= 0.01 rad (any rate of 2 kHz and more but for the loop's
         * outlier steps) a third-order series is exact to 1e-9 */
        double cf, sf;
        if (fabs(df) <= 0.01) {
            double d2 = df * df, cd = 1.0 - 0.5 * d2, sd = df * (1.0 - d2 * (1.0 / 6.0));
            cf = cp * cd - sp * sd;
            sf = sp * cd + cp * sd;
        } else {
            cf = cos(fp + df);
            sf = sin(fp + df);
        }
        double zr = al * cf + be * sf, zi = p->dir * (be * cf - al * sf);
        double f1 = (p->omega + p->kp * p->err_lp) * (0.5 / M_PI);
        if (p->lk_revs < CAL_F1_WAIT)
            p->lk_revs += fabs(f1) / fs;
        o[0] = (float)zr;
        o[1] = (float)zi;
        if (!p->fill_on) {
            p->fl1[0] = p->fl2[0] = zr;
            p->fl1[1] = p->fl2[1] = zi;
            p->fill_on = 1;
        } else {
            const double c = p->c_fill;
            p->fl1[0] += c * (zr - p->fl1[0]);
            p->fl1[1] += c * (zi - p->fl1[1]);
            p->fl2[0] += c * (p->fl1[0] - p->fl2[0]);
            p->fl2[1] += c * (p->fl1[1] - p->fl2[1]);
        }
        if (p->have_drv) {
            p->fw_q += zi;
            p->fw_n++;
        }
        if (f1_hz)
            f1_hz[j] = f1_out(p, f1);
    }
    return 0;
}
