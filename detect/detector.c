/* torsio streaming detector (issues 4 and 7): wheelset torsional oscillation and wheel slip from
 * the traction motor's q-axis current i1q (optionally i1d and the references i1q*, i1d*). This
 * file holds the public life cycle (create, process, flush, reset, clone, destroy, getters); the
 * stages live in det_*.c, described in det_internal.h. */
#include "det_internal.h"

#include <stdlib.h>

const char *torsio_detect_strerror(int err)
{
    switch (err) {
    case TORSIO_DETECT_OK: return "success";
    case TORSIO_DETECT_ERR_NULL: return "a required pointer argument is NULL";
    case TORSIO_DETECT_ERR_RATE:
        return "sample rate not finite, below 200 Hz or not above 4 x the band's upper edge";
    case TORSIO_DETECT_ERR_RATE_HIGH:
        return "sample rate above 10 MHz, the most the detector takes";
    case TORSIO_DETECT_ERR_DRIVE: return "the drive description does not validate";
    case TORSIO_DETECT_ERR_BAND: return "band limits invalid (need 0 < lo < hi < Nyquist)";
    case TORSIO_DETECT_ERR_FALARM: return "false-alarm target not in (0, 3600] per hour";
    case TORSIO_DETECT_ERR_AMPLITUDE: return "minimum amplitude negative or not finite";
    case TORSIO_DETECT_ERR_NOMEM: return "out of memory";
    case TORSIO_DETECT_ERR_MODEL: return "the linear model found no wheelset torsional mode";
    case TORSIO_DETECT_ERR_INPUTS: return "input mask lacks i1q or has unknown bits";
    case TORSIO_DETECT_ERR_SAMPLE: return "a sample is NaN or infinite";
    case TORSIO_DETECT_ERR_DURATION: return "minimum duration negative, not finite or over 60 s";
    case TORSIO_DETECT_ERR_RANGE: return "input range not finite or not positive";
    case TORSIO_DETECT_ERR_LINES:
        return "interference lines: more than TORSIO_DETECT_MAX_LINES, or one not in (0, Nyquist)";
    case TORSIO_DETECT_ERR_MODEL_BAND:
        return "the drive's predicted wheelset band reaches below 5 Hz (mode too low to watch)";
    case TORSIO_DETECT_ERR_STATOR:
        return "stator frequency infinite or not below half the sample rate";
    default: return "unknown torsio_detect error code";
    }
}

void torsio_detect_config_default(torsio_detect_config *cfg)
{
    if (!cfg)
        return;
    memset(cfg, 0, sizeof *cfg);
    cfg->sample_rate = 5000.0;
    cfg->inputs = TORSIO_IN_IQ;
    cfg->drive = NULL;
    cfg->band_lo = cfg->band_hi = 0.0;
    cfg->false_alarm_per_h = 0.1;
    cfg->min_amp_A = 0.0;
    cfg->min_axle_kNm = 5.0;
    cfg->min_duration = 0.1;
    cfg->range_A = 1e4;
    cfg->n_lines = 0;
}

static void det_reset(torsio_detector *det)
{
    size_t off = offsetof(torsio_detector, pos);
    memset((char *)det + off, 0, sizeof *det - off);
    det->next_id = 1;
    det->slip_last_evidence = -1;
    det->last_bad = -1;
    det->S_in = 0.0;
    det->f_s = det->f_mode;
    /* before the first noise floor: a spike is a jump of 2 % of the range */
    det->spike_thr = fmax(5.0, 0.02 * det->cfg.range_A);
    det->thr_at = INT64_MAX;
    det->f1_hz = NAN;
    for (int k = 0; k < 3; k++)
        det->fl[k].zeta = det->fl[k].growth = NAN;
    for (int u = 0; u < N_UNEX; u++)
        det->un[u].zeta = det->un[u].growth = NAN;
    det->track.freq_hz = det->f_mode;
    det->track.zeta = det->track.growth_per_s = NAN;
    det->track.axle_kNm = det->track.contact_d = NAN;
    det_lines_reset(det);
}

torsio_detector *torsio_detect_create(const torsio_detect_config *cfg, int *err)
{
    int e = 0;
    torsio_detector *det = NULL;
    if (!cfg) {
        e = TORSIO_DETECT_ERR_NULL;
        goto fail;
    }
    if ((e = det_validate(cfg)) != 0)
        goto fail;
    det = calloc(1, sizeof *det);
    if (!det) {
        e = TORSIO_DETECT_ERR_NOMEM;
        goto fail;
    }
    det->cfg = *cfg;
    if (cfg->drive)
        det->drive = *cfg->drive;
    else
        torsio_drive_default(&det->drive);
    det->cfg.drive = NULL; /* no caller pointer kept */
    if (torsio_drive_validate(&det->drive, NULL, 0) != 0) {
        e = TORSIO_DETECT_ERR_DRIVE;
        goto fail;
    }
    det->fs = cfg->sample_rate;
    unsigned in = cfg->inputs;
    int idx = 1;
    det->id_in = det->iq_ref = det->id_ref = -1;
    if (in & TORSIO_IN_ID)
        det->id_in = idx++;
    if (in & TORSIO_IN_IQ_REF)
        det->iq_ref = idx++;
    if (in & TORSIO_IN_ID_REF)
        det->id_ref = idx++;
    det->nin = idx;
    det->nch = det->id_in >= 0 ? 2 : 1;
    if ((e = det_plan_model(det)) != 0)
        goto fail;
    if (det->band_hi >= 0.5 * det->fs || det->fs <= 4.0 * det->band_hi) {
        e = TORSIO_DETECT_ERR_RATE;
        goto fail;
    }
    if ((e = det_plan_dsp(det)) != 0)
        goto fail;
    if ((e = det_fft_plan(det)) != 0)
        goto fail;
    det->amp_lim = det_amp_limit(det, det->f_mode);
    {
        double hop_s = det->H / det->fd;
        double arl = 3600.0 / hop_s / cfg->false_alarm_per_h * det->M;
        det->h_cusum = log(arl);
    }
    det->zeta_warn = 0.006;
    det->md_blocks = (int)ceil(cfg->min_duration * det->fd / det->H - 1e-9);
    if (det->md_blocks < 1)
        det->md_blocks = 1;
    det->warm_dec = det->NF + DEC_K;
    /* line cancellers: averaged over 0.5 s (a tone 2 Hz away turns a full cycle against the
     * reference in that time and averages out); a gap keeps blocks untrusted for the filter's
     * length after it */
    det->a_line = fmin(1.0, det->H / det->fd / 0.5);
    det->trust_in = (int64_t)DEC_K * det->D + 2 + (det->R - 1); /* + the pre-stage's span */
    det->mper = (int)lround(0.01 * det->fd);
    if (det->mper < 1)
        det->mper = 1;
    det_reset(det);
    if (err)
        *err = 0;
    return det;
fail:
    torsio_detect_destroy(det);
    if (err)
        *err = e;
    return NULL;
}

void torsio_detect_destroy(torsio_detector *det)
{
    if (!det)
        return;
    det_fft_unplan(det);
    free(det->taps);
    free(det);
}

void torsio_detect_reset(torsio_detector *det)
{
    if (det)
        det_reset(det);
}

torsio_detector *torsio_detect_clone(const torsio_detector *src)
{
    if (!src)
        return NULL;
    torsio_detector *det = malloc(sizeof *det);
    if (!det)
        return NULL;
    memcpy(det, src, sizeof *det);
    det->taps = NULL;
    det->fin = NULL;
    det->fout = NULL;
    det->plan = NULL;
    size_t nt = sizeof(float) * (size_t)(DEC_PHASES(src->D / src->R) * DEC_K);
    det->taps = aligned_alloc(16, nt);
    if (!det->taps || det_fft_plan(det) != 0) {
        torsio_detect_destroy(det);
        return NULL;
    }
    memcpy(det->taps, src->taps, nt);
    return det;
}

uint64_t torsio_detect_overflow(const torsio_detector *det) { return det ? det->overflow : 0; }

int64_t torsio_detect_position(const torsio_detector *det) { return det ? det->pos : 0; }

int64_t torsio_detect_warmup(const torsio_detector *det)
{
    return det ? (int64_t)(det->warm_dec + 1) * det->D + 1 : 0;
}

size_t torsio_detect_state_bytes(const torsio_detector *det)
{
    if (!det)
        return 0;
    return sizeof *det + sizeof(float) * (size_t)(DEC_PHASES(det->D / det->R) * DEC_K) +
           sizeof(double) * (size_t)det->NF + sizeof(fftw_complex) * (size_t)(det->NF / 2 + 1);
}

int torsio_detect_get_input_stats(const torsio_detector *det, torsio_detect_input_stats *out)
{
    if (!det || !out)
        return TORSIO_DETECT_ERR_NULL;
    *out = det->in;
    return 0;
}

int torsio_detect_get_track(const torsio_detector *det, torsio_detect_track *out)
{
    if (!det || !out)
        return TORSIO_DETECT_ERR_NULL;
    *out = det->track;
    return 0;
}

int torsio_detect_set_stator_hz(torsio_detector *det, double f1_hz)
{
    if (!det)
        return TORSIO_DETECT_ERR_NULL;
    if (f1_hz != f1_hz) { /* NaN: unknown */
        det->f1_hz = NAN;
        return 0;
    }
    if (!(fabs(f1_hz) < 0.5 * det->fs))
        return TORSIO_DETECT_ERR_STATOR;
    det->f1_hz = fabs(f1_hz);
    return 0;
}

int torsio_detect_band(const torsio_detector *det, double *lo_hz, double *hi_hz, double *f_mode_hz)
{
    if (!det)
        return TORSIO_DETECT_ERR_NULL;
    if (lo_hz)
        *lo_hz = det->band_lo;
    if (hi_hz)
        *hi_hz = det->band_hi;
    if (f_mode_hz)
        *f_mode_hz = det->f_mode;
    return 0;
}

/* ---- process ----------------------------------------------------------------------------- */

#define PREFETCH_LINE 64 /* bytes per cache line (x86-64, most ARMv8) */

int det_process_variant(torsio_detector *det, outbuf *o, const float *frames, size_t n, int variant)
{
    float q[COND_CHUNK], d[COND_CHUNK];
    size_t i = 0;
    while (i < n) {
        size_t m = n - i < COND_CHUNK ? n - i : COND_CHUNK;
        int bad = 0;
        if (i + m < n) {
            /* the next piece's frames on their way into the cache while this one is worked on:
             * frames fed in long buffers come from memory, and the conditioning's first pass
             * over a piece otherwise waits for each cache line (no effect on any result) */
            size_t ahead = n - i - m < COND_CHUNK ? n - i - m : COND_CHUNK;
            const char *nx = (const char *)(frames + (i + m) * (size_t)det->nin);
            const size_t bytes = sizeof(float) * ahead * (size_t)det->nin;
            for (size_t b = 0; b < bytes; b += PREFETCH_LINE)
                __builtin_prefetch(nx + b);
        }
        m = det_condition(det, frames + i * (size_t)det->nin, m, q, d, &bad);
        if (det_decimate_variant(det, o, q, d, m, variant) != 0)
            return -1;
        if (bad) /* marked once it is through the decimator: blocks before it stay trusted */
            det->last_bad = det->pos;
        i += m;
    }
    return 0;
}

int torsio_detect_process(torsio_detector *det, const float *frames, size_t n, torsio_event *events,
                          size_t cap, size_t *count)
{
    if (count)
        *count = 0;
    if (!det || (!frames && n > 0) || (!events && cap > 0))
        return TORSIO_DETECT_ERR_NULL;
    outbuf o = {events, cap, 0};
    det_process_variant(det, &o, frames, n, -1); /* variant -1 cannot fail */
    if (count)
        *count = o.n;
    return 0;
}

int torsio_detect_flush(torsio_detector *det, torsio_event *events, size_t cap, size_t *count)
{
    if (count)
        *count = 0;
    if (!det || (!events && cap > 0))
        return TORSIO_DETECT_ERR_NULL;
    outbuf o = {events, cap, 0};
    for (int k = 1; k <= 3; k++)
        det_clear(det, &o, k);
    for (int u = 0; u < N_UNEX; u++)
        det_clear_fs(det, &o, &det->un[u], TORSIO_EV_TORSION);
    if (count)
        *count = o.n;
    return 0;
}
