/* Figures of traces with gnuplot (seed Figs. 10-15): one trace in four panels, or a Level family
 * overlaid. Shared by `torsio plot` and `torsio demo`. */
#ifndef TORSIO_SIM_PLOT_H
#define TORSIO_SIM_PLOT_H

#include "torsio/detect.h"
#include "torsio/recording.h"
#include "torsio/sim.h"

#include <stddef.h>

/* One trace: slip velocity, axle torque (with the torsion envelope), i1q (with i1q*), torque
 * command and motor torque against time; slip (red) and torsion (blue) labels shaded. Writes
 * png atomically; the time axis spans [t0, t1] (NaN: the whole trace). Returns 0, or -1 after
 * printing a message naming cmd. */
int sim_plot_trace(const char *cmd, const torsio_trace *t, const char *png, const char *title,
                   double t0, double t1);

/* Several traces overlaid (slip velocity, axle torque, i1q), legend by Level. */
int sim_plot_family(const char *cmd, const torsio_trace *const *t, int n, const char *png,
                    const char *title, double t0, double t1);

/* A trace view of an in-memory result (no copy: the trace points into r). */
void sim_trace_view(const torsio_sim_result *r, torsio_trace *t, char (*names)[32],
                    char (*units)[16], float **data);

/* One run of a family: the seed scenario at a Level, with the slow or the fast protection. */
typedef struct sim_family_run {
    double level;
    int fast;
} sim_family_run;

/* Simulate the seed scenario for n runs on at most jobs threads at once (jobs >= 1), with a
 * progress bar on a terminal (progress.h; silent if quiet). res[k] receive new results (NULL on
 * failure). The results do not depend on jobs. Returns 0, or -1 after printing the first failure
 * naming cmd. */
int sim_run_family(const char *cmd, const torsio_drive *d, uint64_t seed,
                   const sim_family_run *runs, int n, int jobs, int quiet, torsio_sim_result **res);

/* `torsio detect --plot`: one point of the tracker's history (a bucket of frames). */
typedef struct detect_plot_pt {
    double t;                     /* [s] bucket end */
    float lo, hi, mean;           /* i1q over the bucket [A]; NaN if the bucket was all gap */
    float freq, amp, noise, axle; /* the tracker at the bucket end */
} detect_plot_pt;

#define DETECT_PLOT_MAX_SHADES 4000      /* shaded intervals drawn at most */
#define DETECT_COLOR_WARNING   "#ff7f0e" /* early-warning flags (slip and torsion: util.h) */

/* i1q (min/max/mean per bucket), the tracked frequency with the band, and the amplitude with
 * the noise floor, in three panels; events shaded (torsion full height, slip and warning as lanes
 * at the bottom) and sidecar labels as lanes at the top, in the shared colours; legends to the
 * right of the panels. The format follows fig's extension (.png, .svg, .pdf); written to a
 * temporary name and renamed, so a failure leaves nothing. Event times are t0 + index / rate.
 * Returns 0, or -1 after a message naming cmd. */
int detect_plot(const char *cmd, const char *fig, const detect_plot_pt *pt, size_t npt,
                const torsio_event *ev, size_t nev, const torsio_rec_label *lab, size_t nlab,
                double t0, double rate, double band_lo, double band_hi, const char *title);
#endif
