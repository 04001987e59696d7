/* torsio phase currents: the field-oriented i1d, i1q (and the stator frequency f1) of an
 * induction motor from its measured phase currents alone, for recorders and controllers that do
 * not store the drive's rotor-flux angle. A streaming transform in the style of the detector
 * (torsio/detect.h): create copies the config and allocates everything (an FFTW plan included);
 * process never allocates, never prints, accepts any chunk length, and the output does not
 * depend on how the stream is cut into chunks; reset, clone, destroy (NULL is a no-op).
 *
 * Method (docs/phases.md has the physics and the measured accuracy):
 *   1. Clarke, amplitude invariant: i_alpha = (2 ia - ib - ic) / 3, i_beta = (ib - ic) / sqrt(3);
 *      with two phases ic = -ia - ib (no zero sequence): i_alpha = ia,
 *      i_beta = (ia + 2 ib) / sqrt(3). i = i_alpha + j i_beta = |i| e^{j angle(i)}.
 *  1c. Pick-ups in the sensors' wiring (three phases; on with cal_tau_s and harm_tau_s): the
 *      machine's currents sum to zero, so the zero sequence z = ia + ib + ic about the sensors'
 *      plane (offsets and gain errors, o + u i_alpha + v i_beta) is what the sensors picked up,
 *      r; its mean over 0.1 s periods (50 and 60 Hz mains, their harmonics: noise averages
 *      out) is subtracted from the Clarke vector times its regression ratio d (the tracker of
 *      5b's residual on it: 2/3 along a phase's axis for a pick-up in that phase alone), while
 *      its power is over twice what noise leaves in it (a clean recording is untouched). A
 *      phase stuck at one value while the others move (a lead off, a frozen channel) is
 *      rebuilt from the other two like a clipped sample (docs/phases.md, 0a and 1c).
 *   2. Rotor-flux angle estimate: angle(i) - s b phi(|i|), s = +1 forward, -1 reverse rotation,
 *      b = +1 motoring, -1 braking (config).
 *      Under field orientation the current leads the rotor flux by the load angle
 *      phi = atan2(i1q, i1d); with the magnetising current i1d = id0 known,
 *      phi = acos(id0 / |i|). Below |i| = id0 / cos(min_load_deg) phi is held at min_load_deg:
 *      a current that small means a lower flux than id0 assumes (field weakening, a smaller
 *      motor than the drive named, a wrong id0), the split of |i| is then an assumption, and
 *      the floor keeps the estimate off the current vector itself (acos(1) = 0 would make i1q
 *      zero). Above that current, with the right id0, the estimate is the flux angle exactly: a
 *      torque step or a mechanical modulation of i1q moves angle(i) and phi together, so the
 *      estimate rotates as smoothly as the flux does. Given a drive (config), id0 is replaced
 *      above its field-weakening onset by the i1d its law sets at the loop's f1 and the
 *      output's 10 ms mean i1q, updated every 10 ms (torsio_drive_fw_id_at_f1; never over id0).
 *   3. Acquisition: the first acquire_s of the stream (and again after a gap longer than that)
 *      is output with the magnitude-only estimate i1q = s_b |i| sin(phi(|i|)) = sqrt(|i|^2 -
 *      id0^2) above the floor, i1d = |i| cos(phi) (no angle needed; NaN where |i| < 0.05 id0,
 *      and in the windows after one that found no rotating current), f1 NaN, and analysed: an FFT (FFTW, Hann window, zero-padded twice) of the
 *      complex signal |i| e^{j estimate} finds the strongest rotating component, positive or
 *      negative frequency (the direction of rotation); the signal demodulated by that frequency
 *      is summed over ten sub-blocks and a quadratic fit of their unwrapped phases gives the
 *      angle, frequency and frequency ramp at the window's end. The loop starts there, locked,
 *      with its steady ramp error already in place. A window whose coherence (|sum of the
 *      demodulated signal| / sum of |i|) is below 0.5 (no rotating current: zero, noise only)
 *      is discarded and the next one tried.
 *   4. A type-2 phase-locked loop (PI loop filter, natural frequency pll_hz, damping 1, atan2
 *      phase detector) follows the estimate; the frame is the loop's angle plus its error
 *      low-passed at frame_hz (two one-pole stages): it follows the estimate below frame_hz (f1
 *      ramps and their changes in a slip, torque changes) but not in the 45-75 Hz band, where
 *      an estimate error (a wrong id0, an i1d modulation) would otherwise enter i1q. A change of
 *      the loop's error of more than 0.3 rad from one sample to the next is an outlier (a real
 *      error moves by less than 0.01 rad per sample even in a slip at 5 kHz, the inverter's
 *      switching ripple by up to ~0.07): the loop holds its last error over it (up to two
 *      samples in a row), the sample is passed to the output, where the detector's spike repair
 *      takes it; other changes are limited to 0.1 rad a sample.
 *   5. Park into that frame: i1d = |i| cos(angle(i) - frame), i1q = s |i| sin(angle(i) - frame).
 *      f1 = the loop's frequency plus its ramp correction [Hz], negative for reverse rotation.
 *  5b. Inverter harmonics (harm_tau_s): dead time puts the stator harmonics 6 m -+ 1 (the -5th,
 *      +7th, -11th, +13th, ...), locked to the fundamental's angle, into the currents: lines at
 *      6 f1, 12 f1, 18 f1, 24 f1 in i1d, i1q that sweep through the wheelset band as the train
 *      accelerates. In the frame each is a constant phasor at the order -+6 m of the frame's
 *      angle; each is estimated (the mean over up to harm_tau_s of the dq current demodulated by
 *      that order, after a type-2 tracker of its slow part, whose response is divided out; held
 *      over torque steps and other transients) and taken out of the stator vector before the
 *      loop sees it, for orders with 10 Hz <= |6 m f1| <= 300 Hz. Content at another frequency
 *      f leaves 1 / (2 pi |f - 6 m f1| harm_tau_s) of itself in a phasor: an oscillation at
 *      exactly 6 m f1 is taken in while they coincide (as the detector's own k f1 explanation
 *      already does when it is given f1).
 *
 * Limits: the sign of the load angle, i.e. of i1q, cannot be told from the phase currents
 * without the flux: `braking` says which it is, motoring by default. Regenerative braking read
 * as motoring (the current vector assumed ahead of the flux when it lags) puts the frame 2 phi
 * off: the slow i1q comes out as +|i1q|, and a modulation of i1q as times cos(2 phi) (phi the
 * load angle: -0.76 at i1q -860 A, i1d 320 A; nothing at |i1q| = i1d), measured in
 * tests/detector/phase_robust.c. With the right `braking` it is exact as for motoring. Below
 * id0 / cos(min_load_deg) the split of |i| between i1d and i1q is an assumption (load angle
 * min_load_deg or more), so the slow i1q there is not the controller's, while its changes
 * (slip dips, the 45-75 Hz modulation) still come through, scaled by cos of the load-angle
 * error; the direction of rotation is fixed at the acquisition (a reversal through standstill is
 * not followed; tested down to a constant f1 of 1 Hz, ramps up to 30 Hz/s and a ramp falling
 * from 30 to 2 Hz/s at once: tests/detector/phase.c). A NaN, infinite or
 * out-of-range (|x| > range_A) sample makes its frame a gap: the loop coasts, the output is NaN
 * but for the first 1 ms of a gap (at least one frame: rows a logger dropped), which carries the
 * output band-limited at 200 Hz at the last good frame and the coasting loop's f1 (the detector
 * holds a bad run that short with its last sample, which would carry the inverter's PWM ripple:
 * docs/phases.md, Gaps). */
#ifndef TORSIO_PHASE_H
#define TORSIO_PHASE_H

#include <stddef.h>
#include <stdint.h>

struct torsio_drive;

#ifdef __cplusplus
extern "C" {
#endif

typedef struct torsio_phase torsio_phase;

/* Error codes: 0 success; only ever appended. */
typedef enum torsio_phase_err {
    TORSIO_PHASE_OK = 0,
    TORSIO_PHASE_ERR_NULL = 1,    /* a required pointer argument is NULL */
    TORSIO_PHASE_ERR_RATE = 2,    /* sample rate not finite, or below 10 x a loop corner */
    TORSIO_PHASE_ERR_PHASES = 3,  /* n_phases is not 2 or 3 */
    TORSIO_PHASE_ERR_ID0 = 4,     /* magnetising current negative or not finite */
    TORSIO_PHASE_ERR_LOOP = 5,    /* pll_hz, frame_hz or slow_hz not in (0, 100] Hz */
    TORSIO_PHASE_ERR_ACQUIRE = 6, /* acquire_s not in [0.02, 2] s, or shorter than 20 samples */
    TORSIO_PHASE_ERR_ANGLE = 7,   /* min_load_deg not in [0, 60] degrees */
    TORSIO_PHASE_ERR_RANGE = 8,   /* range_A not finite or <= 0 */
    TORSIO_PHASE_ERR_NOMEM = 9,   /* allocation or FFTW planning failed */
    TORSIO_PHASE_ERR_CAL = 10,    /* cal_tau_s not 0 and not in [0.1, 3600] s */
    TORSIO_PHASE_ERR_HARM = 11,   /* harm_tau_s not 0 and not in [0.1, 3600] s */
    TORSIO_PHASE_ERR_SKEW = 12    /* skew_s not finite, negative, or (n_phases - 1) skew_s over
                                     one frame */
} torsio_phase_err;

/* Message for a code; never NULL, distinct for every code. */
const char *torsio_phase_strerror(int err);

typedef struct torsio_phase_config {
    double sample_rate;  /* [Hz] */
    int n_phases;        /* 2 (ia, ib; ic = -ia - ib) or 3 (ia, ib, ic) */
    double id0_A;        /* magnetising current [A], >= 0 (e.g. psi2_ref / Lh of the drive);
                            0: no magnetising current assumed, i1q = |i| */
    double min_load_deg; /* floor of the assumed load angle where |i| is small [deg] */
    double pll_hz;       /* loop natural frequency [Hz] */
    double slow_hz;      /* corner of the slow mean of f1's ramp correction [Hz] */
    double frame_hz;     /* corner of the frame correction (second order) [Hz] */
    double acquire_s;    /* acquisition window [s] */
    double range_A;      /* plausible phase current [A]: beyond, a sample is a gap */
    int braking;         /* 0 motoring (i1q > 0: the current leads the rotor flux), nonzero
                            regenerative braking (i1q < 0: it lags): the sign of the load angle,
                            which the phase currents alone do not show (see Limits) */
    double cal_tau_s;    /* time constant of the sensor calibration (1b) [s]: the offset and
                            gain-mismatch estimates are the mean over every revolution up to
                            this long, an exponential mean over it afterwards; 0: no
                            calibration (the currents are taken as the sensors give them) */
    double harm_tau_s;   /* time constant of the inverter-harmonic canceller (5b) [s]: each
                            harmonic's phasor is the mean over up to this long, an exponential
                            mean over it afterwards; 0: off (the harmonics pass to i1d, i1q) */
    const struct torsio_drive *drive; /* NULL: i1d = id0 throughout. A drive (copied at create):
                            above its field-weakening onset the i1d of its law at the loop's f1 and
                            the transform's own i1q (torsio_drive_fw_id_at_f1), id0 below (the
                            law's rated psi2_ref / Lh, which id0 should then be) */
    double skew_s; /* one converter multiplexed over the phases [s]: the second phase is
                            sampled this long after the first, the third twice as long (0: all
                            at once, as before). Each later phase is interpolated back to the
                            first's instant before anything else uses it (docs/phases.md, 0b);
                            list the phases in the converter's order (a swapped order is only
                            reverse rotation). At most one frame over the phases:
                            (n_phases - 1) skew_s fs <= 1 */
} torsio_phase_config;

/* Defaults: 5 kHz, 3 phases, id0 320 A (the embedded drive's psi2_ref / Lh), min_load_deg 15
 * (exact down to i1q = id0 tan 15 deg, 86 A for the embedded drive), pll_hz 10, frame_hz 20 (a
 * slip's f1 changes within tens of ms are followed; the 45-75 Hz band is damped by 17 dB at
 * 53 Hz), slow_hz 1, acquire_s 0.1, range_A 1e4, braking 0 (motoring). */
void torsio_phase_config_default(torsio_phase_config *cfg);

/* Create; NULL on failure with a code in *err (err may be NULL). Plans its FFT with
 * FFTW_ESTIMATE under the library's planner lock (shared with the detector), so transforms and
 * detectors may be created and destroyed in several threads at once. */
torsio_phase *torsio_phase_create(const torsio_phase_config *cfg, int *err);

/* Transform n frames: abc holds n_phases currents per frame [A], interleaved; dq receives two
 * values per frame, (i1d, i1q) [A] (during an acquisition the magnitude-only estimate, see 3.),
 * NaN for a gap (but its first 1 ms while locked, see above) or a current below 0.05 id0 while
 * acquiring; f1_hz (may be NULL) one value per frame, the tracked stator frequency [Hz], NaN
 * while not locked (acquiring, or a gap past its first 1 ms) and, after the first lock, until the sensor calibration has used 3 revolutions (the output's lines at f1
 * and 2 f1 are then the calibrated ones; at once with cal_tau_s 0, after 8 revolutions of the loop
 * if the calibration uses none; docs/phases.md step 4). Returns 0,
 * or TORSIO_PHASE_ERR_NULL (abc or dq NULL with n > 0, or p NULL). O(n) plus one FFT per
 * acquisition; never allocates. */
int torsio_phase_process(torsio_phase *p, const float *abc, size_t n, float *dq, float *f1_hz);

/* Back to the state just after create. */
void torsio_phase_reset(torsio_phase *p);

/* An independent copy with the same state; NULL on allocation failure. */
torsio_phase *torsio_phase_clone(const torsio_phase *p);

/* Free; NULL is a no-op. */
void torsio_phase_destroy(torsio_phase *p);

/* Frames of one acquisition window: the first f1 (and the first i1q in the loop's frame) after
 * create or reset comes no earlier than this many frames in (0 for NULL). */
int64_t torsio_phase_warmup(const torsio_phase *p);

/* What the transform has seen since create or reset. */
typedef struct torsio_phase_stats {
    uint64_t frames;       /* frames consumed */
    uint64_t gap_frames;   /* frames with a NaN, infinite or out-of-range sample */
    uint64_t unlocked;     /* frames output as NaN because no lock was held (acquisition) */
    uint64_t acquisitions; /* successful acquisitions (1 for a clean stream) */
    int locked;            /* 1 while the loop is locked */
    double f1_hz;          /* tracked stator frequency now [Hz]; NaN while not locked */
    /* the sensor calibration (1b) now: the offset of the Clarke vector [A] (alpha, beta: with
     * three phases o_alpha = (2 o_a - o_b - o_c) / 3, o_beta = (o_b - o_c) / sqrt(3); the
     * zero sequence leaves no trace and needs none), the negative-sequence ratio kappa (the
     * measured vector is p i + kappa conj(i); with three phases kappa = (g_a + g_b a^2 +
     * g_c a) / 3 to first order in the gain errors g, a = e^{j 2 pi / 3}), and the
     * revolutions that went into them */
    double offset_alpha_A, offset_beta_A;
    double neg_seq_re, neg_seq_im;
    uint64_t cal_revolutions;
    /* what the recorder did (0a): frames that repeated the one before in every channel while
     * the current vector turned (held samples: gaps, counted in gap_frames too), samples of
     * each phase at its channel's range (clipped: RAIL_RUN frames in a row at the largest or
     * smallest value so far), and how many of those were rebuilt from the other two phases
     * (three phases, one clipped at a time) */
    uint64_t held_frames;
    uint64_t clipped[3];
    uint64_t repaired;
    /* frames with one phase stuck at one value while the other two moved (a sensor's lead off,
     * a frozen channel: longer than a quantised sine stays at a value), rebuilt from the other
     * two like a clipped sample (counted in repaired too) */
    uint64_t stuck;
    /* the pick-up canceller (1c, three phases): the rms of the zero sequence about the
     * sensors' plane (the pick-ups' sum, noise included) [A] and the ratio d of its share in the
     * Clarke vector (2/3 along a phase's axis for a pick-up in that phase alone; about 0 for
     * noise alone) */
    double pickup_rms_A;
    double pickup_re, pickup_im;
    double pickup_noise_A; /* the rms the residual's noise alone leaves in its periodic mean */
    double pickup_on;      /* the share of d r subtracted now: 0 up to twice the noise's power,
                         1 from four times (in between in proportion) */
} torsio_phase_stats;

int torsio_phase_get_stats(const torsio_phase *p, torsio_phase_stats *out);

#ifdef __cplusplus
}
#endif
#endif
