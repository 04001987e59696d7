/* torsio simulator: the nonlinear drive chain of docs/model.md §1-§5 (hollow-shaft drive,
 * wheel-rail adhesion per wheel with Level schedules, vehicle, induction motor in flux form with
 * field-oriented control, speed-based anti-slip protection, sensors) integrated with CVODE, plus
 * the offline ground truth and labels of §7 and the trace files of docs/formats.md (FLAC/WAV through
 * libsndfile with a sidecar JSON). A scenario (this header) and a drive (torsio/drive.h) go in; a
 * result with per-channel float arrays at the output rate, labels, the anti-slip detection time
 * and the solver statistics comes out.
 *
 * Threads: every call is reentrant (CVODE contexts are per run; the FFTW planner is serialised
 * internally), so several scenarios may run in parallel threads. */
#ifndef TORSIO_SIM_H
#define TORSIO_SIM_H

#include "torsio/drive.h"
#include "torsio/trace.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define TORSIO_SIM_VERSION 1 /* trace sidecar "sim_version"; bumped when the model changes */

/* Error codes; 0 is success; codes are only ever appended. */
typedef enum torsio_sim_err {
    TORSIO_SIM_OK = 0,
    TORSIO_SIM_ERR_IO = 1,        /* a file cannot be read or written */
    TORSIO_SIM_ERR_JSON = 2,      /* malformed JSON */
    TORSIO_SIM_ERR_UNKNOWN = 3,   /* a key the scenario does not have */
    TORSIO_SIM_ERR_TYPE = 4,      /* a value of the wrong JSON type */
    TORSIO_SIM_ERR_NONFINITE = 5, /* NaN or infinite value */
    TORSIO_SIM_ERR_RANGE = 6,     /* value outside its allowed range */
    TORSIO_SIM_ERR_ARG = 7,       /* NULL or inconsistent argument */
    TORSIO_SIM_ERR_NOMEM = 8,     /* allocation failed */
    TORSIO_SIM_ERR_SOLVER = 9,    /* CVODE failed (message has the simulated time and reason) */
    TORSIO_SIM_ERR_INIT = 10,     /* no consistent initial state (e.g. start torque > adhesion) */
    TORSIO_SIM_ERR_FORMAT = 11,   /* unsupported output extension or trace layout */
    TORSIO_SIM_ERR_DRIVE = 12     /* the drive description is invalid */
} torsio_sim_err;

/* Message for a code; never NULL. */
const char *torsio_sim_strerror(int err);

/* ---- channels ---------------------------------------------------------------------------- */

/* Every channel a run produces, in the order they are written. The first five are what a drive
 * controller measures (docs/model.md §5); the rest are ground truth (§7). */
typedef enum torsio_sim_channel {
    TORSIO_CH_I1Q,          /* measured i1q: noise, ADC, 6 f1 lines [A] */
    TORSIO_CH_I1D,          /* measured i1d [A] */
    TORSIO_CH_I1Q_REF,      /* current reference i1q* [A] */
    TORSIO_CH_I1D_REF,      /* current reference i1d* [A] */
    TORSIO_CH_OMEGA_R_MEAS, /* encoder rotor speed [rad/s] */
    TORSIO_CH_V,            /* vehicle speed [m/s] */
    TORSIO_CH_OMEGA_R,      /* rotor [rad/s] */
    TORSIO_CH_OMEGA_G,      /* gear stage, motor side [rad/s] */
    TORSIO_CH_OMEGA_HS,     /* hollow shaft [rad/s] */
    TORSIO_CH_OMEGA_WL,     /* left wheel [rad/s] */
    TORSIO_CH_OMEGA_WR,     /* right wheel [rad/s] */
    TORSIO_CH_W_L,          /* slip velocity left r_w omega - v [m/s] */
    TORSIO_CH_W_R,          /* slip velocity right [m/s] */
    TORSIO_CH_S_L,          /* creep left [-] */
    TORSIO_CH_S_R,          /* creep right [-] */
    TORSIO_CH_MU_L,         /* adhesion coefficient left [-] */
    TORSIO_CH_MU_R,         /* adhesion coefficient right [-] */
    TORSIO_CH_DMU_L,        /* dmu/ds left [-] */
    TORSIO_CH_DMU_R,        /* dmu/ds right [-] */
    TORSIO_CH_LEVEL_L,      /* adhesion Level left [-] */
    TORSIO_CH_LEVEL_R,      /* adhesion Level right [-] */
    TORSIO_CH_Q_L,          /* relative wheel-load variation left [-] */
    TORSIO_CH_Q_R,          /* relative wheel-load variation right [-] */
    TORSIO_CH_M_S,          /* axle torque [N m] */
    TORSIO_CH_M_M,          /* motor air-gap torque [N m] */
    TORSIO_CH_M_REF,        /* torque command M* after demand and anti-slip [N m] */
    TORSIO_CH_I1Q_TRUE,     /* i1q in the true rotor-flux frame, noise free [A] */
    TORSIO_CH_I1D_TRUE,     /* i1d in the true rotor-flux frame [A] */
    TORSIO_CH_F1,           /* stator frequency [Hz] */
    TORSIO_CH_ANTISLIP,     /* anti-slip state (enum torsio_antislip_state) [-] */
    TORSIO_CH_TORSION_ENV,  /* envelope of the band-passed axle torque [N m] */
    TORSIO_CH_TORSION_FREQ, /* its instantaneous frequency [Hz] */
    TORSIO_CH_I1Q_MODE_ENV, /* envelope of the noise-free controller-frame i1q in the same band:
                               the i1q oscillation amplitude at the wheelset mode [A] */
    /* Optional: written (and computed) only when a channel list names them ("all" and the
     * default leave them out). The stator phase currents as the phase sensors record them
     * (docs/model.md §5): per-phase offset and gain error, noise, ADC quantisation; the same
     * stator current vector, sensor lines and noise as i1q/i1d, whose samples are the Park
     * transform of these before quantisation (quantised in dq, these per phase). */
    TORSIO_CH_I1A, /* phase a [A] */
    TORSIO_CH_I1B, /* phase b, 120 degrees behind a for positive f1 [A] */
    TORSIO_CH_I1C, /* phase c [A] */
    TORSIO_CH_COUNT
} torsio_sim_channel;

/* Channels "all" (and a scenario without a channel list) means: every one before the optional
 * phase currents. */
#define TORSIO_CH_DEFAULT_COUNT TORSIO_CH_I1A

/* Name ("i1q", ...) and unit ("A", ...) of a channel; NULL for an invalid index. */
const char *torsio_sim_channel_name(int ch);
const char *torsio_sim_channel_unit(int ch);
/* Index of a channel by name, or -1. */
int torsio_sim_channel_index(const char *name);

/* Anti-slip protection states (channel TORSIO_CH_ANTISLIP). */
typedef enum torsio_antislip_state {
    TORSIO_AS_NORMAL = 0,    /* torque follows the demand */
    TORSIO_AS_DELAY = 1,     /* slip detected, reaction delay running */
    TORSIO_AS_RAMP_DOWN = 2, /* torque ramping down */
    TORSIO_AS_ZERO = 3,      /* torque at zero, waiting for the release slip */
    TORSIO_AS_HOLD = 4,      /* released, holding */
    TORSIO_AS_RAMP_UP = 5    /* ramping back up */
} torsio_antislip_state;

/* ---- scenario ---------------------------------------------------------------------------- */

#define TORSIO_SIM_MAX_POINTS 16
#define TORSIO_SIM_MAX_LINES  4
#define TORSIO_SIM_MAX_STAT   8 /* stationary interference lines (scenario sensors.lines) */

typedef enum torsio_basis { TORSIO_BASIS_TIME = 0, TORSIO_BASIS_DISTANCE = 1 } torsio_basis;

/* Adhesion Level along the run for one wheel: the Level is point[0].level until point[1].at,
 * then changes to point[1].level (a step, or linearly over "ramp" time or distance), and so on.
 * "at" is a time [s] or a distance [m] from the start, ascending. */
typedef struct torsio_level_point {
    double at;    /* [s] or [m] */
    double level; /* [0, 1] */
} torsio_level_point;

typedef enum torsio_sim_adhesion {
    TORSIO_SIM_ADH_DRIVE = -1, /* the drive's law */
    TORSIO_SIM_ADH_DEXP = 0,   /* seed double exponential */
    TORSIO_SIM_ADH_POLACH = 1, /* Polach 2005 */
    TORSIO_SIM_ADH_NONE = 2    /* no contact: free wheels (tests) */
} torsio_sim_adhesion;

typedef enum torsio_sim_motor {
    TORSIO_SIM_MOTOR_FOC = 0,   /* induction motor with field-oriented control */
    TORSIO_SIM_MOTOR_TORQUE = 1 /* ideal torque source M_M = M* (tests, references) */
} torsio_sim_motor;

typedef struct torsio_scenario {
    char name[64];   /* free text */
    double duration; /* simulated time [0.001, 3600] [s] (at most 3.6e8 frames with fs) */
    double v0;       /* start speed [0, 100] [m/s] */
    double M_start;  /* torque at t = 0, motor side [N m]; < 0: the demand */
    double M_demand; /* traction demand, motor side [N m]; < 0: the drive's M_max */
    double grade;    /* track gradient, rise over run, [-0.1, 0.1] [-] */
    torsio_basis level_basis;
    double level_ramp;                                   /* transition length [s] or [m], >= 0 */
    int n_points[2];                                     /* per wheel (left, right), >= 1 */
    torsio_level_point points[2][TORSIO_SIM_MAX_POINTS]; /* per wheel */
    int adhesion;                                        /* enum torsio_sim_adhesion */
    int motor;                                           /* enum torsio_sim_motor */
    /* control overrides (< 0: the drive's value) */
    int ideal_orient; /* 1 ideal orientation, 0 observer, -1 drive */
    int speed_ff;     /* 1 on, 0 off, -1 drive */
    double
        tau_speed;  /* measured-speed lag of feed-forward, observer and protection [s], < 0 drive */
    int decoupling; /* 1 measured currents, 0 current references, -1 drive (control.decoupling) */
    double f_bw_i;  /* current-loop bandwidth [Hz], < 0 drive */
    /* excitation */
    double q_rms;  /* wheel-load variation rms [-]; < 0 drive */
    double q_fmax; /* its band edge [Hz]; < 0 drive */
    double
        q_corr; /* correlation of left and right variation [0, 1] (docs/model.md: independent, 0) */
    double axle_twist0; /* extra initial axle twist [rad] (free-oscillation tests), default 0 */
    /* anti-slip protection; thresholds < 0 take the drive's values */
    int antislip;        /* 1 enabled, 0 off */
    double as_w_trigger; /* [m/s] */
    int as_use_accel;    /* 1: also trigger on measured wheel acceleration (as_a_trigger); 0: not
                            (default: docs/model.md §4 lists the slip-velocity trigger only) */
    double as_a_trigger; /* [m/s^2] */
    double as_delay;     /* [s] */
    double as_ramp_down; /* [N m/s] */
    double as_w_release; /* [m/s] */
    double as_hold;      /* [s] */
    double as_ramp_up;   /* [N m/s] */
    int as_speed_source; /* enum torsio_as_speed_source, -1 drive */
    double as_a_ref;     /* slowest-axle reference rise limit [m/s^2], < 0 drive */
    /* sensors (docs/model.md §5) */
    double fs;                           /* output/sample rate [100, 100000] [Hz] */
    double noise_A;                      /* current noise rms [A] */
    int adc_bits;                        /* ADC resolution [1, 24]; 0: no quantisation */
    double adc_range;                    /* ADC full scale +-range [A] */
    int n_lines;                         /* interference lines at k 6 f1, k = 1..n */
    double line_A[TORSIO_SIM_MAX_LINES]; /* their amplitudes in i1q and i1d [A] */
    double offset_A[3]; /* phase current sensor offsets a, b, c [A] (an f1 line in i1d, i1q) */
    double gain_err[3]; /* phase current sensor gain errors a, b, c [-] (unequal: a 2 f1 line) */
    int n_stat;         /* stationary interference lines (fixed frequency in i1q and i1d) */
    double stat_hz[TORSIO_SIM_MAX_STAT]; /* their frequencies (0, fs/2) [Hz] */
    double stat_A[TORSIO_SIM_MAX_STAT];  /* their amplitudes in i1q and in i1d [A] */
    double enc_ppr;                      /* encoder pulses per revolution (x4 counted) */
    double enc_window;                   /* pulse-counting window [s] */
    double enc_noise;                    /* added speed noise rms [rad/s] */
    /* labels (docs/model.md §7) */
    double torsion_threshold; /* A_th [N m] */
    double torsion_band;      /* band-pass half width around the predicted mode [Hz] */
    /* solver */
    double rtol;          /* CVODE relative tolerance */
    double max_step;      /* [s], 0: CVODE's choice */
    int energy;           /* 1: integrate the energy balance (torsio_sim_energy) as extra states */
    uint64_t seed;        /* random seed: the same scenario and seed give identical output */
    int channel_mask_set; /* 0: write all channels (but the optional phase currents) */
    unsigned char channel[TORSIO_CH_COUNT]; /* 1: write this channel (when mask set) */
} torsio_scenario;

/* 1 if the scenario writes channel ch: the mask's entry when set, else every channel before
 * TORSIO_CH_DEFAULT_COUNT. */
int torsio_sim_channel_selected(const torsio_scenario *sc, int ch);

/* The embedded seed scenario of docs/model.md §9: 20 s from 5 m/s at maximum torque, both wheels
 * Level 1, dropping to 0.25 at t = 10 s; slow anti-slip protection; 5 kHz output. */
void torsio_scenario_default(torsio_scenario *sc);

/* Set the Level after the drop: every schedule point after the first, on both wheels, gets L
 * (1 means no drop). Returns 0, or TORSIO_SIM_ERR_RANGE if L is not in [0, 1]. */
int torsio_scenario_set_drop_level(torsio_scenario *sc, double L);

/* The "classic" controller variant (scenario motor.preset "classic"): the control of torsio 0.1,
 * whatever the drive says: current-model observer, back-EMF feed-forward from the speed measured
 * with a 10 ms lag, decoupling from the current references, 150 Hz current loop, protection on the
 * lagged rotor speed against the true vehicle speed. */
void torsio_scenario_classic_control(torsio_scenario *sc);

/* The drive's control as the scenario runs it: every controller key the scenario sets
 * (ideal_orient, speed_ff, tau_speed, decoupling, f_bw_i; -1 / < 0: the drive's) written into
 * *d's control section, so that d describes the controller the simulation ran (what a detector
 * told the vehicle's controller is given). The simulator itself takes its controller this way. */
void torsio_scenario_control_drive(const torsio_scenario *sc, torsio_drive *d);

/* The fast protection of docs/model.md §4: trigger 0.5 m/s, delay 20 ms. */
void torsio_scenario_fast_antislip(torsio_scenario *sc);

/* Check every value; 0 or a code with the offending key and reason in msg (may be NULL). */
int torsio_scenario_validate(const torsio_scenario *sc, char *msg, size_t msg_len);

/* Parse JSON text: keys absent keep the embedded default; every key present is checked (unknown
 * key, wrong type, non-finite, out of range: an error naming the key). On failure *sc is
 * untouched. Keys: see torsio_scenario_to_json, which writes every one. */
int torsio_scenario_from_json(const char *text, torsio_scenario *sc, char *msg, size_t msg_len);
/* Read a file and parse it. */
int torsio_scenario_load(const char *path, torsio_scenario *sc, char *msg, size_t msg_len);
/* Serialise every key; malloc'd string (caller frees), NULL on allocation failure. */
char *torsio_scenario_to_json(const torsio_scenario *sc);

/* ---- result ------------------------------------------------------------------------------ */

/* Labels (kind TORSIO_LABEL_SLIP or _TORSION, start/end [s], start_sample first inside,
 * end_sample one past the last) are the trace library's. */
typedef torsio_trace_label torsio_sim_label;

typedef struct torsio_sim_stats {
    long steps, rhs_evals, jac_evals, rhs_evals_jac, nonlin_iters, nonlin_fails, err_fails;
    long reinits, roots;
    double last_step; /* [s] */
    double wall;      /* wall-clock time of the integration [s] (not written to traces) */
} torsio_sim_stats;

typedef struct torsio_sim_truth {
    double peak_slip_velocity; /* max over wheels and time of r_w omega - v [m/s] */
    double mode_freq_pred;     /* wheelset mode of the linearised free wheelset [Hz] */
    double mode_freq;          /* frequency of the largest oscillation (median instantaneous
                                  frequency where the envelope is within 3 dB of its peak), NaN
                                  if the envelope never exceeds the threshold [Hz] */
    double peak_axle_amp;      /* peak envelope of the dynamic axle torque [N m] */
    double peak_axle_amp_t;    /* its time [s] */
    double static_axle_torque; /* axle torque at t = 0 [N m] */
    double iq_per_axle;        /* i1q (noise free, controller frame) band envelope per axle-torque
                                  band envelope at the mode (the torsion band), summed while the
                                  torsion label is on [A/N m]; NaN without oscillation */
    double id_per_axle;        /* same for i1d [A/N m] */
    double iq_per_axle_mech;   /* the same for i1q less the closed loop's response to its
                                  reference, w_c / (s + w_c) i1q*: the transfer from the axle
                                  torque alone, also where i1q* has band content (the
                                  protection's cuts, demand steps; docs/model.md §4.2) [A/N m] */
    double iq_per_axle_pred;   /* torsio_modes' prediction [A/N m] */
    double mode_partner_pred;  /* with a mixed wheelset mode (an avoided crossing, docs/model.md
                                  §6.1): the other branch's frequency, which the torsion band
                                  then also covers [Hz]; NaN (not written) otherwise */
    double t_drop;             /* first Level change [s] (NaN if none) */
    double diq_drop;           /* extreme change of 10 ms-averaged i1q within 150 ms of the
                                  Level drop, against the 50 ms before [A] */
    double did_drop;           /* same for i1d [A] */
    double t_diq_drop;         /* time of that extreme i1q change [s] */
    double t_did_drop;         /* time of that extreme i1d change [s] */
} torsio_sim_truth;

/* What the sensor model added to the measured currents (for benchmarks and oracles). */
#define TORSIO_SIM_MAX_IFLINES (TORSIO_SIM_MAX_LINES + 2 + TORSIO_SIM_MAX_STAT)
typedef enum torsio_ifline_kind {
    TORSIO_IFLINE_INVERTER = 0,  /* k 6 f1, amplitude line_A[k-1] in i1q and in i1d */
    TORSIO_IFLINE_OFFSET = 1,    /* f1, from the phase sensor offsets; constant amplitude */
    TORSIO_IFLINE_GAIN = 2,      /* 2 f1, from unequal sensor gains; amplitude rel |i1| */
    TORSIO_IFLINE_STATIONARY = 3 /* fixed frequency hz (harmonic 0), amplitude stat_A */
} torsio_ifline_kind;
typedef struct torsio_sim_ifline {
    int kind;     /* enum torsio_ifline_kind */
    int harmonic; /* multiple of f1; 0 for a stationary line */
    double amp;   /* amplitude in i1q and in i1d [A] (for GAIN: at the run's mean |i1|) */
    double rel;   /* GAIN: amplitude per A of |i1| [-]; else 0 */
    double hz;    /* STATIONARY: its frequency [Hz]; else 0 */
} torsio_sim_ifline;
typedef struct torsio_sim_sensors {
    double noise_rms; /* white noise added to i1q and to i1d, rms [A] */
    double noise_asd; /* its one-sided amplitude spectral density [A/sqrt(Hz)] */
    double quant_rms; /* ADC quantisation noise lsb / sqrt 12 [A] (0 without ADC) */
    int n_lines;
    torsio_sim_ifline line[TORSIO_SIM_MAX_IFLINES];
} torsio_sim_sensors;

typedef struct torsio_sim_energy { /* the integrals are NaN unless scenario.energy is set */
    double work_motor;             /* integral of M_M omega_R [J] */
    double dissipated;             /* in the chain's dampers [J] */
    double contact;                /* delivered through the wheels to the rail, r_w T omega_W [J] */
    double stored_start;           /* kinetic + strain energy of the chain at t = 0 [J] */
    double stored_end;             /* at the end [J] */
} torsio_sim_energy;

#define TORSIO_SIM_MAX_DETECT 32

typedef struct torsio_sim_result {
    double fs;                    /* sample rate [Hz] */
    int64_t frames;               /* samples per channel */
    float *data[TORSIO_CH_COUNT]; /* physical values, frames each; owned by the result */
    int n_labels;
    torsio_sim_label *labels;    /* owned */
    double antislip_detect_time; /* first detection [s], NaN if never */
    int n_detect;                /* all detections (re-triggers included) */
    double detect_time[TORSIO_SIM_MAX_DETECT];
    double antislip_min_torque; /* lowest command after the first detection [N m] */
    torsio_sim_truth truth;
    torsio_sim_energy energy;
    torsio_sim_sensors sensors;
    torsio_sim_stats stats;
    torsio_scenario scenario; /* copies of what was run */
    torsio_drive drive;
    void *priv_block; /* internal: storage of data[]; do not touch */
    size_t priv_bytes;
} torsio_sim_result;

/* Run a scenario with a drive (NULL drive: the embedded default). Both are copied; nothing the
 * caller passes is kept. On success *out is a new result the caller frees with
 * torsio_sim_result_free, and 0 is returned. On failure *out is NULL, a code is returned and msg
 * (may be NULL; msg_len bytes) says why: validation errors name the key, solver failures give the
 * simulated time and CVODE's reason (or the exhausted step budget, 1e5 + 5e4 per simulated
 * second), an impossible start (torque above the adhesion peak, voltage
 * above the DC link) says so. Every channel is computed, whatever the scenario's write mask,
 * but the optional phase currents (TORSIO_CH_I1A..C): computed only when the mask names one of
 * them, their data NULL otherwise. Memory: 132 bytes per frame for the result (20 s at 5 kHz: 13 MB) plus ~8 MB of
 * post-processing blocks whatever the duration (torsio_sim_run_write keeps no channels at all).
 * Cost: ~0.2 s of one core for the 20 s seed scenario. */
int torsio_sim_run(const torsio_drive *d, const torsio_scenario *sc, torsio_sim_result **out,
                   char *msg, size_t msg_len);

/* Free a result; NULL is a no-op. */
void torsio_sim_result_free(torsio_sim_result *r);

/* ---- traces ------------------------------------------------------------------------------ */

/* Write the selected channels (scenario mask; NULL-data channels skipped) to path, ".flac" (24-bit,
 * per-channel scale) or ".wav" (32-bit float), and the sidecar JSON with the extension replaced
 * by ".json". FLAC holds at most 8 channels per file: further channels go to "<stem>.aux1.flac",
 * "<stem>.aux2.flac", ... listed in the sidecar under "extra_files" (the main file's channels are
 * "channels"). Everything is written to temporary names and renamed at the end; on failure nothing
 * is left. The layout is the trace library's (torsio_trace_write); this adds the simulator's
 * metadata to the sidecar. Returns 0 or a code with msg. */
int torsio_sim_write(const torsio_sim_result *r, const char *path, char *msg, size_t msg_len);

/* Run a scenario and write its trace (as torsio_sim_run then torsio_sim_write, the same files
 * byte for byte) without holding the run in memory: the blocks the simulator produces go to an
 * anonymous spool file beside the output (raw float frames of the selected channels, removed by
 * the system however the process ends) while each channel's peak is tracked; at the end the
 * FLAC/WAV files are encoded from the spool in blocks with the power-of-two scales above those
 * peaks (the one-shot writer's, so nothing is clipped) and committed with the sidecar. Memory:
 * two post-processing blocks of 2.3 s at 5 kHz, the band-pass workspace and the encoders,
 * whatever the duration, plus the wheel-load tables (cubic B-spline over the whole run, 250 Hz:
 * 10-20 kB per simulated second measured: 80 MB resident for 3600 s). Disk: the
 * spool, 4 bytes per selected channel and frame, while running. On success *out (may be NULL) is
 * the result without channel data (data[] all NULL: labels, truth, sensors, protection and
 * solver figures), freed with torsio_sim_result_free. */
int torsio_sim_run_write(const torsio_drive *d, const torsio_scenario *sc, const char *path,
                         torsio_sim_result **out, char *msg, size_t msg_len);

/* Reading traces (torsio_trace_read, torsio_trace_channel, ...) and the sidecar path are in
 * torsio/trace.h. */

#ifdef __cplusplus
}
#endif
#endif
