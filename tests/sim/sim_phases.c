/* The optional phase-current channels i1a, i1b, i1c (docs/model.md §5): the stator currents as
 * the phase sensors record them, consistent with the i1q/i1d channels.
 * - Only when asked: a run without them in its channel list computes none (data NULL), and asking
 *   for them changes no sample of any other channel (i1q, i1d bit-identical).
 * - Park of the phase channels with the simulator's frame angle (integrated from its f1 channel
 *   as the simulator does) is i1q and i1d: without the ADC within 2 mA (float rounding of ~1 kA
 *   values) over the whole seed scenario, slip included; through a written FLAC trace with the
 *   default 12-bit ADC (lsb 1 A) within (sqrt 7 / 3 + 1/2) lsb + 2 mA (the phase quantisation
 *   through Clarke plus the dq channel's own), the rms difference within [0.33, 0.42] lsb
 *   (expected sqrt(5/36) lsb = 0.373 lsb for independent uniform rounding errors).
 * - Balanced: the f1 phasors of b and c are a's turned by -120 and +120 degrees within 1e-4 rad,
 *   their magnitude ratios (1 + g_b)/(1 + g_a) and (1 + g_c)/(1 + g_a) within 2e-5 (the gain
 *   mismatch is what makes them differ); the phase sum's mean is the sum of the offsets within
 *   20 mA and its rms the zero-sequence noise, 3 noise_A / sqrt 2, within 5 %.
 * - Offsets: with and without sensor offsets (3, -2, 1) A (no noise, ADC, lines): each phase
 *   channel differs by its offset within 1 mA; the difference's Park transform is a vector of
 *   constant magnitude |(2/3)(o_a + o_b a + o_c a^2)| (the f1 line in dq) within 0.5 %, the same
 *   as the i1q/i1d channels' difference; with the two-sensor Clarke (a, b) it is
 *   |o_a + j (o_a + 2 o_b) / sqrt 3|. */
#include "check.h"
#include "sim_common.h"
#include "torsio/trace.h"

#include <complex.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const int PH_MASK[] = {TORSIO_CH_I1Q, TORSIO_CH_I1D, TORSIO_CH_F1,
                              TORSIO_CH_I1A, TORSIO_CH_I1B, TORSIO_CH_I1C};

static void mask_phases(torsio_scenario *sc)
{
    memset(sc->channel, 0, sizeof sc->channel);
    for (size_t k = 0; k < sizeof PH_MASK / sizeof PH_MASK[0]; k++)
        sc->channel[PH_MASK[k]] = 1;
    sc->channel_mask_set = 1;
}

/* The frame angle as sim/post.c integrates it: trapezoid over the float f1 samples. */
static double *frame_angle(const float *f1, int64_t n, double fs)
{
    double *g = malloc((size_t)n * sizeof *g);
    if (!g)
        exit(1);
    g[0] = 0.0;
    for (int64_t k = 1; k < n; k++)
        g[k] = g[k - 1] + M_PI * (1.0 / fs) * ((double)f1[k] + (double)f1[k - 1]);
    return g;
}

/* Park (amplitude-invariant Clarke, then the frame angle g) of three phases */
static double complex park3(double a, double b, double c, double g)
{
    return ((2.0 * a - b - c) / 3.0 + I * (b - c) / sqrt(3.0)) * cexp(-I * g);
}

typedef struct cmp {
    double max_d, max_q, rms_q;
} cmp;

static cmp compare(const float *a, const float *b, const float *c, const float *iq, const float *id,
                   const double *g, int64_t n)
{
    cmp o = {0, 0, 0};
    double s2 = 0.0;
    for (int64_t k = 0; k < n; k++) {
        double complex z = park3(a[k], b[k], c[k], g[k]);
        double eq = cimag(z) - iq[k], ed = creal(z) - id[k];
        o.max_q = fmax(o.max_q, fabs(eq));
        o.max_d = fmax(o.max_d, fabs(ed));
        s2 += eq * eq;
    }
    o.rms_q = sqrt(s2 / (double)n);
    return o;
}

static void consistency_memory(void)
{
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = 12.0; /* the slip at 10 s and the protection's ramp down included */
    sc.adc_bits = 0;
    torsio_scenario sp = sc;
    mask_phases(&sp);
    torsio_sim_result *r0 = run_or_die(NULL, &sc), *r = run_or_die(NULL, &sp);
    CHECK(!r0->data[TORSIO_CH_I1A] && !r0->data[TORSIO_CH_I1B] && !r0->data[TORSIO_CH_I1C],
          "phase channels computed though not asked for");
    CHECK(r->data[TORSIO_CH_I1A] && r->data[TORSIO_CH_I1B] && r->data[TORSIO_CH_I1C],
          "phase channels missing");
    if (!r->data[TORSIO_CH_I1A] || !r->data[TORSIO_CH_I1C]) {
        torsio_sim_result_free(r0);
        torsio_sim_result_free(r);
        return;
    }
    int same = r0->frames == r->frames;
    for (int ch = 0; same && ch < TORSIO_CH_DEFAULT_COUNT; ch++)
        same = memcmp(r0->data[ch], r->data[ch], (size_t)r->frames * sizeof(float)) == 0;
    CHECK(same, "asking for the phase channels changed another channel");

    const int64_t n = r->frames;
    double *g = frame_angle(r->data[TORSIO_CH_F1], n, r->fs);
    const float *a = r->data[TORSIO_CH_I1A], *b = r->data[TORSIO_CH_I1B],
                *c = r->data[TORSIO_CH_I1C];
    cmp e = compare(a, b, c, r->data[TORSIO_CH_I1Q], r->data[TORSIO_CH_I1D], g, n);
    printf("no ADC, in memory: Park(i1a, i1b, i1c) - i1q max %.3g A, - i1d max %.3g A\n", e.max_q,
           e.max_d);
    CHECK(e.max_q <= 2e-3 && e.max_d <= 2e-3, "Park of the phases differs from i1q/i1d: %g, %g A",
          e.max_q, e.max_d);

    /* balanced: f1 phasors over 1..9 s (steady running, before the drop) */
    int64_t k0 = (int64_t)(1.0 * r->fs), k1 = (int64_t)(9.0 * r->fs);
    /* each phase's phasor P (x = Re(P e^{j g})) by least squares on cos g, sin g: no leakage
     * of the negative frequency, which a plain demodulation has (3e-4 over 8 s at 30 Hz) */
    double scc = 0.0, sss = 0.0, scs = 0.0, sxc[3] = {0, 0, 0}, sxs[3] = {0, 0, 0};
    double sm = 0.0, s2 = 0.0;
    const float *ph[3] = {a, b, c};
    for (int64_t k = k0; k < k1; k++) {
        double co = cos(g[k]), si = sin(g[k]);
        scc += co * co;
        sss += si * si;
        scs += co * si;
        for (int j = 0; j < 3; j++) {
            sxc[j] += ph[j][k] * co;
            sxs[j] += ph[j][k] * si;
        }
        double s = (double)a[k] + b[k] + c[k];
        sm += s;
        s2 += s * s;
    }
    double complex P[3];
    double det = scc * sss - scs * scs;
    for (int j = 0; j < 3; j++) {
        double u = (sxc[j] * sss - sxs[j] * scs) / det, w = (sxs[j] * scc - sxc[j] * scs) / det;
        P[j] = u - I * w;
    }
    double m = (double)(k1 - k0);
    sm /= m;
    double srms = sqrt(s2 / m - sm * sm);
    const double *gg = sc.gain_err, *og = sc.offset_A;
    for (int j = 1; j < 3; j++) {
        double complex q = P[j] / P[0];
        double want_m = (1.0 + gg[j]) / (1.0 + gg[0]);
        double want_a = (j == 1 ? -2.0 : 2.0) * M_PI / 3.0;
        printf("phase %c / a: magnitude %.7f (want %.7f), angle %.5f rad (want %.5f)\n", 'a' + j,
               cabs(q), want_m, carg(q), want_a);
        CHECK_NEAR(cabs(q), want_m, 2e-5, "phase magnitude ratio");
        CHECK_NEAR(carg(q), want_a, 1e-4, "phase angle");
    }
    double want_rms = 3.0 * sc.noise_A / sqrt(2.0);
    printf("a + b + c: mean %.4f A (offsets %.4f A), rms %.4f A (zero-sequence noise %.4f A)\n", sm,
           og[0] + og[1] + og[2], srms, want_rms);
    CHECK_NEAR(sm, og[0] + og[1] + og[2], 0.02, "phase sum mean");
    CHECK_REL(srms, want_rms, 0.05, "phase sum rms");
    free(g);
    torsio_sim_result_free(r0);
    torsio_sim_result_free(r);
}

static void consistency_file(void)
{
    char dir[] = "/tmp/torsio-sim-phases-XXXXXX", path[256], msg[600];
    CHECK(mkdtemp(dir) != NULL, "mkdtemp");
    snprintf(path, sizeof path, "%s/ph.flac", dir);
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = 12.0;
    mask_phases(&sc);
    int rc = torsio_sim_run_write(NULL, &sc, path, NULL, msg, sizeof msg);
    CHECK(rc == 0, "run_write: %s", msg);
    torsio_trace *t = NULL;
    CHECK(rc == 0 && torsio_trace_read(path, &t, msg, sizeof msg) == 0, "read: %s", msg);
    if (t) {
        CHECK(t->n_channels == 6, "%d channels written", t->n_channels);
        const float *a = torsio_trace_channel(t, "i1a"), *b = torsio_trace_channel(t, "i1b");
        const float *c = torsio_trace_channel(t, "i1c"), *q = torsio_trace_channel(t, "i1q");
        const float *d = torsio_trace_channel(t, "i1d"), *f = torsio_trace_channel(t, "f1");
        CHECK(a && b && c && q && d && f, "a channel is missing from the trace");
        if (a && b && c && q && d && f) {
            double *g = frame_angle(f, t->frames, t->fs);
            cmp e = compare(a, b, c, q, d, g, t->frames);
            double lsb = 2.0 * sc.adc_range / ldexp(1.0, sc.adc_bits);
            double bound = (sqrt(7.0) / 3.0 + 0.5) * lsb + 2e-3;
            printf("12-bit ADC, FLAC: Park - i1q max %.3f A, - i1d max %.3f A (bound %.3f A), "
                   "rms %.3f lsb (want 0.373)\n",
                   e.max_q, e.max_d, bound, e.rms_q / lsb);
            CHECK(e.max_q <= bound && e.max_d <= bound, "Park of the written phases: %g, %g A",
                  e.max_q, e.max_d);
            CHECK(e.rms_q >= 0.33 * lsb && e.rms_q <= 0.42 * lsb, "rms %g lsb", e.rms_q / lsb);
            free(g);
        }
        torsio_trace_free(t);
    }
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    CHECK(system(cmd) == 0, "cleanup");
}

static void offsets(void)
{
    torsio_scenario s0;
    torsio_scenario_default(&s0);
    s0.duration = 3.0;
    ideal_sensors(&s0);
    mask_phases(&s0);
    torsio_scenario s1 = s0;
    s1.offset_A[0] = 3.0;
    s1.offset_A[1] = -2.0;
    s1.offset_A[2] = 1.0;
    torsio_sim_result *r0 = run_or_die(NULL, &s0), *r1 = run_or_die(NULL, &s1);
    const int64_t n = r0->frames;
    double *g = frame_angle(r0->data[TORSIO_CH_F1], n, r0->fs);
    double dev = 0.0, m3 = 0.0, m2 = 0.0, mq = 0.0;
    const double *o = s1.offset_A;
    for (int64_t k = 0; k < n; k++) {
        double x[3];
        for (int j = 0; j < 3; j++) {
            x[j] = (double)r1->data[TORSIO_CH_I1A + j][k] - r0->data[TORSIO_CH_I1A + j][k];
            dev = fmax(dev, fabs(x[j] - o[j]));
        }
        m3 += cabs(park3(x[0], x[1], x[2], g[k]));
        m2 += cabs(x[0] + I * (x[0] + 2.0 * x[1]) / sqrt(3.0));
        mq += cabs(((double)r1->data[TORSIO_CH_I1D][k] - r0->data[TORSIO_CH_I1D][k]) +
                   I * ((double)r1->data[TORSIO_CH_I1Q][k] - r0->data[TORSIO_CH_I1Q][k]));
    }
    m3 /= (double)n;
    m2 /= (double)n;
    mq /= (double)n;
    const double complex al = cexp(2.0 * M_PI * I / 3.0);
    double want3 = cabs((2.0 / 3.0) * (o[0] + o[1] * al + o[2] * al * al));
    double want2 = cabs(o[0] + I * (o[0] + 2.0 * o[1]) / sqrt(3.0));
    printf("offsets (3, -2, 1) A: phase differences off by at most %.2g A; f1 line in dq: "
           "3-phase Park %.4f A, i1q/i1d channels %.4f A (want %.4f), 2-sensor %.4f A (want "
           "%.4f)\n",
           dev, m3, mq, want3, m2, want2);
    CHECK(dev <= 1e-3, "a phase channel differs by more than its offset: %g A", dev);
    CHECK_REL(m3, want3, 0.005, "f1 line of the offsets (Park of the phases)");
    CHECK_REL(mq, want3, 0.005, "f1 line of the offsets (i1q/i1d channels)");
    CHECK_REL(m2, want2, 0.005, "f1 line of the offsets (two sensors)");
    free(g);
    torsio_sim_result_free(r0);
    torsio_sim_result_free(r1);
}

int main(void)
{
    consistency_memory();
    consistency_file();
    offsets();
    return check_report();
}
