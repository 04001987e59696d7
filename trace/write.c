/* Writing traces (torsio/trace.h, docs/formats.md): a streaming block writer over libsndfile
 * (FLAC 24-bit with per-channel scales fixed at open, WAV 32-bit float with the extensible header
 * and physical values), channel names, units and scales embedded in each audio file (a JSON text
 * in the WAV LIST/INFO comment or the FLAC Vorbis COMMENT) and in the sidecar "<file>.json".
 *
 * Commit (issue 12, "nothing lost"): every file is written under "<name>.tmp<PID>"; at commit the
 * existing files are first hard-linked to "<name>.old<PID>", then the temporaries are renamed into
 * place (sidecar last); if a rename fails, the renamed files are put back from their links, so the
 * previous trace stays complete, and the message carries the errno text. Only after all renames
 * succeeded are the backups and the files the previous sidecar listed but the new trace does not
 * (aux files of a trace with more channels) removed. Temporaries are registered for a handler of
 * SIGTERM, SIGINT, SIGHUP and SIGXFSZ that unlinks them (unlink is async-signal-safe) and then
 * re-raises the signal with its previous disposition; stale temporaries of the same outputs whose
 * process is gone are removed when a writer opens. No time stamps anywhere (WAV PEAK chunks are
 * switched off), so equal inputs give equal bytes. */
#define _POSIX_C_SOURCE 200809L
#include "trace_internal.h"

#include <FLAC/metadata.h>
#include <FLAC/stream_encoder.h>
#include <cjson/cJSON.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <sndfile.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#define FLAC_MAX_CH TORSIO_TRACE_FLAC_MAX_CH
#define MAX_AUDIO   ((TORSIO_TRACE_MAX_CHANNELS + FLAC_MAX_CH - 1) / FLAC_MAX_CH)
#define CHUNK       4096 /* frames per libsndfile call */
#define PATH_CAP    4096
#define TMP_CAP     4200
#define FULL_SCALE  (8388607.0 / 8388608.0) /* largest 24-bit sample, as a normalised float */

/* ---- temporaries registered for the signal handler ---------------------------------------- */

#define REG_MAX 128
static char reg_path[REG_MAX][TMP_CAP];
static volatile sig_atomic_t reg_live[REG_MAX];
static pthread_mutex_t reg_lock = PTHREAD_MUTEX_INITIALIZER;
static const int reg_signals[] = {SIGTERM, SIGINT, SIGHUP, SIGXFSZ};
#define NSIG_REG ((int)(sizeof reg_signals / sizeof reg_signals[0]))
static struct sigaction reg_old[NSIG_REG];
static int reg_installed;

static void on_signal(int sig)
{
    for (int k = 0; k < REG_MAX; k++)
        if (reg_live[k])
            unlink(reg_path[k]);
    for (int s = 0; s < NSIG_REG; s++)
        if (reg_signals[s] == sig)
            sigaction(sig, &reg_old[s], NULL);
    raise(sig);
}

static void install_handlers(void)
{
    /* Called with reg_lock held. A signal the program ignores (nohup) or handles itself keeps
     * its disposition; SIGXFSZ ignored makes the write fail with EFBIG, which the error path
     * cleans up. */
    if (reg_installed)
        return;
    reg_installed = 1;
    for (int s = 0; s < NSIG_REG; s++) {
        struct sigaction cur;
        if (sigaction(reg_signals[s], NULL, &cur) != 0 || cur.sa_handler != SIG_DFL)
            continue;
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_signal;
        sigemptyset(&sa.sa_mask);
        reg_old[s] = cur;
        sigaction(reg_signals[s], &sa, NULL);
    }
}

/* Register a temporary path; returns its slot or -1 (registry full: still written, but a signal
 * would leave it, and the next run removes it). */
static int reg_add(const char *path)
{
    int slot = -1;
    /* a path the slot cannot hold is not registered: a truncated copy would name another file
     * for the signal handler to unlink */
    if (strlen(path) >= sizeof reg_path[0])
        return -1;
    pthread_mutex_lock(&reg_lock);
    install_handlers();
    for (int k = 0; k < REG_MAX; k++)
        if (!reg_live[k]) {
            memcpy(reg_path[k], path, strlen(path) + 1);
            reg_live[k] = 1;
            slot = k;
            break;
        }
    pthread_mutex_unlock(&reg_lock);
    return slot;
}

static void reg_del(int slot)
{
    if (slot < 0)
        return;
    pthread_mutex_lock(&reg_lock);
    reg_live[slot] = 0;
    pthread_mutex_unlock(&reg_lock);
}

/* rename(2), replaceable by tests to make one rename fail (trace_internal.h). */
static int (*rename_fn)(const char *, const char *) = rename;

void trace_set_rename_hook(int (*fn)(const char *, const char *)) { rename_fn = fn ? fn : rename; }

/* ---- paths -------------------------------------------------------------------------------- */

static const char *base_of(const char *p)
{
    const char *s = strrchr(p, '/');
    return s ? s + 1 : p;
}

/* "dir/x.flac" -> "dir/x" (the stem aux names are built from). */
static void stem_of(const char *path, char *out, size_t len)
{
    const char *b = base_of(path);
    const char *dot = strrchr(b, '.');
    size_t n = dot ? (size_t)(dot - path) : strlen(path);
    snprintf(out, len, "%.*s", (int)n, path);
}

static void aux_path(const char *path, int k, char *out, size_t len)
{
    char stem[PATH_CAP];
    stem_of(path, stem, sizeof stem);
    snprintf(out, len, "%.4000s.aux%d.flac", stem, k);
}

/* 1 if name (a directory entry) is "<final>.tmp<PID>" or "<final>.old<PID>" for one of the files
 * of the trace at path (main file, its sidecar, aux files), with *pid set. */
static int temp_of_trace(const char *path, const char *name, long *pid)
{
    size_t n = strlen(name), d = n;
    while (d > 0 && name[d - 1] >= '0' && name[d - 1] <= '9')
        d--;
    if (d == n || d < 4 ||
        (strncmp(name + d - 4, ".tmp", 4) != 0 && strncmp(name + d - 4, ".old", 4) != 0))
        return 0;
    *pid = strtol(name + d, NULL, 10);
    size_t m = d - 4; /* the final name's length */
    const char *b = base_of(path);
    size_t bl = strlen(b);
    if ((m == bl && strncmp(name, b, m) == 0) ||
        (m == bl + 5 && strncmp(name, b, bl) == 0 && strncmp(name + bl, ".json", 5) == 0))
        return 1;
    char stem[PATH_CAP];
    stem_of(path, stem, sizeof stem);
    const char *sb = base_of(stem);
    size_t sl = strlen(sb);
    if (m > sl + 9 && strncmp(name, sb, sl) == 0 && strncmp(name + sl, ".aux", 4) == 0 &&
        strncmp(name + m - 5, ".flac", 5) == 0) {
        for (size_t k = sl + 4; k < m - 5; k++)
            if (name[k] < '0' || name[k] > '9')
                return 0;
        return m - 5 > sl + 4;
    }
    return 0;
}

int torsio_trace_clean_stale(const char *path)
{
    if (!path)
        return 0;
    char dir[PATH_CAP];
    const char *b = base_of(path);
    snprintf(dir, sizeof dir, "%.*s", b == path ? 1 : (int)(b - path), b == path ? "." : path);
    DIR *dp = opendir(dir);
    if (!dp)
        return 0;
    int removed = 0;
    struct dirent *e;
    while ((e = readdir(dp)) != NULL) {
        long pid;
        if (!temp_of_trace(path, e->d_name, &pid))
            continue;
        /* A temporary of a live process is that process's work in progress (ours included:
         * another writer of this process may be writing it). */
        if (pid > 0 && (kill((pid_t)pid, 0) == 0 || errno == EPERM))
            continue;
        char p[PATH_CAP + 300];
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        if (unlink(p) == 0)
            removed++;
    }
    closedir(dp);
    return removed;
}

/* "<final>.tmp<PID>" into tmp (TMP_CAP bytes; final is shorter than PATH_CAP). */
static void tmp_name(const char *final, char *tmp)
{
    size_t l = strlen(final);
    memcpy(tmp, final, l);
    snprintf(tmp + l, TMP_CAP - l, ".tmp%ld", (long)getpid());
}

/* ---- the writer --------------------------------------------------------------------------- */

struct torsio_trace_writer {
    int flac;
    double fs;
    int nch, nfiles; /* channels; audio files (main + aux) */
    int64_t frames;  /* written so far */
    char final[MAX_AUDIO + 1][PATH_CAP];
    char tmp[MAX_AUDIO + 1][TMP_CAP];
    int slot[MAX_AUDIO + 1];
    SNDFILE *sf[MAX_AUDIO];              /* WAV */
    FLAC__StreamEncoder *enc[MAX_AUDIO]; /* FLAC */
    FLAC__StreamMetadata *vc[MAX_AUDIO]; /* its Vorbis comment (kept until the encoder ends) */
    struct flac_io {
        int fd;
        int err; /* errno of the first failed write, seek or tell */
    } io[MAX_AUDIO];
    int32_t *ibuf; /* FLAC: FLAC_MAX_CH x CHUNK samples, channel by channel */
    char (*names)[32];
    char (*units)[16];
    double *scale;
    double *inv;      /* 1 / scale where that is exact (a power of two), else 0 */
    int64_t *clipped; /* FLAC: samples beyond full scale or not finite, per channel */
    float *buf;       /* CHUNK x FLAC_MAX_CH (FLAC) or CHUNK x nch (WAV) */
    int failed;
};

static int file_channels(const torsio_trace_writer *w, int f, int *c0)
{
    if (!w->flac) {
        *c0 = 0;
        return w->nch;
    }
    *c0 = f * FLAC_MAX_CH;
    return w->nch - *c0 < FLAC_MAX_CH ? w->nch - *c0 : FLAC_MAX_CH;
}

static cJSON *chan_array(const torsio_trace_writer *w, int c0, int n, int with_clip)
{
    cJSON *arr = cJSON_CreateArray();
    for (int j = c0; j < c0 + n; j++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "name", w->names[j]);
        cJSON_AddStringToObject(o, "unit", w->units[j]);
        cJSON_AddNumberToObject(o, "scale", w->scale[j]);
        if (with_clip && w->flac)
            cJSON_AddNumberToObject(o, "clipped", (double)w->clipped[j]);
        cJSON_AddItemToArray(arr, o);
    }
    return arr;
}

/* The text embedded in audio file f: what the file holds, readable without the sidecar. */
static char *embedded_text(const torsio_trace_writer *w, int f)
{
    int c0, nc = file_channels(w, f, &c0);
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "format", TORSIO_TRACE_FORMAT);
    cJSON_AddStringToObject(root, "version", TORSIO_TRACE_VERSION);
    cJSON_AddNumberToObject(root, "sample_rate", w->fs);
    cJSON_AddNumberToObject(root, "part", f);
    cJSON_AddNumberToObject(root, "parts", w->nfiles);
    cJSON_AddItemToObject(root, "channels", chan_array(w, c0, nc, 0));
    char *s = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return s;
}

/* ---- FLAC through libFLAC ------------------------------------------------------------------
 * libFLAC directly, not through libsndfile: the same stream (24-bit, the same compression levels,
 * the same Vorbis comment keys, the samples libsndfile's float conversion gave) without
 * libsndfile's second conversion pass, and without the MD5 signature of the decoded audio in
 * STREAMINFO, which libsndfile cannot switch off: it was a third of the encoding time of the seed
 * scenario and no reader of torsio checks it (a zero signature means "not computed" in the FLAC
 * format; datasets carry SHA-256 sums of their files). FLAC__stream_encoder_set_do_md5 is in the
 * library's exported but unpublished ("protected") interface, hence the weak reference: without
 * it the signature is computed as before. */
extern FLAC__bool FLAC__stream_encoder_set_do_md5(FLAC__StreamEncoder *, FLAC__bool)
    __attribute__((weak));

static FLAC__StreamEncoderWriteStatus flac_write_cb(const FLAC__StreamEncoder *e,
                                                    const FLAC__byte buf[], size_t n,
                                                    uint32_t samples, uint32_t frame, void *ud)
{
    (void)e;
    (void)samples;
    (void)frame;
    struct flac_io *io = ud;
    while (n > 0) {
        ssize_t k = write(io->fd, buf, n);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0) {
            io->err = k < 0 ? errno : ENOSPC;
            return FLAC__STREAM_ENCODER_WRITE_STATUS_FATAL_ERROR;
        }
        buf += k;
        n -= (size_t)k;
    }
    return FLAC__STREAM_ENCODER_WRITE_STATUS_OK;
}

static FLAC__StreamEncoderSeekStatus flac_seek_cb(const FLAC__StreamEncoder *e, FLAC__uint64 off,
                                                  void *ud)
{
    (void)e;
    struct flac_io *io = ud;
    if (lseek(io->fd, (off_t)off, SEEK_SET) < 0) {
        io->err = errno;
        return FLAC__STREAM_ENCODER_SEEK_STATUS_ERROR;
    }
    return FLAC__STREAM_ENCODER_SEEK_STATUS_OK;
}

static FLAC__StreamEncoderTellStatus flac_tell_cb(const FLAC__StreamEncoder *e, FLAC__uint64 *off,
                                                  void *ud)
{
    (void)e;
    struct flac_io *io = ud;
    off_t o = lseek(io->fd, 0, SEEK_CUR);
    if (o < 0) {
        io->err = errno;
        return FLAC__STREAM_ENCODER_TELL_STATUS_ERROR;
    }
    *off = (FLAC__uint64)o;
    return FLAC__STREAM_ENCODER_TELL_STATUS_OK;
}

/* Why encoder f failed: the file error, else libFLAC's state. */
static const char *flac_why(const torsio_trace_writer *w, int f)
{
    if (w->io[f].err)
        return strerror(w->io[f].err);
    if (!w->enc[f])
        return "out of memory";
    FLAC__StreamEncoderState st = FLAC__stream_encoder_get_state(w->enc[f]);
    return st == FLAC__STREAM_ENCODER_CLIENT_ERROR ? "write failed"
                                                   : FLAC__StreamEncoderStateString[st];
}

static int flac_main_level = 5; /* torsio_trace_set_flac_level (atomic access) */

int torsio_trace_set_flac_level(int level)
{
    if (level < 0 || level > 8)
        return -1;
    return __atomic_exchange_n(&flac_main_level, level, __ATOMIC_RELAXED);
}

/* Encoder and file of part f created (on w->tmp[f]); 0, or -1 with msg. */
static int flac_begin(torsio_trace_writer *w, int f, int nc, const char *text, const char *sw,
                      char *msg, size_t len)
{
    w->io[f].err = 0;
    w->io[f].fd = open(w->tmp[f], O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (w->io[f].fd < 0) {
        trace_msg(msg, len, "cannot create %s: %s", w->tmp[f], strerror(errno));
        return -1;
    }
    FLAC__StreamEncoder *e = w->enc[f] = FLAC__stream_encoder_new();
    FLAC__StreamMetadata *vc = w->vc[f] =
        FLAC__metadata_object_new(FLAC__METADATA_TYPE_VORBIS_COMMENT);
    FLAC__StreamMetadata_VorbisComment_Entry en[2];
    int ok =
        e && vc &&
        FLAC__metadata_object_vorbiscomment_entry_from_name_value_pair(&en[0], "comment", text) &&
        FLAC__metadata_object_vorbiscomment_append_comment(vc, en[0], false) &&
        FLAC__metadata_object_vorbiscomment_entry_from_name_value_pair(&en[1], "software", sw) &&
        FLAC__metadata_object_vorbiscomment_append_comment(vc, en[1], false);
    if (!ok) {
        trace_msg(msg, len, "%s: out of memory for the encoder", w->tmp[f]);
        return -1;
    }
    /* The main file at libFLAC's default level 5 (as libsndfile had it) unless the process chose
     * another (torsio_trace_set_flac_level), the aux parts (the simulator's ground truth) at
     * level 0: in the seed scenario 2.5 % more bytes in all, a fifth less encoding time. */
    FLAC__stream_encoder_set_channels(e, (uint32_t)nc);
    FLAC__stream_encoder_set_bits_per_sample(e, 24);
    FLAC__stream_encoder_set_sample_rate(e, (uint32_t)w->fs);
    FLAC__stream_encoder_set_compression_level(
        e, f == 0 ? (uint32_t)__atomic_load_n(&flac_main_level, __ATOMIC_RELAXED) : 0);
    if (FLAC__stream_encoder_set_do_md5)
        FLAC__stream_encoder_set_do_md5(e, false);
    FLAC__stream_encoder_set_metadata(e, &w->vc[f], 1);
    if (FLAC__stream_encoder_init_stream(e, flac_write_cb, flac_seek_cb, flac_tell_cb, NULL,
                                         &w->io[f]) != FLAC__STREAM_ENCODER_INIT_STATUS_OK) {
        trace_msg(msg, len, "cannot create %s: %s", w->tmp[f], flac_why(w, f));
        return -1;
    }
    return 0;
}

/* Finish part f (finish: the stream completed, STREAMINFO rewritten; else dropped). 0, or -1
 * with msg. */
static int flac_finish(torsio_trace_writer *w, int f, char *msg, size_t len)
{
    int bad = w->enc[f] && !FLAC__stream_encoder_finish(w->enc[f]);
    if (bad)
        trace_msg(msg, len, "%s: close failed: %s", w->tmp[f], flac_why(w, f));
    if (w->io[f].fd >= 0 && close(w->io[f].fd) != 0 && !bad) {
        trace_msg(msg, len, "%s: close failed: %s", w->tmp[f], strerror(errno));
        bad = 1;
    }
    w->io[f].fd = -1;
    return bad ? -1 : 0;
}

static void flac_end(torsio_trace_writer *w, int f)
{
    if (w->enc[f])
        FLAC__stream_encoder_delete(w->enc[f]); /* finishes an open stream: the file is dropped */
    w->enc[f] = NULL;
    if (w->vc[f])
        FLAC__metadata_object_delete(w->vc[f]);
    w->vc[f] = NULL;
    if (w->io[f].fd >= 0)
        close(w->io[f].fd);
    w->io[f].fd = -1;
}

void torsio_trace_writer_abort(torsio_trace_writer *w)
{
    if (!w)
        return;
    for (int f = 0; f < w->nfiles; f++) {
        if (w->sf[f])
            sf_close(w->sf[f]);
        flac_end(w, f);
    }
    for (int f = 0; f <= w->nfiles; f++) {
        if (w->tmp[f][0])
            unlink(w->tmp[f]);
        reg_del(w->slot[f]);
    }
    free(w->names);
    free(w->units);
    free(w->scale);
    free(w->inv);
    free(w->clipped);
    free(w->buf);
    free(w->ibuf);
    free(w);
}

static int check_chan(const torsio_trace_chan *c, int j, int flac, char *msg, size_t len)
{
    if (!c->name || !c->name[0] || strlen(c->name) > 31) {
        trace_msg(msg, len, "channel %d: name missing or longer than 31 bytes", j);
        return -1;
    }
    if (c->unit && strlen(c->unit) > 15) {
        trace_msg(msg, len, "channel %s: unit longer than 15 bytes", c->name);
        return -1;
    }
    if (flac && !(c->scale > 0.0 && c->scale <= TORSIO_TRACE_MAX_SCALE)) {
        trace_msg(msg, len, "channel %s: FLAC needs a scale in (0, %g], got %g", c->name,
                  TORSIO_TRACE_MAX_SCALE, c->scale);
        return -1;
    }
    return 0;
}

torsio_trace_writer *torsio_trace_writer_open(const char *path, double fs, int nch,
                                              const torsio_trace_chan *ch, int *err, char *msg,
                                              size_t len)
{
    int dummy;
    if (!err)
        err = &dummy;
    *err = TORSIO_TRACE_ERR_ARG;
    if (!path || !ch || nch < 1 || nch > TORSIO_TRACE_MAX_CHANNELS) {
        trace_msg(msg, len, "NULL path or channels, or a channel count outside 1..%d",
                  TORSIO_TRACE_MAX_CHANNELS);
        return NULL;
    }
    if (!(fs >= 1.0 && fs <= TORSIO_TRACE_MAX_RATE) || fs != floor(fs)) {
        trace_msg(msg, len, "%s: sample rate %g Hz: a trace needs a whole number of Hz in 1..%d",
                  path, fs, TORSIO_TRACE_MAX_RATE);
        return NULL;
    }
    int flac = trace_has_suffix(path, ".flac");
    if (!flac && !trace_has_suffix(path, ".wav")) {
        trace_msg(msg, len, "%s: output must end in .flac or .wav", path);
        *err = TORSIO_TRACE_ERR_FORMAT;
        return NULL;
    }
    if (strlen(path) > 3900) {
        trace_msg(msg, len, "%s: path too long", path);
        return NULL;
    }
    for (int j = 0; j < nch; j++) {
        if (check_chan(&ch[j], j, flac, msg, len) != 0)
            return NULL;
        for (int i = 0; i < j; i++)
            if (strcmp(ch[i].name, ch[j].name) == 0) {
                trace_msg(msg, len, "channel name %s given twice", ch[j].name);
                return NULL;
            }
    }
    torsio_trace_writer *w = calloc(1, sizeof *w);
    if (!w) {
        trace_msg(msg, len, "out of memory");
        *err = TORSIO_TRACE_ERR_NOMEM;
        return NULL;
    }
    for (int f = 0; f <= MAX_AUDIO; f++)
        w->slot[f] = -1;
    for (int f = 0; f < MAX_AUDIO; f++)
        w->io[f].fd = -1;
    w->flac = flac;
    w->fs = fs;
    w->nch = nch;
    w->nfiles = flac ? (nch + FLAC_MAX_CH - 1) / FLAC_MAX_CH : 1;
    w->names = calloc((size_t)nch, sizeof *w->names);
    w->units = calloc((size_t)nch, sizeof *w->units);
    w->scale = calloc((size_t)nch, sizeof *w->scale);
    w->inv = calloc((size_t)nch, sizeof *w->inv);
    w->clipped = calloc((size_t)nch, sizeof *w->clipped);
    if (flac)
        w->ibuf = malloc((size_t)CHUNK * FLAC_MAX_CH * sizeof *w->ibuf);
    else
        w->buf = malloc((size_t)CHUNK * (size_t)nch * sizeof *w->buf);
    if (!w->names || !w->units || !w->scale || !w->inv || !w->clipped ||
        (flac ? !w->ibuf : !w->buf)) {
        torsio_trace_writer_abort(w);
        trace_msg(msg, len, "out of memory");
        *err = TORSIO_TRACE_ERR_NOMEM;
        return NULL;
    }
    for (int j = 0; j < nch; j++) {
        snprintf(w->names[j], sizeof w->names[j], "%s", ch[j].name);
        snprintf(w->units[j], sizeof w->units[j], "%s", ch[j].unit ? ch[j].unit : "");
        w->scale[j] = flac ? ch[j].scale : 1.0; /* float WAV holds physical values */
        int e;
        w->inv[j] = frexp(w->scale[j], &e) == 0.5 ? 1.0 / w->scale[j] : 0.0;
    }
    snprintf(w->final[0], sizeof w->final[0], "%s", path);
    for (int f = 1; f < w->nfiles; f++)
        aux_path(path, f, w->final[f], sizeof w->final[f]);
    torsio_trace_sidecar_path(path, w->final[w->nfiles], sizeof w->final[w->nfiles]);

    torsio_trace_clean_stale(path);
    *err = TORSIO_TRACE_ERR_IO;
    for (int f = 0; f < w->nfiles; f++) {
        tmp_name(w->final[f], w->tmp[f]);
        int c0, nc = file_channels(w, f, &c0);
        w->slot[f] = reg_add(w->tmp[f]);
        char *text = embedded_text(w, f);
        char sw[96];
        snprintf(sw, sizeof sw, "torsio %s (%s)", TORSIO_TRACE_VERSION, TORSIO_TRACE_COMMIT);
        if (!text) {
            trace_msg(msg, len, "%s: out of memory", w->tmp[f]);
            torsio_trace_writer_abort(w);
            return NULL;
        }
        if (flac) {
            int bad = flac_begin(w, f, nc, text, sw, msg, len);
            free(text);
            if (bad) {
                torsio_trace_writer_abort(w);
                return NULL;
            }
            continue;
        }
        SF_INFO info;
        memset(&info, 0, sizeof info);
        info.samplerate = (int)fs;
        info.channels = nc;
        info.format = SF_FORMAT_WAVEX | SF_FORMAT_FLOAT;
        errno = 0;
        w->sf[f] = sf_open(w->tmp[f], SFM_WRITE, &info);
        if (!w->sf[f]) {
            int e = errno;
            trace_msg(msg, len, "cannot create %s: %s", w->tmp[f],
                      e ? strerror(e) : sf_strerror(NULL));
            free(text);
            torsio_trace_writer_abort(w);
            return NULL;
        }
        sf_command(w->sf[f], SFC_SET_ADD_PEAK_CHUNK, NULL, SF_FALSE); /* it has a time stamp */
        if (sf_set_string(w->sf[f], SF_STR_COMMENT, text) != 0 ||
            sf_set_string(w->sf[f], SF_STR_SOFTWARE, sw) != 0) {
            trace_msg(msg, len, "%s: cannot embed the channel description: %s", w->tmp[f],
                      sf_strerror(w->sf[f]));
            free(text);
            torsio_trace_writer_abort(w);
            return NULL;
        }
        free(text);
    }
    tmp_name(w->final[w->nfiles], w->tmp[w->nfiles]);
    *err = 0;
    return w;
}

/* Sample k of channel c of a block given either interleaved (frames, nch per frame) or as one
 * array per channel (ch). */
typedef struct wsrc {
    const float *frames;
    const float *const *ch;
    int nch;
} wsrc;

static inline float wsrc_at(const wsrc *s, int c, int64_t k)
{
    return s->ch ? s->ch[c][k] : s->frames[k * s->nch + c];
}

/* x / scale (given as x) clipped to the largest 24-bit sample (NaN stored as 0, both counted),
 * rounded to float, then to the nearest of 2^-23 steps: the samples libsndfile's clipping float
 * conversion gave (f2flac24_clip_array). */
static inline int32_t to24(double x, int64_t *clip)
{
    if (!(fabs(x) <= FULL_SCALE)) {
        (*clip)++;
        x = isnan(x) ? 0.0 : (x > 0 ? FULL_SCALE : -FULL_SCALE);
    }
    float v = (float)x * 8388608.0f;
    return v >= 8388607.0f ? 8388607 : v <= -8388608.0f ? -8388608 : (int32_t)lrintf(v);
}

/* The same for a channel with a power-of-two scale, four samples at a time: v = x (2^23 / scale)
 * in float is exactly the float x / scale times 2^23 (scaling a float by a power of two is exact,
 * and where x / scale would be below float's normal range both give 0), |v| <= 2^23 - 1 exactly
 * where |x / scale| <= FULL_SCALE (NaN fails both), and SSE2's conversion rounds to nearest even,
 * as lrintf does; a group with a sample beyond goes through to24. Returns the samples done (a
 * multiple of 4; the caller does the rest). */
static int64_t to24_pow2(const float *x, int64_t n, double inv, int32_t *out, int64_t *clip)
{
    int64_t k = 0;
#ifdef __SSE2__
    const __m128 m = _mm_set1_ps((float)(inv * 8388608.0));
    const __m128 lim = _mm_set1_ps(8388607.0f);
    const __m128 abs = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    for (; k + 4 <= n; k += 4) {
        __m128 v = _mm_mul_ps(_mm_loadu_ps(x + k), m);
        if (_mm_movemask_ps(_mm_cmple_ps(_mm_and_ps(v, abs), lim)) == 0xf)
            _mm_storeu_si128((__m128i *)(void *)(out + k), _mm_cvtps_epi32(v));
        else
            for (int j = 0; j < 4; j++)
                out[k + j] = to24((double)x[k + j] * inv, clip);
    }
#else
    (void)x;
    (void)n;
    (void)inv;
    (void)out;
    (void)clip;
#endif
    return k;
}

static int writer_block(torsio_trace_writer *w, const wsrc *src, int64_t n, char *msg, size_t len)
{
    if (w->failed) {
        trace_msg(msg, len, "%s: an earlier write failed", w->final[0]);
        return TORSIO_TRACE_ERR_IO;
    }
    for (int64_t k0 = 0; k0 < n; k0 += CHUNK) {
        int64_t nk = n - k0 < CHUNK ? n - k0 : CHUNK;
        for (int f = 0; f < w->nfiles; f++) {
            int c0, nc = file_channels(w, f, &c0);
            if (w->flac) {
                /* 24-bit samples, channel by channel (to24) */
                const FLAC__int32 *ptr[FLAC_MAX_CH];
                for (int c = 0; c < nc; c++) {
                    int32_t *ib = w->ibuf + (size_t)c * CHUNK;
                    const double inv = w->inv[c0 + c], sc = w->scale[c0 + c];
                    int64_t clip = 0, k = 0;
                    if (src->ch && inv != 0.0)
                        k = to24_pow2(src->ch[c0 + c] + k0, nk, inv, ib, &clip);
                    for (; k < nk; k++) {
                        double x = wsrc_at(src, c0 + c, k0 + k);
                        ib[k] = to24(inv != 0.0 ? x * inv : x / sc, &clip);
                    }
                    w->clipped[c0 + c] += clip;
                    ptr[c] = ib;
                }
                if (!FLAC__stream_encoder_process(w->enc[f], ptr, (uint32_t)nk)) {
                    trace_msg(msg, len, "%s: write failed: %s", w->tmp[f], flac_why(w, f));
                    w->failed = 1;
                    return TORSIO_TRACE_ERR_IO;
                }
                continue;
            }
            for (int64_t k = 0; k < nk; k++)
                for (int c = 0; c < nc; c++)
                    w->buf[k * nc + c] = wsrc_at(src, c0 + c, k0 + k);
            errno = 0;
            if (sf_writef_float(w->sf[f], w->buf, nk) != nk) {
                int e = errno;
                trace_msg(msg, len, "%s: write failed: %s", w->tmp[f],
                          e ? strerror(e) : sf_strerror(w->sf[f]));
                w->failed = 1;
                return TORSIO_TRACE_ERR_IO;
            }
        }
    }
    w->frames += n;
    return 0;
}

int torsio_trace_writer_write(torsio_trace_writer *w, const float *frames, int64_t n, char *msg,
                              size_t len)
{
    if (!w || (!frames && n > 0) || n < 0) {
        trace_msg(msg, len, "NULL writer or frames, or a negative count");
        return TORSIO_TRACE_ERR_ARG;
    }
    wsrc src = {frames, NULL, w->nch};
    return writer_block(w, &src, n, msg, len);
}

int torsio_trace_writer_write_planar(torsio_trace_writer *w, const float *const *ch, int64_t n,
                                     char *msg, size_t len)
{
    if (!w || (!ch && n > 0) || n < 0) {
        trace_msg(msg, len, "NULL writer or channels, or a negative count");
        return TORSIO_TRACE_ERR_ARG;
    }
    for (int c = 0; c < w->nch && n > 0; c++)
        if (!ch[c]) {
            trace_msg(msg, len, "channel %d: no data", c);
            return TORSIO_TRACE_ERR_ARG;
        }
    wsrc src = {NULL, ch, w->nch};
    return writer_block(w, &src, n, msg, len);
}

int64_t torsio_trace_writer_clipped(const torsio_trace_writer *w, int channel)
{
    if (!w || channel < 0 || channel >= w->nch)
        return -1;
    return w->clipped[channel];
}

static char *sidecar_text(const torsio_trace_writer *w, const cJSON *meta)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "format", TORSIO_TRACE_FORMAT);
    cJSON_AddStringToObject(root, "version", TORSIO_TRACE_VERSION);
    cJSON_AddStringToObject(root, "commit", TORSIO_TRACE_COMMIT);
    cJSON_AddNumberToObject(root, "sample_rate", w->fs);
    cJSON_AddNumberToObject(root, "frames", (double)w->frames);
    int c0, nmain = file_channels(w, 0, &c0);
    cJSON_AddItemToObject(root, "channels", chan_array(w, 0, nmain, 1));
    if (w->nfiles > 1) {
        cJSON *ex = cJSON_AddArrayToObject(root, "extra_files");
        for (int f = 1; f < w->nfiles; f++) {
            int nc = file_channels(w, f, &c0);
            cJSON *o = cJSON_CreateObject();
            cJSON_AddStringToObject(o, "file", base_of(w->final[f]));
            cJSON_AddItemToObject(o, "channels", chan_array(w, c0, nc, 1));
            cJSON_AddItemToArray(ex, o);
        }
    }
    if (meta)
        for (const cJSON *m = meta->child; m; m = m->next)
            if (!cJSON_GetObjectItemCaseSensitive(root, m->string))
                cJSON_AddItemToObject(root, m->string, cJSON_Duplicate(m, 1));
    char *out = cJSON_Print(root);
    cJSON_Delete(root);
    return out;
}

static int write_text_file(const char *path, const char *text, char *msg, size_t len)
{
    FILE *fp = fopen(path, "wb");
    if (!fp) {
        trace_msg(msg, len, "cannot create %s: %s", path, strerror(errno));
        return -1;
    }
    size_t tl = strlen(text);
    int bad = fwrite(text, 1, tl, fp) != tl || fputc('\n', fp) == EOF || fflush(fp) != 0;
    int e = errno;
    if (fclose(fp) != 0 && !bad) {
        bad = 1;
        e = errno;
    }
    if (bad) {
        trace_msg(msg, len, "%s: write failed: %s", path, strerror(e));
        return -1;
    }
    return 0;
}

/* Files the trace now at path lists besides the main file and its sidecar (aux files), as full
 * paths; also a legacy "<stem>.json" sidecar of a FLAC trace with aux files (it cannot belong to
 * a WAV). Returns the count (at most max). */
static int old_listed(const char *path, char (*out)[PATH_CAP], int max, char *legacy, size_t llen)
{
    int n = 0;
    char side[2][PATH_CAP];
    torsio_trace_sidecar_path(path, side[0], sizeof side[0]);
    trace_legacy_sidecar_path(path, side[1], sizeof side[1]);
    legacy[0] = '\0';
    const char *b = base_of(path);
    for (int s = 0; s < 2; s++) {
        cJSON *root = trace_load_json(side[s], NULL, NULL, NULL, 0);
        const cJSON *fmt = cJSON_GetObjectItemCaseSensitive(root, "format");
        const cJSON *ex = cJSON_GetObjectItemCaseSensitive(root, "extra_files");
        if (cJSON_IsString(fmt) && strcmp(fmt->valuestring, TORSIO_TRACE_FORMAT) == 0 &&
            cJSON_IsArray(ex)) {
            if (s == 1 && cJSON_GetArraySize(ex) > 0 && trace_has_suffix(path, ".flac"))
                snprintf(legacy, llen, "%s", side[1]);
            for (const cJSON *e = ex->child; e && n < max; e = e->next) {
                const cJSON *f = cJSON_GetObjectItemCaseSensitive(e, "file");
                if (!cJSON_IsString(f) || strchr(f->valuestring, '/') || !f->valuestring[0] ||
                    strcmp(f->valuestring, ".") == 0 || strcmp(f->valuestring, "..") == 0)
                    continue;
                if (s == 1 && !legacy[0])
                    continue;
                snprintf(out[n++], PATH_CAP, "%.*s%.200s", (int)(b - path), path, f->valuestring);
            }
        }
        cJSON_Delete(root);
    }
    return n;
}

/* Put every temporary in place (see the file comment). */
static int commit_files(torsio_trace_writer *w, char *msg, size_t len)
{
    int nf = w->nfiles + 1;
    char old[MAX_AUDIO * 2][PATH_CAP], legacy[PATH_CAP];
    int nold = old_listed(w->final[0], old, MAX_AUDIO * 2, legacy, sizeof legacy);
    char bak[MAX_AUDIO + 1][TMP_CAP];
    int has_bak[MAX_AUDIO + 1] = {0}, bslot[MAX_AUDIO + 1];
    int rc = 0;
    for (int f = 0; f < nf; f++) {
        bslot[f] = -1;
        snprintf(bak[f], sizeof bak[f], "%s.old%ld", w->final[f], (long)getpid());
        struct stat st;
        if (lstat(w->final[f], &st) != 0)
            continue;
        if (S_ISDIR(st.st_mode)) {
            trace_msg(msg, len, "cannot replace %s: it is a directory", w->final[f]);
            rc = TORSIO_TRACE_ERR_IO;
            break;
        }
        unlink(bak[f]);
        if (link(w->final[f], bak[f]) != 0) {
            trace_msg(msg, len, "cannot keep the previous %s while replacing it: %s", w->final[f],
                      strerror(errno));
            rc = TORSIO_TRACE_ERR_IO;
            break;
        }
        has_bak[f] = 1;
        bslot[f] = reg_add(bak[f]);
    }
    int done = 0;
    for (int f = 0; f < nf && !rc; f++, done++)
        if (rename_fn(w->tmp[f], w->final[f]) != 0) {
            trace_msg(msg, len, "cannot put %s in place: %s (the previous trace is kept)",
                      w->final[f], strerror(errno));
            rc = TORSIO_TRACE_ERR_IO;
            break;
        }
    if (rc) {
        for (int g = 0; g < done; g++) { /* back to the previous version */
            if (has_bak[g])
                rename(bak[g], w->final[g]);
            else
                unlink(w->final[g]);
        }
    }
    for (int f = 0; f < nf; f++) {
        if (has_bak[f])
            unlink(bak[f]);
        reg_del(bslot[f]);
    }
    if (rc)
        return rc;
    for (int k = 0; k < nold; k++) {
        int keep = 0;
        for (int f = 0; f < nf; f++)
            keep |= strcmp(old[k], w->final[f]) == 0;
        if (!keep)
            unlink(old[k]);
    }
    if (legacy[0])
        unlink(legacy);
    return 0;
}

int torsio_trace_writer_commit(torsio_trace_writer *w, const char *meta_json, char *msg, size_t len)
{
    if (!w) {
        trace_msg(msg, len, "NULL writer");
        return TORSIO_TRACE_ERR_ARG;
    }
    int rc = 0;
    cJSON *meta = NULL;
    if (w->failed) {
        trace_msg(msg, len, "%s: an earlier write failed", w->final[0]);
        rc = TORSIO_TRACE_ERR_IO;
    } else if (w->frames < 1) {
        trace_msg(msg, len, "%s: no frames written", w->final[0]);
        rc = TORSIO_TRACE_ERR_ARG;
    } else if (meta_json) {
        char jmsg[512];
        meta = trace_parse_json(meta_json, strlen(meta_json), "metadata", jmsg, sizeof jmsg);
        if (!cJSON_IsObject(meta)) {
            trace_msg(msg, len, "%s: %s", w->final[0], meta ? "metadata is not an object" : jmsg);
            rc = TORSIO_TRACE_ERR_JSON;
        }
    }
    for (int f = 0; f < w->nfiles; f++) {
        if (w->flac) {
            char m2[600];
            if (!rc && flac_finish(w, f, m2, sizeof m2) != 0) {
                trace_msg(msg, len, "%s", m2);
                rc = TORSIO_TRACE_ERR_IO;
            }
            continue;
        }
        errno = 0;
        int bad = w->sf[f] ? sf_close(w->sf[f]) : 0;
        w->sf[f] = NULL;
        if (bad && !rc) {
            trace_msg(msg, len, "%s: close failed: %s", w->tmp[f],
                      errno ? strerror(errno) : sf_error_number(bad));
            rc = TORSIO_TRACE_ERR_IO;
        }
    }
    if (!rc) {
        w->slot[w->nfiles] = reg_add(w->tmp[w->nfiles]);
        char *text = sidecar_text(w, meta);
        if (!text) {
            trace_msg(msg, len, "out of memory");
            rc = TORSIO_TRACE_ERR_NOMEM;
        } else if (write_text_file(w->tmp[w->nfiles], text, msg, len) != 0) {
            rc = TORSIO_TRACE_ERR_IO;
        }
        free(text);
    }
    cJSON_Delete(meta);
    if (!rc)
        rc = commit_files(w, msg, len);
    torsio_trace_writer_abort(w); /* removes what is left of the temporaries */
    return rc;
}

/* ---- whole-trace writer ------------------------------------------------------------------- */

double torsio_trace_auto_scale(const float *x, int64_t n)
{
    double mx = 0.0;
    for (int64_t k = 0; k < n; k++)
        if (fabs(x[k]) > mx && isfinite(x[k]))
            mx = fabs(x[k]);
    return torsio_trace_scale_of_peak(mx);
}

double torsio_trace_scale_of_peak(double mx)
{
    if (!(mx > 0.0) || !isfinite(mx))
        return 1.0;
    /* Next power of two above the peak: stored values stay inside [-1, 1) and the scale is a
     * short exact number in the sidecar. */
    int e;
    frexp(mx, &e);
    double s = ldexp(1.0, e);
    if (s <= mx * (1.0 + 1e-6))
        s *= 2.0;
    return s;
}

int torsio_trace_write(const char *path, double fs, int64_t frames, int nch,
                       const torsio_trace_chan *ch, const float *const *data, const char *meta_json,
                       char *msg, size_t len)
{
    if (!path || !ch || !data || nch < 1 || nch > TORSIO_TRACE_MAX_CHANNELS || frames < 1) {
        trace_msg(msg, len, "NULL or inconsistent argument");
        return TORSIO_TRACE_ERR_ARG;
    }
    torsio_trace_chan c[TORSIO_TRACE_MAX_CHANNELS];
    for (int j = 0; j < nch; j++) {
        c[j] = ch[j];
        if (!(c[j].scale > 0.0))
            c[j].scale = data[j] ? torsio_trace_auto_scale(data[j], frames) : 1.0;
        if (!data[j]) {
            trace_msg(msg, len, "channel %d: no data", j);
            return TORSIO_TRACE_ERR_ARG;
        }
    }
    int rc;
    torsio_trace_writer *w = torsio_trace_writer_open(path, fs, nch, c, &rc, msg, len);
    if (!w)
        return rc;
    rc = torsio_trace_writer_write_planar(w, data, frames, msg, len);
    if (rc) {
        torsio_trace_writer_abort(w);
        return rc;
    }
    return torsio_trace_writer_commit(w, meta_json, msg, len);
}

/* ---- outputs against inputs --------------------------------------------------------------- */

int torsio_path_same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    if (!a || !b || stat(a, &sa) != 0 || stat(b, &sb) != 0)
        return 0;
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

int torsio_trace_check_output(const char *path, const char *const *inputs, int n_inputs, char *msg,
                              size_t len)
{
    if (!path || (n_inputs > 0 && !inputs)) {
        trace_msg(msg, len, "NULL output path or inputs");
        return TORSIO_TRACE_ERR_ARG;
    }
    if (!trace_has_suffix(path, ".flac") && !trace_has_suffix(path, ".wav")) {
        trace_msg(msg, len, "%s: output must end in .flac or .wav", path);
        return TORSIO_TRACE_ERR_FORMAT;
    }
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
        trace_msg(msg, len, "%s: output is a directory", path);
        return TORSIO_TRACE_ERR_ARG;
    }
    char dir[PATH_CAP];
    const char *b = base_of(path);
    snprintf(dir, sizeof dir, "%.*s", b == path ? 1 : (int)(b - path), b == path ? "." : path);
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
        trace_msg(msg, len, "%s: output folder %s: %s", path, dir,
                  errno == 0 || S_ISDIR(st.st_mode) ? "not a folder" : strerror(errno));
        return TORSIO_TRACE_ERR_IO;
    }
    if (access(dir, W_OK | X_OK) != 0) {
        trace_msg(msg, len, "%s: output folder %s is not writable: %s", path, dir, strerror(errno));
        return TORSIO_TRACE_ERR_IO;
    }
    /* Every file the write may create, replace or remove. */
    char files[2 * MAX_AUDIO + 3][PATH_CAP], legacy[PATH_CAP];
    int n = 0;
    snprintf(files[n++], PATH_CAP, "%s", path);
    torsio_trace_sidecar_path(path, files[n++], PATH_CAP);
    if (trace_has_suffix(path, ".flac"))
        for (int k = 1; k < MAX_AUDIO; k++)
            aux_path(path, k, files[n++], PATH_CAP);
    n += old_listed(path, files + n, MAX_AUDIO, legacy, sizeof legacy);
    if (legacy[0])
        snprintf(files[n++], PATH_CAP, "%s", legacy);
    for (int i = 0; i < n_inputs; i++)
        for (int k = 0; k < n; k++)
            if (inputs[i] && torsio_path_same_file(inputs[i], files[k])) {
                trace_msg(msg, len, "output %s would replace the input %s: choose another name",
                          files[k], inputs[i]);
                return TORSIO_TRACE_ERR_ARG;
            }
    return 0;
}
