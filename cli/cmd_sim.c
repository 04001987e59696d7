/* `torsio sim`: run one scenario (the embedded seed scenario of MODEL.md §9 by default) with a
 * drive and write the labelled trace: FLAC or WAV through libsndfile plus the sidecar JSON. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "torsio/sim.h"
#include "util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const CMD = "sim";

static void usage(FILE *f)
{
    fprintf(f,
            "usage: torsio sim [scenario.json] [--drive d.json|default|worn] [--level L]\n"
            "                  [--seed N] [--duration S] [--fast-antislip] [--no-antislip]\n"
            "                  [--channels a,b,...] [--print-scenario] -o out.flac|out.wav\n\n"
            "Simulates the drive chain of MODEL.md (CVODE) under a scenario and writes the trace:\n"
            "measured currents, encoder speed and ground-truth channels at the sample rate, with\n"
            "a sidecar out.json (channels, scales, scenario, drive, labels, anti-slip detection).\n"
            "  scenario.json    scenario (default: the embedded seed scenario: 20 s from 5 m/s at\n"
            "                   maximum torque, Level 1 -> 0.25 on both wheels at t = 10 s)\n"
            "  --drive D        drive description (default: the embedded Skoda 109E-class)\n"
            "  --level L        Level after the drop, in [0, 1] (1: no drop)\n"
            "  --seed N         random seed (wheel load, noise); same seed, same bytes\n"
            "  --duration S     simulated time [s]\n"
            "  --fast-antislip  fast protection of MODEL.md §4 (0.5 m/s, 20 ms)\n"
            "  --no-antislip    switch the protection off\n"
            "  --channels LIST  comma-separated channels to write (default: all)\n"
            "  --print-scenario print the effective scenario as JSON and exit\n"
            "  -o FILE          output, .flac (24-bit, at most 8 channels per file; the rest go\n"
            "                   to FILE-stem.auxN.flac) or .wav (32-bit float)\n");
}

static int set_channels(torsio_scenario *sc, const char *list)
{
    char buf[2048];
    snprintf(buf, sizeof buf, "%s", list);
    memset(sc->channel, 0, sizeof sc->channel);
    int n = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        int ch = torsio_sim_channel_index(tok);
        if (ch < 0) {
            torsio_err(CMD, "--channels: unknown channel '%s'", tok);
            return -1;
        }
        sc->channel[ch] = 1;
        n++;
    }
    if (n == 0) {
        torsio_err(CMD, "--channels: empty list");
        return -1;
    }
    sc->channel_mask_set = 1;
    return 0;
}

int torsio_cmd_sim(int argc, char **argv)
{
    const char *scen = NULL, *drive_path = NULL, *out = NULL, *chans = NULL;
    double level = NAN, duration = NAN;
    long seed = -1;
    int fast = 0, noas = 0, print = 0;
    for (int k = 1; k < argc; k++) {
        const char *a = argv[k];
        int more = k + 1 < argc;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--drive") == 0 && more) {
            drive_path = argv[++k];
        } else if (strcmp(a, "--level") == 0 && more) {
            if (torsio_parse_double(CMD, a, argv[++k], &level) != 0)
                return 2;
            if (level < 0.0 || level > 1.0) {
                torsio_err(CMD, "--level: %g is outside [0, 1]", level);
                return 2;
            }
        } else if (strcmp(a, "--seed") == 0 && more) {
            if (torsio_parse_long(CMD, a, argv[++k], 0, 2147483647L, &seed) != 0)
                return 2;
        } else if (strcmp(a, "--duration") == 0 && more) {
            if (torsio_parse_double(CMD, a, argv[++k], &duration) != 0)
                return 2;
        } else if ((strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) && more) {
            out = argv[++k];
        } else if (strcmp(a, "--channels") == 0 && more) {
            chans = argv[++k];
        } else if (strcmp(a, "--fast-antislip") == 0) {
            fast = 1;
        } else if (strcmp(a, "--no-antislip") == 0) {
            noas = 1;
        } else if (strcmp(a, "--print-scenario") == 0) {
            print = 1;
        } else if (a[0] == '-' && a[1] != '\0') {
            torsio_err(CMD, "unknown option or missing value: %s", a);
            usage(stderr);
            return 2;
        } else if (!scen) {
            scen = a;
        } else {
            torsio_err(CMD, "more than one scenario file: %s", a);
            usage(stderr);
            return 2;
        }
    }
    if (!out && !print) {
        torsio_err(CMD, "no output file (-o out.flac or -o out.wav)");
        usage(stderr);
        return 2;
    }
    if (out && !torsio_has_suffix(out, ".flac") && !torsio_has_suffix(out, ".wav")) {
        torsio_err(CMD, "-o %s: the output must end in .flac or .wav", out);
        return 2;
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
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    if (scen && torsio_scenario_load(scen, &sc, msg, sizeof msg) != 0) {
        torsio_err(CMD, "scenario %s", msg);
        return 1;
    }
    if (isfinite(level)) {
        if (sc.n_points[0] < 2 && sc.n_points[1] < 2)
            torsio_err(CMD, "note: --level has no effect, the scenario's Level schedules have a "
                            "single point (no drop)");
        torsio_scenario_set_drop_level(&sc, level);
    }
    if (seed >= 0)
        sc.seed = (uint64_t)seed;
    if (isfinite(duration))
        sc.duration = duration;
    if (fast)
        torsio_scenario_fast_antislip(&sc);
    if (noas)
        sc.antislip = 0;
    if (chans && set_channels(&sc, chans) != 0)
        return 2;
    if (torsio_scenario_validate(&sc, msg, sizeof msg) != 0) {
        torsio_err(CMD, "scenario: %s", msg);
        return 1;
    }
    if (print) {
        char *j = torsio_scenario_to_json(&sc);
        if (!j)
            return 1;
        printf("%s\n", j);
        free(j);
        return 0;
    }
    torsio_sim_result *r = NULL;
    if (torsio_sim_run(&d, &sc, &r, msg, sizeof msg) != 0) {
        torsio_err(CMD, "%s", msg);
        return 1;
    }
    int rc = torsio_sim_write(r, out, msg, sizeof msg);
    if (rc != 0) {
        torsio_err(CMD, "%s", msg);
        torsio_sim_result_free(r);
        return 1;
    }
    const torsio_sim_truth *t = &r->truth;
    printf("%s: %lld frames at %.0f Hz, %.1f s simulated in %.3f s (%.0fx real time)\n", out,
           (long long)r->frames, r->fs, sc.duration, r->stats.wall,
           r->stats.wall > 0.0 ? sc.duration / r->stats.wall : 0.0);
    printf("solver: %ld steps, %ld RHS evaluations (+%ld for Jacobians), %ld Jacobians, "
           "%ld re-inits, %ld roots\n",
           r->stats.steps, r->stats.rhs_evals, r->stats.rhs_evals_jac, r->stats.jac_evals,
           r->stats.reinits, r->stats.roots);
    printf("peak slip velocity %.3f m/s; anti-slip detection ", t->peak_slip_velocity);
    if (isfinite(r->antislip_detect_time))
        printf("at %.3f s\n", r->antislip_detect_time);
    else
        printf("none\n");
    printf("wheelset mode %.2f Hz predicted; ", t->mode_freq_pred);
    if (isfinite(t->mode_freq))
        printf("oscillation at %.2f Hz, peak axle-torque amplitude %.1f kN m at %.2f s\n",
               t->mode_freq, 1e-3 * t->peak_axle_amp, t->peak_axle_amp_t);
    else
        printf("no torsional oscillation above %.1f kN m (peak %.2f kN m)\n",
               1e-3 * sc.torsion_threshold, 1e-3 * t->peak_axle_amp);
    for (int k = 0; k < r->n_labels; k++)
        printf("label %-7s %8.3f .. %8.3f s\n",
               r->labels[k].kind == TORSIO_LABEL_SLIP ? "slip" : "torsion", r->labels[k].start,
               r->labels[k].end);
    torsio_sim_result_free(r);
    return 0;
}
