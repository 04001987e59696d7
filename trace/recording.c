/* Streaming readers of recorded currents (see torsio/recording.h): libsndfile for audio containers
 * (sf_readf_float block by block; truncation found from libsndfile's header log and a short
 * read), a line-by-line CSV parser whose time column is checked for uniform spacing against the
 * rate it implies, and raw little-endian float32 frames for live piping. The sidecar JSON is
 * trace sidecar of docs/formats.md, read with cJSON. */
#define _POSIX_C_SOURCE 200809L
#include "trace_internal.h"

#include <cjson/cJSON.h>
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <sndfile.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

enum { REC_SND = 1, REC_CSV = 2, REC_RAW = 3 };

#define CSV_RATE_ROWS 1000 /* rows buffered to infer the rate from the time column */
#define TIME_TOL      0.25 /* allowed deviation of a time stamp from the grid [samples] */

struct torsio_recording {
    int kind;
    char path[4096];
    char format[64];
    int nch;
    char (*names)[64];
    double *scale; /* per channel [A per unit] */
    double rate;   /* [Hz] */
    int64_t frames;
    int64_t pos; /* frames delivered */
    int has_sidecar;
    int described; /* names and scales from a sidecar or the embedded description */
    torsio_rec_label *labels;
    size_t nlabels;
    char *drive_json; /* sidecar "drive", or NULL */

    SNDFILE *sf;

    FILE *fp;
    int close_fp;
    unsigned char *raw; /* block buffer for raw input */
    size_t raw_cap;     /* bytes */

    /* CSV */
    char delim;
    int ncols; /* columns in the file, time included */
    int tcol;  /* index of the time column, -1 if none */
    char *line;
    size_t linecap;
    long lineno;
    int eof;
    double t0, dt;      /* time of row 0 and the spacing [s]; dt 0 until known */
    float *pend;        /* rows buffered at open, nch floats each */
    char csv_err[4400]; /* why csv_line stopped early, "" at the end of the file */
    size_t npend, ipend;
};

void torsio_rec_close(torsio_recording *r)
{
    if (!r)
        return;
    if (r->sf)
        sf_close(r->sf);
    if (r->fp && r->close_fp)
        fclose(r->fp);
    free(r->names);
    free(r->scale);
    free(r->labels);
    free(r->drive_json);
    free(r->raw);
    free(r->line);
    free(r->pend);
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

static int read_sidecar(torsio_recording *r, const char *spath, char *msg, size_t len)
{
    cJSON *j = trace_load_json(spath, "sidecar", NULL, msg, len);
    if (!j)
        return -1;
    int rc = apply_desc(r, j, spath, 1, msg, len);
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
    r->rate = (double)info.samplerate; /* the sidecar is checked against the header */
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

static long read_snd(torsio_recording *r, float *buf, size_t max, char *msg, size_t len)
{
    sf_count_t n = sf_readf_float(r->sf, buf, (sf_count_t)max);
    if (n < 0)
        n = 0;
    if (n == 0 || (size_t)n < max) {
        int e = sf_error(r->sf);
        if (e != SF_ERR_NO_ERROR) {
            trace_msg(msg, len, "%s: read error after %lld frames: %s", r->path,
                      (long long)(r->pos + n), sf_strerror(r->sf));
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

/* Next line without the newline, skipping blank and '#' comment lines; NULL at the end. */
static char *csv_line(torsio_recording *r)
{
    for (;;) {
        errno = 0;
        ssize_t n = getline(&r->line, &r->linecap, r->fp);
        if (n < 0) {
            /* End of file only if it is one: a read error or no memory for a long line is an
             * error naming the line, never a shorter recording. */
            if (ferror(r->fp) || (errno && !feof(r->fp)))
                snprintf(r->csv_err, sizeof r->csv_err, "%s: line %ld cannot be read: %s", r->path,
                         r->lineno + 1, strerror(errno ? errno : EIO));
            return NULL;
        }
        r->lineno++;
        if (strlen(r->line) != (size_t)n) {
            snprintf(r->csv_err, sizeof r->csv_err,
                     "%s: line %ld, byte %zu: NUL byte (not a text CSV file)", r->path, r->lineno,
                     strlen(r->line) + 1);
            return NULL;
        }
        while (n > 0 && (r->line[n - 1] == '\n' || r->line[n - 1] == '\r'))
            r->line[--n] = '\0';
        const char *p = r->line;
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p == '\0' || *p == '#')
            continue;
        return r->line;
    }
}

/* Split s in place at the delimiter; returns the number of fields (up to max stored). */
static int csv_split(char *s, char delim, char **f, int max)
{
    int n = 0;
    for (;;) {
        if (n < max)
            f[n] = s;
        n++;
        char *d = strchr(s, delim);
        if (!d)
            break;
        *d = '\0';
        s = d + 1;
    }
    return n;
}

static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        s[--n] = '\0';
    if (n >= 2 && s[0] == '"' && s[n - 1] == '"') {
        s[n - 1] = '\0';
        s++;
    }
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

static int is_time_name(const char *s)
{
    return strcasecmp(s, "t") == 0 || strcasecmp(s, "time") == 0 || strcasecmp(s, "t_s") == 0 ||
           strcasecmp(s, "time_s") == 0 || strcasecmp(s, "t [s]") == 0 ||
           strcasecmp(s, "time [s]") == 0;
}

/* Parse one data row into out (nch floats) and *t. */
static int csv_row(torsio_recording *r, char *line, float *out, double *t, char *msg, size_t len)
{
    char *f[TORSIO_REC_MAX_CHANNELS + 2];
    int n = csv_split(line, r->delim, f, TORSIO_REC_MAX_CHANNELS + 2);
    if (n != r->ncols) {
        trace_msg(msg, len, "%s: line %ld has %d fields, the header has %d", r->path, r->lineno, n,
                  r->ncols);
        return -1;
    }
    int k = 0;
    for (int c = 0; c < n; c++) {
        char *s = trim(f[c]);
        double v;
        if (!*s) {
            trace_msg(msg, len, "%s: line %ld, column %d (\"%s\"): empty cell", r->path, r->lineno,
                      c + 1, c == r->tcol ? "time" : r->names[k]);
            return -1;
        }
        if (parse_num(s, &v) != 0) {
            trace_msg(msg, len, "%s: line %ld, column %d (\"%s\"): '%.40s' is not a number",
                      r->path, r->lineno, c + 1, c == r->tcol ? "time" : r->names[k], s);
            return -1;
        }
        if (c == r->tcol) {
            if (!isfinite(v)) {
                trace_msg(msg, len, "%s: line %ld: time '%s' is not finite", r->path, r->lineno, s);
                return -1;
            }
            *t = v;
        } else {
            out[k++] = (float)v;
        }
    }
    return 0;
}

static int csv_check_time(torsio_recording *r, int64_t index, double t, char *msg, size_t len)
{
    double want = r->t0 + (double)index * r->dt;
    if (fabs(t - want) > TIME_TOL * r->dt) {
        trace_msg(msg, len,
                  "%s: line %ld: time %.9g s is off the uniform grid (expected %.9g s at %g Hz): "
                  "non-uniform time column (gap, jitter or wrong --rate)",
                  r->path, r->lineno, t, want, r->rate);
        return -1;
    }
    return 0;
}

static int open_csv(torsio_recording *r, const torsio_rec_opts *o, char *msg, size_t len)
{
    snprintf(r->format, sizeof r->format, "CSV");
    r->fp = fopen(r->path, "r");
    if (!r->fp) {
        trace_msg(msg, len, "cannot open %s: %s", r->path, strerror(errno));
        return -1;
    }
    r->close_fp = 1;
    char *h = csv_line(r);
    if (!h && r->csv_err[0]) {
        trace_msg(msg, len, "%s", r->csv_err);
        return -1;
    }
    if (!h) {
        trace_msg(msg, len, "%s: empty CSV (no header line)", r->path);
        return -1;
    }
    if ((unsigned char)h[0] == 0xEF && (unsigned char)h[1] == 0xBB && (unsigned char)h[2] == 0xBF)
        memmove(h, h + 3, strlen(h + 3) + 1); /* UTF-8 byte order mark of spreadsheet exports */
    r->delim = strchr(h, ',') ? ',' : strchr(h, ';') ? ';' : strchr(h, '\t') ? '\t' : ',';
    char *f[TORSIO_REC_MAX_CHANNELS + 2];
    int n = csv_split(h, r->delim, f, TORSIO_REC_MAX_CHANNELS + 2);
    if (n > TORSIO_REC_MAX_CHANNELS + 1) {
        trace_msg(msg, len, "%s: %d columns (at most %d)", r->path, n, TORSIO_REC_MAX_CHANNELS + 1);
        return -1;
    }
    r->ncols = n;
    r->tcol = -1;
    int numeric = 0;
    for (int c = 0; c < n; c++) {
        f[c] = trim(f[c]);
        double v;
        if (parse_num(f[c], &v) == 0)
            numeric++;
        if (!f[c][0]) {
            trace_msg(msg, len, "%s: header column %d has no name", r->path, c + 1);
            return -1;
        }
        if (r->tcol < 0 && is_time_name(f[c]))
            r->tcol = c;
    }
    if (numeric == n) {
        trace_msg(msg, len, "%s: line %ld is numeric: a CSV needs a header line with column names",
                  r->path, r->lineno);
        return -1;
    }
    int nch = n - (r->tcol >= 0);
    if (nch < 1) {
        trace_msg(msg, len, "%s: no data column besides time", r->path);
        return -1;
    }
    if (alloc_channels(r, nch) != 0) {
        trace_msg(msg, len, "%s: out of memory", r->path);
        return -1;
    }
    for (int c = 0, k = 0; c < n; c++) {
        if (c == r->tcol)
            continue;
        for (int j = 0; j < k; j++)
            if (strcmp(r->names[j], f[c]) == 0) {
                trace_msg(msg, len, "%s: column name \"%s\" appears twice in the header", r->path,
                          f[c]);
                return -1;
            }
        snprintf(r->names[k++], sizeof r->names[0], "%s", f[c]);
    }
    r->frames = -1;
    if (o->rate > 0.0) {
        r->rate = o->rate;
        r->dt = 1.0 / o->rate;
    }
    /* Buffer the first rows: they tell the rate (time column) and whether there is any data. */
    r->pend = malloc((size_t)CSV_RATE_ROWS * (size_t)nch * sizeof *r->pend);
    double *times = malloc((size_t)CSV_RATE_ROWS * sizeof *times);
    if (!r->pend || !times) {
        free(times);
        trace_msg(msg, len, "%s: out of memory", r->path);
        return -1;
    }
    int rc = -1;
    long first_line = 0;
    while (r->npend < CSV_RATE_ROWS) {
        char *ln = csv_line(r);
        if (!ln && r->csv_err[0]) {
            trace_msg(msg, len, "%s", r->csv_err);
            goto done;
        }
        if (!ln)
            break;
        if (r->npend == 0)
            first_line = r->lineno;
        double t = 0.0;
        if (csv_row(r, ln, r->pend + r->npend * (size_t)nch, &t, msg, len) != 0)
            goto done;
        times[r->npend++] = t;
    }
    if (r->npend == 0) {
        trace_msg(msg, len, "%s: no data rows after the header", r->path);
        goto done;
    }
    if (r->tcol >= 0) {
        for (size_t i = 1; i < r->npend; i++)
            if (!(times[i] > times[i - 1])) {
                trace_msg(msg, len, "%s: time not increasing at data row %zu (%.9g s after %.9g s)",
                          r->path, i + 1, times[i], times[i - 1]);
                goto done;
            }
        r->t0 = times[0];
        if (r->dt == 0.0) {
            if (r->npend < 2) {
                trace_msg(msg, len, "%s: one row cannot give the sample rate: pass --rate",
                          r->path);
                goto done;
            }
            r->dt = (times[r->npend - 1] - times[0]) / (double)(r->npend - 1);
            double rate = 1.0 / r->dt;
            if (!(rate <= TORSIO_REC_MAX_RATE)) {
                trace_msg(msg, len,
                          "%s: the time column implies %g Hz (mean spacing %.3g s over %zu rows), "
                          "above %g Hz: not seconds, or pass --rate",
                          r->path, rate, r->dt, r->npend, TORSIO_REC_MAX_RATE);
                goto done;
            }
            if (fabs(rate - round(rate)) < 1e-6 * rate)
                rate = round(rate); /* time stamps printed with finite digits */
            r->rate = rate;
            r->dt = 1.0 / rate;
        }
        /* Checked against the grid here too; the rest as it streams. */
        long keep = r->lineno;
        for (size_t i = 0; i < r->npend; i++) {
            r->lineno = first_line + (long)i; /* approximate when comment lines intervene */
            if (csv_check_time(r, (int64_t)i, times[i], msg, len) != 0)
                goto done;
        }
        r->lineno = keep;
    } else if (!(r->rate > 0.0)) {
        trace_msg(msg, len, "%s: no time column (t or time): pass --rate", r->path);
        goto done;
    }
    rc = 0;
done:
    free(times);
    return rc;
}

static long read_csv(torsio_recording *r, float *buf, size_t max, char *msg, size_t len)
{
    size_t n = 0, nc = (size_t)r->nch;
    while (n < max && r->ipend < r->npend) {
        memcpy(buf + n * nc, r->pend + r->ipend * nc, nc * sizeof *buf);
        r->ipend++;
        n++;
    }
    while (n < max && !r->eof) {
        char *ln = csv_line(r);
        if (!ln && r->csv_err[0]) {
            trace_msg(msg, len, "%s", r->csv_err);
            return -1;
        }
        if (!ln) {
            r->eof = 1;
            break;
        }
        double t = 0.0;
        if (csv_row(r, ln, buf + n * nc, &t, msg, len) != 0)
            return -1;
        if (r->tcol >= 0 && csv_check_time(r, r->pos + (int64_t)n, t, msg, len) != 0)
            return -1;
        n++;
    }
    if (ferror(r->fp)) {
        trace_msg(msg, len, "%s: read error: %s", r->path, strerror(errno));
        return -1;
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
int64_t torsio_rec_frames(const torsio_recording *r) { return r->frames; }
const char *torsio_rec_format(const torsio_recording *r) { return r->format; }
double torsio_rec_t0(const torsio_recording *r) { return r->tcol >= 0 ? r->t0 : 0.0; }
int torsio_rec_has_sidecar(const torsio_recording *r) { return r->has_sidecar; }
const char *torsio_rec_drive_json(const torsio_recording *r) { return r->drive_json; }
size_t torsio_rec_nlabels(const torsio_recording *r) { return r->nlabels; }
const torsio_rec_label *torsio_rec_labels(const torsio_recording *r) { return r->labels; }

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
        return (int)k;
    }
    for (int k = 0; k < r->nch; k++)
        if (strcmp(r->names[k], spec) == 0)
            return k;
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
