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
 *     and count, starts within 20 ms, frequencies within 0.2 Hz, amplitudes within 5 %. */
#include "check.h"
#include "phase_synth.h"
#include "torsio/detect.h"
#include "torsio/phase.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define FS  5000.0
#define DUR 20.0
#define CAP 64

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

/* Detector over i1q (n frames); chunks of 997 frames. */
static void detect(const float *iq, long n, evs *out)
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
    for (long k = 0; k < n; k += 997) {
        long m = n - k < 997 ? n - k : 997;
        torsio_detect_process(d, iq + k, (size_t)m, ev, CAP, &cnt);
        collect(out, ev, cnt);
    }
    torsio_detect_flush(d, ev, CAP, &cnt);
    collect(out, ev, cnt);
    torsio_detect_destroy(d);
}

/* Synthesise, transform; fills iq_true and iq_phase (n frames each). f1 ramps at rate0 for the
 * first second, then at 2 Hz/s. */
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

static void print(const char *what, const evs *e)
{
    printf("%s: %d event%s\n", what, e->n, e->n == 1 ? "" : "s");
    for (int i = 0; i < e->n; i++)
        printf("  kind %d start %.3f s end %.3f s freq %.2f Hz amp %.3f A\n", e->v[i].kind,
               (double)e->v[i].start / FS, (double)e->v[i].end / FS, e->v[i].freq_hz,
               e->v[i].amp_A);
}

int main(void)
{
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
    return check_report();
}
