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

static void usage(FILE *f)
{
    fprintf(
        f,
        "usage: torsio bench accuracy DIR [--tune DIR] [--detector NAME[,NAME...]] [--json]\n"
        "                    [--plots DIR] [--budget PER_H] [--before S] [--grace S] [--min-len "
        "S]\n"
        "                    [--max-traces N] [--quiet]\n"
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
        "synth     the detector's acceptance procedure (synthetic i1q: P_d against SNR, band\n"
        "          coverage, onset time, sustained, interference, noise steps, glitches,\n"
        "          rates) as a table, one column per detector\n"
        "speed     detector samples/s per core and ns/sample, state bytes, heap growth after\n"
        "          create; simulator and dataset generation speed; medians of --runs (5)\n\n"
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
    int quiet = 0;
    static const struct option lo[] = {{"tune", required_argument, 0, 't'},
                                       {"detector", required_argument, 0, 'd'},
                                       {"json", no_argument, 0, 'j'},
                                       {"plots", required_argument, 0, 'p'},
                                       {"budget", required_argument, 0, 'b'},
                                       {"before", required_argument, 0, 'B'},
                                       {"grace", required_argument, 0, 'g'},
                                       {"min-len", required_argument, 0, 'L'},
                                       {"max-traces", required_argument, 0, 'm'},
                                       {"quiet", no_argument, 0, 'q'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    int c;
    long ml;
    optind = 1;
    while ((c = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
        switch (c) {
        case 't': o.tune_dir = optarg; break;
        case 'd': o.detectors = optarg; break;
        case 'j': o.json = 1; break;
        case 'p': o.plots_dir = optarg; break;
        case 'b':
            if (torsio_parse_double(CMD, "--budget", optarg, &o.budget_per_h) ||
                !(o.budget_per_h > 0)) {
                torsio_err(CMD, "--budget must be a positive rate per hour");
                return 2;
            }
            break;
        case 'B':
            if (torsio_parse_double(CMD, "--before", optarg, &o.rule.before_s) ||
                o.rule.before_s < 0) {
                torsio_err(CMD, "--before must be >= 0 s");
                return 2;
            }
            break;
        case 'g':
            if (torsio_parse_double(CMD, "--grace", optarg, &o.rule.grace_s) ||
                o.rule.grace_s < 0) {
                torsio_err(CMD, "--grace must be >= 0 s");
                return 2;
            }
            break;
        case 'L':
            if (torsio_parse_double(CMD, "--min-len", optarg, &o.rule.min_len_s) ||
                o.rule.min_len_s < 0) {
                torsio_err(CMD, "--min-len must be >= 0 s");
                return 2;
            }
            break;
        case 'm':
            if (torsio_parse_long(CMD, "--max-traces", optarg, 1, 100000000, &ml))
                return 2;
            o.max_traces = (int)ml;
            break;
        case 'q': quiet = 1; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc - 1) {
        torsio_err(CMD, "accuracy needs one benchmark set directory");
        usage(stderr);
        return 2;
    }
    o.dir = argv[optind];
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
    int json = 0, c;
    static const struct option lo[] = {{"detector", required_argument, 0, 'd'},
                                       {"json", no_argument, 0, 'j'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    optind = 1;
    while ((c = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
        switch (c) {
        case 'd': dets = optarg; break;
        case 'j': json = 1; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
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
    int c;
    static const struct option lo[] = {{"runs", required_argument, 0, 'r'},
                                       {"seconds", required_argument, 0, 's'},
                                       {"no-sim", no_argument, 0, 'S'},
                                       {"no-dataset", no_argument, 0, 'D'},
                                       {"json", no_argument, 0, 'j'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    optind = 1;
    while ((c = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
        switch (c) {
        case 'r':
            if (torsio_parse_long(CMD, "--runs", optarg, 1, 1000, &v))
                return 2;
            o.runs = (int)v;
            break;
        case 's':
            if (torsio_parse_double(CMD, "--seconds", optarg, &o.seconds) || !(o.seconds >= 1) ||
                o.seconds > 36000) {
                torsio_err(CMD, "--seconds must be in [1, 36000]");
                return 2;
            }
            break;
        case 'S': o.sim = 0; break;
        case 'D': o.dataset = 0; break;
        case 'j': o.json = 1; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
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
    torsio_err(CMD, "unknown benchmark '%s' (accuracy, synth, speed)", s);
    return 2;
}
