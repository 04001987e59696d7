/* Reading traces (torsio/trace.h, docs/formats.md): the sidecar JSON (strict cJSON) with
 * channels, units, scales and the writer's metadata, and the audio files it lists through
 * libsndfile, back in physical units; sidecar names (current "<file>.json" and the legacy
 * "<stem>.json"); messages for audio files libsndfile cannot open (the WAV header's rate, which
 * libsndfile reports only as an incomplete SF_INFO). Writing is in write.c. */
#define _POSIX_C_SOURCE 200809L
#include "trace_internal.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <sndfile.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#define TRACE_MAX_INDEX 9007199254740992.0 /* 2^53: frames and sample indices read from JSON */

#define CHUNK 4096

int torsio_trace_sidecar_path(const char *path, char *out, size_t len)
{
    if (!path || !out || strlen(path) + 6 > len)
        return -1;
    snprintf(out, len, "%s.json", path);
    return 0;
}

int trace_legacy_sidecar_path(const char *path, char *out, size_t len)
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

int torsio_trace_find_sidecar(const char *path, char *out, size_t len)
{
    struct stat st;
    if (!path || !out)
        return -1;
    if (torsio_trace_sidecar_path(path, out, len) == 0 && stat(out, &st) == 0)
        return 0;
    if (trace_legacy_sidecar_path(path, out, len) == 0 && strcmp(out, path) != 0 &&
        stat(out, &st) == 0)
        return 0;
    return torsio_trace_sidecar_path(path, out, len) == 0 ? 1 : -1;
}

cJSON *trace_parse_json(const char *text, size_t len, const char *what, char *msg, size_t msg_len)
{
    char jm[400];
    cJSON *root = torsio_json_strict_parse(text, len, jm, sizeof jm);
    if (!root)
        trace_msg(msg, msg_len, "%s%s%s", what ? what : "", what ? ": " : "", jm);
    return root;
}

cJSON *trace_load_json(const char *path, const char *what, int *err, char *msg, size_t msg_len)
{
    size_t n = 0;
    char jm[600];
    int dummy;
    if (!err)
        err = &dummy;
    *err = TORSIO_TRACE_ERR_IO;
    char *text = torsio_json_strict_read_file(path, TRACE_SIDECAR_MAX, &n, jm, sizeof jm);
    if (!text) {
        trace_msg(msg, msg_len, "%s%s%s", what ? what : "", what ? " " : "", jm);
        return NULL;
    }
    cJSON *root = torsio_json_strict_parse(text, n, jm, sizeof jm);
    free(text);
    *err = root ? 0 : TORSIO_TRACE_ERR_JSON;
    if (!root)
        trace_msg(msg, msg_len, "%s%s%s: %s", what ? what : "", what ? " " : "", path, jm);
    return root;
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
        trace_snd_open_error(path, msg, len);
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
        if (!cJSON_IsString(nm) || !nm->valuestring[0] || strlen(nm->valuestring) > 31 ||
            !(sc[j] > 0.0 && sc[j] <= TORSIO_TRACE_MAX_SCALE)) {
            sf_close(sf);
            if (!cJSON_IsString(nm) || !nm->valuestring[0] || strlen(nm->valuestring) > 31)
                trace_msg(msg, len, "sidecar: channel %d: \"name\" missing or not 1..31 bytes",
                          base + j);
            else
                trace_msg(msg, len, "sidecar: channel %s: \"scale\" %g is not in (0, %g]",
                          nm->valuestring, sc[j], TORSIO_TRACE_MAX_SCALE);
            return TORSIO_TRACE_ERR_FORMAT;
        }
        for (int i = 0; i < base + j; i++)
            if (strcmp(t->names[i], nm->valuestring) == 0) {
                sf_close(sf);
                trace_msg(msg, len,
                          "%s: sidecar: channel name \"%s\" appears twice (channels %d and %d)",
                          path, nm->valuestring, i, base + j);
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
    if (torsio_trace_find_sidecar(path, side, sizeof side) < 0) {
        trace_msg(msg, len, "%s: path too long", path);
        return TORSIO_TRACE_ERR_ARG;
    }
    int jerr;
    cJSON *root = trace_load_json(side, "sidecar", &jerr, msg, len);
    if (!root)
        return jerr;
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
    /* Integers held exactly by a double only: anything else would be cast out of range. */
    if (!(t->fs > 0.0) || !isfinite(t->fs) || !(fr >= 1.0 && fr <= TRACE_MAX_INDEX) ||
        fr != floor(fr)) {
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
            double s0 = jnum(l, "start_sample"), s1 = jnum(l, "end_sample");
            if (!(s0 >= 0.0 && s0 <= TRACE_MAX_INDEX && s1 >= s0 && s1 <= TRACE_MAX_INDEX) ||
                s0 != floor(s0) || s1 != floor(s1)) {
                trace_msg(msg, len, "%s: label %d: start_sample/end_sample are not sample indices",
                          side, t->n_labels);
                rc = TORSIO_TRACE_ERR_FORMAT;
                goto done;
            }
            o->start_sample = (int64_t)s0;
            o->end_sample = (int64_t)s1;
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

/* Little-endian 32-bit field at p. */
static uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

void trace_snd_open_error(const char *path, char *msg, size_t len)
{
    const char *why = sf_strerror(NULL); /* before anything else resets it */
    char lib[256];
    snprintf(lib, sizeof lib, "%s", why ? why : "unknown");
    struct stat st;
    if (stat(path, &st) != 0) {
        trace_msg(msg, len, "%s: %s", path, strerror(errno));
        return;
    }
    if (S_ISDIR(st.st_mode)) {
        trace_msg(msg, len, "%s is a directory, not an audio file", path);
        return;
    }
    /* libsndfile refuses a WAV whose header has rate 0 or beyond INT_MAX with "SF_INFO struct
     * incomplete" or a generic message: read the fmt chunk to say which field is wrong. */
    FILE *f = fopen(path, "rb");
    unsigned char h[12], ck[8], fmt[16];
    if (f && fread(h, 1, 12, f) == 12 && memcmp(h, "RIFF", 4) == 0 &&
        memcmp(h + 8, "WAVE", 4) == 0) {
        for (int guard = 0; guard < 64 && fread(ck, 1, 8, f) == 8; guard++) {
            uint32_t sz = le32(ck + 4);
            if (memcmp(ck, "fmt ", 4) == 0) {
                if (sz < 16 || fread(fmt, 1, 16, f) != 16)
                    break;
                unsigned ch = (unsigned)fmt[2] | (unsigned)fmt[3] << 8;
                uint32_t rate = le32(fmt + 4);
                fclose(f);
                if (rate == 0 || rate > 2147483647u)
                    trace_msg(msg, len,
                              "%s: the WAV header gives a sample rate of %lu Hz (it must be 1 to "
                              "2147483647 Hz)",
                              path, (unsigned long)rate);
                else if (ch == 0)
                    trace_msg(msg, len, "%s: the WAV header gives 0 channels", path);
                else
                    trace_msg(msg, len, "%s: not a readable audio file (libsndfile: %s)", path,
                              lib);
                return;
            }
            if (fseek(f, (long)sz + (long)(sz & 1u), SEEK_CUR) != 0)
                break;
        }
    }
    if (f)
        fclose(f);
    trace_msg(msg, len, "%s: not a readable audio file (libsndfile: %s)", path, lib);
}
