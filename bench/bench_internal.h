/* Internals of torsio_benchlib shared between its files: the traces of a benchmark set (from a
 * dataset manifest or a directory) with what the harness needs from their sidecars, and the
 * detectors under test behind one interface. Not installed. */
#ifndef TORSIO_BENCH_INTERNAL_H
#define TORSIO_BENCH_INTERNAL_H

#include "torsio/bench.h"
#include "torsio/detect.h"
#include "torsio/drive.h"
#include "torsio/sim.h"
#include "torsio/trace.h"

#include <stdarg.h>

void bench_msg(char *msg, size_t len, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* One entry of a benchmark set. */
typedef struct bench_item {
    char path[4096];
    char split[32];        /* "tune", "test", or "" when the set has no split */
    char drive[64];        /* the manifest's drive name, "" if unknown */
    char protection[16];   /* the manifest's params.protection, "" if unknown */
    double drop_level;     /* params.drop_level, NaN if unknown */
    double wear;           /* params.wear, NaN if unknown */
    double base_wheels[4]; /* J_Wl, J_Wr [kg m^2] and r_w [m] of the dataset's drive before its
                              wear: the manifest entry's wheels_new (generators from round 22
                              write them; [3] = 1 then), else the set's spec.json (a builtin
                              drive, or a drive file whose copies perturb no wheel parameter;
                              [3] = 0); NaN if unknown */
} bench_item;

/* List the traces of dir: its manifest.json (entries with a trace path and optional split and
 * status; failed entries skipped) or, without one, every .flac/.wav with a sidecar. *items is
 * malloc'd. Returns 0 or -1 with msg. */
int bench_list(const char *dir, bench_item **items, int *n, char *msg, size_t len);

/* A trace and what the harness reads from its sidecar. */
typedef struct bench_trace {
    torsio_trace *t;
    double fs;
    int64_t n;
    const float *iq, *id, *iq_ref, *env, *ifreq, *v, *f1, *iq_true;
    const float *iq_mode_env; /* the noise-free i1q's envelope at the mode [A], if written */
    torsio_scenario sc;
    int have_sc;
    torsio_drive drive; /* as simulated */
    int have_drive;
    torsio_drive det_drive;  /* as handed to the detectors: the drive file's controller, or with
                               simulated_controller the one the scenario ran
                               (torsio_scenario_control_drive), and the wear the dataset applied
                               undone (bench_trace_unwear), since a user knows the vehicle, not
                               the state of its wheels */
    double iq_per_axle;      /* [A per N m]: measured by the simulator, else its prediction */
    double iq_per_axle_pred; /* the linear model's [A per N m] (baselines use this) */
    double iq_per_axle_mech; /* measured on i1q less the loop's response to i1q* (the transfer
                                the axle torque alone drives; docs/model.md §4.2), NaN if the
                                simulator did not record it [A per N m] */
    double t_drop;           /* first Level change [s], NaN if none */
    double as_time[TORSIO_SIM_MAX_DETECT]; /* the protection's detections [s] */
    int n_as;
    double as_delay;       /* its reaction delay [s] */
    double noise_rms;      /* white sensor noise in i1q [A] */
    double noise_density;  /* one-sided noise density at the mode in i1q [A^2/Hz] */
    const char *noise_how; /* how noise_density was found */
    int n_lines;           /* interference lines the simulator added (sidecar sensors.lines) */
    int line_harm[8];      /* multiple of f1 */
    double line_amp[8];    /* amplitude in i1q [A] */
    torsio_bench_label *labels;
    int n_labels;
    const float *ia, *ib, *ic; /* phase currents i1a, i1b, i1c (simulator's optional channels;
                                  NULL if not written; ic NULL: two sensors) */
} bench_trace;

/* simulated_controller 0: the detectors get the drive file's controller (det_drive's control
 * section as the sidecar's drive says, whatever the scenario's motor.* keys ran); 1: the
 * controller the scenario ran (torsio_bench_accuracy's option of that name). */
int bench_trace_load(const char *path, int simulated_controller, bench_trace *bt, char *msg,
                     size_t len);
void bench_trace_free(bench_trace *bt);

/* Undo a dataset's wheel wear w in [0, 1] (params.wear) in det_drive. Wheels the manifest gives
 * (bench_item base_wheels with [3] = 1: the generator's wheels_new) are used as they are, whatever
 * rule wore them. Sets made before round 22 have none; their generator moved J_W and r_w that
 * fraction of the way to the embedded worn wheels, so below w = 0.999 the wheels are inverted from
 * the simulated ones by that rule; from there on (w = 1 makes them the embedded worn wheels
 * whatever the drive) the set's base wheels (NULL or NaN: unknown) are used, and when they are
 * unknown det_drive keeps the simulated wheels, the only ones known. NaN or 0: det_drive stays
 * the simulated drive. */
void bench_trace_unwear(bench_trace *bt, double w, const double *base_wheels);

/* Detectors under test. */
enum {
    BENCH_DET_TORSIO,       /* torsio's detector, i1q alone */
    BENCH_DET_TORSIO3,      /* torsio's detector, i1q + i1d + i1q* */
    BENCH_DET_BANDPASS,     /* band-pass + 50 ms RMS + threshold */
    BENCH_DET_STFT,         /* STFT peak + threshold */
    BENCH_DET_PROTECTION,   /* the simulator's speed-based protection (slip) */
    BENCH_DET_PHASES,       /* torsio's detector on i1q rebuilt from the phase currents */
    BENCH_DET_TORSIO_LINES, /* torsio's detector, i1q alone, the sidecar's stationary sensor
                               lines (sensors.lines) listed as known lines (lines_hz) */
    BENCH_NDET
};

extern const char *const bench_det_name[BENCH_NDET];
extern const char *const bench_det_what[BENCH_NDET];

/* Parse a comma-separated list (NULL: all) into sel[BENCH_NDET]. -1 with msg on an unknown
 * name. */
int bench_det_select(const char *list, int sel[BENCH_NDET], char *msg, size_t len);

/* Run torsio's detector over a trace with a false-alarm target; flags appended to *out (n, cap
 * grown). Returns 0 or -1 with msg. */
typedef struct bench_flags {
    torsio_bench_flag *v;
    int n, cap;
    unsigned char *unx; /* torsio: 1 where flag k is an unexplained stationary tone
                           (TORSIO_EVD_UNEXPLAINED); NULL or ucap entries */
    int ucap;
} bench_flags;

int bench_flags_push(bench_flags *f, const torsio_bench_flag *x);
void bench_flags_free(bench_flags *f);

int bench_run_torsio(const bench_trace *bt, int three, double fa_per_h, bench_flags *out,
                     double band[3], char *msg, size_t len);
/* The same with the sidecar's stationary sensor lines (sensors.lines) as the config's known
 * lines when lines is 1. */
int bench_run_torsio_lines(const bench_trace *bt, int three, int lines, double fa_per_h,
                           bench_flags *out, double band[3], char *msg, size_t len);
/* 1 if flag k of f is an unexplained stationary tone (torsio's TORSIO_EVD_UNEXPLAINED). */
int bench_flag_unexplained(const bench_flags *f, int k);

/* The same on the --phases path of torsio detect (torsio/phase.h): i1q and f1 rebuilt from the
 * phase currents i1a, i1b (, i1c) with the detector drive's id0 = psi2_ref / Lh, the transform's
 * f1 handed to the detector every 10 ms on the absolute sample grid. -1 with msg if the trace
 * has no phase currents. */
int bench_run_torsio_phases(const bench_trace *bt, double fa_per_h, bench_flags *out, char *msg,
                            size_t len);

/* The band torsio's detector plans for this trace's drive: lo, hi, predicted mode [Hz], and its
 * warm-up [samples] (may be NULL), before which no detector's flag counts: the baselines are held
 * to it too, so that no filter's start-up transient is scored. */
int bench_band(const bench_trace *bt, double band[3], int64_t *warmup);

/* Baseline statistic tracks (amplitude [A]) and frequency (NULL for the band-pass). */
int bench_baseline_track(const bench_trace *bt, int det, const double band[3], float *stat,
                         float *freq);

/* Smallest i1q amplitude the torsion limit means for this trace [A] (5 kN m through the model). */
double bench_limit_A(const bench_trace *bt);

/* Percentile (0..100) of v[n] (sorted copy); NaN for n = 0. */
double bench_pct(const double *v, int n, double p);

#endif
