/* torsio dataset: generate, verify, merge and summarise labelled datasets made from a spec
 * (docs/datasets.md). The work is done by the torsio_datasets library; this file parses options,
 * draws the progress bar on a terminal and renders the statistics as a table and a gnuplot
 * figure. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "progress.h"
#include "torsio/datasets.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <getopt.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define CMD "dataset"

static void usage(FILE *f)
{
    fprintf(
        f,
        "usage: torsio dataset generate SPEC -o DIR [-j N] [--shard K/N]\n"
        "       torsio dataset verify DIR\n"
        "       torsio dataset merge OUT DIR...\n"
        "       torsio dataset stats DIR [--plot FILE.png|.svg|.pdf]\n\n"
        "Labelled datasets from a spec (JSON: base scenario, drives, tune/test splits, grids\n"
        "and distributions; docs/datasets.md). Every trace depends only on the spec and its\n"
        "index, so shards merged equal a one-machine run byte for byte.\n"
        "  generate  simulate the spec's scenarios into DIR (resumes; failures recorded)\n"
        "    -o DIR         output directory\n"
        "    -j, --jobs N   threads (default: every core, here %d)\n"
        "    --shard K/N    only the traces with index %% N == K - 1 (1 <= K <= N)\n"
        "  verify    check every file's SHA-256, sidecars, audio and labels; no stray files\n"
        "  merge     join shard directories of one spec into OUT\n"
        "  stats     labels per kind, durations, conditions; a figure (default DIR-stats.png)\n"
        "A progress bar (traces, rate, ETA) is drawn on a terminal. Exit status: 0 done, 1 the\n"
        "work failed (a scenario failed, a file cannot be written, verification found problems),\n"
        "2 usage (unknown option, malformed spec).\n",
        torsio_ncpu());
}

/* ---- generate --------------------------------------------------------------------------- */

/* The library reports snapshots; the shared bar counts increments. Traces kept from an earlier
 * run are not work of this run: the bar counts the rest, so its rate and ETA are this run's. */
typedef struct bar_state {
    torsio_progress bar;
    int64_t shown;
    int started;
} bar_state;

static void bar(const torsio_ds_progress *p, void *user)
{
    bar_state *b = user;
    if (!b->started) {
        b->started = 1;
        b->shown = p->skipped;
        b->bar.total = p->total - p->skipped > 0 ? (double)(p->total - p->skipped) : 1.0;
    }
    if (p->done > b->shown) {
        torsio_progress_add(&b->bar, (double)(p->done - b->shown));
        b->shown = p->done;
    }
}

static int cmd_generate(int argc, char **argv)
{
    static const struct option opts[] = {{"output", required_argument, NULL, 'o'},
                                         {"jobs", required_argument, NULL, 'j'},
                                         {"shard", required_argument, NULL, 's'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    const char *out = NULL;
    int jobs = torsio_ncpu();
    int sk = 1, sn = 1;
    int c, st = 0;
    while ((c = torsio_getopt(CMD, &st, argc, argv, "o:j:h", opts)) != -1) {
        switch (c) {
        case 'o': out = optarg; break;
        case 'j':
            if (torsio_parse_jobs(CMD, optarg, &jobs) != 0)
                return 2;
            break;
        case 's': {
            char extra;
            if (sscanf(optarg, "%d/%d%c", &sk, &sn, &extra) != 2 || sn < 1 || sk < 1 || sk > sn) {
                torsio_err(CMD, "--shard: '%s' is not K/N with 1 <= K <= N", optarg);
                return 2;
            }
            break;
        }
        case 'h': usage(stdout); return 0;
        default: return 2;
        }
    }
    if (optind != argc - 1 || !out) {
        torsio_err(CMD, "generate needs one SPEC and -o DIR (usage: torsio dataset --help)");
        return 2;
    }
    if (torsio_check_not_dir(CMD, "SPEC", argv[optind]) != 0)
        return 1;
    char msg[1024] = "";
    int err = 0;
    torsio_ds_spec *s = torsio_ds_spec_load(argv[optind], &err, msg, sizeof msg);
    if (!s) {
        torsio_err(CMD, "%s: %s", argv[optind], msg);
        return err == TORSIO_DS_ERR_IO ? 1 : 2;
    }
#ifdef __GLIBC__
    /* Each trace allocates its channels afresh (32 x 4 bytes x frames: 6.4 MB for 10 s at 5 kHz).
     * By default glibc maps blocks that large one by one and unmaps them on free, so every trace
     * page-faults its buffers in again; keeping them in the heap saved ~10 % CPU per trace
     * (docs/datasets.md, "Throughput"). 32 MiB is glibc's largest mmap threshold. */
    mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
#endif
    bar_state bs;
    memset(&bs, 0, sizeof bs);
    torsio_progress_start(&bs.bar, stderr, "dataset", "traces",
                          (double)torsio_ds_spec_count(s) / sn, 0);
    /* seconds before the bar appears (default 1 s, so short runs print nothing); tests set 0 */
    const char *delay = getenv("TORSIO_PROGRESS_DELAY");
    if (delay && *delay)
        bs.bar.delay = atof(delay);
    torsio_ds_gen_opts o = {jobs, sk, sn, bar, &bs};
    torsio_ds_progress p;
    memset(&p, 0, sizeof p);
    int rc = torsio_ds_generate(s, out, &o, &p, msg, sizeof msg);
    torsio_progress_end(&bs.bar);
    int64_t made = p.done - p.skipped;
    if (rc == 0 || rc == TORSIO_DS_ERR_FAILED)
        printf("%s: %lld traces (%lld made, %lld kept from an earlier run, %lld failed); %.1f s "
               "simulated in %.2f s wall, %.0f scenario-s per wall second with -j %d\n",
               out, (long long)p.done, (long long)made, (long long)p.skipped, (long long)p.failed,
               p.sim_seconds, p.elapsed, p.elapsed > 0 ? p.sim_seconds / p.elapsed : 0.0, jobs);
    if (rc != 0)
        torsio_err(CMD, "%s", msg);
    torsio_ds_spec_free(s);
    return rc == 0 ? 0 : 1;
}

/* ---- verify, merge ---------------------------------------------------------------------- */

/* Options of verify and merge: --help only; returns -1 to go on (optind: the first positional
 * argument), else the exit status. */
static int help_only(int argc, char **argv)
{
    static const struct option opts[] = {{"help", no_argument, NULL, 'h'}, {NULL, 0, NULL, 0}};
    int c, st = 0;
    while ((c = torsio_getopt(CMD, &st, argc, argv, "h", opts)) != -1) {
        if (c == 'h') {
            usage(stdout);
            return 0;
        }
        return 2;
    }
    return -1;
}

static int cmd_verify(int argc, char **argv)
{
    int h = help_only(argc, argv);
    if (h >= 0)
        return h;
    if (optind != argc - 1) {
        torsio_err(CMD, "verify needs one DIR");
        return 2;
    }
    const char *dir = argv[optind];
    char msg[1024] = "";
    int64_t n = 0;
    int rc = torsio_ds_verify(dir, stderr, &n, msg, sizeof msg);
    if (rc == 0)
        printf("%s: %s\n", dir, msg);
    else
        torsio_err(CMD, "%s", msg);
    return rc == 0 ? 0 : 1;
}

static int cmd_merge(int argc, char **argv)
{
    int h = help_only(argc, argv);
    if (h >= 0)
        return h;
    if (argc - optind < 2) {
        torsio_err(CMD, "merge needs OUT and at least one DIR");
        return 2;
    }
    const char *out = argv[optind];
    char msg[1024] = "";
    int rc = torsio_ds_merge(out, (const char *const *)argv + optind + 1, argc - optind - 1, msg,
                             sizeof msg);
    if (rc == 0)
        printf("%s: %s\n", out, msg);
    else
        torsio_err(CMD, "%s", msg);
    return rc == 0 ? 0 : rc == TORSIO_DS_ERR_ARG ? 2 : 1;
}

/* ---- stats ------------------------------------------------------------------------------ */

typedef struct dvec {
    double *v;
    size_t n, cap;
} dvec;

static int push(dvec *d, double x)
{
    if (d->n == d->cap) {
        size_t nc = d->cap ? 2 * d->cap : 64;
        double *nv = realloc(d->v, nc * sizeof *nv);
        if (!nv)
            return -1;
        d->v = nv;
        d->cap = nc;
    }
    d->v[d->n++] = x;
    return 0;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double quant(const dvec *d, double q)
{
    if (d->n == 0)
        return NAN;
    size_t k = (size_t)floor(q * (double)(d->n - 1) + 0.5);
    return d->v[k];
}

/* Rows of the condition table: one per distinct value of a key. */
#define MAX_ROWS 64
typedef struct cond {
    char name[32];
    int n;
    char val[MAX_ROWS][72];
    long traces[MAX_ROWS], slip[MAX_ROWS], torsion[MAX_ROWS], with_torsion[MAX_ROWS];
} cond;

static void cond_add(cond *c, const char *v, long slip, long torsion)
{
    int k = 0;
    while (k < c->n && strcmp(c->val[k], v) != 0)
        k++;
    if (k == c->n) {
        if (c->n == MAX_ROWS)
            return;
        snprintf(c->val[c->n++], sizeof c->val[0], "%s", v);
    }
    c->traces[k]++;
    c->slip[k] += slip;
    c->torsion[k] += torsion;
    c->with_torsion[k] += torsion > 0;
}

static void value_text(const cJSON *v, char *buf, size_t len)
{
    if (cJSON_IsString(v))
        snprintf(buf, len, "%s", v->valuestring);
    else if (cJSON_IsNumber(v))
        snprintf(buf, len, "%g", v->valuedouble);
    else if (cJSON_IsBool(v))
        snprintf(buf, len, "%s", cJSON_IsTrue(v) ? "true" : "false");
    else if (cJSON_IsArray(v) || cJSON_IsObject(v)) { /* compact JSON, cut to the column */
        char *t = cJSON_PrintUnformatted(v);
        snprintf(buf, len, "%s", t ? t : "?");
        free(t);
    } else
        snprintf(buf, len, "(absent)");
}

static int cmd_stats(int argc, char **argv)
{
    static const struct option opts[] = {{"plot", required_argument, NULL, 'p'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    const char *plot = NULL;
    int c, gst = 0;
    while ((c = torsio_getopt(CMD, &gst, argc, argv, "h", opts)) != -1) {
        switch (c) {
        case 'p': plot = optarg; break;
        case 'h': usage(stdout); return 0;
        default: return 2;
        }
    }
    if (optind != argc - 1) {
        torsio_err(CMD, "stats needs one DIR");
        return 2;
    }
    const char *dir = argv[optind];
    char term[200];
    if (plot && torsio_plot_terminal(CMD, plot, 1100, 450, term, sizeof term) != 0)
        return 2;
    char path[4400], *text = NULL;
    snprintf(path, sizeof path, "%.4000s/manifest.json", dir);
    FILE *f = fopen(path, "rb");
    if (!f) {
        torsio_err(CMD, "%s: cannot open", path);
        return 1;
    }
    size_t cap = 1 << 20, n = 0;
    text = malloc(cap);
    while (text) {
        n += fread(text + n, 1, cap - n - 1, f);
        if (n + 1 < cap)
            break;
        char *t2 = realloc(text, cap *= 2);
        if (!t2) {
            free(text);
            text = NULL;
        } else
            text = t2;
    }
    fclose(f);
    cJSON *m = text ? (text[n] = '\0', cJSON_Parse(text)) : NULL;
    free(text);
    const cJSON *tr = m ? cJSON_GetObjectItemCaseSensitive(m, "traces") : NULL;
    if (!cJSON_IsArray(tr)) {
        torsio_err(CMD, "%s: not a dataset manifest", path);
        cJSON_Delete(m);
        return 1;
    }
    /* per split: traces, ok, failed, recorded seconds, label durations per kind */
    enum { MAX_SPLITS = 16 };
    char split[MAX_SPLITS + 1][32];
    long ntr[MAX_SPLITS + 1] = {0}, nok[MAX_SPLITS + 1] = {0}, nfail[MAX_SPLITS + 1] = {0};
    long inside[MAX_SPLITS + 1] = {0};
    double secs[MAX_SPLITS + 1] = {0};
    dvec dur[MAX_SPLITS + 1][2];
    memset(dur, 0, sizeof dur);
    int nsplit = 0;
    /* the conditions tabulated (the second is the manifest's drive, the rest vary keys; a key no
     * trace has is left out of the table) */
    static const char *const cond_keys[] = {"protection",
                                            "drive",
                                            "drop_level",
                                            "controller",
                                            "antislip.speed_source",
                                            "motor.decoupling",
                                            "motor.f_bw_i",
                                            "motor.tau_speed",
                                            "sensors.lines"};
    enum { NCOND = sizeof cond_keys / sizeof cond_keys[0] };
    cond conds[NCOND];
    memset(conds, 0, sizeof conds);
    for (int k = 0; k < NCOND; k++)
        snprintf(conds[k].name, sizeof conds[k].name, "%s", cond_keys[k]);
    int rc = 0;
    for (const cJSON *e = tr->child; e; e = e->next) {
        const cJSON *sp = cJSON_GetObjectItemCaseSensitive(e, "split");
        const cJSON *st = cJSON_GetObjectItemCaseSensitive(e, "status");
        const char *sname = cJSON_IsString(sp) ? sp->valuestring : "?";
        int k = 0;
        while (k < nsplit && strcmp(split[k], sname) != 0)
            k++;
        if (k == nsplit && nsplit < MAX_SPLITS)
            snprintf(split[nsplit++], sizeof split[0], "%s", sname);
        if (k == MAX_SPLITS)
            continue;
        ntr[k]++;
        if (!cJSON_IsString(st) || strcmp(st->valuestring, "ok") != 0) {
            nfail[k]++;
            continue;
        }
        nok[k]++;
        const cJSON *du = cJSON_GetObjectItemCaseSensitive(e, "duration");
        secs[k] += cJSON_IsNumber(du) ? du->valuedouble : 0.0;
        const cJSON *ls = cJSON_GetObjectItemCaseSensitive(e, "labels");
        const cJSON *si = ls ? cJSON_GetObjectItemCaseSensitive(ls, "starts_inside") : NULL;
        inside[k] += cJSON_IsTrue(si);
        /* the individual labels from the sidecar */
        const cJSON *files = cJSON_GetObjectItemCaseSensitive(e, "files");
        int nf = cJSON_GetArraySize(files);
        const cJSON *side =
            cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(files, nf - 1), "path");
        long nl[2] = {0, 0};
        if (cJSON_IsString(side)) {
            char sp2[4400];
            snprintf(sp2, sizeof sp2, "%.4000s/%s", dir, side->valuestring);
            FILE *sf = fopen(sp2, "rb");
            char *st2 = NULL;
            long sl = 0;
            if (sf && fseek(sf, 0, SEEK_END) == 0 && (sl = ftell(sf)) > 0 &&
                fseek(sf, 0, SEEK_SET) == 0 && (st2 = malloc((size_t)sl + 1)) != NULL &&
                fread(st2, 1, (size_t)sl, sf) == (size_t)sl) {
                st2[sl] = '\0';
                cJSON *scj = cJSON_Parse(st2);
                const cJSON *lab = scj ? cJSON_GetObjectItemCaseSensitive(scj, "labels") : NULL;
                for (const cJSON *l = lab ? lab->child : NULL; l; l = l->next) {
                    const cJSON *kind = cJSON_GetObjectItemCaseSensitive(l, "kind");
                    const cJSON *a = cJSON_GetObjectItemCaseSensitive(l, "start");
                    const cJSON *b = cJSON_GetObjectItemCaseSensitive(l, "end");
                    if (!cJSON_IsString(kind) || !cJSON_IsNumber(a) || !cJSON_IsNumber(b))
                        continue;
                    int kk = strcmp(kind->valuestring, "torsion") == 0;
                    nl[kk]++;
                    if (push(&dur[k][kk], b->valuedouble - a->valuedouble) != 0)
                        rc = 1;
                }
                cJSON_Delete(scj);
            } else {
                torsio_err(CMD, "%s: cannot read the sidecar", sp2);
                rc = 1;
            }
            free(st2);
            if (sf)
                fclose(sf);
        }
        const cJSON *params = cJSON_GetObjectItemCaseSensitive(e, "params");
        for (int q = 0; q < NCOND; q++) {
            char v[72];
            if (q == 1)
                value_text(cJSON_GetObjectItemCaseSensitive(e, "drive"), v, sizeof v);
            else
                value_text(cJSON_GetObjectItemCaseSensitive(params, cond_keys[q]), v, sizeof v);
            cond_add(&conds[q], v, nl[0], nl[1]);
        }
    }
    /* totals in the last slot */
    int T = nsplit;
    snprintf(split[T], sizeof split[T], "all");
    for (int k = 0; k < nsplit; k++) {
        ntr[T] += ntr[k];
        nok[T] += nok[k];
        nfail[T] += nfail[k];
        secs[T] += secs[k];
        inside[T] += inside[k];
        for (int kk = 0; kk < 2; kk++)
            for (size_t q = 0; q < dur[k][kk].n; q++)
                push(&dur[T][kk], dur[k][kk].v[q]);
    }
    for (int k = 0; k <= T; k++)
        for (int kk = 0; kk < 2; kk++)
            if (dur[k][kk].n) /* qsort's base must not be NULL, even for 0 items */
                qsort(dur[k][kk].v, dur[k][kk].n, sizeof(double), cmp_d);
    printf("dataset %s (%s)\n\n", dir,
           cJSON_IsString(cJSON_GetObjectItemCaseSensitive(m, "name"))
               ? cJSON_GetObjectItemCaseSensitive(m, "name")->valuestring
               : "?");
    printf("%-8s %7s %7s %7s %9s %8s | %-7s %7s %7s %7s %7s %7s\n", "split", "traces", "ok",
           "failed", "hours", "inside", "kind", "events", "mean_s", "med_s", "p90_s", "max_s");
    for (int k = 0; k <= T; k++) {
        if (k == T && nsplit == 1)
            break;
        for (int kk = 0; kk < 2; kk++) {
            const dvec *d = &dur[k][kk];
            double mean = 0;
            for (size_t q = 0; q < d->n; q++)
                mean += d->v[q];
            mean = d->n ? mean / (double)d->n : NAN;
            if (kk == 0)
                printf("%-8s %7ld %7ld %7ld %9.3f %8ld | ", split[k], ntr[k], nok[k], nfail[k],
                       secs[k] / 3600.0, inside[k]);
            else
                printf("%-8s %7s %7s %7s %9s %8s | ", "", "", "", "", "", "");
            printf("%-7s %7zu %7.3f %7.3f %7.3f %7.3f\n", kk ? "torsion" : "slip", d->n, mean,
                   quant(d, 0.5), quant(d, 0.9), d->n ? d->v[d->n - 1] : NAN);
        }
    }
    printf("\n(inside: recordings that start inside a label)\n");
    for (int q = 0; q < NCOND; q++) {
        if (conds[q].n == 1 && strcmp(conds[q].val[0], "(absent)") == 0)
            continue;
        int w = (int)strlen(conds[q].name);
        for (int k = 0; k < conds[q].n; k++)
            if ((int)strlen(conds[q].val[k]) > w)
                w = (int)strlen(conds[q].val[k]);
        printf("\n%-*s %7s %7s %8s %14s\n", w, conds[q].name, "traces", "slip", "torsion",
               "with_torsion");
        for (int k = 0; k < conds[q].n; k++)
            printf("%-*s %7ld %7ld %8ld %14ld\n", w, conds[q].val[k], conds[q].traces[k],
                   conds[q].slip[k], conds[q].torsion[k], conds[q].with_torsion[k]);
    }
    /* figure: label duration histograms (log bins) and torsion events per drop Level */
    char def[4200];
    if (!plot) {
        size_t l = strlen(dir);
        while (l > 1 && dir[l - 1] == '/')
            l--;
        snprintf(def, sizeof def, "%.*s-stats.png", (int)l, dir);
        plot = def;
        torsio_plot_terminal(CMD, plot, 1100, 450, term, sizeof term);
    }
    size_t scap = 1 << 16, slen = 0;
    char *sc = malloc(scap);
#define APP(...)                                                                                   \
    do {                                                                                           \
        int w_ = sc ? snprintf(sc + slen, scap - slen, __VA_ARGS__) : -1;                          \
        while (sc && w_ >= 0 && (size_t)w_ >= scap - slen) {                                       \
            char *s2_ = realloc(sc, scap *= 2);                                                    \
            if (!s2_) {                                                                            \
                free(sc);                                                                          \
                sc = NULL;                                                                         \
                break;                                                                             \
            }                                                                                      \
            sc = s2_;                                                                              \
            w_ = snprintf(sc + slen, scap - slen, __VA_ARGS__);                                    \
        }                                                                                          \
        if (sc && w_ > 0)                                                                          \
            slen += (size_t)w_;                                                                    \
    } while (0)
    const int nb = 24;
    const double lo = 1e-3, hi = 1e2;
    for (int kk = 0; kk < 2; kk++) {
        long h[24] = {0};
        for (size_t q = 0; q < dur[T][kk].n; q++) {
            double x = dur[T][kk].v[q];
            int b = (int)floor((log10(fmax(x, lo)) - log10(lo)) / (log10(hi) - log10(lo)) * nb);
            h[b < 0 ? 0 : b >= nb ? nb - 1 : b]++;
        }
        APP("$h%d << EOD\n", kk);
        for (int b = 0; b < nb; b++)
            APP("%.6g %ld\n", pow(10, log10(lo) + (b + 0.5) * (log10(hi) - log10(lo)) / nb), h[b]);
        APP("EOD\n");
    }
    APP("$lev << EOD\n");
    for (int k = 0; k < conds[2].n; k++)
        APP("\"%s\" %ld %ld %ld\n", conds[2].val[k], conds[2].traces[k], conds[2].slip[k],
            conds[2].torsion[k]);
    APP("EOD\n");
    APP("%sset output '%s'\n"
        "set termoption noenhanced\n"
        "set multiplot layout 1,2 title 'dataset %s: %ld traces, %.2f h recorded'\n"
        "set logscale x\nset xrange [1e-3:1e2]\nset yrange [0:*]\n"
        "set xlabel 'label duration [s]'\nset ylabel 'labels'\nset grid\n"
        "set style fill transparent solid 0.5\nset boxwidth 0.8 relative\n"
        "plot $h0 using 1:2:($1*0.3) with boxes lc rgb '" TORSIO_COLOR_SLIP "' title 'slip', "
        "$h1 using 1:2:($1*0.3) with boxes lc rgb '" TORSIO_COLOR_TORSION "' title 'torsion'\n"
        "unset logscale x\nset autoscale x\nset xlabel 'drop Level (vary.drop_level)'\nset ylabel "
        "'labels per "
        "trace'\nset style data histograms\nset style histogram clustered\n"
        "set boxwidth 0.9 relative\n"
        "plot $lev using ($3/$2):xtic(1) lc rgb '" TORSIO_COLOR_SLIP "' title 'slip', "
        "'' using ($4/$2) lc rgb '" TORSIO_COLOR_TORSION "' title 'torsion'\n"
        "unset multiplot\n",
        term, plot, dir, nok[T], secs[T] / 3600.0);
    if (!sc || torsio_gnuplot(CMD, sc) != 0)
        rc = 1;
    else
        printf("\nfigure: %s\n", plot);
    free(sc);
    for (int k = 0; k <= T; k++)
        for (int kk = 0; kk < 2; kk++)
            free(dur[k][kk].v);
    cJSON_Delete(m);
    return rc;
}

int torsio_cmd_dataset(int argc, char **argv)
{
    if (argc < 2 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    const char *sub = argv[1];
    if (strcmp(sub, "generate") == 0)
        return cmd_generate(argc - 1, argv + 1);
    if (strcmp(sub, "verify") == 0)
        return cmd_verify(argc - 1, argv + 1);
    if (strcmp(sub, "merge") == 0)
        return cmd_merge(argc - 1, argv + 1);
    if (strcmp(sub, "stats") == 0)
        return cmd_stats(argc - 1, argv + 1);
    static const char *const subs[] = {"generate", "verify", "merge", "stats"};
    const char *best = torsio_suggest(sub, subs, sizeof subs / sizeof subs[0]);
    if (best)
        torsio_err(CMD, "unknown subcommand '%s' (did you mean '%s'?)", sub, best);
    else
        torsio_err(CMD, "unknown subcommand '%s' (generate, verify, merge, stats)", sub);
    return 2;
}
