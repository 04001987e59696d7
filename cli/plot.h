/* Figures of traces with gnuplot (seed Figs. 10-15): one trace in four panels, or a Level family
 * overlaid. Shared by `torsio plot` and `torsio demo`. */
#ifndef TORSIO_SIM_PLOT_H
#define TORSIO_SIM_PLOT_H

#include "torsio/sim.h"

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
#endif
