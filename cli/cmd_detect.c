/* `torsio detect`: run the streaming detector (detect/include/torsio/detect.h) over a recorded
 * current — an audio file with its sidecar, a CSV, or raw float32 piped live — and print the
 * events as CSV or JSON Lines; optionally turn phase currents into i1q first (torsio/phase.h) and draw
 * i1q, the tracked mode and the flags with gnuplot. The recording streams through in blocks, so
 * its length is not bounded by memory; a file's events are printed only once the whole file has
 * been read without error, so bad input leaves no partial output. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "plot.h"
#include "sanity.h"
#include "torsio/detect.h"
#include "torsio/phase.h"
#include "torsio/recording.h"
#include "util.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *const CMD = "detect";

#define BLOCK    4096  /* frames read per block from a file */
#define EV_CAP   256   /* events per process call */
#define PLOT_DT  0.01  /* [s] track sampling for --plot */
#define PLOT_MAX 20000 /* plot points kept; beyond, buckets merge pairwise */

static void usage(FILE *f)
{
    fprintf(
        f,
        "usage: torsio detect FILE|- [--drive d.json] [--channel N|NAME] [--d-channel N|NAME]\n"
        "                     [--reference N|NAME] [--rate HZ] [--scale A_PER_UNIT]\n"
        "                     [--channels K] [--phases IA,IB[,IC] [--id0 A] [--braking]\n"
        "                     [--phase-skew S]]\n"
        "                     [--json] [--plot FILE.png|.svg|.pdf] [--false-alarm PER_H]\n"
        "                     [--min-axle KNM | --min-amp A] [--min-duration S]\n"
        "                     [--lines HZ[,HZ...]] [--stream] [--no-sidecar] [--quiet]\n\n"
        "Runs the streaming slip / torsional-oscillation detector on a recorded traction motor\n"
        "current i1q (optionally with i1d and the reference i1q*).\n\n"
        "input:\n"
        "  FILE.wav|.flac|...  any libsndfile format; channel names and scales from the sidecar\n"
        "                      FILE.flac.json of torsio sim (physical = stored sample x scale)\n"
        "  FILE.csv|.txt       header line with column names; a time column t, time or Zeit\n"
        "                      (not a channel; t_ms, \"t [ms]\", \"Zeit in s\", t_usec, ... in\n"
        "                      that unit) gives the rate (--rate must agree with it) and must\n"
        "                      be uniform (jitter up to 1/4 step is read); a\n"
        "                      row a logger dropped (a time stamp whole sample steps after\n"
        "                      the one before, up to 60 s) is a gap. ';' or tab between the\n"
        "                      fields with a decimal comma (0,5) is read; a column of text\n"
        "                      (a status flag) reads as NaN and cannot be a channel\n"
        "  -, FILE.f32|.raw    raw little-endian float32 frames, K interleaved channels; needs\n"
        "                      --rate; '-' reads stdin live\n"
        "  --channel N|NAME    i1q: 0-based channel index or name (default: \"i1q\" if a channel\n"
        "                      has that name, else 0)\n"
        "  --d-channel N|NAME  i1d, fed to the detector as TORSIO_IN_ID\n"
        "  --reference N|NAME  i1q*, the current controller's reference (TORSIO_IN_IQ_REF)\n"
        "  --rate HZ           sample rate (overrides an audio header's, with a note; required\n"
        "                      for raw input)\n"
        "  --scale A_PER_UNIT  amperes per unit of a recording without a sidecar: audio, CSV\n"
        "                      and raw alike (default 1; a sidecar gives each channel's scale).\n"
        "                      An integer WAV/FLAC's unit is its full scale (a 16-bit sample\n"
        "                      reads sample/32768): A_PER_UNIT = amperes at full scale\n"
        "                      (= A per LSB x 32768 for 16 bits)\n"
        "  --channels K        interleaved channels of raw input (default 1)\n");
    fprintf(f,
            "  --phases IA,IB[,IC] phase currents (names or indices) instead of i1q: Clarke, an\n"
            "                      FFT acquisition of f1 over the first 0.1 s (i1q from the\n"
            "                      current's magnitude meanwhile), a 10 Hz PLL on the rotor-flux\n"
            "                      angle estimated as angle(i) -+ acos(id/|i|), id = min(id0, |i|\n"
            "                      cos 15 deg), and Park into its frame: the field-oriented i1q,\n"
            "                      exact for |i| above id/cos 15 deg. id is the drive's: id0 =\n"
            "                      psi2_ref/Lh up to its field-weakening onset, above it the i1d\n"
            "                      its law sets at the PLL's f1 and the transform's i1q.\n"
            "                      Only this i1q (and --reference) is fed to the detector, not an\n"
            "                      i1d; the PLL's f1 is, every 10 ms, so interference lines at\n"
            "                      k f1 (sensor offsets, gain mismatch, inverter) are explained.\n"
            "                      A name with a leading - negates that phase (a sensor mounted\n"
            "                      the other way round: --phases ia,-ib,ic); with three phases an\n"
            "                      inverted one is found (they sum to zero only with it negated)\n"
            "                      and negated, with a note. Two phases or three, any order (a\n"
            "                      swapped order reads as reverse rotation, f1 < 0, same i1q);\n"
            "                      three that make no rotating vector (a phase recorded twice)\n"
            "                      are refused before any output, naming the pair.\n"
            "                      Sensor offsets and gain mismatch are calibrated out, clipped\n"
            "                      samples rebuilt (three phases), held samples and a CSV's\n"
            "                      dropped rows are gaps; the inverter's 6 f1 harmonics removed.\n"
            "                      (Method, limits and measured accuracy: docs/phases.md)\n"
            "  --id0 A             magnetising current for --phases at every speed (default: the\n"
            "                      drive's psi2_ref/Lh, 320 A for the embedded drive, and its\n"
            "                      field weakening above the onset; 0: i1q = |i|)\n"
            "  --braking           for --phases: the recording is regenerative braking (i1q < 0,\n"
            "                      the current lags the flux); the phase currents alone cannot\n"
            "                      tell, and braking read as motoring gives +|i1q| and only\n"
            "                      cos(2 x load angle) of an oscillation (default: motoring)\n"
            "  --phase-skew S      for --phases: one converter multiplexed over the phases, the\n"
            "                      second sampled S seconds after the first, the third 2 S\n"
            "                      (e.g. 1/(3 fs) for a scan spread over the frame); each is\n"
            "                      interpolated back to the first's instant. List the phases in\n"
            "                      the converter's order. At most one frame: (n - 1) S fs <= 1\n"
            "  --no-sidecar        ignore FILE.flac.json (or FILE.json) next to an audio file\n\n");
    fprintf(
        f,
        "detector:\n"
        "  --drive d.json      drive description, or default|worn (default: the drive recorded in\n"
        "                      the sidecar of a simulated trace, else the embedded drive)\n"
        "  --false-alarm PER_H false-alarm target [1/h] (default 0.1)\n"
        "  --min-axle KNM      torsion flag limit on the axle-torque amplitude (default 5)\n"
        "  --min-amp A         torsion flag limit on the i1q amplitude instead\n"
        "  --min-duration S    minimum oscillation duration (default 0.1)\n"
        "  --lines HZ[,HZ...]  known interference lines (supply harmonics, a sensor's own tone\n"
        "                      and the like), up to %d, each > 0 and below half the sample\n"
        "                      rate: explained and cancelled, so they raise nothing and hide\n"
        "                      nothing at other frequencies. A stationary tone over the limit\n"
        "                      in the band that nothing explains is flagged as one torsion\n"
        "                      event with unexplained 1 (see output); listing it here is how\n"
        "                      an engineer who knows the line's source silences it\n\n",
        TORSIO_DETECT_MAX_LINES);
    fprintf(
        f,
        "output (stdout):\n"
        "  CSV with the header\n"
        "    phase,id,kind,start,end,t_start,t_end,onset,t_onset,freq_hz,amp_A,axle_kNm,zeta,\n"
        "    growth_per_s,confidence,stationary,unexplained,loop_open\n"
        "  one row per event: kind torsion|slip|warning; start/end/onset are sample indices\n"
        "  (0 = first frame) and t_* the same in seconds (plus the CSV's first time stamp);\n"
        "  freq_hz the tracked mode frequency, amp_A the peak i1q amplitude at the mode, axle_kNm\n"
        "  the axle-torque amplitude through the linear model, zeta the modal damping ratio\n"
        "  (negative: self-excited), growth_per_s the envelope growth rate, confidence in [0,1];\n"
        "  stationary 1 when a torsion flag was a tone of constant frequency and amplitude,\n"
        "  unexplained 1 when it is a stationary in-band tone over the limit that nothing\n"
        "  explains as interference (not moving, no harmonic family, not listed with --lines,\n"
        "  no k f1 line): flagged because a protection errs on the safe side, one event for as\n"
        "  long as the tone lasts (0 otherwise); loop_open 1 when the current loop was open (the\n"
        "  drive at its voltage limit) as the amplitude was taken: axle_kNm is then through the\n"
        "  open loop's gain, 3-10x the closed loop's (all three empty for slip events). An unknown "
        "value\n"
        "  is an empty field (JSON null), never a placeholder.\n"
        "  From a file: one row per completed event (phase \"cleared\"), in order of start,\n"
        "  printed when the whole file has been read (events still raised at the end are closed\n"
        "  there). Live ('-' or --stream): a \"raised\" row the moment a flag goes up (end -1,\n"
        "  t_end empty) and a \"cleared\" row with the same id when it goes down, flushed at\n"
        "  once (rows printed stay if the stream later turns out bad; the exit status tells).\n"
        "  --json              JSON Lines with the same fields (end and t_end null while raised)\n"
        "  --plot FIG          figure, .png, .svg or .pdf by the extension: i1q (min/max/mean\n"
        "                      per bucket), tracked frequency and amplitude every 10 ms\n"
        "                      (coarser and peak-held beyond 20000 points), flags shaded\n"
        "                      (torsion blue, slip red, warning orange); sidecar labels as\n"
        "                      strips on top; needs gnuplot\n"
        "  --quiet             no summary line on stderr\n\n"
        "Options take --opt VALUE or --opt=VALUE and unambiguous prefixes; '--' ends them.\n"
        "exit status: 0 the run completed (with or without events), 1 bad input or data, or the\n"
        "figure could not be written, 2 usage error.\n");
}

/* ---------------------------------------------------------------- events */

#define GAP_WARN_MAX 10 /* gaps named one by one on stderr; the rest are only counted */

/* Name a non-finite sample on stderr: once per gap (the first bad sample after a good one), for
 * the first GAP_WARN_MAX gaps. */
static void gap_warn(const char *file, int64_t at, int chan, const char *chan_name, double v,
                     int *nwarn, int64_t *last_bad)
{
    if (at > *last_bad + 1) {
        /* a channel without a name (raw input, an audio file without a sidecar) by its index */
        char nm[96] = "";
        if (chan_name && chan_name[0])
            snprintf(nm, sizeof nm, " (\"%s\")", chan_name);
        if (*nwarn < GAP_WARN_MAX)
            torsio_err(CMD,
                       "warning: %s: sample %lld of channel %d%s is %s: a gap, the detector "
                       "holds its decisions over it%s",
                       file, (long long)at, chan, nm, isnan(v) ? "NaN" : "infinite",
                       *nwarn + 1 == GAP_WARN_MAX ? " (further gaps only counted)" : "");
        (*nwarn)++;
    }
    *last_bad = at;
}

/* The frame at 'at' is one the CSV's time column skipped (read as NaN): the gap is reported
 * once at the end, not sample by sample. Only asked for non-finite samples. */
static int dropped_row(const torsio_recording *rec, int64_t at)
{
    return torsio_rec_dropped(rec, NULL) > 0 && torsio_rec_is_dropped(rec, at);
}

static const char *kind_name(int k)
{
    switch (k) {
    case TORSIO_EV_TORSION: return "torsion";
    case TORSIO_EV_SLIP: return "slip";
    case TORSIO_EV_WARNING: return "warning";
    default: return "unknown";
    }
}

typedef struct out_ctx {
    int json;
    double rate, t0; /* [Hz], [s] */
} out_ctx;

static void csv_header(void)
{
    printf("phase,id,kind,start,end,t_start,t_end,onset,t_onset,freq_hz,amp_A,axle_kNm,zeta,"
           "growth_per_s,confidence,stationary,unexplained,loop_open\n");
}

/* A non-finite value as JSON null / empty CSV field. */
static void num(FILE *f, double v, int json)
{
    if (isfinite(v))
        fprintf(f, "%.6g", v);
    else if (json)
        fputs("null", f);
}

static void print_event(const out_ctx *o, const torsio_event *e)
{
    const char *ph = e->phase == TORSIO_EV_RAISED ? "raised" : "cleared";
    double ts = o->t0 + (double)e->start / o->rate, to = o->t0 + (double)e->onset / o->rate;
    double te = o->t0 + (double)e->end / o->rate;
    int open = e->phase == TORSIO_EV_RAISED || e->end < 0;
    if (o->json) {
        printf("{\"phase\":\"%s\",\"id\":%llu,\"kind\":\"%s\",\"start\":%lld,\"end\":", ph,
               (unsigned long long)e->id, kind_name(e->kind), (long long)e->start);
        if (open)
            printf("null");
        else
            printf("%lld", (long long)e->end);
        printf(",\"t_start\":%.6f,\"t_end\":", ts);
        if (open)
            printf("null");
        else
            printf("%.6f", te);
        printf(",\"onset\":%lld,\"t_onset\":%.6f", (long long)e->onset, to);
        const char *k[] = {"freq_hz", "amp_A", "axle_kNm", "zeta", "growth_per_s", "confidence"};
        double v[] = {e->freq_hz, e->amp_A, e->axle_kNm, e->zeta, e->growth_per_s, e->confidence};
        for (int i = 0; i < 6; i++) {
            printf(",\"%s\":", k[i]);
            num(stdout, v[i], 1);
        }
        if (e->kind == TORSIO_EV_SLIP)
            printf(",\"stationary\":null,\"unexplained\":null,\"loop_open\":null");
        else
            printf(",\"stationary\":%s,\"unexplained\":%s,\"loop_open\":%s",
                   e->detail & TORSIO_EVD_STATIONARY ? "true" : "false",
                   e->detail & TORSIO_EVD_UNEXPLAINED ? "true" : "false",
                   e->detail & TORSIO_EVD_LOOP_OPEN ? "true" : "false");
        printf("}\n");
    } else {
        printf("%s,%llu,%s,%lld,%lld,%.6f,", ph, (unsigned long long)e->id, kind_name(e->kind),
               (long long)e->start, open ? -1LL : (long long)e->end, ts);
        if (!open)
            printf("%.6f", te);
        printf(",%lld,%.6f", (long long)e->onset, to);
        double v[] = {e->freq_hz, e->amp_A, e->axle_kNm, e->zeta, e->growth_per_s, e->confidence};
        for (int i = 0; i < 6; i++) {
            putchar(',');
            num(stdout, v[i], 0);
        }
        if (e->kind == TORSIO_EV_SLIP)
            printf(",,,");
        else
            printf(",%d,%d,%d", (e->detail & TORSIO_EVD_STATIONARY) != 0,
                   (e->detail & TORSIO_EVD_UNEXPLAINED) != 0,
                   (e->detail & TORSIO_EVD_LOOP_OPEN) != 0);
        putchar('\n');
    }
}

typedef struct evlist {
    torsio_event *v;
    size_t n, cap;
} evlist;

static int evlist_push(evlist *l, const torsio_event *e)
{
    if (l->n == l->cap) {
        size_t nc = l->cap ? 2 * l->cap : 64;
        torsio_event *p = realloc(l->v, nc * sizeof *p);
        if (!p)
            return -1;
        l->v = p;
        l->cap = nc;
    }
    l->v[l->n++] = *e;
    return 0;
}

static int ev_cmp(const void *a, const void *b)
{
    const torsio_event *x = a, *y = b;
    if (x->start != y->start)
        return x->start < y->start ? -1 : 1;
    return x->id < y->id ? -1 : x->id > y->id;
}

/* ---------------------------------------------------------------- plot data */

typedef struct plotter {
    detect_plot_pt *pt;
    size_t n;
    int64_t bucket; /* frames per bucket */
    int64_t in_bucket;
    double lo, hi, sum;
    int64_t nsum; /* finite samples in sum */
} plotter;

static void plot_merge(plotter *p)
{
    size_t m = 0;
    for (size_t i = 0; i + 1 < p->n; i += 2) {
        detect_plot_pt a = p->pt[i], b = p->pt[i + 1];
        detect_plot_pt c = b;
        c.lo = a.lo < b.lo ? a.lo : b.lo;
        c.hi = a.hi > b.hi ? a.hi : b.hi;
        c.mean = 0.5f * (a.mean + b.mean);
        /* Peak hold, so that a short oscillation stays visible in an hours-long plot. */
        c.amp = a.amp > b.amp ? a.amp : b.amp;
        c.axle = a.axle > b.axle ? a.axle : b.axle;
        c.noise = 0.5f * (a.noise + b.noise);
        p->pt[m++] = c;
    }
    if (p->n % 2)
        p->pt[m++] = p->pt[p->n - 1];
    p->n = m;
    p->bucket *= 2;
}

/* ---------------------------------------------------------------- options */

typedef struct opts {
    const char *path, *drive, *chan, *dchan, *ref, *phases, *plot;
    double rate, scale, falarm, min_axle, min_amp, min_dur, id0, skew;
    int have_falarm, have_axle, have_amp, have_dur, have_id0, have_scale, have_rate, have_skew;
    int n_lines; /* --lines */
    double lines_hz[TORSIO_DETECT_MAX_LINES];
    long channels;
    int json, stream, quiet, no_sidecar;
    int braking; /* --braking (with --phases) */
} opts;

/* --lines HZ[,HZ...]: each a finite frequency > 0, at most TORSIO_DETECT_MAX_LINES (the sample
 * rate's bound is checked once the rate is known). */
static int parse_lines(const char *arg, opts *o)
{
    o->n_lines = 0;
    const char *p = arg;
    for (;;) {
        const char *q = strchr(p, ',');
        size_t len = q ? (size_t)(q - p) : strlen(p);
        char item[64];
        if (len == 0 || len >= sizeof item) {
            torsio_err(CMD,
                       "--lines '%s': want frequencies in Hz separated by commas, e.g. "
                       "--lines 50,150",
                       arg);
            return -1;
        }
        memcpy(item, p, len);
        item[len] = '\0';
        char *end = NULL;
        errno = 0;
        double f = strtod(item, &end);
        if (end == item || *end != '\0' || errno == ERANGE || !isfinite(f) || !(f > 0.0)) {
            torsio_err(CMD, "--lines: '%s' is not a frequency > 0 in Hz", item);
            return -1;
        }
        if (o->n_lines == TORSIO_DETECT_MAX_LINES) {
            torsio_err(CMD, "--lines: at most %d lines (got more in '%s')", TORSIO_DETECT_MAX_LINES,
                       arg);
            return -1;
        }
        o->lines_hz[o->n_lines++] = f;
        if (!q)
            return 0;
        p = q + 1;
    }
}

/* Options through the shared parser (util.h): --opt=value and --opt value, unambiguous
 * prefixes, "--" ends the options, "did you mean" for a mistyped one; usage errors exit 2. */
static int parse_args(int argc, char **argv, opts *o)
{
    memset(o, 0, sizeof *o);
    enum {
        O_DRIVE = 256,
        O_CHANNEL,
        O_DCHANNEL,
        O_REFERENCE,
        O_RATE,
        O_SCALE,
        O_CHANNELS,
        O_PHASES,
        O_ID0,
        O_SKEW,
        O_BRAKING,
        O_JSON,
        O_PLOT,
        O_FALARM,
        O_MIN_AXLE,
        O_MIN_AMP,
        O_MIN_DUR,
        O_LINES,
        O_STREAM,
        O_NO_SIDECAR,
        O_QUIET
    };
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        {"drive", required_argument, NULL, O_DRIVE},
        {"channel", required_argument, NULL, O_CHANNEL},
        {"d-channel", required_argument, NULL, O_DCHANNEL},
        {"reference", required_argument, NULL, O_REFERENCE},
        {"rate", required_argument, NULL, O_RATE},
        {"scale", required_argument, NULL, O_SCALE},
        {"channels", required_argument, NULL, O_CHANNELS},
        {"phases", required_argument, NULL, O_PHASES},
        {"id0", required_argument, NULL, O_ID0},
        {"phase-skew", required_argument, NULL, O_SKEW},
        {"braking", no_argument, NULL, O_BRAKING},
        {"json", no_argument, NULL, O_JSON},
        {"plot", required_argument, NULL, O_PLOT},
        {"false-alarm", required_argument, NULL, O_FALARM},
        {"min-axle", required_argument, NULL, O_MIN_AXLE},
        {"min-amp", required_argument, NULL, O_MIN_AMP},
        {"min-duration", required_argument, NULL, O_MIN_DUR},
        {"lines", required_argument, NULL, O_LINES},
        {"stream", no_argument, NULL, O_STREAM},
        {"no-sidecar", no_argument, NULL, O_NO_SIDECAR},
        {"quiet", no_argument, NULL, O_QUIET},
        {NULL, 0, NULL, 0},
    };
    int c, st = 0;
    while ((c = torsio_getopt(CMD, &st, argc, argv, "h", longopts)) != -1) {
        double *num = NULL;
        int *have = NULL;
        const char *name = NULL;
        switch (c) {
        case 'h': usage(stdout); return -1;
        case O_DRIVE: o->drive = optarg; break;
        case O_CHANNEL: o->chan = optarg; break;
        case O_DCHANNEL: o->dchan = optarg; break;
        case O_REFERENCE: o->ref = optarg; break;
        case O_PHASES: o->phases = optarg; break;
        case O_PLOT: o->plot = optarg; break;
        case O_JSON: o->json = 1; break;
        case O_STREAM: o->stream = 1; break;
        case O_QUIET: o->quiet = 1; break;
        case O_BRAKING: o->braking = 1; break;
        case O_NO_SIDECAR: o->no_sidecar = 1; break;
        case O_CHANNELS:
            if (torsio_parse_long(CMD, "--channels", optarg, 1, 1024, &o->channels) != 0)
                return TORSIO_EXIT_USAGE;
            break;
        case O_RATE: num = &o->rate, have = &o->have_rate, name = "--rate"; break;
        case O_SCALE: num = &o->scale, have = &o->have_scale, name = "--scale"; break;
        case O_ID0: num = &o->id0, have = &o->have_id0, name = "--id0"; break;
        case O_SKEW: num = &o->skew, have = &o->have_skew, name = "--phase-skew"; break;
        case O_FALARM: num = &o->falarm, have = &o->have_falarm, name = "--false-alarm"; break;
        case O_MIN_AXLE: num = &o->min_axle, have = &o->have_axle, name = "--min-axle"; break;
        case O_MIN_AMP: num = &o->min_amp, have = &o->have_amp, name = "--min-amp"; break;
        case O_MIN_DUR: num = &o->min_dur, have = &o->have_dur, name = "--min-duration"; break;
        case O_LINES:
            if (parse_lines(optarg, o) != 0)
                return TORSIO_EXIT_USAGE;
            break;
        default: return TORSIO_EXIT_USAGE;
        }
        if (optarg && strncmp(optarg, "--", 2) == 0 && optarg[2]) {
            /* "--channel --plot x.png": the value is missing, not "--plot" (no channel, file or
             * number of ours starts with "--") */
            for (const struct option *lo = longopts; lo->name; lo++)
                if (lo->val == c) {
                    torsio_err(CMD,
                               "option --%s needs a value ('%s' is an option; usage: torsio "
                               "detect --help)",
                               lo->name, optarg);
                    break;
                }
            return TORSIO_EXIT_USAGE;
        }
        if (num) {
            if (torsio_parse_double(CMD, name, optarg, num) != 0)
                return TORSIO_EXIT_USAGE;
            if (have)
                *have = 1;
        }
    }
    for (int k = optind; k < argc; k++) {
        if (o->path) {
            torsio_err(CMD, "one input only: '%s' and '%s'", o->path, argv[k]);
            return TORSIO_EXIT_USAGE;
        }
        o->path = argv[k];
    }
    if (!o->path) {
        torsio_err(CMD, "no input: give FILE or - (torsio detect --help)");
        return 2;
    }
    int live = strcmp(o->path, "-") == 0;
    if (live)
        o->stream = 1;
    int raw = live || torsio_has_suffix(o->path, ".f32") || torsio_has_suffix(o->path, ".raw");
    if (o->have_rate && !(o->rate > 0.0 && o->rate <= 1e7)) {
        /* the detector's own range (TORSIO_DETECT_ERR_RATE_HIGH above 10 MHz); 0 is not "the
         * file's rate": leave --rate out for that */
        torsio_err(CMD, "--rate %g: want a sample rate in (0, 10 MHz] [Hz]", o->rate);
        return 2;
    }
    if (!o->have_rate && raw) {
        torsio_err(CMD, "raw float32 input has no header: --rate HZ is required");
        return 2;
    }
    if (o->channels && !raw) {
        torsio_err(CMD, "--channels is for raw float32 input only (files say their own)");
        return 2;
    }
    if (o->have_axle && o->have_amp) {
        torsio_err(CMD, "--min-axle and --min-amp exclude each other");
        return 2;
    }
    if ((o->have_axle && !(o->min_axle >= 0.0)) || (o->have_amp && !(o->min_amp >= 0.0))) {
        torsio_err(CMD, "--min-axle/--min-amp must not be negative");
        return 2;
    }
    if (o->phases && (o->chan || o->dchan)) {
        torsio_err(CMD, "--phases replaces --channel and --d-channel");
        return 2;
    }
    if (o->braking && !o->phases) {
        torsio_err(CMD, "--braking is for --phases only");
        return TORSIO_EXIT_USAGE;
    }
    if (o->have_id0 && !o->phases) {
        torsio_err(CMD, "--id0 is for --phases only");
        return 2;
    }
    if (o->have_skew && !o->phases) {
        torsio_err(CMD, "--phase-skew is for --phases only");
        return 2;
    }
    if (o->have_id0 && !(o->id0 >= 0.0)) {
        torsio_err(CMD, "--id0 must not be negative");
        return 2;
    }
    if (o->have_scale && !(o->scale > 0.0)) {
        torsio_err(CMD, "--scale must be positive (amperes per unit of the recording)");
        return 2;
    }
    if (o->plot && !torsio_plot_ext_ok(o->plot)) {
        torsio_err(CMD, "--plot %s: the figure must end in .png, .svg or .pdf", o->plot);
        return 2;
    }
    return 0;
}

/* ---------------------------------------------------------------- run */

/* Smallest peak phase current of a recording, relative to the transform's id0 (the phase
 * transform's MAG_MIN too): below it the currents are not this drive's in amperes. */
#define PHASE_MIN_ID0 0.05

/* A phase sensor mounted the other way round (or wired with its leads swapped) records -i of
 * its phase. With three phases the machine's currents sum to zero, so the recorded sum z = ia +
 * ib + ic is the sensors' offsets and gain errors alone, while one inverted phase k makes it
 * -2 i_k, and z - 2 x_k is small again. The test is on variances over the frames so far (the
 * offsets, constant, drop out): phase k is taken as inverted when var(z - 2 x_k) < var(z) /
 * INV_RATIO and var(z) > (var(xa) + var(xb) + var(xc)) / INV_SHARE (a zero sequence carrying a
 * share of the phases' own variation no gain error gives: inverted it is 4/3 of it, a 1 % gain
 * error 1e-4 of it); the signs are taken as right once var(z) < sum / INV_RIGHT and every
 * var(z - 2 x_k) > INV_RATIO var(z). Scale-free (noise alone leaves both undecided), decided
 * once, from INV_MIN_FRAMES frames on; the rows of the block the decision is taken in (the
 * first block: every frame before it) are negated too, earlier blocks went through as recorded.
 *
 * A DEAD phase (round 22: a sensor that failed, its lead off, a channel wired to nothing) records
 * no current, 0 or its own offset and noise, and the sum is then the machine's current in that
 * phase: z = -i_k. No sign makes that sum small (z - 2 x_k = z), yet over the first frames, less
 * than a revolution, the variances can pass for an inverted phase (a phase near its peak varies
 * little: phase a dead at 8 m/s was taken for phase b inverted, and every i1q after it was
 * wrong). So phase k is dead when, over at least one revolution of the Clarke vector as given
 * (every live phase has swung through its whole range then), var(x_k) INV_RIGHT < var(x_j) for
 * both other phases (a phase under 1/8 of the others' rms: no gain error gives that) and
 * var(z) > sum / INV_SHARE; from its decision on (the rows of that block too) it is rebuilt as
 * -(x_i + x_j), the current the two live phases say it carries (their offsets' sum becomes its
 * offset: the two-sensor case, which the calibration handles). No phase is taken as inverted
 * while one's variance is under 1 / INV_RIGHT of another's (before a revolution a flat phase is
 * no evidence either way; a live one leaves that bound within a fraction of a revolution). */
#define INV_RATIO      16.0
#define INV_SHARE      4.0
#define INV_RIGHT      64.0
#define INV_MIN_FRAMES 32
typedef struct {
    double n, m[4], q[4]; /* frames; sums and sums of squares of z, z - 2 xa, z - 2 xb, z - 2 xc */
    double xm[3], xq[3];  /* the same of each phase */
    double turn, prev;    /* the Clarke vector's turn since the start [rad], its last angle */
    int have_prev;
    int decided; /* 0 undecided, 1 right, 2 + k phase k inverted, 5 + k phase k dead */
} inv_check;

static double inv_var(double n, double m, double q) { return q / n - (m / n) * (m / n); }

/* A dead phase k of frame r rebuilt as the current the two live phases say it carries. */
static void dead_rebuild(float *r, int k) { r[k] = -(r[(k + 1) % 3] + r[(k + 2) % 3]); }

/* The turn of a vector from its last angle *prev (none yet: *have 0) to angle a, wrapped into
 * [-pi, pi) [rad]; a becomes the last. */
static double turn_to(double *prev, int *have, double a)
{
    double d = *have ? a - *prev : 0.0;
    d -= 2.0 * M_PI * floor((d + M_PI) / (2.0 * M_PI));
    *prev = a;
    *have = 1;
    return d;
}

/* One frame of three finite phase currents (as the user's signs give them); returns the
 * phase found inverted (0-2) or 3 + the phase found dead (3-5) once, at its decision, else -1. */
static int inv_step(inv_check *c, const float *x)
{
    if (c->decided)
        return -1;
    double z = (double)x[0] + (double)x[1] + (double)x[2];
    c->turn += turn_to(&c->prev, &c->have_prev,
                       atan2(((double)x[1] - (double)x[2]) / sqrt(3.0),
                             (2.0 * (double)x[0] - (double)x[1] - (double)x[2]) / 3.0));
    c->n += 1.0;
    for (int k = 0; k < 4; k++) {
        double v = k ? z - 2.0 * (double)x[k - 1] : z;
        c->m[k] += v;
        c->q[k] += v * v;
    }
    for (int k = 0; k < 3; k++) {
        c->xm[k] += x[k];
        c->xq[k] += (double)x[k] * x[k];
    }
    if (c->n < INV_MIN_FRAMES)
        return -1;
    double v0 = inv_var(c->n, c->m[0], c->q[0]), sum = 0.0, vmin = INFINITY;
    double xv[3], xlo = INFINITY, xhi = 0.0;
    int kmin = 0, klo = 0;
    for (int k = 0; k < 3; k++) {
        xv[k] = inv_var(c->n, c->xm[k], c->xq[k]);
        sum += xv[k];
        if (xv[k] < xlo) {
            xlo = xv[k];
            klo = k;
        }
        xhi = xv[k] > xhi ? xv[k] : xhi;
        double v = inv_var(c->n, c->m[k + 1], c->q[k + 1]);
        if (v < vmin) {
            vmin = v;
            kmin = k;
        }
    }
    if (xlo * INV_RIGHT < xhi) {
        /* one phase flat: dead once it stays so over a revolution, no inversion meanwhile */
        double xmid = xv[(klo + 1) % 3] < xv[(klo + 2) % 3] ? xv[(klo + 1) % 3] : xv[(klo + 2) % 3];
        if (fabs(c->turn) >= 2.0 * M_PI && xlo * INV_RIGHT < xmid && v0 > sum / INV_SHARE) {
            c->decided = 5 + klo;
            return 3 + klo;
        }
        return -1;
    }
    if (v0 > sum / INV_SHARE && vmin < v0 / INV_RATIO) {
        c->decided = 2 + kmin;
        return kmin;
    }
    if (v0 < sum / INV_RIGHT && vmin > INV_RATIO * v0)
        c->decided = 1;
    return -1;
}

/* With two sensors an inverted one cannot be told from a sum; it squeezes the Clarke vector
 * (ia, (ia + 2 ib) / sqrt 3) into an ellipse of axis ratio 1/3 turning backwards, while right
 * sensors trace a circle (a 1 % gain error: |E v^2| / E |v|^2 = 0.01). Over each revolution of
 * the vector (its angle through 2 pi within ELL_REV_S; a stretch standing still is left out),
 * v^2 and |v|^2 are summed for the sensors as given and with the second negated; the ratio
 * |sum v^2| / sum |v|^2 over the revolutions is 0.8 for the inverted pattern. Reported at the
 * end, before any output: the ratio over ELL_BAD for the sensors as given and under 1 / INV_RATIO
 * of it with the second negated, over ELL_MIN_REVS revolutions, is an error naming -IB.
 *
 * The ratio is the negative sequence's share: for v = P e^{j theta} + N e^{-j theta} it is
 * 2 |P| |N| / (|P|^2 + |N|^2), 0 for a machine's rotating currents, 1 for a vector that only
 * swings along a line. So with three phases (after an inverted one is negated) the same sums on
 * their Clarke vector tell a channel order no sign fixes (round 17): one phase recorded twice
 * ("a,a,c": a line, 1.00 on the survey's seed trace), two columns of the same phase one negated
 * ("a,b,a", which the sum test takes for an inverted phase: 0.66), a channel that is no phase
 * current; the right order gives 0.0015 there, offsets of (8, -5, 3) A or 10 A of mains hum
 * in one phase 0.0015 too. ELL_BAD (a negative sequence of 13 % of the positive; the
 * calibration takes |kappa| over 0.1 for a broken sensor already) is the bound for both. */
#define ELL_REV_S    2.0
#define ELL_BAD      0.25
#define ELL_MIN_REVS 3
typedef struct {
    double c[2][2], p[2]; /* totals over whole revolutions: sum v^2 (re, im), sum |v|^2 */
    double rc[2][2], rp[2], rn, turn, prev; /* the revolution being traced */
    int have_prev;
    uint64_t revs;
    /* three phases: sums and sums of squares of x_j - x_k and x_j + x_k and of each x_k over
     * all frames (pairs 01, 02, 12): which two channels carry one current */
    double n, pm[3][2], pq[3][2], xm[3], xq[3];
} ell_check;

/* One frame of the Clarke vector, al + j be[s], s = 0 the sensors as given, 1 the variant (two
 * sensors only: nvar 2; three phases have none, nvar 1). */
static void ell_add(ell_check *e, double al, const double *be, int nvar, double rev_frames)
{
    for (int s = 0; s < nvar; s++) {
        e->rc[s][0] += al * al - be[s] * be[s];
        e->rc[s][1] += 2.0 * al * be[s];
        e->rp[s] += al * al + be[s] * be[s];
    }
    e->turn += turn_to(&e->prev, &e->have_prev, atan2(be[0], al));
    e->rn += 1.0;
    int done = fabs(e->turn) >= 2.0 * M_PI;
    if (done || e->rn > rev_frames) {
        for (int s = 0; s < 2 && done; s++) {
            e->c[s][0] += e->rc[s][0];
            e->c[s][1] += e->rc[s][1];
            e->p[s] += e->rp[s];
        }
        e->revs += (uint64_t)done;
        memset(e->rc, 0, sizeof e->rc);
        e->rp[0] = e->rp[1] = e->rn = e->turn = 0.0;
    }
}

/* Two sensors: the vector as given and with the second negated. */
static void ell_step(ell_check *e, const float *x, double rev_frames)
{
    double be[2] = {((double)x[0] + 2.0 * (double)x[1]) / sqrt(3.0),
                    ((double)x[0] - 2.0 * (double)x[1]) / sqrt(3.0)};
    ell_add(e, x[0], be, 2, rev_frames);
}

/* Three phases (their signs as the run uses them): the Clarke vector, and the pairs' sums. */
static void ell_step3(ell_check *e, const float *x, double rev_frames)
{
    double a = x[0], b = x[1], c = x[2], be = (b - c) / sqrt(3.0);
    ell_add(e, (2.0 * a - b - c) / 3.0, &be, 1, rev_frames);
    e->n += 1.0;
    for (int k = 0, j = 0; j < 3; j++) {
        e->xm[j] += x[j];
        e->xq[j] += (double)x[j] * x[j];
        for (int i = j + 1; i < 3; i++, k++)
            for (int s = 0; s < 2; s++) {
                double d = (double)x[j] + (s ? 1.0 : -1.0) * (double)x[i];
                e->pm[k][s] += d;
                e->pq[k][s] += d * d;
            }
    }
}

/* The negative sequence's share over the revolutions of variant s (0 as given). */
static double ell_ratio(const ell_check *e, int s)
{
    return e->p[s] > 0.0 ? hypot(e->c[s][0], e->c[s][1]) / e->p[s] : 0.0;
}

/* 1 when the second of two sensors looks inverted (see ell_check). */
static int ell_inverted(const ell_check *e, double *r0, double *r1)
{
    *r0 = ell_ratio(e, 0);
    *r1 = ell_ratio(e, 1);
    return e->revs >= ELL_MIN_REVS && *r0 > ELL_BAD && *r1 < *r0 / INV_RATIO;
}

/* Three phases: 1 when their vector is no rotating one (see ell_check); pair[0] < pair[1] the
 * two phases whose difference (*sum 0) or sum (*sum 1) varies least, under 1 / INV_RATIO of the
 * two's own variance (-1, -1 if none): one current in two channels. */
static int ell_unbalanced(const ell_check *e, double *r, int pair[2], int *sum)
{
    *r = ell_ratio(e, 0);
    pair[0] = pair[1] = -1;
    *sum = 0;
    static const int pj[3] = {0, 0, 1}, pi[3] = {1, 2, 2};
    double best = 1.0 / INV_RATIO;
    for (int k = 0; k < 3 && e->n > 0.0; k++) {
        double own =
            inv_var(e->n, e->xm[pj[k]], e->xq[pj[k]]) + inv_var(e->n, e->xm[pi[k]], e->xq[pi[k]]);
        for (int s = 0; s < 2 && own > 0.0; s++) {
            double q = inv_var(e->n, e->pm[k][s], e->pq[k][s]) / own;
            if (q < best) {
                best = q;
                pair[0] = pj[k];
                pair[1] = pi[k];
                *sum = s;
            }
        }
    }
    return e->revs >= ELL_MIN_REVS && *r > ELL_BAD;
}

/* Split "a,b[,c]" into names (in place in buf). */
static int split_phases(const char *spec, char *buf, size_t len, char **names)
{
    snprintf(buf, len, "%s", spec);
    int n = 0;
    char *save = NULL;
    for (char *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        if (n == 3)
            return -1;
        names[n++] = t;
    }
    return n;
}

int torsio_cmd_detect(int argc, char **argv)
{
    opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc < 0)
        return TORSIO_EXIT_OK; /* --help */
    if (rc)
        return TORSIO_EXIT_USAGE;

    char msg[1024];
    const char *name = strcmp(o.path, "-") == 0 ? "stdin" : o.path;
    char *pnames[3] = {NULL, NULL, NULL};
    char pbuf[512];
    int nphase = 0;
    if (o.phases) {
        nphase = split_phases(o.phases, pbuf, sizeof pbuf, pnames);
        if (nphase < 2) {
            torsio_err(CMD, "--phases wants two or three channels: IA,IB[,IC]");
            return 2;
        }
    }

    if (o.plot) {
        /* Fail before the work, not after it, if the figure cannot be written there: gnuplot
         * missing, the figure the same file as an input, or its folder not writable. */
        if (!torsio_have_gnuplot()) {
            torsio_err(CMD, "--plot needs gnuplot, which is not installed (Debian: apt-get "
                            "install gnuplot-nox)");
            return TORSIO_EXIT_FAIL;
        }
        torsio_outfile probe;
        if (torsio_out_open(&probe, o.plot, "wb") != 0) {
            torsio_err(CMD, "--plot: cannot write %s: %s", o.plot, strerror(errno));
            torsio_out_abort(&probe);
            return TORSIO_EXIT_FAIL;
        }
        torsio_out_abort(&probe);
        const char *outs[1] = {o.plot}, *ins[2] = {o.path, o.drive};
        if (torsio_check_outputs(CMD, outs, 1, ins, 2) != 0)
            return TORSIO_EXIT_FAIL;
    }

    torsio_drive drive;
    if (o.drive) {
        if (torsio_drive_load(o.drive, &drive, msg, sizeof msg) != 0) {
            torsio_err(CMD, "drive %s", msg); /* msg begins with the path */
            return 1;
        }
    } else {
        torsio_drive_default(&drive);
    }

    torsio_rec_opts ro = {.rate = o.rate,
                          .scale = o.scale,
                          .raw_channels = (int)o.channels,
                          .no_sidecar = o.no_sidecar};
    torsio_recording *rec = torsio_rec_open(o.path, &ro, msg, sizeof msg);
    if (!rec) {
        torsio_err(CMD, "%s", msg);
        return 1;
    }
    double rate = torsio_rec_rate(rec);
    int nch = torsio_rec_nchan(rec);
    /* Without --drive, the drive that made a simulated trace, as its sidecar records it. */
    const char *drive_from = o.drive ? o.drive : "embedded default";
    if (!o.drive && torsio_rec_drive_json(rec)) {
        if (torsio_drive_from_json(torsio_rec_drive_json(rec), &drive, msg, sizeof msg) != 0) {
            torsio_err(CMD, "%s: the sidecar's \"drive\": %s (override with --drive)", name, msg);
            torsio_rec_close(rec);
            return 1;
        }
        drive_from = "sidecar";
    }
    if (o.scale != 0.0 && torsio_rec_has_sidecar(rec) && !o.quiet)
        torsio_err(CMD, "note: --scale ignored, the sidecar gives each channel's scale");
    /* --rate against the rate the file states (a CSV's time column is checked by the reader):
     * a recorder that wrote a wrong header is what --rate is for, but the currents cannot
     * tell which is right, and every time and frequency reported scales with the choice */
    double stated = torsio_rec_stated_rate(rec);
    if (o.rate > 0.0 && stated > 0.0 && fabs(stated - rate) > 1e-9 * rate && !o.quiet)
        torsio_err(CMD,
                   "note: %s: --rate %g Hz overrides the %g Hz stated by its header%s: the "
                   "times reported scale by %.6g and the frequencies by %.6g against the "
                   "file's own%s",
                   name, rate, stated, torsio_rec_has_sidecar(rec) ? " and sidecar" : "",
                   stated / rate, rate / stated,
                   torsio_rec_nlabels(rec) ? " (the sidecar's labels keep the file's time)" : "");

    /* Channels. */
    int ci_q = -1, ci_d = -1, ci_r = -1, ci_p[3] = {-1, -1, -1};
    float psign[3] = {1.0f, 1.0f, 1.0f}; /* -1: the phase is given as -NAME, or found inverted */
    inv_check inv;
    memset(&inv, 0, sizeof inv);
    int64_t inv_at = -1; /* frame at which a phase was found inverted */
    ell_check ell;
    memset(&ell, 0, sizeof ell);
    float ppeak = 0.0f; /* the largest finite phase current [A] (a scale the file does not say) */
    int inv_k = -1;
    int dead_k = -1;      /* a phase found dead (round 22), rebuilt from the other two */
    int64_t dead_at = -1; /* frame at which it was */
    rc = 1;
    torsio_detector *det = NULL;
    torsio_phase *ph = NULL;
    float phase_range = 0.0f;
    int64_t acq_frames = 0; /* frames of the phase transform's acquisition */
    double id0_used = 0.0;  /* the phase transform's id0 [A] */
    int64_t f1_step = 1;    /* frames between f1 updates of the detector (10 ms) */
    float *buf = NULL, *fr = NULL, *abc = NULL, *dq = NULL, *f1b = NULL;
    plotter pl = {0};
    evlist evs = {0};
    if (nphase) {
        if (nch < nphase && strcmp(torsio_rec_format(rec), "raw float32") == 0) {
            torsio_err(CMD,
                       "--phases names %d channels, %s has %d: raw float32 frames need "
                       "--channels K (the interleaved channels per frame)",
                       nphase, name, nch);
            goto done;
        }
        for (int k = 0; k < nphase; k++) {
            /* "-ib": that phase's sensor records -i (mounted the other way round) */
            if ((ci_p[k] = torsio_rec_find(rec, pnames[k], msg, sizeof msg)) < 0 &&
                pnames[k][0] == '-' && pnames[k][1] &&
                (ci_p[k] = torsio_rec_find(rec, pnames[k] + 1, msg, sizeof msg)) >= 0)
                psign[k] = -1.0f;
            if (ci_p[k] < 0) {
                if (pnames[k][0] == '-')
                    torsio_rec_find(rec, pnames[k], msg, sizeof msg);
                torsio_err(CMD, "--phases: %s", msg);
                goto done;
            }
            for (int j = 0; j < k; j++)
                if (ci_p[j] == ci_p[k]) {
                    torsio_err(CMD,
                               "--phases: \"%s\" and \"%s\" are the same channel (%d): each "
                               "phase current needs its own",
                               pnames[j], pnames[k], ci_p[k]);
                    goto done;
                }
        }
    } else if (o.chan) {
        if ((ci_q = torsio_rec_find(rec, o.chan, msg, sizeof msg)) < 0) {
            torsio_err(CMD, "--channel: %s", msg);
            goto done;
        }
    } else {
        ci_q = 0;
        for (int k = 0; k < nch; k++)
            if (strcmp(torsio_rec_chan_name(rec, k), "i1q") == 0)
                ci_q = k;
        if (torsio_rec_chan_text(rec, ci_q)) {
            torsio_err(
                CMD,
                "channel %d (\"%s\") holds text, not numbers ('%s'): choose i1q with --channel",
                ci_q, torsio_rec_chan_name(rec, ci_q), torsio_rec_chan_text(rec, ci_q));
            goto done;
        }
    }
    if (o.dchan && (ci_d = torsio_rec_find(rec, o.dchan, msg, sizeof msg)) < 0) {
        torsio_err(CMD, "--d-channel: %s", msg);
        goto done;
    }
    if (o.ref && (ci_r = torsio_rec_find(rec, o.ref, msg, sizeof msg)) < 0) {
        torsio_err(CMD, "--reference: %s", msg);
        goto done;
    }

    /* The inputs in the order of the TORSIO_IN_* bits; column -2 is the PLL's i1q. */
    int col[3], nin = 0;
    unsigned inputs = TORSIO_IN_IQ;
    col[nin++] = nphase ? -2 : ci_q;
    if (ci_d >= 0) {
        inputs |= TORSIO_IN_ID;
        col[nin++] = ci_d;
    }
    if (ci_r >= 0) {
        inputs |= TORSIO_IN_IQ_REF;
        col[nin++] = ci_r;
    }

    if (nphase) {
        torsio_phase_config pc;
        torsio_phase_config_default(&pc);
        phase_range = (float)pc.range_A;
        f1_step = (int64_t)(rate / 100.0);
        if (f1_step < 1)
            f1_step = 1;
        pc.sample_rate = rate;
        pc.n_phases = nphase;
        pc.id0_A = o.have_id0 ? o.id0 : drive.psi2_ref / drive.Lh;
        /* the drive's field weakening sets i1d above its onset; a user's --id0 holds throughout */
        pc.drive = o.have_id0 ? NULL : &drive;
        pc.braking = o.braking;
        pc.skew_s = o.have_skew ? o.skew : 0.0;
        id0_used = pc.id0_A;
        int perr = 0;
        ph = torsio_phase_create(&pc, &perr);
        if (!ph) {
            torsio_err(CMD, "--phases: %s (sample rate %g Hz)", torsio_phase_strerror(perr), rate);
            goto done;
        }
    }

    /* The detector. */
    double band_lo = 0.0, band_hi = 0.0, f_mode = 0.0;
    torsio_detect_config cfg;
    {
        torsio_detect_config_default(&cfg);
        cfg.sample_rate = rate;
        cfg.inputs = inputs;
        cfg.drive = &drive;
        if (o.have_falarm)
            cfg.false_alarm_per_h = o.falarm;
        if (o.have_axle) {
            cfg.min_axle_kNm = o.min_axle;
            cfg.min_amp_A = 0.0;
        }
        if (o.have_amp) {
            cfg.min_amp_A = o.min_amp;
            cfg.min_axle_kNm = 0.0;
        }
        if (o.have_dur)
            cfg.min_duration = o.min_dur;
        for (int k = 0; k < o.n_lines; k++) {
            if (!(o.lines_hz[k] < 0.5 * rate)) {
                torsio_err(CMD, "--lines: %g Hz is not below half the sample rate (%g Hz)",
                           o.lines_hz[k], 0.5 * rate);
                rc = 2;
                goto done;
            }
            cfg.lines_hz[cfg.n_lines++] = o.lines_hz[k];
        }
        int err = 0;
        det = torsio_detect_create(&cfg, &err);
        if (!det) {
            if (err == TORSIO_DETECT_ERR_RATE || err == TORSIO_DETECT_ERR_RATE_HIGH)
                torsio_err(CMD, "%s: sample rate %g Hz: %s%s", name, rate,
                           torsio_detect_strerror(err),
                           err == TORSIO_DETECT_ERR_RATE && !(o.rate > 0.0) &&
                                   strcmp(torsio_rec_format(rec), "CSV") == 0
                               ? " (the CSV's time column in milliseconds? name it t_ms or "
                                 "\"t [ms]\")"
                               : "");
            else
                torsio_err(CMD, "detector: %s", torsio_detect_strerror(err));
            rc = (err == TORSIO_DETECT_ERR_FALARM || err == TORSIO_DETECT_ERR_AMPLITUDE ||
                  err == TORSIO_DETECT_ERR_DURATION)
                     ? 2
                     : 1;
            goto done;
        }
        torsio_detect_band(det, &band_lo, &band_hi, &f_mode);
    }

    out_ctx oc = {.json = o.json, .rate = rate, .t0 = torsio_rec_t0(rec)};
    size_t block = BLOCK;
    if (o.stream) {
        block = (size_t)(rate / 100.0); /* 10 ms: a live pipe is not held up for a block */
        if (block < 1)
            block = 1;
        if (block > BLOCK)
            block = BLOCK;
    }
    buf = malloc(block * (size_t)nch * sizeof *buf);
    fr = malloc(block * (size_t)nin * sizeof *fr);
    if (nphase) {
        abc = malloc(block * (size_t)nphase * sizeof *abc);
        dq = malloc(block * 2 * sizeof *dq);
        f1b = malloc(block * sizeof *f1b);
    }
    int64_t dec = (int64_t)(rate * PLOT_DT + 0.5);
    if (dec < 1)
        dec = 1;
    if (o.plot) {
        pl.pt = malloc((PLOT_MAX + 1) * sizeof *pl.pt);
        pl.bucket = dec;
        pl.lo = INFINITY;
        pl.hi = -INFINITY;
    }
    if (!buf || !fr || (o.plot && !pl.pt) || (nphase && (!abc || !dq || !f1b))) {
        torsio_err(CMD, "out of memory");
        goto done;
    }
    if (o.stream && !o.json) {
        csv_header();
        fflush(stdout);
    }

    torsio_event ev[EV_CAP];
    int64_t pos = 0, last_bad = -2;
    int nwarn = 0;
    for (;;) {
        long n = torsio_sanity_read(CMD, rec, nphase ? -1 : ci_q, buf, block, msg, sizeof msg);
        if (n < 0) {
            torsio_err(CMD, "%s", msg);
            goto done;
        }
        if (n == 0)
            break;
        /* Build the detector's frames; a NaN or inf is named here, where the channel is known. */
        for (long i = 0; i < n; i++) {
            const float *row = buf + (size_t)i * (size_t)nch;
            if (nphase) {
                int bad = 0;
                float *xa = abc + (size_t)i * (size_t)nphase;
                for (int k = 0; k < nphase; k++) {
                    if (!isfinite(row[ci_p[k]]) && !bad && !dropped_row(rec, pos + i)) {
                        gap_warn(name, pos + i, ci_p[k], torsio_rec_chan_name(rec, ci_p[k]),
                                 row[ci_p[k]], &nwarn, &last_bad);
                        bad = 1;
                    }
                    xa[k] = psign[k] * row[ci_p[k]];
                    float ax = fabsf(xa[k]);
                    ppeak = ax > ppeak && ax <= phase_range ? ax : ppeak;
                }
                if (nphase == 2 && !bad)
                    ell_step(&ell, xa, ELL_REV_S * rate);
                if (nphase == 3 && !bad && dead_k >= 0)
                    dead_rebuild(xa, dead_k);
                if (nphase == 3 && !bad && !inv.decided) {
                    int k = inv_step(&inv, xa);
                    if (k >= 3) {
                        /* a dead phase: rebuilt from the other two from here on, the rows of
                         * this block before the decision too (as an inverted phase is negated) */
                        dead_k = k - 3;
                        dead_at = pos;
                        for (long j = 0; j <= i; j++) {
                            float *r = abc + (size_t)j * 3;
                            if (isfinite(r[0]) && isfinite(r[1]) && isfinite(r[2]))
                                dead_rebuild(r, dead_k);
                        }
                    } else if (k >= 0) {
                        /* the block is transformed after its rows are read: its rows before
                         * the decision (with the first block, every frame before it) go in
                         * negated too, so the transform's acquisition never sees the inverted
                         * phase (round 19: it did, and those frames' i1q went to the detector:
                         * on ctl19 quiet tune, 12 kHz with a 16.7 Hz pick-up, 1 false flag more) */
                        psign[k] = -psign[k];
                        for (long j = 0; j <= i; j++)
                            abc[(size_t)j * 3 + (size_t)k] = -abc[(size_t)j * 3 + (size_t)k];
                        inv_at = pos;
                        inv_k = k;
                    }
                }
                if (nphase == 3 && !bad)
                    ell_step3(&ell, xa, ELL_REV_S * rate);
            }
            for (int k = 0; k < nin; k++) {
                if (col[k] == -2)
                    continue;
                float v = row[col[k]];
                /* a NaN or inf is a gap the detector holds its decisions over: named here,
                 * where the channel is known, and fed on */
                if (!isfinite(v) && !dropped_row(rec, pos + i))
                    gap_warn(name, pos + i, col[k], torsio_rec_chan_name(rec, col[k]), v, &nwarn,
                             &last_bad);
                fr[(size_t)i * (size_t)nin + (size_t)k] = v;
            }
        }
        if (nphase) {
            /* i1q from the phase currents; NaN (a gap to the detector) while the transform
             * acquires f1 at the start and for a gap in a phase current (the PLL coasts) */
            torsio_phase_process(ph, abc, (size_t)n, dq, f1b);
            for (long i = 0; i < n; i++) {
                fr[(size_t)i * (size_t)nin] = dq[2 * (size_t)i + 1];
                /* frames without i1q although every phase current was plausible: the
                 * transform's acquisition, not a gap in the recording */
                int ok = isnan(dq[2 * (size_t)i + 1]);
                for (int k = 0; k < nphase && ok; k++)
                    ok = fabsf(abc[(size_t)i * (size_t)nphase + (size_t)k]) <= phase_range;
                acq_frames += ok;
            }
        }
        /* Feed in chunks; with --plot, chunks end on the 10 ms grid so the track is sampled. */
        long i = 0;
        while (i < n) {
            long m = n - i;
            if (o.plot) {
                int64_t left = pl.bucket - pl.in_bucket;
                if (m > left)
                    m = (long)left;
            }
            if (nphase) {
                /* the PLL's f1 to the detector every f1_step frames (on the absolute grid, so
                 * any block size gives the same events): its lines at k f1 are explained */
                int64_t at = pos + i, left = f1_step - at % f1_step;
                if (m > left)
                    m = (long)left;
                if (at % f1_step == 0)
                    torsio_detect_set_stator_hz(det, f1b[i]); /* NaN while not locked */
            }
            size_t cnt = 0;
            int perr = torsio_detect_process(det, fr + (size_t)i * (size_t)nin, (size_t)m, ev,
                                             EV_CAP, &cnt);
            for (size_t k = 0; k < cnt; k++) {
                if (o.stream) {
                    print_event(&oc, &ev[k]);
                }
                if (ev[k].phase == TORSIO_EV_CLEARED && evlist_push(&evs, &ev[k]) != 0) {
                    torsio_err(CMD, "out of memory");
                    goto done;
                }
            }
            if (o.stream && cnt)
                fflush(stdout);
            if (perr != TORSIO_DETECT_OK) {
                torsio_err(CMD, "%s: detector at sample %lld: %s", name,
                           (long long)torsio_detect_position(det), torsio_detect_strerror(perr));
                goto done;
            }
            if (o.plot) {
                for (long k = i; k < i + m; k++) {
                    double v = fr[(size_t)k * (size_t)nin];
                    if (!isfinite(v))
                        continue; /* a gap (or the phase transform's acquisition) */
                    pl.lo = v < pl.lo ? v : pl.lo;
                    pl.hi = v > pl.hi ? v : pl.hi;
                    pl.sum += v;
                    pl.nsum++;
                }
                pl.in_bucket += m;
                if (pl.in_bucket == pl.bucket) {
                    torsio_detect_track tr;
                    memset(&tr, 0, sizeof tr);
                    torsio_detect_get_track(det, &tr);
                    detect_plot_pt *q = &pl.pt[pl.n++];
                    q->t = oc.t0 + (double)(pos + i + m) / rate;
                    q->lo = (float)pl.lo;
                    q->hi = (float)pl.hi;
                    q->mean = pl.nsum ? (float)(pl.sum / (double)pl.nsum) : NAN;
                    q->freq = (float)tr.freq_hz;
                    q->amp = (float)tr.amp_A;
                    q->noise = (float)tr.noise_A;
                    q->axle = (float)tr.axle_kNm;
                    pl.in_bucket = 0;
                    pl.lo = INFINITY;
                    pl.hi = -INFINITY;
                    pl.sum = 0.0;
                    pl.nsum = 0;
                    if (pl.n >= PLOT_MAX)
                        plot_merge(&pl);
                }
            }
            i += m;
        }
        pos += n;
    }
    if (pos == 0) {
        torsio_err(CMD, "%s: no samples", name);
        goto done;
    }
    /* Phase currents far smaller than the drive's: a machine at work carries at least its
     * magnetising current (id0, about half of it in deep field weakening), so a recording whose
     * largest plausible phase current stays under PHASE_MIN_ID0 of id0 is not in amperes (an
     * integer WAV/FLAC without --scale reads in units of its full scale, +-1). Refused, as when
     * such currents never lock; before, currents that small locked all the same (the PLL is
     * scale-free) and gave slip events from f1 and no torsion, exit 0 (review15 finding 6). */
    char scale_hint[640] = "";
    const int too_small = nphase && ppeak < PHASE_MIN_ID0 * id0_used;
    if (too_small)
        snprintf(scale_hint, sizeof scale_hint,
                 "; the phase currents peak at %.4g A, below %g %% of id0 = %g A: is the "
                 "recording's scale right? (--scale A_PER_UNIT without a sidecar; an integer "
                 "WAV/FLAC reads in units of its full scale, +-1: A_PER_UNIT = the amperes at "
                 "full scale = A per LSB x 32768 for 16 bits) Or a smaller machine than the "
                 "drive's: --drive, or --id0 A",
                 (double)ppeak, 100.0 * PHASE_MIN_ID0, id0_used);
    if (nphase && acq_frames >= pos) {
        torsio_err(CMD,
                   "%s: --phases: the phase currents never locked (no steadily rotating current "
                   "vector in any %.3f s window): no i1q%s",
                   name, (double)torsio_phase_warmup(ph) / rate, scale_hint);
        goto done;
    }
    if (too_small) {
        /* (most frames implausible, beyond range_A or not finite: a wrong alignment or a scale
         * far too large, which the input statistics below name) */
        torsio_phase_stats ps;
        torsio_phase_get_stats(ph, &ps);
        if (ps.gap_frames <= (uint64_t)pos / 4) {
            torsio_err(CMD,
                       "%s: --phases: the phase currents are far smaller than the drive's "
                       "magnetising current: no i1q%s",
                       name, scale_hint);
            goto done;
        }
    }
    double ell_r0 = 0.0, ell_r1 = 0.0;
    if (nphase == 2 && ell_inverted(&ell, &ell_r0, &ell_r1)) {
        torsio_err(CMD,
                   "%s: --phases: the two phase currents trace an ellipse, not a circle (|mean "
                   "v^2| / mean |v|^2 = %.2f over %llu revolutions; %.3f with \"%s\" negated): "
                   "that sensor records -i (mounted the other way round); say so with --phases "
                   "%s,%s%s",
                   name, ell_r0, (unsigned long long)ell.revs, ell_r1, pnames[1], pnames[0],
                   pnames[1][0] == '-' ? "" : "-", pnames[1][0] == '-' ? pnames[1] + 1 : pnames[1]);
        goto done;
    }
    int ell_pair[2], ell_sum = 0;
    if (nphase == 3 && ell_unbalanced(&ell, &ell_r0, ell_pair, &ell_sum)) {
        char same[256] = "";
        /* the pair as recorded: a phase negated by the sum test flips its sign */
        ell_sum ^= ell_pair[0] >= 0 && (inv_k == ell_pair[0] || inv_k == ell_pair[1]);
        if (ell_pair[0] >= 0)
            snprintf(same, sizeof same,
                     ": \"%s\" and \"%s\" carry the same current%s (one phase recorded twice?)",
                     pnames[ell_pair[0]], pnames[ell_pair[1]],
                     ell_sum ? " with opposite signs" : "");
        torsio_err(CMD,
                   "%s: --phases: the three phase currents make no rotating current vector "
                   "(negative sequence: |mean v^2| / mean |v|^2 = %.2f over %llu revolutions; a "
                   "machine's currents give about 0, a 1 %% gain error 0.01)%s%s; check which "
                   "channels --phases names",
                   name, ell_r0, (unsigned long long)ell.revs, same,
                   inv_k >= 0 ? " (one was taken for an inverted phase first)" : "");
        goto done;
    }
    size_t cnt = 0;
    torsio_detect_flush(det, ev, EV_CAP, &cnt);
    for (size_t k = 0; k < cnt; k++) {
        if (o.stream)
            print_event(&oc, &ev[k]);
        if (ev[k].phase == TORSIO_EV_CLEARED && evlist_push(&evs, &ev[k]) != 0) {
            torsio_err(CMD, "out of memory");
            goto done;
        }
    }
    if (evs.n > 1)
        qsort(evs.v, evs.n, sizeof *evs.v, ev_cmp);

    if (o.plot) {
        char title[512];
        snprintf(title, sizeof title, "torsio detect %s", name);
        for (char *c = title; *c; c++)
            if (*c == '"' || *c == '\\' || *c == '\'')
                *c = '_';
        if (detect_plot(CMD, o.plot, pl.pt, pl.n, evs.v, evs.n, torsio_rec_labels(rec),
                        torsio_rec_nlabels(rec), oc.t0, rate, band_lo, band_hi, title) != 0)
            goto done;
    }
    if (!o.stream) {
        if (!o.json)
            csv_header();
        for (size_t k = 0; k < evs.n; k++)
            print_event(&oc, &evs.v[k]);
    }
    if (fflush(stdout) != 0 || ferror(stdout)) {
        torsio_err(CMD, "writing the events failed: %s", strerror(errno));
        goto done;
    }
    {
        /* what the detector's input conditioning held over: gaps and implausible samples */
        torsio_detect_input_stats st;
        torsio_detect_get_input_stats(det, &st);
        if (nphase) {
            /* what the recorder did, as the transform saw it (docs/phases.md, 0a): held samples
             * are gaps of the recording (not of the acquisition); clipped phases are rebuilt
             * from the other two where there are three */
            torsio_phase_stats ps;
            torsio_phase_get_stats(ph, &ps);
            acq_frames -= (int64_t)ps.held_frames;
            if (ps.held_frames)
                torsio_err(CMD,
                           "warning: %s: %llu frames repeat the frame before in every phase "
                           "current while the current vector turned: a recorder's held samples "
                           "(a dropout filled with its last value), gaps to the detector",
                           name, (unsigned long long)ps.held_frames);
            if (inv_k >= 0 && !o.quiet)
                torsio_err(CMD,
                           "note: %s: phase current \"%s\" is recorded inverted (the three sum "
                           "to zero only with it negated: a sensor mounted the other way round); "
                           "negated from %.3f s on (say so with --phases ...,%s%s,...)",
                           name, pnames[inv_k], (double)inv_at / rate,
                           psign[inv_k] < 0.0f ? "-" : "",
                           pnames[inv_k][0] == '-' ? pnames[inv_k] + 1 : pnames[inv_k]);
            if (dead_k >= 0 && !o.quiet)
                torsio_err(CMD,
                           "warning: %s: phase current \"%s\" carries no current (under 1/8 of "
                           "the others' rms over a revolution, while the three sum to a phase's "
                           "current: a dead sensor or its lead off); rebuilt from the other two "
                           "from %.3f s on",
                           name, pnames[dead_k], (double)dead_at / rate);
            for (int k = 0; k < nphase; k++)
                if (ps.clipped[k])
                    torsio_err(CMD,
                               "warning: %s: %llu samples (%.2f %%) of phase current \"%s\" sit "
                               "at the channel's range (clipped)%s",
                               name, (unsigned long long)ps.clipped[k],
                               100.0 * (double)ps.clipped[k] / (double)pos, pnames[k],
                               nphase == 3 ? "; rebuilt from the other two phases (the three "
                                             "sum to zero)"
                                           : "; two sensors cannot rebuild them: i1q is wrong "
                                             "there (a larger range, or all three phases)");
            if (ps.stuck)
                torsio_err(CMD,
                           "warning: %s: %llu frames (%.2f %%) have one phase current stuck at "
                           "one value while the other two moved (a sensor's lead off, a frozen "
                           "channel); rebuilt from the other two phases (the three sum to zero)",
                           name, (unsigned long long)ps.stuck,
                           100.0 * (double)ps.stuck / (double)pos);
            /* the acquisition's frames reach the detector as a gap: not the recording's */
            st.nonfinite -= (uint64_t)acq_frames;
            if (acq_frames > 0 && st.gaps > 0)
                st.gaps--;
            /* the transform gives i1q from the first frame (from the current's magnitude
             * during the acquisition of f1); frames without it: currents below 5 % of id0, or
             * acquisition windows that found no rotating current */
            if (!o.quiet && acq_frames > 0)
                torsio_err(CMD,
                           "note: %s: no i1q from the phase currents for %.3f s of the recording "
                           "(currents below 5 %% of id0 = %g A, or no rotating current found)",
                           name, (double)acq_frames / rate, id0_used);
        }
        uint64_t ndrop_runs = 0, ndrop = torsio_rec_dropped(rec, &ndrop_runs);
        if (ndrop)
            torsio_err(CMD,
                       "warning: %s: %llu rows missing from the time column (dropped samples, "
                       "%llu gap%s): read as gaps, the detector held its decisions over them",
                       name, (unsigned long long)ndrop, (unsigned long long)ndrop_runs,
                       ndrop_runs == 1 ? "" : "s");
        /* the detector counts a gap from its second bad frame: single bad frames are held
         * like a repaired glitch, in no gap */
        if ((st.nonfinite || st.out_of_range) && st.gaps)
            torsio_err(CMD,
                       "warning: %s: %llu non-finite and %llu out-of-range samples (beyond "
                       "+-%g A) in %llu gap%s; the detector held its decisions over them",
                       name, (unsigned long long)st.nonfinite, (unsigned long long)st.out_of_range,
                       cfg.range_A, (unsigned long long)st.gaps, st.gaps == 1 ? "" : "s");
        else if (st.nonfinite || st.out_of_range)
            torsio_err(CMD,
                       "warning: %s: %llu non-finite and %llu out-of-range samples (beyond "
                       "+-%g A), each alone: held like a single glitch",
                       name, (unsigned long long)st.nonfinite, (unsigned long long)st.out_of_range,
                       cfg.range_A);
        if (st.out_of_range + st.nonfinite > (uint64_t)pos / 4) {
            const int raw = strcmp(torsio_rec_format(rec), "raw float32") == 0;
            torsio_err(CMD,
                       "%s: %llu of %lld samples are implausible (beyond +-%g A or not finite): "
                       "%s, or a wrong --scale?",
                       name, (unsigned long long)(st.out_of_range + st.nonfinite), (long long)pos,
                       cfg.range_A,
                       raw ? "a raw stream read with the wrong alignment or format"
                           : "not a recording of currents");
            goto done;
        }
        if (pos < torsio_detect_warmup(det))
            torsio_err(CMD,
                       "note: %s: the recording (%.3f s) is shorter than the detector's warm-up "
                       "(%.3f s): nothing could be detected",
                       name, (double)pos / rate, (double)torsio_detect_warmup(det) / rate);
    }
    uint64_t over = torsio_detect_overflow(det);
    if (over)
        torsio_err(CMD, "warning: %llu events dropped (more than %d in one chunk)",
                   (unsigned long long)over, EV_CAP);
    if (!o.quiet) {
        fprintf(stderr,
                "torsio detect: %s (%s): %lld frames at %g Hz (%.3f s), i1q from %s; band "
                "%.1f-%.1f Hz, mode %.1f Hz (drive: %s); %zu event%s\n",
                name, torsio_rec_format(rec), (long long)pos, rate, (double)pos / rate,
                nphase                               ? "the phases' PLL"
                : torsio_rec_chan_name(rec, ci_q)[0] ? torsio_rec_chan_name(rec, ci_q)
                                                     : "channel 0",
                band_lo, band_hi, f_mode, drive_from, evs.n, evs.n == 1 ? "" : "s");
    }
    rc = 0;
done:
    torsio_detect_destroy(det);
    torsio_phase_destroy(ph);
    torsio_rec_close(rec);
    free(buf);
    free(fr);
    free(abc);
    free(dq);
    free(f1b);
    free(pl.pt);
    free(evs.v);
    return rc;
}
