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
    fprintf(f,
            "usage: torsio plot trace.flac|trace.wav [more traces...] -o fig.png [--family]\n"
            "                   [--title T] [--from T0 --to T1]\n"
            "       torsio plot --family -o fig.png [--drive d.json] [--seed N]\n\n"
            "Draws a trace written by `torsio sim` (its sidecar JSON must sit next to it): slip\n"
            "velocity, axle torque with the torsion envelope, i1q with i1q*, torque command and\n"
            "motor torque against time, slip (red) and torsion (blue) labels shaded.\n"
            "  --family   overlay several traces (legend by Level); with no trace, simulate the\n"
            "             seed scenario for Levels 1, 0.75, 0.5, 0.25, 0 (seed Figs. 11, 14)\n"
            "  --drive D  drive for --family simulations (default: embedded)\n"
            "  --seed N   seed for --family simulations\n"
            "  --title T  figure title\n"
            "  --from T0, --to T1  time axis range [s] (default: the whole trace)\n"
            "  -o FILE    PNG to write\n");
}

#define MAX_TR 16

int torsio_cmd_plot(int argc, char **argv)
{
    const char *out = NULL, *title = NULL, *drive_path = NULL;
    const char *in[MAX_TR];
    int n_in = 0, family = 0;
    long seed = 1;
    double t0 = NAN, t1 = NAN;
    for (int k = 1; k < argc; k++) {
        const char *a = argv[k];
        int more = k + 1 < argc;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if ((strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) && more) {
            out = argv[++k];
        } else if (strcmp(a, "--title") == 0 && more) {
            title = argv[++k];
        } else if (strcmp(a, "--drive") == 0 && more) {
            drive_path = argv[++k];
        } else if (strcmp(a, "--seed") == 0 && more) {
            if (torsio_parse_long(CMD, a, argv[++k], 0, 2147483647L, &seed) != 0)
                return 2;
        } else if (strcmp(a, "--from") == 0 && more) {
            if (torsio_parse_double(CMD, a, argv[++k], &t0) != 0)
                return 2;
        } else if (strcmp(a, "--to") == 0 && more) {
            if (torsio_parse_double(CMD, a, argv[++k], &t1) != 0)
                return 2;
        } else if (strcmp(a, "--family") == 0) {
            family = 1;
        } else if (a[0] == '-' && a[1] != '\0') {
            torsio_err(CMD, "unknown option or missing value: %s", a);
            usage(stderr);
            return 2;
        } else if (n_in < MAX_TR) {
            in[n_in++] = a;
        } else {
            torsio_err(CMD, "at most %d traces", MAX_TR);
            return 2;
        }
    }
    if (!out) {
        torsio_err(CMD, "no output file (-o fig.png)");
        usage(stderr);
        return 2;
    }
    if (!torsio_has_suffix(out, ".png")) {
        torsio_err(CMD, "-o %s: the figure must end in .png", out);
        return 2;
    }
    if (n_in == 0 && !family) {
        torsio_err(CMD, "no trace to plot (or --family to simulate the Level family)");
        usage(stderr);
        return 2;
    }
    char msg[600];
    int rc = 0;
    if (n_in == 0) { /* simulate the family */
        torsio_drive d;
        if (drive_path && torsio_drive_load(drive_path, &d, msg, sizeof msg) != 0) {
            torsio_err(CMD, "drive %s: %s", drive_path, msg);
            return 1;
        }
        if (!drive_path)
            torsio_drive_default(&d);
        static const double levels[5] = {1.0, 0.75, 0.5, 0.25, 0.0};
        torsio_sim_result *res[5] = {0};
        if (sim_run_family(CMD, &d, (uint64_t)seed, levels, 5, 0, res) != 0) {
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
