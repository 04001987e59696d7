/* The command-line conventions of every subcommand (issue 11): --help on every level exits 0 with
 * the usage on stdout, `torsio help CMD` is the same text, --version, --opt=value equals
 * --opt value, unambiguous prefixes of long options, "--" ends the options, options and
 * positional arguments in any order, and "did you mean" for a mistyped command or option. */
#include "check.h"
#include "cli_common.h"

static const char *const commands[] = {"sim", "plot", "demo", "modes", "detect"};

int main(void)
{
    if (cli_mkdir("options") != 0)
        return 1;
    CHECK(cli_exec(NULL, "--help") == 0 && strstr(cli_out, "commands:") && !cli_errtxt[0],
          "torsio --help");
    CHECK(cli_exec(NULL, "help") == 0 && strstr(cli_out, "commands:"), "torsio help");
    CHECK(cli_exec(NULL, "--version") == 0 && strncmp(cli_out, "torsio ", 7) == 0, "--version: %s",
          cli_out);
    CHECK(cli_exec(NULL, "") == 2 && strstr(cli_errtxt, "usage: torsio"),
          "no command: usage on stderr, 2");
    for (size_t k = 0; k < sizeof commands / sizeof commands[0]; k++) {
        char args[64], usage[64], help[1 << 14];
        snprintf(args, sizeof args, "%s --help", commands[k]);
        snprintf(usage, sizeof usage, "usage: torsio %s", commands[k]);
        int rc = cli_exec(NULL, args);
        CHECK(rc == 0 && strstr(cli_out, usage) && !cli_errtxt[0], "%s: exit %d", args, rc);
        CHECK(strstr(cli_out, "xit status") != NULL, "%s states the exit statuses", args);
        snprintf(help, sizeof help, "%.16000s", cli_out);
        snprintf(args, sizeof args, "%s -h", commands[k]);
        CHECK(cli_exec(NULL, args) == 0 && strcmp(cli_out, help) == 0, "%s", args);
        snprintf(args, sizeof args, "help %s", commands[k]);
        CHECK(cli_exec(NULL, args) == 0 && strcmp(cli_out, help) == 0, "%s differs from --help",
              args);
        /* the main help lists the command */
        cli_exec(NULL, "--help");
        char line[64];
        snprintf(line, sizeof line, "\n  %s ", commands[k]);
        CHECK(strstr(cli_out, line) != NULL, "torsio --help lacks %s", commands[k]);
    }
    /* --opt=value, --opt value, prefixes, option order: the same effective scenario. */
    char ref[1 << 16];
    CHECK(cli_exec(NULL, "sim --print-scenario --level 0.5 --seed 7 --duration 2") == 0, "print");
    snprintf(ref, sizeof ref, "%s", cli_out);
    CHECK(strstr(ref, "\"seed\":\t7") || strstr(ref, "\"seed\": 7") || strstr(ref, "\"seed\":7"),
          "seed 7 printed: %.300s", ref);
    CHECK(cli_exec(NULL, "sim --print-scenario --level=0.5 --seed=7 --duration=2") == 0 &&
              strcmp(cli_out, ref) == 0,
          "--opt=value differs");
    CHECK(cli_exec(NULL, "sim --duration=2 --lev 0.5 --print-scen --se=7") == 0 &&
              strcmp(cli_out, ref) == 0,
          "prefixes and order differ: %s", cli_errtxt);
    CHECK(cli_exec(NULL, "sim --print-scenario --d 2") == 2 && strstr(cli_errtxt, "ambiguous"),
          "--d is ambiguous (--drive, --duration): %s", cli_errtxt);
    /* "--" ends the options: a scenario file named like an option. */
    {
        FILE *f = fopen(test_path("-s.json"), "w");
        fputs("{\"duration\": 2, \"seed\": 7}", f);
        fclose(f);
    }
    CHECK(cli_exec(NULL, "sim --print-scenario --level 0.5 -- -s.json") == 0 &&
              strcmp(cli_out, ref) == 0,
          "-- then a file named -s.json: %s", cli_errtxt);
    CHECK(cli_exec(NULL, "sim --print-scenario --level 0.5 -s.json") == 2 &&
              strstr(cli_errtxt, "'-s'"),
          "without --, -s.json is an unknown option: %s", cli_errtxt);
    /* positional arguments anywhere */
    CHECK(cli_exec(NULL, "modes --json worn") == 0 && strstr(cli_out, "\"wheelset_freq_hz\""),
          "modes");
    snprintf(ref, sizeof ref, "%s", cli_out);
    CHECK(cli_exec(NULL, "modes worn --json") == 0 && strcmp(cli_out, ref) == 0,
          "order of modes args");
    /* did you mean */
    CHECK(cli_exec(NULL, "simm") == 2 && strstr(cli_errtxt, "did you mean 'sim'"), "simm: %s",
          cli_errtxt);
    CHECK(cli_exec(NULL, "mode") == 2 && strstr(cli_errtxt, "did you mean 'modes'"), "mode: %s",
          cli_errtxt);
    CHECK(cli_exec(NULL, "xyzzy") == 2 && !strstr(cli_errtxt, "did you mean"), "xyzzy suggests: %s",
          cli_errtxt);
    /* one line for a wrong command, not the whole usage; top-level options take prefixes too */
    CHECK(cli_exec(NULL, "simm") == 2 && !strstr(cli_errtxt, "commands:") &&
              strstr(cli_errtxt, "usage: torsio --help"),
          "simm prints the whole usage: %s", cli_errtxt);
    CHECK(cli_exec(NULL, "--vers") == 0 && strncmp(cli_out, "torsio ", 7) == 0, "--vers: %s%s",
          cli_out, cli_errtxt);
    CHECK(cli_exec(NULL, "--he") == 0 && strstr(cli_out, "usage: torsio"), "--he: %s", cli_errtxt);
    CHECK(cli_exec(NULL, "sim --sed 3 -o a.flac") == 2 &&
              strstr(cli_errtxt, "did you mean '--seed'"),
          "--sed: %s", cli_errtxt);
    CHECK(cli_exec(NULL, "plot --tilte x -o a.png") == 2 &&
              strstr(cli_errtxt, "did you mean '--title'"),
          "--tilte: %s", cli_errtxt);
    CHECK(cli_exec(NULL, "modes --electricl") == 2 &&
              strstr(cli_errtxt, "did you mean '--electrical'"),
          "--electricl: %s", cli_errtxt);
    CHECK(cli_exec(NULL, "demo --no-plot=1") == 2 && strstr(cli_errtxt, "takes no value"), "%s",
          cli_errtxt);
    cli_rmdir();
    return check_report();
}
