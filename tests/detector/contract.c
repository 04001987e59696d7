/* Contract of the detector API (STYLE.md): every invalid configuration gives NULL and its own
 * error code, every code has its own message, NULL handles and arguments are safe, non-finite
 * samples are refused at the boundary, overflow of the event buffer is counted. */
#include <string.h>

#include "check.h"
#include "synth.h"

static int create_err(const torsio_detect_config *c)
{
    int err = -1;
    torsio_detector *d = torsio_detect_create(c, &err);
    CHECK(d == NULL, "invalid config accepted (err %d)", err);
    torsio_detect_destroy(d);
    return err;
}

int main(void)
{
    torsio_detect_config c0, c;
    torsio_detect_config_default(&c0);
    int err = -1;
    torsio_detector *d = torsio_detect_create(&c0, &err);
    CHECK(d != NULL && err == 0, "default config: err %d", err);

    /* every code has a distinct, non-empty message; unknown codes too */
    for (int a = 0; a <= TORSIO_DETECT_ERR_RATE_HIGH + 1; a++) {
        const char *ma = torsio_detect_strerror(a);
        CHECK(ma != NULL && ma[0] != 0, "message for %d", a);
        for (int b = 0; b < a; b++)
            CHECK(strcmp(ma, torsio_detect_strerror(b)) != 0, "codes %d and %d share a message", a,
                  b);
    }
    CHECK(torsio_detect_strerror(-5) != NULL, "negative code");

    /* the optional stator frequency: NaN (unknown) and any finite value below Nyquist */
    CHECK(torsio_detect_set_stator_hz(NULL, 30.0) == TORSIO_DETECT_ERR_NULL, "f1: NULL");
    CHECK(torsio_detect_set_stator_hz(d, NAN) == 0, "f1: NaN is unknown");
    CHECK(torsio_detect_set_stator_hz(d, 30.0) == 0, "f1 30 Hz");
    CHECK(torsio_detect_set_stator_hz(d, -30.0) == 0, "f1 -30 Hz (reverse)");
    CHECK(torsio_detect_set_stator_hz(d, INFINITY) == TORSIO_DETECT_ERR_STATOR, "f1 inf");
    CHECK(torsio_detect_set_stator_hz(d, -INFINITY) == TORSIO_DETECT_ERR_STATOR, "f1 -inf");
    CHECK(torsio_detect_set_stator_hz(d, 2500.0) == TORSIO_DETECT_ERR_STATOR, "f1 at Nyquist");
    CHECK(torsio_detect_create(NULL, &err) == NULL && err == TORSIO_DETECT_ERR_NULL, "NULL cfg");
    CHECK(torsio_detect_create(NULL, NULL) == NULL, "NULL cfg and err");

    /* table of invalid edits */
    typedef struct {
        const char *what;
        int field; /* which edit */
        double v;
        int code;
    } edit;
    static const edit ed[] = {
        {"rate NaN", 0, NAN, TORSIO_DETECT_ERR_RATE},
        {"rate inf", 0, INFINITY, TORSIO_DETECT_ERR_RATE},
        {"rate 0", 0, 0.0, TORSIO_DETECT_ERR_RATE},
        {"rate negative", 0, -5000.0, TORSIO_DETECT_ERR_RATE},
        {"rate below 4x band", 0, 250.0, TORSIO_DETECT_ERR_RATE},
        {"rate above 10 MHz", 0, 2e7, TORSIO_DETECT_ERR_RATE_HIGH},
        {"band lo >= hi", 1, 60.0, TORSIO_DETECT_ERR_BAND},
        {"band lo negative", 2, -1.0, TORSIO_DETECT_ERR_BAND},
        {"band above Nyquist", 3, 3000.0, TORSIO_DETECT_ERR_BAND},
        {"band NaN", 4, NAN, TORSIO_DETECT_ERR_BAND},
        {"band hi too high for rate", 5, 1400.0, TORSIO_DETECT_ERR_RATE},
        {"false alarm 0", 6, 0.0, TORSIO_DETECT_ERR_FALARM},
        {"false alarm negative", 6, -1.0, TORSIO_DETECT_ERR_FALARM},
        {"false alarm > 3600", 6, 3601.0, TORSIO_DETECT_ERR_FALARM},
        {"false alarm NaN", 6, NAN, TORSIO_DETECT_ERR_FALARM},
        {"min amp negative", 7, -0.1, TORSIO_DETECT_ERR_AMPLITUDE},
        {"min amp inf", 7, INFINITY, TORSIO_DETECT_ERR_AMPLITUDE},
        {"min axle negative", 8, -1.0, TORSIO_DETECT_ERR_AMPLITUDE},
        {"min axle NaN", 8, NAN, TORSIO_DETECT_ERR_AMPLITUDE},
        {"duration negative", 9, -0.01, TORSIO_DETECT_ERR_DURATION},
        {"duration > 60 s", 9, 61.0, TORSIO_DETECT_ERR_DURATION},
        {"duration NaN", 9, NAN, TORSIO_DETECT_ERR_DURATION},
        {"inputs without i1q", 10, TORSIO_IN_ID, TORSIO_DETECT_ERR_INPUTS},
        {"inputs unknown bit", 10, TORSIO_IN_IQ | 64u, TORSIO_DETECT_ERR_INPUTS},
        {"inputs none", 10, 0, TORSIO_DETECT_ERR_INPUTS},
        {"range 0", 11, 0.0, TORSIO_DETECT_ERR_RANGE},
        {"range negative", 11, -5.0, TORSIO_DETECT_ERR_RANGE},
        {"range NaN", 11, NAN, TORSIO_DETECT_ERR_RANGE},
        {"lines too many", 12, TORSIO_DETECT_MAX_LINES + 1, TORSIO_DETECT_ERR_LINES},
        {"lines negative count", 12, -1, TORSIO_DETECT_ERR_LINES},
        {"line at 0 Hz", 13, 0.0, TORSIO_DETECT_ERR_LINES},
        {"line at Nyquist", 13, 2500.0, TORSIO_DETECT_ERR_LINES},
        {"line NaN", 13, NAN, TORSIO_DETECT_ERR_LINES},
    };
    for (size_t i = 0; i < sizeof ed / sizeof ed[0]; i++) {
        c = c0;
        switch (ed[i].field) {
        case 0: c.sample_rate = ed[i].v; break;
        case 1:
            c.band_lo = ed[i].v;
            c.band_hi = 50.0;
            break;
        case 2:
            c.band_lo = ed[i].v;
            c.band_hi = 70.0;
            break;
        case 3:
            c.band_lo = 45.0;
            c.band_hi = ed[i].v;
            break;
        case 4:
            c.band_lo = ed[i].v;
            c.band_hi = 70.0;
            break;
        case 5:
            c.band_lo = 45.0;
            c.band_hi = ed[i].v;
            break;
        case 6: c.false_alarm_per_h = ed[i].v; break;
        case 7: c.min_amp_A = ed[i].v; break;
        case 8: c.min_axle_kNm = ed[i].v; break;
        case 9: c.min_duration = ed[i].v; break;
        case 10: c.inputs = (unsigned)ed[i].v; break;
        case 11: c.range_A = ed[i].v; break;
        case 12: c.n_lines = (int)ed[i].v; break;
        case 13:
            c.n_lines = 1;
            c.lines_hz[0] = ed[i].v;
            break;
        }
        int e = create_err(&c);
        CHECK(e == ed[i].code, "%s: got code %d (%s), want %d", ed[i].what, e,
              torsio_detect_strerror(e), ed[i].code);
    }
    /* a drive that does not validate */
    torsio_drive bad_drive;
    torsio_drive_default(&bad_drive);
    bad_drive.c_S = -1.0;
    c = c0;
    c.drive = &bad_drive;
    CHECK(create_err(&c) == TORSIO_DETECT_ERR_DRIVE, "bad drive");
    /* a drive whose axle is so stiff that no wheelset mode lies in a plausible place still
     * validates or fails with DRIVE/MODEL, never crashes */
    torsio_drive odd;
    torsio_drive_default(&odd);
    odd.c_S = odd.c_S * 1e3;
    c.drive = &odd;
    {
        int e = 0;
        torsio_detector *x = torsio_detect_create(&c, &e);
        CHECK(x != NULL || e == TORSIO_DETECT_ERR_MODEL || e == TORSIO_DETECT_ERR_RATE ||
                  e == TORSIO_DETECT_ERR_DRIVE,
              "stiff axle: code %d", e);
        torsio_detect_destroy(x);
    }
    /* a very soft axle (wheelset mode near 1.3 Hz): the predicted band would reach below 0 Hz;
     * the drive is refused for detection with its own code, never planned into a band <= 0 */
    {
        torsio_drive soft;
        torsio_drive_default(&soft);
        soft.c_S = 5e3;
        c = c0;
        c.drive = &soft;
        int e = 0;
        torsio_detector *x = torsio_detect_create(&c, &e);
        double lo = 0.0;
        if (x)
            torsio_detect_band(x, &lo, NULL, NULL);
        printf("soft axle: code %d (%s), band_lo %.2f\n", e, torsio_detect_strerror(e), lo);
        CHECK(x == NULL && e == TORSIO_DETECT_ERR_MODEL_BAND, "soft axle: code %d, band_lo %.2f", e,
              lo);
        torsio_detect_destroy(x);
    }
    /* the config is copied: changing the caller's drive afterwards changes nothing */
    {
        torsio_drive dv;
        torsio_drive_default(&dv);
        c = c0;
        c.drive = &dv;
        torsio_detector *x = torsio_detect_create(&c, &err);
        double lo1, hi1, f1;
        torsio_detect_band(x, &lo1, &hi1, &f1);
        dv.J_Wl = dv.J_Wr = 1.0;
        torsio_detector *y = torsio_detect_clone(x);
        double lo2, hi2, f2;
        torsio_detect_band(y, &lo2, &hi2, &f2);
        CHECK(x && y && lo1 == lo2 && hi1 == hi2 && f1 == f2, "config copied");
        CHECK_NEAR(f1, 52.9, 0.3, "predicted mode (new wheels)");
        CHECK(lo1 < 52.9 && hi1 > 65.1, "predicted band covers wear: %.2f-%.2f", lo1, hi1);
        torsio_detect_destroy(x);
        torsio_detect_destroy(y);
    }
    /* explicit band */
    c = c0;
    c.band_lo = 45.0;
    c.band_hi = 75.0;
    {
        torsio_detector *x = torsio_detect_create(&c, &err);
        double lo, hi;
        CHECK(x != NULL, "explicit band: %s", torsio_detect_strerror(err));
        torsio_detect_band(x, &lo, &hi, NULL);
        CHECK(lo == 45.0 && hi == 75.0, "explicit band kept");
        torsio_detect_destroy(x);
    }

    /* NULL handling */
    torsio_detect_destroy(NULL);
    torsio_detect_reset(NULL);
    CHECK(torsio_detect_clone(NULL) == NULL, "clone NULL");
    size_t cnt = 99;
    float x1[4] = {860, 860, 860, 860};
    CHECK(torsio_detect_process(NULL, x1, 4, NULL, 0, &cnt) == TORSIO_DETECT_ERR_NULL && cnt == 0,
          "process NULL det");
    CHECK(torsio_detect_process(d, NULL, 4, NULL, 0, &cnt) == TORSIO_DETECT_ERR_NULL,
          "process NULL frames");
    CHECK(torsio_detect_process(d, x1, 4, NULL, 3, &cnt) == TORSIO_DETECT_ERR_NULL,
          "process NULL events with cap");
    CHECK(torsio_detect_process(d, NULL, 0, NULL, 0, &cnt) == 0 && cnt == 0, "empty chunk");
    CHECK(torsio_detect_position(d) == 0, "nothing consumed");
    CHECK(torsio_detect_process(d, x1, 4, NULL, 0, NULL) == 0, "count may be NULL");
    CHECK(torsio_detect_position(d) == 4, "4 consumed");
    torsio_detect_track tr;
    CHECK(torsio_detect_get_track(NULL, &tr) == TORSIO_DETECT_ERR_NULL, "track NULL");
    CHECK(torsio_detect_get_track(d, NULL) == TORSIO_DETECT_ERR_NULL, "track out NULL");
    CHECK(torsio_detect_band(NULL, NULL, NULL, NULL) == TORSIO_DETECT_ERR_NULL, "band NULL");
    CHECK(torsio_detect_flush(NULL, NULL, 0, &cnt) == TORSIO_DETECT_ERR_NULL, "flush NULL");

    /* non-finite and out-of-range samples: a gap, consumed and counted, not the end */
    float bad[6] = {860, 860, NAN, 860, 860, 860};
    CHECK(torsio_detect_process(d, bad, 6, NULL, 0, &cnt) == 0, "NaN is a gap");
    CHECK(torsio_detect_position(d) == 10, "the whole chunk consumed: %lld",
          (long long)torsio_detect_position(d));
    bad[2] = INFINITY;
    bad[4] = -INFINITY;
    CHECK(torsio_detect_process(d, bad, 6, NULL, 0, &cnt) == 0, "inf is a gap");
    bad[2] = 1e6f; /* beyond the default range of 10 kA */
    bad[4] = 860.0f;
    CHECK(torsio_detect_process(d, bad, 6, NULL, 0, &cnt) == 0, "out of range is a gap");
    float two[4] = {860, NAN, NAN, 860}; /* two in a row: a gap */
    CHECK(torsio_detect_process(d, two, 4, NULL, 0, &cnt) == 0, "a two-frame gap");
    {
        torsio_detect_input_stats st;
        torsio_detect_get_input_stats(d, &st);
        CHECK(st.gaps == 1 && st.nonfinite == 5, "two NaN in a row: gaps %llu",
              (unsigned long long)st.gaps);
    }
    {
        torsio_detect_input_stats st;
        CHECK(torsio_detect_get_input_stats(NULL, &st) == TORSIO_DETECT_ERR_NULL, "stats NULL");
        CHECK(torsio_detect_get_input_stats(d, &st) == 0, "stats");
        /* the first four bad frames stood alone between plausible ones (held like a spike, no
         * gap); the last two made one */
        CHECK(st.frames == 26 && st.nonfinite == 5 && st.out_of_range == 1 && st.gaps == 1,
              "stats: frames %llu nonfinite %llu out of range %llu gaps %llu",
              (unsigned long long)st.frames, (unsigned long long)st.nonfinite,
              (unsigned long long)st.out_of_range, (unsigned long long)st.gaps);
    }

    /* warm-up: within 0.5 s at every supported rate, 0 for NULL */
    printf("warm-up: %lld frames\n", (long long)torsio_detect_warmup(d));
    CHECK(torsio_detect_warmup(d) > 500 && torsio_detect_warmup(d) <= 2500, "warm-up %lld",
          (long long)torsio_detect_warmup(d));
    CHECK(torsio_detect_warmup(NULL) == 0, "warm-up NULL");
    {
        static const double rates[] = {400, 1000, 2000, 4000, 5000, 8000, 10000, 20000, 48000};
        for (size_t k = 0; k < sizeof rates / sizeof rates[0]; k++) {
            torsio_detect_config rc;
            torsio_detect_config_default(&rc);
            rc.sample_rate = rates[k];
            int e2 = 0;
            torsio_detector *dr = torsio_detect_create(&rc, &e2);
            CHECK(dr != NULL, "create at %g Hz: %s", rates[k], torsio_detect_strerror(e2));
            double w = dr ? (double)torsio_detect_warmup(dr) / rates[k] : 1e9;
            CHECK(w <= 0.5, "warm-up at %g Hz: %.3f s", rates[k], w);
            torsio_detect_destroy(dr);
        }
    }

    /* state size: the goal of 32 KiB per channel */
    size_t sb = torsio_detect_state_bytes(d);
    printf("state bytes: %zu\n", sb);
    CHECK(sb > 1000 && sb <= 32768, "state bytes %zu", sb);
    /* ... at every accepted rate, on the default and the worn drive (the polyphase table grew
     * with the decimation factor: 33 040 B at 48 kHz, 39 056 B from 192 kHz, before the half
     * table and the pre-decimation) */
    {
        static const double rates[] = {1000,  2500,   5000,   8000,   16000, 20000,
                                       25000, 40000,  44100,  48000,  64000, 72000,
                                       96000, 128000, 192000, 384000, 1e6,   1e7};
        static torsio_drive worn;
        torsio_drive_default_worn(&worn);
        for (int v = 0; v < 2; v++)
            for (size_t k = 0; k < sizeof rates / sizeof rates[0]; k++) {
                torsio_detect_config rc;
                torsio_detect_config_default(&rc);
                rc.sample_rate = rates[k];
                if (v)
                    rc.drive = &worn;
                int e2 = 0;
                torsio_detector *dr = torsio_detect_create(&rc, &e2);
                CHECK(dr != NULL, "create at %g Hz: %s", rates[k], torsio_detect_strerror(e2));
                size_t b = torsio_detect_state_bytes(dr);
                CHECK(b > 1000 && b <= 32768, "%s drive, %g Hz: state bytes %zu",
                      v ? "worn" : "default", rates[k], b);
                torsio_detect_destroy(dr);
            }
    }

    /* overflow: an oscillation raises at least a torsion event; cap 0 counts it */
    {
        size_t n;
        float *q = synth_lone_osc(5000, 8, 7, 5.0, 2.0, &n);
        torsio_detector *x = torsio_detect_create(&c0, &err);
        size_t got = 1;
        CHECK(torsio_detect_process(x, q, n, NULL, 0, &got) == 0 && got == 0, "cap 0");
        CHECK(torsio_detect_overflow(x) >= 1, "overflow counted: %llu",
              (unsigned long long)torsio_detect_overflow(x));
        torsio_detect_reset(x);
        CHECK(torsio_detect_overflow(x) == 0 && torsio_detect_position(x) == 0, "reset clears");
        torsio_event ev[16];
        size_t ne = run_det(x, q, n, 1, 0, 1, ev, 16);
        CHECK(ne >= 2 && torsio_detect_overflow(x) == 0, "with room: %zu events", ne);
        for (size_t i = 0; i < ne; i++) {
            CHECK(ev[i].kind >= 1 && ev[i].kind <= 3, "kind");
            CHECK(ev[i].onset <= ev[i].start, "onset <= start");
            CHECK(ev[i].phase == TORSIO_EV_RAISED ? ev[i].end == -1 : ev[i].end >= ev[i].start,
                  "end");
            CHECK(ev[i].confidence >= 0 && ev[i].confidence <= 1, "confidence");
        }
        torsio_detect_destroy(x);
        free(q);
    }
    torsio_detect_destroy(d);
    return check_report();
}
