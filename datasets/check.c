/* Dataset verification and merging (docs/datasets.md, "Verify, merge, stats"). Verify re-hashes
 * every file, reads each sidecar and the audio headers (libsndfile) and checks them against each
 * other and against the manifest's label summary, and looks for stray or temporary files. Merge
 * joins the manifests of shards of one spec, copies their files while hashing the bytes it copies,
 * and renders the manifest with the generator's own renderer, so the result equals a one-machine
 * run byte for byte. */
#define _POSIX_C_SOURCE 200809L
#include "ds_internal.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <nettle/sha2.h>
#include <sndfile.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

typedef struct problems {
    FILE *f;
    int64_t n;
} problems;

static void problem(problems *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void problem(problems *p, const char *fmt, ...)
{
    p->n++;
    if (!p->f)
        return;
    va_list ap;
    va_start(ap, fmt);
    vfprintf(p->f, fmt, ap);
    va_end(ap);
    fputc('\n', p->f);
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static double num(const cJSON *o, const char *k)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsNumber(it) ? it->valuedouble : NAN;
}

static const char *str(const cJSON *o, const char *k)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsString(it) ? it->valuestring : NULL;
}

/* Check one ok entry's sidecar, audio and labels. */
static void check_trace(const char *dir, const cJSON *e, const char *name, problems *p)
{
    const cJSON *files = cJSON_GetObjectItemCaseSensitive(e, "files");
    int nf = cJSON_GetArraySize(files);
    const cJSON *last = cJSON_GetArrayItem(files, nf - 1);
    const char *side = last ? str(last, "path") : NULL;
    if (!side || strlen(side) < 5 || strcmp(side + strlen(side) - 5, ".json") != 0) {
        problem(p, "%s: the last file is not a sidecar .json", name);
        return;
    }
    char path[4400], *text = NULL;
    snprintf(path, sizeof path, "%.4000s/%s", dir, side);
    if (ds_read_text(path, &text, NULL) != 0)
        return; /* reported by the checksum pass */
    cJSON *sc = cJSON_Parse(text);
    free(text);
    if (!sc) {
        problem(p, "%s: malformed sidecar JSON", path);
        return;
    }
    double fs = num(sc, "sample_rate"), frames = num(sc, "frames");
    if (fs != num(e, "sample_rate") || frames != num(e, "frames"))
        problem(p, "%s: sample_rate/frames %g/%g, manifest says %g/%g", path, fs, frames,
                num(e, "sample_rate"), num(e, "frames"));
    /* audio files: frames, rate and channel count as the sidecar says */
    int k = 0;
    for (const cJSON *f = files->child; f && k < nf - 1; f = f->next, k++) {
        const char *rel = str(f, "path");
        if (!rel)
            continue;
        const cJSON *chans = NULL;
        if (k == 0)
            chans = cJSON_GetObjectItemCaseSensitive(sc, "channels");
        else {
            const cJSON *x =
                cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(sc, "extra_files"), k - 1);
            const char *fn = x ? str(x, "file") : NULL;
            const char *base = strrchr(rel, '/');
            base = base ? base + 1 : rel;
            if (!fn || strcmp(fn, base) != 0)
                problem(p, "%s: extra file %d is '%s' in the sidecar, '%s' in the manifest", path,
                        k, fn ? fn : "(none)", base);
            chans = x ? cJSON_GetObjectItemCaseSensitive(x, "channels") : NULL;
        }
        snprintf(path, sizeof path, "%.4000s/%s", dir, rel);
        SF_INFO info;
        memset(&info, 0, sizeof info);
        SNDFILE *sf = sf_open(path, SFM_READ, &info);
        if (!sf) {
            problem(p, "%s: not readable audio: %s", path, sf_strerror(NULL));
            continue;
        }
        sf_close(sf);
        if ((double)info.frames != frames || (double)info.samplerate != fs ||
            info.channels != cJSON_GetArraySize(chans))
            problem(p, "%s: %lld frames, %d Hz, %d channels; the sidecar says %g, %g, %d", path,
                    (long long)info.frames, info.samplerate, info.channels, frames, fs,
                    cJSON_GetArraySize(chans));
    }
    /* labels */
    const cJSON *labels = cJSON_GetObjectItemCaseSensitive(sc, "labels");
    const cJSON *sum = cJSON_GetObjectItemCaseSensitive(e, "labels");
    int n[2] = {0, 0};
    double sec[2] = {0, 0};
    if (!cJSON_IsArray(labels))
        problem(p, "%s: sidecar has no labels array", name);
    for (const cJSON *l = labels ? labels->child : NULL; l; l = l->next) {
        const char *kind = str(l, "kind");
        double s0 = num(l, "start_sample"), s1 = num(l, "end_sample");
        double t0 = num(l, "start"), t1 = num(l, "end");
        int kk = kind && strcmp(kind, "torsion") == 0 ? 1 : 0;
        if (!kind || (strcmp(kind, "slip") != 0 && strcmp(kind, "torsion") != 0))
            problem(p, "%s: label of unknown kind", name);
        if (!(s0 >= 0 && s0 < s1 && s1 <= frames) || !(t0 <= t1) || fabs(t0 - s0 / fs) > 1.0 / fs ||
            fabs(t1 - s1 / fs) > 1.0 / fs)
            problem(p,
                    "%s: label %s [%g, %g] s, samples [%g, %g) outside the recording of %g "
                    "frames or inconsistent",
                    name, kind ? kind : "?", t0, t1, s0, s1, frames);
        n[kk]++;
        sec[kk] += (s1 - s0) / fs;
    }
    if (num(sum, "slip") != n[0] || num(sum, "torsion") != n[1] ||
        fabs(num(sum, "slip_s") - sec[0]) > 1e-9 || fabs(num(sum, "torsion_s") - sec[1]) > 1e-9)
        problem(p, "%s: label summary (%g slip, %g torsion) differs from the sidecar (%d, %d)",
                name, num(sum, "slip"), num(sum, "torsion"), n[0], n[1]);
    cJSON_Delete(sc);
}

int torsio_ds_verify(const char *dir, FILE *report, int64_t *n_checked, char *msg, size_t msg_len)
{
    problems P = {report, 0};
    cJSON *m = ds_manifest_load(dir, msg, msg_len);
    if (!m)
        return TORSIO_DS_ERR_MANIFEST;
    char path[4400], *spec = NULL, hex[65];
    size_t slen = 0;
    snprintf(path, sizeof path, "%.4000s/spec.json", dir);
    if (ds_read_text(path, &spec, &slen) != 0)
        problem(&P, "%s: %s", path, strerror(errno));
    else {
        ds_sha256_mem(spec, slen, hex);
        const char *want = str(m, "spec_sha256");
        if (!want || strcmp(want, hex) != 0)
            problem(&P, "%s: SHA-256 %s, the manifest says %s", path, hex, want ? want : "none");
        free(spec);
    }
    const cJSON *tr = cJSON_GetObjectItemCaseSensitive(m, "traces");
    double count = num(m, "count");
    const char *shard = str(m, "shard");
    int sk = 1, sn = 1;
    if (shard && (sscanf(shard, "%d/%d", &sk, &sn) != 2 || sk < 1 || sk > sn))
        problem(&P, "manifest: bad shard '%s'", shard);
    /* expected indices: every one (or the shard's), ascending */
    int64_t expect = sk - 1, checked = 0, failed = 0;
    size_t nlisted = 0, cap = 256;
    char **listed = malloc(cap * sizeof *listed);
    if (!listed) {
        cJSON_Delete(m);
        ds_msg(msg, msg_len, "out of memory");
        return TORSIO_DS_ERR_NOMEM;
    }
    for (const cJSON *e = tr->child; e; e = e->next) {
        double ix = num(e, "index");
        const char *st = str(e, "status"), *sc = str(e, "scenario");
        char name[160];
        snprintf(name, sizeof name, "trace %g (%s)", ix, sc ? sc : "?");
        if (ix != (double)expect)
            problem(&P, "%s: expected index %lld here (sorted, none missing)", name,
                    (long long)expect);
        expect = (int64_t)ix + sn;
        if (!st || strcmp(st, "pending") == 0) {
            problem(&P, "%s: pending (the run did not finish: run generate again)", name);
            continue;
        }
        if (strcmp(st, "failed") == 0) {
            failed++;
            continue;
        }
        if (strcmp(st, "ok") != 0) {
            problem(&P, "%s: unknown status '%s'", name, st);
            continue;
        }
        const cJSON *files = cJSON_GetObjectItemCaseSensitive(e, "files");
        if (!cJSON_IsArray(files) || cJSON_GetArraySize(files) < 2) {
            problem(&P, "%s: no files", name);
            continue;
        }
        int bad = 0;
        for (const cJSON *f = files->child; f; f = f->next) {
            const char *rel = str(f, "path"), *h = str(f, "sha256");
            double b = num(f, "bytes");
            if (!rel || !h) {
                problem(&P, "%s: file entry without path or sha256", name);
                bad = 1;
                continue;
            }
            if (nlisted == cap) {
                char **nl = realloc(listed, 2 * cap * sizeof *nl);
                if (!nl)
                    break;
                listed = nl;
                cap *= 2;
            }
            listed[nlisted++] = (char *)rel;
            int64_t bytes = 0;
            snprintf(path, sizeof path, "%.4000s/%s", dir, rel);
            if (torsio_ds_sha256_file(path, hex, &bytes) != 0) {
                problem(&P, "%s: %s", path, strerror(errno));
                bad = 1;
            } else if (bytes != (int64_t)b || strcmp(hex, h) != 0) {
                problem(&P, "%s: %lld bytes, SHA-256 %s; the manifest says %g bytes, %s", path,
                        (long long)bytes, hex, b, h);
                bad = 1;
            }
        }
        if (!bad)
            check_trace(dir, e, name, &P);
        checked++;
    }
    if (expect < (int64_t)count)
        problem(&P, "manifest: ends before index %lld of %g", (long long)expect, count);
    /* stray files: everything in the split folders must be listed */
    qsort(listed, nlisted, sizeof *listed, cmp_str);
    DIR *top = opendir(dir);
    struct dirent *de;
    while (top && (de = readdir(top)) != NULL) {
        if (de->d_name[0] == '.')
            continue;
        if (ds_is_temp_name(de->d_name)) {
            problem(&P, "%s/%s: temporary file left behind", dir, de->d_name);
            continue;
        }
        snprintf(path, sizeof path, "%.4000s/%s", dir, de->d_name);
        struct stat st;
        if (stat(path, &st) != 0 || !S_ISDIR(st.st_mode))
            continue;
        DIR *sub = opendir(path);
        struct dirent *fe;
        while (sub && (fe = readdir(sub)) != NULL) {
            if (strcmp(fe->d_name, ".") == 0 || strcmp(fe->d_name, "..") == 0)
                continue;
            char rel[600];
            snprintf(rel, sizeof rel, "%.255s/%.255s", de->d_name, fe->d_name);
            const char *key = rel;
            if (!bsearch(&key, listed, nlisted, sizeof *listed, cmp_str))
                problem(&P, "%s/%s: %s", dir, rel,
                        ds_is_temp_name(fe->d_name) ? "temporary file left behind"
                                                    : "stray file (not in the manifest)");
        }
        if (sub)
            closedir(sub);
    }
    if (top)
        closedir(top);
    free(listed);
    cJSON_Delete(m);
    if (n_checked)
        *n_checked = checked;
    if (P.n > 0) {
        ds_msg(msg, msg_len, "%lld problem%s in %s", (long long)P.n, P.n == 1 ? "" : "s", dir);
        return TORSIO_DS_ERR_VERIFY;
    }
    ds_msg(msg, msg_len, "%lld traces verified, %lld recorded as failed", (long long)checked,
           (long long)failed);
    return 0;
}

/* ---- merge ------------------------------------------------------------------------------ */

/* Copy src to dst (through a temporary), hashing the bytes copied; 0 if they match want. */
static int copy_checked(const char *src, const char *dst, const char *want, char *msg, size_t len)
{
    FILE *in = fopen(src, "rb");
    if (!in) {
        ds_msg(msg, len, "%s: %s", src, strerror(errno));
        return -1;
    }
    char tmp[4400];
    snprintf(tmp, sizeof tmp, "%.4300s.tmp.%ld", dst, (long)getpid());
    FILE *out = fopen(tmp, "wb");
    if (!out) {
        ds_msg(msg, len, "%s: %s", tmp, strerror(errno));
        fclose(in);
        return -1;
    }
    struct sha256_ctx c;
    sha256_init(&c);
    unsigned char buf[1 << 16];
    size_t n;
    int bad = 0;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0) {
        sha256_update(&c, n, buf);
        if (fwrite(buf, 1, n, out) != n)
            bad = 1;
    }
    bad |= ferror(in);
    fclose(in);
    if (fclose(out) != 0)
        bad = 1;
    uint8_t d[SHA256_DIGEST_SIZE];
    sha256_digest(&c, sizeof d, d);
    char hex[65];
    for (int k = 0; k < SHA256_DIGEST_SIZE; k++)
        snprintf(hex + 2 * k, 3, "%02x", d[k]);
    if (bad) {
        ds_msg(msg, len, "%s: copy failed", dst);
        unlink(tmp);
        return -1;
    }
    if (strcmp(hex, want) != 0) {
        ds_msg(msg, len, "%s: SHA-256 %s, its manifest says %s", src, hex, want);
        unlink(tmp);
        return -1;
    }
    if (rename(tmp, dst) != 0) {
        ds_msg(msg, len, "%s: %s", dst, strerror(errno));
        unlink(tmp);
        return -1;
    }
    return 0;
}

int torsio_ds_merge(const char *out, const char *const *dirs, int n_dirs, char *msg, size_t msg_len)
{
    if (!out || !dirs || n_dirs < 1) {
        ds_msg(msg, msg_len, "merge needs an output and at least one directory");
        return TORSIO_DS_ERR_ARG;
    }
    int rc = TORSIO_DS_ERR_MERGE;
    cJSON **man = calloc((size_t)n_dirs, sizeof *man);
    cJSON **entry = NULL;
    int *from = NULL;
    char *spec = NULL, path[4400];
    size_t slen = 0;
    if (!man) {
        ds_msg(msg, msg_len, "out of memory");
        return TORSIO_DS_ERR_NOMEM;
    }
    snprintf(path, sizeof path, "%.4000s/manifest.json", out);
    if (access(path, F_OK) == 0) {
        ds_msg(msg, msg_len, "%s already holds a dataset (%s)", out, path);
        rc = TORSIO_DS_ERR_ARG;
        goto done;
    }
    const char *sha = NULL, *name = NULL;
    double count = -1;
    for (int k = 0; k < n_dirs; k++) {
        if (!(man[k] = ds_manifest_load(dirs[k], msg, msg_len))) {
            rc = TORSIO_DS_ERR_MANIFEST;
            goto done;
        }
        const char *s2 = str(man[k], "spec_sha256"), *n2 = str(man[k], "name");
        double c2 = num(man[k], "count");
        if (!s2 || !n2 || !(c2 >= 0)) {
            ds_msg(msg, msg_len, "%s/manifest.json: no spec_sha256, name or count", dirs[k]);
            rc = TORSIO_DS_ERR_MANIFEST;
            goto done;
        }
        if (k == 0) {
            sha = s2;
            name = n2;
            count = c2;
        } else if (strcmp(s2, sha) != 0 || c2 != count) {
            ds_msg(msg, msg_len, "%s is from another spec than %s (spec_sha256 differs)", dirs[k],
                   dirs[0]);
            goto done;
        }
    }
    snprintf(path, sizeof path, "%.4000s/spec.json", dirs[0]);
    char hex[65];
    if (ds_read_text(path, &spec, &slen) != 0) {
        ds_msg(msg, msg_len, "%s: %s", path, strerror(errno));
        rc = TORSIO_DS_ERR_IO;
        goto done;
    }
    ds_sha256_mem(spec, slen, hex);
    if (strcmp(hex, sha) != 0) {
        ds_msg(msg, msg_len, "%s does not match its manifest's spec_sha256", path);
        goto done;
    }
    int64_t n = (int64_t)count;
    entry = calloc((size_t)(n > 0 ? n : 1), sizeof *entry);
    from = calloc((size_t)(n > 0 ? n : 1), sizeof *from);
    if (!entry || !from) {
        ds_msg(msg, msg_len, "out of memory");
        rc = TORSIO_DS_ERR_NOMEM;
        goto done;
    }
    for (int k = 0; k < n_dirs; k++) {
        const cJSON *tr = cJSON_GetObjectItemCaseSensitive(man[k], "traces");
        for (cJSON *e = tr->child; e; e = e->next) {
            double ix = num(e, "index");
            const char *st = str(e, "status");
            if (!(ix >= 0 && ix < (double)n) || ix != floor(ix)) {
                ds_msg(msg, msg_len, "%s: index %g out of range", dirs[k], ix);
                goto done;
            }
            int64_t i = (int64_t)ix;
            if (entry[i]) {
                ds_msg(msg, msg_len, "index %lld is in both %s and %s", (long long)i, dirs[from[i]],
                       dirs[k]);
                goto done;
            }
            if (!st || strcmp(st, "pending") == 0) {
                ds_msg(msg, msg_len, "%s: index %lld is pending (finish that shard first)", dirs[k],
                       (long long)i);
                goto done;
            }
            entry[i] = e;
            from[i] = k;
        }
    }
    for (int64_t i = 0; i < n; i++)
        if (!entry[i]) {
            ds_msg(msg, msg_len, "index %lld is in none of the %d directories (a shard missing?)",
                   (long long)i, n_dirs);
            goto done;
        }
    if (mkdir(out, 0755) != 0 && errno != EEXIST) {
        ds_msg(msg, msg_len, "%s: %s", out, strerror(errno));
        rc = TORSIO_DS_ERR_IO;
        goto done;
    }
    rc = TORSIO_DS_ERR_IO;
    for (int64_t i = 0; i < n; i++) {
        const cJSON *files = cJSON_GetObjectItemCaseSensitive(entry[i], "files");
        for (const cJSON *f = files ? files->child : NULL; f; f = f->next) {
            const char *rel = str(f, "path"), *h = str(f, "sha256");
            if (!rel || !h || strstr(rel, "..")) {
                ds_msg(msg, msg_len, "%s: index %lld has a bad file entry", dirs[from[i]],
                       (long long)i);
                rc = TORSIO_DS_ERR_MANIFEST;
                goto done;
            }
            char dst[4400], src[4400], sub[4400];
            snprintf(dst, sizeof dst, "%.4000s/%s", out, rel);
            snprintf(src, sizeof src, "%.4000s/%s", dirs[from[i]], rel);
            snprintf(sub, sizeof sub, "%s", dst);
            char *slash = strrchr(sub, '/');
            if (slash) {
                *slash = '\0';
                if (mkdir(sub, 0755) != 0 && errno != EEXIST) {
                    ds_msg(msg, msg_len, "%s: %s", sub, strerror(errno));
                    goto done;
                }
            }
            if (copy_checked(src, dst, h, msg, msg_len) != 0)
                goto done;
        }
    }
    snprintf(path, sizeof path, "%.4000s/spec.json", out);
    if (ds_write_atomic(path, spec, slen) != 0) {
        ds_msg(msg, msg_len, "%s: %s", path, strerror(errno));
        goto done;
    }
    char *text = ds_manifest_render(name, sha, n, 1, 1, entry, n);
    snprintf(path, sizeof path, "%.4000s/manifest.json", out);
    if (!text || ds_write_atomic(path, text, strlen(text)) != 0) {
        ds_msg(msg, msg_len, "%s: %s", path, text ? strerror(errno) : "out of memory");
        free(text);
        goto done;
    }
    free(text);
    int64_t failed = 0;
    for (int64_t i = 0; i < n; i++) {
        const char *st = str(entry[i], "status");
        failed += st && strcmp(st, "ok") != 0;
    }
    ds_msg(msg, msg_len, "%lld traces from %d directories (%lld recorded as failed)", (long long)n,
           n_dirs, (long long)failed);
    rc = 0;
done:
    free(spec);
    free(entry);
    free(from);
    for (int k = 0; k < n_dirs; k++)
        cJSON_Delete(man[k]);
    free(man);
    return rc;
}
