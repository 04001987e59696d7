/* The command-line conventions of every subcommand (issue 11): --help on every level exits 0 with
 * the usage on stdout, `torsio help CMD` is the same text, --version, --opt=value equals
 * --opt value, unambiguous prefixes of long options, "--" ends the options, options and
 * positional arguments in any order, and "did you mean" for a mistyped command or option. */
#include "check.h"
#include "run_cmd.h"

static const char *const commands[] = {"sim", "plot", "demo", "modes", "detect"};

int main(void)
{
    if (rc_setup("options") != 0)
        return 1;
    CHECK(rc_run("--help") == 0 && strstr(rc_out, "commands:") && !rc_err[0], "torsio --help");
    CHECK(rc_run("help") == 0 && strstr(rc_out, "commands:"), "torsio help");
    CHECK(rc_run("--version") == 0 && strncmp(rc_out, "torsio ", 7) == 0, "--version: %s", rc_out);
    CHECK(rc_run("") == 2 && strstr(rc_err, "usage: torsio"), "no command: usage on stderr, 2");
    for (size_t k = 0; k < sizeof commands / sizeof commands[0]; k++) {
        char args[64], usage[64], help[1 << 14];
        snprintf(args, sizeof args, "%s --help", commands[k]);
        snprintf(usage, sizeof usage, "usage: torsio %s", commands[k]);
        int rc = rc_run(args);
        CHECK(rc == 0 && strstr(rc_out, usage) && !rc_err[0], "%s: exit %d", args, rc);
        CHECK(strstr(rc_out, "xit status") != NULL, "%s states the exit statuses", args);
        snprintf(help, sizeof help, "%s", rc_out);
        snprintf(args, sizeof args, "%s -h", commands[k]);
        CHECK(rc_run(args) == 0 && strcmp(rc_out, help) == 0, "%s", args);
        snprintf(args, sizeof args, "help %s", commands[k]);
        CHECK(rc_run(args) == 0 && strcmp(rc_out, help) == 0, "%s differs from --help", args);
        /* the main help lists the command */
        rc_run("--help");
        char line[64];
        snprintf(line, sizeof line, "\n  %s ", commands[k]);
        CHECK(strstr(rc_out, line) != NULL, "torsio --help lacks %s", commands[k]);
    }
    /* --opt=value, --opt value, prefixes, option order: the same effective scenario. */
    char ref[1 << 16];
    CHECK(rc_run("sim --print-scenario --level 0.5 --seed 7 --duration 2") == 0, "print");
    snprintf(ref, sizeof ref, "%s", rc_out);
    CHECK(strstr(ref, "\"seed\":\t7") || strstr(ref, "\"seed\": 7") || strstr(ref, "\"seed\":7"),
          "seed 7 printed: %.300s", ref);
    CHECK(rc_run("sim --print-scenario --level=0.5 --seed=7 --duration=2") == 0 &&
              strcmp(rc_out, ref) == 0,
          "--opt=value differs");
    CHECK(rc_run("sim --duration=2 --lev 0.5 --print-scen --se=7") == 0 && strcmp(rc_out, ref) == 0,
          "prefixes and order differ: %s", rc_err);
    CHECK(rc_run("sim --print-scenario --d 2") == 2 && strstr(rc_err, "ambiguous"),
          "--d is ambiguous (--drive, --duration): %s", rc_err);
    /* "--" ends the options: a scenario file named like an option. */
    {
        char p[4200];
        snprintf(p, sizeof p, "%s/-s.json", rc_dir);
        FILE *f = fopen(p, "w");
        fputs("{\"duration\": 2, \"seed\": 7}", f);
        fclose(f);
    }
    CHECK(rc_run("sim --print-scenario --level 0.5 -- -s.json") == 0 && strcmp(rc_out, ref) == 0,
          "-- then a file named -s.json: %s", rc_err);
    CHECK(rc_run("sim --print-scenario --level 0.5 -s.json") == 2 && strstr(rc_err, "'-s'"),
          "without --, -s.json is an unknown option: %s", rc_err);
    /* positional arguments anywhere */
    CHECK(rc_run("modes --json worn") == 0 && strstr(rc_out, "\"wheelset_freq_hz\""), "modes");
    snprintf(ref, sizeof ref, "%s", rc_out);
    CHECK(rc_run("modes worn --json") == 0 && strcmp(rc_out, ref) == 0, "order of modes args");
    /* did you mean */
    CHECK(rc_run("simm") == 2 && strstr(rc_err, "did you mean 'sim'"), "simm: %s", rc_err);
    CHECK(rc_run("mode") == 2 && strstr(rc_err, "did you mean 'modes'"), "mode: %s", rc_err);
    CHECK(rc_run("xyzzy") == 2 && !strstr(rc_err, "did you mean"), "xyzzy suggests: %s", rc_err);
    CHECK(rc_run("sim --sed 3 -o a.flac") == 2 && strstr(rc_err, "did you mean '--seed'"),
          "--sed: %s", rc_err);
    CHECK(rc_run("plot --tilte x -o a.png") == 2 && strstr(rc_err, "did you mean '--title'"),
          "--tilte: %s", rc_err);
    CHECK(rc_run("modes --electricl") == 2 && strstr(rc_err, "did you mean '--electrical'"),
          "--electricl: %s", rc_err);
    CHECK(rc_run("demo --no-plot=1") == 2 && strstr(rc_err, "takes no value"), "%s", rc_err);
    rc_cleanup();
    return check_report();
}
