/* The detectors under test behind one interface: torsio's streaming detector (i1q alone, and
 * with i1d and i1q*), the two baselines of baselines.c, and the simulator's speed-based
 * protection, whose recorded detection times stand as its slip flags. */
#include "bench_internal.h"
#include "torsio/phase.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *const bench_det_name[BENCH_NDET] = {
    "torsio", "torsio-dq", "bandpass", "stft", "protection", "torsio-phases", "torsio-lines"};
const char *const bench_det_what[BENCH_NDET] = {
    "torsio's detector, i1q alone",
    "torsio's detector, i1q + i1d + i1q*",
    "band-pass around the predicted mode + 50 ms RMS + threshold",
    "STFT peak (0.4 s Hann, 50 ms hop) in 40-80 Hz + threshold, no linear model",
    "the simulator's speed-based anti-slip protection (its detection times)",
    "torsio's detector on i1q and f1 rebuilt from the phase currents i1a, i1b, i1c (--phases)",
    "torsio's detector, i1q alone, the trace's stationary sensor lines (sidecar sensors.lines) "
    "listed as known lines (torsio detect --lines)"};

const char *torsio_bench_detector_names(void)
{
    return "torsio,torsio-dq,bandpass,stft,protection,torsio-phases,torsio-lines";
}

int bench_det_select(const char *list, int sel[BENCH_NDET], char *msg, size_t len)
{
    for (int k = 0; k < BENCH_NDET; k++)
        sel[k] = list == NULL;
    if (!list)
        return 0;
    char buf[512];
    snprintf(buf, sizeof buf, "%s", list);
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        int found = -1;
        for (int k = 0; k < BENCH_NDET; k++)
            if (strcmp(tok, bench_det_name[k]) == 0)
                found = k;
        if (found < 0) {
            bench_msg(msg, len, "unknown detector '%s' (known: %s)", tok,
                      torsio_bench_detector_names());
            return -1;
        }
        sel[found] = 1;
    }
    return 0;
}

int bench_flags_push(bench_flags *f, const torsio_bench_flag *x)
{
    if (f->n == f->cap) {
        int c = f->cap ? 2 * f->cap : 32;
        torsio_bench_flag *g = realloc(f->v, sizeof *g * (size_t)c);
        if (!g)
            return -1;
        f->v = g;
        f->cap = c;
    }
    f->v[f->n++] = *x;
    return 0;
}

void bench_flags_free(bench_flags *f)
{
    free(f->v);
    free(f->unx);
    memset(f, 0, sizeof *f);
}

static int kind_of(int ev_kind)
{
    return ev_kind == TORSIO_EV_TORSION ? TORSIO_BENCH_TORSION
                                        : (ev_kind == TORSIO_EV_SLIP ? TORSIO_BENCH_SLIP : -1);
}

#define CHUNK 4096
#define EVCAP 256

int bench_flag_unexplained(const bench_flags *f, int k)
{
    return f->unx && k >= 0 && k < f->ucap && f->unx[k];
}

/* Mark flag k unexplained (grows the parallel array). */
static int mark_unexplained(bench_flags *f, int k)
{
    if (k >= f->ucap) {
        int c = f->cap > k ? f->cap : k + 1;
        unsigned char *u = realloc(f->unx, (size_t)c);
        if (!u)
            return -1;
        memset(u + f->ucap, 0, (size_t)(c - f->ucap));
        f->unx = u;
        f->ucap = c;
    }
    f->unx[k] = 1;
    return 0;
}

/* Feed nin channels of n frames to the detector in chunks of CHUNK (with f1: ending on the
 * f1_step grid, where f1[k] is handed over as the stator frequency), flags appended to out. */
static int feed(torsio_detector *d, const float *const *ch, int nin, int64_t n, const float *f1,
                int64_t f1_step, bench_flags *out, char *msg, size_t len)
{
    float *fr = malloc(sizeof(float) * CHUNK * 3);
    torsio_event *ev = malloc(sizeof(torsio_event) * EVCAP);
    /* raised flags by event id, completed at CLEARED */
    int open_idx[64];
    uint64_t open_id[64];
    int nopen = 0, rc = 0;
    if (!fr || !ev) {
        bench_msg(msg, len, "out of memory");
        rc = -1;
    }
    /* every sample is fed and the detector flushed at the end, as torsio detect does: a flag
     * still raised at the end is cleared there (its final estimates and an unexplained mark
     * come with the CLEARED report) */
    for (int64_t i = 0, step = CHUNK; rc == 0 && i <= n; i += step) {
        size_t m = 0, got = 0;
        if (i < n) {
            m = (size_t)(n - i < CHUNK ? n - i : CHUNK);
            if (f1) {
                if (i % f1_step == 0)
                    torsio_detect_set_stator_hz(d, f1[i]); /* NaN while not locked */
                int64_t left = f1_step - i % f1_step;
                if ((int64_t)m > left)
                    m = (size_t)left;
            }
            step = (int64_t)m;
            for (size_t k = 0; k < m; k++)
                for (int j = 0; j < nin; j++)
                    fr[k * (size_t)nin + (size_t)j] = ch[j][i + (int64_t)k];
            if (torsio_detect_process(d, fr, m, ev, EVCAP, &got) != 0) {
                bench_msg(msg, len, "detector: non-finite sample near %lld", (long long)i);
                rc = -1;
            }
        } else {
            torsio_detect_flush(d, ev, EVCAP, &got);
            step = 1; /* i = n + 1 ends the loop */
        }
        for (size_t k = 0; k < got; k++) {
            int kind = kind_of(ev[k].kind);
            if (kind < 0)
                continue;
            if (ev[k].phase == TORSIO_EV_RAISED) {
                torsio_bench_flag f = {kind,          ev[k].start, -1,
                                       ev[k].freq_hz, ev[k].amp_A, ev[k].axle_kNm};
                if (bench_flags_push(out, &f) != 0) {
                    rc = -1;
                    break;
                }
                if ((ev[k].detail & TORSIO_EVD_UNEXPLAINED) &&
                    mark_unexplained(out, out->n - 1) != 0) {
                    rc = -1;
                    break;
                }
                if (nopen < 64) {
                    open_idx[nopen] = out->n - 1;
                    open_id[nopen++] = ev[k].id;
                }
            } else {
                for (int o = 0; o < nopen; o++)
                    if (open_id[o] == ev[k].id) {
                        torsio_bench_flag *f = &out->v[open_idx[o]];
                        f->end = ev[k].end;
                        /* the CLEARED report carries the peak amplitude and final estimates */
                        f->freq_hz = ev[k].freq_hz;
                        f->amp_A = ev[k].amp_A;
                        f->axle_kNm = ev[k].axle_kNm;
                        /* a flag raised as an oscillation and found a stationary tone later */
                        if ((ev[k].detail & TORSIO_EVD_UNEXPLAINED) &&
                            mark_unexplained(out, open_idx[o]) != 0)
                            rc = -1;
                        open_idx[o] = open_idx[nopen - 1];
                        open_id[o] = open_id[--nopen];
                        break;
                    }
            }
        }
    }
    free(fr);
    free(ev);
    return rc;
}

/* lines: the sidecar's stationary sensor lines (sensors.lines) as the config's known lines */
static torsio_detector *make_det_lines(const bench_trace *bt, double fa_per_h, unsigned inputs,
                                       int lines, char *msg, size_t len)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.sample_rate = bt->fs;
    c.drive = &bt->det_drive;
    c.false_alarm_per_h = fa_per_h;
    if (lines && bt->have_sc)
        for (int k = 0; k < bt->sc.n_stat && c.n_lines < TORSIO_DETECT_MAX_LINES; k++)
            if (bt->sc.stat_hz[k] > 0.0 && bt->sc.stat_hz[k] < 0.5 * bt->fs)
                c.lines_hz[c.n_lines++] = bt->sc.stat_hz[k];
    if (inputs)
        c.inputs = inputs;
    int err = 0;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d)
        bench_msg(msg, len, "detector: %s", torsio_detect_strerror(err));
    return d;
}

static torsio_detector *make_det(const bench_trace *bt, double fa_per_h, unsigned inputs, char *msg,
                                 size_t len)
{
    return make_det_lines(bt, fa_per_h, inputs, 0, msg, len);
}

int bench_run_torsio(const bench_trace *bt, int three, double fa_per_h, bench_flags *out,
                     double band[3], char *msg, size_t len)
{
    return bench_run_torsio_lines(bt, three, 0, fa_per_h, out, band, msg, len);
}

int bench_run_torsio_lines(const bench_trace *bt, int three, int lines, double fa_per_h,
                           bench_flags *out, double band[3], char *msg, size_t len)
{
    const float *ch[3] = {bt->iq, bt->id, bt->iq_ref};
    int nin = 1;
    if (three) {
        if (!bt->id || !bt->iq_ref) {
            bench_msg(msg, len, "trace has no i1d / i1q_ref channel");
            return -1;
        }
        nin = 3;
    }
    torsio_detector *d = make_det_lines(
        bt, fa_per_h, three ? TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF : 0, lines, msg, len);
    if (!d)
        return -1;
    if (band)
        torsio_detect_band(d, &band[0], &band[1], &band[2]);
    int rc = feed(d, ch, nin, bt->n, NULL, 0, out, msg, len);
    torsio_detect_destroy(d);
    return rc;
}

int bench_run_torsio_phases(const bench_trace *bt, double fa_per_h, bench_flags *out, char *msg,
                            size_t len)
{
    if (!bt->ia || !bt->ib) {
        bench_msg(msg, len, "trace has no phase currents i1a, i1b");
        return -1;
    }
    const int np = bt->ic ? 3 : 2;
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    pc.sample_rate = bt->fs;
    pc.n_phases = np;
    pc.id0_A = bt->det_drive.psi2_ref / bt->det_drive.Lh; /* as torsio detect --phases */
    pc.drive = &bt->det_drive; /* its field weakening, as torsio detect --phases without --id0 */
    int perr = 0;
    torsio_phase *ph = torsio_phase_create(&pc, &perr);
    if (!ph) {
        bench_msg(msg, len, "phase transform: %s", torsio_phase_strerror(perr));
        return -1;
    }
    const size_t nn = (size_t)bt->n;
    float *iq = malloc(nn * sizeof *iq), *f1 = malloc(nn * sizeof *f1);
    float *abc = malloc((size_t)CHUNK * 3 * sizeof *abc),
          *dq = malloc((size_t)CHUNK * 2 * sizeof *dq);
    int rc = iq && f1 && abc && dq ? 0 : -1;
    if (rc)
        bench_msg(msg, len, "out of memory");
    const float *p3[3] = {bt->ia, bt->ib, bt->ic};
    for (int64_t i = 0; rc == 0 && i < bt->n; i += CHUNK) {
        size_t m = (size_t)(bt->n - i < CHUNK ? bt->n - i : CHUNK);
        for (size_t k = 0; k < m; k++)
            for (int j = 0; j < np; j++)
                abc[k * (size_t)np + (size_t)j] = p3[j][i + (int64_t)k];
        torsio_phase_process(ph, abc, m, dq, f1 + i);
        for (size_t k = 0; k < m; k++)
            iq[i + (int64_t)k] = dq[2 * k + 1];
    }
    torsio_phase_destroy(ph);
    torsio_detector *d = rc == 0 ? make_det(bt, fa_per_h, 0, msg, len) : NULL;
    if (rc == 0 && !d)
        rc = -1;
    if (rc == 0) {
        int64_t f1_step = (int64_t)(bt->fs / 100.0); /* every 10 ms, as torsio detect */
        const float *ch[1] = {iq};
        rc = feed(d, ch, 1, bt->n, f1, f1_step < 1 ? 1 : f1_step, out, msg, len);
    }
    torsio_detect_destroy(d);
    free(iq);
    free(f1);
    free(abc);
    free(dq);
    return rc;
}

double bench_limit_A(const bench_trace *bt)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    double th = bt->have_sc ? bt->sc.torsion_threshold : 1e3 * c.min_axle_kNm;
    return th * bt->iq_per_axle_pred;
}

int bench_baseline_track(const bench_trace *bt, int det, const double band[3], float *stat,
                         float *freq)
{
    if (det == BENCH_DET_BANDPASS)
        return torsio_bench_bandpass_env(bt->iq, bt->n, bt->fs, band[0], band[1], 0.05, stat);
    if (det == BENCH_DET_STFT)
        return torsio_bench_stft_peak(bt->iq, bt->n, bt->fs, 40.0, 80.0, 0.4, 0.05, stat, freq);
    return -1;
}

int bench_band(const bench_trace *bt, double band[3], int64_t *warmup)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.sample_rate = bt->fs;
    c.drive = &bt->det_drive;
    int err = 0;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d)
        return -1;
    torsio_detect_band(d, &band[0], &band[1], &band[2]);
    if (warmup)
        *warmup = torsio_detect_warmup(d);
    torsio_detect_destroy(d);
    return 0;
}
