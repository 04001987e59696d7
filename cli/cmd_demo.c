/* `torsio demo`: the seed scenario of MODEL.md §9 for the Level family (1, 0.75, 0.5, 0.25, 0)
 * with the slow protection, and Levels 0.25 and 0 with the fast one; a short report against the
 * reference figures of MODEL.md §4 and §9, the detector on each run (demo_detect.c), the figures. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "demo_detect.h"
#include "plot.h"
#include "torsio/sim.h"
#include "util.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *const CMD = "demo";

static void usage(FILE *f)
{
    fprintf(f,
            "usage: torsio demo [-o DIR] [--drive d.json|default|worn] [--seed N] [--traces]\n"
            "                   [--no-plots]\n\n"
            "Simulates the seed scenario (MODEL.md §9: 20 s at maximum torque from 5 m/s, Level\n"
            "drop at 10 s) for Levels 1, 0.75, 0.5, 0.25, 0 with the slow anti-slip protection\n"
            "and for 0.25 and 0 with the fast one, prints per run the peak slip velocity, the\n"
            "oscillation frequency, the peak axle-torque amplitude and the anti-slip detection\n"
            "time, the currents' response against MODEL.md §4, and writes the figures.\n"
            "  -o DIR      output directory (default torsio-demo)\n"
            "  --drive D   drive description (default: embedded)\n"
            "  --seed N    random seed (default 1)\n"
            "  --traces    also write every trace (DIR/level_L.flac + .json)\n"
            "  --no-plots  no figures\n");
}

static void fmt(char *b, size_t n, double x, const char *f)
{
    if (isfinite(x))
        snprintf(b, n, f, x);
    else
        snprintf(b, n, "-");
}

#define NRUN 7

/* The axle-torque -> current transfer at the mode without torque changes: the wheelset released
 * from an axle twist with no contact (the free wheels of torsio modes) at a constant 2 kN m, so
 * that no ramp of the protection leaks into the band. tau < 0 / ff < 0: the drive's values. */
static int free_transfer(const torsio_drive *d, double tau, int ff, double *iq, double *id)
{
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = 1.5;
    sc.v0 = 10.0;
    sc.M_start = sc.M_demand = 2000.0;
    sc.adhesion = TORSIO_SIM_ADH_NONE;
    sc.q_rms = 0.0;
    sc.antislip = 0;
    sc.n_points[0] = sc.n_points[1] = 1;
    sc.points[0][0].level = sc.points[1][0].level = 1.0;
    sc.axle_twist0 = 2e-3;
    sc.tau_speed = tau;
    sc.speed_ff = ff;
    torsio_sim_result *r = NULL;
    char msg[600];
    if (torsio_sim_run(d, &sc, &r, msg, sizeof msg) != 0) {
        torsio_err(CMD, "free-oscillation run: %s", msg);
        return -1;
    }
    *iq = r->truth.iq_per_axle;
    *id = r->truth.id_per_axle;
    torsio_sim_result_free(r);
    return 0;
}

int torsio_cmd_demo(int argc, char **argv)
{
    const char *dir = "torsio-demo", *drive_path = NULL;
    long seed = 1;
    int traces = 0, plots = 1;
    for (int k = 1; k < argc; k++) {
        const char *a = argv[k];
        int more = k + 1 < argc;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if ((strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) && more) {
            dir = argv[++k];
        } else if (strcmp(a, "--drive") == 0 && more) {
            drive_path = argv[++k];
        } else if (strcmp(a, "--seed") == 0 && more) {
            if (torsio_parse_long(CMD, a, argv[++k], 0, 2147483647L, &seed) != 0)
                return 2;
        } else if (strcmp(a, "--traces") == 0) {
            traces = 1;
        } else if (strcmp(a, "--no-plots") == 0) {
            plots = 0;
        } else {
            torsio_err(CMD, "unknown option or missing value: %s", a);
            usage(stderr);
            return 2;
        }
    }
    char msg[600];
    torsio_drive d;
    if (drive_path) {
        if (torsio_drive_load(drive_path, &d, msg, sizeof msg) != 0) {
            torsio_err(CMD, "drive %s: %s", drive_path, msg);
            return 1;
        }
    } else {
        torsio_drive_default(&d);
    }
    if ((plots || traces) && mkdir(dir, 0777) != 0 && errno != EEXIST) {
        torsio_err(CMD, "%s: %s", dir, strerror(errno));
        return 1;
    }

    static const double levels[NRUN] = {1.0, 0.75, 0.5, 0.25, 0.0, 0.25, 0.0};
    torsio_sim_result *res[NRUN] = {0};
    int rc = sim_run_family(CMD, &d, (uint64_t)seed, levels, 5, 0, res);
    if (rc == 0)
        rc = sim_run_family(CMD, &d, (uint64_t)seed, levels + 5, 2, 1, res + 5);
    if (rc != 0) {
        for (int k = 0; k < NRUN; k++)
            torsio_sim_result_free(res[k]);
        return 1;
    }

    printf("Seed scenario (MODEL.md §9): %s, %.0f s from %.1f m/s at %.0f N m, Level drop at "
           "%.1f s; drive \"%s\"; seed %ld\n\n",
           "both wheels", res[0]->scenario.duration, res[0]->scenario.v0, d.M_max,
           res[3]->truth.t_drop, d.name, seed);
    printf("Level  protection  peak slip   oscillation  peak axle-torque  anti-slip   sim time\n"
           "                   [m/s]       [Hz]         amplitude [kN m]  detect [s]  [s]\n");
    double total_wall = 0.0, total_sim = 0.0;
    for (int k = 0; k < NRUN; k++) {
        const torsio_sim_result *r = res[k];
        char a[32], b[32], c[32], e[32];
        fmt(a, sizeof a, r->truth.peak_slip_velocity, "%.3f");
        fmt(b, sizeof b, r->truth.mode_freq, "%.2f");
        fmt(c, sizeof c, 1e-3 * r->truth.peak_axle_amp, "%.1f");
        fmt(e, sizeof e, r->antislip_detect_time, "%.3f");
        printf("%-6.2f %-11s %-11s %-12s %-17s %-11s %.3f\n", levels[k], k < 5 ? "slow" : "fast", a,
               b, c, e, r->stats.wall);
        total_wall += r->stats.wall;
        total_sim += r->scenario.duration;
    }
    printf("(wheelset mode predicted by torsio modes: %.2f Hz; torsion label threshold %.1f kN m;"
           " %.0f s simulated in %.2f s of integration)\n\n",
           res[0]->truth.mode_freq_pred, 1e-3 * res[0]->scenario.torsion_threshold, total_sim,
           total_wall);

    printf("Currents against MODEL.md §4 (controller-frame currents, noise free):\n");
    {
        static const struct {
            double tau;
            int ff;
            double bw; /* current-loop bandwidth [Hz], < 0: the drive's */
            const char *what;
            double ref;
        } tf[5] = {{-1.0, -1, -1.0, "10 ms speed lag", 0.043},
                   {0.001, -1, -1.0, "1 ms speed lag", 0.0125},
                   {-1.0, 0, -1.0, "no feed-forward", 0.040},
                   {-1.0, -1, 50.0, "50 Hz loop", 0.027},
                   {-1.0, 0, 50.0, "50 Hz, no ff", 0.089}};
        for (int k = 0; k < 5; k++) {
            double iq = NAN, id = NAN;
            torsio_drive dk = d;
            if (tf[k].bw > 0.0)
                dk.f_bw_i = tf[k].bw;
            if (free_transfer(&dk, tf[k].tau, tf[k].ff, &iq, &id) != 0) {
                rc = 1;
                break;
            }
            printf("  free oscillation, %-16s i1q %.4f A per kN m (reference %.4f), i1d %.4f A "
                   "per kN m%s\n",
                   tf[k].what, 1e3 * iq, tf[k].ref, 1e3 * id, k == 0 ? " (reference 0.037)" : "");
        }
    }
    for (int k = 3; k < 5; k++) {
        const torsio_sim_truth *t = &res[k]->truth;
        char a[32], b[32];
        fmt(a, sizeof a, 1e3 * t->iq_per_axle, "%.4f");
        fmt(b, sizeof b, 1e3 * t->id_per_axle, "%.4f");
        printf("  seed scenario, Level %.2f, while the torsion label is on (protection ramps in "
               "the band): i1q %s A per kN m (torsio modes %.4f), i1d %s A per kN m\n",
               levels[k], a, 1e3 * t->iq_per_axle_pred, b);
    }
    for (int k = 3; k < 5; k++) {
        const torsio_sim_result *r = res[k];
        const torsio_sim_truth *t = &r->truth;
        printf("  Level %.2f slip transient: i1q %+.1f A at %+.0f ms, i1d %+.1f A at %+.0f ms "
               "after the drop (reference -5 A and +26 A within 50-100 ms); anti-slip detects "
               "at %+.0f ms\n",
               levels[k], t->diq_drop, 1e3 * (t->t_diq_drop - t->t_drop), t->did_drop,
               1e3 * (t->t_did_drop - t->t_drop), 1e3 * (r->antislip_detect_time - t->t_drop));
    }
    printf("\nTruth labels (MODEL.md §7) and detector events:\n");
    for (int k = 0; k < NRUN; k++) {
        printf("  Level %.2f (%s protection):%s\n", levels[k], k < 5 ? "slow" : "fast",
               res[k]->n_labels ? "" : " no labels");
        for (int j = 0; j < res[k]->n_labels; j++)
            printf("    truth   %-7s %8.3f .. %8.3f s\n",
                   res[k]->labels[j].kind == TORSIO_LABEL_SLIP ? "slip" : "torsion",
                   res[k]->labels[j].start, res[k]->labels[j].end);
        sim_demo_detect(&d, res[k]->data[TORSIO_CH_I1Q], res[k]->frames, res[k]->fs, res[k],
                        stdout);
    }
    printf("\n");

    if (traces) {
        for (int k = 0; k < NRUN && !rc; k++) {
            char path[4200];
            snprintf(path, sizeof path, "%s/%s_%.2f.flac", dir, k < 5 ? "level" : "fast",
                     levels[k]);
            if (torsio_sim_write(res[k], path, msg, sizeof msg) != 0) {
                torsio_err(CMD, "%s", msg);
                rc = 1;
            } else {
                printf("wrote %s\n", path);
            }
        }
    }
    if (plots && !rc) {
        static char names[NRUN][TORSIO_CH_COUNT][32];
        static char units[NRUN][TORSIO_CH_COUNT][16];
        static float *data[NRUN][TORSIO_CH_COUNT];
        torsio_trace views[NRUN];
        const torsio_trace *tp[NRUN];
        for (int k = 0; k < NRUN; k++) {
            sim_trace_view(res[k], &views[k], names[k], units[k], data[k]);
            tp[k] = &views[k];
        }
        char path[4200];
        snprintf(path, sizeof path, "%s/family.png", dir);
        double td = res[3]->truth.t_drop;
        if (sim_plot_family(CMD, tp, 5, path,
                            "Seed scenario, slow anti-slip protection: Levels 1 .. 0", NAN,
                            NAN) != 0)
            rc = 1;
        else
            printf("wrote %s\n", path);
        snprintf(path, sizeof path, "%s/family_zoom.png", dir);
        if (!rc && sim_plot_family(CMD, tp, 5, path,
                                   "Seed scenario around the Level drop (seed Figs. 11, 14)",
                                   td - 0.5, td + 2.5) != 0)
            rc = 1;
        else if (!rc)
            printf("wrote %s\n", path);
        static const struct {
            int k;
            const char *name, *title;
        } one[] = {
            {3, "level_0.25.png", "Level 1 -> 0.25 at 10 s, slow protection"},
            {4, "level_0.png", "Level 1 -> 0 at 10 s, slow protection"},
            {5, "fast_0.25.png", "Level 1 -> 0.25 at 10 s, fast protection"},
            {6, "fast_0.png", "Level 1 -> 0 at 10 s, fast protection"},
        };
        for (size_t j = 0; j < sizeof one / sizeof one[0] && !rc; j++) {
            snprintf(path, sizeof path, "%s/%s", dir, one[j].name);
            if (sim_plot_trace(CMD, tp[one[j].k], path, one[j].title, NAN, NAN) != 0)
                rc = 1;
            else
                printf("wrote %s\n", path);
        }
    }
    for (int k = 0; k < NRUN; k++)
        torsio_sim_result_free(res[k]);
    return rc;
}
