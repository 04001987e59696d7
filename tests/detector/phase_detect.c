/* The phase transform in front of the detector (what `torsio detect --phases` does), on
 * synthesised phase currents of the seed scenario's operating point: i1d 320 A, i1q 860 A,
 * f1 starting at 17 Hz and ramping at 2 Hz/s (the train accelerating from 5 m/s), 0.5 A rms of
 * noise per phase, 5 kHz, 20 s.
 *   - quiet run (no oscillation), f1 ramp from the first sample: no event at all, in particular
 *     none in the first 1.5 s (the PLL of torsio 0.2 pulled in from the first two samples and
 *     could raise a false slip there), for 3 seeds, three and two phases, and for a start
 *     during a slip-like f1 ramp of 30 Hz/s over the first second;
 *   - an oscillation of 2 A at 53 Hz in i1q from 8 s to 10 s (about 46 kN m through the default
 *     drive's 0.043 A/kN m): the same events as the detector gives on the true i1q: same kinds
 *     and count, starts within 20 ms, frequencies within 0.2 Hz, amplitudes within 5 %;
 *   - the stator frequency (torsio_detect_set_stator_hz, every 10 ms from the transform's f1):
 *     phase-sensor gain mismatch (+0.2 %, -0.1 %, -0.1 %) puts a line of about 0.8 A at 2 f1 into
 *     i1q without the sensor calibration (cal_tau_s 0); with f1 = 27 Hz it sits at 54 Hz in the
 *     band, over the 5 kN m limit. Without f1 the detector flags it (an unexplained stationary
 *     tone); with the transform's f1 it raises nothing. With the calibration (the default) the
 *     line is not there: nothing raised with f1 or without, and an oscillation of 2 A at 60 Hz
 *     is flagged;
 *   - sensor errors with an oscillation at 4-6 s (sensors_osc): flagged within 0.4 s; with the
 *     harsh sensors and the oscillation from the first sample, within 1 s;
 *   - an oscillation of 3x the limit present from the first sample (i1q 600 A, f1 31 and 20 Hz,
 *     three and two phases): flagged within 1 s of the start (the rule). */
#include "check.h"
#include "phase_synth.h"
#include "torsio/detect.h"
#include "torsio/phase.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define FS      5000.0
#define DUR     20.0
#define CAP     64
#define TORSION TORSIO_EV_TORSION
#define WARNING TORSIO_EV_WARNING

typedef struct evs {
    torsio_event v[CAP];
    int n;
} evs;

static void collect(evs *e, const torsio_event *ev, size_t cnt)
{
    for (size_t k = 0; k < cnt; k++)
        if (ev[k].phase == TORSIO_EV_CLEARED && e->n < CAP)
            e->v[e->n++] = ev[k];
}

/* Detector over i1q (n frames); chunks of 997 frames, or with f1 (not NULL) pieces of 10 ms on
 * the absolute grid with the stator frequency set before each. */
static void detect_f1(const float *iq, const float *f1, long n, evs *out)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.sample_rate = FS;
    int err = 0;
    torsio_detector *d = torsio_detect_create(&c, &err);
    CHECK(d != NULL, "detector: %s", torsio_detect_strerror(err));
    if (!d)
        return;
    torsio_event ev[CAP];
    size_t cnt = 0;
    out->n = 0;
    long step = f1 ? (long)(FS / 100.0) : 997;
    int set_ok = 1;
    for (long k = 0; k < n; k += step) {
        long m = n - k < step ? n - k : step;
        if (f1)
            set_ok &= torsio_detect_set_stator_hz(d, f1[k]) == 0;
        torsio_detect_process(d, iq + k, (size_t)m, ev, CAP, &cnt);
        collect(out, ev, cnt);
    }
    CHECK(set_ok, "torsio_detect_set_stator_hz accepted every f1 (NaN while not locked)");
    torsio_detect_flush(d, ev, CAP, &cnt);
    collect(out, ev, cnt);
    torsio_detect_destroy(d);
}

/* Synthesise, transform; fills iq_true and iq_phase (n frames each). f1 ramps at rate0 for the
 * first second, then at 2 Hz/s. */
static void print(const char *what, const evs *e)
{
    printf("%s: %d event%s\n", what, e->n, e->n == 1 ? "" : "s");
    for (int i = 0; i < e->n; i++)
        printf("  kind %d start %.3f s end %.3f s freq %.2f Hz amp %.3f A\n", e->v[i].kind,
               (double)e->v[i].start / FS, (double)e->v[i].end / FS, e->v[i].freq_hz,
               e->v[i].amp_A);
}

static void detect(const float *iq, long n, evs *out) { detect_f1(iq, NULL, n, out); }

/* Phase currents at constant f1 with gain mismatch (a 2 f1 line in i1q) and optionally an
 * oscillation of osc_A at 60 Hz from 8 to 10 s; the transform's i1q and f1. */
static long gains(double f1, double osc_A, double cal_tau_s, float *iq_phase, float *f1_out)
{
    long n = (long)(DUR * FS);
    float *abc = malloc((size_t)n * 3 * sizeof *abc);
    psynth ps = {21};
    const double g[3] = {0.002, -0.001, -0.001};
    for (long k = 0; k < n; k++) {
        double t = (double)k / FS;
        double iq = 860.0 + (t >= 8.0 && t < 10.0 ? osc_A * sin(2.0 * M_PI * 60.0 * t) : 0.0);
        ps_frame(&ps, 2.0 * M_PI * f1 * t, 1, 320.0, iq, 0.5, 3, abc + 3 * k);
        for (int j = 0; j < 3; j++)
            abc[3 * k + j] *= (float)(1.0 + g[j]);
    }
    torsio_phase_config c;
    torsio_phase_config_default(&c);
    c.sample_rate = FS;
    c.cal_tau_s = cal_tau_s;
    torsio_phase *p = torsio_phase_create(&c, NULL);
    ps_phase_iq(p, abc, n, iq_phase, f1_out);
    torsio_phase_destroy(p);
    free(abc);
    return n;
}

static int count_kind(const evs *e, int kind, double t0, double t1)
{
    int c = 0;
    for (int i = 0; i < e->n; i++)
        if (e->v[i].kind == kind && (double)e->v[i].start / FS >= t0 &&
            (double)e->v[i].start / FS < t1)
            c++;
    return c;
}

/* An oscillation of osc_A at 52.9 Hz in i1q (600 A, i1d 320 A) present from the first sample,
 * f1 constant: the transform's i1q and f1 into the detector; the first torsion raise [s]. */
static double from_start(int nphase, double f1, double osc_A)
{
    long n = (long)(5.0 * FS);
    float *abc = malloc((size_t)n * 3 * sizeof *abc);
    float *iq = malloc((size_t)n * sizeof *iq), *f = malloc((size_t)n * sizeof *f);
    psynth ps = {31};
    for (long k = 0; k < n; k++) {
        double t = (double)k / FS;
        ps_frame(&ps, 2.0 * M_PI * f1 * t + 0.3, 1, 320.0,
                 600.0 + osc_A * sin(2.0 * M_PI * 52.9 * t), 0.5, nphase,
                 abc + (size_t)k * (size_t)nphase);
    }
    torsio_phase_config c;
    torsio_phase_config_default(&c);
    c.sample_rate = FS;
    c.n_phases = nphase;
    torsio_phase *p = torsio_phase_create(&c, NULL);
    ps_phase_iq(p, abc, n, iq, f);
    evs e;
    detect_f1(iq, f, n, &e);
    double first = NAN;
    for (int i = 0; i < e.n; i++)
        if (e.v[i].kind == TORSION && isnan(first))
            first = (double)e.v[i].start / FS;
    torsio_phase_destroy(p);
    free(abc);
    free(iq);
    free(f);
    return first;
}

static void stator(void)
{
    long n = (long)(DUR * FS);
    float *iq = malloc((size_t)n * sizeof *iq), *f1 = malloc((size_t)n * sizeof *f1);
    evs a, b;
    /* without the sensor calibration (cal_tau_s 0) the line is in i1q: flagged as an
     * unexplained tone without f1, explained with it */
    gains(27.0, 0.0, 0.0, iq, f1);
    detect_f1(iq, NULL, n, &a);
    detect_f1(iq, f1, n, &b);
    print("no calibration: 2 f1 line at 54 Hz, no f1", &a);
    print("no calibration: 2 f1 line at 54 Hz, the PLL's f1", &b);
    CHECK(count_kind(&a, TORSION, 0, DUR) >= 1, "without f1 the 2 f1 line is flagged (%d)", a.n);
    CHECK(count_kind(&b, TORSION, 0, DUR) == 0 && count_kind(&b, WARNING, 0, DUR) == 0,
          "with f1 the line is explained: %d events", b.n);
    /* with it (the default) the transform takes the gain mismatch out: no line, nothing
     * raised with f1 or without */
    gains(27.0, 0.0, 4.0, iq, f1);
    detect_f1(iq, NULL, n, &a);
    detect_f1(iq, f1, n, &b);
    print("calibrated: gain mismatch, no f1", &a);
    print("calibrated: gain mismatch, the PLL's f1", &b);
    CHECK(a.n == 0 && b.n == 0, "calibrated: %d / %d events", a.n, b.n);
    gains(27.0, 2.0, 4.0, iq, f1);
    detect_f1(iq, f1, n, &b);
    print("calibrated, + 2 A at 60 Hz from 8 s, the PLL's f1", &b);
    CHECK(count_kind(&b, TORSION, 8.0, 9.0) == 1 && count_kind(&b, TORSION, 0, 8.0) == 0,
          "with f1: the oscillation beside the line is flagged, nothing before it");
    free(iq);
    free(f1);
}

/* Sensor errors as recorders have them (torsio/phase.h 1b; bench/stress "--phases: oscillation
 * 4-6 s"): i1d 320 A, i1q 600 A, f1 ramping 20 Hz + 2 Hz/s (2 f1 sweeps the band), an
 * oscillation of 3x the limit (0.57 A at 52.9 Hz) from 4 to 6 s, 0.5 A noise per phase, the
 * transform's f1 handed to the detector every 10 ms as `torsio detect --phases` does. Flagged
 * within 0.4 s of its start with the sensor calibration; before it (torsio of round 5) the
 * simulator's default offsets (0.3, -0.2, 0.1 A) delayed the flag by 1.3 s and offsets of
 * (2, -1.5, 0.5) A with 1 % gain errors hid it. Cases: those harsh sensors; two sensors with the
 * default offsets; small currents (i1d 40 A, i1q 15 A, id0 40 A) with the default offsets.
 * Returns the first torsion raise after 3.5 s minus 4 s (NaN: none). */
static double sensors_osc_at(int nphase, double id, double iqdc, const double off[3],
                             const double gain[3], double cal_tau_s, double t_osc, uint64_t seed)
{
    long n = (long)(10.0 * FS);
    float *abc = malloc((size_t)n * 3 * sizeof *abc);
    float *iq = malloc((size_t)n * sizeof *iq), *f = malloc((size_t)n * sizeof *f);
    psynth ps = {seed};
    for (long k = 0; k < n; k++) {
        double t = (double)k / FS,
               osc = t >= t_osc && t < t_osc + 2.0 ? 0.57 * sin(2.0 * M_PI * 52.9 * t) : 0;
        float ph[3];
        ps_frame(&ps, 2.0 * M_PI * (20.0 * t + t * t) + 0.3, 1, id, iqdc + osc, 0.0, 3, ph);
        for (int j = 0; j < nphase; j++)
            abc[(size_t)k * (size_t)nphase + (size_t)j] =
                (float)((1.0 + gain[j]) * ph[j] + off[j] + 0.5 * ps_gauss(&ps));
    }
    torsio_phase_config c;
    torsio_phase_config_default(&c);
    c.sample_rate = FS;
    c.n_phases = nphase;
    c.id0_A = id;
    c.cal_tau_s = cal_tau_s;
    torsio_phase *p = torsio_phase_create(&c, NULL);
    ps_phase_iq(p, abc, n, iq, f);
    evs e;
    detect_f1(iq, f, n, &e);
    double first = NAN;
    for (int i = 0; i < e.n; i++)
        if (e.v[i].kind == TORSION && (double)e.v[i].start / FS >= t_osc - 0.5 && isnan(first))
            first = (double)e.v[i].start / FS - t_osc;
    torsio_phase_destroy(p);
    free(abc);
    free(iq);
    free(f);
    return first;
}

static double sensors_osc(int nphase, double id, double iqdc, const double off[3],
                          const double gain[3], double cal_tau_s)
{
    return sensors_osc_at(nphase, id, iqdc, off, gain, cal_tau_s, 4.0, 41);
}

static void sensors(void)
{
    const double harsh_o[3] = {2.0, -1.5, 0.5}, harsh_g[3] = {0.01, -0.01, 0.0};
    const double def_o[3] = {0.3, -0.2, 0.1}, def_g[3] = {1e-4, -5e-5, -5e-5};
    struct {
        const char *what;
        int nphase;
        double id, iq;
        const double *o, *g;
    } cs[] = {{"offsets (2, -1.5, 0.5) A, gains 1 %", 3, 320.0, 600.0, harsh_o, harsh_g},
              {"two sensors, default offsets", 2, 320.0, 600.0, def_o, def_g},
              {"i1d 40 A, i1q 15 A, id0 40 A, default offsets", 3, 40.0, 15.0, def_o, def_g}};
    for (int i = 0; i < 3; i++) {
        double lat = sensors_osc(cs[i].nphase, cs[i].id, cs[i].iq, cs[i].o, cs[i].g, 4.0);
        double raw = sensors_osc(cs[i].nphase, cs[i].id, cs[i].iq, cs[i].o, cs[i].g, 0.0);
        printf("oscillation 4-6 s, %s: flagged %.3f s after its start (no calibration: %.3f s)\n",
               cs[i].what, lat, raw);
        CHECK(lat >= 0.0 && lat <= 0.4, "%s: latency %.3f s", cs[i].what, lat);
    }
    /* the harsh sensors with the oscillation from the first sample (stress "--phases:
     * oscillation from the first sample", ph_3ph_harsh_start0_3x): the transform gives f1 only
     * once its calibration has used three revolutions (CAL_F1_REVS); given from the end of the
     * acquisition, while the output still carried the sensors' 2 A f1 line, the flag came 1.03 s
     * after the start (the bound is 1 s) */
    for (uint64_t seed = 41; seed < 47; seed++) {
        double t0 = sensors_osc_at(3, 320.0, 600.0, harsh_o, harsh_g, 4.0, 0.0, seed);
        printf("oscillation from the first sample, %s, seed %llu: flagged at %.3f s\n", cs[0].what,
               (unsigned long long)seed, t0);
        CHECK(t0 >= 0.0 && t0 <= 1.0, "from the first sample, %s, seed %llu: flagged at %.3f s",
              cs[0].what, (unsigned long long)seed, t0);
    }
}

static long run(uint64_t seed, int nphase, double rate0, double osc_A, float *iq_true,
                float *iq_phase)
{
    long n = (long)(DUR * FS);
    float *abc = malloc((size_t)n * 3 * sizeof *abc), *dq = malloc((size_t)n * 2 * sizeof *dq);
    psynth ps = {seed};
    double th = 0.0, f1 = 17.0;
    for (long k = 0; k < n; k++) {
        double t = (double)k / FS;
        double iq = 860.0 + (t >= 8.0 && t < 10.0 ? osc_A * sin(2.0 * M_PI * 53.0 * t) : 0.0);
        ps_frame(&ps, th, 1, 320.0, iq, 0.5, nphase, abc + (size_t)k * (size_t)nphase);
        iq_true[k] = (float)(iq + 0.5 * ps_gauss(&ps)); /* the same noise level in i1q */
        th += 2.0 * M_PI * f1 / FS;
        f1 += (t < 1.0 ? rate0 : 2.0) / FS;
    }
    torsio_phase_config c;
    torsio_phase_config_default(&c);
    c.sample_rate = FS;
    c.n_phases = nphase;
    torsio_phase *p = torsio_phase_create(&c, NULL);
    CHECK(p != NULL, "phase create");
    for (long k = 0; k < n; k += 1000) {
        long m = n - k < 1000 ? n - k : 1000;
        torsio_phase_process(p, abc + (size_t)k * (size_t)nphase, (size_t)m, dq + 2 * k, NULL);
    }
    for (long k = 0; k < n; k++)
        iq_phase[k] = dq[2 * k + 1];
    torsio_phase_destroy(p);
    free(abc);
    free(dq);
    return n;
}

int main(void)
{
    /* present from the first sample (issue 7: flagged within 1 s of the start): 3x the 5 kN m
     * limit (0.57 A); the transform outputs i1q from frame 0, so the detector sees no gap at
     * the start (with a 0.1 s gap there and f1 after it: 2.6-2.9 s) */
    const double fs1[3][2] = {{3, 31.0}, {2, 31.0}, {3, 20.0}};
    for (int i = 0; i < 3; i++) {
        double t = from_start((int)fs1[i][0], fs1[i][1], 0.57);
        printf("oscillation from the first sample, %d phases, f1 %.0f Hz: flagged at %.3f s\n",
               (int)fs1[i][0], fs1[i][1], t);
        CHECK(t <= 1.0, "from the first sample (%d phases, f1 %.0f Hz): flagged at %.3f s",
              (int)fs1[i][0], fs1[i][1], t);
    }
    long n = (long)(DUR * FS);
    float *iq_t = malloc((size_t)n * sizeof *iq_t), *iq_p = malloc((size_t)n * sizeof *iq_p);
    evs et, ep;
    struct {
        uint64_t seed;
        int nphase;
        double rate0;
    } quiet[] = {{1, 3, 2.0}, {2, 3, 2.0}, {3, 3, 2.0}, {4, 2, 2.0}, {5, 3, 30.0}, {6, 2, 30.0}};
    for (size_t i = 0; i < sizeof quiet / sizeof quiet[0]; i++) {
        run(quiet[i].seed, quiet[i].nphase, quiet[i].rate0, 0.0, iq_t, iq_p);
        detect(iq_p, n, &ep);
        char what[128];
        snprintf(what, sizeof what, "quiet, seed %llu, %d phases, start ramp %.0f Hz/s",
                 (unsigned long long)quiet[i].seed, quiet[i].nphase, quiet[i].rate0);
        print(what, &ep);
        CHECK(ep.n == 0, "%s: %d events on a quiet run", what, ep.n);
    }

    for (int nphase = 3; nphase >= 2; nphase--) {
        run(7, nphase, 2.0, 2.0, iq_t, iq_p);
        detect(iq_t, n, &et);
        detect(iq_p, n, &ep);
        print("oscillation 8-10 s, true i1q", &et);
        print(nphase == 3 ? "oscillation 8-10 s, 3 phases" : "oscillation 8-10 s, 2 phases", &ep);
        CHECK(et.n >= 1, "the true i1q gives a torsion event");
        CHECK(ep.n == et.n, "%d phases: %d events, true i1q %d", nphase, ep.n, et.n);
        for (int i = 0; i < ep.n && i < et.n; i++) {
            CHECK(ep.v[i].kind == et.v[i].kind, "event %d kind", i);
            CHECK(llabs(ep.v[i].start - et.v[i].start) <= (long long)(0.02 * FS),
                  "event %d start %.3f vs %.3f s", i, (double)ep.v[i].start / FS,
                  (double)et.v[i].start / FS);
            if (isfinite(et.v[i].freq_hz))
                CHECK_NEAR(ep.v[i].freq_hz, et.v[i].freq_hz, 0.2, "event frequency");
            if (isfinite(et.v[i].amp_A))
                CHECK_REL(ep.v[i].amp_A, et.v[i].amp_A, 0.05, "event amplitude");
        }
    }
    free(iq_t);
    free(iq_p);
    stator();
    sensors();
    return check_report();
}
