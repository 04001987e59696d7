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

/* Simulate the seed scenario for n Levels (in parallel threads), optionally with the fast
 * protection. res[k] receive new results (NULL on failure). Returns 0, or -1 after printing the
 * first failure naming cmd. */
int sim_run_family(const char *cmd, const torsio_drive *d, uint64_t seed, const double *levels,
                   int n, int fast, torsio_sim_result **res);
#endif
