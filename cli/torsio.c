/* torsio: one program, one subcommand per job (docs/design.md). This file only dispatches; every
 * subcommand lives next to it in cli/ (cmd_*.c), above the libraries it calls. */
#include "commands.h"
#include "torsio/drive.h"
#include "util.h"

#include <stdio.h>
#include <string.h>

static const struct {
    const char *name;
    int (*fn)(int, char **);
    const char *what;
} cmds[] = {
    {"demo", torsio_cmd_demo,
     "simulate the seed scenario for the Level family, detect, report, plot"},
    {"sim", torsio_cmd_sim, "simulate a scenario and write a labelled trace (FLAC/WAV + JSON)"},
    {"plot", torsio_cmd_plot, "plot a trace: slip velocity, axle torque, i1q, torque command"},
    {"modes", torsio_cmd_modes, "modes of the linearised wheelset, and sweeps"},
    {"detect", torsio_cmd_detect, "run the streaming detector on a recorded current"},
    {"dataset", torsio_cmd_dataset,
     "labelled datasets from a spec: generate, verify, merge, stats"},
    {"bench", torsio_cmd_bench, "accuracy, latency, speed against labels, baselines, the limit"},
    {"export", torsio_cmd_export, "a trace as CSV or NumPy .npz, in physical units"},
};
#define NCMDS (sizeof cmds / sizeof cmds[0])

static void usage(FILE *f)
{
    fprintf(f,
            "usage: torsio <command> [options]   (torsio <command> --help for each)\n\n"
            "Simulates and detects wheel slip and wheelset torsional oscillation of an electric\n"
            "locomotive from the traction motor current i1q.\n\ncommands:\n");
    for (size_t k = 0; k < NCMDS; k++)
        fprintf(f, "  %-8s %s\n", cmds[k].name, cmds[k].what);
    fprintf(f, "\noptions:\n  --help     this text (torsio help COMMAND: a command's own help)\n"
               "  --version  print the version\n\n"
               "exit status: 0 done, 1 the work failed (bad input file, unwritable output, solver\n"
               "failure), 2 usage error (unknown option, missing or malformed value).\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return TORSIO_EXIT_USAGE;
    }
    const char *c = argv[1];
    size_t cl = strlen(c);
    /* unambiguous prefixes of the long options, as in every command (--vers, --he) */
    int pre_help = cl > 2 && strncmp(c, "--help", cl) == 0;
    int pre_vers = cl > 2 && strncmp(c, "--version", cl) == 0;
    if (pre_help || strcmp(c, "-h") == 0) {
        usage(stdout);
        return TORSIO_EXIT_OK;
    }
    if (pre_vers || strcmp(c, "-V") == 0) {
        printf("torsio %s\n", TORSIO_VERSION_STRING);
        return TORSIO_EXIT_OK;
    }
    if (strcmp(c, "help") == 0) { /* torsio help [command] */
        if (argc < 3) {
            usage(stdout);
            return TORSIO_EXIT_OK;
        }
        c = argv[2];
        for (size_t k = 0; k < NCMDS; k++)
            if (strcmp(c, cmds[k].name) == 0) {
                char *hargv[3] = {argv[2], "--help", NULL};
                return cmds[k].fn(2, hargv);
            }
    } else {
        for (size_t k = 0; k < NCMDS; k++)
            if (strcmp(c, cmds[k].name) == 0)
                return cmds[k].fn(argc - 1, argv + 1);
    }
    const char *names[NCMDS];
    for (size_t k = 0; k < NCMDS; k++)
        names[k] = cmds[k].name;
    const char *best = c[0] == '-' ? NULL : torsio_suggest(c, names, NCMDS);
    /* one line, as the commands do for their options; the list is one --help away */
    if (c[0] == '-')
        fprintf(stderr,
                "torsio: unknown option '%s' (options before a command: --help, "
                "--version)\n",
                c);
    else if (best)
        fprintf(stderr, "torsio: unknown command '%s' (did you mean '%s'? usage: torsio --help)\n",
                c, best);
    else
        fprintf(stderr, "torsio: unknown command '%s' (usage: torsio --help)\n", c);
    return TORSIO_EXIT_USAGE;
}
