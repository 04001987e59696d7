/* A simulation result written as a trace (torsio/trace.h): the selected channels with their names
 * and units, and the simulator's sidecar metadata (sim_version, the scenario, the drive, labels as
 * intervals, the anti-slip protection's detections and settings, truth figures, solver counts).
 * The file layout itself belongs to the trace library. */

#define _GNU_SOURCE /* O_TMPFILE */
#include "sim_internal.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/uio.h>
#include <unistd.h>

static cJSON *num_or_null(double x)
{
    return isfinite(x) ? cJSON_CreateNumber(x) : cJSON_CreateNull();
}

static char *meta_text(const torsio_sim_result *r)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddNumberToObject(root, "sim_version", TORSIO_SIM_VERSION);
    char *s = torsio_scenario_to_json(&r->scenario);
    cJSON_AddItemToObject(root, "scenario", s ? cJSON_Parse(s) : cJSON_CreateNull());
    free(s);
    s = torsio_drive_to_json(&r->drive);
    cJSON_AddItemToObject(root, "drive", s ? cJSON_Parse(s) : cJSON_CreateNull());
    free(s);
    cJSON *labels = cJSON_AddArrayToObject(root, "labels");
    for (int k = 0; k < r->n_labels; k++) {
        const torsio_sim_label *l = &r->labels[k];
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "kind", l->kind == TORSIO_LABEL_SLIP ? "slip" : "torsion");
        cJSON_AddNumberToObject(o, "start", l->start);
        cJSON_AddNumberToObject(o, "end", l->end);
        cJSON_AddNumberToObject(o, "start_sample", (double)l->start_sample);
        cJSON_AddNumberToObject(o, "end_sample", (double)l->end_sample);
        cJSON_AddItemToArray(labels, o);
    }
    cJSON *as = cJSON_AddObjectToObject(root, "antislip");
    cJSON_AddItemToObject(as, "detect_time", num_or_null(r->antislip_detect_time));
    cJSON_AddItemToObject(as, "detect_times", cJSON_CreateDoubleArray(r->detect_time, r->n_detect));
    cJSON_AddItemToObject(as, "min_torque", num_or_null(r->antislip_min_torque));
    /* The protection's effective settings (the scenario's, else the drive's). */
    const torsio_scenario *sc = &r->scenario;
    const torsio_drive *dr = &r->drive;
    cJSON_AddBoolToObject(as, "enabled", sc->antislip);
    cJSON_AddNumberToObject(as, "w_trigger",
                            sc->as_w_trigger >= 0 ? sc->as_w_trigger : dr->as_w_trigger);
    if (sc->as_use_accel)
        cJSON_AddNumberToObject(as, "a_trigger",
                                sc->as_a_trigger >= 0 ? sc->as_a_trigger : dr->as_a_trigger);
    else
        cJSON_AddNullToObject(as, "a_trigger");
    cJSON_AddNumberToObject(as, "delay", sc->as_delay >= 0 ? sc->as_delay : dr->as_delay);
    cJSON_AddNumberToObject(as, "ramp_down",
                            sc->as_ramp_down >= 0 ? sc->as_ramp_down : dr->as_ramp_down);
    cJSON_AddNumberToObject(as, "w_release",
                            sc->as_w_release >= 0 ? sc->as_w_release : dr->as_w_release);
    cJSON_AddNumberToObject(as, "hold", sc->as_hold >= 0 ? sc->as_hold : dr->as_hold);
    cJSON_AddNumberToObject(as, "ramp_up", sc->as_ramp_up >= 0 ? sc->as_ramp_up : dr->as_ramp_up);
    const torsio_sim_truth *t = &r->truth;
    cJSON *tr = cJSON_AddObjectToObject(root, "truth");
    cJSON_AddItemToObject(tr, "peak_slip_velocity", num_or_null(t->peak_slip_velocity));
    cJSON_AddItemToObject(tr, "mode_freq_pred", num_or_null(t->mode_freq_pred));
    if (t->mode_partner_pred > 0.0) /* only at an avoided crossing (docs/model.md §6.1) */
        cJSON_AddNumberToObject(tr, "mode_partner_pred", t->mode_partner_pred);
    cJSON_AddItemToObject(tr, "mode_freq", num_or_null(t->mode_freq));
    cJSON_AddItemToObject(tr, "peak_axle_amp", num_or_null(t->peak_axle_amp));
    cJSON_AddItemToObject(tr, "peak_axle_amp_t", num_or_null(t->peak_axle_amp_t));
    cJSON_AddItemToObject(tr, "static_axle_torque", num_or_null(t->static_axle_torque));
    cJSON_AddItemToObject(tr, "iq_per_axle", num_or_null(t->iq_per_axle));
    cJSON_AddItemToObject(tr, "iq_per_axle_mech", num_or_null(t->iq_per_axle_mech));
    cJSON_AddItemToObject(tr, "id_per_axle", num_or_null(t->id_per_axle));
    cJSON_AddItemToObject(tr, "iq_per_axle_pred", num_or_null(t->iq_per_axle_pred));
    cJSON_AddItemToObject(tr, "t_drop", num_or_null(t->t_drop));
    cJSON_AddItemToObject(tr, "diq_drop", num_or_null(t->diq_drop));
    cJSON_AddItemToObject(tr, "did_drop", num_or_null(t->did_drop));
    /* What the sensor model added (benchmark oracles: noise floor and the lines to expect). */
    const torsio_sim_sensors *ss = &r->sensors;
    cJSON *sn = cJSON_AddObjectToObject(root, "sensors");
    cJSON_AddNumberToObject(sn, "noise_rms", ss->noise_rms);
    cJSON_AddNumberToObject(sn, "noise_asd", ss->noise_asd);
    cJSON_AddNumberToObject(sn, "quant_rms", ss->quant_rms);
    cJSON *ls = cJSON_AddArrayToObject(sn, "lines");
    static const char *const kinds[] = {"inverter", "offset", "gain", "stationary"};
    for (int k = 0; k < ss->n_lines; k++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "kind", kinds[ss->line[k].kind]);
        cJSON_AddNumberToObject(o, "harmonic", ss->line[k].harmonic);
        cJSON_AddNumberToObject(o, "amp", ss->line[k].amp);
        if (ss->line[k].kind == TORSIO_IFLINE_GAIN)
            cJSON_AddNumberToObject(o, "amp_per_A", ss->line[k].rel);
        if (ss->line[k].kind == TORSIO_IFLINE_STATIONARY)
            cJSON_AddNumberToObject(o, "hz", ss->line[k].hz);
        cJSON_AddItemToArray(ls, o);
    }
    cJSON *st = cJSON_AddObjectToObject(root, "solver");
    cJSON_AddNumberToObject(st, "steps", (double)r->stats.steps);
    cJSON_AddNumberToObject(st, "rhs_evals", (double)r->stats.rhs_evals);
    cJSON_AddNumberToObject(st, "jac_evals", (double)r->stats.jac_evals);
    cJSON_AddNumberToObject(st, "reinits", (double)r->stats.reinits);
    cJSON_AddNumberToObject(st, "roots", (double)r->stats.roots);
    char *out = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return out;
}

static int sim_code(int trace_rc)
{
    switch (trace_rc) {
    case TORSIO_TRACE_OK: return 0;
    case TORSIO_TRACE_ERR_IO: return TORSIO_SIM_ERR_IO;
    case TORSIO_TRACE_ERR_JSON: return TORSIO_SIM_ERR_JSON;
    case TORSIO_TRACE_ERR_NOMEM: return TORSIO_SIM_ERR_NOMEM;
    case TORSIO_TRACE_ERR_FORMAT: return TORSIO_SIM_ERR_FORMAT;
    default: return TORSIO_SIM_ERR_ARG;
    }
}

int torsio_sim_write(const torsio_sim_result *r, const char *path, char *msg, size_t len)
{
    if (!r || !path) {
        sim_msg(msg, len, "NULL argument");
        return TORSIO_SIM_ERR_ARG;
    }
    torsio_trace_chan ch[TORSIO_CH_COUNT];
    const float *data[TORSIO_CH_COUNT];
    int nsel = 0;
    for (int k = 0; k < TORSIO_CH_COUNT; k++)
        if (r->data[k] && torsio_sim_channel_selected(&r->scenario, k)) {
            ch[nsel].name = torsio_sim_channel_name(k);
            ch[nsel].unit = torsio_sim_channel_unit(k);
            ch[nsel].scale = 0.0;
            data[nsel++] = r->data[k];
        }
    if (nsel == 0) {
        sim_msg(msg, len, "no channels selected");
        return TORSIO_SIM_ERR_ARG;
    }
    char *meta = meta_text(r);
    if (!meta) {
        sim_msg(msg, len, "out of memory");
        return TORSIO_SIM_ERR_NOMEM;
    }
    int rc = torsio_trace_write(path, r->fs, r->frames, nsel, ch, data, meta, msg, len);
    free(meta);
    return sim_code(rc);
}

/* ---- streaming: run into a spool, encode at the end -----------------------------------------
 * The spool holds the selected channels block after block, each block channel after channel
 * (what the post-processing hands over, written from its arrays with writev: no copy in user
 * space); every block has sp->B frames but the last. It is read back in chunks of RD frames, one
 * pread per channel, into one array per channel for the writer. */

#define RD 4096 /* frames per read-back chunk: the encoders take them in 4096s */

typedef struct spool {
    int fd;
    int nsel;
    int sel[TORSIO_CH_COUNT];
    double peak[TORSIO_CH_COUNT];
    int64_t B;   /* frames of every block but the last */
    int short_b; /* a block shorter than B was written (it must be the last) */
    int64_t frames;
} spool;

static int spool_sink(void *ud, int64_t k0, int64_t n, float *const *ch, char *msg, size_t len)
{
    (void)k0;
    spool *sp = ud;
    const int ns = sp->nsel;
    if (sp->B == 0)
        sp->B = n;
    if (sp->short_b || n > sp->B) {
        sim_msg(msg, len, "internal error: spool block of %lld frames after one of %lld",
                (long long)n, (long long)sp->B);
        return TORSIO_SIM_ERR_ARG;
    }
    sp->short_b = n < sp->B;
    struct iovec iov[TORSIO_CH_COUNT];
    size_t total = 0;
    for (int j = 0; j < ns; j++) {
        const float *x = ch[sp->sel[j]];
        double mx = sp->peak[j];
        for (int64_t k = 0; k < n; k++)
            if (fabs(x[k]) > mx && isfinite(x[k]))
                mx = fabs(x[k]);
        sp->peak[j] = mx;
        iov[j].iov_base = (void *)x;
        iov[j].iov_len = (size_t)n * sizeof(float);
        total += iov[j].iov_len;
    }
    /* writev may write less than asked: the rest one array at a time */
    ssize_t wr;
    do
        wr = writev(sp->fd, iov, ns);
    while (wr < 0 && errno == EINTR);
    if (wr < 0) {
        sim_msg(msg, len, "spool file beside the output: %s", strerror(errno));
        return TORSIO_SIM_ERR_IO;
    }
    size_t done = (size_t)wr;
    for (int j = 0; j < ns && done < total; j++) {
        if (done >= iov[j].iov_len) {
            done -= iov[j].iov_len;
            total -= iov[j].iov_len;
            continue;
        }
        const char *b = (const char *)iov[j].iov_base + done;
        size_t left = iov[j].iov_len - done;
        total -= iov[j].iov_len;
        done = 0;
        while (left > 0) {
            ssize_t k = write(sp->fd, b, left);
            if (k < 0 && errno == EINTR)
                continue;
            if (k <= 0) {
                sim_msg(msg, len, "spool file beside the output: %s",
                        k < 0 ? strerror(errno) : "no space");
                return TORSIO_SIM_ERR_IO;
            }
            b += k;
            left -= (size_t)k;
        }
    }
    sp->frames += n;
    return 0;
}

/* Frames [k, k + n) of every channel (within one block) into out[j] (RD floats each). */
static int spool_read(const spool *sp, int64_t k, int64_t n, float *const *out)
{
    int64_t b = k / sp->B, nb = sp->frames - b * sp->B < sp->B ? sp->frames - b * sp->B : sp->B;
    off_t base = (off_t)(b * sp->B) * sp->nsel * (off_t)sizeof(float);
    for (int j = 0; j < sp->nsel; j++) {
        off_t off = base + ((off_t)j * nb + (k - b * sp->B)) * (off_t)sizeof(float);
        char *dst = (char *)out[j];
        size_t left = (size_t)n * sizeof(float);
        while (left > 0) {
            ssize_t r = pread(sp->fd, dst, left, off);
            if (r < 0 && errno == EINTR)
                continue;
            if (r <= 0) {
                if (r == 0)
                    errno = 0;
                return -1;
            }
            dst += r;
            off += r;
            left -= (size_t)r;
        }
    }
    return 0;
}

/* An anonymous file in the output's folder (same file system as the output, not /tmp, which may
 * be memory): O_TMPFILE, else a named temporary unlinked at once. */
static int spool_open(const char *path, char *msg, size_t len)
{
    char dir[4096];
    const char *sl = strrchr(path, '/');
    if (sl)
        snprintf(dir, sizeof dir, "%.*s", (int)(sl - path) + (sl == path), path);
    else
        snprintf(dir, sizeof dir, ".");
    int fd = -1;
#ifdef O_TMPFILE
    fd = open(dir, O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
#endif
    if (fd < 0) {
        char tmpl[4200];
        snprintf(tmpl, sizeof tmpl, "%s/.torsio-spool-XXXXXX", dir);
        fd = mkstemp(tmpl);
        if (fd >= 0)
            unlink(tmpl);
    }
    if (fd < 0)
        sim_msg(msg, len, "%s: cannot create a spool file there: %s", dir, strerror(errno));
    return fd;
}

int torsio_sim_run_write(const torsio_drive *d, const torsio_scenario *sc, const char *path,
                         torsio_sim_result **out, char *msg, size_t len)
{
    if (out)
        *out = NULL;
    if (!sc || !path) {
        sim_msg(msg, len, "NULL argument");
        return TORSIO_SIM_ERR_ARG;
    }
    spool sp;
    memset(&sp, 0, sizeof sp);
    torsio_trace_chan ch[TORSIO_CH_COUNT];
    for (int k = 0; k < TORSIO_CH_COUNT; k++)
        if (torsio_sim_channel_selected(sc, k)) {
            ch[sp.nsel].name = torsio_sim_channel_name(k);
            ch[sp.nsel].unit = torsio_sim_channel_unit(k);
            sp.sel[sp.nsel++] = k;
        }
    if (sp.nsel == 0) {
        sim_msg(msg, len, "no channels selected");
        return TORSIO_SIM_ERR_ARG;
    }
    sp.fd = spool_open(path, msg, len);
    if (sp.fd < 0)
        return TORSIO_SIM_ERR_IO;
    torsio_sim_result *r = NULL;
    int rc = sim_run_core(d, sc, 0, spool_sink, &sp, &r, msg, len);
    char *meta = rc == 0 ? meta_text(r) : NULL;
    if (rc == 0 && !meta) {
        sim_msg(msg, len, "out of memory");
        rc = TORSIO_SIM_ERR_NOMEM;
    }
    torsio_trace_writer *w = NULL;
    if (rc == 0) {
        for (int j = 0; j < sp.nsel; j++)
            ch[j].scale = torsio_trace_scale_of_peak(sp.peak[j]);
        int trc = 0;
        w = torsio_trace_writer_open(path, r->fs, sp.nsel, ch, &trc, msg, len);
        if (!w)
            rc = sim_code(trc);
    }
    float *rb = rc == 0 ? malloc((size_t)RD * (size_t)sp.nsel * sizeof(float)) : NULL;
    float *rch[TORSIO_CH_COUNT];
    if (rc == 0 && !rb) {
        sim_msg(msg, len, "out of memory");
        rc = TORSIO_SIM_ERR_NOMEM;
    }
    for (int j = 0; rb && j < sp.nsel; j++)
        rch[j] = rb + (size_t)j * RD;
    for (int64_t k = 0; rc == 0 && k < sp.frames;) {
        /* a chunk within one block */
        int64_t in_b = sp.B - k % sp.B;
        int64_t want = sp.frames - k < RD ? sp.frames - k : RD;
        if (want > in_b)
            want = in_b;
        if (spool_read(&sp, k, want, rch) != 0) {
            sim_msg(msg, len, "spool file beside the output: %s",
                    errno ? strerror(errno) : "shorter than written");
            rc = TORSIO_SIM_ERR_IO;
            break;
        }
        rc = sim_code(
            torsio_trace_writer_write_planar(w, (const float *const *)rch, want, msg, len));
        k += want;
    }
    free(rb);
    if (w) {
        if (rc == 0)
            rc = sim_code(torsio_trace_writer_commit(w, meta, msg, len));
        else
            torsio_trace_writer_abort(w);
    }
    free(meta);
    close(sp.fd);
    if (rc == 0 && out)
        *out = r;
    else
        torsio_sim_result_free(r);
    return rc;
}
