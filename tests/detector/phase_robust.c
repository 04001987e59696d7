/* The phase-current transform (torsio/phase.h) on what real recordings look like. Synthesised
 * field-oriented phase currents (i1d 320 A, i1q 860 A with a 5 A modulation at 53 Hz, 0.5 A rms
 * noise per phase, f1 30 Hz unless said otherwise) and phase currents from the simulator
 * (sim/ channels i1a, i1b, i1c). Per 1 s window from 0.5 s after the first output, unless said:
 * modulation amplitude error, slow i1q (window mean) error, f1 error; start-up = worst 20 ms mean
 * of |i1q error| over the first 1 s of output. Cases and tolerances:
 *   - sample rates 2, 10, 20, 50 kHz, three and two phases: amplitude 3 %, slow i1q 1 %,
 *     f1 0.2 Hz, start-up 1 A (as at 5 kHz, tests/detector/phase.c);
 *   - DC offsets (5, -3, -2) A in the phase sensors and gain mismatch (0.3, -0.2, -0.1) %: the
 *     same tolerances, the start-up one plus the largest 20 ms mean of the offsets' f1 line
 *     (which is in the currents: 0.51 of its amplitude at 30 Hz; + 1 A more with two sensors);
 *     the f1 line in the output i1q is at most that of the true Park transform of the offset
 *     currents plus 20 % (measured: 3.5 A against 5.0 A, the frame follows part of it);
 *   - phase order reversed (a, c, b and, with two sensors, a, c): the same as the right order,
 *     f1 negative (the apparent rotation is reversed), i1q positive;
 *   - small currents, i1q 30 A at the right id0: the modulation of 1 A within 10 % (cos of the
 *     load-angle error 0.986, and the frame's leak at 53 Hz: the load angle held at its floor
 *     does not move with the modulation), the slow i1q the documented floor |i| sin 15 deg
 *     within 2 %;
 *   - id0 configured 20 % above and below the drive's: modulation 3 %; slow i1q is
 *     |i| sin(acos(id0' / |i|)) (the split the wrong id0 implies) within 0.5 %;
 *   - start mid-run at speed: the simulator's seed scenario from 5 s on (full torque, at speed),
 *     its phase channels: i1q within 1 A rms of the simulator's i1q channel over 5.6-9.9 s, and
 *     the 53 Hz content of the error within 0.15 A in every 0.2 s window of it;
 *   - regenerative braking (i1q -860 A): with `braking` set, the same tolerances as motoring
 *     (slow i1q -860 A); without it (the motoring assumption) the measured limit: the slow i1q
 *     is +|i1q| and the modulation comes through times cos(2 phi) (-0.756 here, phi the load
 *     angle) within 6 % (the frame's leak at 53 Hz): a wrong sign and a loss that is total at
 *     |i1q| = i1d. */
#include "check.h"
#include "phase_synth.h"
#include "torsio/phase.h"
#include "torsio/sim.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define ID    320.0
#define IQ    860.0
#define FMOD  53.0
#define SIGMA 0.5

typedef struct rcase {
    double fs, f1;
    int dir, nphase;
    double id, iq, amod;
    double off[3], gain[3];
    int order[3]; /* phases handed over: indices into a, b, c */
    double id0;   /* configured */
    int braking;  /* config */
    double dur;   /* [s] */
} rcase;

static rcase base(double fs)
{
    rcase c = {fs, 30.0, 1, 3, ID, IQ, 5.0, {0, 0, 0}, {0, 0, 0}, {0, 1, 2}, ID, 0, 4.0};
    return c;
}

typedef struct res {
    double amp, amp_err, mean, mean_err, f1_err, start_err, f1_line;
} res;

static float *synth(const rcase *c, long n, double **iqt)
{
    float *abc = malloc((size_t)n * 3 * sizeof *abc);
    *iqt = malloc((size_t)n * sizeof **iqt);
    psynth ps = {0x243f6a8885a308d3ull};
    for (long k = 0; k < n; k++) {
        double t = (double)k / c->fs, th = c->dir * 2.0 * M_PI * c->f1 * t + 0.7;
        double iq = c->iq + c->amod * sin(2.0 * M_PI * FMOD * t);
        float ph[3];
        ps_frame(&ps, th, c->dir, c->id, iq, 0.0, 3, ph);
        double x[3];
        for (int j = 0; j < 3; j++)
            x[j] = (1.0 + c->gain[j]) * ph[j] + c->off[j] + SIGMA * ps_gauss(&ps);
        for (int j = 0; j < c->nphase; j++)
            abc[(size_t)k * (size_t)c->nphase + (size_t)j] = (float)x[c->order[j]];
        (*iqt)[k] = iq;
    }
    return abc;
}

/* Run; want_mean: the slow i1q expected (NaN: the truth's), want_gain: the modulation's gain. */
static res run(const rcase *c, double want_mean, double want_gain)
{
    long n = (long)(c->dur * c->fs);
    double *iqt;
    float *abc = synth(c, n, &iqt);
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    pc.sample_rate = c->fs;
    pc.n_phases = c->nphase;
    pc.id0_A = c->id0;
    pc.braking = c->braking;
    int err = -1;
    torsio_phase *p = torsio_phase_create(&pc, &err);
    CHECK(p != NULL, "create at %g Hz: %s", c->fs, torsio_phase_strerror(err));
    res r = {0, 0, 0, 0, 0, 0, 0};
    if (!p) {
        free(abc);
        free(iqt);
        return r;
    }
    float *dq = malloc((size_t)n * 2 * sizeof *dq), *f1 = malloc((size_t)n * sizeof *f1);
    torsio_phase_process(p, abc, (size_t)n, dq, f1);
    long first = torsio_phase_warmup(p);
    if (isnan(want_mean))
        want_mean = c->iq;
    double wamp = fabs(want_gain) * c->amod;
    long w20 = (long)(0.02 * c->fs);
    for (long k0 = first; k0 + w20 <= first + (long)c->fs; k0 += w20) {
        double e = 0.0;
        for (long k = k0; k < k0 + w20; k++)
            e += dq[2 * k + 1] - (want_mean + want_gain * (iqt[k] - c->iq));
        e = fabs(e / (double)w20);
        r.start_err = e > r.start_err ? e : r.start_err;
    }
    /* the apparent rotation: a reversed phase order reverses it */
    double fdir = c->dir * (c->order[1] == 2 ? -1.0 : 1.0);
    long win = (long)c->fs;
    for (long k0 = first + win / 2; k0 + win <= n; k0 += win) {
        double sum = 0, re = 0, im = 0, fe = 0;
        double complex l1 = 0;
        for (long k = k0; k < k0 + win; k++) {
            double t = (double)k / c->fs, q = dq[2 * k + 1];
            sum += q;
            re += q * sin(2.0 * M_PI * FMOD * t);
            im += q * cos(2.0 * M_PI * FMOD * t);
            l1 += q * cexp(-2.0 * M_PI * I * c->f1 * t);
            fe += f1[k] - fdir * c->f1;
        }
        double amp = 2.0 * hypot(re, im) / (double)win, mean = sum / (double)win;
        double ea = fabs(amp - wamp) / wamp, em = fabs(mean - want_mean) / fabs(want_mean);
        r.amp = amp;
        r.mean = mean;
        r.amp_err = ea > r.amp_err ? ea : r.amp_err;
        r.mean_err = em > r.mean_err ? em : r.mean_err;
        r.f1_err = fabs(fe) / (double)win > r.f1_err ? fabs(fe) / (double)win : r.f1_err;
        double a1 = 2.0 * cabs(l1) / (double)win;
        r.f1_line = a1 > r.f1_line ? a1 : r.f1_line;
    }
    torsio_phase_destroy(p);
    free(abc);
    free(iqt);
    free(dq);
    free(f1);
    return r;
}

static void expect(const char *what, res r, double amp_tol, double mean_tol, double start_tol)
{
    printf("%-44s amp %.2f %% (%.3f A), slow i1q %.2f %% (%.1f A), f1 %.4f Hz, start-up %.3f A, "
           "f1 line %.3f A\n",
           what, 100 * r.amp_err, r.amp, 100 * r.mean_err, r.mean, r.f1_err, r.start_err,
           r.f1_line);
    CHECK(r.amp_err <= amp_tol, "%s: modulation amplitude error %.2f %%", what, 100 * r.amp_err);
    CHECK(r.mean_err <= mean_tol, "%s: slow i1q error %.2f %%", what, 100 * r.mean_err);
    CHECK(r.f1_err <= 0.2, "%s: f1 error %.3f Hz", what, r.f1_err);
    if (start_tol > 0)
        CHECK(r.start_err <= start_tol, "%s: start-up error %.3f A", what, r.start_err);
}

static void rates(void)
{
    const double fs[] = {2000.0, 10000.0, 20000.0, 50000.0};
    char what[80];
    for (int i = 0; i < 4; i++)
        for (int np = 3; np >= 2; np--) {
            rcase c = base(fs[i]);
            c.nphase = np;
            c.dur = fs[i] > 20000.0 ? 2.5 : 4.0;
            snprintf(what, sizeof what, "%g kHz, %d phases", fs[i] / 1e3, np);
            expect(what, run(&c, NAN, 1.0), 0.03, 0.01, 1.0);
        }
}

static void offsets_order(void)
{
    rcase c = base(5000.0);
    const double off[3] = {5.0, -3.0, -2.0}, gain[3] = {0.003, -0.002, -0.001};
    memcpy(c.off, off, sizeof off);
    memcpy(c.gain, gain, sizeof gain);
    /* the f1 line the offsets put into the true Park i1q: |o_ab| (a vector turning at -f1) */
    double complex al = cexp(2.0 * M_PI * I / 3.0);
    double line = cabs((2.0 / 3.0) * (off[0] + off[1] * al + off[2] * al * al));
    res r = run(&c, NAN, 1.0);
    /* start-up: 1 A plus the largest 20 ms mean of the offsets' f1 line (0.505 of it at 30 Hz) */
    const double st = 1.0 + 0.51 * line;
    expect("offsets (5,-3,-2) A, gains (0.3,-0.2,-0.1) %", r, 0.03, 0.01, st);
    printf("  f1 line in the output %.3f A, in the true Park i1q %.3f A\n", r.f1_line, line);
    CHECK(r.f1_line <= 1.2 * line, "offsets: f1 line %.3f A over the true %.3f A", r.f1_line, line);
    rcase rv = c;
    rv.order[1] = 2;
    rv.order[2] = 1;
    expect("offsets, order a, c, b", run(&rv, NAN, 1.0), 0.03, 0.01, st);
    rcase r2 = rv;
    r2.nphase = 2;
    expect("offsets, two sensors a, c", run(&r2, NAN, 1.0), 0.03, 0.01, st + 1.0);
    rcase rd = base(5000.0);
    rd.dir = -1;
    rd.order[1] = 2;
    rd.order[2] = 1;
    expect("reverse rotation, order a, c, b", run(&rd, NAN, 1.0), 0.03, 0.01, 1.0);
}

static void small_and_id0(void)
{
    rcase c = base(5000.0);
    c.iq = 30.0;
    c.amod = 1.0;
    double m = hypot(c.id, c.iq);
    expect("i1q 30 A (load-angle floor)", run(&c, m * sin(15.0 * M_PI / 180.0), 1.0), 0.10, 0.02,
           0);
    for (int s = -1; s <= 1; s += 2) {
        rcase d = base(5000.0);
        d.id0 = ID * (1.0 + 0.2 * s);
        double mm = hypot(d.id, d.iq), want = mm * sin(acos(d.id0 / mm));
        char what[80];
        snprintf(what, sizeof what, "id0 %+d %% (%.0f A)", 20 * s, d.id0);
        expect(what, run(&d, want, 1.0), 0.03, 0.005, 0);
    }
}

static void braking(void)
{
    rcase c = base(5000.0);
    c.iq = -IQ;
    c.braking = 1;
    expect("braking, i1q -860 A, braking set", run(&c, NAN, 1.0), 0.03, 0.01, 1.0);
    rcase r2 = c;
    r2.nphase = 2;
    r2.dir = -1;
    expect("braking, reverse, 2 phases, braking set", run(&r2, NAN, 1.0), 0.03, 0.01, 1.0);
    /* the motoring assumption on braking currents: the measured limit */
    rcase m = c;
    m.braking = 0;
    double phi = atan2(fabs(c.iq), c.id);
    expect("braking read as motoring (limit)", run(&m, IQ, cos(2.0 * phi)), 0.06, 0.01, 0);
}

/* The simulator's seed scenario from 5 s on: a recorder started mid-run at speed. */
static void mid_run(void)
{
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = 10.5;
    memset(sc.channel, 0, sizeof sc.channel);
    sc.channel[TORSIO_CH_I1Q] = sc.channel[TORSIO_CH_I1A] = sc.channel[TORSIO_CH_I1B] = 1;
    sc.channel[TORSIO_CH_I1C] = 1;
    sc.channel_mask_set = 1;
    torsio_sim_result *r = NULL;
    char msg[600];
    int rc = torsio_sim_run(NULL, &sc, &r, msg, sizeof msg);
    CHECK(rc == 0, "sim: %s", msg);
    if (rc)
        return;
    long k0 = (long)(5.0 * sc.fs), n = (long)r->frames - k0;
    float *abc = malloc((size_t)n * 3 * sizeof *abc), *dq = malloc((size_t)n * 2 * sizeof *dq);
    for (long k = 0; k < n; k++)
        for (int j = 0; j < 3; j++)
            abc[3 * k + j] = r->data[TORSIO_CH_I1A + j][k0 + k];
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    pc.sample_rate = sc.fs;
    int err = 0;
    torsio_phase *p = torsio_phase_create(&pc, &err);
    torsio_phase_process(p, abc, (size_t)n, dq, NULL);
    const float *iq = r->data[TORSIO_CH_I1Q] + k0;
    long a = (long)(0.6 * sc.fs), b = (long)(4.9 * sc.fs), w = (long)(0.2 * sc.fs);
    double s2 = 0.0, worst = 0.0;
    for (long k = a; k < b; k++) {
        double e = dq[2 * k + 1] - iq[k];
        s2 += e * e;
    }
    for (long w0 = a; w0 + w <= b; w0 += w) {
        double complex z = 0;
        for (long k = w0; k < w0 + w; k++)
            z += (dq[2 * k + 1] - iq[k]) * cexp(-2.0 * M_PI * I * FMOD * (double)k / sc.fs);
        double amp = 2.0 * cabs(z) / (double)w;
        worst = amp > worst ? amp : worst;
    }
    double rms = sqrt(s2 / (double)(b - a));
    printf("mid-run start at 5 s: i1q error %.3f A rms over 5.6-9.9 s, 53 Hz error <= %.3f A\n",
           rms, worst);
    CHECK(rms <= 1.0, "mid-run: %.3f A rms", rms);
    CHECK(worst <= 0.15, "mid-run: %.3f A at 53 Hz", worst);
    torsio_phase_destroy(p);
    free(abc);
    free(dq);
    torsio_sim_result_free(r);
}

int main(void)
{
    rates();
    offsets_order();
    small_and_id0();
    braking();
    mid_run();
    return check_report();
}
