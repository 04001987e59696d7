/* Simulator speed: the seed scenario of docs/model.md §9 (20 s, Level drop 1 -> 0.25 at 10 s, slow
 * protection, wheel-load variation, sensors, 5 kHz output, all channels, truth and labels) run
 * in-process several times on one thread; prints each run's simulated seconds per wall second
 * (whole torsio_sim_run: set-up, integration, outputs and post-processing) with CVODE's
 * statistics, and the median. Goal (docs/design.md): >= 100x real time on one core.
 * Wall time and this thread's CPU time are both reported: on a shared machine the CPU time is
 * what one core delivers. Usage: torsio_bench_sim [runs] [level] */
#define _POSIX_C_SOURCE 200809L
#include "torsio/sim.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double clk(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    int runs = argc > 1 ? atoi(argv[1]) : 7;
    double level = argc > 2 ? atof(argv[2]) : 0.25;
    if (runs < 1 || runs > 1000)
        runs = 7;
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    if (torsio_scenario_set_drop_level(&sc, level) != 0) {
        fprintf(stderr, "level must be in [0, 1]\n");
        return 2;
    }
    double *x = malloc(sizeof(double) * (size_t)runs);
    double *y = malloc(sizeof(double) * (size_t)runs);
    if (!x || !y)
        return 1;
    printf("seed scenario, Level 1 -> %.2f at 10 s, %.0f s at %.0f Hz output, %d channels\n", level,
           sc.duration, sc.fs, TORSIO_CH_COUNT);
    for (int k = 0; k < runs; k++) {
        torsio_sim_result *r = NULL;
        char msg[600];
        double t0 = clk(CLOCK_MONOTONIC), c0 = clk(CLOCK_THREAD_CPUTIME_ID);
        if (torsio_sim_run(NULL, &sc, &r, msg, sizeof msg) != 0) {
            fprintf(stderr, "run failed: %s\n", msg);
            return 1;
        }
        double wall = clk(CLOCK_MONOTONIC) - t0, cpu = clk(CLOCK_THREAD_CPUTIME_ID) - c0;
        x[k] = sc.duration / wall;
        y[k] = sc.duration / cpu;
        printf("run %d: %.3f s wall (integration %.3f s), %.3f s CPU: %.1fx real time (wall), "
               "%.1fx (CPU); steps %ld, RHS %ld (+%ld for %ld Jacobians), Newton iterations %ld, "
               "error-test failures %ld, re-inits %ld, roots %ld\n",
               k + 1, wall, r->stats.wall, cpu, x[k], y[k], r->stats.steps, r->stats.rhs_evals,
               r->stats.rhs_evals_jac, r->stats.jac_evals, r->stats.nonlin_iters,
               r->stats.err_fails, r->stats.reinits, r->stats.roots);
        torsio_sim_result_free(r);
    }
    qsort(x, (size_t)runs, sizeof *x, cmp);
    qsort(y, (size_t)runs, sizeof *y, cmp);
    printf("median %.1fx real time (wall) over %d runs (min %.1fx, max %.1fx); median %.1fx per "
           "CPU second of this thread; goal >= 100x\n",
           x[runs / 2], runs, x[0], x[runs - 1], y[runs / 2]);
    free(x);
    free(y);
    return 0;
}
