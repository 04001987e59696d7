/* The phase transform on what recorders and real starts do to phase currents (torsio/phase.h,
 * 0a, the acquisition and 5b). Synthesised field-oriented currents (i1d 320 A), 0.5 A rms noise
 * per phase, the simulator's default sensor offsets and gains unless said, 6.4 kHz. Cases and
 * tolerances:
 *   - a start from standstill: 0.5 s of the magnetising current alone (a vector standing still:
 *     f1 = 0), then i1q ramps 0 -> 600 A in 0.5 s while f1 rises from the slip frequency at
 *     1.6 Hz/s, with the inverter's dead-time harmonics -5 / +7 (0.2 / 0.15 % of |i|, locked to
 *     the current's angle); six noise seeds. The transform must lock in the direction of
 *     rotation (f1 > 0 at 3 s: the standing vector tells no direction, and a lock there was a
 *     coin toss kept for good; no acquisition at all while it stands), i1q within 1 % of the
 *     truth on average over 3-6 s, and the
 *     6 f1 line left in i1q over 4-6 s at most 0.2 A (it sweeps through the wheelset band at
 *     about 5.6 s);
 *   - the same turning backwards (phases recorded a, c, b: f1 < 0), at f1 20 Hz and from
 *     standstill: 6 f1 at most 0.1 A over 4-6 s (the tracker's response at the orders was
 *     taken at the signed f1, its conjugate, in the frame mirrored along the rotation: 0.29 A
 *     left at 20 Hz, more at low f1);
 *   - a recorder's held samples: 4 ms at 1.5 s repeat the last frame in every channel (f1 30 Hz,
 *     i1q 860 A): those frames are gaps (counted in held_frames, at least 90 % of them; NaN but
 *     for the first 1 ms of the run, output band-limited) and
 *     no other frame's i1q is more than 2 A off the truth (0.75 rad of frame error through the
 *     hold before); with the inverter's harmonics the 6 f1 line in i1q at most 0.1 A over the
 *     0.3 s after the gap and later (the harmonics' frame coasts with the loop; it stood still
 *     over the gap: 4.5 rad off at the 6th order, pulled back at 1 Hz);
 *   - regenerative braking from standstill (i1q 0 -> -860 A): the field turns backwards on the
 *     slip first (a lock with dir -1), then forward: the 6 f1 line at most 0.1 A over 4-6 and
 *     6-8 s (the canceller's response was taken at |f1| there, its conjugate: 0.94 A left);
 *   - clipping at the converter's range, 0.96 of the peak phase current, offsets (2, -1.5,
 *     0.5) A and 1 % gain errors: with three phases a clipped sample is rebuilt from the other
 *     two (every clipped sample counted and repaired), i1q within 0.5 A rms over 2-5 s of the
 *     same currents unclipped and the 6 f1 content at most 0.1 A; with two sensors the clipped samples are counted and
 *     none repaired;
 *   - rows a logger dropped (30 runs of 1-3 NaN frames in 2 s) under the PWM carrier's ripple
 *     (8 A at 2 kHz), a 0.57 A modulation at 53 Hz: every dropped frame output (band-limited,
 *     the first 1 ms of a gap), the 53 Hz amplitude with the detector's hold over each seven
 *     periods within 8 % of the run without drops;
 *   - clipping under the PWM carrier's ripple (8 A at 2 kHz, a float recording, a start from
 *     standstill): each rail's first passage touches the clip level in single frames; the rail
 *     must be known from the extreme met again (RAIL_FLOAT), i1q within 1.5 A rms of the
 *     unclipped run in every 10 ms from 0.9 s (4.9 A with runs in a row only). */
#include "check.h"
#include "phase_synth.h"
#include "torsio/phase.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define FS 6400.0
#define ID 320.0

typedef struct rcase {
    double still_s; /* magnetising current alone (f1 0) this long */
    double iq;      /* i1q after the start [A] */
    double f1_0;    /* f1 once turning [Hz] (plus the slip frequency of the start) */
    double f1_dot;  /* [Hz/s] */
    double harm_t;  /* the dead-time harmonics from this time (< 0: none) */
    double hold_t;  /* 4 ms of held samples from this time (< 0: none) */
    double clip;    /* clip at this fraction of the peak phase current (0: none) */
    int clip_a;     /* ... phase a only (its sensor's range; the others' is wider) */
    int harsh;      /* offsets (2, -1.5, 0.5) A, gains (1, -1, 0.5) % instead of the defaults */
    int nphase;     /* 2 or 3 */
    uint64_t seed;
    double dur;
    double off_s;    /* no current at all (the inverter off: the sensors' offsets alone) this long
                     before the magnetising current */
    double creep_hz; /* the standing vector's creep while only magnetised [Hz] (a roll back) */
    int acb;         /* phases recorded in the order a, c, b: the machine turning backwards */
    double quant;    /* the recorder's step [A] (0: none) */
    double qoff;     /* an offset added after the quantisation [A] (a logger's calibration) */
    int no_noise;    /* no sensor noise (a quantised peak then repeats for many frames) */
    double ripple;   /* the PWM carrier's sideband at 2 kHz, - 2 x the angle, this large [A] */
    double amod;     /* an i1q modulation at 53 Hz (the wheelset mode), this large [A] */
    int drops;       /* rows a logger dropped: this many runs of 1-3 frames (NaN in every channel)
                        over [1, dur) s, placed by their own generator (the rest as without) */
    double hum;      /* mains hum picked up by one phase's sensor wiring, this large [A] */
    double hum_hz;   /* ... at this frequency [Hz] */
    int hum_k;       /* ... in this phase (0 a, 1 b, 2 c) */
    double stuck_t;  /* phase b stuck from this time (0: never) ... */
    double stuck_s;  /* ... this long [s] ... */
    int stuck_hold;  /* ... at its last value (0: reading 0 A, a sensor's lead off) */
    double skew;     /* one converter multiplexed over the phases: phase j sampled j skew frames
                        after the frame's instant (0: all at once) ... */
    int skew_said;   /* ... and the transform told so (skew_s) */
} rcase;

typedef struct rrun {
    long n;
    float *abc;
    double *iq_true, *th; /* the truth and the current's angle per frame */
    float *iq, *f1;       /* the transform's, per frame (run) */
    torsio_phase_stats st;
} rrun;

static rrun synth(const rcase *c)
{
    rrun r = {0};
    r.n = (long)(c->dur * FS);
    r.abc = malloc((size_t)r.n * 3 * sizeof *r.abc);
    r.iq_true = malloc((size_t)r.n * sizeof *r.iq_true);
    r.th = malloc((size_t)r.n * sizeof *r.th);
    psynth ps = {c->seed};
    double off[3] = {0.3, -0.2, 0.1}, gain[3] = {1.0001, 0.99995, 0.99995};
    if (c->harsh) {
        const double o2[3] = {2.0, -1.5, 0.5}, g2[3] = {1.01, 0.99, 1.005};
        for (int j = 0; j < 3; j++) {
            off[j] = o2[j];
            gain[j] = g2[j];
        }
    }
    double ph0[2] = {2.0 * M_PI * ps_urand(&ps), 2.0 * M_PI * ps_urand(&ps)};
    const int ord[2] = {-5, 7};
    const double rel[2] = {0.002, 0.0015};
    double gam = 0.0, peak = 0.0;
    double complex *cur = malloc((size_t)r.n * sizeof *cur);
    for (long k = 0; k < r.n; k++) {
        double t = (double)k / FS, iq = c->iq, f1 = c->f1_0;
        if (c->still_s > 0.0) {
            double ts = t - c->off_s - c->still_s;
            iq = ts <= 0.0 ? 0.0 : c->iq * fmin(1.0, ts / 0.5);
            /* the slip frequency of the torque (1.1 Hz at 860 A) plus the rotor's rise */
            f1 = ts <= 0.0 ? c->creep_hz : 1.1 * iq / 860.0 + c->f1_dot * ts;
        } else {
            f1 += c->f1_dot * t;
        }
        gam += 2.0 * M_PI * f1 / FS;
        iq += c->amod * sin(2.0 * M_PI * 53.0 * t);
        double complex i = (ID + I * iq) * cexp(I * gam);
        double th = carg(i);
        if (c->harm_t >= 0.0 && t >= c->harm_t) {
            double mag = cabs(i);
            for (int h = 0; h < 2; h++)
                i += rel[h] * mag * cexp(I * (ord[h] * th + ph0[h]));
        }
        if (c->ripple > 0.0)
            i += c->ripple * cexp(I * (2.0 * M_PI * 2000.0 * t - 2.0 * th));
        if (t < c->off_s)
            i = 0.0;
        r.iq_true[k] = iq;
        r.th[k] = gam;
        cur[k] = i;
        peak = fmax(peak, cabs(i));
    }
    double lim = c->clip > 0.0 ? c->clip * peak : INFINITY;
    long h0 = c->hold_t >= 0.0 ? (long)(c->hold_t * FS) : -1, h1 = h0 + (long)(0.004 * FS);
    for (long k = 0; k < r.n; k++) {
        for (int j = 0; j < 3; j++) {
            /* a phase sampled later: the current vector turned on by f1 over that time (its
             * magnitude's changes are slow here) */
            double f1k = k > 0 ? (r.th[k] - r.th[k - 1]) * FS : 0.0;
            double complex ck = cur[k] * cexp(I * f1k * j * c->skew / FS);
            double x = creal(ck * cexp(-2.0 * M_PI * I * j / 3.0));
            double v = gain[j] * x + off[j] + (c->no_noise ? 0.0 : 0.5 * ps_gauss(&ps));
            if (c->hum > 0.0 && j == c->hum_k)
                v += c->hum * sin(2.0 * M_PI * c->hum_hz * (double)k / FS + 0.7);
            if (c->quant > 0.0)
                v = c->quant * round(v / c->quant) + c->qoff;
            if (v > lim && (j == 0 || !c->clip_a))
                v = lim;
            if (v < -lim && (j == 0 || !c->clip_a))
                v = -lim;
            r.abc[3 * k + (c->acb && j ? 3 - j : j)] = (float)v;
        }
        if (k > h0 && k < h1 && h0 > 0)
            for (int j = 0; j < 3; j++)
                r.abc[3 * k + j] = r.abc[3 * (k - 1) + j];
    }
    if (c->stuck_t > 0.0) {
        long k0 = (long)(c->stuck_t * FS), k1 = k0 + (long)(c->stuck_s * FS);
        for (long k = k0; k < k1 && k < r.n; k++)
            r.abc[3 * k + 1] = c->stuck_hold ? r.abc[3 * (k0 - 1) + 1] : 0.0f;
    }
    psynth pd = {c->seed ^ UINT64_C(0xd809)};
    for (int d = 0; d < c->drops; d++) {
        long k0 = (long)((1.0 + (c->dur - 1.01) * ps_urand(&pd)) * FS);
        long m = 1 + (long)(3.0 * ps_urand(&pd));
        for (long k = k0; k < k0 + m && k < r.n; k++)
            for (int j = 0; j < 3; j++)
                r.abc[3 * k + j] = NAN;
    }
    if (c->nphase == 2) /* the first two channels of each frame, packed */
        for (long k = 0; k < r.n; k++) {
            r.abc[2 * k] = r.abc[3 * k];
            r.abc[2 * k + 1] = r.abc[3 * k + 1];
        }
    free(cur);
    return r;
}

static void rfree(rrun *r)
{
    free(r->abc);
    free(r->iq_true);
    free(r->th);
    free(r->iq);
    free(r->f1);
}

/* The transform: i1q and f1 per frame, and its stats. */
static void transform(const rcase *c, const rrun *r, float *iq, float *f1, torsio_phase_stats *st)
{
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    pc.sample_rate = FS;
    pc.n_phases = c->nphase;
    pc.braking = c->iq < 0.0;
    pc.skew_s = c->skew_said ? c->skew / FS : 0.0;
    int err = 0;
    torsio_phase *p = torsio_phase_create(&pc, &err);
    CHECK(p != NULL, "create: %s", torsio_phase_strerror(err));
    ps_phase_iq(p, r->abc, r->n, iq, f1);
    torsio_phase_get_stats(p, st);
    torsio_phase_destroy(p);
}

/* A case synthesised and through the transform: r.iq, r.f1, r.st. */
static rrun run(const rcase *c)
{
    rrun r = synth(c);
    r.iq = malloc((size_t)r.n * sizeof *r.iq);
    r.f1 = malloc((size_t)r.n * sizeof *r.f1);
    transform(c, &r, r.iq, r.f1, &r.st);
    return r;
}

static double run_angle(const void *r, long k) { return ((const rrun *)r)->th[k]; }

/* i1q's content at 6 f1 of the flux angle over [t0, t1) [A] (the two orders -5, +7 both land
 * there in i1q). */
static double l6(const rrun *r, double t0, double t1)
{
    return ps_angle_amp(r->iq, (long)(t0 * FS), (long)(t1 * FS), 6.0, run_angle, r);
}

static double mean_abs_err(const rrun *r, double t0, double t1, int rms)
{
    long a = (long)(t0 * FS), b = (long)(t1 * FS);
    double s = 0.0;
    for (long k = a; k < b; k++) {
        double e = r->iq[k] - r->iq_true[k];
        s += rms ? e * e : fabs(e);
    }
    s /= (double)(b - a);
    return rms ? sqrt(s) : s;
}

static void standstill(void)
{
    for (int s = 0; s < 6; s++) {
        /* seeds 3-5: 0.3 s with the inverter off first (offsets (2, -1.5, 0.5) A and noise) and
         * the magnetised vector creeping backwards at 0.1 Hz (0.06 rad in a 0.1 s window) */
        rcase c = {.still_s = 0.5,
                   .iq = 600.0,
                   .f1_dot = 1.6,
                   .harm_t = 0.0,
                   .hold_t = -1.0,
                   .harsh = s >= 3,
                   .nphase = 3,
                   .seed = UINT64_C(0x5eed0000) + (uint64_t)s,
                   .dur = 6.8,
                   .off_s = s >= 3 ? 0.3 : 0.0,
                   .creep_hz = s >= 3 ? -0.1 : 0.0};
        rrun r = run(&c);
        double t3 = 3.0 + c.off_s;
        double f3 = r.f1[(long)(t3 * FS)], err = mean_abs_err(&r, t3, t3 + 3.0, 0);
        double line = l6(&r, t3 + 1.0, t3 + 3.0);
        printf("standstill start, seed %d: f1 at 3 s %.2f Hz (true %.2f), i1q error %.2f A, 6 f1 "
               "line over 4-6 s %.3f A, %llu acquisition(s)\n",
               s, f3, 1.1 * 600.0 / 860.0 + 1.6 * 2.5, err, line,
               (unsigned long long)r.st.acquisitions);
        CHECK(f3 > 0.0, "seed %d: locked in the wrong direction (f1 %.2f Hz at 3 s)", s, f3);
        /* no lock while the vector stands (it tells no direction) */
        rrun rs = r;
        rs.n = (long)((c.off_s + c.still_s - 0.05) * FS);
        float *iqs = malloc((size_t)rs.n * sizeof *iqs);
        torsio_phase_stats sts;
        transform(&c, &rs, iqs, NULL, &sts);
        CHECK(sts.acquisitions == 0, "seed %d: locked to a standing vector (%llu acquisitions)", s,
              (unsigned long long)sts.acquisitions);
        free(iqs);
        CHECK(err <= 0.01 * c.iq, "seed %d: i1q %.2f A off the truth on average", s, err);
        CHECK(line <= 0.2, "seed %d: 6 f1 line %.3f A left", s, line);
        rfree(&r);
    }
}

static void reverse(void)
{
    /* f1 20 Hz constant and a start from standstill, both turning backwards */
    rcase cs[2] = {{.iq = 600.0,
                    .f1_0 = 20.0,
                    .harm_t = 0.0,
                    .hold_t = -1.0,
                    .nphase = 3,
                    .seed = UINT64_C(0x4e5e0001),
                    .dur = 6.0,
                    .acb = 1},
                   {.still_s = 0.5,
                    .iq = 600.0,
                    .f1_dot = 1.6,
                    .harm_t = 0.0,
                    .hold_t = -1.0,
                    .nphase = 3,
                    .seed = UINT64_C(0x4e5e0002),
                    .dur = 6.5,
                    .acb = 1}};
    for (int i = 0; i < 2; i++) {
        rrun r = run(&cs[i]);
        double line = l6(&r, 4.0, 6.0), f4 = r.f1[(long)(4.0 * FS)];
        printf("%s, backwards: f1 at 4 s %.2f Hz, 6 f1 line over 4-6 s %.3f A\n",
               i ? "standstill start" : "f1 20 Hz", f4, line);
        CHECK(f4 < 0.0, "backwards: f1 %.2f Hz", f4);
        CHECK(line <= 0.1, "backwards (%d): 6 f1 line %.3f A left", i, line);
        rfree(&r);
    }
}

static void held(void)
{
    rcase c = {.iq = 860.0,
               .f1_0 = 30.0,
               .harm_t = -1.0,
               .hold_t = 1.5,
               .nphase = 3,
               .seed = UINT64_C(0x401d0001),
               .dur = 3.0};
    rrun r = run(&c);
    long h0 = (long)(1.5 * FS), h1 = h0 + (long)(0.004 * FS);
    long nan_in = 0;
    double worst = 0.0;
    for (long k = (long)(0.5 * FS); k < r.n; k++) {
        if (k > h0 && k < h1) {
            nan_in += isnan(r.iq[k]);
            continue;
        }
        double e = fabs(r.iq[k] - r.iq_true[k]);
        worst = isnan(r.iq[k]) || e > worst ? (isnan(r.iq[k]) ? INFINITY : e) : worst;
    }
    long nh = h1 - h0 - 1, nfill = (long)(1e-3 * FS); /* FILL_S: output band-limited */
    printf("held samples (%ld frames at 1.5 s): %ld of them NaN (the first %ld band-limited), "
           "held_frames %llu, largest i1q error elsewhere %.2f A\n",
           nh, nan_in, nfill, (unsigned long long)r.st.held_frames, worst);
    CHECK(nan_in >= (long)(0.9 * (double)(nh - nfill)), "held frames: only %ld of %ld are gaps",
          nan_in, nh - nfill);
    CHECK(r.st.held_frames >= (uint64_t)(0.9 * (double)nh), "held_frames %llu of %ld",
          (unsigned long long)r.st.held_frames, nh);
    CHECK(worst <= 2.0, "held samples: i1q %.2f A off elsewhere", worst);
    rfree(&r);
}

/* Held samples (a gap the loop coasts over) with the inverter's harmonics: the harmonics' frame
 * must coast with the loop. It stood still over the gap while the loop turned on (4 ms at 30 Hz:
 * 0.75 rad, 4.5 rad at the 6th order), and the 1 Hz pull took it back over the next 0.3 s, the
 * phasors subtracted at the wrong angle meanwhile. */
static void held_harm(void)
{
    rcase c = {.iq = 860.0,
               .f1_0 = 30.0,
               .harm_t = 0.0,
               .hold_t = 1.5,
               .nphase = 3,
               .seed = UINT64_C(0x401d0002),
               .dur = 3.0};
    rrun r = run(&c);
    double before = l6(&r, 1.0, 1.5), after = l6(&r, 1.51, 1.81), late = l6(&r, 1.81, 2.5);
    printf("held samples with inverter harmonics: 6 f1 in i1q %.3f A before, %.3f A over the "
           "0.3 s after, %.3f A later (held_frames %llu)\n",
           before, after, late, (unsigned long long)r.st.held_frames);
    CHECK(after <= 0.1, "6 f1 line after a held-sample gap %.3f A", after);
    CHECK(late <= 0.1, "6 f1 line later after a held-sample gap %.3f A", late);
    rfree(&r);
}

/* The phase of a 53 Hz tone at frame k [rad], and x's amplitude at 53 Hz over [a, b) [A]. */
static double angle53(const void *ctx, long k)
{
    (void)ctx;
    return 2.0 * M_PI * 53.0 * (double)k / FS;
}

static double amp53(const float *x, long a, long b)
{
    return ps_angle_amp(x, a, b, 1.0, angle53, NULL);
}

static double angle_hz(const void *ctx, long k)
{
    return 2.0 * M_PI * *(const double *)ctx * (double)k / FS;
}

/* i1q's content at f Hz over [t0, t1) [A]. */
static double amp_at(const rrun *r, double f, double t0, double t1)
{
    return ps_angle_amp(r->iq, (long)(t0 * FS), (long)(t1 * FS), 1.0, angle_hz, &f);
}

/* Mains hum picked up by one phase sensor's wiring (1c): 3 A at 50 Hz in phase b (60 Hz in phase
 * c, 1 A at 50 Hz in phase a), f1 23 Hz, i1q 860 A with a 0.57 A modulation at 53 Hz, offsets
 * (2, -1.5, 0.5) A and 1 % gain errors. In the Clarke vector one phase's hum is (2/3) h along
 * that phase's axis, in i1q the lines at |f_h -+ f1| (73 and 27 Hz for 50 Hz: 73 Hz in the
 * wheelset band): 0.85-1.37 A for 3 A, 0.28 / 0.45 A for 1 A without the canceller. The zero
 * sequence about the sensors' plane is the hum, and its share in the vector is found: the lines
 * at most 0.1 A over 3-6 s (0.008-0.038 A measured; the detector's limit on the default drive
 * is 0.19 A), the ratio within 0.05 of (2/3) e^{j 2 pi k / 3} (0.013-0.047), subtracted in full
 * (pickup_on 1), the modulation within 3 % of the run without hum (0.1-0.4 %). Without hum the
 * periodic mean holds noise alone (0.18 A rms here), whose power is no more than what noise
 * leaves in it: nothing is subtracted (pickup_on 0), the modulation within 2 % of 0.57 A. */
static void mains_hum(void)
{
    const double hz[3] = {50.0, 60.0, 50.0}, amp[3] = {3.0, 3.0, 1.0};
    const int ph[3] = {1, 2, 0};
    rcase c0 = {.iq = 860.0,
                .f1_0 = 23.0,
                .harm_t = -1.0,
                .hold_t = -1.0,
                .harsh = 1,
                .nphase = 3,
                .seed = UINT64_C(0x4a110001),
                .dur = 6.0,
                .amod = 0.57};
    rrun r0 = run(&c0);
    double m0 = amp53(r0.iq, (long)(3.0 * FS), (long)(6.0 * FS));
    double d0 = hypot(r0.st.pickup_re, r0.st.pickup_im);
    printf("no hum: ratio %.4f, pick-up rms %.3f A, 53 Hz %.4f A\n", d0, r0.st.pickup_rms_A, m0);
    CHECK(r0.st.pickup_on == 0.0, "no hum: %.2f of ratio %.4f x %.3f A subtracted", r0.st.pickup_on,
          d0, r0.st.pickup_rms_A);
    CHECK(fabs(m0 / 0.57 - 1.0) <= 0.02, "no hum: modulation %.4f A of 0.57", m0);
    for (int i = 0; i < 3; i++) {
        rcase c = c0;
        c.hum = amp[i];
        c.hum_hz = hz[i];
        c.hum_k = ph[i];
        rrun r = run(&c);
        double lo = amp_at(&r, hz[i] - 23.0, 3.0, 6.0), hi = amp_at(&r, hz[i] + 23.0, 3.0, 6.0);
        double m = amp53(r.iq, (long)(3.0 * FS), (long)(6.0 * FS));
        double complex want = 2.0 / 3.0 * cexp(I * 2.0 * M_PI * ph[i] / 3.0);
        double derr = cabs(r.st.pickup_re + I * r.st.pickup_im - want);
        printf("hum %.0f A at %.0f Hz in phase %c: lines at %.0f / %.0f Hz %.4f / %.4f A, ratio "
               "%.4f%+.4fj (error %.4f), 53 Hz %.4f A\n",
               amp[i], hz[i], 'a' + ph[i], hz[i] - 23.0, hz[i] + 23.0, lo, hi, r.st.pickup_re,
               r.st.pickup_im, derr, m);
        CHECK(lo <= 0.1 && hi <= 0.1, "hum %.0f Hz: lines %.4f / %.4f A", hz[i], lo, hi);
        CHECK(derr <= 0.05, "hum %.0f Hz: ratio off by %.4f", hz[i], derr);
        CHECK(r.st.pickup_on == 1.0, "hum %.0f Hz: %.2f of it subtracted", hz[i], r.st.pickup_on);
        CHECK(fabs(m / m0 - 1.0) <= 0.03, "hum %.0f Hz: modulation %.4f A, %.4f without", hz[i], m,
              m0);
        rfree(&r);
    }
    rfree(&r0);
}

/* One phase sensor stuck (0a): phase b reads 0 A (its lead off; a channel frozen at its last
 * value, here beyond half the amplitude, is not decided: the loop keeps the variant off) for
 * 0.5 s from 2 s, f1 30 Hz, i1q 860 A with a 0.57 A modulation at 53 Hz, offsets
 * (2, -1.5, 0.5) A and 1 % gain errors, a 12-bit-like 0.5 A step. Before, the stuck phase went
 * into the Clarke vector as it was: i1q hundreds of A off for the 0.5 s (a false slip, a
 * torsion flag from the step). The channel is found stuck within a few frames (at least 95 % of
 * the frames counted: all but the first 1 ms, STUCK_S) and rebuilt from the other two: i1q
 * within 0.5 A rms of the same currents without the fault over 1.5-3.5 s (the clipped case's
 * bound) but for the first 50 ms of the fault (the frames not yet found stuck are samples like
 * any: 0 A where about 500 A were, a burst of 1 ms, which the detector holds like a repaired
 * spike, and the loop settles from it), the 53 Hz amplitude over 2.1-2.5 s within 5 % of
 * theirs. */
static void stuck_phase(void)
{
    for (int hold = 0; hold < 1; hold++) { /* frozen beyond A / 2: not decided (0a) */
        rcase c = {.iq = 860.0,
                   .f1_0 = 30.0,
                   .harm_t = -1.0,
                   .hold_t = -1.0,
                   .harsh = 1,
                   .nphase = 3,
                   .seed = UINT64_C(0x57c40001),
                   .dur = 4.0,
                   .quant = 0.5,
                   .amod = 0.57,
                   .stuck_t = 2.0,
                   .stuck_s = 0.5,
                   .stuck_hold = hold};
        rcase c0 = c;
        c0.stuck_t = 0.0;
        rrun r = run(&c), r0 = run(&c0);
        long nst = (long)(0.5 * FS), k0 = (long)(2.0 * FS);
        long late = (long)(0.05 * FS); /* the burst before it was found and the loop's settling */
        double e2 = 0.0;
        long a = (long)(1.5 * FS), b = (long)(3.5 * FS), ne = 0;
        for (long k = a; k < b; k++)
            if (k < k0 || k >= k0 + late) {
                e2 += (r.iq[k] - r0.iq[k]) * (r.iq[k] - r0.iq[k]);
                ne++;
            }
        double err = sqrt(e2 / (double)ne);
        double m = amp53(r.iq, (long)(2.1 * FS), (long)(2.5 * FS));
        double m0 = amp53(r0.iq, (long)(2.1 * FS), (long)(2.5 * FS));
        printf("phase b stuck %s for 0.5 s: %llu frames found stuck of %ld, %llu repaired, i1q rms "
               "difference from the run without %.3f A (but 50 ms from the fault's start), 53 Hz "
               "%.4f A (%.4f without)\n",
               hold ? "at its last value" : "at 0 A", (unsigned long long)r.st.stuck, nst,
               (unsigned long long)r.st.repaired, err, m, m0);
        CHECK((double)r.st.stuck >= 0.95 * (double)nst, "stuck frames %llu of %ld",
              (unsigned long long)r.st.stuck, nst);
        CHECK(r0.st.stuck == 0, "no fault: %llu frames found stuck",
              (unsigned long long)r0.st.stuck);
        CHECK(err <= 0.5, "stuck phase: i1q rms difference %.3f A", err);
        CHECK(fabs(m / m0 - 1.0) <= 0.05, "stuck phase: modulation %.4f A, %.4f without", m, m0);
        rfree(&r);
        rfree(&r0);
    }
}

/* Rows a CSV logger dropped (1-3 frames, NaN in every channel, 30 of them in 2 s) under the PWM
 * carrier's ripple (8 A at 2 kHz), i1q 860 A with a 0.57 A modulation at 53 Hz (3x the default
 * drive's limit). The detector holds the last sample over a bad run of up to 1 ms (det_cond.c
 * GAP_HOLD_S); the transform's last sample carries the ripple, so a gap output as NaN became a
 * held ripple sample, a step whose in-band share added to the modulation (bench/stress
 * x12_rec_csvdrop fw42: 0.763 A reported for 0.57). A gap of up to FILL_S is output as the
 * output band-limited at FILL_HZ: every dropped frame finite, and the 53 Hz amplitude of the
 * output with the detector's hold, over each seven periods (the detector's block) from 1 s,
 * within 8 % of the same currents' without drops (the ripple of the lost samples themselves,
 * which no fill can know, carries up to 6 % into a block here; NaN output, held: 16 %). */
static void dropped_rows(void)
{
    rcase c = {.iq = 860.0,
               .f1_0 = 30.0,
               .harm_t = -1.0,
               .hold_t = -1.0,
               .nphase = 3,
               .seed = UINT64_C(0xd809d001),
               .dur = 3.0,
               .ripple = 8.0,
               .amod = 0.57,
               .drops = 30};
    rcase c0 = c;
    c0.drops = 0;
    rrun r = run(&c), r0 = run(&c0);
    long nbad = 0, nfin = 0;
    float last = NAN;
    for (long k = 0; k < r.n; k++) {
        if (isnan(r.abc[3 * k])) {
            nbad++;
            nfin += isfinite(r.iq[k]);
        }
        if (isfinite(r.iq[k]))
            last = r.iq[k];
        else
            r.iq[k] = last; /* what the detector holds */
    }
    /* per analysis block of the detector (seven periods of the mode), half a block apart */
    long w = (long)(7.0 / 53.0 * FS), worst_a = 0;
    double worst = 0.0;
    for (long a = (long)(1.0 * FS); a + w <= r.n; a += w / 2) {
        double e = fabs(amp53(r.iq, a, a + w) / amp53(r0.iq, a, a + w) - 1.0);
        worst_a = e > worst ? a : worst_a;
        worst = fmax(worst, e);
    }
    printf("dropped rows (%ld frames) under an 8 A ripple: %ld output finite; 53 Hz amplitude "
           "over 7 periods at most %.1f %% off the run without drops (at %.2f s)\n",
           nbad, nfin, 100.0 * worst, (double)worst_a / FS);
    CHECK(nbad >= 30 && nfin == nbad, "dropped rows: %ld of %ld frames output", nfin, nbad);
    CHECK(worst <= 0.08, "dropped rows: 53 Hz amplitude %.1f %% off", 100.0 * worst);
    CHECK(r.st.gap_frames == (uint64_t)nbad, "dropped rows: %llu gap frames of %ld",
          (unsigned long long)r.st.gap_frames, nbad);
    rfree(&r);
    rfree(&r0);
}

/* Regenerative braking from standstill (i1q 0 -> -860 A over 0.5 s after 0.5 s of the
 * magnetising current alone, f1 = the slip's -1.1 Hz at -860 A plus 1.6 Hz/s, the inverter's
 * -5 / +7 harmonics): the field turns backwards first, so the transform locks with dir -1, then
 * turns forward. The canceller's tracker response must be taken at the frequency along its
 * (mirrored) frame, dir f1 < 0 there: |f1| took its conjugate and left 0.94 / 0.64 A of the 6 f1
 * line in i1q over 4-6 / 6-8 s (the raw line is 1.1-1.4 A; motoring from standstill 0.002 /
 * 0.01 A). Bound 0.1 A (the other cases' bound after the start). */
static void braking_start(void)
{
    rcase c = {.still_s = 0.5,
               .iq = -860.0,
               .f1_dot = 1.6,
               .harm_t = 0.0,
               .hold_t = -1.0,
               .nphase = 3,
               .seed = UINT64_C(0x401d0002),
               .dur = 8.0};
    rrun r = run(&c);
    double mid = l6(&r, 4.0, 6.0), late = l6(&r, 6.0, 8.0), f5 = r.f1[(long)(5.0 * FS)];
    double err = mean_abs_err(&r, 4.0, 8.0, 0);
    printf("braking from standstill: f1 at 5 s %.2f Hz (true %.2f), i1q error %.2f A, 6 f1 line "
           "over 4-6 s %.3f A, 6-8 s %.3f A\n",
           f5, -1.1 + 1.6 * 4.5, err, mid, late);
    CHECK(f5 > 0.0, "braking start: f1 %.2f Hz at 5 s", f5);
    CHECK(err <= 0.01 * 860.0, "braking start: i1q %.2f A off the truth on average", err);
    CHECK(mid <= 0.1, "braking start: 6 f1 line %.3f A left over 4-6 s", mid);
    CHECK(late <= 0.1, "braking start: 6 f1 line %.3f A left over 6-8 s", late);
    rfree(&r);
}

/* Clipping at low f1 with the PWM carrier's ripple (8 A at 2 kHz) on a float recording: the
 * phase current touches the clip level in single frames at first, so a rail found only from
 * RAIL_RUN frames in a row left the clipped samples of each rail's first passage as flat tops
 * (162 of 38081 clipped samples unrepaired in bench/stress x10_real_clip880 stand_quiet#1, bursts
 * of 4-7 A in i1q and a false 0.48 A event at 60 Hz). A float channel's extreme met again is the
 * range (RAIL_FLOAT): at most RAIL_RUN + 1 clipped frames per rail before it is known. */
static void clipped_ripple(void)
{
    rcase c = {.still_s = 0.5,
               .iq = 860.0,
               .f1_dot = 1.6,
               .harm_t = -1.0,
               .hold_t = -1.0,
               .clip = 0.96,
               .harsh = 1,
               .nphase = 3,
               .seed = UINT64_C(0xc11b0003),
               .dur = 3.0,
               .ripple = 8.0};
    rcase c0 = c;
    c0.clip = 0.0;
    rrun r = run(&c), r0 = run(&c0);
    /* the largest i1q difference from the same currents unclipped, in 10 ms windows (rms) */
    long w = (long)(0.01 * FS);
    double worst = 0.0;
    for (long a = (long)(0.9 * FS); a + w <= r.n; a += w) {
        double e2 = 0.0;
        for (long k = a; k < a + w; k++)
            e2 += (r.iq[k] - r0.iq[k]) * (r.iq[k] - r0.iq[k]);
        worst = fmax(worst, sqrt(e2 / (double)w));
    }
    printf("clipped at 0.96 of the peak with an 8 A ripple, from standstill: %llu repaired, "
           "largest i1q rms "
           "difference from the unclipped run over 10 ms %.2f A\n",
           (unsigned long long)r.st.repaired, worst);
    CHECK(r.st.repaired > 1000, "clipping not repaired (%llu samples)",
          (unsigned long long)r.st.repaired);
    CHECK(worst <= 1.5, "clipped with a ripple: i1q %.2f A rms off the unclipped run over 10 ms",
          worst);
    rfree(&r);
    rfree(&r0);
}

/* Phase a alone clipped at 2/3 of its peak at crawl (f1 2.7 Hz: a revolution in 0.37 s) from
 * the first sample, the harsh offsets and gains. The zero-sequence plane a clipped phase is
 * rebuilt on took the clipped frames of the first revolution, before the range was known (z some
 * 300 A off), into its means: base22 i1q 153 A rms off the same currents unclipped in a 10 ms
 * window from 0.2 s on, 17.7 A over 1-2 s (bench/stress x22_veh_clipa600 crawl: a false slip at
 * 1 s). Only frames whose every phase is strictly between its extremes so far enter the means
 * now. Bounds: within 15 A rms in every 10 ms window from 0.2 s (the lock at 0.1 s, the range
 * found in the frames after it) to 2 s, within 3 A rms over 1-2 s. */
static void clipped_crawl(void)
{
    rcase c = {.iq = 860.0,
               .f1_0 = 2.7,
               .harm_t = -1.0,
               .hold_t = -1.0,
               .clip = 2.0 / 3.0,
               .clip_a = 1,
               .harsh = 1,
               .nphase = 3,
               .seed = UINT64_C(0xc11b0022),
               .dur = 2.0};
    rcase c0 = c;
    c0.clip = 0.0;
    rrun r = run(&c), r0 = run(&c0);
    long w = (long)(0.01 * FS);
    double worst = 0.0, e2 = 0.0, t_worst = 0.0;
    for (long a = (long)(0.3 * FS); a + w <= r.n; a += w) {
        double s2 = 0.0;
        for (long k = a; k < a + w; k++)
            s2 += (r.iq[k] - r0.iq[k]) * (r.iq[k] - r0.iq[k]);
        if (sqrt(s2 / (double)w) > worst)
            t_worst = (double)a / FS;
        worst = fmax(worst, sqrt(s2 / (double)w));
        if (a >= (long)(1.0 * FS))
            e2 += s2;
    }
    double late = sqrt(e2 / (1.0 * FS));
    printf("phase a clipped at 2/3 of its peak at f1 2.7 Hz: %llu repaired, largest i1q rms "
           "difference from the unclipped run over 10 ms from 0.3 s %.2f A (at %.2f s), over 1-2 s "
           "%.3f A\n",
           (unsigned long long)r.st.repaired, worst, t_worst, late);
    CHECK(r.st.repaired > 1000, "clipping not repaired (%llu samples)",
          (unsigned long long)r.st.repaired);
    CHECK(worst <= 15.0 && late <= 3.0,
          "clipped at crawl: i1q %.2f A rms off the unclipped run over 10 ms, %.3f A over 1-2 s",
          worst, late);
    rfree(&r);
    rfree(&r0);
}

static void clipped(void)
{
    for (int np = 3; np >= 2; np--) {
        rcase c = {.iq = 860.0,
                   .f1_0 = 30.0,
                   .harm_t = -1.0,
                   .hold_t = -1.0,
                   .clip = 0.96,
                   .harsh = 1,
                   .nphase = np,
                   .seed = UINT64_C(0xc11b0001),
                   .dur = 5.0};
        rcase c0 = c;
        c0.clip = 0.0;
        rrun r = run(&c), r0 = run(&c0);
        /* against the same currents unclipped (the sensors' common gain error, not observable,
         * is in both) */
        double e2 = 0.0;
        long a = (long)(2.0 * FS), b = (long)(5.0 * FS);
        for (long k = a; k < b; k++)
            e2 += (r.iq[k] - r0.iq[k]) * (r.iq[k] - r0.iq[k]);
        double err = sqrt(e2 / (double)(b - a)), line = l6(&r, 2.0, 5.0);
        uint64_t ncl = r.st.clipped[0] + r.st.clipped[1] + r.st.clipped[2];
        printf("clipped at 0.96 of the peak, %d phases: %llu clipped, %llu repaired, i1q rms "
               "difference from the unclipped run %.3f A, 6 f1 content %.3f A\n",
               np, (unsigned long long)ncl, (unsigned long long)r.st.repaired, err, line);
        CHECK(ncl > 1000, "%d phases: clipping not seen (%llu samples)", np,
              (unsigned long long)ncl);
        if (np == 3) {
            CHECK(r.st.repaired == ncl, "repaired %llu of %llu clipped samples",
                  (unsigned long long)r.st.repaired, (unsigned long long)ncl);
            CHECK(err <= 0.5, "clipped, repaired: i1q rms difference %.3f A", err);
            CHECK(line <= 0.1, "clipped, repaired: 6 f1 content %.3f A", line);
        } else {
            CHECK(r.st.repaired == 0, "two sensors: %llu repaired",
                  (unsigned long long)r.st.repaired);
        }
        rfree(&r);
        rfree(&r0);
    }
}

/* A quantised recording c, clipped nowhere: no sample counted clipped or rebuilt (what names the
 * case in the report, why the failure message). */
static void expect_unclipped(const rcase *c, const char *what, const char *why)
{
    rrun r = run(c);
    uint64_t ncl = r.st.clipped[0] + r.st.clipped[1] + r.st.clipped[2];
    printf("%s: %llu clipped, %llu repaired\n", what, (unsigned long long)ncl,
           (unsigned long long)r.st.repaired);
    CHECK(ncl == 0 && r.st.repaired == 0, "%s: %llu samples clipped", why, (unsigned long long)ncl);
    rfree(&r);
}

/* A quantised recording repeats its peak value for several frames at low f1 (a 12-bit +-2 kA
 * converter's 1 A step: at 5 Hz and 6.4 kHz the peak phase current stays within one step for
 * about 20 frames): that is not a clip, and nothing is counted or rebuilt. */
static void quantised_peak(void)
{
    rcase c = {.iq = 860.0,
               .f1_0 = 5.0,
               .harm_t = -1.0,
               .hold_t = -1.0,
               .nphase = 3,
               .seed = UINT64_C(0xc11b0002),
               .dur = 5.0,
               .quant = 1.0,
               .no_noise = 1};
    expect_unclipped(&c, "quantised (1 A), unclipped, f1 5 Hz",
                     "a quantised peak taken for a clip");
}

/* The same with the logger's calibration taken off the counts after the converter (1 A steps,
 * values n + 0.25 A): still a quantised recording, whose peak meets its largest value again in
 * other revolutions by chance, not a clip. Before (round 16): its values were not whole
 * multiples of the step, the channel was read as float, and the peak met RAIL_RUN times (in a
 * row or not) was taken for the range: samples counted clipped and rebuilt. */
static void quantised_offset(void)
{
    rcase c = {.iq = 860.0,
               .f1_0 = 30.0,
               .harm_t = -1.0,
               .hold_t = -1.0,
               .nphase = 3,
               .seed = UINT64_C(0xc11b0004),
               .dur = 5.0,
               .quant = 1.0,
               .qoff = 0.25};
    expect_unclipped(&c, "quantised (1 A) + 0.25 A, unclipped, f1 30 Hz",
                     "a quantised recording with an offset taken for a float one");
}

/* One converter multiplexed over the three phases (0b): phase b sampled a third of a frame after
 * a, c two thirds, f1 ramping 22 -> 40 Hz at 3 Hz/s (2 f1 sweeps the wheelset band), i1q 860 A
 * with a 0.57 A modulation at 53 Hz, offsets (2, -1.5, 0.5) A, 1 % gain errors. The skew is a
 * negative sequence growing with f1 (2 pi f1 u / fs / sqrt(3) of |i| for phases u = 0, 1/3,
 * 2/3 frames late), which the calibration's kappa, a mean over cal_tau_s, follows only with its
 * lag while f1 moves: the 2 f1 line in i1q over 3-6 s. Told the skew, the transform
 * interpolates b and c back to a's instant: the line within 0.05 A of the run sampled at once
 * and under half the uncorrected one, the modulation within 1 %. */
static void multiplexed(void)
{
    rcase c0 = {.iq = 860.0,
                .f1_0 = 22.0,
                .f1_dot = 3.0,
                .harm_t = -1.0,
                .hold_t = -1.0,
                .harsh = 1,
                .nphase = 3,
                .seed = UINT64_C(0x3a1c0019),
                .dur = 6.0,
                .amod = 0.57};
    rcase cs = c0, cf = c0;
    cs.skew = cf.skew = 1.0 / 3.0;
    cf.skew_said = 1;
    rrun r0 = run(&c0), rs = run(&cs), rf = run(&cf);
    double l0 = ps_angle_amp(r0.iq, (long)(3.0 * FS), (long)(6.0 * FS), 2.0, run_angle, &r0);
    double ls = ps_angle_amp(rs.iq, (long)(3.0 * FS), (long)(6.0 * FS), 2.0, run_angle, &rs);
    double lf = ps_angle_amp(rf.iq, (long)(3.0 * FS), (long)(6.0 * FS), 2.0, run_angle, &rf);
    double m0 = amp53(r0.iq, (long)(3.0 * FS), (long)(6.0 * FS));
    double mf = amp53(rf.iq, (long)(3.0 * FS), (long)(6.0 * FS));
    double e0 = mean_abs_err(&r0, 3.0, 6.0, 1), es = mean_abs_err(&rs, 3.0, 6.0, 1),
           ef = mean_abs_err(&rf, 3.0, 6.0, 1);
    printf("multiplexed: 2 f1 line %.4f A sampled at once, %.4f skewed, %.4f corrected; i1q rms "
           "error %.3f / %.3f / %.3f A; 53 Hz %.4f / %.4f A\n",
           l0, ls, lf, e0, es, ef, m0, mf);
    CHECK(fabs(lf - l0) <= 0.05 && lf <= 0.5 * ls,
          "multiplexed: 2 f1 line %.4f A (%.4f at once, "
          "%.4f skewed)",
          lf, l0, ls);
    CHECK(fabs(mf / m0 - 1.0) <= 0.01, "multiplexed: modulation %.4f A, %.4f at once", mf, m0);
    rfree(&r0);
    rfree(&rs);
    rfree(&rf);
}

int main(void)
{
    standstill();
    reverse();
    held();
    held_harm();
    braking_start();
    clipped();
    clipped_ripple();
    clipped_crawl();
    quantised_peak();
    quantised_offset();
    dropped_rows();
    mains_hum();
    stuck_phase();
    multiplexed();
    return check_report();
}
