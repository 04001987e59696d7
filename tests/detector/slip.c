/* Slip decision on synthesised i1q (detect/det_slip.c): re-slips during the anti-slip
 * protection's cycle. i1q of 860 A, 0.5 A rms white noise, a randomly excited drive mode at 13 Hz
 * (the wheel-load variation's trace in i1q), 12-bit quantisation, through the 150 Hz current
 * loop. A first slip dip (-5 A within 70 ms, docs/model.md §4) raises SLIP; the protection then
 * ramps the command down 500 A at 50 kN m/s (motor side), holds 0.2 s and ramps it up at
 * 5 kN m/s. During the ramp up the wheels slip again: i1q sags below its ramp, the sag growing as
 * the rotor accelerates, A (exp((t - t_s) / T) - 1), until the protection acts on it SAG_DUR
 * later and ramps down again. Required: on the default drive's sag (A 0.5 A, T 0.1 s, 9.5 A when
 * the protection acts) every re-slip is flagged before the protection acts (the first
 * generation, which wanted the dip to level off, flagged 1 of the 20); the same with a sag and
 * ripple ten times smaller (a 1 ms speed lag), which the trend-dip cue's 0.5 A floor (SLIP_DMIN)
 * leaves mostly to the protection: at least 5 of the 20 (7 with SLIP_Z 18, 2 with round 4's
 * 20). Two chunkings give the same events.
 * Known and not tested as required: the ramp up's end at the demand, with no re-slip, can raise
 * a second slip within the episode (the trend extrapolates the ramp; round 13 measured 8 of 8
 * seeds raising one).
 * First slips past their inflection (round 5): a sag rising 8 A in 40 ms (smooth, largest growth
 * 3 A per 10 ms) and then growing on at 1 A per 10 ms (the wheels run away; it never levels off
 * within the level cue's 60 ms) is flagged within 80 ms of its start (before round 5 the level
 * cue waited for the dip to level off and flagged none of them); a commanded ramp down at the
 * sag's largest rate (3 A per 10 ms for 0.1 s) raises nothing (its growth never slows).
 * Sags that come back (round 6, the level cue's return test): an adhesion drop rings the drive's
 * ~13 Hz mode, and i1q's sag peaks and returns within half its period; a sag of 6 A rising in
 * 5 ms (too fast for the shape test, which leaves a rise within one mean to a commanded step),
 * held 20 ms and back over 40 ms is flagged within 80 ms of its start (without the return test
 * none of the 8 is). A commanded step of 5 A, which stays and never comes back, is printed, not
 * required: 1 of the 8 raises a slip through the level cue's level-off (the step settles over
 * three 10 ms means through the current loop and the decimator, so the shape test takes it for a
 * rise), with or without the return test (round 6: known, left).
 * A re-slip early in the ramp up (round 6, the short baseline fit in slip context; stress6's
 * long60s case): the first slip's dip, the protection's ramps (300 A down at 50 kN m/s, up at
 * 5 kN m/s 1 s later), and 0.35 s into its ramp up a sag of 5 A over 75 ms that stays, is flagged within 0.15 s of its start in 8 of 8 seeds (with the
 * long fit alone, whose 0.44 s still holds the ramp's start, none is flagged before 0.4 s).
 * The end of a commanded ramp with an f1 line near the means' Nyquist rate (round 7: the level
 * cue's increment noise from the baseline's increments): a ramp up by 640 A at 5 kN m/s with a
 * 1.5 A line at 40-46 Hz (a phase-sensor offset) raises a slip in at most 1 of 32 runs (main
 * before: 10 of 32, the alternating increments passed for the rise's inflection).
 * The fast protection's own cycles (round 8): a first slip at 3 s, then the protection cycling on
 * micro-slips short of the adhesion peak every 0.81 s (200 A down at 50 kN m/s, held 0.3 s, up at
 * 5 kN m/s until the next ramp down; no sag in i1q) raises no slip after the first's flag (main
 * before: one in every cycle, the trend-dip cue took the ramp down's dip of hundreds of A for a
 * sag).
 * A first slip under a line near the 10 ms means' Nyquist rate (round 13, the level cue on pair
 * means): a 5 A line at 46-53 Hz (the inverter's 6 f1 at 2-3 m/s) alternates the means by about
 * +-3 A and lifted the fit residual over what the level cue takes; the sag of the first slips
 * above, 8 A within 40 ms, is flagged within 0.1 s in at least 7 of 8 (main before: none), and
 * commanded steps of -12 A and ramps down at 3 A per 10 ms under the line raise none (main
 * before: the -12 A steps raised a slip in 8 of 8).
 * A slow wander of i1q (round 8, the level cue's extrapolation noise): a sinusoid of 4 A rms at
 * 0.5 Hz on 840 A, whose curvature within the cue's 0.64 s the fit's line extrapolates as a dip
 * of 4.5-5 A against a residual of 0.4 A (a white-noise model), raises no slip in 6 x 30 s (main
 * before: 36). Known, not required: at 0.7 Hz and 4-6 A both raise 14-21 slips in 30 s (the
 * wander turns within the window, and its own older part predicts it no worse).
 * A randomly excited wander of i1q (slip20, the level cue's statistic over its own null
 * distribution, SLIP_WANDER_*): a resonance at 1.7 Hz (zeta 0.3, 1.5 A rms) driven by white noise
 * on 840 A, as ctl20_quiet's default drive at 37 m/s shows it, growing from nothing at 5 s to its
 * full size at 10 s, raises no slip in 6 x 60 s (main before: 225; the wander's quiet stretches
 * within the cue's window made the next swing a sag 8 x the window's noise, and the trend dip
 * re-raised within the context that opened). Known, not required: the same wander from the first
 * sample raises 93 (the first swing comes before any quiet running is measured, and the context
 * it opens holds itself), one switched on at full size at 10 s raises 44 (main: 263, 209).
 * The loop-open runaway (round 14, SLIP_RUN_*): |i1q| falling 400 A over 0.1 s and creeping back
 * at 100 A/s under a 6 A ring of the drive mode is flagged within 3 s in 8 of 8 (main before: 0
 * of 8, a fall over q_hi was the loop following its reference); the protection's cycle (400 A
 * down, held, up at 5 kN m/s), its cycling with every ramp up cut short, a commanded ramp down at
 * the demand ramp and a commanded step that stay, and a command falling at the protection's rate
 * and held 1 s (no rise off its bottom: the reference holds) raise no slip in 8 seeds each. */
#include "check.h"
#include "synth.h"

#define FS    5000.0
#define CAP   256
#define T_END 14.0

static torsio_event ev[CAP];

static int64_t S(double t) { return (int64_t)(t * FS); }

/* The protection's cycle from t0: ramp down by a [A], hold, ramp up by a (k: N m per A). */
static double cycle_by(double *x, size_t n, double k, double t0, double a)
{
    double down = a / (50e3 / k), up = a / (5e3 / k);
    synth_ramp(x, n, FS, t0, down, -a);
    synth_ramp(x, n, FS, t0 + down + 0.2, up, a);
    return t0 + down + 0.2; /* the ramp up's start */
}

/* The protection's cycle from t0 by 500 A. */
static double cycle(double *x, size_t n, double k, double t0)
{
    return cycle_by(x, n, k, t0, 500.0);
}

/* n samples of i1q at dc [A] with white noise [A rms] and the 13 Hz drive mode (0.2 A rms,
 * zeta 0.05) every synthesised run here sits on; draws from r. */
static double *drive_current(size_t n, double dc, double noise, rng *r)
{
    double *x = malloc(sizeof(double) * n);
    synth_base(x, n, dc, noise, r);
    synth_resonance(x, n, FS, 13.0, 0.05, 0.2, r);
    return x;
}

/* The synthesised i1q x [A] (n samples, freed here) through the 12-bit converter and the detector
 * from a reset, in chunks of chunk samples. Returns the events (in ev). */
static size_t detect_synth(torsio_detector *d, double *x, size_t n, long chunk, uint64_t seed)
{
    float *q = malloc(sizeof(float) * n);
    synth_quantise(x, q, n);
    torsio_detect_reset(d);
    size_t ne = run_det(d, q, n, 1, chunk, seed, ev, CAP);
    free(x);
    free(q);
    return ne;
}

/* A sag growing as exp((t - ts) / tau) from ts for dur seconds, then a protection ramp down
 * (handled by the caller's next cycle); the sag stays while the command ramps. */
static void sag(double *x, size_t n, double ts, double dur, double a, double tau)
{
    for (size_t i = (size_t)(ts * FS); i < n; i++) {
        double t = (double)i / FS - ts;
        x[i] -= a * (exp((t < dur ? t : dur) / tau) - 1.0);
    }
}

/* One run: first slip at 3 s, protection cycles; with re-slips (scale > 0) the sag starts 0.8 s
 * into each ramp up and the protection acts SAG_DUR later. Returns the events; *ts the sag starts. */
#define SAG_DUR 0.3
static size_t run_case(torsio_detector *d, double scale, double mode_rms, uint64_t seed, double *ts,
                       int *nts, long chunk)
{
    torsio_drive dv;
    torsio_drive_default(&dv);
    double k = torsio_drive_torque_const(&dv);
    size_t n = (size_t)(T_END * FS);
    double *x = malloc(sizeof(double) * n);
    rng r = {seed};
    synth_base(x, n, 860.0, 0.5, &r);
    synth_resonance(x, n, FS, 13.0, 0.05, mode_rms, &r);
    synth_ramp(x, n, FS, 3.0, 0.07, -5.0); /* the first slip's dip */
    double t = 3.0 + 0.25;                 /* the protection acts */
    *nts = 0;
    while (t < T_END - 4.0) {
        double up0 = cycle(x, n, k, t);
        if (scale > 0.0) {
            double s0 = up0 + 0.8;
            sag(x, n, s0, SAG_DUR, 0.5 * scale, 0.1);
            ts[(*nts)++] = s0;
            t = s0 + SAG_DUR; /* next cycle: the protection acts on the re-slip */
        } else {
            break; /* one cycle, the ramp up reaches the demand */
        }
    }
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, chunk, seed);
}

/* A first slip's sag that passes its inflection and grows on (ramp 0), or a commanded ramp down
 * at its largest rate (ramp 1), from 3 s on 860 A. Returns the events. */
static size_t run_first_dc(torsio_detector *d, int ramp, uint64_t seed, double dc)
{
    const double sg = dc < 0.0 ? -1.0 : 1.0; /* braking: |i1q| falls, i1q rises towards 0 */
    size_t n = (size_t)(6.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, dc, 0.5, &r);
    const double t0 = 3.0, T = 0.04, A = 8.0, g = 100.0; /* [s], [A], [A/s] */
    for (size_t i = (size_t)(t0 * FS); i < n; i++) {
        double t = (double)i / FS - t0, u = t < T ? t / T : 1.0;
        if (ramp)
            x[i] -= sg * 1.5 * A / T * (t < 0.1 ? t : 0.1);
        else
            x[i] -=
                sg * A * u * u * (3.0 - 2.0 * u) + (t > T ? g * ((t < 0.5 ? t : 0.5) - T) : 0.0);
    }
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* A line of 5 A at fl [Hz] near the 10 ms means' Nyquist rate (the inverter's 6 f1 at 2-3 m/s)
 * on 860 A, and from 3 s a first slip's sag (kind 0: 8 A rising smoothly over 40 ms, then
 * growing at 100 A/s, as run_first_dc), a commanded step of -step A (kind 1) or a commanded ramp
 * down at 3 A per 10 ms for 0.1 s (kind 2). Returns the events. */
static size_t run_line_sag(torsio_detector *d, uint64_t seed, int kind, double fl, double step)
{
    size_t n = (size_t)(6.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 860.0, 0.5, &r);
    const double ph = 6.283185307179586 * rng_unif(&r);
    const double t0 = 3.0, T = 0.04, A = 8.0, g = 100.0; /* [s], [A], [A/s] */
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS;
        x[i] += 5.0 * sin(6.283185307179586 * fl * t + ph);
        t -= t0;
        if (t < 0.0)
            continue;
        double u = t < T ? t / T : 1.0;
        if (kind == 1)
            x[i] -= step;
        else if (kind == 2)
            x[i] -= 300.0 * (t < 0.1 ? t : 0.1);
        else
            x[i] -= A * u * u * (3.0 - 2.0 * u) + (t > T ? g * ((t < 0.5 ? t : 0.5) - T) : 0.0);
    }
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* The first slip's dip at 3 s (5 A over 75 ms), the protection's ramp down by 300 A from 3.15 s,
 * its ramp up from 4.15 s and a re-slip 0.35 s into it (5 A over 75 ms, staying), as stress6's
 * long60s case. Returns the events; *ts the re-slip's start. */
static size_t run_early(torsio_detector *d, uint64_t seed, double *ts)
{
    torsio_drive dv;
    torsio_drive_default(&dv);
    double k = torsio_drive_torque_const(&dv);
    size_t n = (size_t)(8.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 860.0, 0.5, &r);
    synth_ramp(x, n, FS, 3.0, 0.075, -5.0);
    synth_ramp(x, n, FS, 3.15, 300.0 / (50e3 / k), -300.0);
    synth_ramp(x, n, FS, 4.15, 300.0 / (5e3 / k), 300.0);
    *ts = 4.5;
    synth_ramp(x, n, FS, *ts, 0.075, -5.0);
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* A sag of 6 A rising in 5 ms from 3 s, held 20 ms and back over 40 ms (stays 0), or a commanded
 * step of -5 A that stays (stays 1, the acceptance test's), on 860 A. Returns the events. */
static size_t run_return(torsio_detector *d, int stays, uint64_t seed)
{
    size_t n = (size_t)(6.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 860.0, 0.5, &r);
    const double t0 = 3.0, up = 0.005, hold = 0.02, back = 0.04, A = 6.0; /* [s], [A] */
    for (size_t i = (size_t)(t0 * FS); i < n; i++) {
        double t = (double)i / FS - t0, u;
        if (t < up)
            u = t / up;
        else if (t < up + hold)
            u = 1.0;
        else
            u = t < up + hold + back ? 1.0 - (t - up - hold) / back : 0.0;
        x[i] -= stays ? 5.0 : A * u * u * (3.0 - 2.0 * u);
    }
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* A commanded ramp up by 640 A at 5 kN m/s from 2 s (the protection's ramp up or the driver's
 * notch, 200 -> 840 A), through the current loop, with a 1.5 A line at f1 = fl [Hz] on top (a
 * phase-sensor offset of 1.5 A; f1 40-46 Hz, near 12 m/s: the 10 ms means pass about 1 A of it,
 * alternating near their Nyquist rate). Returns the events. */
static size_t run_ramp_line(torsio_detector *d, uint64_t seed, double fl)
{
    torsio_drive dv;
    torsio_drive_default(&dv);
    double k = torsio_drive_torque_const(&dv);
    size_t n = (size_t)(6.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 200.0, 0.4, &r);
    synth_ramp(x, n, FS, 2.0, 640.0 / (5e3 / k), 640.0);
    synth_loop(x, n, FS, 150.0);
    synth_osc(x, n, FS, fl, 1.5, 0.0, 0.0, 6.0, 0.0, 2.0 * M_PI * rng_unif(&r));
    return detect_synth(d, x, n, 4096, seed);
}

/* A first slip on a running ramp up (round 12): a drive whose demand exceeds the adhesion (ctl12's
 * heavy tune drive at 0.7-1 of M_max) slips while its command still ramps. i1q from 200 A ramps up
 * at 700 A/s (7 A per 10 ms mean) from 1 s to 1100 A; with sag, from ts = 1.9 s the wheels slip and
 * i1q sags below the ramp as the rotor accelerates, 0.5 A (exp((t - ts) / 0.1 s) - 1), 3.2 A after
 * 0.2 s, the ramp still running until 2.29 s. Without sag the ramp simply ends at 1100 A (ramps of
 * 200, 700 and 2000 A/s: 2-20 A per mean, slower and faster than the protection's). */
static size_t run_ramp_sag(torsio_detector *d, uint64_t seed, int with_sag, double rate)
{
    size_t n = (size_t)(5.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 200.0, 0.5, &r);
    synth_ramp(x, n, FS, 1.0, 900.0 / rate, 900.0);
    if (with_sag)
        sag(x, n, 1.9, 0.39, 0.5, 0.1);
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* The fast protection's cycles without a slip in them (round 8): i1q 860 A, a first slip's dip at
 * 3 s, then from 3.25 s ramps of 200 A down at 50 kN m/s, a 0.3 s hold and ramps up at 5 kN m/s,
 * the next ramp down starting where the ramp up stops (0.81 s a cycle). Returns the events. */
static size_t run_fast_cycles(torsio_detector *d, uint64_t seed)
{
    torsio_drive dv;
    torsio_drive_default(&dv);
    double k = torsio_drive_torque_const(&dv);
    size_t n = (size_t)(9.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 860.0, 0.5, &r);
    synth_ramp(x, n, FS, 3.0, 0.07, -5.0);
    const double down = 200.0 / (50e3 / k), up = 200.0 / (5e3 / k);
    for (double t = 3.25; t < 9.0; t += down + 0.3 + up) {
        synth_ramp(x, n, FS, t, down, -200.0);
        synth_ramp(x, n, FS, t + down + 0.3, up, 200.0);
    }
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* A drive's slow i1q wander (round 8): 840 A, 0.5 A rms noise, the 13 Hz drive mode, and a
 * sinusoid of rms_w A at f_w Hz (random phase), 30 s, no slip. Returns the events. */
static size_t run_wander(torsio_detector *d, uint64_t seed, double f_w, double rms_w)
{
    size_t n = (size_t)(30.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 840.0, 0.5, &r);
    const double ph = 2.0 * M_PI * rng_unif(&r);
    for (size_t i = 0; i < n; i++)
        x[i] += rms_w * sqrt(2.0) * sin(2.0 * M_PI * f_w * (double)i / FS + ph);
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* A randomly excited wander of i1q about its reference (slip20): 840 A, 0.5 A rms noise, the
 * 13 Hz drive mode, and a resonance at f_w Hz (damping zeta_w, rms_w A) excited by white noise,
 * as a drive in field weakening with a lagging speed shows it, growing from nothing at t_w to its
 * full size over t_g seconds (the drive accelerating into field weakening); 60 s, no slip.
 * Returns the events. */
static size_t run_wander_rand(torsio_detector *d, uint64_t seed, double t_w, double t_g, double f_w,
                              double zeta_w, double rms_w)
{
    size_t n = (size_t)(60.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 840.0, 0.5, &r);
    double *w = calloc(n, sizeof(double));
    synth_resonance(w, n, FS, f_w, zeta_w, rms_w, &r);
    for (size_t i = 0; i < n; i++) {
        const double g = ((double)i / FS - t_w) / t_g;
        x[i] += (g <= 0.0 ? 0.0 : g < 1.0 ? g : 1.0) * w[i];
    }
    free(w);
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* A small slip sag on a flat trend (round 9, the levelled trend dip outside slip context): 860 A,
 * 0.5 A rms noise, the 13 Hz drive mode; from 3 s |i1q| falls by 3.2 A over 70 ms (smooth) and
 * stays (kind 0: under the level cue's 4.5 A, as a drive with a faster loop or a lag shorter than
 * the default drive's gives); a commanded step of -3.2 A that stays (kind 1); a commanded ramp
 * down at 1 A per 10 ms from 3 s for 0.4 s (kind 2). Returns the events. */
static size_t run_small(torsio_detector *d, int kind, uint64_t seed)
{
    size_t n = (size_t)(6.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 860.0, 0.5, &r);
    const double t0 = 3.0, T = 0.07, A = 3.2; /* [s], [A] */
    for (size_t i = (size_t)(t0 * FS); i < n; i++) {
        double t = (double)i / FS - t0, u = t < T ? t / T : 1.0;
        if (kind == 0)
            x[i] -= A * u * u * (3.0 - 2.0 * u);
        else if (kind == 1)
            x[i] -= A;
        else
            x[i] -= 100.0 * (t < 0.4 ? t : 0.4);
    }
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* An adhesion drop without slip (round 10): on 860 A, 0.5 A rms noise, the 13 Hz drive mode,
 * the drop rings the drive's ~10 Hz mode from 3 s: |i1q| falls in bumps of 3.8 A, each back to
 * the trend within 100 ms (sin^2 at 10 Hz, decaying over 0.7 s), as the seed scenario's Level
 * 0.5 drops give (bench/detect_latency's quiet runs: 4 A, 3.5 A, then under 2 A). The second
 * bump levels off like a small sag (3.5 A over 3-4 means), but two means after its peak the drop
 * is already coming back. Returns the events. */
static size_t run_ring_sag(torsio_detector *d, uint64_t seed, double f, double A, double rate);
static size_t run_ring(torsio_detector *d, uint64_t seed)
{
    return run_ring_sag(d, seed, 10.0, 3.8, 0.0);
}

/* The same ring at f [Hz] with bumps of A [A] (decaying over 0.7 s) on a sag growing at rate
 * [A/s] from the drop, up to 4 A (rate 0: the ring alone). Round 11: with the current loop
 * decoupled from the measured currents or a 1 ms speed lag the slip's sag is 1-2 A after 0.15 s
 * and the ring rides on it (own eval_ctrl-shaped TUNE set: bumps of 2-4 A at 12 Hz, the
 * troughs near the old trend, each bump a little higher than the last). */
static size_t run_ring_sag(torsio_detector *d, uint64_t seed, double f, double A, double rate)
{
    size_t n = (size_t)(6.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 860.0, 0.5, &r);
    const double t0 = 3.0, tau = 0.7; /* [s], [s] */
    for (size_t i = (size_t)(t0 * FS); i < n; i++) {
        double t = (double)i / FS - t0, u = sin(M_PI * f * t);
        x[i] -= A * u * u * exp(-t / tau) + fmin(rate * t, 4.0);
    }
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* A gap before a slip (round 10): on 860 A, 0.5 A rms noise, the 13 Hz drive mode, a NaN gap
 * of glen [s] from tg [s], then from 3 s (sag 1) |i1q| falls by 5 A over 75 ms and stays, or
 * nothing more (sag 0); through the 12-bit converter, the NaN frames after it. Returns the
 * events. */
static size_t run_gap(torsio_detector *d, uint64_t seed, double tg, double glen, int sag)
{
    size_t n = (size_t)(6.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 860.0, 0.5, &r);
    const double t0 = 3.0, T = 0.075, A = 5.0; /* [s], [A] */
    for (size_t i = (size_t)(t0 * FS); sag && i < n; i++) {
        double t = (double)i / FS - t0, u = t < T ? t / T : 1.0;
        x[i] -= A * u * u * (3.0 - 2.0 * u);
    }
    synth_loop(x, n, FS, 150.0);
    float *q = malloc(sizeof(float) * n);
    synth_quantise(x, q, n);
    for (size_t i = (size_t)(tg * FS); i < (size_t)((tg + glen) * FS) && i < n; i++)
        q[i] = NAN;
    torsio_detect_reset(d);
    size_t ne = run_det(d, q, n, 1, 4096, seed, ev, CAP);
    free(x);
    free(q);
    return ne;
}

/* The loop-open runaway (round 14) and what must not pass for one, on 860 A from 3 s, 9 s
 * (k: N m per A of the default drive). kind 0: a fall of 400 A over 0.1 s (smooth) as the
 * current loop loses i1q at the voltage limit, then the drive's ~12 Hz mode in i1q (6 A) and a
 * slow recovery at 100 A/s for 3 s (ctl13 tune 000017, 000052: 250-700 A within 0.1-0.2 s, back
 * at 100-200 A/s); 1: the protection's cycle, 400 A down at 50 kN m/s, held 0.2 s, up at
 * 5 kN m/s; 2: the protection cycling with every ramp up cut short by the next ramp down
 * (200 A down, held 0.3 s, up for 0.3 s: |i1q| never back by half the first fall), four cycles;
 * 3: a commanded ramp down of 400 A at the default demand ramp (20 kN m/s) that stays; 4: a
 * commanded step of -400 A that stays; 5: a command falling 300 A at the protection's 50 kN m/s,
 * held 1 s, then up 200 A at 5 kN m/s (bench/stress cmd_ramps_steps). Returns the events. */
static size_t run_runaway(torsio_detector *d, int kind, uint64_t seed)
{
    torsio_drive dv;
    torsio_drive_default(&dv);
    const double k = torsio_drive_torque_const(&dv);
    size_t n = (size_t)(9.0 * FS);
    rng r = {seed};
    double *x = drive_current(n, 860.0, 0.5, &r);
    const double t0 = 3.0;
    if (kind == 0) {
        const double ph = 6.283 * rng_unif(&r);
        for (size_t i = (size_t)(t0 * FS); i < n; i++) {
            const double t = (double)i / FS - t0, u = t < 0.1 ? t / 0.1 : 1.0;
            x[i] -= 400.0 * u * u * (3.0 - 2.0 * u);
            if (t > 0.1)
                x[i] += 100.0 * fmin(t - 0.1, 3.0) + 6.0 * sin(6.283 * 12.0 * (t - 0.1) + ph);
        }
    } else if (kind == 1) {
        synth_ramp(x, n, FS, t0, 400.0 / (50e3 / k), -400.0);
        synth_ramp(x, n, FS, t0 + 400.0 / (50e3 / k) + 0.2, 400.0 / (5e3 / k), 400.0);
    } else if (kind == 2) {
        const double down = 200.0 / (50e3 / k);
        double t = t0;
        for (int c = 0; c < 4; c++, t += down + 0.6) {
            synth_ramp(x, n, FS, t, down, -200.0);
            synth_ramp(x, n, FS, t + down + 0.3, 0.3, 0.3 * 5e3 / k);
        }
    } else if (kind == 3) {
        synth_ramp(x, n, FS, t0, 400.0 / (20e3 / k), -400.0);
    } else if (kind == 4) {
        synth_ramp(x, n, FS, t0, 0.0, -400.0);
    } else {
        synth_ramp(x, n, FS, t0, 300.0 / (50e3 / k), -300.0);
        synth_ramp(x, n, FS, t0 + 1.0, 200.0 / (5e3 / k), 200.0);
    }
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* A record that begins inside a slip episode (slip18, SLIP_FALL_EARLY): 860 A, the protection's
 * cycle (run_case's, 500 A) acting at t0 on a slip that began before the record or before the
 * baseline filled, and 0.5 s after its ramp up's end, on the flat demand, the default drive's
 * re-slip sag (A 0.5 A, T 0.1 s: it never levels off) until the protection acts again SAG_DUR
 * later. Returns the events; *ts the sag's start. */
static size_t run_inside(torsio_detector *d, double t0, uint64_t seed, double *ts)
{
    torsio_drive dv;
    torsio_drive_default(&dv);
    const double k = torsio_drive_torque_const(&dv);
    size_t n = (size_t)((t0 + 5.0) * FS);
    rng r = {seed};
    double *x = drive_current(n, 860.0, 0.5, &r);
    *ts = cycle(x, n, k, t0) + 500.0 / (5e3 / k) + 0.5; /* 0.5 s after the ramp up's end */
    sag(x, n, *ts, SAG_DUR, 0.5, 0.1);
    cycle(x, n, k, *ts + SAG_DUR);
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* A fast protection cycling on micro-slips from the record's start (slip19, SLIP_FALL_DEEP):
 * 860 A, a cycle by a [A] at 0.5 s and every 1.25 s after it, no slip. Returns the events. */
static size_t run_micro(torsio_detector *d, double a, uint64_t seed)
{
    torsio_drive dv;
    torsio_drive_default(&dv);
    rng r = {seed};
    const size_t n = (size_t)(6.0 * FS);
    double *x = drive_current(n, 860.0, 0.5, &r);
    for (double t = 0.5; t < 5.0; t += 1.25) /* a trip every 1.25 s, as ctl13_quiet 000007 */
        (void)cycle_by(x, n, torsio_drive_torque_const(&dv), t, a);
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* The protection shedding most of the motor's torque late in the record (slipb21,
 * SLIP_FALL_TQ): i1q at lvl [A] from the start, from 3 s the protection's cycle by a [A] (down
 * at 50 kN m/s, held 0.2 s, up at 5 kN m/s) with no sag before it: the first slip of a re-slip
 * series whose sag the cues could not read. Returns the events. */
static size_t run_shed(torsio_detector *d, double lvl, double a, uint64_t seed)
{
    torsio_drive dv;
    torsio_drive_default(&dv);
    rng r = {seed};
    const size_t n = (size_t)(6.0 * FS);
    double *x = drive_current(n, lvl, 0.5, &r);
    (void)cycle_by(x, n, torsio_drive_torque_const(&dv), 3.0, a);
    synth_loop(x, n, FS, 150.0);
    return detect_synth(d, x, n, 4096, seed);
}

/* Two commanded steps down of a power-limited command (slip22; ctl22_quiet 000003): i1q at 650 A,
 * from t0 a step of 23 A, 0.49 s later one of 16 A, each over 5 ms through the 800 Hz loop, no
 * slip. The second step lands while the first still lies in the baseline fit; when the first
 * leaves it, the second one's drop must not be read as a fresh rise. Returns the events. */
static size_t run_steps2(torsio_detector *d, double t0, uint64_t seed)
{
    rng r = {seed};
    const size_t n = (size_t)(6.0 * FS);
    double *x = drive_current(n, 650.0, 0.5, &r);
    synth_ramp(x, n, FS, t0, 0.005, -23.0);
    synth_ramp(x, n, FS, t0 + 0.49, 0.005, -16.0);
    synth_loop(x, n, FS, 800.0);
    return detect_synth(d, x, n, 4096, seed);
}

static size_t run_first(torsio_detector *d, int ramp, uint64_t seed)
{
    return run_first_dc(d, ramp, seed, 860.0);
}

int main(void)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.sample_rate = FS;
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d) {
        fprintf(stderr, "create: %s\n", torsio_detect_strerror(err));
        return 1;
    }
    struct {
        const char *what;
        double scale, mode_rms;
        int required;
    } cs[] = {
        {"default drive (10 ms speed lag)", 1.0, 0.2, 1},
        {"1 ms speed lag (sag and ripple / 10)", 0.1, 0.02, 0},
    };
    double ts[16];
    int nts;
    for (size_t j = 0; j < sizeof cs / sizeof cs[0]; j++) {
        int hit = 0, tot = 0, first = 0;
        double worst = 0.0;
        for (uint64_t seed = 1; seed <= 4; seed++) {
            size_t ne = run_case(d, cs[j].scale, cs[j].mode_rms, seed, ts, &nts, 4096);
            first += count_raised(ev, ne, TORSIO_EV_SLIP, S(3.0), S(3.25)) > 0;
            for (int m = 0; m < nts; m++) {
                tot++;
                for (size_t i = 0; i < ne; i++)
                    if (ev[i].phase == TORSIO_EV_RAISED && ev[i].kind == TORSIO_EV_SLIP &&
                        ev[i].start >= S(ts[m]) && ev[i].start < S(ts[m] + SAG_DUR)) {
                        double l = (double)(ev[i].start - S(ts[m])) / FS;
                        if (l > worst)
                            worst = l;
                        hit++;
                        break;
                    }
            }
        }
        /* the sag when the last of them was flagged, against the protection's act */
        double a = 0.5 * cs[j].scale;
        printf("%s: first slips %d/4, re-slips flagged before the protection acts %d/%d (latest "
               "%.0f ms after the sag began, sag %.2f A; %.2f A when the protection acts)\n",
               cs[j].what, first, hit, tot, worst * 1e3, a * (exp(worst / 0.1) - 1.0),
               a * (exp(SAG_DUR / 0.1) - 1.0));
        /* 1 ms lag: SLIP_Z 18 (from the trend-dip statistic's null on quiet tune runs, round 5)
         * flags 7 of the 20; round 4's 20 flagged 2 */
        if (!cs[j].required) {
            CHECK(hit >= 5, "%s: re-slips flagged in time %d/%d (at least 5)", cs[j].what, hit,
                  tot);
            continue;
        }
        CHECK(first == 4, "%s: first slips flagged %d/4", cs[j].what, first);
        CHECK(tot > 0 && hit == tot, "%s: re-slips flagged in time %d/%d", cs[j].what, hit, tot);
    }
    /* the loop-open runaway (round 14): flagged within 3 s of the fall; the protection's cycle,
     * its cycling with the ramps up cut short, a commanded ramp at the demand rate and a
     * commanded step that stay raise nothing (main before: no slip in any of them) */
    {
        int hit = 0, other[6] = {0};
        for (uint64_t seed = 1; seed <= 8; seed++) {
            hit += count_raised(ev, run_runaway(d, 0, seed), TORSIO_EV_SLIP, S(3.0), S(6.0)) > 0;
            for (int kind = 1; kind <= 5; kind++)
                other[kind] +=
                    count_raised(ev, run_runaway(d, kind, seed), TORSIO_EV_SLIP, 0, S(9.0));
        }
        const int n_other = other[1] + other[2] + other[3] + other[4] + other[5];
        printf("loop-open runaways: %d/8 flagged within 3 s; raised by the protection's cycle %d, "
               "its cycling cut short %d, a commanded ramp down %d, a commanded step %d, a "
               "command at the protection's rate held 1 s %d\n",
               hit, other[1], other[2], other[3], other[4], other[5]);
        CHECK(hit == 8, "loop-open runaways flagged %d/8", hit);
        CHECK(n_other == 0, "protection cycles or commanded falls raised %d slips", n_other);
    }
    /* first slips under a line near the means' Nyquist rate (round 13): the level cue on pair
     * means (main before: the line's alternation in the fit residual hid every sag) */
    {
        int hit = 0, step5 = 0, step12 = 0, ramp = 0;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            const double fl = 46.0 + (double)(seed - 1); /* 46 .. 53 Hz */
            hit += count_raised(ev, run_line_sag(d, seed, 0, fl, 0.0), TORSIO_EV_SLIP, S(3.0),
                                S(3.1)) > 0;
            step5 += count_raised(ev, run_line_sag(d, seed, 1, fl, 5.0), TORSIO_EV_SLIP, 0, S(6.0));
            step12 +=
                count_raised(ev, run_line_sag(d, seed, 1, fl, 12.0), TORSIO_EV_SLIP, 0, S(6.0));
            ramp += count_raised(ev, run_line_sag(d, seed, 2, fl, 0.0), TORSIO_EV_SLIP, 0, S(6.0));
        }
        printf("with a 5 A line at 46-53 Hz: first slips %d/8 flagged within 0.1 s; commanded "
               "steps of -5 A: %d raised, of -12 A: %d; ramps down at 3 A per 10 ms: %d raised\n",
               hit, step5, step12, ramp);
        CHECK(hit >= 7, "first slips under a line near 50 Hz flagged in time %d/8", hit);
        /* a step just over q_lo (4.5 A) is printed, not required: the pair means spread its rise
         * over one more mean, and the line's remainder and the noise at its top make the rise
         * span pass for a sag's in 4 of 8 (1 of 8 at 8 A; main before, blind to the sag: 0 and
         * 1 of 8; without a line the means' own: 1 of 8 at 5 A, run_return above) */
        CHECK(step12 == 0, "commanded steps of -12 A under a line near 50 Hz raised %d", step12);
        CHECK(ramp == 0, "commanded ramps down under a line near 50 Hz raised %d slips", ramp);
    }
    /* first slips past their inflection, and the commanded ramp down at the same rate */
    {
        int hit = 0, ramp = 0;
        double worst = 0.0;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            size_t ne = run_first(d, 0, seed);
            for (size_t i = 0; i < ne; i++)
                if (ev[i].phase == TORSIO_EV_RAISED && ev[i].kind == TORSIO_EV_SLIP &&
                    ev[i].start >= S(3.0)) {
                    double l = (double)(ev[i].start - S(3.0)) / FS;
                    hit += l <= 0.08;
                    worst = fmax(worst, l);
                    break;
                }
            ne = run_first(d, 1, seed);
            ramp += count_raised(ev, ne, TORSIO_EV_SLIP, 0, S(6.0));
        }
        printf("first slips past their inflection: %d/8 flagged within 80 ms (latest %.0f ms); "
               "commanded ramps down at their rate: %d raised\n",
               hit, worst * 1e3, ramp);
        CHECK(hit == 8, "sags past their inflection flagged in time %d/8", hit);
        CHECK(ramp == 0, "commanded ramps down raised %d slips", ramp);
        /* braking (i1q -600 A): the same sag of |i1q| (i1q rising towards 0) is flagged, and the
         * commanded ramp of |i1q| down at its rate is not (round 5: the cues took i1q's drop,
         * and flagged none of them) */
        int bh = 0, br = 0;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            size_t ne = run_first_dc(d, 0, seed, -600.0);
            bh += count_raised(ev, ne, TORSIO_EV_SLIP, S(3.0), S(3.08)) > 0;
            ne = run_first_dc(d, 1, seed, -600.0);
            br += count_raised(ev, ne, TORSIO_EV_SLIP, 0, S(6.0));
        }
        printf("braking: sags of |i1q| %d/8 flagged within 80 ms; ramps of |i1q| down: %d raised\n",
               bh, br);
        CHECK(bh == 8, "braking sags flagged in time %d/8", bh);
        CHECK(br == 0, "braking: commanded ramps raised %d slips", br);
    }
    /* sags that come back (the return test), and the commanded step that stays */
    {
        int hit = 0, step = 0;
        double worst = 0.0;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            size_t ne = run_return(d, 0, seed);
            for (size_t i = 0; i < ne; i++)
                if (ev[i].phase == TORSIO_EV_RAISED && ev[i].kind == TORSIO_EV_SLIP &&
                    ev[i].start >= S(3.0)) {
                    double l = (double)(ev[i].start - S(3.0)) / FS;
                    hit += l <= 0.08;
                    worst = fmax(worst, l);
                    break;
                }
            ne = run_return(d, 1, seed);
            step += count_raised(ev, ne, TORSIO_EV_SLIP, 0, S(6.0));
        }
        printf("sags that come back: %d/8 flagged within 80 ms (latest %.0f ms); the commanded "
               "step of 5 A that stays: %d raised\n",
               hit, worst * 1e3, step);
        CHECK(hit == 8, "sags that come back flagged in time %d/8", hit);
    }
    /* a re-slip early in the ramp up */
    {
        int hit = 0;
        double worst = 0.0, tr;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            size_t ne = run_early(d, seed, &tr);
            double l = -1.0;
            for (size_t i = 0; i < ne && l < 0.0; i++)
                if (ev[i].phase == TORSIO_EV_RAISED && ev[i].kind == TORSIO_EV_SLIP &&
                    ev[i].start >= S(tr - 0.05) && ev[i].start < S(tr + 0.5))
                    l = (double)(ev[i].start - S(tr)) / FS;
            hit += l >= -0.05 && l <= 0.15;
            worst = fmax(worst, l);
        }
        printf(
            "re-slips 0.35 s into the ramp up: %d/8 flagged within 0.15 s (latest %.0f ms; -1000: "
            "none within 0.5 s)\n",
            hit, worst * 1e3);
        CHECK(hit == 8, "re-slips early in the ramp up flagged in time %d/8", hit);
    }
    /* the end of a commanded ramp with an f1 line near the means' Nyquist rate (round 7) */
    {
        const double fls[] = {40.0, 42.0, 44.0, 46.0};
        int raised = 0;
        for (uint64_t seed = 1; seed <= 8; seed++)
            for (size_t j = 0; j < 4; j++)
                raised +=
                    count_raised(ev, run_ramp_line(d, seed, fls[j]), TORSIO_EV_SLIP, 0, S(6.0)) > 0;
        printf("commanded ramp ends with a 1.5 A line at 40-46 Hz: %d of 32 raised a slip\n",
               raised);
        CHECK(raised <= 1, "ramp ends with a line near the means' Nyquist rate: %d of 32 raised",
              raised);
    }
    /* a drive's slow i1q wander, no slip: the baseline curves within the cue's window */
    {
        int raised = 0;
        for (uint64_t seed = 1; seed <= 6; seed++)
            raised += count_raised(ev, run_wander(d, seed, 0.5, 4.0), TORSIO_EV_SLIP, 0, S(30.0));
        printf("a slow wander of i1q (4 A rms at 0.5 Hz, 3 min): %d slips raised\n", raised);
        CHECK(raised == 0, "slow wander raised %d slips", raised);
    }
    /* a randomly excited wander of i1q (slip20, SLIP_WANDER_N): its quiet stretches within the
     * cue's window made the next swing a sag 8 x the window's noise */
    {
        int raised = 0;
        for (uint64_t seed = 1; seed <= 6; seed++)
            raised += count_raised(ev, run_wander_rand(d, seed, 5.0, 5.0, 1.7, 0.3, 1.5),
                                   TORSIO_EV_SLIP, 0, S(60.0));
        printf(
            "a random wander of i1q (1.5 A rms about 1.7 Hz from 5-10 s, 6 min): %d slips raised\n",
            raised);
        CHECK(raised == 0, "random wander raised %d slips", raised);
    }
    /* the fast protection's cycles on micro-slips: no slip raised after the first's flag */
    {
        int first = 0, raised = 0;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            size_t ne = run_fast_cycles(d, seed);
            first += count_raised(ev, ne, TORSIO_EV_SLIP, S(3.0), S(3.25)) > 0;
            raised += count_raised(ev, ne, TORSIO_EV_SLIP, S(3.25), S(9.0));
        }
        printf("the fast protection's cycles without slip: first slips %d/8, then %d raised\n",
               first, raised);
        CHECK(first == 8, "fast protection's cycles: first slips flagged %d/8", first);
        CHECK(raised == 0, "fast protection's cycles: %d slips raised by its ramps", raised);
    }
    /* a record that begins inside a slip episode (slip18): the protection's fall early in the
     * record opens the slip context, and the re-slip in its ramp up is flagged before the
     * protection acts again; the same cycle later in the record opens nothing */
    {
        int hit = 0, late = 0;
        double t_s;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            size_t ne = run_inside(d, 0.5, seed, &t_s);
            hit += count_raised(ev, ne, TORSIO_EV_SLIP, S(t_s), S(t_s + SAG_DUR)) > 0;
            ne = run_inside(d, 6.0, seed, &t_s);
            late += count_raised(ev, ne, TORSIO_EV_SLIP, 0, S(t_s + SAG_DUR)) > 0;
        }
        printf("records beginning inside a slip episode: re-slips flagged %d/8; the same cycle at "
               "6 s: %d/8\n",
               hit, late);
        CHECK(hit == 8, "re-slips in a record beginning inside an episode flagged %d/8", hit);
    }
    /* a fast protection cycling on micro-slips from the record's start (slip19): its falls take
     * 35 % of |i1q| (a slip past the adhesion peak needs at least half), so they open no slip
     * context, and no ramp up's end is read as a slip */
    {
        int raised = 0;
        for (uint64_t seed = 1; seed <= 8; seed++)
            raised += count_raised(ev, run_micro(d, 300.0, seed), TORSIO_EV_SLIP, 0, S(6.0)) > 0;
        printf("micro-slip cycles from the start: raised in %d/8\n", raised);
        CHECK(raised == 0, "micro-slip cycles from the record's start raised slips in %d/8",
              raised);
    }
    /* the protection shedding most of M_max late in the record (slipb21): 800 A of 860 A
     * (9.3 kN m of the default drive's 10) is slip evidence at the fall's settle; 380 A of 400 A
     * (4.4 kN m, as the power limit leaves at speed) and 450 A of 860 A (5.2 kN m) are not
     * (main before: no late fall raised a slip, 0/8 for the first) */
    {
        int hit = 0, low = 0, part = 0;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            hit += count_raised(ev, run_shed(d, 860.0, 800.0, seed), TORSIO_EV_SLIP, S(3.0),
                                S(3.5)) > 0;
            low += count_raised(ev, run_shed(d, 400.0, 380.0, seed), TORSIO_EV_SLIP, 0, S(6.0)) > 0;
            part +=
                count_raised(ev, run_shed(d, 860.0, 450.0, seed), TORSIO_EV_SLIP, 0, S(6.0)) > 0;
        }
        printf("the protection shedding 9.3 kN m late: %d/8 flagged within 0.5 s; shedding "
               "4.4 kN m: %d/8 raised; shedding 5.2 kN m: %d/8 raised\n",
               hit, low, part);
        CHECK(hit == 8, "the protection shedding most of M_max flagged %d/8", hit);
        CHECK(low == 0 && part == 0,
              "deep falls shedding 0.44 and 0.52 M_max raised %d and %d of 8", low, part);
    }
    /* a commanded step made while an earlier one lies in the baseline fit (slip22): read when the
     * earlier step leaves the fit, its drop must rise on the present baseline, 20 means back */
    {
        int raised = 0;
        for (uint64_t seed = 1; seed <= 8; seed++)
            raised += count_raised(ev, run_steps2(d, 3.0 + 0.00125 * (double)seed, seed),
                                   TORSIO_EV_SLIP, 0, S(6.0)) > 0;
        printf("two commanded steps 0.49 s apart: raised in %d/8\n", raised);
        CHECK(raised == 0, "two commanded steps 0.49 s apart raised slips in %d/8", raised);
    }
    /* small sags on a flat trend, under the level cue's floor (round 9): the levelled trend dip */
    {
        int hit = 0, step = 0, ramp = 0;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            hit += count_raised(ev, run_small(d, 0, seed), TORSIO_EV_SLIP, S(2.95), S(3.15)) > 0;
            step += count_raised(ev, run_small(d, 1, seed), TORSIO_EV_SLIP, 0, S(6.0)) > 0;
            ramp += count_raised(ev, run_small(d, 2, seed), TORSIO_EV_SLIP, 0, S(6.0)) > 0;
        }
        printf("small sags (3.2 A in 70 ms) on a flat trend: %d/8 flagged within 0.2 s; "
               "commanded steps of -3.2 A: %d/8 raised; ramps down at 1 A per 10 ms: %d/8 "
               "raised\n",
               hit, step, ramp);
        CHECK(hit == 8, "small sags on a flat trend flagged in time %d/8", hit);
        CHECK(step == 0, "commanded small steps raised %d of 8", step);
        /* main before: 1 of 8 ramps raised through the level cue's inflection test at the ramp's
         * start (its increments' noise); the levelled dip must add none */
        CHECK(ramp <= 1, "commanded slow ramps down raised %d of 8", ramp);
    }
    /* a first slip on a running ramp up (round 12): the trend dip while the ramp still runs */
    {
        int hit = 0, quiet = 0;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            hit += count_raised(ev, run_ramp_sag(d, seed, 1, 700.0), TORSIO_EV_SLIP, S(1.9),
                                S(2.29)) > 0;
            const double rates[] = {200.0, 700.0, 2000.0};
            for (size_t j = 0; j < 3; j++)
                quiet += count_raised(ev, run_ramp_sag(d, seed, 0, rates[j]), TORSIO_EV_SLIP, 0,
                                      S(5.0)) > 0;
        }
        printf("a sag on a running ramp up (700 A/s): %d/8 flagged before the ramp ends; ramps "
               "alone at 200, 700, 2000 A/s, their ends at the demand: %d/24 raised\n",
               hit, quiet);
        /* main before: 0 of 8 (outside slip context no cue took a dip on a ramp) */
        CHECK(hit >= 7, "sags on a running ramp up flagged in time %d/8", hit);
        CHECK(quiet == 0, "ramps up and their ends raised %d of 24", quiet);
    }
    /* an adhesion drop's ring without slip (round 10): the levelled dip waits for its hold */
    {
        int raised = 0;
        for (uint64_t seed = 1; seed <= 8; seed++)
            raised += count_raised(ev, run_ring(d, seed), TORSIO_EV_SLIP, 0, S(6.0)) > 0;
        printf("an adhesion drop's 10 Hz ring of 3.8 A bumps without slip: %d/8 raised\n", raised);
        CHECK(raised == 0, "adhesion drop rings without slip raised %d of 8", raised);
    }
    /* the ring on a small slip's sag (round 11): the levelled dip counts its means at the level
     * within SLIP_LEV_WAIT after the ring's trough
     * when the next bump is as high (main before: the hold in a row) */
    {
        int hit = 0, quiet = 0;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            hit += count_raised(ev, run_ring_sag(d, seed, 12.0, 3.0, 10.0), TORSIO_EV_SLIP, S(3.0),
                                S(3.35)) > 0;
            quiet += count_raised(ev, run_ring_sag(d, seed, 12.0, 3.0, 0.0), TORSIO_EV_SLIP, 0,
                                  S(6.0)) > 0;
        }
        printf("a 12 Hz ring of 3 A bumps on a sag growing at 10 A/s: %d/8 flagged within "
               "0.35 s; the ring alone: %d/8 raised\n",
               hit, quiet);
        /* main before: 0 of 8 */
        CHECK(hit >= 6, "rings on a small sag flagged in time %d/8", hit);
        CHECK(quiet == 0, "12 Hz rings without slip raised %d of 8", quiet);
    }
    /* a gap before a slip (round 10): a short gap is bridged in the slip baseline, not a hold
     * of the window's 0.68 s (main before: a 4 ms gap 0.45 s before the sag, none flagged) */
    {
        int hit = 0, quiet = 0, hit_long = 0;
        for (uint64_t seed = 1; seed <= 8; seed++) {
            hit += count_raised(ev, run_gap(d, seed, 2.55, 0.004, 1), TORSIO_EV_SLIP, S(2.95),
                                S(3.15)) > 0;
            quiet += count_raised(ev, run_gap(d, seed, 2.55, 0.05, 0), TORSIO_EV_SLIP, 0, S(6.0));
            hit_long += count_raised(ev, run_gap(d, seed, 1.5, 0.3, 1), TORSIO_EV_SLIP, S(2.95),
                                     S(3.15)) > 0;
        }
        printf("a 4 ms gap 0.45 s before a 5 A sag: %d/8 flagged within 0.15 s; a 50 ms gap "
               "without slip: %d raised; a 0.3 s gap 1.2 s before the sag: %d/8 flagged\n",
               hit, quiet, hit_long);
        CHECK(hit == 8, "sags 0.45 s after a 4 ms gap flagged %d/8", hit);
        CHECK(quiet == 0, "a 50 ms gap without slip raised %d slips", quiet);
        CHECK(hit_long == 8, "sags 1.2 s after a 0.3 s gap flagged %d/8", hit_long);
    }
    /* chunking: random chunks of 1..997 frames give the events of 4096-frame chunks */
    {
        static torsio_event ev2[CAP];
        size_t ne1 = run_case(d, 0.1, 0.03, 7, ts, &nts, 4096);
        memcpy(ev2, ev, sizeof ev2);
        size_t ne2 = run_case(d, 0.1, 0.03, 7, ts, &nts, -997);
        int same = ne1 == ne2;
        for (size_t i = 0; same && i < ne1; i++)
            same = events_equal(&ev[i], &ev2[i]);
        CHECK(same, "chunking changed the slip events (%zu vs %zu)", ne1, ne2);
    }
    torsio_detect_destroy(d);
    return check_report();
}
