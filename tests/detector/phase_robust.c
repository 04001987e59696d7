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
    double cal;   /* cal_tau_s; negative: the default */
} rcase;

static rcase base(double fs)
{
    rcase c = {fs, 30.0, 1, 3, ID, IQ, 5.0, {0, 0, 0}, {0, 0, 0}, {0, 1, 2}, ID, 0, 4.0, -1.0};
    return c;
}

typedef struct res {
    double amp, amp_err, mean, mean_err, f1_err, start_err, f1_line, f2_line;
    torsio_phase_stats st; /* at the end */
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
    if (c->cal >= 0.0)
        pc.cal_tau_s = c->cal;
    int err = -1;
    torsio_phase *p = torsio_phase_create(&pc, &err);
    CHECK(p != NULL, "create at %g Hz: %s", c->fs, torsio_phase_strerror(err));
    res r;
    memset(&r, 0, sizeof r);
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
        double complex l1 = 0, l2 = 0;
        for (long k = k0; k < k0 + win; k++) {
            double t = (double)k / c->fs, q = dq[2 * k + 1];
            sum += q;
            re += q * sin(2.0 * M_PI * FMOD * t);
            im += q * cos(2.0 * M_PI * FMOD * t);
            l1 += q * cexp(-2.0 * M_PI * I * c->f1 * t);
            l2 += q * cexp(-4.0 * M_PI * I * c->f1 * t);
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
        double a2 = 2.0 * cabs(l2) / (double)win;
        r.f2_line = a2 > r.f2_line ? a2 : r.f2_line;
    }
    torsio_phase_get_stats(p, &r.st);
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
           "f1 line %.3f A, 2 f1 %.3f A\n",
           what, 100 * r.amp_err, r.amp, 100 * r.mean_err, r.mean, r.f1_err, r.start_err, r.f1_line,
           r.f2_line);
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

/* What the sensors of case c put into the Clarke vector v = p i + q conj(i) + o: the offset o and
 * the ratio kappa = q / conj(p) the calibration should find (torsio/phase.h, 1b). */
static double complex clarke(const rcase *c, double complex i, int with_offset)
{
    double x[3];
    for (int j = 0; j < 3; j++)
        x[j] = (1.0 + c->gain[j]) * creal(i * cexp(-2.0 * M_PI * I * j / 3.0)) +
               (with_offset ? c->off[j] : 0.0);
    double a = x[c->order[0]], b = x[c->order[1]], cc = x[c->order[2]];
    if (c->nphase == 3)
        return (2.0 * a - b - cc) / 3.0 + I * (b - cc) / sqrt(3.0);
    return a + I * (a + 2.0 * b) / sqrt(3.0);
}

static void cal_truth(const rcase *c, double complex *o, double complex *kappa)
{
    double complex v1 = clarke(c, 1.0, 0), vj = clarke(c, I, 0);
    double complex p = 0.5 * (v1 - I * vj), q = 0.5 * (v1 + I * vj);
    *o = clarke(c, 0.0, 1);
    /* a reversed phase order turns the vector around: i reads as conj(i) */
    *kappa = cabs(q) > cabs(p) ? p / conj(q) : q / conj(p);
}

/* The sensor calibration (1b): offsets (5, -3, -2) A and gains (1, -1, 0.5) % (uncalibrated Hall
 * sensors), which put lines at f1 and 2 f1 into i1q. With it, the lines in the output i1q are
 * within 0.05 A of what the same currents give through ideal sensors (3.5 A and 4.4 A without,
 * checked too), the offset and ratio estimates within 0.02 A and 1e-4 of what the sensors put
 * in, after 0.15 s (with a 0.57 A modulation) already within 10 % of the offset; three phases at 5 and 20 kHz, two sensors, order a, c, b, reverse rotation, f1 5 Hz
 * and 80 Hz (at 2 kHz: 25 frames a revolution), braking (set), small currents (i1d 40 A, i1q
 * 15 A, id0 40 A, offsets 0.3 / -0.2 / 0.1 A). The modulation is 1 A here (five times the default
 * drive's limit): a modulation near f1 or 2 f1 moves each revolution's estimate (0.13 % of it
 * per revolution, averaging out over the revolutions), so 5 A give 2 f1 lines of 0.09 A. */
static void cal_case(const char *what, rcase c, double line_tol)
{
    double complex o, kappa;
    cal_truth(&c, &o, &kappa);
    /* the lines the same currents give through ideal sensors (the modulation's own products,
     * the loop's), without the calibration */
    rcase ideal = c;
    memset(ideal.off, 0, sizeof ideal.off);
    memset(ideal.gain, 0, sizeof ideal.gain);
    ideal.cal = 0.0;
    res r0 = run(&ideal, NAN, 1.0);
    res r = run(&c, NAN, 1.0);
    double complex oe = r.st.offset_alpha_A + I * r.st.offset_beta_A;
    double complex ke = r.st.neg_seq_re + I * r.st.neg_seq_im;
    printf("%-44s f1 line %.3f A, 2 f1 line %.3f A (ideal sensors %.3f, %.3f A), offset error "
           "%.4f A of %.3f A, ratio error %.2e of %.2e, %llu revolutions\n",
           what, r.f1_line, r.f2_line, r0.f1_line, r0.f2_line, cabs(oe - o), cabs(o),
           cabs(ke - kappa), cabs(kappa), (unsigned long long)r.st.cal_revolutions);
    CHECK(r.f1_line <= r0.f1_line + line_tol, "%s: f1 line %.3f A", what, r.f1_line);
    CHECK(r.f2_line <= r0.f2_line + line_tol, "%s: 2 f1 line %.3f A", what, r.f2_line);
    CHECK(cabs(oe - o) <= 0.02, "%s: offset estimate off by %.4f A", what, cabs(oe - o));
    CHECK(cabs(ke - kappa) <= 1e-4, "%s: ratio estimate off by %.2e", what, cabs(ke - kappa));
    CHECK(r.amp_err <= 0.03 && r.mean_err <= 0.01 && r.f1_err <= 0.2,
          "%s: amplitude %.2f %%, slow i1q %.2f %%, f1 %.3f Hz", what, 100 * r.amp_err,
          100 * r.mean_err, r.f1_err);
}

static void calibration(void)
{
    const double off[3] = {5.0, -3.0, -2.0}, gain[3] = {0.01, -0.01, 0.005};
    rcase c = base(5000.0);
    memcpy(c.off, off, sizeof off);
    memcpy(c.gain, gain, sizeof gain);
    c.amod = 1.0;
    cal_case("calibration: 3 phases, 5 kHz", c, 0.05);
    rcase h = c;
    h.fs = 20000.0;
    h.dur = 2.5;
    cal_case("calibration: 3 phases, 20 kHz", h, 0.05);
    rcase t = c;
    t.nphase = 2;
    cal_case("calibration: two sensors a, b", t, 0.05);
    rcase o = c;
    o.order[1] = 2;
    o.order[2] = 1;
    cal_case("calibration: order a, c, b", o, 0.05);
    rcase rv = c;
    rv.dir = -1;
    cal_case("calibration: reverse rotation", rv, 0.05);
    rcase sl = c;
    sl.f1 = 5.0;
    sl.dur = 6.0;
    cal_case("calibration: f1 5 Hz", sl, 0.05);
    rcase fa = c;
    fa.fs = 2000.0;
    fa.f1 = 80.0;
    cal_case("calibration: f1 80 Hz at 2 kHz", fa, 0.05);
    rcase br = c;
    br.iq = -IQ;
    br.braking = 1;
    cal_case("calibration: braking (set)", br, 0.05);
    rcase sm = base(5000.0);
    const double off_s[3] = {0.3, -0.2, 0.1};
    memcpy(sm.off, off_s, sizeof off_s);
    sm.id = sm.id0 = 40.0;
    sm.iq = 15.0;
    sm.amod = 0.5;
    cal_case("calibration: i1d 40 A, i1q 15 A, id0 40 A", sm, 0.05);

    /* without it (cal_tau_s 0) the lines are there: what the check above would see */
    rcase off0 = c;
    off0.cal = 0.0;
    res r0 = run(&off0, NAN, 1.0);
    printf("%-44s f1 line %.3f A, 2 f1 line %.3f A\n", "no calibration (cal_tau_s 0)", r0.f1_line,
           r0.f2_line);
    CHECK(r0.f1_line > 2.0 && r0.f2_line > 2.0, "no calibration: lines %.3f / %.3f A", r0.f1_line,
          r0.f2_line);
    CHECK(r0.st.cal_revolutions == 0, "no calibration: %llu revolutions used",
          (unsigned long long)r0.st.cal_revolutions);

    /* settle: the first revolutions set the estimates (0.15 s, 4.5 revolutions at 30 Hz; the
     * modulation 0.57 A, three times the default drive's limit) */
    rcase st = c;
    st.dur = 0.15;
    st.amod = 0.57;
    double complex ot, kt;
    cal_truth(&st, &ot, &kt);
    long n = (long)(st.dur * st.fs);
    double *iqt;
    float *abc = synth(&st, n, &iqt), *dq = malloc((size_t)n * 2 * sizeof *dq);
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    torsio_phase *p = torsio_phase_create(&pc, NULL);
    torsio_phase_process(p, abc, (size_t)n, dq, NULL);
    torsio_phase_stats ss;
    torsio_phase_get_stats(p, &ss);
    double e = cabs(ss.offset_alpha_A + I * ss.offset_beta_A - ot);
    printf("calibration after 0.15 s: offset error %.3f A of %.3f A (%llu revolutions)\n", e,
           cabs(ot), (unsigned long long)ss.cal_revolutions);
    CHECK(e <= 0.1 * cabs(ot), "settle: offset error %.3f A after 0.15 s", e);
    torsio_phase_destroy(p);
    free(abc);
    free(iqt);
    free(dq);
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
    /* 3.5 %: 2.98 % without the inverter-harmonic canceller, 3.08 % with it (its phasors at
     * -+6 f1 = 180 Hz take up about 0.1 % of this 5 A modulation in the worst window) */
    expect("braking, reverse, 2 phases, braking set", run(&r2, NAN, 1.0), 0.035, 0.01, 1.0);
    /* the motoring assumption on braking currents: the measured limit */
    rcase m = c;
    m.braking = 0;
    double phi = atan2(fabs(c.iq), c.id);
    expect("braking read as motoring (limit)", run(&m, IQ, cos(2.0 * phi)), 0.06, 0.01, 0);
}

/* The inverter's switching ripple (bench/stress H2): PWM at fsw = 1 kHz puts carrier sidebands
 * into the phase currents, 10 A at fsw -+ 2 f1 and 5 A at 2 fsw -+ f1 (positive sequence for
 * n = -2, +1, negative for n = +2, -1); in dq they are lines at fsw -+ 3 f1 and 2 fsw, far above
 * the band. i1q 600 A, f1 21 Hz (3 f1 = 63 Hz, in the band), 5 kHz, default offsets: the output
 * i1q may carry at 3 f1 no more than 0.1 A (the true Park transform: nothing). The loop's slew
 * limit of 0.02 rad a sample (round 5) clipped the ripple's phase error and folded it to 3 f1
 * (0.33 A here; 0.52 A in the stress case, flagged as torsion). */
static void pwm(void)
{
    const double fs = 5000.0, f1 = 21.0, fsw = 1000.0;
    const struct {
        double fc;
        int n;
        double amp;
    } rip[4] = {{fsw, -2, 10.0}, {fsw, 2, 10.0}, {2 * fsw, 1, 5.0}, {2 * fsw, -1, 5.0}};
    long n = (long)(2.0 * fs);
    float *abc = malloc((size_t)n * 3 * sizeof *abc), *dq = malloc((size_t)n * 2 * sizeof *dq);
    psynth ps = {77};
    const double off[3] = {0.3, -0.2, 0.1};
    for (long k = 0; k < n; k++) {
        double t = (double)k / fs, th = 2.0 * M_PI * f1 * t + 0.4;
        double complex i = (320.0 + 600.0 * I) * cexp(I * th);
        for (int r = 0; r < 4; r++) {
            double sq = ((rip[r].n % 3) + 3) % 3 == 1 ? 1.0 : -1.0;
            i += rip[r].amp * cexp(I * sq * (2.0 * M_PI * rip[r].fc * t + rip[r].n * th + r));
        }
        for (int j = 0; j < 3; j++)
            abc[3 * k + j] =
                (float)(creal(i * cexp(-2.0 * M_PI * I * j / 3.0)) + off[j] + 0.5 * ps_gauss(&ps));
    }
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    pc.sample_rate = fs;
    torsio_phase *p = torsio_phase_create(&pc, NULL);
    torsio_phase_process(p, abc, (size_t)n, dq, NULL);
    double complex z = 0;
    long a = (long)(0.5 * fs), b = (long)(1.5 * fs);
    for (long k = a; k < b; k++)
        z += dq[2 * k + 1] * cexp(-2.0 * M_PI * I * 3.0 * f1 * (double)k / fs);
    double amp = 2.0 * cabs(z) / (double)(b - a);
    printf("PWM sidebands 10 A at fsw -+ 2 f1, 5 A at 2 fsw -+ f1: %.3f A at 3 f1 in i1q\n", amp);
    CHECK(amp <= 0.1, "PWM ripple folded to 3 f1: %.3f A", amp);
    torsio_phase_destroy(p);
    free(abc);
    free(dq);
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
    /* the simulator's i1q channel carries its 6 f1 and 12 f1 lines (sensors.lines_A), which the
     * inverter-harmonic canceller takes out of the transform's i1q: compared without it */
    pc.harm_tau_s = 0.0;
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
    calibration();
    small_and_id0();
    braking();
    pwm();
    mid_run();
    return check_report();
}
