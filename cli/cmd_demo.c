/* `torsio demo`: the seed scenario of docs/model.md §9 for the Level family (1, 0.75, 0.5, 0.25, 0)
 * with the slow protection, and Levels 0.25 and 0 with the fast one; a short report against the
 * reference figures of docs/model.md §4 and §9, the detector on each run (demo_detect.c), the figures. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "demo_detect.h"
#include "plot.h"
#include "progress.h"
#include "torsio/sim.h"
#include "util.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *const CMD = "demo";

static void usage(FILE *f)
{
    fprintf(
        f,
        "usage: torsio demo [-o DIR] [--drive d.json|default|worn] [--seed N] [--traces]\n"
        "                   [--no-plots] [-j N] [--quiet]\n\n"
        "Simulates the seed scenario (docs/model.md §9: 20 s at maximum torque from 5 m/s, Level\n"
        "drop at 10 s) for Levels 1, 0.75, 0.5, 0.25, 0 with the slow anti-slip protection\n"
        "and for 0.25 and 0 with the fast one, prints per run the peak slip velocity, the\n"
        "oscillation frequency, the peak axle-torque amplitude and the anti-slip detection\n"
        "time, the currents' response against docs/model.md §4, and writes the figures.\n"
        "  -o DIR      output directory (default torsio-demo)\n"
        "  --drive D   drive description (default: embedded)\n"
        "  --seed N    random seed (default 1)\n"
        "  --traces    also write every trace (DIR/level_L.flac + .flac.json)\n"
        "  --no-plots  no figures\n"
        "  -j, --jobs N  simulations run at once (default: the number of cores); the\n"
        "              results do not depend on it\n"
        "  --quiet     no progress bar (there is none when stderr is not a terminal)\n\n"
        "Exit status: 0 done, 1 a simulation, a file or a figure failed, 2 usage error.\n");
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

/* The figures, drawn by up to jobs gnuplot processes at once (they dominate the demo's time). */
#define NFIG 6

typedef struct fig_job {
    int family, k; /* the Level family (traces 0..4), or trace k alone */
    const char *name, *title;
    double t0, t1;
    const torsio_trace *const *tp;
    char path[4200];
    int rc;
} fig_job;

typedef struct fig_pool {
    fig_job *figs;
    int next;
    pthread_mutex_t lock;
    torsio_progress *bar;
} fig_pool;

static void *fig_worker(void *arg)
{
    fig_pool *p = arg;
    for (;;) {
        pthread_mutex_lock(&p->lock);
        int j = p->next < NFIG ? p->next++ : -1;
        pthread_mutex_unlock(&p->lock);
        if (j < 0)
            return NULL;
        fig_job *f = &p->figs[j];
        f->rc = f->family ? sim_plot_family(CMD, f->tp, 5, f->path, f->title, f->t0, f->t1)
                          : sim_plot_trace(CMD, f->tp[f->k], f->path, f->title, f->t0, f->t1);
        torsio_progress_add(p->bar, 1.0);
    }
}

static int draw_figures(fig_job *figs, int jobs, int quiet)
{
    torsio_progress bar;
    torsio_progress_start(&bar, stderr, "demo figures", "figures", NFIG, quiet);
    fig_pool p = {.figs = figs, .bar = &bar};
    pthread_mutex_init(&p.lock, NULL);
    pthread_t th[NFIG];
    int started[NFIG] = {0}, any = 0;
    if (jobs > NFIG)
        jobs = NFIG;
    for (int k = 0; k < jobs; k++) {
        started[k] = pthread_create(&th[k], NULL, fig_worker, &p) == 0;
        any |= started[k];
    }
    if (!any)
        fig_worker(&p);
    for (int k = 0; k < jobs; k++)
        if (started[k])
            pthread_join(th[k], NULL);
    pthread_mutex_destroy(&p.lock);
    torsio_progress_end(&bar);
    int rc = 0;
    for (int j = 0; j < NFIG; j++)
        rc |= figs[j].rc != 0;
    return rc ? -1 : 0;
}

int torsio_cmd_demo(int argc, char **argv)
{
    torsio_common_opts co = {.out = "torsio-demo", .seed = 1, .jobs = torsio_ncpu()};
    int traces = 0, plots = 1;
    enum { O_TRACES = 256, O_NOPLOTS };
    static const struct option longopts[] = {
        TORSIO_LONGOPT_HELP,
        TORSIO_LONGOPT_OUTPUT,
        TORSIO_LONGOPT_DRIVE,
        TORSIO_LONGOPT_SEED,
        {"traces", no_argument, NULL, O_TRACES},
        {"no-plots", no_argument, NULL, O_NOPLOTS},
        TORSIO_LONGOPT_JOBS,
        TORSIO_LONGOPT_QUIET,
        {NULL, 0, NULL, 0},
    };
    int opt, st = 0;
    while ((opt = torsio_getopt(CMD, &st, argc, argv, "ho:j:", longopts)) != -1) {
        switch (opt) {
        case 'h': usage(stdout); return TORSIO_EXIT_OK;
        case O_TRACES: traces = 1; break;
        case O_NOPLOTS: plots = 0; break;
        default:
            if (torsio_common_option(CMD, opt, optarg, &co) <= 0)
                return TORSIO_EXIT_USAGE;
        }
    }
    const char *dir = co.out, *drive_path = co.drive;
    long seed = co.seed;
    int jobs = co.jobs, quiet = co.quiet;
    if (optind < argc) {
        torsio_err(CMD,
                   "unexpected argument '%s' (the output folder is -o DIR; see torsio demo "
                   "--help)",
                   argv[optind]);
        return TORSIO_EXIT_USAGE;
    }
    char msg[600];
    torsio_drive d;
    if (drive_path) {
        if (torsio_drive_load(drive_path, &d, msg, sizeof msg) != 0) {
            torsio_err(CMD, "drive %s", msg); /* msg begins with the path */
            return 1;
        }
    } else {
        torsio_drive_default(&d);
    }
    if (plots && !torsio_have_gnuplot()) {
        torsio_err(CMD, "gnuplot is not installed (Debian: apt-get install gnuplot-nox; ./run demo "
                        "installs it): the figures cannot be drawn; --no-plots runs without them");
        return TORSIO_EXIT_FAIL;
    }
    if (plots || traces) {
        /* Before simulating: the folder is a writable folder and holds no input of ours. */
        const char *ins[1] = {torsio_path_exists(drive_path) ? drive_path : NULL};
        if (torsio_check_out_dir(CMD, dir, 1, "family.png", ins, 1) != 0)
            return TORSIO_EXIT_FAIL;
    }

    static const double levels[NRUN] = {1.0, 0.75, 0.5, 0.25, 0.0, 0.25, 0.0};
    sim_family_run runs[NRUN];
    for (int k = 0; k < NRUN; k++) {
        runs[k].level = levels[k];
        runs[k].fast = k >= 5;
    }
    torsio_sim_result *res[NRUN] = {0};
    int rc = sim_run_family(CMD, &d, (uint64_t)seed, runs, NRUN, jobs, quiet, res);
    if (rc != 0) {
        for (int k = 0; k < NRUN; k++)
            torsio_sim_result_free(res[k]);
        return 1;
    }

    printf("Seed scenario (docs/model.md §9): %s, %.0f s from %.1f m/s at %.0f N m, Level drop at "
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

    printf("Currents against docs/model.md §4 (controller-frame currents, noise free):\n");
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
    printf("\nTruth labels (docs/model.md §7) and detector events:\n");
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
        double td = res[3]->truth.t_drop;
        fig_job figs[NFIG] = {
            {.family = 1,
             .title = "Seed scenario, slow anti-slip protection: Levels 1 .. 0",
             .name = "family.png",
             .t0 = NAN,
             .t1 = NAN},
            {.family = 1,
             .title = "Seed scenario around the Level drop (seed Figs. 11, 14)",
             .name = "family_zoom.png",
             .t0 = td - 0.5,
             .t1 = td + 2.5},
            {.k = 3, .name = "level_0.25.png", .title = "Level 1 -> 0.25 at 10 s, slow protection"},
            {.k = 4, .name = "level_0.png", .title = "Level 1 -> 0 at 10 s, slow protection"},
            {.k = 5, .name = "fast_0.25.png", .title = "Level 1 -> 0.25 at 10 s, fast protection"},
            {.k = 6, .name = "fast_0.png", .title = "Level 1 -> 0 at 10 s, fast protection"},
        };
        for (int j = 0; j < NFIG; j++) {
            snprintf(figs[j].path, sizeof figs[j].path, "%s/%s", dir, figs[j].name);
            figs[j].tp = tp;
            if (!figs[j].family) {
                figs[j].t0 = NAN;
                figs[j].t1 = NAN;
            }
        }
        if (draw_figures(figs, jobs, quiet) != 0)
            rc = 1;
        for (int j = 0; j < NFIG; j++)
            if (figs[j].rc == 0)
                printf("wrote %s\n", figs[j].path);
    }
    for (int k = 0; k < NRUN; k++)
        torsio_sim_result_free(res[k]);
    return rc;
}
