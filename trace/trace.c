/* Trace files (torsio/trace.h, docs/formats.md): multichannel audio through libsndfile, FLAC 24-bit
 * with a per-channel scale or WAV 32-bit float, plus the sidecar JSON (cJSON) with channels,
 * units, scales and the writer's metadata (the simulator adds the scenario, the drive, labels as
 * intervals, anti-slip detection and truth figures). FLAC allows at
 * most 8 channels per stream, so further channels go to auxiliary FLAC files listed in the
 * sidecar. Everything is written under temporary names and renamed only when all of it succeeded.
 * No time stamps anywhere (WAV PEAK chunks are switched off), so equal inputs give equal bytes. */
#include "trace_internal.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <sndfile.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#define FLAC_MAX_CH TORSIO_TRACE_FLAC_MAX_CH
#define MAX_FILES   (TORSIO_TRACE_MAX_CHANNELS / FLAC_MAX_CH + 2)
#define CHUNK       4096

int torsio_trace_sidecar_path(const char *path, char *out, size_t len)
{
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(path, '.');
    size_t stem = (dot && (!slash || dot > slash)) ? (size_t)(dot - path) : strlen(path);
    if (stem + 6 > len)
        return -1;
    memcpy(out, path, stem);
    memcpy(out + stem, ".json", 6);
    return 0;
}

void trace_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || !len)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

int trace_has_suffix(const char *name, const char *suffix)
{
    size_t n = strlen(name), e = strlen(suffix);
    return n > e && strcasecmp(name + n - e, suffix) == 0;
}

static void tmp_of(const char *path, char *tmp, size_t len)
{
    snprintf(tmp, len, "%.4000s.tmp%ld", path, (long)getpid());
}

static double scale_of(const float *x, int64_t n)
{
    double mx = 0.0;
    for (int64_t k = 0; k < n; k++)
        if (fabs(x[k]) > mx)
            mx = fabs(x[k]);
    if (!(mx > 0.0))
        return 1.0;
    /* Next power of two above the peak, times 1 + 2^-10: stored values stay inside [-1, 1) and
     * the scale is a short exact number in the sidecar. */
    int e;
    frexp(mx, &e);
    double s = ldexp(1.0, e);
    if (s <= mx * (1.0 + 1e-6))
        s *= 2.0;
    return s;
}

static int write_audio(const char *tmp, int flac, double fs, int64_t frames, int nch,
                       const float *const *ch, const double *scale, char *msg, size_t len)
{
    SF_INFO info;
    memset(&info, 0, sizeof info);
    info.samplerate = (int)fs;
    info.channels = nch;
    info.format = flac ? (SF_FORMAT_FLAC | SF_FORMAT_PCM_24) : (SF_FORMAT_WAV | SF_FORMAT_FLOAT);
    SNDFILE *sf = sf_open(tmp, SFM_WRITE, &info);
    if (!sf) {
        trace_msg(msg, len, "%s: %s", tmp, sf_strerror(NULL));
        return TORSIO_TRACE_ERR_IO;
    }
    sf_command(sf, SFC_SET_ADD_PEAK_CHUNK, NULL, SF_FALSE); /* it carries a time stamp */
    sf_command(sf, SFC_SET_CLIPPING, NULL, SF_TRUE);
    float *buf = malloc((size_t)CHUNK * (size_t)nch * sizeof *buf);
    if (!buf) {
        sf_close(sf);
        trace_msg(msg, len, "out of memory");
        return TORSIO_TRACE_ERR_NOMEM;
    }
    int rc = 0;
    for (int64_t k0 = 0; k0 < frames && !rc; k0 += CHUNK) {
        int64_t nk = frames - k0 < CHUNK ? frames - k0 : CHUNK;
        for (int64_t k = 0; k < nk; k++)
            for (int c = 0; c < nch; c++)
                buf[k * nch + c] = (float)(ch[c][k0 + k] / scale[c]);
        if (sf_writef_float(sf, buf, nk) != nk) {
            trace_msg(msg, len, "%s: write failed: %s", tmp, sf_strerror(sf));
            rc = TORSIO_TRACE_ERR_IO;
        }
    }
    free(buf);
    if (sf_close(sf) != 0 && !rc) {
        trace_msg(msg, len, "%s: close failed", tmp);
        rc = TORSIO_TRACE_ERR_IO;
    }
    return rc;
}

static cJSON *chan_array(const torsio_trace_chan *ch, int n, const double *scale)
{
    cJSON *arr = cJSON_CreateArray();
    for (int j = 0; j < n; j++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "name", ch[j].name);
        cJSON_AddStringToObject(o, "unit", ch[j].unit ? ch[j].unit : "");
        cJSON_AddNumberToObject(o, "scale", scale[j]);
        cJSON_AddItemToArray(arr, o);
    }
    return arr;
}

static char *sidecar_text(double fs, int64_t frames, const torsio_trace_chan *ch, int nsel,
                          const double *scale, int flac, const char *const *aux_names, int naux,
                          const cJSON *meta)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "format", TORSIO_TRACE_FORMAT);
    cJSON_AddStringToObject(root, "version", TORSIO_TRACE_VERSION);
    cJSON_AddNumberToObject(root, "sample_rate", fs);
    cJSON_AddNumberToObject(root, "frames", (double)frames);
    int nmain = flac && nsel > FLAC_MAX_CH ? FLAC_MAX_CH : nsel;
    cJSON_AddItemToObject(root, "channels", chan_array(ch, nmain, scale));
    if (naux > 0) {
        cJSON *ex = cJSON_AddArrayToObject(root, "extra_files");
        for (int f = 0; f < naux; f++) {
            int c0 = FLAC_MAX_CH * (f + 1);
            int nc = nsel - c0 < FLAC_MAX_CH ? nsel - c0 : FLAC_MAX_CH;
            cJSON *o = cJSON_CreateObject();
            cJSON_AddStringToObject(o, "file", aux_names[f]);
            cJSON_AddItemToObject(o, "channels", chan_array(ch + c0, nc, scale + c0));
            cJSON_AddItemToArray(ex, o);
        }
    }
    if (meta)
        for (const cJSON *m = meta->child; m; m = m->next)
            cJSON_AddItemToObject(root, m->string, cJSON_Duplicate(m, 1));
    char *out = cJSON_Print(root);
    cJSON_Delete(root);
    return out;
}

int torsio_trace_write(const char *path, double fs, int64_t frames, int nsel,
                       const torsio_trace_chan *chd, const float *const *data,
                       const char *meta_json, char *msg, size_t len)
{
    if (!path || !chd || !data || nsel < 1 || nsel > TORSIO_TRACE_MAX_CHANNELS || frames < 0 ||
        !(fs > 0.0)) {
        trace_msg(msg, len, "NULL or inconsistent argument");
        return TORSIO_TRACE_ERR_ARG;
    }
    int flac = trace_has_suffix(path, ".flac");
    if (!flac && !trace_has_suffix(path, ".wav")) {
        trace_msg(msg, len, "%s: output must end in .flac or .wav", path);
        return TORSIO_TRACE_ERR_FORMAT;
    }
    char side[4096];
    if (strlen(path) > 3900 || torsio_trace_sidecar_path(path, side, sizeof side) != 0) {
        trace_msg(msg, len, "%s: path too long", path);
        return TORSIO_TRACE_ERR_ARG;
    }
    cJSON *meta = NULL;
    if (meta_json) {
        meta = cJSON_Parse(meta_json);
        if (!cJSON_IsObject(meta)) {
            cJSON_Delete(meta);
            trace_msg(msg, len, "%s: the metadata is not a JSON object", path);
            return TORSIO_TRACE_ERR_JSON;
        }
    }
    double scale[TORSIO_TRACE_MAX_CHANNELS];
    for (int j = 0; j < nsel; j++)
        scale[j] = chd[j].scale > 0.0 ? chd[j].scale : scale_of(data[j], frames);

    /* Files: main, aux1.., sidecar. */
    int nfiles = flac ? (nsel + FLAC_MAX_CH - 1) / FLAC_MAX_CH : 1;
    char final[MAX_FILES + 1][4096], tmp[MAX_FILES + 1][4200];
    char auxbase[MAX_FILES][256];
    const char *auxp[MAX_FILES];
    snprintf(final[0], sizeof final[0], "%s", path);
    char stem[4096];
    snprintf(stem, sizeof stem, "%s", side);
    stem[strlen(stem) - 5] = '\0'; /* drop ".json" */
    for (int f = 1; f < nfiles; f++) {
        snprintf(final[f], sizeof final[f], "%s.aux%d.flac", stem, f);
        const char *b = strrchr(final[f], '/');
        snprintf(auxbase[f - 1], sizeof auxbase[f - 1], "%s", b ? b + 1 : final[f]);
        auxp[f - 1] = auxbase[f - 1];
    }
    snprintf(final[nfiles], sizeof final[nfiles], "%s", side);
    for (int f = 0; f <= nfiles; f++)
        tmp_of(final[f], tmp[f], sizeof tmp[f]);

    int rc = 0;
    for (int f = 0; f < nfiles && !rc; f++) {
        int c0 = f * FLAC_MAX_CH;
        int nc = flac ? (nsel - c0 < FLAC_MAX_CH ? nsel - c0 : FLAC_MAX_CH) : nsel;
        rc = write_audio(tmp[f], flac, fs, frames, nc, data + c0, scale + c0, msg, len);
    }
    if (!rc) {
        char *text = sidecar_text(fs, frames, chd, nsel, scale, flac, auxp, nfiles - 1, meta);
        FILE *fp = text ? fopen(tmp[nfiles], "wb") : NULL;
        if (!text || !fp) {
            trace_msg(msg, len, "%s: cannot write the sidecar", tmp[nfiles]);
            rc = TORSIO_TRACE_ERR_IO;
        } else {
            size_t tl = strlen(text);
            if (fwrite(text, 1, tl, fp) != tl || fputc('\n', fp) == EOF)
                rc = TORSIO_TRACE_ERR_IO;
            if (fclose(fp) != 0)
                rc = TORSIO_TRACE_ERR_IO;
            if (rc)
                trace_msg(msg, len, "%s: write failed", tmp[nfiles]);
        }
        free(text);
    }
    cJSON_Delete(meta);
    for (int f = 0; f <= nfiles && !rc; f++)
        if (rename(tmp[f], final[f]) != 0) {
            trace_msg(msg, len, "%s: cannot rename into place", final[f]);
            rc = TORSIO_TRACE_ERR_IO;
            for (int g = 0; g < f; g++)
                remove(final[g]);
        }
    if (rc)
        for (int f = 0; f <= nfiles; f++)
            remove(tmp[f]);
    return rc;
}

const char *torsio_trace_strerror(int code)
{
    switch (code) {
    case TORSIO_TRACE_OK: return "no error";
    case TORSIO_TRACE_ERR_IO: return "a file cannot be read, written or renamed";
    case TORSIO_TRACE_ERR_JSON: return "invalid JSON";
    case TORSIO_TRACE_ERR_ARG: return "NULL or inconsistent argument";
    case TORSIO_TRACE_ERR_NOMEM: return "out of memory";
    case TORSIO_TRACE_ERR_FORMAT: return "unsupported format or inconsistent trace files";
    }
    return "unknown error code";
}

/* ---- reading ------------------------------------------------------------------------------ */

void torsio_trace_free(torsio_trace *t)
{
    if (!t)
        return;
    if (t->data)
        for (int k = 0; k < t->n_channels; k++)
            free(t->data[k]);
    free(t->data);
    free(t->names);
    free(t->units);
    free(t->labels);
    free(t);
}

const float *torsio_trace_channel(const torsio_trace *t, const char *name)
{
    if (!t || !name)
        return NULL;
    for (int k = 0; k < t->n_channels; k++)
        if (strcmp(t->names[k], name) == 0)
            return t->data[k];
    return NULL;
}

static char *slurp(const char *path, size_t max)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    if (n < 0 || (size_t)n > max) {
        fclose(f);
        return NULL;
    }
    char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    fclose(f);
    if (b)
        b[n] = '\0';
    return b;
}

static double jnum(const cJSON *o, const char *k)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsNumber(it) ? it->valuedouble : NAN;
}

/* Read one audio file's channels (described by arr) into t at index base. */
static int read_audio(const char *path, const cJSON *arr, torsio_trace *t, int base, char *msg,
                      size_t len)
{
    SF_INFO info;
    memset(&info, 0, sizeof info);
    SNDFILE *sf = sf_open(path, SFM_READ, &info);
    if (!sf) {
        trace_msg(msg, len, "%s: %s", path, sf_strerror(NULL));
        return TORSIO_TRACE_ERR_IO;
    }
    int nc = cJSON_GetArraySize(arr);
    if (info.channels != nc || (t->frames >= 0 && info.frames != t->frames)) {
        sf_close(sf);
        trace_msg(msg, len, "%s: %d channels x %lld frames, the sidecar says %d x %lld", path,
                  info.channels, (long long)info.frames, nc, (long long)t->frames);
        return TORSIO_TRACE_ERR_FORMAT;
    }
    double sc[TORSIO_TRACE_MAX_CHANNELS];
    int j = 0;
    for (const cJSON *c = arr->child; c; c = c->next, j++) {
        const cJSON *nm = cJSON_GetObjectItemCaseSensitive(c, "name");
        const cJSON *un = cJSON_GetObjectItemCaseSensitive(c, "unit");
        sc[j] = jnum(c, "scale");
        if (!cJSON_IsString(nm) || !isfinite(sc[j])) {
            sf_close(sf);
            trace_msg(msg, len, "sidecar: channel %d lacks name or scale", base + j);
            return TORSIO_TRACE_ERR_FORMAT;
        }
        snprintf(t->names[base + j], sizeof t->names[0], "%s", nm->valuestring);
        snprintf(t->units[base + j], sizeof t->units[0], "%s",
                 cJSON_IsString(un) ? un->valuestring : "");
        t->data[base + j] = malloc((size_t)t->frames * sizeof(float) + 1);
        if (!t->data[base + j]) {
            sf_close(sf);
            trace_msg(msg, len, "out of memory");
            return TORSIO_TRACE_ERR_NOMEM;
        }
    }
    float *buf = malloc((size_t)CHUNK * (size_t)nc * sizeof *buf);
    int rc = buf ? 0 : TORSIO_TRACE_ERR_NOMEM;
    for (int64_t k0 = 0; k0 < t->frames && !rc; k0 += CHUNK) {
        int64_t nk = t->frames - k0 < CHUNK ? t->frames - k0 : CHUNK;
        if (sf_readf_float(sf, buf, nk) != nk) {
            trace_msg(msg, len, "%s: short read", path);
            rc = TORSIO_TRACE_ERR_IO;
            break;
        }
        for (int64_t k = 0; k < nk; k++)
            for (int c = 0; c < nc; c++)
                t->data[base + c][k0 + k] = (float)(buf[k * nc + c] * sc[c]);
    }
    free(buf);
    sf_close(sf);
    return rc;
}

int torsio_trace_read(const char *path, torsio_trace **out, char *msg, size_t len)
{
    if (!path || !out) {
        trace_msg(msg, len, "NULL argument");
        return TORSIO_TRACE_ERR_ARG;
    }
    *out = NULL;
    char side[4096];
    if (torsio_trace_sidecar_path(path, side, sizeof side) != 0) {
        trace_msg(msg, len, "%s: path too long", path);
        return TORSIO_TRACE_ERR_ARG;
    }
    char *text = slurp(side, 256u << 20);
    if (!text) {
        trace_msg(msg, len, "%s: cannot read the sidecar", side);
        return TORSIO_TRACE_ERR_IO;
    }
    cJSON *root = cJSON_Parse(text);
    free(text);
    if (!root) {
        trace_msg(msg, len, "%s: malformed JSON", side);
        return TORSIO_TRACE_ERR_JSON;
    }
    int rc = 0;
    torsio_trace *t = calloc(1, sizeof *t);
    const cJSON *chs = cJSON_GetObjectItemCaseSensitive(root, "channels");
    const cJSON *ex = cJSON_GetObjectItemCaseSensitive(root, "extra_files");
    const cJSON *fmt = cJSON_GetObjectItemCaseSensitive(root, "format");
    if (!t) {
        rc = TORSIO_TRACE_ERR_NOMEM;
        goto done;
    }
    if (!cJSON_IsString(fmt) || strcmp(fmt->valuestring, "torsio-trace") != 0 ||
        !cJSON_IsArray(chs)) {
        trace_msg(msg, len, "%s: not a torsio trace sidecar", side);
        rc = TORSIO_TRACE_ERR_FORMAT;
        goto done;
    }
    t->fs = jnum(root, "sample_rate");
    double fr = jnum(root, "frames");
    if (!(t->fs > 0.0) || !(fr >= 1.0)) {
        trace_msg(msg, len, "%s: bad sample_rate or frames", side);
        rc = TORSIO_TRACE_ERR_FORMAT;
        goto done;
    }
    t->frames = (int64_t)fr;
    int total = cJSON_GetArraySize(chs);
    if (cJSON_IsArray(ex))
        for (const cJSON *e = ex->child; e; e = e->next)
            total += cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(e, "channels"));
    if (total < 1 || total > TORSIO_TRACE_MAX_CHANNELS) {
        trace_msg(msg, len, "%s: %d channels", side, total);
        rc = TORSIO_TRACE_ERR_FORMAT;
        goto done;
    }
    t->names = calloc((size_t)total, sizeof *t->names);
    t->units = calloc((size_t)total, sizeof *t->units);
    t->data = calloc((size_t)total, sizeof *t->data);
    if (!t->names || !t->units || !t->data) {
        rc = TORSIO_TRACE_ERR_NOMEM;
        goto done;
    }
    t->n_channels = total;
    rc = read_audio(path, chs, t, 0, msg, len);
    int base = cJSON_GetArraySize(chs);
    if (!rc && cJSON_IsArray(ex)) {
        const char *slash = strrchr(path, '/');
        size_t dir = slash ? (size_t)(slash - path + 1) : 0;
        for (const cJSON *e = ex->child; e && !rc; e = e->next) {
            const cJSON *f = cJSON_GetObjectItemCaseSensitive(e, "file");
            const cJSON *c = cJSON_GetObjectItemCaseSensitive(e, "channels");
            if (!cJSON_IsString(f) || !cJSON_IsArray(c) || strchr(f->valuestring, '/')) {
                trace_msg(msg, len, "%s: bad extra_files entry", side);
                rc = TORSIO_TRACE_ERR_FORMAT;
                break;
            }
            char p[4400];
            snprintf(p, sizeof p, "%.*s%s", (int)dir, path, f->valuestring);
            rc = read_audio(p, c, t, base, msg, len);
            base += cJSON_GetArraySize(c);
        }
    }
    if (rc)
        goto done;
    const cJSON *labels = cJSON_GetObjectItemCaseSensitive(root, "labels");
    int nl = cJSON_IsArray(labels) ? cJSON_GetArraySize(labels) : 0;
    if (nl > 0) {
        t->labels = calloc((size_t)nl, sizeof *t->labels);
        if (!t->labels) {
            rc = TORSIO_TRACE_ERR_NOMEM;
            goto done;
        }
        for (const cJSON *l = labels->child; l; l = l->next) {
            const cJSON *k = cJSON_GetObjectItemCaseSensitive(l, "kind");
            torsio_trace_label *o = &t->labels[t->n_labels++];
            o->kind = cJSON_IsString(k) && strcmp(k->valuestring, "slip") == 0
                          ? TORSIO_LABEL_SLIP
                          : TORSIO_LABEL_TORSION;
            o->start = jnum(l, "start");
            o->end = jnum(l, "end");
            o->start_sample = (int64_t)jnum(l, "start_sample");
            o->end_sample = (int64_t)jnum(l, "end_sample");
        }
    }
    const cJSON *as = cJSON_GetObjectItemCaseSensitive(root, "antislip");
    t->antislip_detect_time = as ? jnum(as, "detect_time") : NAN;
    const cJSON *tr = cJSON_GetObjectItemCaseSensitive(root, "truth");
    t->peak_slip_velocity = tr ? jnum(tr, "peak_slip_velocity") : NAN;
    t->mode_freq = tr ? jnum(tr, "mode_freq") : NAN;
    t->peak_axle_amp = tr ? jnum(tr, "peak_axle_amp") : NAN;
    t->level_after = NAN;
    const cJSON *sc = cJSON_GetObjectItemCaseSensitive(root, "scenario");
    const cJSON *ad = sc ? cJSON_GetObjectItemCaseSensitive(sc, "adhesion") : NULL;
    const cJSON *left = ad ? cJSON_GetObjectItemCaseSensitive(ad, "left") : NULL;
    if (cJSON_IsArray(left) && cJSON_GetArraySize(left) > 0) {
        const cJSON *lastp = cJSON_GetArrayItem(left, cJSON_GetArraySize(left) - 1);
        const cJSON *lv = cJSON_GetArrayItem(lastp, 1);
        if (cJSON_IsNumber(lv))
            t->level_after = lv->valuedouble;
    }
done:
    cJSON_Delete(root);
    if (rc) {
        torsio_trace_free(t);
        return rc;
    }
    *out = t;
    return 0;
}
