/* Fuzz target: the streaming detector (torsio/detect.h). The first bytes choose a configuration
 * (sample rate, inputs, drive, band, false-alarm target, limits, minimum duration, input range,
 * known lines: mostly from tables of sensible values, sometimes any bit pattern), the rest describes the signal as a list
 * of segments (DC and noise, oscillations that grow or decay, steps, single special samples NaN,
 * +-Inf, denormals, +-FLT_MAX, 1e30, and stretches of the fuzzer's own bytes taken as float32),
 * so that a few hundred bytes make the seconds of signal the decisions need. Checked, as the
 * header states it:
 * - create gives a detector or NULL with a non-zero code whose message is not NULL; the planned
 *   band is 0 < lo < hi below a quarter of the rate (a predicted one not below 5 Hz), the mode
 *   frequency finite, the warm-up at most 0.5 s;
 * - process returns 0 and consumes every frame, non-finite and out-of-range samples included
 *   (gaps); the input statistics count exactly the frames with a non-finite sample, at most the
 *   frames with a sample beyond range_A, and the frames fed;
 * - the stream fed in one call and in random chunks (the same seed-driven cut every time) gives
 *   the same positions, events, overflow counts and input statistics; a clone made mid-stream
 *   goes on exactly as the original;
 * - every event: kind, phase and detail bits known, RAISED with end -1, CLEARED with the id, kind
 *   and start of a RAISED one and end >= start, onset <= start, start within the frames fed and
 *   not before the warm-up; numbers finite or NaN where the header says unknown (slip: frequency,
 *   amplitude, torque, damping, growth all NaN; torsion and warning: damping and growth together
 *   NaN or finite), never infinite; frequency in (0, rate/2), amplitudes >= 0, confidence in
 *   [0, 1]; a CLEARED report for every RAISED one after flush;
 * - reset brings position and overflow back to 0; the tracker's numbers are never infinite. */
#include <float.h>
#include <math.h>

#include "fuzz.h"
#include "torsio/detect.h"

#define MAX_FRAMES 60000 /* longest stream per input: 12 s at 5 kHz */
#define MAX_EVENTS 2048
#define NIN_MAX    4

typedef struct stream {
    float *x;    /* frames, nin interleaved */
    size_t n;    /* frames */
    size_t nin;  /* inputs per frame */
    double rate; /* [Hz] */
} stream;

static uint64_t mix(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double unif(uint64_t *s) { return ((double)(mix(s) >> 11) + 0.5) * 0x1.0p-53; }

static double pick(fuzz_bytes *b, const double *table, size_t n)
{
    uint8_t k = fuzz_u8(b);
    if (k == 0xff)
        return fuzz_f64(b);
    return table[k % n];
}

static void make_config(fuzz_bytes *b, torsio_detect_config *c, torsio_drive *drive)
{
    static const double rates[] = {5000, 2000, 1000, 10000, 4000, 600, 20000, 500, 300, 8000};
    static const double falarm[] = {0.1, 1, 10, 0.01, 3600, 1e-3, 100};
    static const double amp[] = {0, 1, 0.1, 10, 100, 1e-6};
    static const double kNm[] = {5, 0, 1, 20, 1e3, 1e-3};
    static const double dur[] = {0.1, 0.05, 0, 0.5, 2, 60, 0.01};
    static const unsigned inputs[] = {
        TORSIO_IN_IQ, TORSIO_IN_IQ | TORSIO_IN_ID, TORSIO_IN_IQ | TORSIO_IN_IQ_REF,
        TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF,
        TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF | TORSIO_IN_ID_REF};
    torsio_detect_config_default(c);
    c->sample_rate = pick(b, rates, sizeof rates / sizeof rates[0]);
    uint8_t in = fuzz_u8(b);
    c->inputs = in >= 0xf0 ? (unsigned)(in & 0x3f) : inputs[in % 5];
    uint8_t dr = fuzz_u8(b);
    if (dr % 3 == 1) {
        torsio_drive_default(drive);
        c->drive = drive;
    } else if (dr % 3 == 2) {
        torsio_drive_default_worn(drive);
        c->drive = drive;
    }
    uint8_t band = fuzz_u8(b);
    if (band >= 0xc0) { /* a user band: near the mode, or anything */
        if (band & 1) {
            c->band_lo = fuzz_f64(b);
            c->band_hi = fuzz_f64(b);
        } else {
            c->band_lo = 30.0 + fuzz_u8(b) * 0.25;
            c->band_hi = c->band_lo + 1.0 + fuzz_u8(b) * 0.25;
        }
    }
    c->false_alarm_per_h = pick(b, falarm, sizeof falarm / sizeof falarm[0]);
    c->min_amp_A = pick(b, amp, sizeof amp / sizeof amp[0]);
    c->min_axle_kNm = pick(b, kNm, sizeof kNm / sizeof kNm[0]);
    c->min_duration = pick(b, dur, sizeof dur / sizeof dur[0]);
    static const double range[] = {10000, 2048, 100, 1e30, 5, 0, -1};
    static const double lines[] = {50, 100, 150, 300, 16.7, 52.9, 0, 1e6, 33.3, 61.0};
    c->range_A = pick(b, range, sizeof range / sizeof range[0]);
    uint8_t nl = fuzz_u8(b);
    c->n_lines = nl >= 0xf0 ? nl - 0xf0 : nl % 3;
    for (int k = 0; k < c->n_lines && k < TORSIO_DETECT_MAX_LINES; k++)
        c->lines_hz[k] = pick(b, lines, sizeof lines / sizeof lines[0]);
}

static size_t count_inputs(unsigned inputs)
{
    size_t n = 0;
    for (unsigned k = 0; k < NIN_MAX; k++)
        n += (inputs >> k) & 1u;
    return n;
}

/* Segments: 5 bytes each (kind, length, two parameters), added into every input channel with a
 * per-channel gain (i1d and the references follow i1q, scaled). */
static void make_stream(fuzz_bytes *b, stream *s, uint64_t seed)
{
    static const float special[] = {NAN,      INFINITY, -INFINITY, 1e-40f, -1e-45f, FLT_MAX,
                                    -FLT_MAX, 1e30f,    -1e30f,    0.0f,   -0.0f,   FLT_MIN};
    size_t n = 0;
    s->x = calloc(MAX_FRAMES * s->nin, sizeof(float));
    FUZZ_REQUIRE(s->x != NULL, "out of memory");
    double dc = 600.0;
    while (b->n > 0 && n < MAX_FRAMES) {
        uint8_t kind = fuzz_u8(b);
        size_t len = (size_t)fuzz_u16(b) + 1;
        uint8_t p1 = fuzz_u8(b), p2 = fuzz_u8(b);
        if (len > MAX_FRAMES - n)
            len = MAX_FRAMES - n;
        double fs = s->rate > 0 && isfinite(s->rate) ? s->rate : 5000.0;
        switch (kind % 8) {
        case 0: /* DC level p1 * 8 A with white noise p2 / 16 A rms */
            dc = p1 * 8.0;
            for (size_t i = 0; i < len; i++)
                for (size_t k = 0; k < s->nin; k++)
                    s->x[(n + i) * s->nin + k] = (float)(dc * (k == 1 ? -0.5 : 1.0) +
                                                         p2 / 16.0 * sqrt(-2.0 * log(unif(&seed))) *
                                                             cos(2.0 * M_PI * unif(&seed)));
            break;
        case 1:   /* oscillation 20 + p1 / 4 Hz, amplitude 2^(p2/16 - 4) A, growing or decaying */
        case 2: { /* in case 2 a thousand times larger */
            double f = 20.0 + p1 / 4.0, a = pow(2.0, p2 / 16.0 - 4.0) * (kind % 8 == 2 ? 1e3 : 1);
            double g = ((int)(kind >> 3) - 16) / 4.0;
            for (size_t i = 0; i < len; i++) {
                double t = (double)i / fs;
                float v = (float)(a * exp(g * t) * sin(2.0 * M_PI * f * t));
                for (size_t k = 0; k < s->nin; k++)
                    s->x[(n + i) * s->nin + k] = (k == 0 ? 1.0f : 0.25f) * v + (float)dc;
            }
            break;
        }
        case 3: /* a step or ramp of the current by (p1 - 128) * 4 A over p2 ms */
            for (size_t i = 0; i < len; i++) {
                double t = (double)i / fs * 1000.0, w = p2 ? fmin(1.0, t / p2) : 1.0;
                for (size_t k = 0; k < s->nin; k++)
                    s->x[(n + i) * s->nin + k] = (float)(dc + w * (p1 - 128) * 4.0);
            }
            dc += (p1 - 128) * 4.0;
            break;
        case 4: /* one special value in the input channel p2 % nin, DC elsewhere */
            len = 1;
            for (size_t k = 0; k < s->nin; k++)
                s->x[n * s->nin + k] = (float)dc;
            s->x[n * s->nin + p2 % s->nin] = special[p1 % (sizeof special / sizeof special[0])];
            break;
        case 5: /* the fuzzer's bytes as float32 samples, as many as there are (at most len) */
            if (len > b->n / (4 * s->nin))
                len = b->n / (4 * s->nin);
            for (size_t i = 0; i < len * s->nin; i++)
                s->x[n * s->nin + i] = fuzz_f32(b);
            break;
        case 6: /* huge finite values: a sine of amplitude 10^(p1 % 39) */
            for (size_t i = 0; i < len; i++)
                for (size_t k = 0; k < s->nin; k++)
                    s->x[(n + i) * s->nin + k] =
                        (float)(pow(10.0, p1 % 39) *
                                sin(2.0 * M_PI * (20.0 + p2) * (double)i / fs));
            break;
        default: /* silence with denormal noise */
            for (size_t i = 0; i < len * s->nin; i++)
                s->x[n * s->nin + i] = (float)((unif(&seed) - 0.5) * 1e-42);
            break;
        }
        n += len;
    }
    s->n = n;
}

typedef struct run {
    torsio_event ev[MAX_EVENTS];
    size_t nev;
    uint64_t over;                /* overflow after the run */
    int64_t pos;                  /* position after the run */
    torsio_detect_input_stats st; /* after the run */
} run;

/* Feed frames [from, to) in chunks of 1..chunk frames (chunk 0: one call). */
static void feed(torsio_detector *d, const stream *s, size_t from, size_t to, size_t chunk,
                 uint64_t *seed, run *r)
{
    size_t i = from;
    while (i < to) {
        size_t c = to - i;
        if (chunk > 0) {
            size_t m = 1 + (size_t)(mix(seed) % chunk);
            if (m < c)
                c = m;
        }
        size_t got = 12345;
        size_t cap = MAX_EVENTS - r->nev;
        int rc = torsio_detect_process(d, s->x + i * s->nin, c, r->ev + r->nev, cap, &got);
        FUZZ_REQUIRE(got <= cap, "process reported %zu events for room of %zu", got, cap);
        r->nev += got;
        /* A non-finite or out-of-range sample is a gap: consumed, counted, never an error. */
        FUZZ_REQUIRE(rc == 0, "process returned %d", rc);
        FUZZ_REQUIRE(torsio_detect_position(d) == (int64_t)(i + c), "position %lld after %zu",
                     (long long)torsio_detect_position(d), i + c);
        i += c;
    }
}

static void finish(torsio_detector *d, run *r)
{
    size_t got = 12345, cap = MAX_EVENTS - r->nev;
    int rc = torsio_detect_flush(d, r->ev + r->nev, cap, &got);
    FUZZ_REQUIRE(rc == 0, "flush returned %d", rc);
    FUZZ_REQUIRE(got <= cap, "flush reported %zu events for room of %zu", got, cap);
    r->nev += got;
    r->over = torsio_detect_overflow(d);
    r->pos = torsio_detect_position(d);
    FUZZ_REQUIRE(torsio_detect_get_input_stats(d, &r->st) == 0, "input stats");
    FUZZ_REQUIRE(r->st.frames == (uint64_t)r->pos, "stats: %llu frames, position %lld",
                 (unsigned long long)r->st.frames, (long long)r->pos);
}

/* Equal, or both NaN. */
static int same(double a, double b) { return a == b || (isnan(a) && isnan(b)); }

static int same_event(const torsio_event *a, const torsio_event *b)
{
    return a->id == b->id && a->kind == b->kind && a->phase == b->phase && a->start == b->start &&
           a->end == b->end && a->onset == b->onset && same(a->freq_hz, b->freq_hz) &&
           same(a->amp_A, b->amp_A) && same(a->axle_kNm, b->axle_kNm) && same(a->zeta, b->zeta) &&
           same(a->growth_per_s, b->growth_per_s) && a->confidence == b->confidence &&
           a->detail == b->detail;
}

static void same_runs(const run *a, const run *b, const char *what)
{
    FUZZ_REQUIRE(a->pos == b->pos && a->over == b->over,
                 "%s: position %lld/%lld, overflow %llu/%llu", what, (long long)a->pos,
                 (long long)b->pos, (unsigned long long)a->over, (unsigned long long)b->over);
    FUZZ_REQUIRE(a->nev == b->nev, "%s: %zu events vs %zu", what, a->nev, b->nev);
    FUZZ_REQUIRE(memcmp(&a->st, &b->st, sizeof a->st) == 0,
                 "%s: input stats differ: frames %llu/%llu nonfinite %llu/%llu out_of_range "
                 "%llu/%llu gaps %llu/%llu spikes %llu/%llu",
                 what, (unsigned long long)a->st.frames, (unsigned long long)b->st.frames,
                 (unsigned long long)a->st.nonfinite, (unsigned long long)b->st.nonfinite,
                 (unsigned long long)a->st.out_of_range, (unsigned long long)b->st.out_of_range,
                 (unsigned long long)a->st.gaps, (unsigned long long)b->st.gaps,
                 (unsigned long long)a->st.spikes, (unsigned long long)b->st.spikes);
    for (size_t i = 0; i < a->nev; i++)
        FUZZ_REQUIRE(same_event(&a->ev[i], &b->ev[i]),
                     "%s: event %zu differs:\n  id %llu kind %d phase %d start %lld end %lld "
                     "onset %lld f %.17g A %.17g kNm %.17g zeta %.17g growth %.17g conf %.17g\n"
                     "  id %llu kind %d phase %d start %lld end %lld onset %lld f %.17g A %.17g "
                     "kNm %.17g zeta %.17g growth %.17g conf %.17g",
                     what, i, (unsigned long long)a->ev[i].id, a->ev[i].kind, a->ev[i].phase,
                     (long long)a->ev[i].start, (long long)a->ev[i].end, (long long)a->ev[i].onset,
                     a->ev[i].freq_hz, a->ev[i].amp_A, a->ev[i].axle_kNm, a->ev[i].zeta,
                     a->ev[i].growth_per_s, a->ev[i].confidence, (unsigned long long)b->ev[i].id,
                     b->ev[i].kind, b->ev[i].phase, (long long)b->ev[i].start,
                     (long long)b->ev[i].end, (long long)b->ev[i].onset, b->ev[i].freq_hz,
                     b->ev[i].amp_A, b->ev[i].axle_kNm, b->ev[i].zeta, b->ev[i].growth_per_s,
                     b->ev[i].confidence);
}

static void check_events(const run *r, const torsio_detector *d, double rate, int has_ref)
{
    int64_t warm = torsio_detect_warmup(d);
    size_t nraised = 0, ncleared = 0;
    for (size_t i = 0; i < r->nev; i++) {
        const torsio_event *e = &r->ev[i];
        FUZZ_REQUIRE(e->kind >= TORSIO_EV_TORSION && e->kind <= TORSIO_EV_WARNING, "kind %d",
                     e->kind);
        FUZZ_REQUIRE(e->phase == TORSIO_EV_RAISED || e->phase == TORSIO_EV_CLEARED, "phase %d",
                     e->phase);
        /* Finite, or NaN where unknown: a slip event has no frequency, amplitude, torque,
         * damping or growth; torsion and warning may lack damping and growth (both) while the
         * estimate has not seen enough, and the axle torque only with the reference i1q* as an
         * input (the current loop shown open: det_plan.c det_loop_mean) or with the loop marked
         * open (TORSIO_EVD_LOOP_OPEN: the loop-open runaway, det_events.c). Never infinite. */
        int slip = e->kind == TORSIO_EV_SLIP;
        int open = (e->detail & TORSIO_EVD_LOOP_OPEN) != 0;
        int axle_ok = isfinite(e->axle_kNm) || ((has_ref || open) && isnan(e->axle_kNm));
        FUZZ_REQUIRE(slip ? isnan(e->freq_hz) && isnan(e->amp_A) && isnan(e->axle_kNm) &&
                                isnan(e->zeta) && isnan(e->growth_per_s)
                          : isfinite(e->freq_hz) && isfinite(e->amp_A) && axle_ok &&
                                !isinf(e->zeta) && !isinf(e->growth_per_s) &&
                                isnan(e->zeta) == isnan(e->growth_per_s),
                     "event %zu (kind %d phase %d): f %g A %g kNm %g zeta %g growth %g", i, e->kind,
                     e->phase, e->freq_hz, e->amp_A, e->axle_kNm, e->zeta, e->growth_per_s);
        FUZZ_REQUIRE(isfinite(e->confidence), "event %zu: confidence %g", i, e->confidence);
        FUZZ_REQUIRE((e->detail & ~(unsigned)(TORSIO_EVD_STATIONARY | TORSIO_EVD_GAP |
                                              TORSIO_EVD_UNEXPLAINED | TORSIO_EVD_LOOP_OPEN)) == 0,
                     "event %zu: detail bits %#x", i, e->detail);
        /* the loop shown open (round 14): a torsion or warning event, its axle torque through the
         * open loop's gain (round 16, det_open_gain; NaN until round 15) */
        FUZZ_REQUIRE(!open || (!slip && isfinite(e->axle_kNm)),
                     "event %zu (kind %d): loop open, %g kNm", i, e->kind, e->axle_kNm);
        /* an unexplained stationary tone is a torsion event, stationary from its RAISED report */
        FUZZ_REQUIRE(!(e->detail & TORSIO_EVD_UNEXPLAINED) ||
                         (e->kind == TORSIO_EV_TORSION && (e->detail & TORSIO_EVD_STATIONARY)),
                     "event %zu (kind %d): detail bits %#x", i, e->kind, e->detail);
        if (!slip) {
            FUZZ_REQUIRE(e->freq_hz > 0.0 && e->freq_hz < rate / 2, "event %zu: f %g at rate %g", i,
                         e->freq_hz, rate);
            FUZZ_REQUIRE(e->amp_A >= 0.0 && (e->axle_kNm >= 0.0 || isnan(e->axle_kNm)),
                         "event %zu: A %g kNm %g", i, e->amp_A, e->axle_kNm);
        }
        FUZZ_REQUIRE(e->confidence >= 0.0 && e->confidence <= 1.0, "event %zu: confidence %g", i,
                     e->confidence);
        FUZZ_REQUIRE(e->onset <= e->start, "event %zu: onset %lld after start %lld", i,
                     (long long)e->onset, (long long)e->start);
        FUZZ_REQUIRE(e->start >= warm && e->start <= r->pos,
                     "event %zu: start %lld, warm-up %lld, position %lld", i, (long long)e->start,
                     (long long)warm, (long long)r->pos);
        if (e->phase == TORSIO_EV_RAISED) {
            nraised++;
            FUZZ_REQUIRE(e->end == -1, "event %zu: RAISED with end %lld", i, (long long)e->end);
            for (size_t j = 0; j < i; j++)
                FUZZ_REQUIRE(r->ev[j].id != e->id, "event %zu: id %llu raised twice", i,
                             (unsigned long long)e->id);
        } else {
            ncleared++;
            FUZZ_REQUIRE(e->end >= e->start && e->end <= r->pos,
                         "event %zu: CLEARED start %lld end %lld position %lld", i,
                         (long long)e->start, (long long)e->end, (long long)r->pos);
            size_t j = 0;
            while (j < i && !(r->ev[j].id == e->id && r->ev[j].phase == TORSIO_EV_RAISED))
                j++;
            if (r->over == 0)
                FUZZ_REQUIRE(j < i && r->ev[j].kind == e->kind && r->ev[j].start == e->start,
                             "event %zu: CLEARED id %llu without its RAISED report", i,
                             (unsigned long long)e->id);
        }
    }
    if (r->over == 0 && r->nev < MAX_EVENTS)
        FUZZ_REQUIRE(nraised == ncleared, "%zu raised, %zu cleared after flush", nraised, ncleared);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_bytes b = {data, size};
    torsio_detect_config cfg;
    torsio_drive drive;
    make_config(&b, &cfg, &drive);
    uint8_t chunk_sel = fuzz_u8(&b);
    uint64_t seed0 = fuzz_u8(&b);

    int err = -1;
    torsio_detector *d1 = torsio_detect_create(&cfg, &err);
    if (!d1) {
        FUZZ_REQUIRE(err > 0, "create failed with code %d", err);
        FUZZ_REQUIRE(torsio_detect_strerror(err) != NULL, "strerror(%d) NULL", err);
        return 0;
    }
    FUZZ_REQUIRE(err == 0, "create succeeded with code %d", err);
    double lo = NAN, hi = NAN, fm = NAN;
    FUZZ_REQUIRE(torsio_detect_band(d1, &lo, &hi, &fm) == 0, "band");
    FUZZ_REQUIRE(lo > 0.0 && lo < hi && hi * 4.0 < cfg.sample_rate * (1.0 + 1e-12),
                 "band %g..%g Hz at %g Hz", lo, hi, cfg.sample_rate);
    FUZZ_REQUIRE(isfinite(fm), "mode frequency %g", fm);
    FUZZ_REQUIRE(torsio_detect_warmup(d1) >= 0, "warm-up");
    FUZZ_REQUIRE(torsio_detect_warmup(d1) <= (int64_t)ceil(0.5 * cfg.sample_rate),
                 "warm-up %lld frames at %g Hz", (long long)torsio_detect_warmup(d1),
                 cfg.sample_rate);
    if (cfg.band_lo == 0 && cfg.band_hi == 0)
        FUZZ_REQUIRE(lo >= 5.0, "predicted band %g..%g Hz reaches below 5 Hz", lo, hi);

    stream s = {NULL, 0, count_inputs(cfg.inputs), cfg.sample_rate};
    FUZZ_REQUIRE(s.nin >= 1 && s.nin <= NIN_MAX, "inputs %u", cfg.inputs);
    make_stream(&b, &s, seed0);

    static run one, chunked, cloned;
    memset(&one, 0, sizeof one);
    memset(&chunked, 0, sizeof chunked);
    memset(&cloned, 0, sizeof cloned);
    uint64_t seed = seed0;
    feed(d1, &s, 0, s.n, 0, &seed, &one);
    finish(d1, &one);
    check_events(&one, d1, cfg.sample_rate, (cfg.inputs & TORSIO_IN_IQ_REF) != 0);

    /* The same stream in chunks of 1..chunk frames, cloned at the middle. */
    static const size_t chunks[] = {1, 7, 64, 1000, 4096, 30000};
    size_t chunk = chunks[chunk_sel % 6];
    torsio_detector *d2 = torsio_detect_create(&cfg, &err);
    FUZZ_REQUIRE(d2 != NULL, "second create of the same config failed: %d", err);
    seed = seed0;
    size_t half = s.n / 2;
    feed(d2, &s, 0, half, chunk, &seed, &chunked);
    torsio_detector *d3 = torsio_detect_clone(d2);
    FUZZ_REQUIRE(d3 != NULL, "clone");
    cloned = chunked;
    uint64_t seed3 = seed;
    feed(d3, &s, half, s.n, chunk, &seed3, &cloned);
    finish(d3, &cloned);
    feed(d2, &s, half, s.n, chunk, &seed, &chunked);
    finish(d2, &chunked);
    same_runs(&one, &chunked, "one call vs chunks");
    /* Gaps: every frame with a non-finite sample counted, out-of-range ones at most where a
     * finite sample is beyond range_A or beyond 1e30 A, which detect.h makes an outlier whatever
     * range_A says. */
    uint64_t nonfinite = 0, beyond = 0;
    for (size_t k = 0; k < (size_t)one.pos; k++) {
        int nf = 0, oor = 0;
        for (size_t j = 0; j < s.nin; j++) {
            float v = s.x[k * s.nin + j];
            nf |= !isfinite(v);
            oor |= isfinite(v) && fabs(v) > fmin(cfg.range_A, 1e30);
        }
        nonfinite += (uint64_t)nf;
        beyond += (uint64_t)oor;
    }
    FUZZ_REQUIRE(one.st.nonfinite == nonfinite, "stats: %llu non-finite frames, %llu in the stream",
                 (unsigned long long)one.st.nonfinite, (unsigned long long)nonfinite);
    FUZZ_REQUIRE(one.st.out_of_range <= beyond, "stats: %llu out-of-range frames, at most %llu",
                 (unsigned long long)one.st.out_of_range, (unsigned long long)beyond);
    FUZZ_REQUIRE(one.st.gaps <= one.st.nonfinite + one.st.out_of_range, "stats: %llu gaps",
                 (unsigned long long)one.st.gaps);
    same_runs(&chunked, &cloned, "clone vs original");

    /* reset: back to the start. */
    torsio_detect_reset(d1);
    FUZZ_REQUIRE(torsio_detect_position(d1) == 0 && torsio_detect_overflow(d1) == 0, "reset");

    torsio_detect_track tr;
    if (torsio_detect_get_track(d2, &tr) == 0)
        FUZZ_REQUIRE(!isinf(tr.freq_hz) && !isinf(tr.amp_A) && !isinf(tr.noise_A),
                     "track: f %g A %g noise %g", tr.freq_hz, tr.amp_A, tr.noise_A);
    torsio_detect_destroy(d3);
    torsio_detect_destroy(d2);
    torsio_detect_destroy(d1);
    free(s.x);
    return 0;
}
