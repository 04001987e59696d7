/* `torsio detect`: run the streaming detector (detect/include/torsio/detect.h) over a recorded
 * current — an audio file with its sidecar, a CSV, or raw float32 piped live — and print the
 * events as CSV or JSON Lines; optionally turn phase currents into i1q first (phases.h) and draw
 * i1q, the tracked mode and the flags with gnuplot. The recording streams through in blocks, so
 * its length is not bounded by memory; a file's events are printed only once the whole file has
 * been read without error, so bad input leaves no partial output. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "phases.h"
#include "sanity.h"
#include "torsio/detect.h"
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

#define BLOCK      4096  /* frames read per block from a file */
#define EV_CAP     256   /* events per process call */
#define PLOT_DT    0.01  /* [s] track sampling for --plot */
#define PLOT_MAX   20000 /* plot points kept; beyond, buckets merge pairwise */
#define MAX_SHADES 4000  /* shaded intervals drawn */

static void usage(FILE *f)
{
    fprintf(
        f,
        "usage: torsio detect FILE|- [--drive d.json] [--channel N|NAME] [--d-channel N|NAME]\n"
        "                     [--reference N|NAME] [--rate HZ] [--scale A_PER_UNIT]\n"
        "                     [--channels K] [--phases IA,IB[,IC] [--id0 A]] [--json]\n"
        "                     [--plot FILE.png] [--false-alarm PER_H]\n"
        "                     [--min-axle KNM | --min-amp A] [--min-duration S] [--stream]\n"
        "                     [--no-sidecar] [--quiet]\n\n"
        "Runs the streaming slip / torsional-oscillation detector on a recorded traction motor\n"
        "current i1q (optionally with i1d and the reference i1q*).\n\n"
        "input:\n"
        "  FILE.wav|.flac|...  any libsndfile format; channel names and scales from the sidecar\n"
        "                      FILE.flac.json of torsio sim (physical = stored sample x scale)\n"
        "  FILE.csv|.txt       header line with column names; a time column t or time (not a\n"
        "                      channel) gives the rate and must be uniform\n"
        "  -, FILE.f32|.raw    raw little-endian float32 frames, K interleaved channels; needs\n"
        "                      --rate; '-' reads stdin live\n"
        "  --channel N|NAME    i1q: 0-based channel index or name (default: \"i1q\" if a channel\n"
        "                      has that name, else 0)\n"
        "  --d-channel N|NAME  i1d, fed to the detector as TORSIO_IN_ID\n"
        "  --reference N|NAME  i1q*, the current controller's reference (TORSIO_IN_IQ_REF)\n"
        "  --rate HZ           sample rate (overrides the file's; required for raw input)\n"
        "  --scale A_PER_UNIT  amperes per unit for files without a sidecar (default 1)\n"
        "  --channels K        interleaved channels of raw input (default 1)\n"
        "  --phases IA,IB[,IC] phase currents (names or indices) instead of i1q: Clarke, a 2 Hz\n"
        "                      PLL on the flux angle estimated as angle(i) - phi, phi =\n"
        "                      atan2(sqrt(|i|^2-id0^2), id0), and Park into its frame: the\n"
        "                      field-oriented i1q (slow part and 45-75 Hz modulation) for a\n"
        "                      constant magnetising current id0, motoring assumed. Only this\n"
        "                      i1q (and --reference) is fed to the detector, not an i1d.\n"
        "                      (tests/cli/phases_test.c: modulation within 3 %% with f1 sweeping\n"
        "                      10 -> 90 Hz; see cli/phases.h for the method)\n"
        "  --id0 A             magnetising current for --phases (default: the drive's\n"
        "                      psi2_ref/Lh, 320 A for the embedded drive; 0: i1q = |i|)\n"
        "  --no-sidecar        ignore FILE.flac.json (or FILE.json) next to an audio file\n\n");
    fprintf(
        f,
        "detector:\n"
        "  --drive d.json      drive description, or default|worn (default: the drive recorded in\n"
        "                      the sidecar of a simulated trace, else the embedded drive)\n"
        "  --false-alarm PER_H false-alarm target [1/h] (default 0.1)\n"
        "  --min-axle KNM      torsion flag limit on the axle-torque amplitude (default 5)\n"
        "  --min-amp A         torsion flag limit on the i1q amplitude instead\n"
        "  --min-duration S    minimum oscillation duration (default 0.1)\n\n");
    fprintf(
        f,
        "output (stdout):\n"
        "  CSV with the header\n"
        "    phase,id,kind,start,end,t_start,t_end,onset,t_onset,freq_hz,amp_A,axle_kNm,zeta,\n"
        "    growth_per_s,confidence\n"
        "  one row per event: kind torsion|slip|warning; start/end/onset are sample indices\n"
        "  (0 = first frame) and t_* the same in seconds (plus the CSV's first time stamp);\n"
        "  freq_hz the tracked mode frequency, amp_A the peak i1q amplitude at the mode, axle_kNm\n"
        "  the axle-torque amplitude through the linear model, zeta the modal damping ratio\n"
        "  (negative: self-excited), growth_per_s the envelope growth rate, confidence in [0,1].\n"
        "  From a file: one row per completed event (phase \"cleared\"), in order of start,\n"
        "  printed when the whole file has been read (events still raised at the end are closed\n"
        "  there). Live ('-' or --stream): a \"raised\" row the moment a flag goes up (end -1,\n"
        "  t_end empty) and a \"cleared\" row with the same id when it goes down, flushed at\n"
        "  once (rows printed stay if the stream later turns out bad; the exit status tells).\n"
        "  --json              JSON Lines with the same fields (end and t_end null while raised)\n"
        "  --plot FILE.png     i1q (min/max/mean per bucket), tracked frequency and amplitude\n"
        "                      every 10 ms (coarser and peak-held beyond 20000 points), flags\n"
        "                      shaded; sidecar labels as strips on top\n"
        "  --quiet             no summary line on stderr\n\n"
        "exit status: 0 the run completed (with or without events), 1 bad input or data,\n"
        "2 usage error.\n");
}

/* ---------------------------------------------------------------- events */

#define GAP_WARN_MAX 10 /* gaps named one by one on stderr; the rest are only counted */

/* Name a non-finite sample on stderr: once per gap (the first bad sample after a good one), for
 * the first GAP_WARN_MAX gaps. */
static void gap_warn(const char *file, int64_t at, int chan, const char *chan_name, double v,
                     int *nwarn, int64_t *last_bad)
{
    if (at > *last_bad + 1) {
        if (*nwarn < GAP_WARN_MAX)
            torsio_err(CMD,
                       "warning: %s: sample %lld of channel %d (\"%s\") is %s: a gap, the "
                       "detector holds its decisions over it%s",
                       file, (long long)at, chan, chan_name, isnan(v) ? "NaN" : "infinite",
                       *nwarn + 1 == GAP_WARN_MAX ? " (further gaps only counted)" : "");
        (*nwarn)++;
    }
    *last_bad = at;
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
           "growth_per_s,confidence\n");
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

typedef struct plot_pt {
    double t;                     /* [s] bucket end */
    float lo, hi, mean;           /* i1q over the bucket [A] */
    float freq, amp, noise, axle; /* track at the bucket end */
} plot_pt;

typedef struct plotter {
    plot_pt *pt;
    size_t n;
    int64_t bucket; /* frames per bucket */
    int64_t in_bucket;
    double lo, hi, sum;
} plotter;

static void plot_merge(plotter *p)
{
    size_t m = 0;
    for (size_t i = 0; i + 1 < p->n; i += 2) {
        plot_pt a = p->pt[i], b = p->pt[i + 1];
        plot_pt c = b;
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
    double rate, scale, falarm, min_axle, min_amp, min_dur, id0;
    int have_falarm, have_axle, have_amp, have_dur, have_id0;
    long channels;
    int json, stream, quiet, no_sidecar;
} opts;

/* "--opt VALUE" or "--opt=VALUE"; returns the value or NULL (not this option). */
static const char *optval(int argc, char **argv, int *i, const char *name, int *missing)
{
    size_t n = strlen(name);
    const char *a = argv[*i];
    if (strncmp(a, name, n) != 0)
        return NULL;
    if (a[n] == '=')
        return a + n + 1;
    if (a[n] != '\0')
        return NULL;
    if (*i + 1 >= argc || strncmp(argv[*i + 1], "--", 2) == 0) {
        *missing = 1;
        return NULL;
    }
    return argv[++*i];
}

static int parse_args(int argc, char **argv, opts *o)
{
    memset(o, 0, sizeof *o);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v;
        int miss = 0;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 1;
        }
#define STR_OPT(NAME, FIELD)                                                                       \
    if ((v = optval(argc, argv, &i, NAME, &miss)) != NULL) {                                       \
        o->FIELD = v;                                                                              \
        continue;                                                                                  \
    }
#define NUM_OPT(NAME, FIELD, FLAG)                                                                 \
    if ((v = optval(argc, argv, &i, NAME, &miss)) != NULL) {                                       \
        if (torsio_parse_double(CMD, NAME, v, &o->FIELD) != 0)                                     \
            return 2;                                                                              \
        FLAG = 1;                                                                                  \
        continue;                                                                                  \
    }
        int dummy = 0;
        STR_OPT("--drive", drive)
        STR_OPT("--channel", chan)
        STR_OPT("--d-channel", dchan)
        STR_OPT("--reference", ref)
        STR_OPT("--phases", phases)
        STR_OPT("--plot", plot)
        NUM_OPT("--rate", rate, dummy)
        NUM_OPT("--scale", scale, dummy)
        NUM_OPT("--false-alarm", falarm, o->have_falarm)
        NUM_OPT("--min-axle", min_axle, o->have_axle)
        NUM_OPT("--min-amp", min_amp, o->have_amp)
        NUM_OPT("--min-duration", min_dur, o->have_dur)
        NUM_OPT("--id0", id0, o->have_id0)
        if ((v = optval(argc, argv, &i, "--channels", &miss)) != NULL) {
            if (torsio_parse_long(CMD, "--channels", v, 1, 1024, &o->channels) != 0)
                return 2;
            continue;
        }
#undef STR_OPT
#undef NUM_OPT
        (void)dummy;
        if (miss) {
            torsio_err(CMD, "%s needs a value", a);
            return 2;
        }
        if (strcmp(a, "--json") == 0)
            o->json = 1;
        else if (strcmp(a, "--stream") == 0)
            o->stream = 1;
        else if (strcmp(a, "--quiet") == 0)
            o->quiet = 1;
        else if (strcmp(a, "--no-sidecar") == 0)
            o->no_sidecar = 1;
        else if (a[0] == '-' && a[1] != '\0') {
            torsio_err(CMD, "unknown option '%s' (torsio detect --help)", a);
            return 2;
        } else if (o->path) {
            torsio_err(CMD, "one input only: '%s' and '%s'", o->path, a);
            return 2;
        } else {
            o->path = a;
        }
    }
    if (!o->path) {
        torsio_err(CMD, "no input: give FILE or - (torsio detect --help)");
        return 2;
    }
    int live = strcmp(o->path, "-") == 0;
    if (live)
        o->stream = 1;
    int raw = live || torsio_has_suffix(o->path, ".f32") || torsio_has_suffix(o->path, ".raw");
    if (o->rate < 0.0 || (o->rate == 0.0 && raw)) {
        torsio_err(CMD, "%s",
                   raw && o->rate == 0.0 ? "raw float32 input has no header: --rate HZ is required"
                                         : "--rate must be positive");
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
    if (o->have_id0 && !o->phases) {
        torsio_err(CMD, "--id0 is for --phases only");
        return 2;
    }
    if (o->have_id0 && !(o->id0 >= 0.0)) {
        torsio_err(CMD, "--id0 must not be negative");
        return 2;
    }
    if (o->scale < 0.0) {
        torsio_err(CMD, "--scale must be positive");
        return 2;
    }
    if (o->plot && !torsio_has_suffix(o->plot, ".png")) {
        torsio_err(CMD, "--plot writes PNG: give FILE.png");
        return 2;
    }
    return 0;
}

/* ---------------------------------------------------------------- plot */

static void shade(FILE *s, int *nobj, double t0, double t1, const char *color, double y0, double y1,
                  double alpha)
{
    if (*nobj >= MAX_SHADES)
        return;
    if (t1 <= t0)
        t1 = t0 + 1e-3;
    fprintf(s,
            "set object %d rect from %.6f, graph %.3f to %.6f, graph %.3f behind fc rgb '%s' fs "
            "transparent solid %.2f noborder\n",
            ++*nobj, t0, y0, t1, y1, color, alpha);
}

static const char *ev_color(int kind)
{
    return kind == TORSIO_EV_TORSION ? "#d62728" : kind == TORSIO_EV_SLIP ? "#1f77b4" : "#ff7f0e";
}

static int write_plot(const char *png, const plotter *p, const evlist *evs,
                      const torsio_recording *rec, const out_ctx *oc, double band_lo,
                      double band_hi, const char *title)
{
    char dat[4300], tmp_png[4300];
    torsio_tmp_name(png, dat, sizeof dat);
    strncat(dat, ".dat", sizeof dat - strlen(dat) - 1);
    torsio_tmp_name(png, tmp_png, sizeof tmp_png);
    strncat(tmp_png, ".png", sizeof tmp_png - strlen(tmp_png) - 1);
    FILE *d = fopen(dat, "w");
    if (!d) {
        torsio_err(CMD, "--plot: cannot write %s: %s", dat, strerror(errno));
        return -1;
    }
    fprintf(d, "# t lo hi mean freq amp noise axle\n");
    for (size_t i = 0; i < p->n; i++) {
        const plot_pt *q = &p->pt[i];
        fprintf(d, "%.6f %.6g %.6g %.6g", q->t, q->lo, q->hi, q->mean);
        /* No frequency until the tracker has one. */
        float v[] = {q->freq > 0.0f ? q->freq : NAN, q->amp, q->noise, q->axle};
        for (int k = 0; k < 4; k++) {
            if (isfinite(v[k]))
                fprintf(d, " %.6g", v[k]);
            else
                fprintf(d, " NaN");
        }
        fputc('\n', d);
    }
    if (fclose(d) != 0) {
        remove(dat);
        torsio_err(CMD, "--plot: cannot write %s", dat);
        return -1;
    }

    size_t cap = 1 << 20;
    char *script = malloc(cap);
    FILE *s = script ? fmemopen(script, cap, "w") : NULL;
    if (!s) {
        free(script);
        remove(dat);
        torsio_err(CMD, "--plot: out of memory");
        return -1;
    }
    double tmax = p->n ? p->pt[p->n - 1].t : 1.0, tmin = oc->t0;
    fprintf(s,
            "set terminal pngcairo size 1400,1000 font 'sans,11'\n"
            "set output '%s'\n"
            "set multiplot layout 3,1 title \"%s\\n{/*0.8 flags: torsion shaded red, slip "
            "(blue) and warning (orange) as lanes at the bottom; sidecar labels as lanes on "
            "top (slip, torsion)}\"\n"
            "set grid\nset xrange [%.6f:%.6f]\nset key top left opaque\nset lmargin 12\n",
            tmp_png, title, tmin, tmax > tmin ? tmax : tmin + 1.0);
    int nobj = 0;
    for (size_t i = 0; i < evs->n; i++) {
        const torsio_event *e = &evs->v[i];
        /* Torsion over the whole height; slip and warning in lanes at the bottom. */
        double y0 = 0.0, y1 = 1.0, alpha = 0.22;
        if (e->kind == TORSIO_EV_SLIP) {
            y1 = 0.07;
            alpha = 0.8;
        } else if (e->kind != TORSIO_EV_TORSION) {
            y0 = 0.07;
            y1 = 0.14;
            alpha = 0.8;
        }
        shade(s, &nobj, oc->t0 + (double)e->start / oc->rate, oc->t0 + (double)e->end / oc->rate,
              ev_color(e->kind), y0, y1, alpha);
    }
    size_t nl = torsio_rec_nlabels(rec);
    const torsio_rec_label *lab = torsio_rec_labels(rec);
    for (size_t i = 0; i < nl; i++) {
        const char *c = strstr(lab[i].kind, "slip")   ? "#1f77b4"
                        : strstr(lab[i].kind, "tors") ? "#d62728"
                                                      : "#555555";
        /* One lane per kind at the top: slip, torsion, anything else. */
        double y1 = strstr(lab[i].kind, "slip") ? 1.0 : strstr(lab[i].kind, "tors") ? 0.93 : 0.86;
        shade(s, &nobj, lab[i].t0, lab[i].t1, c, y1 - 0.07, y1, 0.7);
    }
    fprintf(s,
            "set ylabel 'i1q [A]'\nset format x ''\n"
            "plot '%s' u 1:2:3 w filledcurves fc rgb '#aab4dd' title 'i1q min..max', "
            "'' u 1:4 w l lc rgb '#1a237e' lw 1 title 'i1q mean'\n",
            dat);
    fprintf(s, "set ylabel 'frequency [Hz]'\n");
    if (band_hi > band_lo)
        fprintf(s,
                "plot '%s' u 1:5 w l lw 1.5 lc rgb '#2e7d32' title 'tracked mode frequency', "
                "%.6g w l dt 2 lc rgb 'gray' title 'band %.1f-%.1f Hz', %.6g w l dt 2 lc rgb "
                "'gray' notitle\n",
                dat, band_lo, band_lo, band_hi, band_hi);
    else
        fprintf(s, "plot '%s' u 1:5 w l lw 1.5 lc rgb '#2e7d32' title 'tracked mode frequency'\n",
                dat);
    fprintf(s,
            "set ylabel 'amplitude [A]'\nset format x '%%g'\nset xlabel 't [s]'\n"
            "plot '%s' u 1:6 w l lw 1.5 lc rgb '#c62828' title 'i1q amplitude at the mode', "
            "'' u 1:7 w l dt 2 lc rgb '#555555' title 'noise floor in the band'\n"
            "unset multiplot\n",
            dat);
    fputc('\0', s);
    int bad = ferror(s) || ftell(s) >= (long)cap;
    fclose(s);
    int rc = -1;
    if (bad)
        torsio_err(CMD, "--plot: script too long");
    else if (torsio_gnuplot(CMD, script) == 0) {
        if (rename(tmp_png, png) == 0)
            rc = 0;
        else
            torsio_err(CMD, "--plot: cannot write %s: %s", png, strerror(errno));
    }
    remove(tmp_png);
    remove(dat);
    free(script);
    return rc;
}

/* ---------------------------------------------------------------- run */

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
    if (rc == 1)
        return 0; /* --help */
    if (rc)
        return 2;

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
        /* Fail before the work, not after it, if the figure cannot be written there. */
        torsio_outfile probe;
        if (torsio_out_open(&probe, o.plot, "wb") != 0) {
            torsio_err(CMD, "--plot: cannot write %s: %s", o.plot, strerror(errno));
            torsio_out_abort(&probe);
            return 1;
        }
        torsio_out_abort(&probe);
    }

    torsio_drive drive;
    if (o.drive) {
        if (torsio_drive_load(o.drive, &drive, msg, sizeof msg) != 0) {
            torsio_err(CMD, "drive %s: %s", o.drive, msg);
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

    /* Channels. */
    int ci_q = -1, ci_d = -1, ci_r = -1, ci_p[3] = {-1, -1, -1};
    rc = 1;
    torsio_detector *det = NULL;
    float *buf = NULL, *fr = NULL;
    plotter pl = {0};
    evlist evs = {0};
    if (nphase) {
        for (int k = 0; k < nphase; k++)
            if ((ci_p[k] = torsio_rec_find(rec, pnames[k], msg, sizeof msg)) < 0) {
                torsio_err(CMD, "--phases: %s", msg);
                goto done;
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

    torsio_phases ph;
    if (nphase) {
        double id0 = o.have_id0 ? o.id0 : drive.psi2_ref / drive.Lh;
        if (torsio_phases_init(&ph, rate, nphase, id0, 0.0, 0.0) != 0) {
            torsio_err(CMD, "--phases: sample rate %g Hz too low for the PLL", rate);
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
        int err = 0;
        det = torsio_detect_create(&cfg, &err);
        if (!det) {
            if (err == TORSIO_DETECT_ERR_RATE || err == TORSIO_DETECT_ERR_RATE_HIGH)
                torsio_err(CMD, "%s: sample rate %g Hz: %s", name, rate,
                           torsio_detect_strerror(err));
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
    int64_t dec = (int64_t)(rate * PLOT_DT + 0.5);
    if (dec < 1)
        dec = 1;
    if (o.plot) {
        pl.pt = malloc((PLOT_MAX + 1) * sizeof *pl.pt);
        pl.bucket = dec;
        pl.lo = INFINITY;
        pl.hi = -INFINITY;
    }
    if (!buf || !fr || (o.plot && !pl.pt)) {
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
                double abc[3] = {0, 0, 0};
                int bad = 0;
                for (int k = 0; k < nphase; k++) {
                    if (!isfinite(row[ci_p[k]]) && !bad) {
                        gap_warn(name, pos + i, ci_p[k], torsio_rec_chan_name(rec, ci_p[k]),
                                 row[ci_p[k]], &nwarn, &last_bad);
                        bad = 1;
                    }
                    abc[k] = row[ci_p[k]];
                }
                /* a gap in a phase current is a gap in i1q; the PLL coasts over it */
                double iq = NAN;
                if (!bad)
                    torsio_phases_step(&ph, abc, NULL, &iq);
                fr[(size_t)i * (size_t)nin] = (float)iq;
            }
            for (int k = 0; k < nin; k++) {
                if (col[k] == -2)
                    continue;
                float v = row[col[k]];
                /* a NaN or inf is a gap the detector holds its decisions over: named here,
                 * where the channel is known, and fed on */
                if (!isfinite(v))
                    gap_warn(name, pos + i, col[k], torsio_rec_chan_name(rec, col[k]), v, &nwarn,
                             &last_bad);
                fr[(size_t)i * (size_t)nin + (size_t)k] = v;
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
                    pl.lo = v < pl.lo ? v : pl.lo;
                    pl.hi = v > pl.hi ? v : pl.hi;
                    pl.sum += v;
                }
                pl.in_bucket += m;
                if (pl.in_bucket == pl.bucket) {
                    torsio_detect_track tr;
                    memset(&tr, 0, sizeof tr);
                    torsio_detect_get_track(det, &tr);
                    plot_pt *q = &pl.pt[pl.n++];
                    q->t = oc.t0 + (double)(pos + i + m) / rate;
                    q->lo = (float)pl.lo;
                    q->hi = (float)pl.hi;
                    q->mean = (float)(pl.sum / (double)pl.in_bucket);
                    q->freq = (float)tr.freq_hz;
                    q->amp = (float)tr.amp_A;
                    q->noise = (float)tr.noise_A;
                    q->axle = (float)tr.axle_kNm;
                    pl.in_bucket = 0;
                    pl.lo = INFINITY;
                    pl.hi = -INFINITY;
                    pl.sum = 0.0;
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
        if (write_plot(o.plot, &pl, &evs, rec, &oc, band_lo, band_hi, title) != 0)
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
        if (st.nonfinite || st.out_of_range)
            torsio_err(CMD,
                       "warning: %s: %llu non-finite and %llu out-of-range samples (beyond "
                       "+-%g A) in %llu gap%s; the detector held its decisions over them",
                       name, (unsigned long long)st.nonfinite, (unsigned long long)st.out_of_range,
                       cfg.range_A, (unsigned long long)st.gaps, st.gaps == 1 ? "" : "s");
        if (st.out_of_range + st.nonfinite > (uint64_t)pos / 4) {
            torsio_err(CMD,
                       "%s: %llu of %lld samples are implausible (beyond +-%g A or not finite): a "
                       "raw stream read with the wrong alignment or format, or a wrong --scale?",
                       name, (unsigned long long)(st.out_of_range + st.nonfinite), (long long)pos,
                       cfg.range_A);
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
    torsio_rec_close(rec);
    free(buf);
    free(fr);
    free(pl.pt);
    free(evs.v);
    return rc;
}
