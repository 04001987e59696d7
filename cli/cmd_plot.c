/* `torsio plot`: the seed's figures from traces with gnuplot: one trace in four panels (slip
 * velocity, axle torque, i1q, torque command, labelled intervals shaded), or the Level family
 * overlaid like seed Figs. 11 and 14, from several traces or simulated on the spot. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "plot.h"
#include "torsio/sim.h"
#include "util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const CMD = "plot";

static void usage(FILE *f)
{
    fprintf(
        f, "usage: torsio plot trace.flac|trace.wav [more traces...] -o FIG [--family]\n"
           "                   [--title T] [--from T0] [--to T1]\n"
           "       torsio plot --family -o FIG [--drive d.json] [--seed N] [-j N] [--quiet]\n\n"
           "Draws a trace written by `torsio sim` (its sidecar JSON must sit next to it): slip\n"
           "velocity, axle torque with the torsion envelope, i1q with i1q*, torque command and\n"
           "motor torque against time, slip (red) and torsion (blue) labels shaded, the anti-slip\n"
           "detection dashed green; legends to the right of the panels. A panel whose channels\n"
           "the trace lacks is left out (with a note).\n"
           "  --family     overlay several traces (legend by Level); with no trace, simulate the\n"
           "               seed scenario for Levels 1, 0.75, 0.5, 0.25, 0 (seed Figs. 11, 14)\n"
           "  --drive D    drive for --family simulations (default: embedded)\n"
           "  --seed N     seed for --family simulations\n"
           "  -j, --jobs N simulations run at once for --family (default: the number of cores)\n"
           "  --quiet      no progress bar\n"
           "  --title T    figure title\n"
           "  --from T0, --to T1  time axis range [s] (default: the whole trace); must overlap\n"
           "               the trace\n"
           "  -o FILE      figure to write: .png, .svg or .pdf (by the extension)\n\n"
           "Exit status: 0 figure written, 1 a trace, a simulation or gnuplot failed (the\n"
           "message says why), 2 usage error.\n");
}

#define MAX_TR 16

int torsio_cmd_plot(int argc, char **argv)
{
    torsio_common_opts co = {.seed = 1, .jobs = torsio_ncpu()};
    const char *title = NULL;
    const char *in[MAX_TR];
    int n_in = 0, family = 0;
    double t0 = NAN, t1 = NAN;
    enum { O_TITLE = 256, O_FROM, O_TO, O_FAMILY };
    static const struct option longopts[] = {
        TORSIO_LONGOPT_HELP,
        TORSIO_LONGOPT_OUTPUT,
        {"title", required_argument, NULL, O_TITLE},
        TORSIO_LONGOPT_DRIVE,
        TORSIO_LONGOPT_SEED,
        {"from", required_argument, NULL, O_FROM},
        {"to", required_argument, NULL, O_TO},
        {"family", no_argument, NULL, O_FAMILY},
        TORSIO_LONGOPT_JOBS,
        TORSIO_LONGOPT_QUIET,
        {NULL, 0, NULL, 0},
    };
    int c, st = 0;
    while ((c = torsio_getopt(CMD, &st, argc, argv, "ho:j:", longopts)) != -1) {
        switch (c) {
        case 'h': usage(stdout); return TORSIO_EXIT_OK;
        case O_TITLE: title = optarg; break;
        case O_FAMILY: family = 1; break;
        case O_FROM:
            if (torsio_parse_double(CMD, "--from", optarg, &t0) != 0)
                return TORSIO_EXIT_USAGE;
            break;
        case O_TO:
            if (torsio_parse_double(CMD, "--to", optarg, &t1) != 0)
                return TORSIO_EXIT_USAGE;
            break;
        default:
            if (torsio_common_option(CMD, c, optarg, &co) <= 0)
                return TORSIO_EXIT_USAGE;
        }
    }
    const char *out = co.out, *drive_path = co.drive;
    long seed = co.seed;
    int jobs = co.jobs, quiet = co.quiet;
    for (int k = optind; k < argc; k++) {
        if (n_in == MAX_TR) {
            torsio_err(CMD, "at most %d traces", MAX_TR);
            return TORSIO_EXIT_USAGE;
        }
        in[n_in++] = argv[k];
    }
    if (!out) {
        torsio_err(CMD, "no output file (-o fig.png, .svg or .pdf; usage: torsio plot --help)");
        return TORSIO_EXIT_USAGE;
    }
    if (!torsio_plot_ext_ok(out)) {
        torsio_err(CMD, "-o %s: the figure must end in .png, .svg or .pdf", out);
        return TORSIO_EXIT_USAGE;
    }
    if (isfinite(t0) && isfinite(t1) && !(t1 > t0)) {
        torsio_err(CMD, "--from %g --to %g: the range is empty (--to must exceed --from)", t0, t1);
        return TORSIO_EXIT_USAGE;
    }
    if (n_in == 0 && !family) {
        torsio_err(CMD, "no trace to plot (or --family to simulate the Level family)");
        return TORSIO_EXIT_USAGE;
    }
    if (drive_path && n_in > 0)
        torsio_err(CMD, "note: --drive only applies to --family simulations; the traces are "
                        "drawn as recorded");
    if (!torsio_have_gnuplot()) { /* before reading or simulating anything */
        torsio_err(CMD, "gnuplot is not installed (Debian: apt-get install gnuplot-nox; ./run "
                        "demo installs it): no figure written");
        return TORSIO_EXIT_FAIL;
    }
    for (int k = 0; k < n_in; k++)
        if (torsio_check_not_dir(CMD, "trace", in[k]) != 0)
            return TORSIO_EXIT_FAIL;
    if (torsio_check_not_dir(CMD, "drive", drive_path))
        return TORSIO_EXIT_FAIL;
    {
        /* Before any work: the figure is writable and is neither a trace nor a sidecar given. */
        const char *ins[2 * MAX_TR + 1];
        char side[MAX_TR][4200];
        size_t n_ins = 0;
        for (int k = 0; k < n_in; k++) {
            ins[n_ins++] = in[k];
            if (torsio_trace_sidecar_path(in[k], side[k], sizeof side[k]) == 0)
                ins[n_ins++] = side[k];
        }
        ins[n_ins++] = torsio_path_exists(drive_path) ? drive_path : NULL;
        const char *outs[1] = {out};
        if (torsio_check_outputs(CMD, outs, 1, ins, n_ins) != 0)
            return TORSIO_EXIT_FAIL;
    }
    char msg[600];
    int rc = 0;
    if (n_in == 0) { /* simulate the family */
        torsio_drive d;
        if (drive_path && torsio_drive_load(drive_path, &d, msg, sizeof msg) != 0) {
            torsio_err(CMD, "drive %s", msg); /* msg begins with the path */
            return 1;
        }
        if (!drive_path)
            torsio_drive_default(&d);
        static const sim_family_run runs[5] = {{1.0, 0}, {0.75, 0}, {0.5, 0}, {0.25, 0}, {0.0, 0}};
        torsio_sim_result *res[5] = {0};
        if (sim_run_family(CMD, &d, (uint64_t)seed, runs, 5, jobs, quiet, res) != 0) {
            for (int k = 0; k < 5; k++)
                torsio_sim_result_free(res[k]);
            return 1;
        }
        torsio_trace views[5];
        const torsio_trace *tp[5];
        static char names[5][TORSIO_CH_COUNT][32];
        static char units[5][TORSIO_CH_COUNT][16];
        float *data[5][TORSIO_CH_COUNT];
        for (int k = 0; k < 5; k++) {
            sim_trace_view(res[k], &views[k], names[k], units[k], data[k]);
            tp[k] = &views[k];
        }
        rc = sim_plot_family(CMD, tp, 5, out,
                             title ? title : "Seed scenario: Level drop at 10 s (Levels 1 .. 0)",
                             t0, t1);
        for (int k = 0; k < 5; k++)
            torsio_sim_result_free(res[k]);
        return rc ? 1 : 0;
    }
    torsio_trace *tr[MAX_TR] = {0};
    for (int k = 0; k < n_in && !rc; k++)
        if (torsio_trace_read(in[k], &tr[k], msg, sizeof msg) != 0) {
            torsio_err(CMD, "%s", msg);
            rc = 1;
        }
    if (!rc) {
        if (n_in == 1 && !family) {
            char def[600];
            snprintf(def, sizeof def, "%s", in[0]);
            rc = sim_plot_trace(CMD, tr[0], out, title ? title : def, t0, t1) ? 1 : 0;
        } else {
            rc = sim_plot_family(CMD, (const torsio_trace *const *)tr, n_in, out,
                                 title ? title : "Level family", t0, t1)
                     ? 1
                     : 0;
        }
    }
    for (int k = 0; k < n_in; k++)
        torsio_trace_free(tr[k]);
    return rc;
}
