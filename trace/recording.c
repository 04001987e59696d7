/* Streaming readers of recorded currents (see torsio/recording.h): libsndfile for audio containers
 * (sf_readf_float block by block; truncation found from libsndfile's header log and a short
 * read), CSV through libcsv (RFC 4180, strict) whose time column is checked for uniform spacing
 * against the rate it implies, and raw little-endian float32 frames for live piping. The sidecar JSON is
 * trace sidecar of docs/formats.md, read with cJSON. */
#define _POSIX_C_SOURCE 200809L
#include "trace_internal.h"

#include <cjson/cJSON.h>
#include <csv.h>
#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <sndfile.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

enum { REC_SND = 1, REC_CSV = 2, REC_RAW = 3 };

#define CSV_RATE_ROWS 1000 /* rows buffered to infer the rate from the time column */
#define TIME_TOL      0.25 /* allowed deviation of a time stamp from the grid [samples] */
/* A CSV row whose time stamp sits whole sample steps after the row before (within TIME_TOL) is
 * preceded by that many dropped samples (a logger that lost rows): they are read as frames of
 * NaN, gaps the detector and the phase transform hold their decisions over, counted in
 * torsio_rec_dropped. A jump of more than CSV_GAP_MAX_S is refused (a wrong time stamp rather
 * than a dropout; a recording paused that long is two recordings). */
#define CSV_GAP_MAX_S 60.0
#define DROP_RING     64 /* the last runs of dropped rows remembered (torsio_rec_is_dropped) */

struct torsio_recording {
    int kind;
    char path[4096];
    char format[64];
    int nch;
    char (*names)[64];
    double *scale;      /* per channel [A per unit] */
    double rate;        /* [Hz] */
    double stated_rate; /* [Hz] the audio header's, 0 for CSV and raw */
    int64_t frames;
    int64_t pos; /* frames delivered */
    int has_sidecar;
    int described; /* names and scales from a sidecar or the embedded description */
    torsio_rec_label *labels;
    size_t nlabels;
    char *drive_json; /* sidecar "drive", or NULL */

    SNDFILE *sf;
    /* a torsio trace's extra files (sidecar "extra_files": FLAC holds 8 channels a file), read
     * along with the main file; their channels follow the main file's */
    int nch0;      /* channels of the main file */
    int nx;        /* extra files open */
    SNDFILE **xsf; /* nx of them */
    int *xn;       /* their channels */
    float *xbuf;   /* one piece of frames of one file */
    size_t xbuf_frames;

    FILE *fp;
    int close_fp;
    unsigned char *raw; /* block buffer for raw input */
    size_t raw_cap;     /* bytes */

    /* CSV */
    int fd;               /* the CSV file, -1 if none */
    struct csv_parser cp; /* libcsv, strict RFC 4180 */
    int cp_init;
    char delim;
    int ncols;    /* columns in the file, time included */
    int tcol;     /* index of the time column, -1 if none */
    double tunit; /* its unit [s] (a name t_ms, time [ms], ...: 1e-3) */
    char *blk;    /* read block (CSV_BLOCK bytes) */
    size_t blen, bpos;
    int beof;
    char *line; /* the physical line being parsed */
    size_t linecap;
    long lineno;   /* physical lines read */
    long row_line; /* line where the current record starts */
    int row_open;  /* a record goes on in the next line (a quoted line break) */
    int header;    /* parsing the header record */
    int nfield;    /* fields of the current record so far */
    int rec_fields, rec_done;
    char (*hdr)[64]; /* header names until the channels are set up */
    char tname[64];  /* the time column's name as the header gives it */
    double *rowv;    /* the current record's values, one per column */
    /* A column whose first data cell is not a number (a logger's status flag, a date) holds
     * text: its cells read as NaN whatever they say, and it cannot be chosen as a channel
     * (torsio_rec_find names it); txt[c] is that first cell, "" for a numeric column. */
    char (*txt)[32];
    long drows;  /* data records completed */
    char decsep; /* the decimal separator the numbers used so far ('.' or ','; 0: none yet) */
    int eof;
    double t0, dt; /* time of row 0 and the spacing [s]; dt 0 until known */
    /* The grid rows are placed on: the least-squares line t - t0 = ga + gb k through the time
     * stamps of the rows so far (k their grid index), from running means and co-moments
     * (gn rows, means gk, gt, co-moments gkk, gkt); gb stays dt when the rate is fixed (given,
     * or whole Hz) and only the intercept ga follows. */
    double gn, gk, gt, gkk, gkt, gtt, ga, gb;
    int gfix;
    float *pend;    /* rows buffered at open, nch floats each */
    double *ptimes; /* their time stamps [s] */
    long *plines;   /* and lines */
    float *hold;    /* the next row, nch floats, waiting for the dropped frames before it */
    int have_hold;
    int64_t hold_k;           /* its index on the time grid */
    int64_t gidx;             /* grid index of the next frame read */
    uint64_t dropped, ndrops; /* frames missing from the time column, in how many gaps */
    int64_t drop_lo[DROP_RING], drop_hi[DROP_RING]; /* the last runs of them [lo, hi) */
    char csv_err[4400]; /* why the CSV reader stopped early, "" at the end of the file */
    size_t npend, ipend;
};

void torsio_rec_close(torsio_recording *r)
{
    if (!r)
        return;
    if (r->sf)
        sf_close(r->sf);
    for (int k = 0; k < r->nx; k++)
        sf_close(r->xsf[k]);
    free(r->xsf);
    free(r->xn);
    free(r->xbuf);
    if (r->fp && r->close_fp)
        fclose(r->fp);
    free(r->names);
    free(r->scale);
    free(r->labels);
    free(r->drive_json);
    free(r->raw);
    if (r->fd >= 0)
        close(r->fd);
    if (r->cp_init)
        csv_free(&r->cp);
    free(r->blk);
    free(r->line);
    free(r->hdr);
    free(r->rowv);
    free(r->txt);
    free(r->pend);
    free(r->ptimes);
    free(r->plines);
    free(r->hold);
    free(r);
}

static int alloc_channels(torsio_recording *r, int n)
{
    r->nch = n;
    r->names = calloc((size_t)n, sizeof *r->names);
    r->scale = malloc((size_t)n * sizeof *r->scale);
    if (!r->names || !r->scale)
        return -1;
    for (int k = 0; k < n; k++)
        r->scale[k] = 1.0;
    return 0;
}

/* ---------------------------------------------------------------- sidecar */

static const cJSON *first_item(const cJSON *o, const char *const *keys)
{
    for (; *keys; keys++) {
        const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, *keys);
        if (it)
            return it;
    }
    return NULL;
}

/* Labels as intervals. Accepted spellings (the sidecar is written by torsio sim; be liberal in
 * what is read): kind|type|name|label, t0|start|t_start|start_s, t1|end|t_end|end_s, or
 * start_sample/end_sample. Entries that fit none are skipped: labels only shade the plot. */
static void read_labels(torsio_recording *r, const cJSON *arr)
{
    static const char *const kkind[] = {"kind", "type", "name", "label", NULL};
    static const char *const kt0[] = {"t0", "start", "t_start", "start_s", NULL};
    static const char *const kt1[] = {"t1", "end", "t_end", "end_s", NULL};
    static const char *const ks0[] = {"start_sample", NULL};
    static const char *const ks1[] = {"end_sample", NULL};
    int n = cJSON_GetArraySize(arr);
    if (n <= 0)
        return;
    r->labels = calloc((size_t)n, sizeof *r->labels);
    if (!r->labels)
        return;
    const cJSON *it;
    cJSON_ArrayForEach(it, arr)
    {
        if (!cJSON_IsObject(it))
            continue;
        const cJSON *k = first_item(it, kkind), *a = first_item(it, kt0), *b = first_item(it, kt1);
        double t0, t1;
        if (cJSON_IsNumber(a) && cJSON_IsNumber(b)) {
            t0 = a->valuedouble;
            t1 = b->valuedouble;
        } else {
            a = first_item(it, ks0);
            b = first_item(it, ks1);
            if (!cJSON_IsNumber(a) || !cJSON_IsNumber(b) || !(r->rate > 0.0))
                continue;
            t0 = a->valuedouble / r->rate;
            t1 = b->valuedouble / r->rate;
        }
        if (!isfinite(t0) || !isfinite(t1) || t1 < t0)
            continue;
        torsio_rec_label *l = &r->labels[r->nlabels++];
        snprintf(l->kind, sizeof l->kind, "%s", cJSON_IsString(k) ? k->valuestring : "label");
        l->t0 = t0;
        l->t1 = t1;
    }
}

/* Names, units and scales from a sidecar or the description embedded in an audio file (j, owned
 * by the caller); what names it in messages ("sidecar x.flac.json"). full: a sidecar (labels,
 * drive); else the embedded text. */
static int apply_desc(torsio_recording *r, const cJSON *j, const char *spath, int full, char *msg,
                      size_t len)
{
    int rc = -1;
    const cJSON *fmt = cJSON_GetObjectItemCaseSensitive(j, "format");
    const cJSON *chans = cJSON_GetObjectItemCaseSensitive(j, "channels");
    const cJSON *sr = cJSON_GetObjectItemCaseSensitive(j, "sample_rate");
    if (!cJSON_IsObject(j)) {
        trace_msg(msg, len, "sidecar %s: not a JSON object", spath);
        goto done;
    }
    if (!cJSON_IsString(fmt) || strcmp(fmt->valuestring, TORSIO_TRACE_FORMAT) != 0) {
        trace_msg(msg, len,
                  "sidecar %s: \"format\" is not \"torsio-trace\" (use --no-sidecar to ignore it)",
                  spath);
        goto done;
    }
    if (sr && (!cJSON_IsNumber(sr) || !(sr->valuedouble > 0.0))) {
        trace_msg(msg, len, "sidecar %s: \"sample_rate\" is not a positive number", spath);
        goto done;
    }
    if (sr && fabs(sr->valuedouble - r->rate) > 1e-9 * r->rate) {
        trace_msg(msg, len, "sidecar %s: \"sample_rate\" %g Hz, but the audio file says %g Hz",
                  spath, sr->valuedouble, r->rate);
        goto done;
    }
    if (!cJSON_IsArray(chans)) {
        trace_msg(msg, len, "sidecar %s: \"channels\" is missing or not an array", spath);
        goto done;
    }
    if (cJSON_GetArraySize(chans) != r->nch) {
        trace_msg(msg, len, "sidecar %s: \"channels\" lists %d channels, the audio file has %d",
                  spath, cJSON_GetArraySize(chans), r->nch);
        goto done;
    }
    int k = 0;
    const cJSON *c;
    cJSON_ArrayForEach(c, chans)
    {
        const cJSON *nm = cJSON_GetObjectItemCaseSensitive(c, "name");
        const cJSON *sc = cJSON_GetObjectItemCaseSensitive(c, "scale");
        if (!cJSON_IsObject(c) || !cJSON_IsString(nm) || !nm->valuestring[0]) {
            trace_msg(msg, len, "sidecar %s: channels[%d] has no \"name\" string", spath, k);
            goto done;
        }
        if (sc && (!cJSON_IsNumber(sc) || !(fabs(sc->valuedouble) > 0.0 &&
                                            fabs(sc->valuedouble) <= TORSIO_TRACE_MAX_SCALE))) {
            if (!cJSON_IsNumber(sc))
                trace_msg(msg, len, "sidecar %s: channels[%d] (\"%s\"): \"scale\" is not a number",
                          spath, k, nm->valuestring);
            else
                trace_msg(msg, len,
                          "sidecar %s: channels[%d] (\"%s\"): \"scale\" %g is outside 0 < |scale| "
                          "<= %g",
                          spath, k, nm->valuestring, sc->valuedouble, TORSIO_TRACE_MAX_SCALE);
            goto done;
        }
        for (int i = 0; i < k; i++)
            if (strcmp(r->names[i], nm->valuestring) == 0) {
                trace_msg(msg, len,
                          "sidecar %s: channel name \"%s\" appears twice (channels %d and %d)",
                          spath, nm->valuestring, i, k);
                goto done;
            }
        snprintf(r->names[k], sizeof r->names[k], "%s", nm->valuestring);
        r->scale[k] = sc ? sc->valuedouble : 1.0;
        k++;
    }
    r->described = 1;
    if (!full) {
        rc = 0;
        goto done;
    }
    const cJSON *labels = cJSON_GetObjectItemCaseSensitive(j, "labels");
    if (labels && !cJSON_IsArray(labels)) {
        trace_msg(msg, len, "sidecar %s: \"labels\" is not an array", spath);
        goto done;
    }
    if (labels)
        read_labels(r, labels);
    const cJSON *drive = cJSON_GetObjectItemCaseSensitive(j, "drive");
    if (drive && !cJSON_IsNull(drive)) {
        if (!cJSON_IsObject(drive)) {
            trace_msg(msg, len, "sidecar %s: \"drive\" is not an object", spath);
            goto done;
        }
        r->drive_json = cJSON_PrintUnformatted(drive);
    }
    r->has_sidecar = 1;
    rc = 0;
done:
    return rc;
}

#define X_PIECE 4096 /* frames read from each file at a time when there are extra files */

/* The sidecar's "extra_files" (docs/formats.md): each is opened beside the main file, must have
 * the main file's rate and frames and as many channels as it lists; their names and scales are
 * appended to the main file's. */
static int open_extra(torsio_recording *r, const cJSON *j, const char *spath, char *msg, size_t len)
{
    const cJSON *ex = cJSON_GetObjectItemCaseSensitive(j, "extra_files");
    if (!ex || cJSON_IsNull(ex))
        return 0;
    if (!cJSON_IsArray(ex)) {
        trace_msg(msg, len, "sidecar %s: \"extra_files\" is not an array", spath);
        return -1;
    }
    int nf = cJSON_GetArraySize(ex), total = r->nch, k = 0;
    if (nf == 0)
        return 0;
    r->xsf = calloc((size_t)nf, sizeof *r->xsf);
    r->xn = calloc((size_t)nf, sizeof *r->xn);
    if (!r->xsf || !r->xn) {
        trace_msg(msg, len, "%s: out of memory", r->path);
        return -1;
    }
    const char *slash = strrchr(r->path, '/');
    int dir = slash ? (int)(slash - r->path + 1) : 0;
    int maxn = r->nch;
    const cJSON *e;
    cJSON_ArrayForEach(e, ex)
    {
        const cJSON *f = cJSON_GetObjectItemCaseSensitive(e, "file");
        const cJSON *c = cJSON_GetObjectItemCaseSensitive(e, "channels");
        if (!cJSON_IsString(f) || !f->valuestring[0] || strchr(f->valuestring, '/') ||
            !cJSON_IsArray(c) || cJSON_GetArraySize(c) < 1) {
            trace_msg(msg, len,
                      "sidecar %s: extra_files[%d] is not {\"file\": a name in the same folder, "
                      "\"channels\": [...]}",
                      spath, k);
            return -1;
        }
        char p[4400];
        snprintf(p, sizeof p, "%.*s%s", dir, r->path, f->valuestring);
        SF_INFO info;
        memset(&info, 0, sizeof info);
        SNDFILE *x = sf_open(p, SFM_READ, &info);
        if (!x) {
            trace_snd_open_error(p, msg, len);
            return -1;
        }
        r->xsf[r->nx] = x;
        r->xn[r->nx++] = info.channels;
        int nc = cJSON_GetArraySize(c);
        if (info.channels != nc || (double)info.samplerate != r->rate ||
            (r->frames >= 0 && info.frames != (sf_count_t)r->frames)) {
            trace_msg(msg, len,
                      "%s: %d channels, %d Hz, %lld frames; the sidecar %s and the main file say "
                      "%d, %g Hz, %lld",
                      p, info.channels, info.samplerate, (long long)info.frames, spath, nc, r->rate,
                      (long long)r->frames);
            return -1;
        }
        if (total + nc > TORSIO_REC_MAX_CHANNELS) {
            trace_msg(msg, len, "%s: more than %d channels with its extra files", r->path,
                      TORSIO_REC_MAX_CHANNELS);
            return -1;
        }
        char(*nm)[64] = realloc(r->names, (size_t)(total + nc) * sizeof *r->names);
        if (nm)
            r->names = nm;
        double *sc = nm ? realloc(r->scale, (size_t)(total + nc) * sizeof *r->scale) : NULL;
        if (!sc) {
            trace_msg(msg, len, "%s: out of memory", r->path);
            return -1;
        }
        r->scale = sc;
        int i = 0;
        const cJSON *ch;
        cJSON_ArrayForEach(ch, c)
        {
            const cJSON *n = cJSON_GetObjectItemCaseSensitive(ch, "name");
            const cJSON *s1 = cJSON_GetObjectItemCaseSensitive(ch, "scale");
            if (!cJSON_IsString(n) || !n->valuestring[0] ||
                (s1 &&
                 (!cJSON_IsNumber(s1) || !(fabs(s1->valuedouble) > 0.0 &&
                                           fabs(s1->valuedouble) <= TORSIO_TRACE_MAX_SCALE)))) {
                trace_msg(msg, len,
                          "sidecar %s: extra_files[%d].channels[%d] has no \"name\" string or a "
                          "bad \"scale\"",
                          spath, k, i);
                return -1;
            }
            for (int q = 0; q < total + i; q++)
                if (strcmp(r->names[q], n->valuestring) == 0) {
                    trace_msg(msg, len, "sidecar %s: channel name \"%s\" appears twice", spath,
                              n->valuestring);
                    return -1;
                }
            snprintf(r->names[total + i], sizeof r->names[0], "%s", n->valuestring);
            r->scale[total + i] = s1 ? s1->valuedouble : 1.0;
            i++;
        }
        total += nc;
        maxn = nc > maxn ? nc : maxn;
        k++;
    }
    r->nch0 = r->nch;
    r->nch = total;
    r->xbuf_frames = X_PIECE;
    r->xbuf = malloc((size_t)X_PIECE * (size_t)maxn * sizeof *r->xbuf);
    if (!r->xbuf) {
        trace_msg(msg, len, "%s: out of memory", r->path);
        return -1;
    }
    return 0;
}

static int read_sidecar(torsio_recording *r, const char *spath, char *msg, size_t len)
{
    cJSON *j = trace_load_json(spath, "sidecar", NULL, msg, len);
    if (!j)
        return -1;
    int rc = apply_desc(r, j, spath, 1, msg, len);
    if (rc == 0)
        rc = open_extra(r, j, spath, msg, len);
    cJSON_Delete(j);
    return rc;
}

/* Without a sidecar: the description torsio embeds in its audio files (names, units, scales),
 * if the comment is one; any other comment is the recorder's and is left alone. */
static int read_embedded(torsio_recording *r, char *msg, size_t len)
{
    const char *c = sf_get_string(r->sf, SF_STR_COMMENT);
    if (!c || strncmp(c, "{\"format\":\"" TORSIO_TRACE_FORMAT "\"", 24) != 0)
        return 0;
    cJSON *j = trace_parse_json(c, strlen(c), NULL, NULL, 0);
    if (!j)
        return 0;
    char what[4300];
    snprintf(what, sizeof what, "embedded in %s", r->path);
    int rc = apply_desc(r, j, what, 0, msg, len);
    cJSON_Delete(j);
    return rc;
}

/* ---------------------------------------------------------------- libsndfile */

static int open_snd(torsio_recording *r, const torsio_rec_opts *o, char *msg, size_t len)
{
    SF_INFO info;
    memset(&info, 0, sizeof info);
    r->sf = sf_open(r->path, SFM_READ, &info);
    if (!r->sf) {
        trace_snd_open_error(r->path, msg, len);
        return -1;
    }
    SF_FORMAT_INFO fi;
    memset(&fi, 0, sizeof fi);
    fi.format = info.format & SF_FORMAT_TYPEMASK;
    if (sf_command(NULL, SFC_GET_FORMAT_INFO, &fi, sizeof fi) == 0 && fi.extension)
        snprintf(r->format, sizeof r->format, "%s", fi.extension);
    else
        snprintf(r->format, sizeof r->format, "audio");
    for (char *p = r->format; *p; p++)
        *p = (char)toupper((unsigned char)*p);

    if (info.channels <= 0 || info.channels > TORSIO_REC_MAX_CHANNELS) {
        trace_msg(msg, len, "%s: %d channels (a recording has 1 to %d)", r->path, info.channels,
                  TORSIO_REC_MAX_CHANNELS);
        return -1;
    }
    if (info.samplerate <= 0) {
        trace_msg(msg, len, "%s: sample rate %d Hz in the header", r->path, info.samplerate);
        return -1;
    }
    if (info.frames == 0) {
        trace_msg(msg, len, "%s: no samples (0 frames)", r->path);
        return -1;
    }
    /* libsndfile reads a cut-off WAV/AIFF up to the cut and notes "data : N (should be M)" in
     * its log; a recording cut short is bad input, not a shorter recording. */
    char log[8192];
    log[0] = '\0';
    sf_command(r->sf, SFC_GET_LOG_INFO, log, sizeof log);
    for (char *ln = log; ln && *ln;) {
        char *nl = strchr(ln, '\n');
        if (nl)
            *nl = '\0';
        if ((strncmp(ln, "data", 4) == 0 || strncmp(ln, "SSND", 4) == 0) &&
            strstr(ln, "should be")) {
            trace_msg(msg, len,
                      "%s: truncated (header announces more data than the file holds: %s)", r->path,
                      ln);
            return -1;
        }
        ln = nl ? nl + 1 : NULL;
    }
    if (alloc_channels(r, info.channels) != 0) {
        trace_msg(msg, len, "%s: out of memory", r->path);
        return -1;
    }
    r->rate = r->stated_rate = (double)info.samplerate; /* the sidecar is checked against it */
    r->frames = info.frames == SF_COUNT_MAX ? -1 : (int64_t)info.frames;
    if (!o->no_sidecar) {
        char spath[4200];
        if (torsio_trace_find_sidecar(r->path, spath, sizeof spath) == 0) {
            if (read_sidecar(r, spath, msg, len) != 0)
                return -1;
        } else if (read_embedded(r, msg, len) != 0) {
            return -1;
        }
    }
    if (o->rate > 0.0)
        r->rate = o->rate; /* a recorder that wrote a wrong header */
    if (!r->described) {
        double s = o->scale != 0.0 ? o->scale : 1.0;
        for (int k = 0; k < r->nch; k++)
            r->scale[k] = s;
    }
    return 0;
}

/* A read error of libsndfile after frame 'at': short of the frames its header announces it is
 * a file cut short or damaged (a FLAC decoder's "lost sync" says neither; review15 finding 25). */
static void snd_read_error(const torsio_recording *r, int64_t at, SNDFILE *sf, char *msg,
                           size_t len)
{
    if (r->frames >= 0 && at < r->frames)
        trace_msg(msg, len,
                  "%s: truncated or damaged: read error after %lld of the %lld frames its "
                  "header announces (%s)",
                  r->path, (long long)at, (long long)r->frames, sf_strerror(sf));
    else
        trace_msg(msg, len, "%s: read error after %lld frames: %s", r->path, (long long)at,
                  sf_strerror(sf));
}

/* With extra files: pieces of at most X_PIECE frames from every file, interleaved into buf. */
static long read_snd_multi(torsio_recording *r, float *buf, size_t max, char *msg, size_t len)
{
    size_t done = 0, nc = (size_t)r->nch;
    while (done < max) {
        size_t want = max - done < r->xbuf_frames ? max - done : r->xbuf_frames;
        sf_count_t got = -1;
        size_t base = 0;
        for (int f = -1; f < r->nx; f++) {
            SNDFILE *sf = f < 0 ? r->sf : r->xsf[f];
            size_t fc = (size_t)(f < 0 ? r->nch0 : r->xn[f]);
            sf_count_t n = sf_readf_float(sf, r->xbuf, (sf_count_t)want);
            if (n < 0 || sf_error(sf) != SF_ERR_NO_ERROR) {
                snd_read_error(r, r->pos + (int64_t)done, sf, msg, len);
                return -1;
            }
            if (got >= 0 && n != got) {
                trace_msg(msg, len,
                          "%s: its extra file %d ends at another frame than the main file "
                          "(%lld of %lld frames in this piece)",
                          r->path, f + 1, (long long)n, (long long)got);
                return -1;
            }
            got = n;
            for (size_t i = 0; i < (size_t)n; i++)
                for (size_t k = 0; k < fc; k++)
                    buf[(done + i) * nc + base + k] =
                        (float)(r->xbuf[i * fc + k] * r->scale[base + k]);
            base += fc;
        }
        done += (size_t)got;
        if ((size_t)got < want)
            break;
    }
    if (done == 0 && r->frames >= 0 && r->pos < r->frames) {
        trace_msg(msg, len, "%s: truncated: %lld of %lld frames", r->path, (long long)r->pos,
                  (long long)r->frames);
        return -1;
    }
    r->pos += (int64_t)done;
    return (long)done;
}

static long read_snd(torsio_recording *r, float *buf, size_t max, char *msg, size_t len)
{
    if (r->nx > 0)
        return read_snd_multi(r, buf, max, msg, len);
    sf_count_t n = sf_readf_float(r->sf, buf, (sf_count_t)max);
    if (n < 0)
        n = 0;
    if (n == 0 || (size_t)n < max) {
        int e = sf_error(r->sf);
        if (e != SF_ERR_NO_ERROR) {
            snd_read_error(r, r->pos + n, r->sf, msg, len);
            return -1;
        }
        if (n == 0 && r->frames >= 0 && r->pos < r->frames) {
            trace_msg(msg, len, "%s: truncated: %lld of %lld frames", r->path, (long long)r->pos,
                      (long long)r->frames);
            return -1;
        }
    }
    size_t nc = (size_t)r->nch;
    for (size_t i = 0; i < (size_t)n; i++)
        for (size_t k = 0; k < nc; k++)
            buf[i * nc + k] = (float)(buf[i * nc + k] * r->scale[k]);
    r->pos += n;
    return (long)n;
}

/* ---------------------------------------------------------------- raw float32 */

static long read_raw(torsio_recording *r, float *buf, size_t max, char *msg, size_t len)
{
    size_t fbytes = (size_t)r->nch * 4, want = max * fbytes;
    if (want > r->raw_cap) {
        unsigned char *p = realloc(r->raw, want);
        if (!p) {
            trace_msg(msg, len, "%s: out of memory", r->path);
            return -1;
        }
        r->raw = p;
        r->raw_cap = want;
    }
    size_t got = 0;
    while (got < want) {
        size_t k = fread(r->raw + got, 1, want - got, r->fp);
        if (k == 0)
            break;
        got += k;
    }
    if (ferror(r->fp)) {
        trace_msg(msg, len, "%s: read error: %s", r->path, strerror(errno));
        return -1;
    }
    if (got % fbytes != 0) {
        trace_msg(msg, len,
                  "%s: truncated: %zu bytes at the end are not a whole frame of %d float32",
                  r->path, got % fbytes, r->nch);
        return -1;
    }
    size_t n = got / fbytes;
    for (size_t i = 0; i < n * (size_t)r->nch; i++) {
        const unsigned char *b = r->raw + 4 * i;
        uint32_t u = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 |
                     (uint32_t)b[3] << 24; /* little endian on any host */
        float v;
        memcpy(&v, &u, sizeof v);
        buf[i] = v;
    }
    r->pos += (int64_t)n;
    return (long)n;
}

/* ---------------------------------------------------------------- CSV */

/* RFC 4180 records, parsed by libcsv in strict mode (a double quote inside an unquoted field, text
 * after a closing quote and a quoted field still open at the end of the file are errors). The
 * file is read in blocks and handed to libcsv one physical line at a time, so that every message
 * names the exact line, a NUL byte is found where it is, and blank or '#' comment lines between
 * records are skipped. A record ends at LF only; CR is white space around a field, so CRLF and LF
 * files read alike and a lone CR inside a row leaves a cell that is not a number. Memory: one
 * block, one line (at most CSV_MAX_LINE), one record's values, the rows buffered at open. */

#define CSV_BLOCK    65536
#define CSV_MAX_LINE (1 << 20) /* [bytes] a longer line is not a row of samples */
#define CSV_NAME_MAX 63        /* [bytes] of a column name */

static void *(*csv_alloc_fn)(void *, size_t) = realloc;

void trace_set_alloc_hook(void *(*fn)(void *, size_t)) { csv_alloc_fn = fn ? fn : realloc; }

static void *csv_realloc(void *p, size_t n) { return csv_alloc_fn(p, n); }

static int csv_is_term(unsigned char c) { return c == '\n'; }

static int csv_is_space(unsigned char c) { return c == ' ' || c == '\t' || c == '\r'; }

#define CSV_ERR(r, ...) snprintf((r)->csv_err, sizeof(r)->csv_err, __VA_ARGS__)

/* A cell's text for a message: at most 40 bytes, control characters as '?'. */
static void csv_excerpt(const char *s, size_t n, char *out, size_t cap)
{
    size_t k = 0;
    for (; k < n && k < 40 && k + 1 < cap; k++)
        out[k] = iscntrl((unsigned char)s[k]) ? '?' : s[k];
    out[k] = '\0';
}

/* In place: leading and trailing white space removed. */
static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        s[--n] = '\0';
    return s;
}

static int parse_num(const char *s, double *v)
{
    if (!*s)
        return -1;
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return *end == '\0' ? 0 : -1;
}

/* A time column's name: the word for time as loggers write it, with no unit (seconds) or one
 * after '_', '/', " in " (the German "Zeit in s"), in brackets or parentheses: s, ms, us (or µs),
 * each also spelt sec, msec, usec. Its seconds per unit, 0 if it is no time. The words: t, time,
 * timestamp and the German Zeit, Zeitstempel (round 17: a German logger's "Zeit [s]" was no time
 * column, and its file was refused "no time column: pass --rate"), any case. */
static double time_unit(const char *s)
{
    static const char *const words[] = {"timestamp", "zeitstempel", "time", "zeit", "t"};
    size_t b = 0;
    for (size_t k = 0; k < sizeof words / sizeof words[0] && b == 0; k++) {
        size_t n = strlen(words[k]);
        if (strncasecmp(s, words[k], n) == 0)
            b = n;
    }
    if (b == 0)
        return 0.0;
    const char *u = s + b;
    if (*u == '\0')
        return 1.0;
    char close = '\0';
    while (*u == ' ')
        u++;
    if (*u == '_' || *u == '/')
        u++;
    else if (*u == '[')
        close = ']', u++;
    else if (*u == '(')
        close = ')', u++;
    else if (strncasecmp(u, "in ", 3) == 0)
        u += 3;
    else
        return 0.0;
    while (*u == ' ')
        u++;
    static const struct {
        const char *name;
        double sec;
    } units[] = {{"msec", 1e-3},        {"usec", 1e-6},     {"sec", 1.0}, {"\xc2\xb5sec", 1e-6},
                 {"\xce\xbcsec", 1e-6}, {"s", 1.0},         {"ms", 1e-3}, {"us", 1e-6},
                 {"\xc2\xb5s", 1e-6},   {"\xce\xbcs", 1e-6}};
    for (size_t k = 0; k < sizeof units / sizeof units[0]; k++) {
        size_t n = strlen(units[k].name);
        if (strncasecmp(u, units[k].name, n) != 0)
            continue;
        const char *e = u + n;
        while (close && *e == ' ')
            e++;
        if (close ? e[0] == close && e[1] == '\0' : e[0] == '\0')
            return units[k].sec;
    }
    return 0.0;
}

/* Name of file column c (0-based) in messages. */
static const char *csv_colname(const torsio_recording *r, int c)
{
    if (c == r->tcol) /* its header's own name (t, time, t_ms, ...) */
        return r->tname[0] ? r->tname : "time";
    int k = c - (r->tcol >= 0 && c > r->tcol);
    return k >= 0 && k < r->nch ? r->names[k] : "?";
}

/* libcsv's field callback: a header name into r->hdr, or a data cell's number into r->rowv. The
 * first problem is kept in r->csv_err; later fields of the record are only counted. */
static void csv_field(void *s, size_t n, void *data)
{
    torsio_recording *r = data;
    int c = r->nfield++;
    if (r->csv_err[0])
        return;
    char cell[CSV_NAME_MAX + 2], ex[48];
    if (r->header) {
        if (c > TORSIO_REC_MAX_CHANNELS)
            return; /* counted; refused after the record */
        if (n > CSV_NAME_MAX) {
            CSV_ERR(r, "%s: header column %d: the name is longer than %d bytes", r->path, c + 1,
                    CSV_NAME_MAX);
            return;
        }
        memcpy(cell, s ? s : "", n);
        cell[n] = '\0';
        char *t = trim(cell);
        for (const char *p = t; *p; p++)
            if (iscntrl((unsigned char)*p)) {
                CSV_ERR(r,
                        "%s: header column %d: the name contains a control character (a line "
                        "break inside quotes?)",
                        r->path, c + 1);
                return;
            }
        memcpy(r->hdr[c], t, strlen(t) + 1);
        return;
    }
    if (c >= r->ncols)
        return; /* a ragged row, said at its end */
    if (r->txt[c][0]) {
        r->rowv[c] = NAN; /* a text column */
        return;
    }
    /* libcsv appends a NUL (CSV_APPEND_NULL); a NUL inside was refused with its line. */
    char *t = s;
    while (t && isspace((unsigned char)*t))
        t++;
    size_t m = t ? n - (size_t)(t - (char *)s) : 0;
    while (m > 0 && isspace((unsigned char)t[m - 1]))
        m--;
    if (m == 0) {
        CSV_ERR(r, "%s: line %ld, column %d (\"%s\"): empty cell", r->path, r->lineno, c + 1,
                csv_colname(r, c));
        return;
    }
    char *end;
    double v = strtod(t, &end);
    char sep = '.';
    if (end != t + m && *end == ',' && r->delim != ',' && m < sizeof cell &&
        memchr(t, '.', m) == NULL && memchr(end + 1, ',', m - (size_t)(end + 1 - t)) == NULL) {
        /* A decimal comma (a European logger: ';' or tab between the fields, 0,5 for 0.5):
         * with another delimiter a comma in a number can only be its decimal separator (a
         * thousands separator has no place in a logger's number). Read as a point. */
        memcpy(cell, t, m);
        cell[m] = '\0';
        cell[end - t] = '.';
        v = strtod(cell, &end);
        end = end == cell + m ? t + m : (char *)t;
        sep = ',';
    }
    if (end != t + m) {
        csv_excerpt(s, n, ex, sizeof ex);
        if (r->drows == 0 && c != r->tcol) {
            memcpy(r->txt[c], ex, sizeof r->txt[c] - 1);
            r->txt[c][sizeof r->txt[c] - 1] = '\0';
            r->rowv[c] = NAN;
            return;
        }
        CSV_ERR(r, "%s: line %ld, column %d (\"%s\"): '%s' is not a number", r->path, r->lineno,
                c + 1, csv_colname(r, c), ex);
        return;
    }
    if (r->delim != ',' && (sep == ',' || memchr(t, '.', m) != NULL)) {
        /* one convention a file: a point after commas (or a comma after points) is an error */
        if (r->decsep && r->decsep != sep) {
            csv_excerpt(s, n, ex, sizeof ex);
            CSV_ERR(r,
                    "%s: line %ld, column %d (\"%s\"): '%s' has a decimal %s, the numbers before "
                    "a decimal %s: one convention a file",
                    r->path, r->lineno, c + 1, csv_colname(r, c), ex,
                    sep == ',' ? "comma" : "point", sep == ',' ? "point" : "comma");
            return;
        }
        r->decsep = sep;
    }
    r->rowv[c] = v;
}

/* libcsv's end-of-record callback: a data row must have as many fields as the header. */
static void csv_record_end(int ch, void *data)
{
    (void)ch;
    torsio_recording *r = data;
    int n = r->nfield;
    r->rec_fields = n;
    r->nfield = 0;
    r->rec_done = 1;
    if (!r->header)
        r->drows++;
    if (r->csv_err[0] || r->header || n == r->ncols)
        return;
    if (n < r->ncols)
        CSV_ERR(r, "%s: line %ld has %d fields, the header has %d: column %d (\"%s\") is missing",
                r->path, r->row_line, n, r->ncols, n + 1, csv_colname(r, n));
    else
        CSV_ERR(r, "%s: line %ld has %d fields, the header has %d: column %d is not in the header",
                r->path, r->row_line, n, r->ncols, r->ncols + 1);
}

/* The next physical line (with its LF if it has one) into r->line, its length in *n: 1, 0 at the
 * end of the file, -1 with r->csv_err (read error, no memory, a line too long). */
static int csv_getline(torsio_recording *r, size_t *n)
{
    size_t used = 0;
    for (;;) {
        if (r->bpos == r->blen) {
            if (r->beof)
                break;
            /* read(2), not fread: a pipe's rows are returned as they arrive. */
            ssize_t k;
            do
                k = read(r->fd, r->blk, CSV_BLOCK);
            while (k < 0 && errno == EINTR);
            if (k < 0) {
                CSV_ERR(r, "%s: line %ld cannot be read: %s", r->path, r->lineno + 1,
                        strerror(errno));
                return -1;
            }
            if (k == 0) {
                r->beof = 1;
                break;
            }
            r->blen = (size_t)k;
            r->bpos = 0;
        }
        const char *s = r->blk + r->bpos;
        size_t avail = r->blen - r->bpos;
        const char *nl = memchr(s, '\n', avail);
        size_t take = nl ? (size_t)(nl - s) + 1 : avail;
        if (used + take > CSV_MAX_LINE) {
            CSV_ERR(r, "%s: line %ld is longer than %d bytes: not a CSV of samples", r->path,
                    r->lineno + 1, CSV_MAX_LINE);
            return -1;
        }
        if (used + take + 1 > r->linecap) {
            size_t cap = r->linecap ? 2 * r->linecap : 256;
            while (cap < used + take + 1)
                cap *= 2;
            char *p = csv_realloc(r->line, cap);
            if (!p) {
                CSV_ERR(r, "%s: line %ld cannot be read: out of memory (%zu bytes)", r->path,
                        r->lineno + 1, cap);
                return -1;
            }
            r->line = p;
            r->linecap = cap;
        }
        memcpy(r->line + used, s, take);
        used += take;
        r->bpos += take;
        if (nl)
            break;
    }
    if (used == 0)
        return 0;
    r->line[used] = '\0';
    *n = used;
    return 1;
}

/* The delimiter of the header line: ',' if there is one outside quotes, else ';', else tab. */
static char csv_sniff(const char *s)
{
    int q = 0, semi = 0, tab = 0;
    for (; *s; s++) {
        if (*s == '"')
            q = !q;
        else if (!q && *s == ',')
            return ',';
        else if (!q && *s == ';')
            semi = 1;
        else if (!q && *s == '\t')
            tab = 1;
    }
    return semi ? ';' : tab ? '\t' : ',';
}

/* The next record (the header or a data row) through the callbacks: 1, 0 at the end of the file,
 * -1 with r->csv_err. */
static int csv_record(torsio_recording *r)
{
    r->rec_done = 0;
    for (;;) {
        size_t n = 0;
        int got = r->eof ? 0 : csv_getline(r, &n);
        if (got < 0)
            return -1;
        if (got == 0) {
            if (!r->eof) {
                r->eof = 1;
                if (csv_fini(&r->cp, csv_field, csv_record_end, r) != 0 && !r->csv_err[0]) {
                    CSV_ERR(r,
                            "%s: line %ld: the quoted field opened in line %ld is not closed at "
                            "the end of the file",
                            r->path, r->lineno, r->row_line);
                    return -1;
                }
            }
            if (r->csv_err[0])
                return -1;
            return r->rec_done ? 1 : 0;
        }
        r->lineno++;
        char *p = r->line;
        if (strlen(p) != n) {
            CSV_ERR(r, "%s: line %ld, byte %zu: NUL byte (not a text CSV file)", r->path, r->lineno,
                    strlen(p) + 1);
            return -1;
        }
        if (r->lineno == 1 && n >= 3 && (unsigned char)p[0] == 0xEF &&
            (unsigned char)p[1] == 0xBB && (unsigned char)p[2] == 0xBF) {
            p += 3; /* UTF-8 byte order mark of spreadsheet exports */
            n -= 3;
        }
        if (!r->row_open) {
            const char *q = p;
            while (*q == ' ' || *q == '\t' || *q == '\r')
                q++;
            if (*q == '\0' || *q == '\n' || *q == '#')
                continue; /* blank or comment line between records */
            r->row_line = r->lineno;
            if (!r->delim) {
                r->delim = csv_sniff(p);
                csv_set_delim(&r->cp, (unsigned char)r->delim);
            }
        }
        size_t done = csv_parse(&r->cp, p, n, csv_field, csv_record_end, r);
        if (r->csv_err[0])
            return -1;
        if (done < n) {
            int e = csv_error(&r->cp);
            if (e == CSV_EPARSE)
                CSV_ERR(r,
                        "%s: line %ld, byte %zu (column %d): stray double quote: a quote inside "
                        "an unquoted field or text after a closing quote (RFC 4180: enclose the "
                        "field in double quotes and double every quote inside it)",
                        r->path, r->lineno, done + 1 + (size_t)(p - r->line), r->nfield + 1);
            else
                CSV_ERR(r, "%s: line %ld, column %d cannot be read: %s", r->path, r->lineno,
                        r->nfield + 1, e == CSV_ENOMEM ? "out of memory" : csv_strerror(e));
            return -1;
        }
        if (r->rec_done) {
            r->row_open = 0;
            return 1;
        }
        r->row_open = 1; /* a quoted field goes on in the next line */
    }
}

/* One data row into out (nch floats, times the scale) and *t: 1, 0 at the end, -1 (csv_err). */
static int csv_row(torsio_recording *r, float *out, double *t)
{
    int got = csv_record(r);
    if (got <= 0)
        return got;
    for (int c = 0, k = 0; c < r->ncols; c++) {
        double v = r->rowv[c];
        if (c == r->tcol) {
            if (!isfinite(v)) {
                CSV_ERR(r, "%s: line %ld: time %g is not finite", r->path, r->row_line, v);
                return -1;
            }
            *t = v * r->tunit;
        } else {
            out[k] = (float)(v * r->scale[k]);
            k++;
        }
    }
    return 1;
}

/* The rms scatter [s] of the rows' time stamps about the grid line. */
static double grid_rms(const torsio_recording *r)
{
    if (!(r->gn > 1.0))
        return 0.0;
    double ss = r->gtt - 2.0 * r->gb * r->gkt + r->gb * r->gb * r->gkk;
    return sqrt(fmax(0.0, ss) / r->gn);
}

/* Row k at time t (relative to t0) onto the grid line: the running means and co-moments
 * (Welford's update, stable over billions of rows), then the line through them. */
static void grid_add(torsio_recording *r, int64_t k, double t)
{
    double x = (double)k;
    r->gn += 1.0;
    double dx = x - r->gk, dy = t - r->gt;
    r->gk += dx / r->gn;
    r->gt += dy / r->gn;
    r->gkk += dx * (x - r->gk);
    r->gkt += dx * (t - r->gt);
    r->gtt += dy * (t - r->gt);
    if (!r->gfix && r->gn >= 2.0 && r->gkk > 0.0)
        r->gb = r->gkt / r->gkk;
    r->ga = r->gt - r->gb * r->gk;
}

/* The grid index *k of a row at time t that comes after grid index next - 1: next itself, or
 * later after dropped samples (CSV_GAP_MAX_S); -1 with a message off the grid. */
static int csv_grid(const torsio_recording *r, long line, int64_t next, double t, int64_t *k,
                    char *msg, size_t len)
{
    double g = (t - r->t0 - r->ga) / r->gb;
    int64_t kk = (int64_t)llround(g);
    if (!(fabs(g - (double)kk) <= TIME_TOL) || kk < next) {
        double want = r->t0 + r->ga + (double)next * r->gb;
        double rms = grid_rms(r);
        trace_msg(msg, len,
                  "%s: line %ld: time %.9g s is off the uniform grid (expected %.9g s at %g Hz%s; "
                  "the rows before scatter %.2g sample steps rms about it): non-uniform time "
                  "column (jitter over %g of a step, or a wrong --rate)",
                  r->path, line, t, want, r->rate,
                  kk > next ? ", or a whole number of sample steps later after dropped rows" : "",
                  rms / r->gb, TIME_TOL);
        return -1;
    }
    if ((double)(kk - next) * r->dt > CSV_GAP_MAX_S) {
        trace_msg(msg, len,
                  "%s: line %ld: time %.9g s jumps %.3f s after the row before: more than %g s of "
                  "dropped rows is no dropout (a wrong time stamp, or two recordings in one "
                  "file)",
                  r->path, line, t, (double)(kk - next + 1) * r->dt, CSV_GAP_MAX_S);
        return -1;
    }
    *k = kk;
    return 0;
}

static int dbl_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The header: names, the time column, the channels. */
static int csv_header(torsio_recording *r, char *msg, size_t len)
{
    r->header = 1;
    int got = csv_record(r);
    r->header = 0;
    if (got < 0) {
        trace_msg(msg, len, "%s", r->csv_err);
        return -1;
    }
    if (got == 0) {
        trace_msg(msg, len, "%s: empty CSV (no header line)", r->path);
        return -1;
    }
    int n = r->rec_fields;
    if (n > TORSIO_REC_MAX_CHANNELS + 1) {
        trace_msg(msg, len, "%s: %d columns (at most %d)", r->path, n, TORSIO_REC_MAX_CHANNELS + 1);
        return -1;
    }
    r->ncols = n;
    r->tcol = -1;
    int numeric = 0;
    for (int c = 0; c < n; c++) {
        double v;
        if (parse_num(r->hdr[c], &v) == 0)
            numeric++;
        if (!r->hdr[c][0]) {
            trace_msg(msg, len, "%s: header column %d has no name", r->path, c + 1);
            return -1;
        }
        double tu = time_unit(r->hdr[c]);
        if (r->tcol < 0 && tu > 0.0) {
            r->tcol = c;
            r->tunit = tu;
            snprintf(r->tname, sizeof r->tname, "%s", r->hdr[c]);
        }
    }
    if (numeric == n) {
        trace_msg(msg, len, "%s: line %ld is numeric: a CSV needs a header line with column names",
                  r->path, r->row_line);
        return -1;
    }
    int nch = n - (r->tcol >= 0);
    if (nch < 1) {
        trace_msg(msg, len, "%s: no data column besides time", r->path);
        return -1;
    }
    if (alloc_channels(r, nch) != 0 ||
        !(r->rowv = csv_realloc(NULL, (size_t)n * sizeof *r->rowv)) ||
        !(r->txt = csv_realloc(NULL, (size_t)n * sizeof *r->txt))) {
        trace_msg(msg, len, "%s: out of memory", r->path);
        return -1;
    }
    memset(r->txt, 0, (size_t)n * sizeof *r->txt);
    for (int c = 0, k = 0; c < n; c++) {
        if (c == r->tcol)
            continue;
        for (int j = 0; j < k; j++)
            if (strcmp(r->names[j], r->hdr[c]) == 0) {
                trace_msg(msg, len,
                          "%s: column name \"%s\" appears twice in the header (columns %d and %d)",
                          r->path, r->hdr[c], j + 1 + (r->tcol >= 0 && r->tcol <= j), c + 1);
                return -1;
            }
        snprintf(r->names[k++], sizeof r->names[0], "%s", r->hdr[c]);
    }
    free(r->hdr);
    r->hdr = NULL;
    return 0;
}

static int open_csv(torsio_recording *r, const torsio_rec_opts *o, char *msg, size_t len)
{
    snprintf(r->format, sizeof r->format, "CSV");
    r->fd = open(r->path, O_RDONLY | O_CLOEXEC);
    if (r->fd < 0) {
        trace_msg(msg, len, "cannot open %s: %s", r->path, strerror(errno));
        return -1;
    }
    if (csv_init(&r->cp, CSV_STRICT | CSV_STRICT_FINI | CSV_EMPTY_IS_NULL | CSV_APPEND_NULL) != 0) {
        trace_msg(msg, len, "%s: cannot start the CSV parser", r->path);
        return -1;
    }
    r->cp_init = 1;
    csv_set_realloc_func(&r->cp, csv_realloc);
    csv_set_free_func(&r->cp, free);
    csv_set_term_func(&r->cp, csv_is_term);
    csv_set_space_func(&r->cp, csv_is_space);
    r->blk = csv_realloc(NULL, CSV_BLOCK);
    r->hdr = csv_realloc(NULL, (size_t)(TORSIO_REC_MAX_CHANNELS + 1) * sizeof *r->hdr);
    if (!r->blk || !r->hdr) {
        trace_msg(msg, len, "%s: out of memory", r->path);
        return -1;
    }
    if (csv_header(r, msg, len) != 0)
        return -1;
    int nch = r->nch;
    double s = o->scale != 0.0 ? o->scale : 1.0;
    for (int k = 0; k < nch; k++)
        r->scale[k] = s;
    r->frames = -1;
    if (o->rate > 0.0) {
        r->rate = o->rate;
        r->dt = 1.0 / o->rate;
    }
    /* Buffer the first rows: they tell the rate (time column) and whether there is any data. */
    r->pend = csv_realloc(NULL, (size_t)CSV_RATE_ROWS * (size_t)nch * sizeof *r->pend);
    double *times = r->ptimes = csv_realloc(NULL, (size_t)CSV_RATE_ROWS * sizeof *times);
    long *lines = r->plines = csv_realloc(NULL, (size_t)CSV_RATE_ROWS * sizeof *lines);
    r->hold = csv_realloc(NULL, (size_t)nch * sizeof *r->hold);
    int rc = -1;
    if (!r->pend || !times || !lines || !r->hold) {
        trace_msg(msg, len, "%s: out of memory", r->path);
        goto done;
    }
    while (r->npend < CSV_RATE_ROWS) {
        double t = 0.0;
        int got = csv_row(r, r->pend + r->npend * (size_t)nch, &t);
        if (got < 0) {
            trace_msg(msg, len, "%s", r->csv_err);
            goto done;
        }
        if (got == 0)
            break;
        lines[r->npend] = r->row_line;
        times[r->npend++] = t;
    }
    if (r->npend == 0) {
        trace_msg(msg, len, "%s: no data rows after the header", r->path);
        goto done;
    }
    if (r->tcol >= 0) {
        for (size_t i = 1; i < r->npend; i++)
            if (!(times[i] > times[i - 1])) {
                trace_msg(msg, len,
                          "%s: line %ld: time not increasing at data row %zu (%.9g s after %.9g "
                          "s)%s",
                          r->path, lines[i], i + 1, times[i], times[i - 1],
                          times[i] == times[i - 1]
                              ? ": the time stamps repeat, printed with fewer digits than the "
                                "sample step needs? (write more digits, or leave the time column "
                                "out and pass --rate)"
                              : "");
                goto done;
            }
        r->t0 = times[0];
        /* With --rate the time stamps must say the same rate: their own is inferred as without
         * it, and a difference the data can tell (the test below that rounds to whole Hz) is an
         * error naming both (round 17; before, the grid went a quarter of a step off within a
         * few rows and the message blamed jitter, or a --rate twice the stamps' read every
         * other frame as a dropped row). */
        double given = r->dt > 0.0 ? r->rate : 0.0;
        if (given > 0.0 && r->npend >= 2)
            r->dt = 0.0;
        if (r->dt == 0.0) {
            if (r->npend < 2) {
                trace_msg(msg, len, "%s: one row cannot give the sample rate: pass --rate",
                          r->path);
                goto done;
            }
            double span = times[r->npend - 1] - times[0];
            r->dt = span / (double)(r->npend - 1);
            /* dropped rows among the first ones: the median spacing is the step, and the
             * span a whole number of steps */
            int uneven = 0;
            for (size_t i = 1; i < r->npend; i++)
                uneven |= fabs(times[i] - times[i - 1] - r->dt) > TIME_TOL * r->dt;
            if (uneven && r->npend >= 3) {
                double *d = csv_realloc(NULL, (r->npend - 1) * sizeof *d);
                if (!d) {
                    trace_msg(msg, len, "%s: out of memory", r->path);
                    goto done;
                }
                for (size_t i = 1; i < r->npend; i++)
                    d[i - 1] = times[i] - times[i - 1];
                qsort(d, r->npend - 1, sizeof *d, dbl_cmp);
                double med = d[(r->npend - 1) / 2];
                free(d);
                double steps = round(span / med);
                if (steps >= 1.0 && steps <= 0x1p40)
                    r->dt = span / steps;
                else if (steps > 0x1p40) {
                    /* more than 2^40 median steps (115 days at 100 kHz): a stamp far beyond the
                     * others (a stamp of 1e308 s among milliseconds made the grid index
                     * overflow, fuzz_csv round 18) */
                    size_t w = 1;
                    for (size_t i = 2; i < r->npend; i++)
                        if (fabs(times[i] - times[i - 1]) > fabs(times[w] - times[w - 1]))
                            w = i;
                    trace_msg(msg, len,
                              "%s: the time column jumps from %g s to %g s between data rows %zu "
                              "and %zu, more than 2^40 times its median step of %.3g s: not a "
                              "record's time stamps, or pass --rate",
                              r->path, times[w - 1], times[w], w, w + 1, med);
                    goto done;
                }
            }
            /* The time stamps as a logger writes them: a uniform clock read with an error
             * (jitter, finite digits). Each row's grid index from the spacing to the row before
             * (whole steps: unambiguous while the jitter stays under a quarter of a step), then
             * the least-squares line through them: its slope is the step, and the rate is whole
             * Hz when that is within three standard errors of the slope (or 1e-6, the digits of
             * a printed time stamp). Before: the mean spacing of the rows and the first row's
             * time as the grid, whose error from one jittered row (5 % of a step) reached a
             * quarter of a step after a few thousand rows and refused the file. */
            int64_t k = 0;
            for (size_t i = 0; i < r->npend; i++) {
                if (i > 0) {
                    /* More than 2^40 steps between rows (115 days at 100 kHz) is no sampled
                     * record's clock, and its step count would overflow the grid index. */
                    double q = round((times[i] - times[i - 1]) / r->dt);
                    if (!(fabs(q) <= 0x1p40) || !(fabs((double)k + q) <= 0x1p62)) {
                        trace_msg(msg, len,
                                  "%s: the time column jumps from %g s to %g s between data rows "
                                  "%zu and %zu (%.3g steps of %.3g s): not a record's time "
                                  "stamps, or pass --rate",
                                  r->path, times[i - 1], times[i], i, i + 1, q, r->dt);
                        goto done;
                    }
                    k += (int64_t)q;
                }
                grid_add(r, k, times[i] - times[0]);
            }
            double rate = 1.0 / r->dt, se = 0.0;
            if (r->gn >= 3.0 && r->gkk > 0.0) {
                r->dt = r->gb;
                rate = 1.0 / r->dt;
                double res = r->gtt - r->gkt * r->gkt / r->gkk;
                se = rate * rate * sqrt(fmax(0.0, res) / (r->gn - 2.0) / r->gkk);
            }
            if (!(rate <= TORSIO_REC_MAX_RATE)) {
                trace_msg(msg, len,
                          "%s: the time column implies %g Hz (mean spacing %.3g s over %zu rows), "
                          "above %g Hz: not seconds (a column in ms or us is named t_ms, t_us or "
                          "\"t [ms]\"), or pass --rate",
                          r->path, rate, r->dt, r->npend, TORSIO_REC_MAX_RATE);
                goto done;
            }
            if (round(rate) >= 1.0 && fabs(rate - round(rate)) < fmax(1e-6 * rate, 3.0 * se))
                rate = round(rate); /* time stamps printed with finite digits, or jittering */
            if (given > 0.0 && fabs(rate - given) >= fmax(1e-6 * given, 3.0 * se)) {
                double q = given / rate;
                trace_msg(msg, len,
                          "%s: --rate %g Hz, but the time column \"%s\" says %.7g Hz (its first "
                          "%zu rows)%s: leave --rate out to read the rate from the time stamps, "
                          "or remove the time column to use --rate",
                          r->path, given, r->tname, rate, r->npend,
                          fabs(q / 1e3 - 1.0) < 0.01 || fabs(q / 1e6 - 1.0) < 0.01
                              ? " (time stamps in ms or us under a name that says seconds? name "
                                "the column t_ms, t_us or \"t [ms]\")"
                              : "");
                goto done;
            }
            r->rate = given > 0.0 ? given : rate;
            r->dt = 1.0 / r->rate;
            r->gfix = given > 0.0 || rate == round(rate);
        } else {
            r->gfix = 1; /* --rate: the user's step, only the intercept follows the stamps */
        }
        if (r->gfix) {
            /* the grid again with the step fixed: the means stay, the slope is the step */
            r->gn = r->gk = r->gt = r->gkk = r->gkt = r->gtt = 0.0;
            r->gb = r->dt;
            int64_t k = 0;
            for (size_t i = 0; i < r->npend; i++) {
                if (i > 0)
                    k += (int64_t)llround((times[i] - times[i - 1]) / r->dt);
                grid_add(r, k, times[i] - times[0]);
            }
        }
        /* Checked against the grid here too; the rest as it streams. */
        for (int64_t i = 0, next = 0, k; i < (int64_t)r->npend; i++, next = k + 1)
            if (csv_grid(r, lines[i], next, times[i], &k, msg, len) != 0)
                goto done;
    } else if (!(r->rate > 0.0)) {
        trace_msg(msg, len,
                  "%s: no time column (t, time or Zeit, bare or with a unit: t_ms, \"Zeit [s]\"): "
                  "pass --rate",
                  r->path);
        goto done;
    }
    rc = 0;
done:
    return rc;
}

static long read_csv(torsio_recording *r, float *buf, size_t max, char *msg, size_t len)
{
    size_t n = 0, nc = (size_t)r->nch;
    while (n < max) {
        if (!r->have_hold) {
            double t = 0.0;
            long line;
            int fresh = r->ipend >= r->npend; /* not one of the rows the grid was fitted on */
            if (!fresh) {
                memcpy(r->hold, r->pend + r->ipend * nc, nc * sizeof *buf);
                t = r->ptimes[r->ipend];
                line = r->plines[r->ipend];
                r->ipend++;
            } else {
                int got = csv_row(r, r->hold, &t);
                if (got < 0) {
                    trace_msg(msg, len, "%s", r->csv_err);
                    return -1;
                }
                if (got == 0)
                    break;
                line = r->row_line;
            }
            r->hold_k = r->gidx;
            if (r->tcol >= 0) {
                if (csv_grid(r, line, r->gidx, t, &r->hold_k, msg, len) != 0)
                    return -1;
                if (fresh)
                    grid_add(r, r->hold_k, t - r->t0);
            }
            if (r->hold_k > r->gidx) {
                r->dropped += (uint64_t)(r->hold_k - r->gidx);
                r->drop_lo[r->ndrops % DROP_RING] = r->gidx;
                r->drop_hi[r->ndrops % DROP_RING] = r->hold_k;
                r->ndrops++;
            }
            r->have_hold = 1;
        }
        if (r->gidx < r->hold_k) {
            for (size_t k = 0; k < nc; k++) /* a dropped sample: a gap */
                buf[n * nc + k] = NAN;
        } else {
            memcpy(buf + n * nc, r->hold, nc * sizeof *buf);
            r->have_hold = 0;
        }
        r->gidx++;
        n++;
    }
    r->pos += (int64_t)n;
    return (long)n;
}

/* ---------------------------------------------------------------- public */

torsio_recording *torsio_rec_open(const char *path, const torsio_rec_opts *opts, char *msg,
                                  size_t len)
{
    torsio_rec_opts o = {0};
    if (opts)
        o = *opts;
    if (msg && len)
        msg[0] = '\0';
    if (!path || !*path) {
        trace_msg(msg, len, "no input file");
        return NULL;
    }
    if (o.rate < 0.0 || !isfinite(o.rate)) {
        trace_msg(msg, len, "sample rate %g Hz is not positive", o.rate);
        return NULL;
    }
    torsio_recording *r = calloc(1, sizeof *r);
    if (!r) {
        trace_msg(msg, len, "out of memory");
        return NULL;
    }
    snprintf(r->path, sizeof r->path, "%s", strcmp(path, "-") == 0 ? "stdin" : path);
    r->frames = -1;
    r->tcol = -1;
    r->fd = -1;
    int is_stdin = strcmp(path, "-") == 0;
    int raw = is_stdin || (trace_has_suffix(path, ".f32") || trace_has_suffix(path, ".raw"));
    if (!is_stdin) {
        struct stat st;
        if (stat(path, &st) != 0) {
            trace_msg(msg, len, "cannot open %s: %s", path, strerror(errno));
            goto bad;
        }
        if (S_ISDIR(st.st_mode)) {
            trace_msg(msg, len, "%s is a directory", path);
            goto bad;
        }
    }
    if (raw) {
        r->kind = REC_RAW;
        snprintf(r->format, sizeof r->format, "raw float32");
        if (!(o.rate > 0.0)) {
            trace_msg(msg, len, "raw float32 input (%s) has no header: pass --rate", r->path);
            goto bad;
        }
        int nc = o.raw_channels > 0 ? o.raw_channels : 1;
        if (nc > TORSIO_REC_MAX_CHANNELS) {
            trace_msg(msg, len, "%d channels (at most %d)", nc, TORSIO_REC_MAX_CHANNELS);
            goto bad;
        }
        if (alloc_channels(r, nc) != 0) {
            trace_msg(msg, len, "out of memory");
            goto bad;
        }
        r->rate = o.rate;
        if (is_stdin) {
            r->fp = stdin;
        } else {
            r->fp = fopen(path, "rb");
            r->close_fp = 1;
            if (!r->fp) {
                trace_msg(msg, len, "cannot open %s: %s", path, strerror(errno));
                goto bad;
            }
        }
        double s = o.scale != 0.0 ? o.scale : 1.0;
        for (int k = 0; k < nc; k++)
            r->scale[k] = s;
        return r;
    }
    if (trace_has_suffix(path, ".csv") || trace_has_suffix(path, ".txt")) {
        r->kind = REC_CSV;
        if (open_csv(r, &o, msg, len) != 0)
            goto bad;
        return r;
    }
    r->kind = REC_SND;
    if (open_snd(r, &o, msg, len) != 0)
        goto bad;
    return r;
bad:
    torsio_rec_close(r);
    return NULL;
}

int torsio_rec_nchan(const torsio_recording *r) { return r->nch; }
const char *torsio_rec_chan_name(const torsio_recording *r, int k)
{
    return (k >= 0 && k < r->nch) ? r->names[k] : "";
}
double torsio_rec_rate(const torsio_recording *r) { return r->rate; }
double torsio_rec_stated_rate(const torsio_recording *r) { return r->stated_rate; }
int64_t torsio_rec_frames(const torsio_recording *r) { return r->frames; }
const char *torsio_rec_format(const torsio_recording *r) { return r->format; }
double torsio_rec_t0(const torsio_recording *r) { return r->tcol >= 0 ? r->t0 : 0.0; }

uint64_t torsio_rec_dropped(const torsio_recording *r, uint64_t *gaps)
{
    if (gaps)
        *gaps = r->ndrops;
    return r->dropped;
}

int torsio_rec_is_dropped(const torsio_recording *r, int64_t frame)
{
    uint64_t n = r->ndrops < DROP_RING ? r->ndrops : DROP_RING;
    for (uint64_t i = 0; i < n; i++)
        if (frame >= r->drop_lo[i] && frame < r->drop_hi[i])
            return 1;
    return 0;
}
int torsio_rec_has_sidecar(const torsio_recording *r) { return r->has_sidecar; }
const char *torsio_rec_drive_json(const torsio_recording *r) { return r->drive_json; }
size_t torsio_rec_nlabels(const torsio_recording *r) { return r->nlabels; }
const torsio_rec_label *torsio_rec_labels(const torsio_recording *r) { return r->labels; }

const char *torsio_rec_chan_text(const torsio_recording *r, int k)
{
    if (r->kind != REC_CSV || !r->txt || k < 0 || k >= r->nch)
        return NULL;
    int c = k + (r->tcol >= 0 && k >= r->tcol);
    return r->txt[c][0] ? r->txt[c] : NULL;
}

/* Channel k, or -1 with a message when it is a text column. */
static int found(const torsio_recording *r, int k, char *msg, size_t len)
{
    const char *t = torsio_rec_chan_text(r, k);
    if (!t)
        return k;
    trace_msg(msg, len,
              "channel %d (\"%s\") of %s holds text, not numbers ('%s' in its first data row: a "
              "status or date column?)",
              k, r->names[k], r->path, t);
    return -1;
}

int torsio_rec_find(const torsio_recording *r, const char *spec, char *msg, size_t len)
{
    if (!spec || !*spec) {
        trace_msg(msg, len, "empty channel name");
        return -1;
    }
    int digits = 1;
    for (const char *p = spec; *p; p++)
        if (!isdigit((unsigned char)*p))
            digits = 0;
    if (digits) {
        long k = strlen(spec) > 9 ? -1 : strtol(spec, NULL, 10);
        if (k < 0 || k >= r->nch) {
            trace_msg(msg, len, "channel index %s out of range: %s has %d channel%s (0..%d)", spec,
                      r->path, r->nch, r->nch == 1 ? "" : "s", r->nch - 1);
            return -1;
        }
        return found(r, (int)k, msg, len);
    }
    for (int k = 0; k < r->nch; k++)
        if (strcmp(r->names[k], spec) == 0)
            return found(r, k, msg, len);
    /* Name the channels there are, so the fix is one look away. */
    char have[512];
    size_t used = 0;
    have[0] = '\0';
    int k = 0;
    for (; k < r->nch && used + 70 < sizeof have; k++)
        used += (size_t)snprintf(have + used, sizeof have - used, "%s%s", k ? ", " : "",
                                 r->names[k][0] ? r->names[k] : "(unnamed)");
    if (k < r->nch)
        snprintf(have + used, sizeof have - used, ", ... (%d in all)", r->nch);
    int named = 0;
    for (k = 0; k < r->nch; k++)
        named |= r->names[k][0] != '\0';
    if (!named)
        trace_msg(
            msg, len,
            "channel \"%s\" not found: %s has no channel names (no sidecar); use an index 0..%d",
            spec, r->path, r->nch - 1);
    else
        trace_msg(msg, len, "channel \"%s\" not found in %s (channels: %s)", spec, r->path, have);
    return -1;
}

long torsio_rec_read(torsio_recording *r, float *buf, size_t max, char *msg, size_t len)
{
    if (!r || !buf || max == 0)
        return 0;
    long n;
    switch (r->kind) {
    case REC_SND: return read_snd(r, buf, max, msg, len);
    case REC_CSV: return read_csv(r, buf, max, msg, len);
    default:
        n = read_raw(r, buf, max, msg, len);
        if (n > 0)
            for (size_t i = 0; i < (size_t)n * (size_t)r->nch; i++)
                buf[i] = (float)(buf[i] * r->scale[i % (size_t)r->nch]);
        return n;
    }
}
