/* Dataset generation (docs/datasets.md, "Generation"): the items of one shard run in a pool of
 * POSIX threads (the simulator is reentrant) that take the next index from one queue (longest
 * simulation first) as each finishes a trace, so every thread is busy until the queue is empty;
 * each trace is written by the simulator's writer, which puts every file under a temporary name
 * and renames it, and only then does its manifest entry become "ok" with the files' SHA-256. The
 * manifest is rewritten whole to a temporary name and renamed (while running by the main thread,
 * outside the lock the workers take, at most every half second, or every 20 times the last
 * rewrite's cost if that is longer; and at the end), so a killed run leaves either the old or the
 * new manifest; a rerun keeps the traces whose checksums match and makes the rest again. Entries
 * are rendered from the item and the result only, sorted by index, so the manifest does not
 * depend on thread count, timing or host. */
#define _POSIX_C_SOURCE 200809L
#include "ds_internal.h"
#include "torsio/trace.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

int ds_is_temp_name(const char *name)
{
    /* the simulator's writer: "<file>.tmp<pid>"; ours: "<file>.tmp.<pid>" */
    return strstr(name, ".tmp") != NULL;
}

int ds_write_atomic(const char *path, const char *text, size_t len)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%.4000s.tmp.%ld", path, (long)getpid());
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0)
        return -1;
    size_t off = 0;
    while (off < len) {
        ssize_t w = write(fd, text + off, len - off);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            break;
        }
        off += (size_t)w;
    }
    int bad = off != len || fsync(fd) != 0;
    if (close(fd) != 0)
        bad = 1;
    if (bad || rename(tmp, path) != 0) {
        int e = errno ? errno : EIO;
        unlink(tmp);
        errno = e;
        return -1;
    }
    return 0;
}

cJSON *ds_manifest_load(const char *dir, char *msg, size_t len)
{
    char path[4200], *text = NULL;
    snprintf(path, sizeof path, "%.4000s/manifest.json", dir);
    if (ds_read_text(path, &text, NULL) != 0) {
        ds_msg(msg, len, "%s: %s", path, strerror(errno));
        return NULL;
    }
    cJSON *m = cJSON_Parse(text);
    free(text);
    const cJSON *f = m ? cJSON_GetObjectItemCaseSensitive(m, "format") : NULL;
    const cJSON *v = m ? cJSON_GetObjectItemCaseSensitive(m, "version") : NULL;
    const cJSON *t = m ? cJSON_GetObjectItemCaseSensitive(m, "traces") : NULL;
    if (!m || !cJSON_IsString(f) || strcmp(f->valuestring, "torsio-dataset") != 0 ||
        !cJSON_IsNumber(v) || v->valuedouble != TORSIO_DS_MANIFEST_VERSION || !cJSON_IsArray(t)) {
        ds_msg(msg, len, "%s: not a torsio dataset manifest (version %d)", path,
               TORSIO_DS_MANIFEST_VERSION);
        cJSON_Delete(m);
        return NULL;
    }
    return m;
}

/* ---- one trace -------------------------------------------------------------------------- */

/* The result seen from offset on: data pointers advanced, labels clipped and shifted, times of
 * the truth and the protection shifted. lab receives the labels (n_labels entries of room). */
static torsio_sim_result window(const torsio_sim_result *r, double offset, torsio_sim_label *lab)
{
    torsio_sim_result w = *r;
    int64_t off = (int64_t)llround(offset * r->fs);
    if (off <= 0)
        return w;
    if (off > r->frames - 1)
        off = r->frames - 1;
    double t0 = (double)off / r->fs;
    for (int c = 0; c < TORSIO_CH_COUNT; c++)
        if (w.data[c])
            w.data[c] = r->data[c] + off;
    w.frames = r->frames - off;
    w.n_labels = 0;
    for (int k = 0; k < r->n_labels; k++) {
        torsio_sim_label l = r->labels[k];
        if (l.end_sample <= off)
            continue;
        if (l.start_sample < off) {
            l.start_sample = off;
            l.start = t0;
        }
        l.start_sample -= off;
        l.end_sample -= off;
        l.start -= t0;
        l.end -= t0;
        lab[w.n_labels++] = l;
    }
    w.labels = lab;
    w.antislip_detect_time = NAN;
    w.n_detect = 0;
    for (int k = 0; k < r->n_detect; k++)
        if (r->detect_time[k] >= t0) {
            w.detect_time[w.n_detect++] = r->detect_time[k] - t0;
            if (isnan(w.antislip_detect_time))
                w.antislip_detect_time = r->detect_time[k] - t0;
        }
    w.truth.peak_axle_amp_t -= t0;
    w.truth.t_drop -= t0;
    w.truth.t_diq_drop -= t0;
    w.truth.t_did_drop -= t0;
    return w;
}

static cJSON *num_or_null(double x)
{
    return isfinite(x) ? cJSON_CreateNumber(x) : cJSON_CreateNull();
}

static cJSON *label_summary(const torsio_sim_result *w)
{
    cJSON *o = cJSON_CreateObject();
    int n[2] = {0, 0};
    double sec[2] = {0, 0}, first = NAN;
    int inside = 0;
    for (int k = 0; k < w->n_labels; k++) {
        const torsio_sim_label *l = &w->labels[k];
        int kind = l->kind == TORSIO_LABEL_TORSION;
        n[kind]++;
        sec[kind] += (double)(l->end_sample - l->start_sample) / w->fs;
        if (isnan(first) || l->start < first)
            first = l->start;
        if (l->start_sample == 0)
            inside = 1;
    }
    cJSON_AddNumberToObject(o, "slip", n[0]);
    cJSON_AddNumberToObject(o, "torsion", n[1]);
    cJSON_AddNumberToObject(o, "slip_s", sec[0]);
    cJSON_AddNumberToObject(o, "torsion_s", sec[1]);
    cJSON_AddItemToObject(o, "first_start", num_or_null(first));
    cJSON_AddBoolToObject(o, "starts_inside", inside);
    cJSON_AddItemToObject(o, "peak_slip_velocity", num_or_null(w->truth.peak_slip_velocity));
    cJSON_AddItemToObject(o, "peak_axle_amp", num_or_null(w->truth.peak_axle_amp));
    cJSON_AddItemToObject(o, "mode_freq", num_or_null(w->truth.mode_freq));
    return o;
}

/* The entry's common head; status and the rest are added by the caller. */
static cJSON *entry_head(const torsio_ds_item *it, const char *status)
{
    cJSON *e = cJSON_CreateObject();
    cJSON_AddNumberToObject(e, "index", (double)it->index);
    cJSON_AddStringToObject(e, "split", it->split);
    cJSON_AddStringToObject(e, "scenario", it->stem);
    cJSON_AddStringToObject(e, "drive", it->drive);
    cJSON_AddNumberToObject(e, "seed", (double)it->seed);
    cJSON_AddStringToObject(e, "status", status);
    return e;
}

static void add_params(cJSON *e, const torsio_ds_item *it)
{
    cJSON *p = cJSON_Parse(it->params);
    cJSON_AddItemToObject(e, "params", p ? p : cJSON_CreateObject());
}

/* A worn item's wheels before the wear (docs/datasets.md "manifest.json"): what the benchmark hands
 * a detector as the vehicle's new wheels, whatever rule wore them. */
static void add_wheels_new(cJSON *e, const torsio_ds_spec *s, const torsio_ds_item *it)
{
    cJSON *p = cJSON_Parse(it->params);
    torsio_drive d;
    if (cJSON_GetObjectItemCaseSensitive(p, "wear") &&
        torsio_ds_item_base_drive(s, it->index, &d) == 0) {
        cJSON *w = cJSON_AddObjectToObject(e, "wheels_new");
        cJSON_AddNumberToObject(w, "J_Wl", d.J_Wl);
        cJSON_AddNumberToObject(w, "J_Wr", d.J_Wr);
        cJSON_AddNumberToObject(w, "r_w", d.r_w);
    }
    cJSON_Delete(p);
}

/* Hash the files of a written trace (main, the sidecar's extra files, the sidecar). */
static cJSON *file_list(const char *dir, const char *stem, char *msg, size_t len)
{
    char side[4300], path[4300], main_path[4300], side_rel[300], *text = NULL;
    char main_rel[200];
    snprintf(main_rel, sizeof main_rel, "%.190s.flac", stem);
    snprintf(main_path, sizeof main_path, "%.4000s/%s", dir, main_rel);
    if (torsio_trace_sidecar_path(main_path, side, sizeof side) != 0 ||
        torsio_trace_sidecar_path(main_rel, side_rel, sizeof side_rel) != 0) {
        ds_msg(msg, len, "%s: path too long", main_path);
        return NULL;
    }
    if (ds_read_text(side, &text, NULL) != 0) {
        ds_msg(msg, len, "%s: %s", side, strerror(errno));
        return NULL;
    }
    cJSON *sc = cJSON_Parse(text);
    free(text);
    if (!sc) {
        ds_msg(msg, len, "%s: malformed sidecar", side);
        return NULL;
    }
    const char *slash = strrchr(stem, '/');
    size_t dirlen = slash ? (size_t)(slash - stem) + 1 : 0;
    char rel[64][200];
    int n = 0;
    snprintf(rel[n++], sizeof rel[0], "%s", main_rel);
    const cJSON *ex = cJSON_GetObjectItemCaseSensitive(sc, "extra_files");
    for (const cJSON *x = ex ? ex->child : NULL; x && n < 62; x = x->next) {
        const cJSON *f = cJSON_GetObjectItemCaseSensitive(x, "file");
        if (cJSON_IsString(f))
            snprintf(rel[n++], sizeof rel[0], "%.*s%.150s", (int)dirlen, stem, f->valuestring);
    }
    snprintf(rel[n++], sizeof rel[0], "%.199s", side_rel);
    cJSON_Delete(sc);
    cJSON *arr = cJSON_CreateArray();
    for (int k = 0; k < n && arr; k++) {
        char hex[65];
        int64_t bytes = 0;
        snprintf(path, sizeof path, "%.4000s/%.199s", dir, rel[k]);
        if (torsio_ds_sha256_file(path, hex, &bytes) != 0) {
            ds_msg(msg, len, "%s: %s", path, strerror(errno));
            cJSON_Delete(arr);
            return NULL;
        }
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "path", rel[k]);
        cJSON_AddNumberToObject(o, "bytes", (double)bytes);
        cJSON_AddStringToObject(o, "sha256", hex);
        cJSON_AddItemToArray(arr, o);
    }
    return arr;
}

/* Simulate and write one item; returns its manifest entry (status ok or failed). */
static cJSON *make_trace(const torsio_ds_spec *s, const torsio_ds_item *it, const char *dir,
                         double *sim_seconds)
{
    char msg[600] = "";
    torsio_scenario sc;
    torsio_drive d;
    torsio_sim_result *r = NULL;
    torsio_sim_label *lab = NULL;
    cJSON *e = NULL, *files = NULL;
    if (torsio_ds_item_build(s, it->index, &sc, &d, msg, sizeof msg) != 0)
        goto failed;
    if (torsio_sim_run(&d, &sc, &r, msg, sizeof msg) != 0)
        goto failed;
    lab = malloc(((size_t)r->n_labels + 1) * sizeof *lab);
    if (!lab) {
        snprintf(msg, sizeof msg, "out of memory");
        goto failed;
    }
    torsio_sim_result w = window(r, it->offset, lab);
    char path[4300];
    snprintf(path, sizeof path, "%.4000s/%s.flac", dir, it->stem);
    if (torsio_sim_write(&w, path, msg, sizeof msg) != 0)
        goto failed;
    if (!(files = file_list(dir, it->stem, msg, sizeof msg)))
        goto failed;
    e = entry_head(it, "ok");
    cJSON_AddNumberToObject(e, "sample_rate", w.fs);
    cJSON_AddNumberToObject(e, "frames", (double)w.frames);
    cJSON_AddNumberToObject(e, "duration", (double)(w.frames - 1) / w.fs);
    cJSON_AddNumberToObject(e, "offset", (double)(r->frames - w.frames) / r->fs);
    add_params(e, it);
    add_wheels_new(e, s, it);
    cJSON_AddItemToObject(e, "files", files);
    cJSON_AddItemToObject(e, "labels", label_summary(&w));
    *sim_seconds = (double)(w.frames - 1) / w.fs;
    free(lab);
    torsio_sim_result_free(r);
    return e;
failed:
    free(lab);
    torsio_sim_result_free(r);
    e = entry_head(it, "failed");
    cJSON_AddStringToObject(e, "reason", msg);
    add_params(e, it);
    *sim_seconds = 0.0;
    return e;
}

/* ---- the run ---------------------------------------------------------------------------- */

typedef struct run {
    const torsio_ds_spec *s;
    const char *dir;
    int64_t *todo; /* item indices still to make */
    int64_t n_todo, next;
    int64_t *share; /* this shard's item indices, ascending */
    int64_t n_share;
    cJSON **entry; /* per share position: the entry (NULL: pending) */
    int64_t *pos;  /* item index -> share position */
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int active;
    torsio_ds_progress prog;
    int dirty;
    int writing; /* the main thread is rewriting the manifest (outside the lock) */
    double last_write;
    double interval; /* [s] between rewrites while running: 0.5, or 20 x the last rewrite */
    int write_err;
    char err[600];
    int shard_k, shard_n;
    int64_t made;       /* traces finished by this run */
    int64_t kill_after; /* TORSIO_DS_KILL_AFTER (tests): SIGKILL itself after that many */
} run;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

char *ds_manifest_render(const char *name, const char *sha, int64_t count, int shard_k, int shard_n,
                         cJSON *const *entries, int64_t n)
{
    cJSON *m = cJSON_CreateObject();
    if (!m)
        return NULL;
    cJSON_AddStringToObject(m, "format", "torsio-dataset");
    cJSON_AddNumberToObject(m, "version", TORSIO_DS_MANIFEST_VERSION);
    cJSON_AddStringToObject(m, "name", name);
    cJSON_AddStringToObject(m, "spec_sha256", sha);
    cJSON_AddNumberToObject(m, "count", (double)count);
    if (shard_n > 1) {
        char sh[48];
        snprintf(sh, sizeof sh, "%d/%d", shard_k, shard_n);
        cJSON_AddStringToObject(m, "shard", sh);
    }
    int64_t ok = 0, failed = 0, pending = 0;
    cJSON *tr = cJSON_CreateArray();
    for (int64_t k = 0; k < n; k++) {
        const cJSON *st = cJSON_GetObjectItemCaseSensitive(entries[k], "status");
        const char *v = cJSON_IsString(st) ? st->valuestring : "";
        if (strcmp(v, "ok") == 0)
            ok++;
        else if (strcmp(v, "pending") == 0)
            pending++;
        else
            failed++;
        cJSON_AddItemReferenceToArray(tr, entries[k]);
    }
    cJSON *sum = cJSON_AddObjectToObject(m, "summary");
    cJSON_AddNumberToObject(sum, "ok", (double)ok);
    cJSON_AddNumberToObject(sum, "failed", (double)failed);
    cJSON_AddNumberToObject(sum, "pending", (double)pending);
    cJSON_AddItemToObject(m, "traces", tr);
    char *text = cJSON_Print(m);
    cJSON_Delete(m);
    if (text) { /* end with a newline, like a text file */
        size_t l = strlen(text);
        char *t2 = realloc(text, l + 2);
        if (t2) {
            t2[l] = '\n';
            t2[l + 1] = '\0';
            text = t2;
        }
    }
    return text;
}

/* The manifest of the entries snap[] (one per share position; NULL: pending). Reads only the
 * spec and the entries, which never change once made, so it runs outside the lock. */
static char *manifest_text(const run *R, cJSON *const *snap)
{
    cJSON **e = malloc((size_t)(R->n_share > 0 ? R->n_share : 1) * sizeof *e);
    cJSON **own = calloc((size_t)(R->n_share > 0 ? R->n_share : 1), sizeof *own);
    char *text = NULL;
    if (e && own) {
        for (int64_t k = 0; k < R->n_share; k++) {
            e[k] = snap[k];
            if (!e[k]) {
                const torsio_ds_item *it = torsio_ds_spec_item(R->s, R->share[k]);
                e[k] = own[k] = entry_head(it, "pending");
                add_params(own[k], it);
            }
        }
        text =
            ds_manifest_render(torsio_ds_spec_name(R->s), torsio_ds_spec_sha256(R->s),
                               torsio_ds_spec_count(R->s), R->shard_k, R->shard_n, e, R->n_share);
        for (int64_t k = 0; k < R->n_share; k++)
            cJSON_Delete(own[k]);
    }
    free(own);
    free(e);
    return text;
}

/* Render and write the manifest of snap[]; 0, or -1 with the reason in err. */
static int manifest_write(run *R, cJSON *const *snap, char *err, size_t err_len)
{
    char *text = manifest_text(R, snap);
    char path[4200];
    snprintf(path, sizeof path, "%.4000s/manifest.json", R->dir);
    int rc = 0;
    if (!text || ds_write_atomic(path, text, strlen(text)) != 0) {
        ds_msg(err, err_len, "%s: %s", path, text ? strerror(errno) : "no memory");
        rc = -1;
    }
    free(text);
    return rc;
}

/* After a rewrite that began at t0 (under R->mu). The rewrite (render, write, fsync, rename)
 * grows with the manifest: spacing rewrites by 20 times its last cost keeps it under 5 % of one
 * core for any number of traces (a killed run then loses at most that interval's traces). */
static void manifest_written(run *R, double t0, int rc, const char *err)
{
    if (rc != 0 && !R->write_err) {
        snprintf(R->err, sizeof R->err, "%s", err);
        R->write_err = 1;
    }
    R->last_write = now();
    R->interval = fmax(0.5, 20.0 * (R->last_write - t0));
}

/* Rewrite the manifest with R->mu held throughout (before the threads start, at the end, and
 * the test hook TORSIO_DS_KILL_AFTER). */
static void write_manifest(run *R)
{
    while (R->writing)
        pthread_cond_wait(&R->cv, &R->mu);
    double t0 = now();
    char err[600] = "";
    R->dirty = 0;
    int rc = manifest_write(R, R->entry, err, sizeof err);
    manifest_written(R, t0, rc, err);
}

/* The periodic rewrite by the main thread (R->mu held on entry and on return): the entries are
 * copied under the lock, the manifest rendered and written without it, so a thread that finishes
 * a trace meanwhile records it and goes on to the next instead of waiting for the disk. */
static void update_manifest(run *R)
{
    cJSON **snap = malloc((size_t)(R->n_share > 0 ? R->n_share : 1) * sizeof *snap);
    if (!snap) {
        write_manifest(R);
        return;
    }
    memcpy(snap, R->entry, (size_t)R->n_share * sizeof *snap);
    R->dirty = 0;
    R->writing = 1;
    pthread_mutex_unlock(&R->mu);
    double t0 = now();
    char err[600] = "";
    int rc = manifest_write(R, snap, err, sizeof err);
    free(snap);
    pthread_mutex_lock(&R->mu);
    R->writing = 0;
    manifest_written(R, t0, rc, err);
    pthread_cond_broadcast(&R->cv);
}

static void *worker(void *arg)
{
    run *R = arg;
    for (;;) {
        pthread_mutex_lock(&R->mu);
        if (R->next >= R->n_todo || R->write_err) {
            R->active--;
            pthread_cond_broadcast(&R->cv);
            pthread_mutex_unlock(&R->mu);
            return NULL;
        }
        int64_t idx = R->todo[R->next++];
        pthread_mutex_unlock(&R->mu);
        double sec = 0.0;
        cJSON *e = make_trace(R->s, torsio_ds_spec_item(R->s, idx), R->dir, &sec);
        pthread_mutex_lock(&R->mu);
        R->entry[R->pos[idx]] = e;
        R->prog.done++;
        R->prog.sim_seconds += sec;
        const cJSON *st = cJSON_GetObjectItemCaseSensitive(e, "status");
        if (!cJSON_IsString(st) || strcmp(st->valuestring, "ok") != 0)
            R->prog.failed++;
        R->dirty = 1;
        R->made++;
        if (R->made == R->kill_after) { /* the other threads are mid-trace */
            write_manifest(R);
            raise(SIGKILL);
        }
        pthread_cond_broadcast(&R->cv);
        pthread_mutex_unlock(&R->mu);
    }
}

typedef struct todo_key {
    double sim_s; /* simulated seconds: offset + recording length */
    int64_t index;
} todo_key;

static int cmp_todo(const void *a, const void *b)
{
    const todo_key *x = a, *y = b;
    if (x->sim_s != y->sim_s)
        return x->sim_s > y->sim_s ? -1 : 1;
    return (x->index > y->index) - (x->index < y->index);
}

/* The queue's order, longest simulation first (ties by index): a trace's cost grows with the
 * time simulated, so the traces left for the end are the short ones and the last thread to
 * finish runs alone for less time (in the standard spec the recordings that start 3 or 6 s in
 * simulate 13 or 16 s for 10 s kept). The order changes no byte of the output: every trace
 * depends only on the spec and its index, and the manifest is sorted by index. */
static void longest_first(const torsio_ds_spec *s, int64_t *todo, int64_t n)
{
    todo_key *k = malloc((size_t)(n > 0 ? n : 1) * sizeof *k);
    if (!k)
        return; /* index order then: slower at the end, same output */
    for (int64_t i = 0; i < n; i++) {
        const torsio_ds_item *it = torsio_ds_spec_item(s, todo[i]);
        k[i].sim_s = it->offset + it->length;
        k[i].index = todo[i];
    }
    qsort(k, (size_t)n, sizeof *k, cmp_todo);
    for (int64_t i = 0; i < n; i++)
        todo[i] = k[i].index;
    free(k);
}

static int mkdir_p(const char *path)
{
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", path);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = '\0';
            if (mkdir(buf, 0755) != 0 && errno != EEXIST)
                return -1;
            *p = '/';
        }
    if (mkdir(buf, 0755) != 0 && errno != EEXIST)
        return -1;
    return 0;
}

/* Remove temporaries an interrupted run left in dir. */
static void remove_temps(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    struct dirent *de;
    while ((de = readdir(d)) != NULL)
        if (ds_is_temp_name(de->d_name)) {
            char p[4400];
            snprintf(p, sizeof p, "%.4000s/%s", dir, de->d_name);
            unlink(p);
        }
    closedir(d);
}

/* An earlier entry is kept when it is ok and all its files still match. */
static int entry_intact(const char *dir, const cJSON *e)
{
    const cJSON *st = cJSON_GetObjectItemCaseSensitive(e, "status");
    const cJSON *files = cJSON_GetObjectItemCaseSensitive(e, "files");
    if (!cJSON_IsString(st) || strcmp(st->valuestring, "ok") != 0 || !cJSON_IsArray(files))
        return 0;
    for (const cJSON *f = files->child; f; f = f->next) {
        const cJSON *p = cJSON_GetObjectItemCaseSensitive(f, "path");
        const cJSON *h = cJSON_GetObjectItemCaseSensitive(f, "sha256");
        const cJSON *b = cJSON_GetObjectItemCaseSensitive(f, "bytes");
        if (!cJSON_IsString(p) || !cJSON_IsString(h) || !cJSON_IsNumber(b))
            return 0;
        char path[4400], hex[65];
        int64_t bytes = 0;
        snprintf(path, sizeof path, "%.4000s/%s", dir, p->valuestring);
        if (torsio_ds_sha256_file(path, hex, &bytes) != 0 || bytes != (int64_t)b->valuedouble ||
            strcmp(hex, h->valuestring) != 0)
            return 0;
    }
    return 1;
}

int torsio_ds_generate(const torsio_ds_spec *s, const char *dir, const torsio_ds_gen_opts *o,
                       torsio_ds_progress *final, char *msg, size_t msg_len)
{
    if (!s || !dir || !o || o->jobs < 1 || o->shard_n < 1 || o->shard_k < 1 ||
        o->shard_k > o->shard_n) {
        ds_msg(msg, msg_len, "invalid arguments (jobs >= 1, 1 <= shard k <= n)");
        return TORSIO_DS_ERR_ARG;
    }
    double t_start = now();
    run R;
    memset(&R, 0, sizeof R);
    R.s = s;
    R.dir = dir;
    R.shard_k = o->shard_k;
    R.shard_n = o->shard_n;
    /* A test hook (docs/datasets.md): the run kills itself with SIGKILL right after the manifest
     * shows its N-th finished trace, so a test can interrupt a run at a known point however fast
     * the machine is. */
    const char *ka = getenv("TORSIO_DS_KILL_AFTER");
    R.kill_after = ka && *ka ? atoll(ka) : 0;
    int rc = TORSIO_DS_ERR_IO;
    cJSON *old = NULL;
    char path[4200];
    if (mkdir_p(dir) != 0) {
        ds_msg(msg, msg_len, "%s: %s", dir, strerror(errno));
        return TORSIO_DS_ERR_IO;
    }
    remove_temps(dir);
    /* the spec: a directory belongs to one spec */
    size_t slen = 0;
    const char *stext = torsio_ds_spec_text(s, &slen);
    snprintf(path, sizeof path, "%.4000s/spec.json", dir);
    char *have = NULL;
    size_t hlen = 0;
    if (ds_read_text(path, &have, &hlen) == 0) {
        int same = hlen == slen && memcmp(have, stext, slen) == 0;
        free(have);
        if (!same) {
            ds_msg(msg, msg_len, "%s holds a dataset of another spec (%s differs)", dir, path);
            return TORSIO_DS_ERR_MANIFEST;
        }
    } else if (ds_write_atomic(path, stext, slen) != 0) {
        ds_msg(msg, msg_len, "%s: %s", path, strerror(errno));
        return TORSIO_DS_ERR_IO;
    }
    snprintf(path, sizeof path, "%.4000s/manifest.json", dir);
    if (access(path, F_OK) == 0) {
        char m2[600] = "";
        old = ds_manifest_load(dir, m2, sizeof m2);
        const cJSON *sha = old ? cJSON_GetObjectItemCaseSensitive(old, "spec_sha256") : NULL;
        const cJSON *sh = old ? cJSON_GetObjectItemCaseSensitive(old, "shard") : NULL;
        char want[48] = "";
        if (o->shard_n > 1)
            snprintf(want, sizeof want, "%d/%d", o->shard_k, o->shard_n);
        if (!old) {
            ds_msg(msg, msg_len, "%s", m2);
            return TORSIO_DS_ERR_MANIFEST;
        }
        if (!cJSON_IsString(sha) || strcmp(sha->valuestring, torsio_ds_spec_sha256(s)) != 0 ||
            (sh ? !cJSON_IsString(sh) || strcmp(sh->valuestring, want) != 0 : want[0] != '\0')) {
            ds_msg(msg, msg_len, "%s belongs to another spec or shard (shard %s here)", path,
                   sh && cJSON_IsString(sh) ? sh->valuestring : "none");
            cJSON_Delete(old);
            return TORSIO_DS_ERR_MANIFEST;
        }
    }
    int64_t total = torsio_ds_spec_count(s);
    R.pos = malloc((size_t)(total > 0 ? total : 1) * sizeof *R.pos);
    R.share = malloc((size_t)(total > 0 ? total : 1) * sizeof *R.share);
    R.todo = malloc((size_t)(total > 0 ? total : 1) * sizeof *R.todo);
    R.entry = calloc((size_t)(total > 0 ? total : 1), sizeof *R.entry);
    if (!R.pos || !R.share || !R.todo || !R.entry) {
        rc = TORSIO_DS_ERR_NOMEM;
        ds_msg(msg, msg_len, "out of memory");
        goto out;
    }
    for (int64_t i = 0; i < total; i++)
        if (i % o->shard_n == o->shard_k - 1) {
            R.pos[i] = R.n_share;
            R.share[R.n_share++] = i;
        }
    for (int k = 0; k < torsio_ds_spec_n_splits(s); k++) {
        snprintf(path, sizeof path, "%.4000s/%s", dir, torsio_ds_spec_split_name(s, k));
        if (mkdir_p(path) != 0) {
            ds_msg(msg, msg_len, "%s: %s", path, strerror(errno));
            goto out;
        }
        remove_temps(path);
    }
    /* keep what an earlier run finished and still checks */
    if (old) {
        const cJSON *tr = cJSON_GetObjectItemCaseSensitive(old, "traces");
        for (cJSON *e = tr->child; e; e = e->next) {
            const cJSON *ix = cJSON_GetObjectItemCaseSensitive(e, "index");
            if (!cJSON_IsNumber(ix))
                continue;
            int64_t i = (int64_t)ix->valuedouble;
            if (i < 0 || i >= total || i % o->shard_n != o->shard_k - 1 || R.entry[R.pos[i]])
                continue;
            if (entry_intact(dir, e)) {
                R.entry[R.pos[i]] = cJSON_Duplicate(e, 1);
                R.prog.skipped++;
                R.prog.done++;
            }
        }
    }
    for (int64_t k = 0; k < R.n_share; k++)
        if (!R.entry[k])
            R.todo[R.n_todo++] = R.share[k];
    longest_first(s, R.todo, R.n_todo);
    R.prog.total = R.n_share;
    pthread_mutex_init(&R.mu, NULL);
    pthread_cond_init(&R.cv, NULL);
    pthread_mutex_lock(&R.mu);
    write_manifest(&R);
    int jobs = o->jobs;
    if (jobs > R.n_todo)
        jobs = R.n_todo > 0 ? (int)R.n_todo : 1;
    pthread_t *th = calloc((size_t)jobs, sizeof *th);
    int started = 0;
    for (int k = 0; th && k < jobs && R.n_todo > 0; k++) {
        if (pthread_create(&th[k], NULL, worker, &R) != 0)
            break;
        started++;
        R.active++;
    }
    if (R.n_todo > 0 && started == 0) {
        pthread_mutex_unlock(&R.mu);
        ds_msg(msg, msg_len, "cannot start threads");
        rc = TORSIO_DS_ERR_NOMEM;
        free(th);
        goto destroy;
    }
    while (R.active > 0) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        ts.tv_nsec += 200000000L;
        if (ts.tv_nsec >= 1000000000L) {
            ts.tv_sec++;
            ts.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&R.cv, &R.mu, &ts);
        if (R.dirty && now() - R.last_write > R.interval)
            update_manifest(&R);
        R.prog.elapsed = now() - t_start;
        if (o->progress) {
            torsio_ds_progress p = R.prog;
            pthread_mutex_unlock(&R.mu);
            o->progress(&p, o->user);
            pthread_mutex_lock(&R.mu);
        }
    }
    pthread_mutex_unlock(&R.mu);
    for (int k = 0; k < started; k++)
        pthread_join(th[k], NULL);
    free(th);
    pthread_mutex_lock(&R.mu);
    write_manifest(&R);
    pthread_mutex_unlock(&R.mu);
    R.prog.elapsed = now() - t_start;
    if (o->progress)
        o->progress(&R.prog, o->user);
    if (final)
        *final = R.prog;
    if (R.write_err) {
        ds_msg(msg, msg_len, "%s", R.err);
        rc = TORSIO_DS_ERR_IO;
    } else if (R.prog.failed > 0) {
        ds_msg(msg, msg_len, "%lld of %lld scenarios failed (reasons in %s/manifest.json)",
               (long long)R.prog.failed, (long long)R.n_share, dir);
        rc = TORSIO_DS_ERR_FAILED;
    } else
        rc = 0;
destroy:
    pthread_cond_destroy(&R.cv);
    pthread_mutex_destroy(&R.mu);
out:
    if (R.entry)
        for (int64_t k = 0; k < R.n_share; k++)
            cJSON_Delete(R.entry[k]);
    free(R.entry);
    free(R.todo);
    free(R.share);
    free(R.pos);
    cJSON_Delete(old);
    return rc;
}
