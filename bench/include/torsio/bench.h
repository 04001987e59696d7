/* torsio benchmark library (torsio_benchlib): the harness behind `torsio bench`. It matches the
 * flags a detector raises against the labelled intervals of simulated traces, computes the
 * theoretical latency limits (the sequential-detection bound of Lorden 1971 / Lai 1998 and the
 * fixed-window Neyman-Pearson bound, Kay vol. 2 ch. 4), runs the baseline detectors (band-pass
 * + RMS envelope + threshold, an STFT peak detector) beside torsio's detector, and measures speed.
 * Everything here is offline evaluation code: it allocates freely, and it never prints except
 * into the FILE a caller hands it. The torsio program (cli/cmd_bench.c) parses options and runs
 * gnuplot on the scripts this library writes. */
#ifndef TORSIO_BENCH_H
#define TORSIO_BENCH_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Kinds, numbered as the simulator's labels (torsio_label_kind). */
enum { TORSIO_BENCH_SLIP = 0, TORSIO_BENCH_TORSION = 1, TORSIO_BENCH_KINDS = 2 };

/* A labelled interval [start, end) in samples. */
typedef struct torsio_bench_label {
    int kind;
    int64_t start, end;
} torsio_bench_label;

/* A flag as a detector raised it: start is the detection time (the sample after the one whose
 * processing raised it), end the sample at which it cleared (-1: still raised at the end). */
typedef struct torsio_bench_flag {
    int kind;
    int64_t start, end;
    double freq_hz;  /* estimated mode frequency [Hz]; 0 or NaN if none */
    double amp_A;    /* estimated i1q amplitude [A]; NaN if none */
    double axle_kNm; /* estimated axle-torque amplitude [kN m]; NaN if none */
} torsio_bench_flag;

/* The matching rule, the same for every detector: a flag of kind K hits a label of kind K if it
 * is raised (its start) inside [label.start - before, label.end + grace]; a label's detection is
 * the earliest such flag; a flag whose start lies in no such window of its kind is a false
 * alarm. Flags still raised from before a window do not count for it (they are false alarms). */
typedef struct torsio_bench_rule {
    double before_s;  /* how early a flag may come before the label onset [s] */
    double grace_s;   /* how late after the label end it still counts [s]; labels of a kind
                         closer than this are one event (torsio_bench_merge_labels) */
    double min_len_s; /* events shorter than this are reported apart (the detectors' minimum
                         duration; flags near them are not false alarms) [s] */
} torsio_bench_rule;

#define TORSIO_BENCH_BEFORE_S  0.5
#define TORSIO_BENCH_GRACE_S   0.5
#define TORSIO_BENCH_MIN_LEN_S 0.1

void torsio_bench_rule_default(torsio_bench_rule *r);

/* Match the flags of one kind against the labels of that kind (other kinds are ignored).
 * hit[i] (n_labels entries, caller's array) gets the index into flags of label i's detection,
 * or -1. Returns the number of false alarms. *outside (may be NULL) gets the number of samples
 * of [0, n_samples) outside every label window of this kind, the time false alarms are counted
 * over. Labels and flags may come in any order. */
int torsio_bench_match(const torsio_bench_label *labels, int n_labels,
                       const torsio_bench_flag *flags, int n_flags, int kind, double fs,
                       int64_t n_samples, const torsio_bench_rule *rule, int *hit,
                       int64_t *outside);

/* Labels of the same kind whose gap is at most gap samples become one event (the envelope of an
 * oscillation near the limit crosses it again and again): in place, sorted by kind and start;
 * returns the new count. */
int torsio_bench_merge_labels(torsio_bench_label *labels, int n, int64_t gap);

/* Labels of a kind that a flag raised before their window covers (still raised at the onset):
 * cover[i] = that flag's index, else -1. Such a label was flagged, with no latency of its own. */
void torsio_bench_cover(const torsio_bench_label *labels, int n_labels,
                        const torsio_bench_flag *flags, int n_flags, int kind, double fs,
                        const torsio_bench_rule *rule, int *cover);

/* Samples of [lo, hi) during which some flag of the kind is raised (the union of the flags; a
 * flag with end -1 is raised up to n_samples): how much of a label the flags cover. */
int64_t torsio_bench_flagged_in(const torsio_bench_flag *flags, int n_flags, int kind, int64_t lo,
                                int64_t hi, int64_t n_samples);

/* ---- the latency limits --------------------------------------------------------------------- */

/* Sequential detection (CUSUM, Page 1954) of a change whose Kullback-Leibler information rate is
 * I [1/s] under a false-alarm constraint of one per T_fa seconds on average: Lorden's (1971)
 * asymptotic lower bound, with Lai's (1998) first-order term, on the worst-case mean delay,
 * D = (ln(T_fa I) - 1) / I [s]. For a sinusoid of amplitude a in white noise of one-sided
 * density N0 [A^2/Hz], I = C/N0 with C = a^2/2. NaN if I or T_fa is not positive, or
 * T_fa I <= e (no meaningful bound: the change is too weak to detect within T_fa). */
double torsio_bench_cusum_delay(double I_per_s, double T_fa_s);

/* Fixed-window Neyman-Pearson bound: the shortest window T [s] in which the optimal test for a
 * known signal in white Gaussian noise (Kay vol. 2, eq. 4.14: P_D = Q(Q^-1(P_FA) - sqrt(d^2)),
 * d^2 = 2 E/N0 = 2 I T) reaches P_D = pd with one false alarm per T_fa seconds (P_FA = T/T_fa
 * per window). NaN if no window up to T_fa does. */
double torsio_bench_np_window(double I_per_s, double T_fa_s, double pd);

/* Q^-1(p), the upper-tail standard normal quantile, for p in (0, 1); NaN outside. */
double torsio_bench_qinv(double p);

/* The sequential bound for a change whose information rate varies along the label (a growing
 * oscillation): the shortest D with int_0^D I(t) dt >= ln(T_fa Ibar(D)) - 1, Ibar the mean
 * over [0, D]; I[k] at sample k after the onset (n samples at rate fs). Equals
 * torsio_bench_cusum_delay for constant I. NaN if not reached within the n samples. */
double torsio_bench_cusum_delay_varying(const double *I_per_s, int64_t n, double fs, double T_fa_s);

/* ---- baselines ------------------------------------------------------------------------------ */

/* Second-order band-pass section (RBJ cookbook, constant 0 dB peak gain), direct form II
 * transposed: the baselines' filter. */
typedef struct torsio_bench_biquad {
    double b0, b1, b2, a1, a2, z1, z2;
} torsio_bench_biquad;

void torsio_bench_biquad_bandpass(torsio_bench_biquad *q, double fs, double f0, double Q);
double torsio_bench_biquad_run(torsio_bench_biquad *q, double x);

/* Band-pass + RMS envelope (industry practice): two cascaded second-order band-passes centred at
 * sqrt(lo hi) with bandwidth hi - lo, the RMS over rms_s seconds, times sqrt(2) so that it reads
 * the amplitude of a sinusoid [A]. Causal. out[n]. Returns 0, -1 on bad arguments. */
int torsio_bench_bandpass_env(const float *x, int64_t n, double fs, double lo, double hi,
                              double rms_s, float *out);

/* STFT peak detector without the linear model: Hann windows of win_s seconds every hop_s
 * seconds (FFTW r2c), the strongest bin in [lo, hi] Hz as an amplitude [A] (coherent gain of
 * the window removed, the window's mean subtracted first) and its frequency by parabolic
 * interpolation. The value of a window is held from its last sample to the next window's, so the
 * track is causal. amp[n], freq[n] (freq may be NULL). Returns 0, -1 on bad arguments or
 * allocation failure. */
int torsio_bench_stft_peak(const float *x, int64_t n, double fs, double lo, double hi, double win_s,
                           double hop_s, float *amp, float *freq);

/* held[i] = min of stat over the last hold samples (i - hold + 1 .. i; fewer at the start), so
 * held > th exactly when stat has been above th for hold samples. In place allowed. */
void torsio_bench_hold_min(const float *stat, int64_t n, int64_t hold, float *held);

/* Flags from a held statistic: raised when held > th, cleared when held <= th for hold samples
 * (hysteresis in time). freq (may be NULL) is reported at the flag's peak. Returns the number of
 * flags written (at most cap; more are dropped and counted in *dropped if not NULL). */
int torsio_bench_flags_from(const float *held, const float *stat, const float *freq, int64_t n,
                            int64_t hold, double th, int kind, torsio_bench_flag *out, int cap,
                            int *dropped);

/* Up-crossing counts of a held statistic at levels lv[0..nl-1] (ascending): cnt[j] += number of
 * raises held > lv[j] would give. Accumulates, so several traces add up. */
void torsio_bench_upcross(const float *held, int64_t n, const double *lv, int nl, double *cnt);

/* Threshold for a false-alarm budget [1/h] from up-crossing counts over hours of nominal data:
 * where the counted rate is above the budget at some level and falls to it, the interpolated
 * level; beyond the data, extrapolated by a least-squares fit of ln(rate) against level^2 (the
 * Rice/Rayleigh tail of a Gaussian envelope) over the levels with at least 3 crossings; never
 * below the highest level that was crossed. NaN without data. */
double torsio_bench_threshold(const double *lv, const double *cnt, int nl, double hours,
                              double budget_per_h);

/* ---- the harness ---------------------------------------------------------------------------- */

typedef struct torsio_bench_accuracy_opts {
    const char *dir;       /* dataset directory (manifest.json) or a directory of traces */
    const char *tune_dir;  /* NULL: the manifest's tune split, else the nominal traces of dir */
    const char *detectors; /* comma-separated names, NULL: all */
    const char *plots_dir; /* NULL: no plots */
    double budget_per_h;   /* false-alarm budget [1/h] (default 0.1) */
    torsio_bench_rule rule;
    int json;                 /* 1: JSON on out instead of Markdown */
    int max_traces;           /* 0: all */
    int simulated_controller; /* 1: the detectors get the current controller the scenario ran
                                 (its motor.* keys over the drive file's; bench_trace det_drive),
                                 0: the drive file's */
    FILE *out, *log;          /* report; progress and warnings (log may be NULL) */
} torsio_bench_accuracy_opts;

void torsio_bench_accuracy_defaults(torsio_bench_accuracy_opts *o);

/* Run the accuracy benchmark. Returns 0, or -1 with a message in msg (nothing written to
 * plots_dir then). The gnuplot scripts are written to plots_dir as *.gp next to their data. */
int torsio_bench_accuracy(const torsio_bench_accuracy_opts *o, char *msg, size_t msg_len);

/* The detector names torsio_bench_accuracy knows, comma-separated. */
const char *torsio_bench_detector_names(void);

/* The acceptance procedure of the detector tests as a table, one column per detector. */
int torsio_bench_synth(FILE *out, int json, const char *detectors, char *msg, size_t msg_len);

typedef struct torsio_bench_speed_opts {
    int runs;       /* repeats; the median is reported (default 5) */
    double seconds; /* signal length per detector run [s] (default 60) */
    int sim;        /* 1: also the simulator (seed scenario) */
    int dataset;    /* 1: also dataset generation */
    int json;
    FILE *out, *log;
} torsio_bench_speed_opts;

void torsio_bench_speed_defaults(torsio_bench_speed_opts *o);
int torsio_bench_speed(const torsio_bench_speed_opts *o, char *msg, size_t msg_len);

#ifdef __cplusplus
}
#endif
#endif
