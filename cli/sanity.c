/* Input sanity warnings for recorded currents (see sanity.h). The rules are plausibility bounds of
 * a traction drive, not statistics: its i1q is hundreds of amperes (the embedded drive runs at
 * ~860 A), so a peak below 1 A is a scale error; nothing in a locomotive carries 100 kA; a float
 * ADC stream never repeats an exact value four times at its extreme unless it was clipped. */
#define _POSIX_C_SOURCE 200809L
#include "sanity.h"
#include "torsio/recording.h"
#include "torsio/sim.h"
#include "util.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

void torsio_sanity_init(torsio_sanity *s)
{
    memset(s, 0, sizeof *s);
    s->hi = -FLT_MAX;
    s->lo = FLT_MAX;
}

/* The run of identical samples that just ended (value v, length len): a flat top or bottom? */
static void end_run(torsio_sanity *s)
{
    int at_extreme = (s->run_val == s->hi && s->hi > 0.0f) || (s->run_val == s->lo && s->lo < 0.0f);
    if (!at_extreme)
        s->n_zero_diff += s->run_len - 1; /* repeats inside the range: quantisation */
    if (s->run_len < TORSIO_SANITY_CLIP_RUN)
        return;
    if (s->run_val == s->hi && s->hi > 0.0f) {
        s->runs_hi++;
        s->clip_hi += s->run_len;
    } else if (s->run_val == s->lo && s->lo < 0.0f) {
        s->runs_lo++;
        s->clip_lo += s->run_len;
    }
}

void torsio_sanity_feed(torsio_sanity *s, const float *x, size_t n, size_t stride)
{
    if (stride < 1)
        stride = 1;
    for (size_t i = 0; i < n; i++) {
        float v = x[i * stride];
        if (!isfinite(v)) {
            s->n_nonfinite++;
            continue;
        }
        double a = fabs((double)v);
        s->n++;
        if (a > TORSIO_SANITY_MAX_A)
            s->n_huge++;
        else if (a > 0.0 && a < FLT_MIN)
            s->n_subnormal++;
        if (a > s->max_abs)
            s->max_abs = a;
        if (v > s->hi) { /* a new extreme: earlier flat runs were not at the top */
            s->hi = v;
            s->runs_hi = s->clip_hi = 0;
        }
        if (v < s->lo) {
            s->lo = v;
            s->runs_lo = s->clip_lo = 0;
        }
        if (s->have_prev && v == s->run_val) {
            s->run_len++;
        } else {
            if (s->have_prev)
                end_run(s);
            s->run_val = v;
            s->run_len = 1;
        }
        s->have_prev = 1;
    }
}

int torsio_sanity_report(const char *cmd, const char *what, torsio_sanity *s)
{
    if (s->have_prev) { /* the last run */
        end_run(s);
        s->run_len = 0;
    }
    int k = 0;
    int64_t total = s->n + s->n_nonfinite;
    if (total == 0)
        return 0;
    int64_t odd = s->n_huge + s->n_subnormal;
    if (odd > 0) {
        torsio_err(cmd,
                   "warning: %s: %lld of %lld samples are implausible for a current (beyond "
                   "+-%.0f kA or subnormal)%s",
                   what, (long long)odd, (long long)total, TORSIO_SANITY_MAX_A * 1e-3,
                   2 * odd > total ? ": most of them, so this is not a current, or raw data read "
                                     "at the wrong byte offset or in the wrong format (--channels, "
                                     "a header?)"
                                   : "");
        k++;
    }
    if (s->n > 0 && s->max_abs < TORSIO_SANITY_MIN_PEAK_A) {
        torsio_err(cmd,
                   "warning: %s: the current never reaches %.0f A (largest |sample| %.3g): "
                   "normalised or unscaled data? give --scale A_PER_UNIT (a traction motor's i1q "
                   "is hundreds of amperes)",
                   what, TORSIO_SANITY_MIN_PEAK_A, s->max_abs);
        k++;
    }
    double zero_share = s->n > 1 ? (double)s->n_zero_diff / (double)(s->n - 1) : 1.0;
    if (zero_share < TORSIO_SANITY_ZERO_DIFF && (s->runs_hi > 0 || s->runs_lo > 0)) {
        torsio_err(cmd,
                   "warning: %s: %lld samples look clipped (%lld flat runs at the maximum %g, "
                   "%lld at the minimum %g): the detector sees a distorted current",
                   what, (long long)(s->clip_hi + s->clip_lo), (long long)s->runs_hi, (double)s->hi,
                   (long long)s->runs_lo, (double)s->lo);
        k++;
    }
    return k;
}

int torsio_sanity_audio_magic(const void *bytes, size_t n, const char **name)
{
    static const struct {
        const char *magic, *name;
    } m[] = {{"RIFF", "WAV"}, {"RIFX", "WAV"},  {"RF64", "WAV (RF64)"}, {"fLaC", "FLAC"},
             {"OggS", "Ogg"}, {"FORM", "AIFF"}, {".snd", "AU"},         {"caff", "CAF"}};
    for (size_t k = 0; k < sizeof m / sizeof m[0]; k++)
        if (n >= 4 && memcmp(bytes, m[k].magic, 4) == 0) {
            if (name)
                *name = m[k].name;
            return 1;
        }
    return 0;
}

int torsio_sanity_channel(const char *cmd, const char *file, const char *channel)
{
    if (!channel || !*channel)
        return 0;
    int idx = torsio_sim_channel_index(channel);
    const char *unit = idx >= 0 ? torsio_sim_channel_unit(idx) : NULL;
    if (unit && strcmp(unit, "A") != 0) {
        torsio_err(cmd,
                   "warning: %s: channel '%s' is not a current (the simulator writes it in "
                   "'%s'): choose the current with --channel",
                   file, channel, unit);
        return 1;
    }
    static const char *const not_current[] = {"speed",    "torque", "volt",     "omega", "slip",
                                              "adhesion", "mu",     "velocity", "rpm"};
    if (idx < 0)
        for (size_t k = 0; k < sizeof not_current / sizeof not_current[0]; k++) {
            size_t m = strlen(not_current[k]);
            if (strncasecmp(channel, not_current[k], m) == 0 &&
                (channel[m] == '\0' || channel[m] == '_' || channel[m] == ' ')) {
                torsio_err(cmd,
                           "warning: %s: channel '%s' looks like a %s, not a current: choose the "
                           "current with --channel",
                           file, channel, not_current[k]);
                return 1;
            }
        }
    return 0;
}

long torsio_sanity_read(const char *cmd, struct torsio_recording *r, int ch, float *buf, size_t max,
                        char *msg, size_t len)
{
    static torsio_sanity s;
    static const struct torsio_recording *cur;
    static char what[300];
    if (cur != r) {
        cur = r;
        torsio_sanity_init(&s);
        if (ch >= 0) {
            snprintf(what, sizeof what, "%s channel %d%s%s%s", torsio_rec_format(r), ch,
                     *torsio_rec_chan_name(r, ch) ? " (" : "", torsio_rec_chan_name(r, ch),
                     *torsio_rec_chan_name(r, ch) ? ")" : "");
            torsio_sanity_channel(cmd, torsio_rec_format(r), torsio_rec_chan_name(r, ch));
        }
    }
    int first = s.n == 0 && s.n_nonfinite == 0;
    long got = torsio_rec_read(r, buf, max, msg, len);
    if (got < 0 || ch < 0)
        return got;
    int nch = torsio_rec_nchan(r);
    if (first && got > 0 && strncmp(torsio_rec_format(r), "raw", 3) == 0) {
        const char *kind = NULL;
        if (torsio_sanity_audio_magic(buf, 4, &kind))
            torsio_err(cmd,
                       "warning: the raw float32 input starts with a %s header: an audio file "
                       "piped or renamed into raw input is read as garbage; give the file's name "
                       "(torsio detect FILE.wav) instead",
                       kind);
    }
    if (got > 0)
        torsio_sanity_feed(&s, buf + ch, (size_t)got, (size_t)nch);
    else
        torsio_sanity_report(cmd, what, &s);
    return got;
}
