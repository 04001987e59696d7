/* The phase transform's inverter-harmonic canceller (torsio/phase.h, 5b) on synthesised phase
 * currents with the inverter's dead-time harmonics, as bench/stress's real-like --phases cases
 * give them: space-vector harmonics of orders -5, +7, -11, +13 of 0.2, 0.15, 0.08, 0.06 % of |i|
 * (i1d 320 A, i1q 600 A: about 2.4 A at 6 f1 and 1 A at 12 f1 in i1q), locked to the
 * fundamental's angle with random phases, 0.5 A rms of noise per phase, the simulator's default
 * sensor offsets and gains, 5 kHz. Cases and tolerances:
 *   - f1 constant 9.5 Hz (6 f1 = 57 Hz in the band, 12 f1 = 114 Hz above it) with a 3 x limit
 *     oscillation (0.57 A) at 52.9 Hz: over 1-5 s the output i1q carries at most 0.1 A at 6 f1
 *     and at 12 f1 (without the canceller, harm_tau_s 0: over 1 A, the lines as they are), and
 *     the oscillation within 5 % of its amplitude (4 Hz from 6 f1, the canceller leaves it);
 *   - f1 sweeping 8 -> 12 Hz (6 f1 through the band at 2.4 Hz/s): at most 0.15 A at 6 f1 in
 *     every 0.5 s window of 1-10 s (demodulated on the known angle);
 *   - a torque step (i1q 600 -> 300 A through a 150 Hz loop) without harmonics: the canceller
 *     adds no line, at most 0.1 A at 6 f1 over the 1 s after the step;
 *   - the detector behind it as torsio detect --phases (f1 every 10 ms), f1 sweeping 8 -> 12 Hz,
 *     the oscillation at 4-6 s: raised within 0.4 s of its start, one event, cleared within
 *     0.5 s of its end (stress H4 via phases: never flagged before the canceller), and with the
 *     slip-like sag of 5 A in 75 ms at 5 s instead of the oscillation: a slip flag within 0.15 s;
 *   - a chunked run (chunks of 1 .. 997 frames) gives the same output bit for bit. */
#include "check.h"
#include "phase_synth.h"
#include "torsio/detect.h"
#include "torsio/phase.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FS    5000.0
#define ID    320.0
#define IQ    600.0
#define FMODE 52.9
#define AOSC  0.57

typedef struct hcase {
    double f1_0, f1_dot; /* f1 = f1_0 + f1_dot t [Hz] */
    int harm;            /* the dead-time harmonics in the currents */
    double osc_t0, osc_t1, osc_A;
    double step_t; /* i1q 600 -> 300 A at this time (through a 150 Hz loop); < 0: none */
    double sag_t;  /* a 5 A sag of |i1q| in 75 ms at this time; < 0: none */
    double dur;    /* [s] */
} hcase;

static double angle_at(const hcase *c, double t)
{
    return 2.0 * M_PI * (c->f1_0 * t + 0.5 * c->f1_dot * t * t);
}

/* The phase currents (3 per frame) of case c, n frames. */
static float *synth(const hcase *c, long n)
{
    static const int ord[4] = {-5, 7, -11, 13};
    static const double rel[4] = {0.002, 0.0015, 0.0008, 0.0006};
    static const double off[3] = {0.3, -0.2, 0.1}, gain[3] = {1.0001, 0.99995, 0.99995};
    float *abc = malloc((size_t)n * 3 * sizeof *abc);
    psynth ps = {0x9e3779b97f4a7c15ull};
    double ph0[4];
    for (int k = 0; k < 4; k++)
        ph0[k] = 2.0 * M_PI * ps_urand(&ps);
    double loop = 0.0, a = 1.0 - exp(-2.0 * M_PI * 150.0 / FS);
    for (long k = 0; k < n; k++) {
        double t = (double)k / FS, th = angle_at(c, t);
        double iq = IQ;
        if (c->step_t >= 0.0 && t >= c->step_t)
            loop += a * (-300.0 - loop);
        iq += loop;
        if (t >= c->osc_t0 && t < c->osc_t1)
            iq += c->osc_A * sin(2.0 * M_PI * FMODE * (t - c->osc_t0));
        if (c->sag_t >= 0.0 && t >= c->sag_t)
            iq -= 5.0 * fmin(1.0, (t - c->sag_t) / 0.075);
        double complex i = (ID + I * iq) * cexp(I * th);
        if (c->harm) {
            double mag = cabs(i);
            for (int h = 0; h < 4; h++)
                i += rel[h] * mag * cexp(I * (ord[h] * th + ph0[h]));
        }
        for (int j = 0; j < 3; j++) {
            double x = creal(i * cexp(-2.0 * M_PI * I * j / 3.0));
            abc[3 * k + j] = (float)(gain[j] * x + off[j] + 0.5 * ps_gauss(&ps));
        }
    }
    return abc;
}

static torsio_phase *make(double harm_tau_s)
{
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    pc.sample_rate = FS;
    if (harm_tau_s >= 0.0)
        pc.harm_tau_s = harm_tau_s;
    int err = 0;
    torsio_phase *p = torsio_phase_create(&pc, &err);
    CHECK(p != NULL, "create: %s", torsio_phase_strerror(err));
    return p;
}

/* The transform over n frames: i1q (n) and f1 (n, may be NULL). */
static void transform(const float *abc, long n, double harm_tau_s, float *iq, float *f1)
{
    torsio_phase *p = make(harm_tau_s);
    ps_phase_iq(p, abc, n, iq, f1);
    torsio_phase_destroy(p);
}

static double case_angle(const void *c, long k) { return angle_at(c, (double)k / FS); }

/* Amplitude of i1q's content at order m of the known angle (m f1), over [t0, t1) [A]. */
static double order_amp(const hcase *c, const float *iq, double m, double t0, double t1)
{
    return ps_angle_amp(iq, (long)(t0 * FS), (long)(t1 * FS), m, case_angle, c);
}

static double time_angle(const void *ctx, long k)
{
    (void)ctx;
    return 2.0 * M_PI * (double)k / FS;
}

static double tone_amp(const float *iq, double f, double t0, double t1)
{
    return ps_angle_amp(iq, (long)(t0 * FS), (long)(t1 * FS), f, time_angle, NULL);
}

static void constant_f1(void)
{
    hcase c = {9.5, 0.0, 1, 0.0, 6.0, AOSC, -1.0, -1.0, 6.0};
    long n = (long)(c.dur * FS);
    float *abc = synth(&c, n), *iq = malloc((size_t)n * sizeof *iq);
    transform(abc, n, 0.0, iq, NULL);
    double l6_off = order_amp(&c, iq, 6.0, 1.0, 5.0), l12_off = order_amp(&c, iq, 12.0, 1.0, 5.0);
    transform(abc, n, -1.0, iq, NULL);
    double l6 = order_amp(&c, iq, 6.0, 1.0, 5.0), l12 = order_amp(&c, iq, 12.0, 1.0, 5.0);
    double osc = tone_amp(iq, FMODE, 1.0, 5.0);
    printf("f1 9.5 Hz: 6 f1 line %.3f A (without the canceller %.3f), 12 f1 %.3f A (%.3f), "
           "oscillation %.3f A of %.2f\n",
           l6, l6_off, l12, l12_off, osc, AOSC);
    CHECK(l6_off > 1.0 && l12_off > 0.5, "harm_tau_s 0 leaves the lines: %.3f / %.3f A", l6_off,
          l12_off);
    CHECK(l6 <= 0.1, "6 f1 line left: %.3f A", l6);
    CHECK(l12 <= 0.1, "12 f1 line left: %.3f A", l12);
    CHECK(fabs(osc - AOSC) <= 0.05 * AOSC, "oscillation 4 Hz from 6 f1: %.3f A", osc);
    free(abc);
    free(iq);
}

static void sweep(void)
{
    hcase c = {8.0, 0.4, 1, 0.0, 0.0, 0.0, -1.0, -1.0, 10.0};
    long n = (long)(c.dur * FS);
    float *abc = synth(&c, n), *iq = malloc((size_t)n * sizeof *iq);
    transform(abc, n, -1.0, iq, NULL);
    double worst = 0.0;
    for (double t = 1.0; t + 0.5 <= c.dur; t += 0.5) {
        double l6 = order_amp(&c, iq, 6.0, t, t + 0.5);
        worst = l6 > worst ? l6 : worst;
    }
    printf("f1 8 -> 12 Hz: largest 6 f1 line in 0.5 s windows of 1-10 s %.3f A\n", worst);
    CHECK(worst <= 0.15, "sweep: 6 f1 line left %.3f A", worst);
    free(abc);
    free(iq);
}

static void torque_step(void)
{
    hcase c = {9.5, 0.0, 0, 0.0, 0.0, 0.0, 3.0, -1.0, 5.0};
    long n = (long)(c.dur * FS);
    float *abc = synth(&c, n), *iq = malloc((size_t)n * sizeof *iq);
    transform(abc, n, -1.0, iq, NULL);
    double l6 = order_amp(&c, iq, 6.0, 3.2, 4.2);
    printf("i1q step 600 -> 300 A, no harmonics: 6 f1 content after it %.3f A\n", l6);
    CHECK(l6 <= 0.1, "torque step: canceller put %.3f A at 6 f1", l6);
    free(abc);
    free(iq);
}

static void chunking(void)
{
    hcase c = {8.0, 0.4, 1, 4.0, 6.0, AOSC, -1.0, -1.0, 3.0};
    long n = (long)(c.dur * FS);
    float *abc = synth(&c, n);
    float *a = malloc((size_t)n * 2 * sizeof *a), *b = malloc((size_t)n * 2 * sizeof *b);
    torsio_phase *p = make(-1.0);
    torsio_phase_process(p, abc, (size_t)n, a, NULL);
    torsio_phase_reset(p);
    long k = 0, len = 1;
    while (k < n) {
        long m = n - k < len ? n - k : len;
        torsio_phase_process(p, abc + 3 * k, (size_t)m, b + 2 * k, NULL);
        k += m;
        len = len * 7 % 997 + 1;
    }
    CHECK(memcmp(a, b, (size_t)n * 2 * sizeof *a) == 0, "chunked output differs");
    torsio_phase_destroy(p);
    free(a);
    free(b);
    free(abc);
}

/* Transform + detector as torsio detect --phases; the events in *ev (up to cap). */
static int detect(const hcase *c, torsio_event *ev, int cap)
{
    long n = (long)(c->dur * FS);
    float *abc = synth(c, n), *iq = malloc((size_t)n * sizeof *iq),
          *f1 = malloc((size_t)n * sizeof(float));
    transform(abc, n, -1.0, iq, f1);
    torsio_detect_config dc;
    torsio_detect_config_default(&dc);
    dc.sample_rate = FS;
    int err = 0, ne = 0;
    torsio_detector *d = torsio_detect_create(&dc, &err);
    CHECK(d != NULL, "detector: %s", torsio_detect_strerror(err));
    long step = (long)(FS / 100.0);
    torsio_event e[32];
    size_t cnt = 0;
    for (long k = 0; d && k <= n; k += step) {
        if (k < n) {
            torsio_detect_set_stator_hz(d, f1[k]);
            torsio_detect_process(d, iq + k, (size_t)(n - k < step ? n - k : step), e, 32, &cnt);
        } else {
            torsio_detect_flush(d, e, 32, &cnt);
        }
        for (size_t j = 0; j < cnt; j++)
            if (e[j].phase == TORSIO_EV_CLEARED && ne < cap)
                ev[ne++] = e[j];
    }
    torsio_detect_destroy(d);
    free(abc);
    free(iq);
    free(f1);
    return ne;
}

static void through_detector(void)
{
    torsio_event ev[32];
    hcase c = {8.0, 0.4, 1, 4.0, 6.0, AOSC, -1.0, -1.0, 10.0};
    int ne = detect(&c, ev, 32), nt = 0;
    double raised = -1.0, cleared = -1.0;
    for (int k = 0; k < ne; k++) {
        printf("  %s %.3f-%.3f s %.2f Hz %.3f A\n",
               ev[k].kind == TORSIO_EV_TORSION ? "torsion"
               : ev[k].kind == TORSIO_EV_SLIP  ? "slip"
                                               : "warning",
               (double)ev[k].start / FS, (double)ev[k].end / FS, ev[k].freq_hz, ev[k].amp_A);
        if (ev[k].kind == TORSIO_EV_TORSION) {
            nt++;
            raised = (double)ev[k].start / FS;
            cleared = (double)ev[k].end / FS;
        }
    }
    CHECK(nt == 1, "sweep + oscillation at 4-6 s: %d torsion events", nt);
    CHECK(raised >= 4.0 && raised <= 4.4, "raised at %.3f s", raised);
    CHECK(cleared >= 6.0 && cleared <= 6.5, "cleared at %.3f s", cleared);
    hcase s = {8.0, 0.4, 1, 0.0, 0.0, 0.0, -1.0, 5.0, 10.0};
    ne = detect(&s, ev, 32);
    double slip = -1.0;
    for (int k = 0; k < ne; k++)
        if (ev[k].kind == TORSIO_EV_SLIP && slip < 0.0)
            slip = (double)ev[k].start / FS;
    printf("  sweep + sag at 5 s: slip raised at %.3f s\n", slip);
    CHECK(slip >= 5.0 && slip <= 5.15, "sag at 5 s: slip raised at %.3f s", slip);
}

int main(void)
{
    constant_f1();
    sweep();
    torque_step();
    chunking();
    through_detector();
    return check_report();
}
