/* `torsio sim`: run one scenario (the embedded seed scenario of docs/model.md §9 by default) with a
 * drive and write the labelled trace: FLAC or WAV through libsndfile plus the sidecar JSON. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "json_strict.h"
#include "torsio/sim.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const CMD = "sim";

static void usage(FILE *f)
{
    fprintf(f,
            "usage: torsio sim [scenario.json | --from trace.json] [--drive d.json|default|worn]\n"
            "                  [--level L] [--seed N] [--duration S] [--fast-antislip]\n"
            "                  [--no-antislip] [--channels a,b,...] [--print-scenario]\n"
            "                  -o out.flac|out.wav\n\n"
            "Simulates the drive chain of docs/model.md (CVODE) under a scenario and writes the "
            "trace:\n"
            "measured currents, encoder speed and ground-truth channels at the sample rate, with\n"
            "a sidecar out.flac.json (channels, scales, scenario, drive, labels, anti-slip).\n"
            "  scenario.json    scenario (default: the embedded seed scenario: 20 s from 5 m/s at\n"
            "                   maximum torque, Level 1 -> 0.25 on both wheels at t = 10 s)\n"
            "  --from T.json    the scenario and drive recorded in a trace's sidecar: the same\n"
            "                   command line reproduces the trace byte for byte\n"
            "  --drive D        drive description (default: the embedded Skoda 109E-class, or\n"
            "                   the sidecar's with --from)\n"
            "  --level L        Level after the drop, in [0, 1] (1: no drop)\n"
            "  --seed N         random seed (wheel load, noise); same seed, same bytes\n"
            "  --duration S     simulated time [s]\n"
            "  --fast-antislip  fast protection of docs/model.md §4 (0.5 m/s, 20 ms)\n"
            "  --no-antislip    switch the protection off\n"
            "  --channels LIST  comma-separated channels to write (default: all but the\n"
            "                   optional phase currents i1a,i1b,i1c, written when listed)\n"
            "  --print-scenario print the effective scenario as JSON and exit\n"
            "  -o FILE          output, .flac (24-bit, at most 8 channels per file; the rest go\n"
            "                   to FILE-stem.auxN.flac) or .wav (32-bit float); it must not be\n"
            "                   (nor its sidecar FILE.json, e.g. out.flac.json) an input\n"
            "                   of the command\n\n"
            "Options take --opt=value or --opt value; -- ends the options. Exit status: 0 done,\n"
            "1 the simulation or a file failed, 2 usage error.\n");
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

/* The scenario (and drive, unless have_drive) recorded in a trace's sidecar. 0 or -1 with msg. */
static int load_from_sidecar(const char *path, torsio_scenario *sc, torsio_drive *d, int have_drive,
                             char *msg, size_t len)
{
    msg[0] = '\0';
    /* Strict like every other JSON reader of torsio (docs/formats.md): a NUL byte, a duplicate
     * key, text after the value or nesting beyond the limit is an error naming it. */
    char jm[300];
    size_t n = 0;
    char *text = torsio_json_strict_read_file(path, (size_t)64 << 20, &n, jm, sizeof jm);
    if (!text) {
        snprintf(msg, len, "%s", jm);
        return -1;
    }
    cJSON *root = torsio_json_strict_parse(text, n, jm, sizeof jm);
    int rc = -1;
    if (!root) {
        snprintf(msg, len, "%s: %s", path, jm);
        goto done;
    }
    const cJSON *fmt = cJSON_GetObjectItemCaseSensitive(root, "format");
    if (!cJSON_IsObject(root) || !cJSON_IsString(fmt) || strcmp(fmt->valuestring, "torsio-trace")) {
        snprintf(msg, len,
                 "%s: not the sidecar of a torsio trace (no \"format\": "
                 "\"torsio-trace\"); give a scenario file without --from",
                 path);
        goto done;
    }
    const cJSON *js = cJSON_GetObjectItemCaseSensitive(root, "scenario");
    if (!cJSON_IsObject(js)) {
        snprintf(msg, len, "%s: the sidecar records no \"scenario\" object", path);
        goto done;
    }
    char *st = cJSON_PrintUnformatted(js);
    char sub[500];
    if (!st || torsio_scenario_from_json(st, sc, sub, sizeof sub) != 0) {
        snprintf(msg, len, "%s: \"scenario\": %s", path, st ? sub : "out of memory");
        free(st);
        goto done;
    }
    free(st);
    const cJSON *jd = cJSON_GetObjectItemCaseSensitive(root, "drive");
    if (!have_drive && cJSON_IsObject(jd)) {
        char *dt = cJSON_PrintUnformatted(jd);
        if (!dt || torsio_drive_from_json(dt, d, sub, sizeof sub) != 0) {
            snprintf(msg, len, "%s: \"drive\": %s", path, dt ? sub : "out of memory");
            free(dt);
            goto done;
        }
        free(dt);
    }
    rc = 0;
done:
    cJSON_Delete(root);
    free(text);
    return rc;
}

int torsio_cmd_sim(int argc, char **argv)
{
    torsio_common_opts co = {.seed = -1}; /* -o, --drive, --seed (-1: the scenario's) */
    const char *scen = NULL, *chans = NULL, *from = NULL;
    double level = NAN, duration = NAN;
    int fast = 0, noas = 0, print = 0;
    enum { O_LEVEL = 256, O_DURATION, O_CHANNELS, O_FAST, O_NOAS, O_PRINT, O_FROM };
    static const struct option longopts[] = {
        TORSIO_LONGOPT_HELP,
        TORSIO_LONGOPT_DRIVE,
        {"level", required_argument, NULL, O_LEVEL},
        TORSIO_LONGOPT_SEED,
        {"duration", required_argument, NULL, O_DURATION},
        TORSIO_LONGOPT_OUTPUT,
        {"channels", required_argument, NULL, O_CHANNELS},
        {"fast-antislip", no_argument, NULL, O_FAST},
        {"no-antislip", no_argument, NULL, O_NOAS},
        {"print-scenario", no_argument, NULL, O_PRINT},
        {"from", required_argument, NULL, O_FROM},
        {NULL, 0, NULL, 0},
    };
    int c, st = 0;
    while ((c = torsio_getopt(CMD, &st, argc, argv, "ho:", longopts)) != -1) {
        switch (c) {
        case 'h': usage(stdout); return TORSIO_EXIT_OK;
        case O_FROM: from = optarg; break;
        case O_CHANNELS: chans = optarg; break;
        case O_FAST: fast = 1; break;
        case O_NOAS: noas = 1; break;
        case O_PRINT: print = 1; break;
        case O_LEVEL:
            if (torsio_parse_double(CMD, "--level", optarg, &level) != 0)
                return TORSIO_EXIT_USAGE;
            if (level < 0.0 || level > 1.0) {
                torsio_err(CMD, "--level: %g is outside [0, 1]", level);
                return TORSIO_EXIT_USAGE;
            }
            break;
        case O_DURATION:
            if (torsio_parse_double(CMD, "--duration", optarg, &duration) != 0)
                return TORSIO_EXIT_USAGE;
            if (!(duration >= 1e-3 && duration <= 3600.0)) {
                /* the scenario's own bounds (sim/scenario.c), checked here so that a bad
                 * value on the command line is a usage error (2) like --level's */
                torsio_err(CMD, "--duration: %g is outside [0.001, 3600] s", duration);
                return TORSIO_EXIT_USAGE;
            }
            break;
        default:
            if (torsio_common_option(CMD, c, optarg, &co) <= 0)
                return TORSIO_EXIT_USAGE;
        }
    }
    const char *out = co.out, *drive_path = co.drive;
    long seed = co.seed;
    for (int k = optind; k < argc; k++) {
        if (scen || from) {
            torsio_err(CMD, "%s: one scenario only (a file, or --from a trace's sidecar)", argv[k]);
            return TORSIO_EXIT_USAGE;
        }
        scen = argv[k];
    }
    if (!out && !print) {
        torsio_err(CMD, "no output file (-o out.flac or -o out.wav; usage: torsio sim --help)");
        return TORSIO_EXIT_USAGE;
    }
    if (out && !torsio_has_suffix(out, ".flac") && !torsio_has_suffix(out, ".wav")) {
        torsio_err(CMD, "-o %s: the output must end in .flac or .wav", out);
        return TORSIO_EXIT_USAGE;
    }
    if (torsio_check_not_dir(CMD, "scenario", scen) || torsio_check_not_dir(CMD, "--from", from) ||
        torsio_check_not_dir(CMD, "drive", drive_path))
        return TORSIO_EXIT_FAIL;
    if (out) {
        /* Before any work: the trace, its sidecar and aux parts are writable and none of them
         * is an input (sim run1.json -o run1.flac would replace run1.json by the sidecar). */
        char side[4200], aux[8][4200];
        const char *outs[10] = {out, NULL};
        size_t n_out = 1;
        if (torsio_trace_sidecar_path(out, side, sizeof side) == 0)
            outs[n_out++] = side;
        size_t stem = strlen(out) - (torsio_has_suffix(out, ".flac") ? 5 : 4);
        for (int k = 0; k < 8 && torsio_has_suffix(out, ".flac"); k++) {
            snprintf(aux[k], sizeof aux[k], "%.*s.aux%d.flac", (int)stem, out, k + 1);
            outs[n_out++] = aux[k];
        }
        const char *ins[3] = {scen, from, torsio_path_exists(drive_path) ? drive_path : NULL};
        if (torsio_check_outputs(CMD, outs, n_out, ins, 3) != 0)
            return TORSIO_EXIT_FAIL;
    }
    char msg[600];
    torsio_drive d;
    if (drive_path) {
        if (torsio_drive_load(drive_path, &d, msg, sizeof msg) != 0) {
            torsio_err(CMD, "drive %s", msg); /* msg begins with the path */
            return TORSIO_EXIT_FAIL;
        }
    } else {
        torsio_drive_default(&d);
    }
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    if (scen && torsio_scenario_load(scen, &sc, msg, sizeof msg) != 0) {
        torsio_err(CMD, "scenario %s", msg);
        return TORSIO_EXIT_FAIL;
    }
    if (from && load_from_sidecar(from, &sc, &d, drive_path != NULL, msg, sizeof msg) != 0) {
        torsio_err(CMD, "--from %s", msg);
        return TORSIO_EXIT_FAIL;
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
        return TORSIO_EXIT_USAGE;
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
    /* Streamed: the run goes to the files block by block (memory of a block, not of the run). */
    torsio_sim_result *r = NULL;
    if (torsio_sim_run_write(&d, &sc, out, &r, msg, sizeof msg) != 0) {
        torsio_err(CMD, "%s", msg);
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
