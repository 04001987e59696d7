/* `torsio bench`: the benchmarks of bench/ (torsio/bench.h) from the command line -- accuracy and
 * latency of every detector on a labelled benchmark set against the baselines and the latency
 * limit, the detector's acceptance procedure as a table, and speed. The report is printed only
 * once the whole run succeeded (it is built in memory first), and the plots are drawn with
 * gnuplot from the scripts the library writes. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "torsio/bench.h"
#include "util.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *const CMD = "bench";
/* torsio_getopt's messages name the benchmark ("unknown option ... usage: torsio bench speed
 * --help"). */
static const char *const CMD_ACCURACY = "bench accuracy";
static const char *const CMD_SYNTH = "bench synth";
static const char *const CMD_SPEED = "bench speed";

/* A number >= 0 (> 0 if positive) for option opt; else -1 after "torsio bench: OPT WHY". */
static int nonneg(const char *arg, const char *opt, int positive, const char *why, double *v)
{
    if (torsio_parse_double(CMD, opt, arg, v) || !(positive ? *v > 0 : *v >= 0)) {
        torsio_err(CMD, "%s %s", opt, why);
        return -1;
    }
    return 0;
}

static void usage(FILE *f)
{
    fprintf(
        f,
        "usage: torsio bench accuracy DIR [--tune DIR] [--detector NAME[,NAME...]] [--json]\n"
        "                    [--plots DIR] [--budget PER_H] [--before S] [--grace S] [--min-len "
        "S]\n"
        "                    [--max-traces N] [--simulated-controller] [--quiet]\n"
        "       torsio bench synth [--detector NAME[,NAME...]] [--json]\n"
        "       torsio bench speed [--runs N] [--seconds S] [--no-sim] [--no-dataset] [--json]\n\n"
        "accuracy  every detector over the test split of a benchmark set (a dataset directory\n"
        "          with manifest.json from `torsio dataset generate`, or a directory of traces):\n"
        "          recall, latency from label onset (median, p90, p99; ms and periods of the\n"
        "          mode), false alarms per hour, frequency and axle-torque errors, broken down by\n"
        "          C/N0, Level, speed, wear, protection and drive; the baselines' thresholds come\n"
        "          from the tune split's nominal running at the same false-alarm budget; each\n"
        "          torsion label's latency limit (CUSUM bound and Neyman-Pearson window) from\n"
        "          its own C/N0\n"
        "  --tune DIR      tune set for the baselines' thresholds (default: the manifest's\n"
        "                  tune split; without a split the same traces, with a warning)\n"
        "  --detector L    detectors: %s (default: all)\n"
        "  --json          JSON instead of Markdown\n"
        "  --plots DIR     gnuplot figures (PNG + .gp + .dat): latency_cdf, roc, latency_snr,\n"
        "                  example\n"
        "  --budget PER_H  false-alarm budget [1/h] (default 0.1, torsio's default target)\n"
        "  --before S      matching: how early a flag may come before the onset (default 0.5)\n"
        "  --grace S       matching: how late after the label end, and the gap below which\n"
        "                  labels of a kind are one event (default 0.5)\n"
        "  --min-len S     events shorter than this are reported apart (default 0.1, the\n"
        "                  detector's minimum duration)\n"
        "  --max-traces N  only the first N test traces\n"
        "  --simulated-controller  give the detectors the current controller each\n"
        "                  scenario ran (its motor.* keys: loop bandwidth, decoupling, speed\n"
        "                  lag, feed-forward) instead of the drive file's (the default)\n"
        "  --quiet         no progress lines on stderr\n"
        "synth     the detector's acceptance procedure (synthetic i1q: P_d against SNR, band\n"
        "          coverage, onset time, sustained, interference, noise steps, glitches,\n"
        "          rates) as a table, one column per detector\n"
        "speed     detector samples/s per core and ns/sample, state bytes, heap growth after\n"
        "          create; simulator and dataset generation speed; medians of --runs (5)\n"
        "  --runs N        repetitions, the median reported (default 5)\n"
        "  --seconds S     signal length per detector run [s] (default 60)\n"
        "  --no-sim        skip the simulator's speed\n"
        "  --no-dataset    skip the dataset generation's speed\n\n"
        "exit status: 0 done, 1 the run failed (bad set, unreadable trace), 2 usage error.\n",
        torsio_bench_detector_names());
}

/* run gnuplot on DIR/NAME.gp if it exists */
static int plot(const char *dir, const char *name)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s.gp", dir, name);
    FILE *f = fopen(path, "r");
    if (!f)
        return 0;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = n >= 0 ? malloc((size_t)n + 1) : NULL;
    int rc = -1;
    if (s && fread(s, 1, (size_t)n, f) == (size_t)n) {
        s[n] = 0;
        rc = torsio_gnuplot(CMD, s);
    }
    free(s);
    fclose(f);
    return rc;
}

static int accuracy(int argc, char **argv)
{
    torsio_bench_accuracy_opts o;
    torsio_bench_accuracy_defaults(&o);
    torsio_common_opts co = {0};
    enum {
        O_TUNE = 256,
        O_DET,
        O_JSON,
        O_PLOTS,
        O_BUDGET,
        O_BEFORE,
        O_GRACE,
        O_MINLEN,
        O_MAXTR,
        O_SIMCTL
    };
    static const struct option lo[] = {
        {"tune", required_argument, NULL, O_TUNE},
        {"detector", required_argument, NULL, O_DET},
        {"json", no_argument, NULL, O_JSON},
        {"plots", required_argument, NULL, O_PLOTS},
        {"budget", required_argument, NULL, O_BUDGET},
        {"before", required_argument, NULL, O_BEFORE},
        {"grace", required_argument, NULL, O_GRACE},
        {"min-len", required_argument, NULL, O_MINLEN},
        {"max-traces", required_argument, NULL, O_MAXTR},
        {"simulated-controller", no_argument, NULL, O_SIMCTL},
        TORSIO_LONGOPT_QUIET,
        TORSIO_LONGOPT_HELP,
        {NULL, 0, NULL, 0},
    };
    int c, st = 0;
    long ml;
    while ((c = torsio_getopt(CMD_ACCURACY, &st, argc, argv, "h", lo)) != -1) {
        switch (c) {
        case O_TUNE: o.tune_dir = optarg; break;
        case O_DET: o.detectors = optarg; break;
        case O_JSON: o.json = 1; break;
        case O_PLOTS: o.plots_dir = optarg; break;
        case O_BUDGET:
            if (nonneg(optarg, "--budget", 1, "must be a positive rate per hour", &o.budget_per_h))
                return TORSIO_EXIT_USAGE;
            break;
        case O_BEFORE:
            if (nonneg(optarg, "--before", 0, "must be >= 0 s", &o.rule.before_s))
                return TORSIO_EXIT_USAGE;
            break;
        case O_GRACE:
            if (nonneg(optarg, "--grace", 0, "must be >= 0 s", &o.rule.grace_s))
                return TORSIO_EXIT_USAGE;
            break;
        case O_MINLEN:
            if (nonneg(optarg, "--min-len", 0, "must be >= 0 s", &o.rule.min_len_s))
                return TORSIO_EXIT_USAGE;
            break;
        case O_SIMCTL: o.simulated_controller = 1; break;
        case O_MAXTR:
            if (torsio_parse_long(CMD, "--max-traces", optarg, 1, 100000000, &ml))
                return TORSIO_EXIT_USAGE;
            o.max_traces = (int)ml;
            break;
        case 'h': usage(stdout); return TORSIO_EXIT_OK;
        default:
            if (torsio_common_option(CMD, c, optarg, &co) <= 0)
                return TORSIO_EXIT_USAGE;
        }
    }
    int quiet = co.quiet;
    if (optind != argc - 1) {
        torsio_err(CMD, "accuracy needs one benchmark set directory");
        usage(stderr);
        return 2;
    }
    o.dir = argv[optind];
    if (o.plots_dir) { /* before the run: the figures' folder can be written, and is no input */
        const char *ins[2] = {o.dir, o.tune_dir};
        if (torsio_check_out_dir(CMD, o.plots_dir, 0, "latency_cdf.png", ins, 2) != 0)
            return TORSIO_EXIT_FAIL;
    }
    char *buf = NULL;
    size_t blen = 0;
    FILE *mem = open_memstream(&buf, &blen);
    if (!mem) {
        torsio_err(CMD, "out of memory");
        return 1;
    }
    o.out = mem;
    o.log = quiet ? NULL : stderr;
    char msg[1024] = "";
    int rc = torsio_bench_accuracy(&o, msg, sizeof msg);
    fclose(mem);
    if (rc != 0) {
        torsio_err(CMD, "%s", msg);
        free(buf);
        return 1;
    }
    if (o.plots_dir) {
        static const char *const names[] = {"latency_cdf", "roc", "latency_snr", "example"};
        for (size_t k = 0; k < sizeof names / sizeof names[0]; k++)
            if (plot(o.plots_dir, names[k]) != 0) {
                free(buf);
                return 1;
            }
    }
    fwrite(buf, 1, blen, stdout);
    free(buf);
    return 0;
}

static int synth(int argc, char **argv)
{
    const char *dets = NULL;
    int json = 0, c, st = 0;
    enum { O_DET = 256, O_JSON };
    static const struct option lo[] = {
        {"detector", required_argument, NULL, O_DET},
        {"json", no_argument, NULL, O_JSON},
        TORSIO_LONGOPT_HELP,
        {NULL, 0, NULL, 0},
    };
    while ((c = torsio_getopt(CMD_SYNTH, &st, argc, argv, "h", lo)) != -1) {
        switch (c) {
        case O_DET: dets = optarg; break;
        case O_JSON: json = 1; break;
        case 'h': usage(stdout); return TORSIO_EXIT_OK;
        default: return TORSIO_EXIT_USAGE;
        }
    }
    if (optind != argc) {
        torsio_err(CMD, "synth takes no arguments");
        return 2;
    }
    char *buf = NULL;
    size_t blen = 0;
    FILE *mem = open_memstream(&buf, &blen);
    if (!mem)
        return 1;
    char msg[1024] = "";
    int rc = torsio_bench_synth(mem, json, dets, msg, sizeof msg);
    fclose(mem);
    if (rc != 0) {
        torsio_err(CMD, "%s", msg);
        free(buf);
        return 1;
    }
    fwrite(buf, 1, blen, stdout);
    free(buf);
    return 0;
}

static int speed(int argc, char **argv)
{
    torsio_bench_speed_opts o;
    torsio_bench_speed_defaults(&o);
    long v;
    int c, st = 0;
    enum { O_RUNS = 256, O_SECONDS, O_NOSIM, O_NODATA, O_JSON };
    static const struct option lo[] = {
        {"runs", required_argument, NULL, O_RUNS},
        {"seconds", required_argument, NULL, O_SECONDS},
        {"no-sim", no_argument, NULL, O_NOSIM},
        {"no-dataset", no_argument, NULL, O_NODATA},
        {"json", no_argument, NULL, O_JSON},
        TORSIO_LONGOPT_HELP,
        {NULL, 0, NULL, 0},
    };
    while ((c = torsio_getopt(CMD_SPEED, &st, argc, argv, "h", lo)) != -1) {
        switch (c) {
        case O_RUNS:
            if (torsio_parse_long(CMD, "--runs", optarg, 1, 1000, &v))
                return TORSIO_EXIT_USAGE;
            o.runs = (int)v;
            break;
        case O_SECONDS:
            if (torsio_parse_double(CMD, "--seconds", optarg, &o.seconds) || !(o.seconds >= 1) ||
                o.seconds > 36000) {
                torsio_err(CMD, "--seconds must be in [1, 36000]");
                return TORSIO_EXIT_USAGE;
            }
            break;
        case O_NOSIM: o.sim = 0; break;
        case O_NODATA: o.dataset = 0; break;
        case O_JSON: o.json = 1; break;
        case 'h': usage(stdout); return TORSIO_EXIT_OK;
        default: return TORSIO_EXIT_USAGE;
        }
    }
    if (optind != argc) {
        torsio_err(CMD, "speed takes no arguments");
        return 2;
    }
    char *buf = NULL;
    size_t blen = 0;
    FILE *mem = open_memstream(&buf, &blen);
    if (!mem)
        return 1;
    o.out = mem;
    o.log = stderr;
    char msg[1024] = "";
    int rc = torsio_bench_speed(&o, msg, sizeof msg);
    fclose(mem);
    if (rc != 0) {
        torsio_err(CMD, "%s", msg);
        free(buf);
        return 1;
    }
    fwrite(buf, 1, blen, stdout);
    free(buf);
    return 0;
}

int torsio_cmd_bench(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    const char *s = argv[1];
    if (strcmp(s, "--help") == 0 || strcmp(s, "-h") == 0) {
        usage(stdout);
        return 0;
    }
    if (strcmp(s, "accuracy") == 0)
        return accuracy(argc - 1, argv + 1);
    if (strcmp(s, "synth") == 0)
        return synth(argc - 1, argv + 1);
    if (strcmp(s, "speed") == 0)
        return speed(argc - 1, argv + 1);
    static const char *const names[] = {"accuracy", "synth", "speed"};
    const char *near = torsio_suggest(s, names, 3);
    if (near)
        torsio_err(CMD, "unknown benchmark '%s' (did you mean '%s'? accuracy, synth, speed)", s,
                   near);
    else
        torsio_err(CMD, "unknown benchmark '%s' (accuracy, synth, speed)", s);
    return TORSIO_EXIT_USAGE;
}
