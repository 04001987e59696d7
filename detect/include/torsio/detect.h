/* torsio streaming detector: wheel slip and wheelset torsional oscillation from the traction
 * motor's q-axis current i1q alone (optionally i1d and the current references i1q*, i1d*).
 * Life cycle in the style of libsamplerate: create copies the config and allocates everything
 * (FFTW plans included); process never allocates, never prints, accepts any chunk length and
 * reports events with absolute sample indices; reset, clone, destroy (NULL is a no-op).
 * Chunking, reset and clone give identical results. */
#ifndef TORSIO_DETECT_H
#define TORSIO_DETECT_H

#include <stddef.h>
#include <stdint.h>

#include "torsio/drive.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct torsio_detector torsio_detector;

/* Error codes: 0 success; only ever appended. */
typedef enum torsio_detect_err {
    TORSIO_DETECT_OK = 0,
    TORSIO_DETECT_ERR_NULL = 1,        /* a required pointer argument is NULL */
    TORSIO_DETECT_ERR_RATE = 2,        /* sample rate not finite, or too low for the band */
    TORSIO_DETECT_ERR_DRIVE = 3,       /* the drive description does not validate */
    TORSIO_DETECT_ERR_BAND = 4,        /* band limits invalid (lo >= hi, <= 0, above Nyquist) */
    TORSIO_DETECT_ERR_FALARM = 5,      /* false-alarm target not in (0, 3600] per hour */
    TORSIO_DETECT_ERR_AMPLITUDE = 6,   /* minimum amplitude negative or not finite */
    TORSIO_DETECT_ERR_NOMEM = 7,       /* allocation failed */
    TORSIO_DETECT_ERR_MODEL = 8,       /* linear model found no wheelset mode */
    TORSIO_DETECT_ERR_INPUTS = 9,      /* input mask without i1q or with unknown bits */
    TORSIO_DETECT_ERR_SAMPLE = 10,     /* a sample passed to process is NaN or infinite */
    TORSIO_DETECT_ERR_DURATION = 11,   /* minimum duration negative or longer than 60 s */
    TORSIO_DETECT_ERR_RANGE = 12,      /* input range not finite or <= 0 */
    TORSIO_DETECT_ERR_LINES = 13,      /* more than TORSIO_DETECT_MAX_LINES lines, or one not in
                                        (0, Nyquist) */
    TORSIO_DETECT_ERR_MODEL_BAND = 14, /* the drive's predicted band reaches below 5 Hz */
    TORSIO_DETECT_ERR_STATOR = 15,     /* stator frequency infinite or not below Nyquist */
    TORSIO_DETECT_ERR_RATE_HIGH = 16   /* sample rate above 10 MHz (code 2 is for too low) */
} torsio_detect_err;

/* Message for a code; never NULL, distinct for every code. */
const char *torsio_detect_strerror(int err);

/* Inputs, as bits of torsio_detect_config.inputs; frames hold them interleaved in this order. */
enum {
    TORSIO_IN_IQ = 1u << 0,     /* i1q [A], required */
    TORSIO_IN_ID = 1u << 1,     /* i1d [A] */
    TORSIO_IN_IQ_REF = 1u << 2, /* i1q* [A], the current controller's reference */
    TORSIO_IN_ID_REF = 1u << 3  /* i1d* [A] */
};

#define TORSIO_DETECT_MAX_LINES 8

typedef struct torsio_detect_config {
    double sample_rate;        /* [Hz], > 4 * band_hi */
    unsigned inputs;           /* TORSIO_IN_* bits; must include TORSIO_IN_IQ */
    const torsio_drive *drive; /* copied; NULL: use the embedded default drive */
    double band_lo, band_hi;   /* wheelset band [Hz]; both 0: predicted from the drive over
                                   wheel wear and adhesion states */
    double false_alarm_per_h;  /* false-alarm target of the sequential tests [1/h] */
    double min_amp_A;          /* torsion flag limit on the i1q amplitude [A]; 0: unused */
    double min_axle_kNm;       /* torsion flag limit on the axle-torque amplitude [kN m]
                                   (converted through the linear model); 0: unused */
    double min_duration;       /* an oscillation must last this long to be flagged [s] */
    /* Appended fields (after the original contract): */
    double range_A; /* plausible input range [A]: a sample with |x| > range_A (i1q, i1d, refs) is
                       an outlier, counted and treated as a gap, never fed; > 0 (values over
                       1e30 A are outliers whatever it says) */
    int n_lines;    /* known interference lines (supply harmonics and the like), 0..MAX_LINES */
    double lines_hz[TORSIO_DETECT_MAX_LINES]; /* their frequencies [Hz]: explained, cancelled */
} torsio_detect_config;

/* Defaults: 5 kHz, i1q only, embedded drive, predicted band, 0.1 false alarms per hour,
 * 5 kN m axle torque (docs/model.md §7), minimum duration 0.1 s, range 10 kA, no known lines. */
void torsio_detect_config_default(torsio_detect_config *cfg);

typedef enum torsio_event_kind {
    TORSIO_EV_TORSION = 1, /* torsional oscillation of the wheelset */
    TORSIO_EV_SLIP = 2,    /* wheel slip (creep past the adhesion peak) */
    TORSIO_EV_WARNING = 3  /* early warning: the wheelset mode's damping is falling towards 0 */
} torsio_event_kind;

typedef enum torsio_event_phase {
    TORSIO_EV_RAISED = 1, /* the flag went up: start is set, end is -1 */
    TORSIO_EV_CLEARED = 2 /* the flag went down: same id, start and end set */
} torsio_event_phase;

typedef struct torsio_event {
    uint64_t id;   /* event number, shared by its RAISED and CLEARED reports */
    int kind;      /* torsio_event_kind */
    int phase;     /* torsio_event_phase */
    int64_t start; /* absolute sample index at which the flag was raised */
    int64_t end;   /* absolute sample index at which it cleared, -1 while raised */
    int64_t onset; /* estimated change point (sequential test), <= start */
    /* The values below are finite, or NaN where they are unknown (never a placeholder): slip
     * events carry no frequency, amplitude, torque, damping or growth (all NaN); a torsion or
     * warning event has NaN zeta and growth_per_s while the damping estimate has not seen enough
     * of the oscillation. */
    /* torsion: the amplitude is the peak while raised of its min_duration average at the
     * event's frequency, over the windows clear of a commanded transient where there are any,
     * and the frequency that of the blocks without one; the axle torque is it through the gain
     * of the moment it was taken when a stator frequency was given then */
    double freq_hz;      /* tracked mode frequency [Hz] (torsion, warning) */
    double amp_A;        /* i1q amplitude at the mode [A] (peak while raised) */
    double axle_kNm;     /* estimated axle-torque amplitude [kN m], through the linear model */
    double zeta;         /* estimated modal damping ratio [-] (negative: self-excited) */
    double growth_per_s; /* envelope growth rate [1/s] */
    double confidence;   /* in [0, 1], always finite */
    /* Appended fields (after the original contract): */
    unsigned detail; /* TORSIO_EVD_* bits */
} torsio_event;

/* Bits of torsio_event.detail. */
enum {
    /* torsion: the oscillation held one frequency and amplitude (cv < 10 %) for more than 2 s
     * and nothing explains it as interference: a stationary tone, flagged because a protection
     * errs on the safe side (set in the CLEARED report) */
    TORSIO_EVD_STATIONARY = 1u << 0,
    /* the flag was held over a gap (non-finite or out-of-range samples) while raised */
    TORSIO_EVD_GAP = 1u << 1,
    /* torsion: the flag is a stationary tone in the band over the limit that the interference
     * model cannot explain (it does not move, no member of a harmonic family shows, no listed
     * line or k f1 of a given stator frequency lies there): flagged because a protection errs on
     * the safe side, as one event that stays up while the tone does and clears when it goes.
     * Set from the RAISED report on, with TORSIO_EVD_STATIONARY; freq_hz and amp_A are the
     * tone's; zeta and growth_per_s are NaN unless the flag was raised as an oscillation before
     * the tone was found stationary. Listing its frequency in lines_hz explains it. A line never
     * hides an oscillation at another frequency: such a tone is cancelled from the analysis
     * while its own event is up, so an oscillation beside it raises its own torsion event. */
    TORSIO_EVD_UNEXPLAINED = 1u << 2,
    /* torsion: the current loop was open (the drive at its voltage limit) when the reported
     * amplitude was taken: shown by the reference (iq_ref given) or, from i1q alone, by the
     * loop-open runaway (|i1q| fallen fast and not brought back by the protection). i1q's gain
     * per axle torque is then not the closed loop's (3-10 x higher), so axle_kNm is through the
     * open loop's gain (the rotor speed's back-EMF over the machine's transient impedance);
     * amp_A is still i1q's amplitude at the mode */
    TORSIO_EVD_LOOP_OPEN = 1u << 3
};

/* Create a detector. On failure returns NULL and, if err is not NULL, a code. The config and the
 * drive it points to are copied; no pointer of the caller is kept.
 *
 * Planning (all here, none in process): the wheelset mode is predicted with torsio_modes_compute
 * (current loop and lagging feed-forward included) over wheel wear and contact damping (+2e4 ..
 * -4e3 N m s/rad per wheel). Wear only goes one way: the sweep starts at the given drive's wheels
 * and ends at the embedded worn wheels (J_W 95 kg m^2, r_w 0.585 m; the default drive sweeps
 * 150 -> 95 kg m^2 and 0.625 -> 0.585 m, the worn drive does not sweep, J_W 120 sweeps 120 -> 95);
 * wheels heavier than the embedded new ones sweep by the same ratios (95/150, 0.585/0.625),
 * wheels already lighter than the worn ones do not sweep. The band covers every lightly damped (zeta < 0.15) wheelset mode found,
 * with a margin of max(2.5 Hz, 5 %), unless band_lo/band_hi are given. The signal is decimated
 * to about 500 Hz by a polyphase FIR; blocks of about seven periods of the mode (hop a third)
 * go through a Goertzel bank a quarter of the block resolution apart across the band; an FFTW
 * r2c plan (FFTW_ESTIMATE, deterministic) of 0.4 s frames every 0.2 s gives the noise floor
 * (their median bin) and the wideband spectrum of the interference model.
 * Amplitude limit in A: min_amp_A, or min_axle_kNm through the model's i1q-per-axle-torque
 * transfer at the tracked frequency (through the current loop at the stator frequency given by
 * torsio_detect_set_stator_hz, else at standstill); both given: the smaller; both 0: any resonance the
 * sequential test finds that is lightly damped. Error codes: see torsio_detect_err.
 * Threads: create, clone and destroy call FFTW's planner, which is not thread-safe; a program
 * that creates detectors in several threads calls fftw_make_planner_thread_safe() first (or
 * serialises them). process on different detectors may run in parallel. */
torsio_detector *torsio_detect_create(const torsio_detect_config *cfg, int *err);

/* Feed n frames (interleaved inputs, in the order of the TORSIO_IN_* bits present). Writes up to
 * cap events into events (may be NULL if cap is 0), stores the number written in *count (count
 * may be NULL); events beyond cap are counted in torsio_detect_overflow(). Never allocates, never
 * prints; cost O(n) (about 10 ns per frame of i1q alone on one core). Any n, including 0; the
 * events do not depend on how the stream is cut into chunks. Returns 0, or
 * TORSIO_DETECT_ERR_SAMPLE if a sample is not finite (that frame and the rest of the chunk are
 * not consumed; *count reports the events up to it), or TORSIO_DETECT_ERR_NULL.
 *
 * With TORSIO_IN_IQ_REF the band and slip analyses run on i1q - i1q* (commanded changes removed),
 * with TORSIO_IN_ID the slip test also watches i1d (- i1d* with TORSIO_IN_ID_REF) for the rise
 * the flux-angle error gives. Event start/end are the index of the frame after the one whose
 * processing raised or cleared the flag (the detection time); onset is the estimated change
 * point. Latency: slip about 50-60 ms after the i1q dip begins; torsion min_duration plus about
 * 0.1-0.2 s after the oscillation crosses the limit. Torsion is raised when, at a peak of the
 * band that the interference model does not explain (moving lines, harmonic families, listed
 * lines, k f1 of a given stator frequency), the per-bin CUSUM of a sinusoid at the limit against
 * the block's noise crosses ln(ARL0) (from false_alarm_per_h) and the amplitude is over the limit
 * for min_duration; it clears when the amplitude averaged over min_duration stays below 0.7 x
 * the limit. A stationary tone over the limit in the band that nothing explains (steady in
 * frequency and amplitude for 3 s) is one torsion event with TORSIO_EVD_UNEXPLAINED that ends
 * when the tone goes; it is cancelled from the analysis meanwhile, so that an oscillation at
 * another frequency raises its own event. */
int torsio_detect_process(torsio_detector *det, const float *frames, size_t n, torsio_event *events,
                          size_t cap, size_t *count);

/* End of stream: clear every raised flag (CLEARED events at the current sample). */
int torsio_detect_flush(torsio_detector *det, torsio_event *events, size_t cap, size_t *count);

/* Back to the state just after create. */
void torsio_detect_reset(torsio_detector *det);

/* An independent copy with the same state; NULL on allocation failure. */
torsio_detector *torsio_detect_clone(const torsio_detector *det);

/* Free; NULL is a no-op. */
void torsio_detect_destroy(torsio_detector *det);

/* Events dropped because cap was too small, since create or reset. */
uint64_t torsio_detect_overflow(const torsio_detector *det);

/* Frames consumed since create or reset. */
int64_t torsio_detect_position(const torsio_detector *det);

/* Frames after create or reset before the decisions start: the first noise floor (a 0.4 s
 * spectrum) and the first analysis block (at most 0.5 s in all at any supported rate); 0 for
 * NULL. Nothing is raised before. */
int64_t torsio_detect_warmup(const torsio_detector *det);

/* Bytes of state this detector holds (struct, decimation taps, FFTW buffers; FFTW's own plan
 * structure is not counted); constant over the detector's life (about 28 KiB at 5 kHz). */
size_t torsio_detect_state_bytes(const torsio_detector *det);

/* What the input conditioning saw since create or reset. */
typedef struct torsio_detect_input_stats {
    uint64_t frames;       /* frames consumed */
    uint64_t nonfinite;    /* frames with a NaN or infinite sample */
    uint64_t out_of_range; /* frames with a sample beyond range_A */
    uint64_t gaps;         /* runs of two or more such frames (a single one between plausible
                              frames is held like a repaired spike) */
    uint64_t spikes;       /* single-sample outliers replaced by the median of three */
} torsio_detect_input_stats;

int torsio_detect_get_input_stats(const torsio_detector *det, torsio_detect_input_stats *out);

/* What the tracker sees now, for plots and diagnostics. */
typedef struct torsio_detect_track {
    double freq_hz;      /* tracked mode frequency [Hz] */
    double amp_A;        /* i1q amplitude at the mode [A] */
    double axle_kNm;     /* estimated axle-torque amplitude [kN m] */
    double zeta;         /* estimated modal damping ratio [-] */
    double noise_A;      /* noise floor in the band [A] */
    double slip_stat;    /* slip test statistic, threshold-normalised (>= 1: flagged) */
    double torsion_stat; /* torsion test statistic, threshold-normalised */
    unsigned flags;      /* bit (kind - 1) set while that flag is raised */
    /* Appended fields (after the original contract): */
    double growth_per_s; /* envelope growth rate at the tracked bin [1/s] (= -zeta * omega) */
    double contact_d;    /* contact damping per wheel the linear model maps zeta to [N m s/rad] */
    double fft_peak_hz;  /* strongest narrowband peak of the wideband spectrum [Hz]; 0 if none */
    int line;            /* 1: the tracked peak is judged a pure line (interference), vetoed */
    int transient;       /* 1: the last block was hit by broadband transient energy */
} torsio_detect_track;

int torsio_detect_get_track(const torsio_detector *det, torsio_detect_track *out);

/* The band and mode frequency the detector planned for, from the linear model. */
int torsio_detect_band(const torsio_detector *det, double *lo_hz, double *hi_hz, double *f_mode_hz);

/* Optional stator frequency f1 [Hz] (from a phase-current PLL or the drive controller): applies
 * from the next sample fed (decisions made after it), until changed; NaN = unknown, the state
 * after create and reset; a negative value is taken by its magnitude (reverse rotation). The
 * dq currents carry lines at k f1 (k = 1 phase-sensor offsets, 2 gain mismatch between phases,
 * 6 and 12 the inverter): a peak in the band within max(1 Hz, a quarter of the block
 * resolution) + k x 0.05 Hz of one of them is explained as interference, not torsion (so a line
 * there never raises a flag; an oscillation at the same frequency is then not seen either).
 * The limit in A from min_axle_kNm and the reported axle torque then follow the current loop's
 * gain at f1 (torsio_modes_current_at_f1; decoupling from the references loses gain with f1).
 * Returns 0, TORSIO_DETECT_ERR_NULL, or TORSIO_DETECT_ERR_STATOR for an infinite value or one
 * not below half the sample rate (nothing changed then). */
int torsio_detect_set_stator_hz(torsio_detector *det, double f1_hz);

#ifdef __cplusplus
}
#endif
#endif
