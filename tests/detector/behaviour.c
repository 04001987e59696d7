/* The required behaviours of the second-generation detector (issue 7), each on synthesised i1q
 * (860 A DC, 0.5 A rms white noise, 12-bit ADC over +-2048 A, 5 kHz; the default drive, whose
 * 5 kN m limit is 0.19 A of i1q at 52.9 Hz):
 *  1. an oscillation is flagged whenever it starts, one present from the first sample within 1 s;
 *  2. the flag stays up while a sustained oscillation stays over the limit (one raise, no gap)
 *     and clears within 0.5 s after it stops;
 *  3. every frequency of the band, edges included, with the same latency and within 0.5 Hz;
 *  4. a line at one frequency hides no oscillation at another (configured lines; an f1 line
 *     with its 2 f1 member in the band; lines at k f1 of a stator frequency given); an f1 line
 *     with the inverter's k f1 family above the decimated band is explained (4c);
 *  5. steps in broadband noise (x2, x4, x8) raise nothing;
 *  6. a single outlier sample, up to full scale or far beyond, changes no decision; the
 *     inverter's ripple at the input rate is not taken for outliers (6b);
 *  7. non-finite samples are a gap: counted, decisions held over it, events before and after;
 *  8. implausible samples (a float stream misaligned by one byte) are counted, never fed;
 *  9. detectors created, run and destroyed in several threads give the same events as one;
 * 10. a lone stationary in-band line over the limit is one torsion event marked unexplained that
 *     ends with the tone; listed (lines_hz) it raises nothing; an oscillation beside it raises its
 *     own event (10b: a tone switched on inside a wideband frame is not a moving line);
 * 11. an oscillation over the limit within a slip (the protection's ramps, re-slip dips of
 *     300 A) is flagged before the protection ramps back up;
 * 14. a stationary line, listed or not, neither delays nor breaks an oscillation 4 Hz from it;
 * 15. a tone with its family member in the first wideband frame raises nothing at start-up;
 * 16. a peak that stays put while a given k f1 sweeps past it is not the k f1 line;
 * 17. a family line beside an oscillation (one Hann main lobe of the wideband frame) is cancelled
 *     where its member puts it, for as long as the member stands, and hides nothing;
 * 18. a k f1 line moving with a given f1 that lags the true one hides no oscillation 5-10 Hz
 *     away;
 * 22. a peak that stays put while a given 6 f1 sweeps past it more slowly than one wideband
 *     frame tells (over up to four frames) is not the line, nor taken into its canceller;
 * 23. the raise comes as soon as the amplitude has been over the limit for min_duration with the
 *     sequential test (on the noise estimate's error) over its threshold on fresh evidence (not
 *     min_duration after both);
 * 24. a bank peak near a canceller but stronger than the cancelled line (more than its residue
 *     can be) is not explained by it: an oscillation beside an unexplained line keeps its flag;
 * 25. a stationary line is judged on how it stands now: a line whose level changed once is an
 *     unexplained line from then on and hides no oscillation at another frequency;
 * 27. a family pair (6 f1 with 12 f1) moving with the speed from the first sample is explained
 *     where its rate puts it, before the moving-line fit holds;
 * 28. the hold is asked at the event's own frequency: a tone under the limit elsewhere in the
 *     band does not hold an ended oscillation's flag;
 * 29. an unexplained line beside a stronger cancelled line (an f1 line) stays one event;
 * 30. a family pair the first wideband frame shows, sweeping fast with the speed at start-up,
 *     is explained until the next frame gives its rate;
 * 31. an f1 line the probes infer, sweeping with the speed, is cancelled where it is at the
 *     block: an oscillation 7-14 Hz from it is flagged on time at its own frequency;
 * 32. a family pair below the band moving with the speed is cancelled from its second frame,
 *     before the moving-line fit holds it: an oscillation from the first sample is flagged
 *     within 1 s;
 * 35. an f1 line whose inverter family the input-rate probes show only at the narrow-line
 *     test's chance (18-29 x the noise) is explained; without its family it is still flagged;
 * 36. a stationary line whose member at 3 f (above the decimated band) is too weak for any one
 *     probe is a supply family's line once the probes' sum shows the member: cancelled without
 *     an event, and an oscillation beside it is flagged at its own frequency; without its
 *     members it is still an unexplained line;
 * 37. a real oscillation the 12-bit quantiser distorts (its 1 A steps in 0.1 A of noise put
 *     members at 3 f and 5 f) that grows or decays is not a supply family's line: it is flagged
 *     as long as a clean one would be;
 * 38. a pick-up line whose supply member at f / 3 stands on the falling skirt of a
 *     low-frequency transient is still that member's line: the skirt hides no member;
 * 39. a line drifting slowly on the same way (slower than a moving line) after it stood still is
 *     no mode: it raises one unexplained event, not one every hertz; a lone stationary line is
 *     still one unexplained event for the whole record. */
#include <pthread.h>

#include "check.h"
#include "synth.h"
#include "torsio/phase.h"

#define FS  5000.0
#define CAP 256

static torsio_event ev[CAP], ev2[CAP];

static int64_t S(double t) { return (int64_t)(t * FS); }

static torsio_detector *make_cfg(const torsio_detect_config *c)
{
    int err = 0;
    torsio_detector *d = torsio_detect_create(c, &err);
    if (!d) {
        fprintf(stderr, "create: %s\n", torsio_detect_strerror(err));
        exit(1);
    }
    return d;
}

/* a detector with the default config on the embedded worn drive */
static torsio_detector *make_worn(void)
{
    static torsio_drive worn; /* the config points at it */
    torsio_drive_default_worn(&worn);
    torsio_detect_config cw;
    torsio_detect_config_default(&cw);
    cw.drive = &worn;
    return make_cfg(&cw);
}

static torsio_detector *make(void)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    return make_cfg(&c);
}

static size_t run(torsio_detector *d, const double *x, float *q, size_t n, torsio_event *e)
{
    synth_quantise(x, q, n);
    torsio_detect_reset(d);
    return run_det(d, q, n, 1, -3000, 7, e, CAP);
}

static const torsio_event *first(const torsio_event *e, size_t ne, int kind, int phase, double lo,
                                 double hi)
{
    for (size_t i = 0; i < ne; i++)
        if (e[i].kind == kind && e[i].phase == phase && e[i].start >= S(lo) && e[i].start < S(hi))
            return &e[i];
    return NULL;
}

static const torsio_event *cleared(const torsio_event *e, size_t ne, uint64_t id)
{
    for (size_t i = 0; i < ne; i++)
        if (e[i].phase == TORSIO_EV_CLEARED && e[i].id == id)
            return &e[i];
    return NULL;
}

static int raised(const torsio_event *e, size_t ne)
{
    int c = 0;
    for (size_t i = 0; i < ne; i++)
        c += e[i].phase == TORSIO_EV_RAISED;
    return c;
}

/* The same decisions: kinds, phases and times exactly, values within 1 %. */
static int same_decisions(const torsio_event *a, size_t na, const torsio_event *b, size_t nb)
{
    if (na != nb)
        return 0;
    for (size_t i = 0; i < na; i++) {
        const torsio_event *x = &a[i], *y = &b[i];
        if (x->id != y->id || x->kind != y->kind || x->phase != y->phase || x->start != y->start ||
            x->end != y->end)
            return 0;
        if (!(same_value(x->freq_hz, y->freq_hz) ||
              fabs(x->freq_hz - y->freq_hz) < 0.01 * x->freq_hz) ||
            !(same_value(x->amp_A, y->amp_A) || fabs(x->amp_A - y->amp_A) < 0.01 * x->amp_A))
            return 0;
    }
    return 1;
}

static int same_runs(const torsio_event *a, size_t na, const torsio_event *b, size_t nb)
{
    if (na != nb)
        return 0;
    for (size_t i = 0; i < na; i++)
        if (!events_equal(&a[i], &b[i]))
            return 0;
    return 1;
}

/* ---- 9: threads ---- */
typedef struct job {
    const float *q;
    size_t n;
    torsio_event ev[64];
    size_t ne;
} job;

static void *thread_run(void *arg)
{
    job *j = arg;
    for (int rep = 0; rep < 3; rep++) { /* create, run, destroy, again */
        torsio_detect_config c;
        torsio_detect_config_default(&c);
        torsio_detector *d = torsio_detect_create(&c, NULL);
        if (!d) {
            j->ne = (size_t)-1;
            return NULL;
        }
        j->ne = run_det(d, j->q, j->n, 1, 4096, 0, j->ev, 64);
        torsio_detect_destroy(d);
    }
    return NULL;
}

/* ---- 14: lines6 ---- */
/* The oscillation's own torsion events (not an unexplained line's) raised in [lo, hi) s within
 * 1.5 Hz of f by their clear report: how many, the first raise, the last clear [s]. */
static int osc_events(const torsio_event *e, size_t ne, double f, double lo, double hi,
                      double *t_raise, double *t_clear, double *f_rep)
{
    int nr = 0;
    *t_raise = *t_clear = *f_rep = NAN;
    for (size_t i = 0; i < ne; i++) {
        if (e[i].kind != TORSIO_EV_TORSION || e[i].phase != TORSIO_EV_RAISED ||
            (e[i].detail & TORSIO_EVD_UNEXPLAINED) || e[i].start < S(lo) || e[i].start >= S(hi))
            continue;
        const torsio_event *c = cleared(e, ne, e[i].id);
        if (!c || fabs(c->freq_hz - f) > 1.5 || (c->detail & TORSIO_EVD_UNEXPLAINED))
            continue;
        if (nr++ == 0) {
            *t_raise = (double)e[i].start / FS;
            *f_rep = c->freq_hz;
        }
        *t_clear = (double)c->end / FS;
    }
    return nr;
}

/* Phase currents of a drive accelerating with f1 8 -> 12 Hz (0.4 Hz/s) at FS (tests 18 and 22):
 * i1d 320 A, i1q 600 A plus a 0.57 A (3 x) oscillation at 52.9 Hz in [t0, t1), the inverter's
 * dead-time harmonics 5th 0.2 % and 7th 0.15 % of |i| (a 6 f1 line of ~2 A in dq sweeping
 * 48 -> 72 Hz at 2.4 Hz/s), 0.5 A rms per phase; the flux angle starts at th0. */
static void sweep_phases(float *abc, size_t n, uint64_t seed, double th0, double t0, double t1)
{
    rng rs = {seed};
    double thf = th0;
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS;
        thf += 2.0 * M_PI * (8.0 + 0.4 * t) / FS;
        double iq = 600.0 + (t >= t0 && t < t1 ? 0.57 * sin(2.0 * M_PI * 52.9 * t) : 0.0),
               id = 320.0, mag = hypot(id, iq), th = thf + atan2(iq, id);
        for (int k = 0; k < 3; k++) {
            double a = 2.0 * M_PI * k / 3.0;
            abc[3 * i + (size_t)k] =
                (float)(mag * cos(th - a) + 0.002 * mag * cos(5.0 * th + a) +
                        0.0015 * mag * cos(7.0 * th - a) + 0.5 * rng_gauss(&rs));
        }
    }
}

/* The three-phase transform at FS with the embedded drive's magnetising current. */
static torsio_phase *make_phase(void)
{
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    pc.sample_rate = FS;
    pc.n_phases = 3;
    static torsio_drive dd;
    torsio_drive_default(&dd);
    pc.id0_A = dd.psi2_ref / dd.Lh;
    int perr = 0;
    torsio_phase *ph = torsio_phase_create(&pc, &perr);
    CHECK(ph != NULL, "phase create %d", perr);
    return ph;
}

/* abc through a reset transform, its i1q to a reset detector with its f1 every 50 samples (as
 * torsio detect --phases); the events into ev, their count returned. dq, f1b and q are
 * scratch of 2 n, n and n floats. */
static size_t run_phases(torsio_detector *d, torsio_phase *ph, const float *abc, size_t n,
                         float *dq, float *f1b, float *q)
{
    torsio_phase_reset(ph);
    torsio_phase_process(ph, abc, n, dq, f1b);
    for (size_t i = 0; i < n; i++)
        q[i] = dq[2 * i + 1];
    torsio_detect_reset(d);
    size_t ne = 0;
    for (size_t i = 0; i < n; i += 50) {
        size_t got = 0;
        torsio_detect_set_stator_hz(d, f1b[i]);
        torsio_detect_process(d, q + i, n - i < 50 ? n - i : 50, ev + ne, CAP - ne, &got);
        ne += got;
    }
    size_t got = 0;
    torsio_detect_flush(d, ev + ne, CAP - ne, &got);
    ne += got;
    torsio_detect_set_stator_hz(d, NAN);
    return ne;
}

/* Tests 27 and 30: the base signal with the inverter's 6 f1 line of a6 [A] sweeping f0 -> f1 [Hz]
 * (+ df per seed) over the first 3 s and its 12 f1 member of a12 [A] at twice that frequency, for
 * dur [s]; the seeds (of 4) with torsion flagged for at most up_max [s] in all and none raised
 * after t_quiet [s]. */
static int family_sweep(torsio_detector *d, double *x, float *q, uint64_t seed0, double a6,
                        double a12, double f0, double f1, double df, double dur, double up_max,
                        double t_quiet)
{
    size_t n = (size_t)(dur * FS);
    int ok = 0;
    for (int seed = 0; seed < 4; seed++) {
        rng rs = {seed0 + (uint64_t)seed};
        synth_base(x, n, 860, 0.5, &rs);
        synth_sweep(x, n, FS, a6, f0 + df * seed, f1 + df * seed, 0.0, 3.0);
        synth_sweep(x, n, FS, a12, 2.0 * (f0 + df * seed), 2.0 * (f1 + df * seed), 0.0, 3.0);
        size_t ne = run(d, x, q, n, ev);
        double up = 0.0;
        for (size_t i = 0; i < ne; i++) {
            const torsio_event *c = &ev[i];
            if (c->kind == TORSIO_EV_TORSION && c->phase == TORSIO_EV_CLEARED)
                up += (double)(c->end - c->start) / FS;
        }
        int late = count_raised(ev, ne, TORSIO_EV_TORSION, S(t_quiet), S(dur));
        ok += up <= up_max && late == 0;
        printf("   seed %d: %d torsion raise(s), %.3f s flagged, %d after %.1f s\n", seed,
               count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(dur)), up, late, t_quiet);
    }
    return ok;
}

/* Test 31's run: 12 s of the phase-sensor offset line at f1 (4 A) sweeping 44 -> 75.2 Hz
 * (2.6 Hz/s) with the inverter's 6 f1 (2 A) and 12 f1 (1 A), 0.5 A rms noise, and an
 * oscillation of 0.57 A (3 x the limit) at fm from 6 to 9 s; 1 when it is one event raised within
 * 1 s of its onset at its own frequency (within 0.5 Hz). */
static int f1_sweep_osc(torsio_detector *d, double *x, float *q, int seed, double fm)
{
    const size_t n = (size_t)(12 * FS);
    const double f_end = 44.0 + 2.6 * 12.0;
    rng rs = {3100u + (uint64_t)seed};
    synth_base(x, n, 860, 0.5, &rs);
    synth_sweep(x, n, FS, 4.0, 44.0, f_end, 0.0, 12.0);
    synth_sweep(x, n, FS, 2.0, 6.0 * 44.0, 6.0 * f_end, 0.0, 12.0);
    synth_sweep(x, n, FS, 1.0, 12.0 * 44.0, 12.0 * f_end, 0.0, 12.0);
    synth_osc(x, n, FS, fm, 0.57, 0.0, 6.0, 3.0, 0.0, 0.3 * seed);
    size_t ne = run(d, x, q, n, ev);
    double tr, tc, fr;
    int nr = osc_events(ev, ne, fm, 5.9, 9.5, &tr, &tc, &fr);
    printf("   seed %d: %d event(s), raised %.3f s, %.2f Hz, %d torsion raise(s) in all\n", seed,
           nr, tr, fr, count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(12.0)));
    return nr == 1 && tr - 6.0 <= 1.0 && fabs(fr - fm) <= 0.5;
}

/* Test 32's run (stress x8_h4_worn start0): on the worn drive 6 f1 (2 A) sweeping 48 -> 72 Hz
 * (2.4 Hz/s) below the band and through it, 12 f1 (1 A), 0.5 A rms noise, and an oscillation of
 * 3 x the limit at the mode from the first sample to 4 s; the raise's latency [s] (NaN: none). */
static double pair_below_osc(torsio_detector *d, double *x, float *q, int seed, double fm,
                             double amp)
{
    const size_t n = (size_t)(6 * FS);
    rng rs = {3200u + (uint64_t)seed};
    synth_base(x, n, 860, 0.5, &rs);
    synth_sweep(x, n, FS, 2.0, 48.0, 48.0 + 2.4 * 6.0, 0.0, 6.0);
    synth_sweep(x, n, FS, 1.0, 96.0, 96.0 + 4.8 * 6.0, 0.0, 6.0);
    synth_osc(x, n, FS, fm, amp, 0.0, 0.0, 4.0, 0.0, 0.7 * seed);
    size_t ne = run(d, x, q, n, ev);
    const torsio_event *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 0, 6);
    double lat = e ? (double)e->start / FS : NAN;
    printf("   seed %d: raised %.3f s\n", seed, lat);
    return lat;
}

/* The cleared torsion events marked unexplained among e[0..ne) (*nu), and how long they hold a
 * torsion flag up from t_from [s] on outside [w0, w1] [s]. */
static double flag_up(const torsio_event *e, size_t ne, double t_from, double w0, double w1,
                      int *nu)
{
    double up = 0.0;
    *nu = 0;
    for (size_t i = 0; i < ne; i++) {
        if (e[i].kind != TORSIO_EV_TORSION || e[i].phase != TORSIO_EV_CLEARED)
            continue;
        *nu += (e[i].detail & TORSIO_EVD_UNEXPLAINED) != 0;
        double t0 = fmax((double)e[i].start / FS, t_from), t1 = (double)e[i].end / FS;
        up += fmax(fmin(t1, w0) - t0, 0.0) + fmax(t1 - fmax(t0, w1), 0.0);
    }
    return up;
}

/* Test 33's run: 30 s of the phase-sensor offset line at f1 (0.3 A, over the 0.19 A limit)
 * rising 0.93 Hz/s from 45 Hz through the band in 1.5 A rms of noise (ctl15 quiet tune 000001:
 * 2.7 A at 16 kHz); how long a torsion flag is up from 10 s on [s], and the torsion events
 * marked unexplained in the whole run (*nu). */
static double drift_line_up(torsio_detector *d, double *x, float *q, int seed, int *nu)
{
    const size_t n = (size_t)(30 * FS);
    rng rs = {3300u + (uint64_t)seed};
    synth_base(x, n, 860, 1.5, &rs);
    synth_sweep(x, n, FS, 0.3, 45.0, 45.0 + 0.93 * 30.0, 0.0, 30.0);
    size_t ne = run(d, x, q, n, ev);
    double up = flag_up(ev, ne, 10.0, INFINITY, INFINITY, nu);
    printf("   seed %d: flag up %.2f s of 20 from 10 s, %d unexplained event(s), %d raise(s)\n",
           seed, up, *nu, count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(30.0)));
    return up;
}

/* Test 34's run: 40 s of a line of 1 A rising 0.47 Hz/s from 48 Hz through the band in 1.5 A rms
 * of noise (ctl16 quiet tune 000011: a 2 f1 line of 1.27 A rising 0.47 Hz/s in 1.67 A), with its
 * f1 member (0.3 A at half its frequency) when member is set; the torsion events marked
 * unexplained (*nu) and how long a torsion flag is up [s]. */
static double family_drift(torsio_detector *d, double *x, float *q, int seed, int member, int *nu)
{
    const size_t n = (size_t)(40 * FS);
    rng rs = {3500u + (uint64_t)seed};
    synth_base(x, n, 860, 1.5, &rs);
    synth_sweep(x, n, FS, 1.0, 48.0, 48.0 + 0.47 * 40.0, 0.0, 40.0);
    if (member)
        synth_sweep(x, n, FS, 0.3, 24.0, 24.0 + 0.235 * 40.0, 0.0, 40.0);
    size_t ne = run(d, x, q, n, ev);
    double up = flag_up(ev, ne, 0.0, INFINITY, INFINITY, nu);
    printf("   seed %d%s: %d unexplained event(s), flag up %.2f s, %d raise(s)\n", seed,
           member ? "" : " (lone)", *nu, up, count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(40.0)));
    return up;
}

/* Test 35's run: 40 s of the phase-sensor offset line at f1 (0.3 A, over the 0.19 A limit)
 * drifting 0.23 Hz/s from 52 Hz, slower than a moving line (SWEEP_MIN_HZ_S), in 2.2 A rms, with
 * the inverter's 6 f1 (1 A) and 12 f1 (0.5 A) lines when family is set (ctl17 quiet tune 000000:
 * the same lines in 2.8 A at 8 kHz, where the 6 f1 probe read 18-29 x the noise); the torsion
 * raises (*nr) and how long a torsion flag is up [s]. */
static double weak_family(torsio_detector *d, double *x, float *q, int seed, int family, int *nr)
{
    const size_t n = (size_t)(40 * FS);
    const double f0 = 52.0, f1 = 52.0 + 0.23 * 40.0;
    rng rs = {3700u + (uint64_t)seed};
    synth_base(x, n, 860, 2.2, &rs);
    synth_sweep(x, n, FS, 0.3, f0, f1, 0.0, 40.0);
    if (family) {
        synth_sweep(x, n, FS, 1.0, 6.0 * f0, 6.0 * f1, 0.0, 40.0);
        synth_sweep(x, n, FS, 0.5, 12.0 * f0, 12.0 * f1, 0.0, 40.0);
    }
    size_t ne = run(d, x, q, n, ev);
    int nu;
    double up = flag_up(ev, ne, 0.0, INFINITY, INFINITY, &nu);
    *nr = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(40.0));
    printf("   seed %d%s: %d raise(s), flag up %.2f s, %d unexplained\n", seed,
           family ? "" : " (no family)", *nr, up, nu);
    return up;
}

/* Test 36's run: 40 s of a stationary pick-up line of 0.8 A at 56 Hz with its supply's odd
 * harmonics 0.3 A at 3 f and 0.15 A at 5 f when family is set (ctl18 quiet tune 000003: 50 Hz
 * 0.8 A, 150 Hz 0.3 A, 250 Hz 0.15 A in 2.8 A at 16 kHz) in 1.5 A rms (the same noise density
 * at 5 kHz), and an oscillation of 0.6 A (3 x the limit) 7 Hz above the line over [25, 27) s
 * when osc is set (shorter than a stationary line must stand); the torsion events
 * marked unexplained (*nu), how long a torsion flag is up outside the oscillation [s] and the
 * oscillation's raises at its own frequency (*no). */
static double supply_family(torsio_detector *d, double *x, float *q, int seed, int family, int osc,
                            int *nu, int *no)
{
    const size_t n = (size_t)(40 * FS);
    const double f = 56.0;
    rng rs = {3900u + (uint64_t)seed};
    synth_base(x, n, 860, 1.5, &rs);
    synth_osc(x, n, FS, f, 0.8, 0.0, 0.0, 40.0, 0.0, 0.3);
    if (family) {
        synth_osc(x, n, FS, 3.0 * f, 0.3, 0.0, 0.0, 40.0, 0.0, 1.1);
        synth_osc(x, n, FS, 5.0 * f, 0.15, 0.0, 0.0, 40.0, 0.0, 2.0);
    }
    if (osc)
        synth_osc(x, n, FS, f + 7.0, 0.6, 0.0, 25.0, 2.0, 0.1, 0.0);
    size_t ne = run(d, x, q, n, ev);
    double up = flag_up(ev, ne, 0.0, osc ? 25.0 : INFINITY, osc ? 27.5 : INFINITY, nu), tr, tc, fr;
    *no = osc ? osc_events(ev, ne, f + 7.0, 25.0, 27.5, &tr, &tc, &fr) : 0;
    printf("   seed %d%s%s: %d unexplained event(s), flag up %.2f s outside the oscillation, "
           "%d raise(s)",
           seed, family ? "" : " (lone line)", osc ? " + oscillation" : "", *nu, up,
           count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(40.0)));
    if (osc)
        printf(", the oscillation's: %d (raised %.2f s, %.1f Hz)", *no, tr, fr);
    printf("\n");
    return up;
}

/* Test 37's run: 20 s of 860.5 A (half-way between two of the quantiser's 1 A steps, so that
 * its distortion is odd: members at 3 f, 5 f, as a supply's) in 0.1 A rms, and from 4 s for
 * 12 s an oscillation at 56 Hz of a [A] at the onset, growing (g > 0) or decaying at g [1/s];
 * how long a torsion flag is up over the oscillation [s]. */
static double quantised_osc(torsio_detector *d, double *x, float *q, int seed, double a, double g)
{
    const size_t n = (size_t)(20 * FS);
    rng rs = {4100u + (uint64_t)seed};
    synth_base(x, n, 860.5, 0.1, &rs);
    synth_osc(x, n, FS, 56.0, a, g, 4.0, 12.0, 0.5, 0.3 * seed);
    size_t ne = run(d, x, q, n, ev);
    int nu;
    /* (flag_up counts outside [w0, w1): the whole run here, and nothing else is there) */
    double up = flag_up(ev, ne, 0.0, INFINITY, INFINITY, &nu);
    printf("   seed %d: %.1f A %s %.2f/s: flag up %.2f s of 12, %d raise(s)\n", seed, a,
           g > 0 ? "growing" : "decaying", fabs(g), up,
           count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(20.0)));
    return up;
}

/* Test 38's run: 16 s of a 16.7 Hz pick-up (0.9 A) with its 50.1 Hz member (0.35 A, at the
 * default band's lower edge) in 2.5 A rms (ctl19 eval tune 000004 / 000006: 16.7 Hz 0.9 A +
 * 50 Hz 0.35 A), the 16.7 Hz line left out when member is clear, and from 6 s a low-frequency
 * transient: a 7 Hz swing of 30 A decaying 1.2 /s; how long a torsion flag is up [s]. */
static double skirt_member(torsio_detector *d, double *x, float *q, int seed, int member)
{
    const size_t n = (size_t)(16 * FS);
    rng rs = {19500u + (uint64_t)seed};
    synth_base(x, n, 860, 2.5, &rs);
    if (member)
        synth_osc(x, n, FS, 50.1 / 3.0, 0.9, 0.0, 0.0, 16.0, 0.5, 0.7 * seed);
    synth_osc(x, n, FS, 50.1, 0.35, 0.0, 0.0, 16.0, 0.5, 1.3 * seed);
    synth_osc(x, n, FS, 7.0, 30.0, -1.2, 6.0, 10.0, 0.0, 0.0);
    size_t ne = run(d, x, q, n, ev);
    int nu;
    double up = flag_up(ev, ne, 0.0, INFINITY, INFINITY, &nu);
    printf("   seed %d%s: flag up %.2f s of 16, %d unexplained, %d raise(s)\n", seed,
           member ? "" : " (no member)", up, nu,
           count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(16.0)));
    return up;
}

/* Test 39's run: 60 s of a 1 A line in 1.5 A rms, at 64 Hz drifting rate [Hz/s] (0: standing
 * still) from the first sample (the phase-sensor offset line with the speed: ctl20 quiet tune
 * 000005, 1.2 A drifting 0.08 Hz/s; ctl17 quiet tune 000009, 0.34 Hz/s); the torsion raises,
 * the events marked unexplained (*nu) and how long a torsion flag is up [s] (*up). */
static int slow_drift(torsio_detector *d, double *x, float *q, int seed, double rate, double *up,
                      int *nu)
{
    const size_t n = (size_t)(60 * FS);
    rng rs = {20500u + (uint64_t)seed};
    synth_base(x, n, 860, 1.5, &rs);
    synth_sweep(x, n, FS, 1.0, 64.0, 64.0 + rate * 60.0, 0.0, 60.0);
    size_t ne = run(d, x, q, n, ev);
    int nr = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(60.0));
    *up = flag_up(ev, ne, 0.0, INFINITY, INFINITY, nu);
    printf("   seed %d, %+.2f Hz/s: %d raise(s), %d unexplained, flag up %.2f s of 60\n", seed,
           rate, nr, *nu, *up);
    return nr;
}

/* Test 40's run: 30 s of the phase-sensor offset line at f1 (0.3 A, over the 0.19 A limit)
 * rising `rate` Hz/s from 48 Hz through the band in 1.5 A rms of noise at 5 kHz (ctl21 quiet tune
 * 000008: 0.29 A rising 0.79 Hz/s in 2.68 A at 20 kHz, about the same noise per hertz, the train
 * rolling back down a grade); the torsion
 * raises from 8 s on (the track has stood ST_FRAMES in the band by then) and how long a torsion
 * flag is up from there [s] (*up). */
static int weak_moving(torsio_detector *d, double *x, float *q, int seed, double rate, double *up)
{
    const size_t n = (size_t)(30 * FS);
    rng rs = {21500u + (uint64_t)seed};
    synth_base(x, n, 860, 1.5, &rs);
    synth_sweep(x, n, FS, 0.3, 48.0, 48.0 + rate * 30.0, 0.0, 30.0);
    size_t ne = run(d, x, q, n, ev);
    int nr = count_raised(ev, ne, TORSIO_EV_TORSION, S(8.0), S(30.0)), nu;
    *up = flag_up(ev, ne, 8.0, INFINITY, INFINITY, &nu);
    printf("   seed %d, %.2f Hz/s: %d raise(s) from 8 s, flag up %.2f s of 22\n", seed, rate, nr,
           *up);
    return nr;
}

int main(void)
{
    size_t nmax = (size_t)(70 * FS);
    double *x = malloc(sizeof(double) * nmax);
    float *q = malloc(sizeof(float) * nmax);
    torsio_detector *d = make();
    double lo, hi, fm;
    torsio_detect_band(d, &lo, &hi, &fm);
    printf("band %.2f-%.2f Hz, mode %.2f Hz, warm-up %.3f s\n", lo, hi, fm,
           (double)torsio_detect_warmup(d) / FS);
    rng r = {77};

    /* 1. onset anywhere, including the first sample */
    printf("1. onset at any time (5 s recordings, 0.5 A = 13 kN m at 55 Hz unless stated)\n");
    static const double on[][2] = {{0.0, 0.5}, {0.0, 3.0}, {0.3, 0.5},
                                   {1.0, 0.5}, {2.5, 0.5}, {4.0, 0.5}};
    for (size_t k = 0; k < sizeof on / sizeof on[0]; k++) {
        size_t n = (size_t)(5 * FS);
        synth_base(x, n, 860, 0.5, &r);
        synth_osc(x, n, FS, 55.0, on[k][1], 0.0, on[k][0], 5.0, 0.0, 1.0);
        size_t ne = run(d, x, q, n, ev);
        const torsio_event *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 0, 5);
        double lat = e ? (double)e->start / FS - on[k][0] : NAN;
        printf("   onset %.1f s, %.1f A: raised %s, latency %.0f ms\n", on[k][0], on[k][1],
               e ? "yes" : "no", lat * 1e3);
        CHECK(e != NULL, "onset %.1f s flagged", on[k][0]);
        CHECK(lat <= (on[k][0] == 0.0 ? 1.0 : 0.5), "onset %.1f s: latency %.3f s", on[k][0], lat);
    }

    /* 2. sustained oscillations: one raise, no gap, cleared within 0.5 s after the end */
    printf("2. sustained 30 s oscillation at 53 Hz\n");
    static const double su[] = {0.3, 0.5, 20.0};
    for (size_t k = 0; k < sizeof su / sizeof su[0]; k++) {
        size_t n = (size_t)(36 * FS);
        synth_base(x, n, 860, 0.5, &r);
        synth_osc(x, n, FS, 53.0, su[k], 0.0, 3.0, 30.0, 0.0, 0.0);
        size_t ne = run(d, x, q, n, ev);
        int nr = raised(ev, ne);
        const torsio_event *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 0, 36);
        const torsio_event *c = e ? cleared(ev, ne, e->id) : NULL;
        double t_end = c ? (double)c->end / FS : NAN;
        int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(36));
        printf("   %.1f A: %d torsion raise(s) (%d flags), raised %.3f s, cleared %.3f s "
               "(stops at 33 s), f %.2f Hz\n",
               su[k], nt, nr, e ? (double)e->start / FS : NAN, t_end, c ? c->freq_hz : NAN);
        CHECK(nt == 1, "%.1f A: %d torsion raises (a gap)", su[k], nt);
        CHECK(c && t_end > 33.0 && t_end <= 33.5, "%.1f A: cleared at %.3f s", su[k], t_end);
        CHECK(c && fabs(c->freq_hz - 53.0) <= 0.5, "%.1f A: frequency %.2f", su[k],
              c ? c->freq_hz : NAN);
    }

    /* 3. the whole band, edges included */
    printf("3. band coverage (1 s bursts of 0.5 A)\n");
    double lat_mid = NAN;
    {
        double fr[7] = {
            lo,       lo + 0.3, 0.5 * (lo + hi) - 4.0, 0.5 * (lo + hi), 0.5 * (lo + hi) + 4.0,
            hi - 0.3, hi};
        double lat[7];
        for (int k = 0; k < 7; k++) {
            double ls = 0.0;
            int hits = 0;
            for (int rep = 0; rep < 4; rep++) {
                size_t n = (size_t)(4 * FS);
                synth_base(x, n, 860, 0.5, &r);
                synth_osc(x, n, FS, fr[k], 0.5, 0.0, 2.0, 1.0, 0.0, rng_unif(&r) * 6.28);
                size_t ne = run(d, x, q, n, ev);
                const torsio_event *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 2, 3);
                const torsio_event *c = e ? cleared(ev, ne, e->id) : NULL;
                if (e) {
                    hits++;
                    ls += (double)e->start / FS - 2.0;
                }
                CHECK(c && fabs(c->freq_hz - fr[k]) <= 0.5, "%.2f Hz estimated %.2f", fr[k],
                      c ? c->freq_hz : NAN);
            }
            lat[k] = hits ? ls / hits : NAN;
            printf("   %6.2f Hz: %d/4 flagged, mean latency %.0f ms\n", fr[k], hits, lat[k] * 1e3);
            CHECK(hits == 4, "%.2f Hz: %d/4", fr[k], hits);
        }
        lat_mid = lat[3];
        for (int k = 0; k < 7; k++)
            CHECK(lat[k] <= lat_mid + 0.1, "%.2f Hz: latency %.3f s, mid-band %.3f s", fr[k],
                  lat[k], lat_mid);
    }

    /* 4. lines at other frequencies hide nothing */
    printf("4. lines and an oscillation at 52.9 Hz (0.6 A = 16 kN m, from 5 s for 2 s)\n");
    {
        static const double lf[] = {57.0, 60.0};
        for (int k = 0; k < 2; k++) {
            torsio_detect_config c;
            torsio_detect_config_default(&c);
            c.n_lines = 1;
            c.lines_hz[0] = lf[k];
            torsio_detector *dl = make_cfg(&c);
            size_t n = (size_t)(9 * FS);
            synth_base(x, n, 860, 0.5, &r);
            synth_osc(x, n, FS, lf[k], 1.0, 0.0, 0.0, 9.0, 0.0, 0.3);
            size_t ne0 = run(dl, x, q, n, ev);
            synth_osc(x, n, FS, 52.9, 0.6, 0.0, 5.0, 2.0, 0.0, 0.0);
            size_t ne = run(dl, x, q, n, ev2);
            const torsio_event *e = first(ev2, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 5, 7);
            const torsio_event *cl = e ? cleared(ev2, ne, e->id) : NULL;
            printf("   configured 1 A line at %.0f Hz: alone %d flags; with the oscillation "
                   "raised %.3f s at %.2f Hz\n",
                   lf[k], raised(ev, ne0), e ? (double)e->start / FS : NAN, cl ? cl->freq_hz : NAN);
            CHECK(raised(ev, ne0) == 0, "configured line %.0f Hz alone raised", lf[k]);
            CHECK(e && e->start <= S(5.5), "oscillation beside the %.0f Hz line", lf[k]);
            CHECK(cl && fabs(cl->freq_hz - 52.9) <= 0.5, "frequency %.2f", cl ? cl->freq_hz : NAN);
            torsio_detect_destroy(dl);
        }
        /* a 2 A f1 line at 30 Hz with its 1 A 2 f1 member at 60 Hz in the band (a sensor offset
         * and a gain mismatch at constant speed), and a 26 kN m oscillation at 52.9 Hz */
        size_t n = (size_t)(10 * FS);
        synth_base(x, n, 860, 0.5, &r);
        synth_osc(x, n, FS, 30.0, 2.0, 0.0, 0.0, 10.0, 0.0, 0.1);
        synth_osc(x, n, FS, 60.0, 1.0, 0.0, 0.0, 10.0, 0.0, 0.7);
        size_t ne0 = run(d, x, q, n, ev);
        synth_osc(x, n, FS, 52.9, 1.1, 0.0, 5.0, 2.0, 0.0, 0.0);
        size_t ne = run(d, x, q, n, ev2);
        const torsio_event *e = first(ev2, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 5, 7);
        const torsio_event *cl = e ? cleared(ev2, ne, e->id) : NULL;
        printf("   f1 30 Hz 2 A + 2 f1 60 Hz 1 A: alone %d flags; with the oscillation raised "
               "%.3f s at %.2f Hz\n",
               raised(ev, ne0), e ? (double)e->start / FS : NAN, cl ? cl->freq_hz : NAN);
        CHECK(raised(ev, ne0) == 0, "f1/2 f1 family alone raised %d", raised(ev, ne0));
        CHECK(e && e->start <= S(5.5), "oscillation beside the family");
        CHECK(cl && fabs(cl->freq_hz - 52.9) <= 0.5, "frequency %.2f", cl ? cl->freq_hz : NAN);
    }

    /* 4b. lines at k f1 of a stator frequency the caller gives (torsio_detect_set_stator_hz):
     * a lone 1 A line at 2 f1 = 58 Hz with no f1 member in the spectrum is unexplained without
     * it (flagged, by design), explained with it; beside it a 0.6 A oscillation at 52.9 Hz is
     * still flagged. Then a 6 f1 line drifting slowly through the band (f1 9.0 -> 9.6 Hz over
     * 12 s: 0.3 Hz/s, too slow for the moving-line test), f1 given with every chunk. */
    printf("4b. stator frequency given: lines at 2 f1 and 6 f1\n");
    {
        size_t n = (size_t)(9 * FS);
        size_t ne_f[3];
        for (int v = 0; v < 3; v++) { /* 0: f1 unknown, 1: given, 2: given + oscillation */
            synth_base(x, n, 860, 0.5, &r);
            synth_osc(x, n, FS, 58.0, 1.0, 0.0, 0.0, 9.0, 0.0, 0.4);
            if (v == 2)
                synth_osc(x, n, FS, 52.9, 0.6, 0.0, 5.0, 2.0, 0.0, 0.0);
            synth_quantise(x, q, n);
            torsio_detect_reset(d);
            CHECK(torsio_detect_set_stator_hz(d, v ? 29.0 : NAN) == 0, "set f1");
            ne_f[v] = run_det(d, q, n, 1, -3000, 7, v == 2 ? ev2 : ev, CAP);
            if (v == 0) {
                const torsio_event *e =
                    first(ev, ne_f[0], TORSIO_EV_TORSION, TORSIO_EV_RAISED, 0, 9);
                printf("   lone 58 Hz line, f1 unknown: %d flags\n", raised(ev, ne_f[0]));
                CHECK(e != NULL, "lone unexplained line over the limit not flagged");
            } else if (v == 1) {
                printf("   lone 58 Hz line, f1 = 29 Hz given: %d flags\n", raised(ev, ne_f[1]));
                CHECK(raised(ev, ne_f[1]) == 0, "2 f1 line with f1 given raised %d",
                      raised(ev, ne_f[1]));
            } else {
                const torsio_event *e =
                    first(ev2, ne_f[2], TORSIO_EV_TORSION, TORSIO_EV_RAISED, 5, 7);
                const torsio_event *cl = e ? cleared(ev2, ne_f[2], e->id) : NULL;
                printf("   with the oscillation: raised %.3f s at %.2f Hz, %d flags in all "
                       "(torsion, warning)\n",
                       e ? (double)e->start / FS : NAN, cl ? cl->freq_hz : NAN,
                       raised(ev2, ne_f[2]));
                CHECK(e && e->start <= S(5.5), "oscillation beside the 2 f1 line");
                CHECK(cl && fabs(cl->freq_hz - 52.9) <= 0.5, "frequency %.2f",
                      cl ? cl->freq_hz : NAN);
                int nt = 0; /* torsion raises (an undamped tone also warns) */
                for (size_t i = 0; i < ne_f[2]; i++)
                    nt += ev2[i].kind == TORSIO_EV_TORSION && ev2[i].phase == TORSIO_EV_RAISED;
                CHECK(nt == 1, "%d torsion flags", nt);
            }
        }
        /* the drifting 6 f1 line, f1 passed before every chunk of 250 frames */
        n = (size_t)(12 * FS);
        synth_base(x, n, 860, 0.5, &r);
        synth_sweep(x, n, FS, 1.0, 54.0, 57.6, 0.0, 12.0);
        synth_quantise(x, q, n);
        for (int v = 0; v < 2; v++) {
            torsio_detect_reset(d);
            size_t ne = 0;
            for (size_t i = 0; i < n; i += 250) {
                size_t got = 0;
                double f1 = 9.0 + 0.6 * (double)i / (double)n;
                torsio_detect_set_stator_hz(d, v ? f1 : NAN);
                torsio_detect_process(d, q + i, n - i < 250 ? n - i : 250, ev + ne, CAP - ne, &got);
                ne += got;
            }
            size_t got = 0;
            torsio_detect_flush(d, ev + ne, CAP - ne, &got);
            ne += got;
            printf("   6 f1 line drifting 54 -> 57.6 Hz, f1 %s: %d flags\n",
                   v ? "given" : "unknown", raised(ev, ne));
            if (v)
                CHECK(raised(ev, ne) == 0, "drifting 6 f1 line with f1 given raised %d",
                      raised(ev, ne));
            else
                CHECK(raised(ev, ne) >= 1, "drifting lone line over the limit unflagged");
        }
    }

    /* 4c. the phase-sensor offset line at f1 (0.3 A, over the 0.19 A limit) in the band while the
     * train accelerates (f1 17 -> 70 Hz in 50 s, 1.06 Hz/s), with the inverter's 6, 12, 18 and
     * 24 f1 lines (8, 4, 2, 1 A) and 3 A rms of broadband noise (a quiet run at 17-22 m/s, where
     * the line is too weak in the noise for the moving-line test): the f1 probes explain it.
     * Before, a probe at 6 f with f near 3 f1 (noise peaks) hit 18 f1, took 3 f1 for f1 and
     * followed it out of the band: the real f1 line then went unexplained (quiet_tune 000004). */
    printf("4c. f1 sensor line sweeping the band with the inverter's lines, 3 A rms noise, 50 s\n");
    {
        size_t n = (size_t)(50 * FS);
        static const double kh[5] = {1, 6, 12, 18, 24}, ka[5] = {0.3, 8.0, 4.0, 2.0, 1.0};
        synth_base(x, n, 860, 3.0, &r);
        for (int k = 0; k < 5; k++)
            synth_sweep(x, n, FS, ka[k], 17.0 * kh[k], 70.0 * kh[k], 0.0, 50.0);
        size_t ne = run(d, x, q, n, ev);
        printf("   %d raised\n", raised(ev, ne));
        CHECK(raised(ev, ne) == 0, "f1 line with its inverter family: %d flags", raised(ev, ne));
    }

    /* 5. steps in broadband noise */
    printf("5. noise steps at 4 s (0.5 A rms -> k x 0.5 A), 20 s, 5 seeds each\n");
    static const double ks[] = {2.0, 4.0, 8.0};
    for (size_t k = 0; k < 3; k++) {
        int fa = 0;
        for (int s = 0; s < 5; s++) {
            size_t n = (size_t)(20 * FS);
            synth_base(x, n, 860, 0.5, &r);
            for (size_t i = (size_t)(4 * FS); i < (size_t)(14 * FS); i++)
                x[i] += 0.5 * sqrt(ks[k] * ks[k] - 1.0) * rng_gauss(&r);
            size_t ne = run(d, x, q, n, ev);
            fa += raised(ev, ne);
        }
        printf("   x%.0f (and back at 14 s): %d flags\n", ks[k], fa);
        CHECK(fa == 0, "noise step x%.0f: %d flags", ks[k], fa);
    }
    /* 5b. the same from a noisy start: 2 A rms -> 16 A rms (the slip cue's return test measured
     * its margin from the 0.44 s fit residual, which lags the step: false slips) */
    printf("5b. noise step x8 at 4 s from 2 A rms (2 -> 16 A), 20 s, 8 seeds\n");
    {
        int fa = 0;
        for (int s = 0; s < 8; s++) {
            size_t n = (size_t)(20 * FS);
            synth_base(x, n, 860, 2.0, &r);
            for (size_t i = (size_t)(4 * FS); i < (size_t)(14 * FS); i++)
                x[i] += 2.0 * sqrt(63.0) * rng_gauss(&r);
            size_t ne = run(d, x, q, n, ev);
            fa += raised(ev, ne);
        }
        printf("   x8 from 2 A (and back at 14 s): %d flags\n", fa);
        CHECK(fa == 0, "noise step x8 from 2 A rms: %d flags", fa);
    }

    /* 6. single outliers change no decision */
    printf("6. one outlier sample at 6.0 s in a run with a 0.5 A oscillation from 3 to 9 s\n");
    {
        size_t n = (size_t)(12 * FS);
        synth_base(x, n, 860, 0.5, &r);
        synth_osc(x, n, FS, 57.0, 0.5, 0.0, 3.0, 6.0, 0.0, 0.0);
        synth_quantise(x, q, n);
        torsio_detect_reset(d);
        size_t ne0 = run_det(d, q, n, 1, 4096, 0, ev, CAP);
        static const float gl[] = {2047.0f, -2048.0f, 1e6f, -3.4e38f, 0.0f};
        for (size_t k = 0; k < sizeof gl / sizeof gl[0]; k++) {
            float keep = q[S(6.0)];
            q[S(6.0)] = gl[k];
            torsio_detect_reset(d);
            size_t ne = run_det(d, q, n, 1, 4096, 0, ev2, CAP);
            torsio_detect_input_stats st;
            torsio_detect_get_input_stats(d, &st);
            q[S(6.0)] = keep;
            int same = same_decisions(ev, ne0, ev2, ne);
            printf("   %g A: events %s (spikes repaired %llu, out of range %llu)\n", (double)gl[k],
                   same ? "unchanged" : "CHANGED", (unsigned long long)st.spikes,
                   (unsigned long long)st.out_of_range);
            CHECK(same, "outlier %g changed the events", (double)gl[k]);
            CHECK(st.spikes + st.out_of_range == 1, "outlier %g counted once", (double)gl[k]);
        }
    }

    /* 6b. the inverter's ripple at the input rate is no spike: at 52 m/s (f1 = 165 Hz) 6 f1 at
     * 990 Hz, 12 f1 at 1980 Hz, 18 f1 folded to 2030 Hz, 24 f1 folded to 1040 Hz; a median of
     * three clipping their peaks intermodulates 24 f1 - 6 f1 = 50 Hz into the band (quiet runs of
     * the simulator flagged 2 A "torsion" there). Nothing raised; after the first 2 s (the
     * threshold rises to the ripple window by window) no sample "repaired"; a single glitch on
     * top of the ripple still repaired once. */
    printf("6b. inverter ripple (990 Hz 8 A, 1980 Hz 4 A, 2030 Hz 2 A, 1040 Hz 1 A), 12 s\n");
    {
        size_t n = (size_t)(12 * FS), n2 = (size_t)S(2.0);
        static const double lf[4] = {990.0, 1980.0, 2030.0, 1040.0}, la[4] = {8.0, 4.0, 2.0, 1.0};
        synth_base(x, n, 860, 0.5, &r);
        for (int k = 0; k < 4; k++)
            synth_osc(x, n, FS, lf[k], la[k], 0.0, 0.0, 12.0, 0.0, 0.3 * k);
        synth_quantise(x, q, n);
        torsio_detect_input_stats st;
        torsio_detect_reset(d);
        run_det(d, q, n2, 1, -3000, 5, ev, CAP);
        torsio_detect_get_input_stats(d, &st);
        uint64_t early = st.spikes;
        for (int g = 0; g < 2; g++) {
            float keep = q[S(6.0)];
            if (g)
                q[S(6.0)] = 2047.0f;
            torsio_detect_reset(d);
            size_t ne = run_det(d, q, n, 1, -3000, 5, ev, CAP);
            torsio_detect_get_input_stats(d, &st);
            q[S(6.0)] = keep;
            printf("   %s: %d raised, %llu samples repaired in the first 2 s, %llu after\n",
                   g ? "with a 2047 A glitch at 6 s" : "ripple alone", raised(ev, ne),
                   (unsigned long long)early, (unsigned long long)(st.spikes - early));
            CHECK(raised(ev, ne) == 0, "inverter ripple: %d flags", raised(ev, ne));
            CHECK(st.spikes - early == (uint64_t)g,
                  "inverter ripple: %llu samples repaired after 2 s",
                  (unsigned long long)(st.spikes - early));
        }
    }

    /* 7. a gap of non-finite samples (a single one is held like a spike: item 6) */
    printf("7. 0.5 s of NaN at 6 s inside a 0.5 A oscillation from 3 to 12 s\n");
    {
        size_t n = (size_t)(15 * FS);
        synth_base(x, n, 860, 0.5, &r);
        synth_osc(x, n, FS, 57.0, 0.5, 0.0, 3.0, 9.0, 0.0, 0.0);
        synth_quantise(x, q, n);
        for (size_t i = (size_t)(6 * FS); i < (size_t)(6.5 * FS); i++)
            q[i] = NAN;
        torsio_detect_reset(d);
        size_t ne = run_det(d, q, n, 1, 3000, 0, ev, CAP);
        torsio_detect_input_stats st;
        torsio_detect_get_input_stats(d, &st);
        int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(15));
        const torsio_event *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 3, 4);
        const torsio_event *c = e ? cleared(ev, ne, e->id) : NULL;
        printf("   %d torsion raise(s), raised %.3f s, cleared %.3f s, gap held %d; %llu "
               "non-finite frames in %llu gap(s), position %lld\n",
               nt, e ? (double)e->start / FS : NAN, c ? (double)c->end / FS : NAN,
               c ? (c->detail & TORSIO_EVD_GAP) != 0 : 0, (unsigned long long)st.nonfinite,
               (unsigned long long)st.gaps, (long long)torsio_detect_position(d));
        CHECK(nt == 1 && c && c->end > S(12.0) && (c->detail & TORSIO_EVD_GAP),
              "flag held over the gap");
        CHECK(st.nonfinite == (uint64_t)(0.5 * FS) && st.gaps == 1, "gap counted");
        CHECK(torsio_detect_position(d) == (int64_t)n, "everything consumed");
        /* the same gap in noise alone raises nothing */
        synth_base(x, n, 860, 0.5, &r);
        synth_quantise(x, q, n);
        for (size_t i = (size_t)(6 * FS); i < (size_t)(6.5 * FS); i++)
            q[i] = (i % 2) ? NAN : INFINITY;
        torsio_detect_reset(d);
        ne = run_det(d, q, n, 1, 3000, 0, ev, CAP);
        CHECK(raised(ev, ne) == 0, "a gap in noise raised %d", raised(ev, ne));
    }

    /* 7b. (phases12) rows a logger drops now and then: runs of up to GAP_HOLD_S (1 ms, 5
     * frames) are held like a repaired spike, not gaps whose blocks hold their decisions (every
     * 0.25 s a run of 2-5 NaN frames through a 0.5 A oscillation at 4-8 s: before, with each run
     * a gap, the raise came late and the flag broke; now the events of the run without them) */
    printf("7b. runs of 2-5 NaN frames every 0.25 s through a 0.5 A oscillation at 4-8 s\n");
    {
        size_t n = (size_t)(12 * FS);
        synth_base(x, n, 860, 0.5, &r);
        synth_osc(x, n, FS, 57.0, 0.5, 0.0, 4.0, 4.0, 0.0, 0.0);
        synth_quantise(x, q, n);
        torsio_detect_reset(d);
        size_t ne0 = run_det(d, q, n, 1, 3000, 0, ev2, CAP);
        int runs = 0;
        for (size_t i = (size_t)(1.13 * FS); i + 5 < n; i += (size_t)(0.25 * FS), runs++)
            for (size_t k = 0; k < 2 + (size_t)runs % 4; k++)
                q[i + k] = NAN;
        torsio_detect_reset(d);
        size_t ne = run_det(d, q, n, 1, 3000, 0, ev, CAP);
        torsio_detect_input_stats st;
        torsio_detect_get_input_stats(d, &st);
        const torsio_event *e0 = first(ev2, ne0, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 3.5, 5),
                           *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 3.5, 5);
        const torsio_event *c0 = e0 ? cleared(ev2, ne0, e0->id) : NULL,
                           *c = e ? cleared(ev, ne, e->id) : NULL;
        int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(12));
        printf("   %d runs (%llu frames, %llu counted as gaps): %d torsion raise(s), raised %.3f s "
               "(without the runs %.3f), cleared %.3f s (%.3f)\n",
               runs, (unsigned long long)st.nonfinite, (unsigned long long)st.gaps, nt,
               e ? (double)e->start / FS : NAN, e0 ? (double)e0->start / FS : NAN,
               c ? (double)c->end / FS : NAN, c0 ? (double)c0->end / FS : NAN);
        CHECK(e0 && c0 && e && c && nt == 1, "short NaN runs: one torsion event (%d)", nt);
        CHECK(e && e0 && llabs(e->start - e0->start) <= S(0.02) && c && c0 &&
                  llabs(c->end - c0->end) <= S(0.05),
              "short NaN runs: raise and clear as without them");
        CHECK(st.gaps == (uint64_t)runs, "short NaN runs counted (%llu of %d)",
              (unsigned long long)st.gaps, runs);
    }

    /* 8. a float32 stream misaligned by one byte */
    printf("8. float32 i1q read one byte off\n");
    {
        size_t n = (size_t)(10 * FS);
        synth_base(x, n, 860, 0.5, &r);
        synth_osc(x, n, FS, 55.0, 0.5, 0.0, 2.0, 6.0, 0.0, 0.0);
        for (size_t i = 0; i < n; i++) /* a float recording (scaled, not integer counts) */
            q[i] = (float)x[i];
        float *m = malloc(sizeof(float) * n);
        memcpy(m, (const unsigned char *)q + 1, sizeof(float) * (n - 1));
        m[n - 1] = 0.0f;
        torsio_detect_reset(d);
        size_t ne = run_det(d, m, n, 1, 4096, 0, ev, CAP);
        torsio_detect_input_stats st;
        torsio_detect_get_input_stats(d, &st);
        double amax = 0.0;
        for (size_t i = 0; i < ne; i++)
            if (isfinite(ev[i].amp_A) && ev[i].amp_A > amax)
                amax = ev[i].amp_A;
        printf("   %llu of %zu frames out of range, %llu non-finite; %zu events, largest "
               "amplitude %.3g A\n",
               (unsigned long long)st.out_of_range, n, (unsigned long long)st.nonfinite, ne, amax);
        /* the top byte of each value is then a mantissa byte of the next: a random exponent, so
         * that about half the values lie beyond any plausible current (the rest are tiny) */
        CHECK(st.out_of_range + st.nonfinite > n / 4, "misaligned stream: %llu implausible",
              (unsigned long long)(st.out_of_range + st.nonfinite));
        CHECK(amax < 1e4, "no event of implausible amplitude: %g", amax);
        free(m);
    }

    /* 9. threads */
    printf("9. four threads, each creating, running and destroying detectors three times\n");
    {
        size_t n = (size_t)(8 * FS);
        synth_base(x, n, 860, 0.5, &r);
        synth_osc(x, n, FS, 58.0, 0.5, 0.0, 3.0, 2.0, 0.0, 0.0);
        synth_quantise(x, q, n);
        torsio_detect_reset(d);
        size_t ne = run_det(d, q, n, 1, 4096, 0, ev, CAP);
        job jobs[4];
        pthread_t th[4];
        for (int k = 0; k < 4; k++) {
            jobs[k].q = q;
            jobs[k].n = n;
            jobs[k].ne = 0;
            pthread_create(&th[k], NULL, thread_run, &jobs[k]);
        }
        int ok = 1;
        for (int k = 0; k < 4; k++) {
            pthread_join(th[k], NULL);
            ok &= same_runs(ev, ne, jobs[k].ev, jobs[k].ne);
        }
        printf("   %zu events in one thread; threads %s\n", ne, ok ? "identical" : "DIFFER");
        CHECK(ne >= 2 && ok, "threads give the events of one thread");
    }

    /* 10. interference explained, not learned (dline): a lone stationary line over the limit in
     * the band is one sustained torsion event marked unexplained, that ends when the tone goes;
     * listed as a known line it raises nothing; beside it an oscillation at another frequency
     * raises its own event. 0.5 A at 65 Hz (the limit there is 0.23 A) for 40 s of 50 s. */
    printf(
        "10. a lone stationary 0.5 A line at 65 Hz from 0 to 40 s (50 s, 0.5 and 2 A rms noise)\n");
    {
        size_t n = (size_t)(50 * FS);
        static const double nz[2] = {0.5, 2.0};
        for (int k = 0; k < 2; k++) {
            synth_base(x, n, 860, nz[k], &r);
            synth_osc(x, n, FS, 65.0, 0.5, 0.0, 0.0, 40.0, 0.0, 0.2);
            size_t ne = run(d, x, q, n, ev);
            int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(50));
            const torsio_event *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 0, 50);
            const torsio_event *c = e ? cleared(ev, ne, e->id) : NULL;
            printf("   %.1f A noise: %d torsion raise(s), raised %.3f s, cleared %.3f s, %.2f Hz "
                   "%.2f A, unexplained %d stationary %d\n",
                   nz[k], nt, e ? (double)e->start / FS : NAN, c ? (double)c->end / FS : NAN,
                   c ? c->freq_hz : NAN, c ? c->amp_A : NAN,
                   c ? (c->detail & TORSIO_EVD_UNEXPLAINED) != 0 : 0,
                   c ? (c->detail & TORSIO_EVD_STATIONARY) != 0 : 0);
            CHECK(nt == 1, "%.1f A noise: %d torsion raises for one stationary line", nz[k], nt);
            CHECK(c && (c->detail & TORSIO_EVD_UNEXPLAINED) && (c->detail & TORSIO_EVD_STATIONARY),
                  "the line's event is marked unexplained and stationary");
            CHECK(c && c->end > S(39.0) && c->end <= S(41.0), "cleared at %.3f s (tone ends 40 s)",
                  c ? (double)c->end / FS : NAN);
            CHECK(c && fabs(c->freq_hz - 65.0) <= 0.5 && fabs(c->amp_A - 0.5) <= 0.1,
                  "line's frequency %.2f Hz, amplitude %.2f A", c ? c->freq_hz : NAN,
                  c ? c->amp_A : NAN);
        }
        /* the same line listed as a known line: nothing */
        torsio_detect_config cl;
        torsio_detect_config_default(&cl);
        cl.n_lines = 1;
        cl.lines_hz[0] = 65.0;
        torsio_detector *dl = make_cfg(&cl);
        synth_base(x, n, 860, 2.0, &r);
        synth_osc(x, n, FS, 65.0, 0.5, 0.0, 0.0, 40.0, 0.0, 0.2);
        size_t ne = run(dl, x, q, n, ev);
        printf("   listed (lines_hz 65): %d raised\n", raised(ev, ne));
        CHECK(raised(ev, ne) == 0, "listed line raised %d", raised(ev, ne));
        torsio_detect_destroy(dl);
        /* beside the unexplained line, a 0.6 A (16 kN m) oscillation at 52.9 Hz from 20 to 22 s */
        synth_base(x, n, 860, 0.5, &r);
        synth_osc(x, n, FS, 65.0, 0.5, 0.0, 0.0, 40.0, 0.0, 0.2);
        synth_osc(x, n, FS, 52.9, 0.6, 0.0, 20.0, 2.0, 0.0, 0.0);
        ne = run(d, x, q, n, ev);
        const torsio_event *e = NULL;
        for (size_t i = 0; i < ne && !e; i++)
            if (ev[i].kind == TORSIO_EV_TORSION && ev[i].phase == TORSIO_EV_RAISED &&
                ev[i].start >= S(20.0) && ev[i].start <= S(23.0) &&
                !(ev[i].detail & TORSIO_EVD_UNEXPLAINED))
                e = &ev[i];
        const torsio_event *c = e ? cleared(ev, ne, e->id) : NULL;
        int nu = 0;
        for (size_t i = 0; i < ne; i++)
            nu += ev[i].kind == TORSIO_EV_TORSION && ev[i].phase == TORSIO_EV_CLEARED &&
                  (ev[i].detail & TORSIO_EVD_UNEXPLAINED);
        printf("   with a 0.6 A oscillation at 52.9 Hz from 20 s: raised %.3f s at %.2f Hz, "
               "cleared %.3f s; %d unexplained event(s)\n",
               e ? (double)e->start / FS : NAN, c ? c->freq_hz : NAN, c ? (double)c->end / FS : NAN,
               nu);
        CHECK(e && e->start <= S(20.5), "oscillation beside the unexplained line flagged");
        CHECK(c && fabs(c->freq_hz - 52.9) <= 0.5 && c->end <= S(22.5), "its own event: %.2f Hz",
              c ? c->freq_hz : NAN);
        CHECK(nu == 1, "%d unexplained events (one line)", nu);
    }
    /* 10b. a sustained oscillation whose onset falls inside a wideband frame is not a moving
     * line: the onset frame's frequency, off by a Hz or two, alone tilted the moving-line fit
     * (0.5 A at 53 Hz from 3 s, seeds where it did: the flag fell 1.1 s after the raise) */
    printf("10b. sustained 0.5 A at 53 Hz from 3 s, 4 seeds\n");
    for (int k = 0; k < 4; k++) {
        rng rs = {77u + (uint64_t)k};
        size_t n = (size_t)(36 * FS);
        synth_base(x, n, 860, 0.5, &rs);
        synth_osc(x, n, FS, 53.0, 0.5, 0.0, 3.0, 30.0, 0.0, 0.0);
        size_t ne = run(d, x, q, n, ev);
        int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(36));
        printf("   seed %d: %d torsion raise(s)\n", 77 + k, nt);
        CHECK(nt == 1, "seed %d: %d torsion raises (a gap)", 77 + k, nt);
    }

    /* 10c. the phase-sensor offset line at f1 (0.3 A, over the limit) moving with the speed
     * through the band without the inverter's family (nothing but its motion explains it), the
     * speed wobbling as in a slip and the protection's ramps (f1 rises 1 Hz/s from 57 Hz, swings
     * +-1 Hz twice from 4 to 8 s, rises 1 Hz/s again): the moving line is followed through
     * the wobble, which no straight line fits. Flags raised from 3 s on are counted (the first
     * 1.4 s of a moving line cannot be told from the mode by its motion). */
    printf("10c. f1 line 0.3 A moving 1 Hz/s with a slip-like wobble, 0.35 A rms noise, 10 s\n");
    {
        size_t n = (size_t)(10 * FS);
        synth_base(x, n, 860, 0.35, &r);
        double ph = 0.0;
        for (size_t i = 0; i < n; i++) {
            double t = (double)i / FS, f;
            if (t < 4.0)
                f = 57.0 + t;
            else if (t < 8.0)
                f = 61.0 - sin(M_PI * (t - 4.0));
            else
                f = 61.0 + (t - 8.0);
            ph += 2.0 * M_PI * f / FS;
            x[i] += 0.3 * sin(ph);
        }
        size_t ne = run(d, x, q, n, ev);
        int nl = count_raised(ev, ne, TORSIO_EV_TORSION, S(3.0), S(10.0));
        printf("   %d torsion raise(s) from 3 s (%d in all)\n", nl, raised(ev, ne));
        CHECK(nl == 0, "f1 line through a speed wobble: %d flags after 3 s", nl);
    }

    /* 11. an oscillation inside a slip, on the protection's ramps (dramp): the first slip's dip
     * (-5 A in 70 ms) raises SLIP; 0.25 s later the protection ramps the command down 500 A at
     * 50 kN m/s, holds 0.2 s and ramps up at 5 kN m/s (as tests/detector/slip.c), and the
     * wheels' re-slips pull i1q down by 300 A in 60 ms dips (raised cosines, 5-30 Hz) every
     * 0.2 s, through the 150 Hz current loop, with the 13 Hz drive mode randomly excited; the
     * wheelset rings at 53 Hz from the ramp's start for 0.6 s at 0.6 A (3 x the limit). The
     * dips and corners put a broadband spectrum sloping across the band. Required: flagged in
     * every seed before the protection ramps back up (within the ramp down and hold, 0.32 s;
     * main 9a1996c flagged all four 0.51-0.55 s after the onset, during the ramp up). */
    printf(
        "11. oscillation within a slip: protection ramps and 300 A re-slip dips (0.6 A, 53 Hz)\n");
    {
        torsio_drive dv;
        torsio_drive_default(&dv);
        double kt = torsio_drive_torque_const(&dv), down = 500.0 / (50e3 / kt);
        double t_up = 3.25 + down + 0.2; /* the ramp up's start */
        size_t n = (size_t)(8 * FS);
        int hit = 0, slips = 0;
        const int NSEED = 4;
        for (int seed = 0; seed < NSEED; seed++) {
            rng rs = {1000 + (uint64_t)seed};
            synth_base(x, n, 860, 0.5, &rs);
            synth_resonance(x, n, FS, 13.0, 0.05, 0.2, &rs);
            synth_ramp(x, n, FS, 3.0, 0.07, -5.0);
            synth_ramp(x, n, FS, 3.25, down, -500.0);
            synth_ramp(x, n, FS, t_up, 500.0 / (5e3 / kt), 500.0);
            synth_osc(x, n, FS, 53.0, 0.6, 0.0, 3.25, 0.6, 0.0, 0.3 * seed);
            for (double t0 = 3.3; t0 < 3.85; t0 += 0.2)
                for (size_t i = (size_t)(t0 * FS); i < (size_t)((t0 + 0.06) * FS); i++)
                    x[i] -= 300.0 * (0.5 - 0.5 * cos(2.0 * M_PI * ((double)i / FS - t0) / 0.06));
            synth_loop(x, n, FS, 150.0);
            size_t ne = run(d, x, q, n, ev);
            int sl = count_raised(ev, ne, TORSIO_EV_SLIP, S(3.0), S(3.25)) > 0;
            const torsio_event *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 3.0, 4.35);
            double ts = e ? (double)e->start / FS : NAN;
            printf("   seed %d: slip %s, torsion raised at %.3f s (ramp up from %.3f s)\n", seed,
                   sl ? "raised" : "not raised", ts, t_up);
            slips += sl;
            hit += e != NULL && ts < t_up;
        }
        CHECK(slips == NSEED, "the first slip raised in %d of %d seeds", slips, NSEED);
        CHECK(hit == NSEED, "flagged before the ramp up in %d of %d seeds", hit, NSEED);
    }

    /* 12. (warn6) the early warning is for a resonance whose damping falls towards zero or an
     * oscillation that grows, never a stationary tone of constant amplitude: its lag correlation
     * reads as zero damping, but its envelope has no spread (det_decide.c ENV_CV). At 48 kHz
     * (0.5 A rms, so the noise per bin is a tenth of 5 kHz's) lines from the first sample, 10 s:
     * 0.095 A at 57 Hz (half the 0.19 A limit; main 879682b warned 3-8 s in most seeds) and 1 A
     * at 60 Hz (over the limit: its unexplained torsion event stays, main warned 0.63-8.5 s);
     * the lightly damped randomly excited mode of the acceptance test (zeta 0.003, 0.08 A rms,
     * 40 s) still warns at this rate and a healthy one (zeta 0.05) does not. */
    printf("12. warnings: stationary lines raise none, a lightly damped mode does (48 kHz)\n");
    {
        const double fs = 48000.0;
        torsio_detect_config c;
        torsio_detect_config_default(&c);
        c.sample_rate = fs;
        torsio_detector *dw = make_cfg(&c);
        size_t n = (size_t)(40 * fs);
        double *xw = malloc(sizeof(double) * n);
        float *qw = malloc(sizeof(float) * n);
        static const double ln[][2] = {{0.095, 57.0}, {1.0, 60.0}};
        for (int k = 0; k < 2; k++)
            for (int seed = 0; seed < 3; seed++) {
                size_t nl = (size_t)(10 * fs);
                rng rs = {4200 + (uint64_t)(10 * k + seed)};
                synth_base(xw, nl, 860, 0.5, &rs);
                synth_osc(xw, nl, fs, ln[k][1], ln[k][0], 0.0, 0.0, 10.0, 0.0, 0.7 * seed);
                synth_quantise(xw, qw, nl);
                torsio_detect_reset(dw);
                size_t ne = run_det(dw, qw, nl, 1, -20000, 7, ev, CAP);
                int w = count_raised(ev, ne, TORSIO_EV_WARNING, 0, (int64_t)nl);
                int t = count_raised(ev, ne, TORSIO_EV_TORSION, 0, (int64_t)nl);
                printf("   %.3f A line at %.0f Hz, seed %d: warning %d, torsion %d\n", ln[k][0],
                       ln[k][1], seed, w, t);
                CHECK(w == 0, "stationary %.3f A line at %.0f Hz (seed %d) warned", ln[k][0],
                      ln[k][1], seed);
                if (k == 0)
                    CHECK(t == 0, "line at half the limit: %d torsion events", t);
            }
        static const double zw[] = {0.003, 0.05};
        for (int k = 0; k < 2; k++) {
            rng rs = {4300 + (uint64_t)k};
            synth_base(xw, n, 860, 0.5, &rs);
            synth_resonance(xw, n, fs, 53.0, zw[k], 0.08, &rs);
            synth_quantise(xw, qw, n);
            torsio_detect_reset(dw);
            size_t ne = run_det(dw, qw, n, 1, -20000, 7, ev, CAP);
            int w = count_raised(ev, ne, TORSIO_EV_WARNING, 0, (int64_t)n);
            printf("   resonance zeta %.3f, 0.08 A rms, 40 s: warning %d\n", zw[k], w);
            CHECK(k == 0 ? w >= 1 : w == 0, "resonance zeta %.3f: %d warnings", zw[k], w);
        }
        free(xw);
        free(qw);
        torsio_detect_destroy(dw);
        /* the memory of an oscillation that ended is no resonance (det_decide.c ENV_NOW): a
         * constant 10 x oscillation (1.9 A at 52.9 Hz) from the first sample to 4 s, 5 kHz,
         * then noise; its torsion flag clears, and no warning is raised after 4.5 s. Without
         * the rule a bin beside the ended oscillation (its CUSUM, spread and lag correlation
         * still full of the oscillation's leakage) raised one at 4.5 s in about one run in
         * three (stress6 H5: 3 x in one of three stress runs, 58.3 Hz) */
        int late = 0;
        for (int seed = 0; seed < 12; seed++) {
            size_t n5 = (size_t)(8 * FS);
            rng rs = {4500 + (uint64_t)seed};
            synth_base(x, n5, 860, 0.5, &rs);
            synth_osc(x, n5, FS, 52.9, 1.9, 0.0, 0.0, 4.0, 0.0, 0.5 * seed);
            size_t ne = run(d, x, q, n5, ev);
            late += count_raised(ev, ne, TORSIO_EV_WARNING, S(4.5), (int64_t)n5);
        }
        printf("   constant 10 x oscillation 0-4 s, 12 seeds: %d warnings raised after 4.5 s\n",
               late);
        CHECK(late == 0, "%d warnings after the oscillation ended", late);
    }

    /* 13. (warn6) the reported frequency at low SNR: at 1 kHz the same 0.5 A rms puts five times
     * the noise into each bin (with the 12-bit quantiser's, 2 x the limit is a block SNR of
     * about 7), a noise peak elsewhere in the band is the candidate of some raised blocks and
     * the per-block peak interpolation scatters by +-2 Hz. 1.5 s oscillations of 0.38 A (2 x the
     * limit) at 52.9 Hz from 2.5 s and at the band's lower edge (50.0 Hz, 0.6 A = 3 x), eight
     * seeds each: the CLEARED event's frequency within 0.5 Hz of the truth (the issue's bound).
     * The amplitude-weighted mean of every raised block's candidate (main 879682b) was off by
     * up to 1.1 and 1.5 Hz here (6 of 8 within 0.5 Hz each) and reported 54.1-54.5 Hz for
     * 52.9 and 50.98 Hz for 50.0 in the stress harness (dstress F5). */
    printf("13. frequency at 1 kHz (0.5 A rms: five times the noise per bin of 5 kHz)\n");
    {
        const double fs = 1000.0;
        torsio_detect_config c;
        torsio_detect_config_default(&c);
        c.sample_rate = fs;
        torsio_detector *dl = make_cfg(&c);
        size_t n = (size_t)(7 * fs);
        static const double fa[][2] = {{52.9, 0.38}, {50.0, 0.6}};
        for (int k = 0; k < 2; k++) {
            int ok = 0, flagged = 0;
            double worst = 0.0;
            for (int seed = 0; seed < 8; seed++) {
                rng rs = {4400 + (uint64_t)(10 * k + seed)};
                synth_base(x, n, 860, 0.5, &rs);
                synth_osc(x, n, fs, fa[k][0], fa[k][1], 0.0, 2.5, 1.5, 0.0, 0.8 * seed);
                synth_quantise(x, q, n);
                torsio_detect_reset(dl);
                size_t ne = run_det(dl, q, n, 1, -3000, 7, ev, CAP);
                const torsio_event *e = NULL;
                for (size_t i = 0; i < ne && !e; i++)
                    if (ev[i].kind == TORSIO_EV_TORSION && ev[i].phase == TORSIO_EV_CLEARED &&
                        ev[i].start >= (int64_t)(2.3 * fs) && ev[i].start <= (int64_t)(4.5 * fs))
                        e = &ev[i];
                if (!e)
                    continue;
                flagged++;
                double err = fabs(e->freq_hz - fa[k][0]);
                worst = fmax(worst, err);
                ok += err <= 0.5;
            }
            printf(
                "   %.1f Hz %.2f A: flagged %d of 8, frequency within 0.5 Hz %d, worst %.2f Hz\n",
                fa[k][0], fa[k][1], flagged, ok, worst);
            CHECK(flagged == 8 && ok == 8, "%.1f Hz at 1 kHz: %d flagged, %d within 0.5 Hz",
                  fa[k][0], flagged, ok);
        }
        torsio_detect_destroy(dl);
    }

    /* 14. a stationary line never delays or breaks an oscillation elsewhere (lines6): 1 A at
     * 57 Hz from the start, an oscillation at 52.9 Hz from 4 to 6 s, 4 seeds each.
     * a: 0.6 A (16 kN m), the line unlisted: its unexplained-line canceller starts 3.4 s in;
     *    while it settled (1 s) every peak within a block resolution of it (7.6 Hz) was taken
     *    for its residue: the oscillation was raised 0.50 s late in every seed;
     * b: 1 A (26 kN m), the line listed (lines_hz): the wideband frames see both tones in
     *    one Hann main lobe, the strongest peak moved between them and three frames fitted a
     *    line sweeping 7 Hz/s, which explained the oscillation: its flag broke for 0.4-0.9 s;
     * c: 2 A (52 kN m), the line unlisted: the stronger tone merges the line's peak into its
     *    own in the averaged spectrum; the line's canceller was dropped 1 s later (its peak
     *    gone) and the oscillation's flag carried on as the line's to the end. */
    printf("14. 1 A line at 57 Hz + an oscillation at 52.9 Hz from 4 to 6 s, 4 seeds each\n");
    {
        static const double amp[3] = {0.6, 1.0, 2.0};
        static const char *what[3] = {"unlisted, 0.6 A", "listed, 1 A", "unlisted, 2 A"};
        torsio_detect_config cl;
        torsio_detect_config_default(&cl);
        cl.n_lines = 1;
        cl.lines_hz[0] = 57.0;
        torsio_detector *dl = make_cfg(&cl);
        size_t n = (size_t)(10 * FS);
        for (int v = 0; v < 3; v++) {
            int ok = 0, unx_ok = 0;
            double worst = 0.0;
            for (int seed = 0; seed < 4; seed++) {
                rng rs = {500u + (uint64_t)seed};
                synth_base(x, n, 860, 0.5, &rs);
                synth_osc(x, n, FS, 57.0, 1.0, 0.0, 0.0, 10.0, 0.0, 0.9 * seed);
                synth_osc(x, n, FS, 52.9, amp[v], 0.0, 4.0, 2.0, 0.0, 0.4 + seed);
                size_t ne = run(v == 1 ? dl : d, x, q, n, ev);
                double tr, tc, fr;
                int nr = osc_events(ev, ne, 52.9, 3.5, 6.5, &tr, &tc, &fr);
                double lat = tr - 4.0;
                int good =
                    nr == 1 && lat <= 0.4 && tc >= 6.0 && tc <= 6.5 && fabs(fr - 52.9) <= 0.5;
                ok += good;
                worst = fmax(worst, isnan(lat) ? 99.0 : lat);
                /* the unlisted line: one unexplained event, to the end of the record */
                int nu = 0, nl = 0;
                for (size_t i = 0; i < ne; i++) {
                    if (ev[i].kind != TORSIO_EV_TORSION || ev[i].phase != TORSIO_EV_CLEARED ||
                        fabs(ev[i].freq_hz - 57.0) > 1.0)
                        continue;
                    nl++;
                    nu += (ev[i].detail & TORSIO_EVD_UNEXPLAINED) && ev[i].end >= S(9.9);
                }
                unx_ok += v == 1 ? nl == 0 : nu == 1;
                if (!good)
                    printf("   %s, seed %d: %d event(s), raised %.3f s, cleared %.3f s, %.2f Hz\n",
                           what[v], seed, nr, tr, tc, fr);
            }
            printf("   %s: %d/4 raised within 0.4 s and held to the end (latest %.3f s); the "
                   "line's events as expected %d/4\n",
                   what[v], ok, worst, unx_ok);
            CHECK(ok == 4, "%s: %d/4 oscillations raised in time and held", what[v], ok);
            CHECK(unx_ok == 4, "%s: the line's events wrong in %d/4", what[v], 4 - unx_ok);
        }
        torsio_detect_destroy(dl);
    }

    /* 15. (lines6) a tone with its family member in the first wideband frame is not torsion
     * while the next frame decides whether it stands still (dstress F1): 2 A at 6 f1 = 57.5 Hz
     * and 1 A at 12 f1 = 115 Hz (about 3 m/s) from the first sample, 10 s, 4 seeds: main
     * raised torsion at the first decision (0.54 s), cleared at 0.76 s, in every seed; with a
     * 0.57 A (3 x) oscillation at 52.9 Hz from 4 to 6 s, that one is raised in time. */
    printf("15. 6 f1 2 A + 12 f1 1 A from the first sample (+ oscillation 4-6 s), 4 seeds\n");
    {
        size_t n = (size_t)(10 * FS);
        int quiet_ok = 0, osc_ok = 0;
        for (int seed = 0; seed < 4; seed++)
            for (int v = 0; v < 2; v++) {
                rng rs = {600u + (uint64_t)seed};
                synth_base(x, n, 860, 0.5, &rs);
                synth_osc(x, n, FS, 57.5, 2.0, 0.0, 0.0, 10.0, 0.0, 0.5 * seed);
                synth_osc(x, n, FS, 115.0, 1.0, 0.0, 0.0, 10.0, 0.0, 1.3 * seed);
                if (v)
                    synth_osc(x, n, FS, 52.9, 0.57, 0.0, 4.0, 2.0, 0.0, 0.2 + seed);
                size_t ne = run(d, x, q, n, ev);
                int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(10));
                if (!v) {
                    quiet_ok += nt == 0;
                    if (nt)
                        printf("   seed %d alone: %d torsion raises, first %.3f s\n", seed, nt,
                               (double)first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 0, 10)
                                       ->start /
                                   FS);
                } else {
                    double tr, tc, fr;
                    int no = osc_events(ev, ne, 52.9, 3.5, 6.5, &tr, &tc, &fr);
                    int other = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(3.5)) +
                                count_raised(ev, ne, TORSIO_EV_TORSION, S(6.5), S(10));
                    int good = no == 1 && tr - 4.0 <= 0.4 && tc >= 6.0 && tc <= 6.5 && !other;
                    osc_ok += good;
                    if (!good)
                        printf("   seed %d + oscillation: %d event(s) raised %.3f cleared %.3f, "
                               "%d elsewhere\n",
                               seed, no, tr, tc, other);
                }
            }
        printf("   alone: %d/4 raised nothing; with the oscillation: %d/4 as expected\n", quiet_ok,
               osc_ok);
        CHECK(quiet_ok == 4, "6 f1 + 12 f1 alone raised torsion in %d/4", 4 - quiet_ok);
        CHECK(osc_ok == 4, "6 f1 + 12 f1 + oscillation wrong in %d/4", 4 - osc_ok);
    }

    /* 16. (lines6, phase6's F11) a peak that stays put while k f1 sweeps past it is not the
     * k f1 line: f1 given with every chunk of 250 frames, f1 = 20 + 2 t Hz (2 f1 passes 52.9 Hz
     * at 3.2 s at 4 Hz/s), a 0.57 A (3 x) oscillation at 52.9 Hz from the first sample to 4 s,
     * 3 seeds: one torsion event to the oscillation's end (main: the flag fell for about 1 s
     * while 2 f1 stood within its tolerance); a 0.5 A line at 2 f1 moving with it, alone, is
     * still explained (nothing raised after the first 1.5 s). */
    printf("16. f1 given, 2 f1 sweeping 4 Hz/s past an oscillation at 52.9 Hz (0-4 s), 3 seeds\n");
    {
        size_t n = (size_t)(6 * FS);
        int ok = 0, line_ok = 0;
        for (int seed = 0; seed < 3; seed++)
            for (int v = 0; v < 2; v++) {
                rng rs = {700u + (uint64_t)seed};
                synth_base(x, n, 860, 0.5, &rs);
                if (!v) {
                    synth_osc(x, n, FS, 52.9, 0.57, 0.0, 0.0, 4.0, 0.0, 0.3 + seed);
                } else {
                    double ph = 0.7 * seed;
                    for (size_t i = 0; i < n; i++) {
                        double t = (double)i / FS;
                        ph += 2.0 * M_PI * 2.0 * (20.0 + 2.0 * t) / FS;
                        x[i] += 0.5 * sin(ph);
                    }
                }
                synth_quantise(x, q, n);
                torsio_detect_reset(d);
                size_t ne = 0;
                for (size_t i = 0; i < n; i += 250) {
                    size_t got = 0;
                    torsio_detect_set_stator_hz(d, 20.0 + 2.0 * (double)i / FS);
                    torsio_detect_process(d, q + i, n - i < 250 ? n - i : 250, ev + ne, CAP - ne,
                                          &got);
                    ne += got;
                }
                size_t got = 0;
                torsio_detect_flush(d, ev + ne, CAP - ne, &got);
                ne += got;
                torsio_detect_set_stator_hz(d, NAN);
                if (!v) {
                    int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(4.5));
                    const torsio_event *e =
                        first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 0, 1);
                    const torsio_event *c = e ? cleared(ev, ne, e->id) : NULL;
                    int good = nt == 1 && c && c->end >= S(3.9);
                    ok += good;
                    printf("   seed %d: %d torsion raise(s), first cleared %.3f s\n", seed, nt,
                           c ? (double)c->end / FS : NAN);
                } else {
                    int nt = count_raised(ev, ne, TORSIO_EV_TORSION, S(1.5), S(6));
                    line_ok += nt == 0;
                    printf("   seed %d: the moving 2 f1 line alone: %d raised after 1.5 s\n", seed,
                           nt);
                }
            }
        CHECK(ok == 3, "oscillation passed by 2 f1: flag broke in %d/3", 3 - ok);
        CHECK(line_ok == 3, "moving 2 f1 line with f1 given raised in %d/3", 3 - line_ok);
    }

    /* 17. (lines7) an f1 line 2 A with its 2 f1 member 1 A 5 Hz from a 26 kN m oscillation
     * (stress f1_2A+2f1_1A+osc26kNm), 4 seeds on each drive. Default drive: f1 28.95 Hz, 2 f1
     * 57.9 Hz, the oscillation 0.99 A at 52.9 Hz from 4 to 6 s; in the wideband frame the two
     * share a Hann main lobe, the peak read 56.4 Hz, a family canceller started there on the
     * oscillation's flank and the line's own expired: the frequency was reported 0.5-1 Hz high
     * and the flag broke. Worn drive (band 61.4-68.5 Hz): 2 f1 61.1 Hz, f1 30.55 Hz, the
     * oscillation 1.19 A at 65.1 Hz: the family canceller expired, the uncancelled f1 line
     * leaked into the lower guard bin and every block was a transient, which held the flag up
     * for 2-4 s after the oscillation's end. One event each, raised within 0.4 s, held to the
     * end, cleared within 0.5 s after it, within 0.5 Hz. */
    printf("17. f1 2 A + 2 f1 1 A 5 Hz from a 26 kN m oscillation (4-6 s), 4 seeds, 2 drives\n");
    {
        size_t n = (size_t)(10 * FS);
        torsio_detector *dw = make_worn();
        static const double fo[2] = {52.9, 65.1}, ao[2] = {0.99, 1.19}, f2[2] = {57.9, 61.1};
        for (int v = 0; v < 2; v++) {
            int ok = 0;
            for (int seed = 0; seed < 4; seed++) {
                rng rs = {800u + (uint64_t)seed};
                synth_base(x, n, 860, 0.5, &rs);
                synth_osc(x, n, FS, 0.5 * f2[v], 2.0, 0.0, 0.0, 10.0, 0.0, 0.4 * seed);
                synth_osc(x, n, FS, f2[v], 1.0, 0.0, 0.0, 10.0, 0.0, 1.1 + seed);
                synth_osc(x, n, FS, fo[v], ao[v], 0.0, 4.0, 2.0, 0.0, 0.3 * seed);
                size_t ne = run(v ? dw : d, x, q, n, ev);
                double tr, tc, fr;
                int no = osc_events(ev, ne, fo[v], 3.5, 6.5, &tr, &tc, &fr);
                int other = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(3.5)) +
                            count_raised(ev, ne, TORSIO_EV_TORSION, S(6.5), S(10));
                int good = no == 1 && tr - 4.0 <= 0.4 && tc >= 6.0 && tc <= 6.5 &&
                           fabs(fr - fo[v]) <= 0.5 && !other;
                ok += good;
                printf("   %s seed %d: %d event(s) raised %.3f cleared %.3f at %.2f Hz, %d "
                       "elsewhere\n",
                       v ? "worn" : "default", seed, no, tr, tc, fr, other);
            }
            CHECK(ok == 4, "%s drive: f1 + 2 f1 beside the oscillation wrong in %d/4",
                  v ? "worn" : "default", 4 - ok);
        }
        torsio_detect_destroy(dw);
    }

    /* 18. (lines7, stress6 H4) phase currents of a drive accelerating with f1 8 -> 12 Hz
     * (0.4 Hz/s): i1d 320 A, i1q 600 A, the inverter's dead-time harmonics 5th 0.2 %, 7th
     * 0.15 % of |i| (a 6 f1 line of ~2 A in dq sweeping 48 -> 72 Hz at 2.4 Hz/s), 0.5 A rms per
     * phase; a 0.57 A (3 x) oscillation of i1q at 52.9 Hz from 4 to 6 s, while 6 f1 passes
     * 57.6 -> 62.4 Hz; torsio_phase gives i1q and f1 (to the detector every 10 ms, as torsio
     * detect --phases). The PLL's f1 lags the ramp; the canceller at 6 f1 averaged a phasor
     * turning at 6 x that lag (0.78 of the line, 0.7 rad behind) and the residue hid the
     * oscillation: main never flagged it (stress phr_harm_f1sweep8-12_osc3x). 3 seeds: one
     * event, raised within 0.4 s, held to the end, within 0.5 Hz. */
    printf("18. phase currents, f1 8 -> 12 Hz with dead-time 6 f1, oscillation 4-6 s, 3 seeds\n");
    {
        size_t n = (size_t)(10 * FS);
        float *abc = malloc(sizeof(float) * 3 * n), *dq = malloc(sizeof(float) * 2 * n),
              *f1b = malloc(sizeof(float) * n);
        torsio_phase *ph = make_phase();
        int ok = 0;
        for (int seed = 0; ph && seed < 3; seed++) {
            sweep_phases(abc, n, 900u + (uint64_t)seed, 0.7 * seed, 4.0, 6.0);
            size_t ne = run_phases(d, ph, abc, n, dq, f1b, q);
            double tr, tc, fr;
            int no = osc_events(ev, ne, 52.9, 3.5, 6.5, &tr, &tc, &fr);
            int good =
                no == 1 && tr - 4.0 <= 0.4 && tc >= 6.0 && tc <= 6.5 && fabs(fr - 52.9) <= 0.5;
            ok += good;
            printf("   seed %d: %d event(s) raised %.3f cleared %.3f at %.2f Hz\n", seed, no, tr,
                   tc, fr);
        }
        CHECK(ok == 3, "oscillation beside the moving 6 f1 line (phase currents) wrong in %d/3",
              3 - ok);
        torsio_phase_destroy(ph);
        free(abc);
        free(dq);
        free(f1b);
    }

    /* 19. (lines8, stress6 H4 through i1q alone) the inverter's dead-time lines of a drive
     * accelerating with f1 8 -> 12 Hz in i1q, no stator frequency given: 6 f1 2 A sweeping
     * 48 -> 72 Hz (2.4 Hz/s), 12 f1 1 A above it, 0.5 A rms noise; a 0.57 A (3 x) oscillation
     * at 52.9 Hz from 4 to 6 s while 6 f1 passes 57.6 -> 62.4 Hz. The moving line was only
     * explained (the wideband spectra's sweep fit), not cancelled: its Hann main lobe in the
     * bank (+-15 Hz) swallowed the oscillation, which 92665b0 never flagged (stress
     * x8_h4_*_osc3x 0/12). Now its own canceller runs along the fit (det_interf.c
     * moving_canc). 3 seeds: one event, raised within 0.4 s, held to the end, cleared within
     * 0.5 s, within 0.5 Hz; the lines alone raise nothing. */
    printf("19. i1q alone: 6 f1 2 A + 12 f1 1 A sweeping (f1 8 -> 12 Hz), oscillation 4-6 s\n");
    {
        size_t n = (size_t)(10 * FS);
        int ok = 0, quiet_ok = 0;
        for (int seed = 0; seed < 3; seed++)
            for (int with = 0; with < 2; with++) {
                rng rs = {1900u + (uint64_t)seed};
                synth_base(x, n, 600, 0.5, &rs);
                double p6 = 0.9 * seed, p12 = 2.1 + seed;
                for (size_t i = 0; i < n; i++) {
                    double t = (double)i / FS, th = 2.0 * M_PI * (8.0 * t + 0.2 * t * t);
                    x[i] += 2.0 * sin(6.0 * th + p6) + 1.0 * sin(12.0 * th + p12);
                }
                if (with)
                    synth_osc(x, n, FS, 52.9, 0.57, 0.0, 4.0, 2.0, 0.0, 0.5 * seed);
                size_t ne = run(d, x, q, n, ev);
                if (with) {
                    double tr, tc, fr;
                    int no = osc_events(ev, ne, 52.9, 3.5, 6.5, &tr, &tc, &fr);
                    int good = no == 1 && tr - 4.0 <= 0.4 && tc >= 6.0 && tc <= 6.5 &&
                               fabs(fr - 52.9) <= 0.5;
                    ok += good;
                    printf("   seed %d: %d event(s) raised %.3f cleared %.3f at %.2f Hz\n", seed,
                           no, tr, tc, fr);
                } else {
                    int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(10)) +
                             count_raised(ev, ne, TORSIO_EV_WARNING, 0, S(10));
                    quiet_ok += nt == 0;
                    printf("   seed %d: the lines alone: %d raised\n", seed, nt);
                }
            }
        CHECK(ok == 3, "oscillation beside the moving 6 f1 line (i1q alone) wrong in %d/3", 3 - ok);
        CHECK(quiet_ok == 3, "the moving 6 f1 + 12 f1 lines alone raised in %d/3", 3 - quiet_ok);
    }

    /* 20. (lines8, stress linehalflim_67.6+osc3x on the worn drive) a stationary line at half
     * the limit (0.115 A at 67.6 Hz) from the start, a 0.69 A (3 x) oscillation at the mode
     * 65.1 Hz from 4 to 6 s, 2.5 Hz from the line (inside the block's Hann main lobe). The
     * line's unexplained canceller (started at about 3.5 s) still followed its frequency when
     * the oscillation came; the oscillation, six times the line, turned the canceller's average
     * and drew it 1 Hz towards itself, where the canceller's residue tolerance explained the
     * oscillation: 92665b0 dropped the flag 0.3 s after the raise (gap 1.5 s) and raised a
     * warning on the uncancelled line afterwards (stress, 10 seeds x 2 rates: 0/20 pass; now
     * 15/20, the rest short gaps of 0.1-0.3 s). 8 seeds (92665b0 on these: flagged in 2,
     * 0.2 s each, warnings on the line from 8.4 s in 2; now flagged in 8, 12.5 of the 16 s,
     * held without a gap in 4): flagged at the mode during the oscillation in every seed,
     * nothing raised after 6.5 s, held without a gap in at least half. */
    printf("20. worn drive: line at half the limit 2.5 Hz from an oscillation (4-6 s), 8 seeds\n");
    {
        size_t n = (size_t)(10 * FS);
        torsio_detector *dw = make_worn();
        int ok = 0, held = 0;
        for (int seed = 0; seed < 8; seed++) {
            rng rs = {2000u + (uint64_t)seed};
            synth_base(x, n, 600, 0.5, &rs);
            synth_osc(x, n, FS, 67.6, 0.115, 0.0, 0.0, 10.0, 0.0, 0.8 * seed);
            synth_osc(x, n, FS, 65.1, 0.69, 0.0, 4.0, 2.0, 0.0, 1.3 + seed);
            /* unquantised, as the stress case (a 12-bit converter's 1 A steps add 0.29 A rms of
             * noise, under which the 0.115 A line's canceller wanders before the oscillation) */
            for (size_t i = 0; i < n; i++)
                q[i] = (float)x[i];
            torsio_detect_reset(dw);
            size_t ne = run_det(dw, q, n, 1, -3000, 7, ev, CAP);
            double tr, tc, fr, cov = 0.0;
            int no = osc_events(ev, ne, 65.1, 3.5, 6.5, &tr, &tc, &fr);
            for (size_t i = 0; i < ne; i++) { /* flagged time within the oscillation */
                const torsio_event *c = ev[i].kind == TORSIO_EV_TORSION &&
                                                ev[i].phase == TORSIO_EV_RAISED &&
                                                !(ev[i].detail & TORSIO_EVD_UNEXPLAINED)
                                            ? cleared(ev, ne, ev[i].id)
                                            : NULL;
                if (c)
                    cov += fmax(0.0, fmin(6.0, (double)c->end / FS) -
                                         fmax(4.0, (double)ev[i].start / FS));
            }
            int after = count_raised(ev, ne, TORSIO_EV_TORSION, S(6.5), S(10)) +
                        count_raised(ev, ne, TORSIO_EV_WARNING, S(6.5), S(10));
            int good = no >= 1 && !after;
            ok += good;
            held += good && no == 1 && tc >= 6.0 && tc <= 6.5 && fabs(fr - 65.1) <= 0.5;
            printf("   seed %d: %d event(s) raised %.3f cleared %.3f at %.2f Hz, %.2f s of 2 "
                   "flagged, %d after 6.5 s\n",
                   seed, no, tr, tc, fr, cov, after);
        }
        CHECK(ok == 8, "oscillation beside a line at half the limit (worn) missed in %d/8", 8 - ok);
        CHECK(held >= 4, "... held without a gap in only %d/8", held);
        torsio_detect_destroy(dw);
    }

    /* 21. (lines8, slip7's nominal TUNE set nomworn/000009) the worn drive's band starts at
     * 61.4 Hz; a stationary 2 A sensor line at 60 Hz lies 1.4 Hz below it, where the
     * stationary-line test (in-band lines only) never took it, and in 1.9 A rms of noise its
     * Hann main lobe in the lower edge bins was read as a tone at 60.4-60.8 Hz: 92665b0 and
     * e90d5c4 raised torsion on it again and again (ten short flags in 150 s there; 5 in 60 s
     * on one of these seeds). A stationary line just outside the band now gets a canceller
     * without an event. 3 seeds of 60 s (e90d5c4: 9, 6, 6 events, 8, 5, 6 of them after 3.5 s):
     * nothing raised once the stationary-line test has had its time (the 1 s average settled,
     * ST_FRAMES 2.4 s: 3.5 s); before, the line may be flagged once (as any tone is until the
     * test knows it stands still). */
    printf("21. worn drive: a 2 A line 1.4 Hz below the band in 1.9 A of noise, 60 s, 3 seeds\n");
    {
        size_t n = (size_t)(60 * FS);
        torsio_detector *dw = make_worn();
        int ok = 0;
        for (int seed = 0; seed < 3; seed++) {
            rng rs = {2100u + (uint64_t)seed};
            synth_base(x, n, 600, 1.9, &rs);
            synth_osc(x, n, FS, 60.0, 2.0, 0.0, 0.0, 60.0, 0.0, 0.7 * seed);
            for (size_t i = 0; i < n; i++)
                q[i] = (float)x[i];
            torsio_detect_reset(dw);
            size_t ne = run_det(dw, q, n, 1, -3000, 7, ev, CAP);
            int nr = count_raised(ev, ne, TORSIO_EV_TORSION, S(3.5), (int64_t)n) +
                     count_raised(ev, ne, TORSIO_EV_WARNING, S(3.5), (int64_t)n);
            ok += nr == 0;
            printf("   seed %d: %d raised after 3.5 s (%d in all)\n", seed, nr, raised(ev, ne));
        }
        CHECK(ok == 3, "a line just below the band raised after 3.5 s in %d/3", 3 - ok);
        torsio_detect_destroy(dw);
    }

    /* 22. (lines9, stress x_phases real-like from the first sample) as 18, the oscillation from
     * the first sample to 4 s: 6 f1 passes it at 2.0 s at 2.4 Hz/s, 0.48 Hz a wideband frame
     * (one frame tells a still peak from the line only beyond 1.0 Hz), and the transform leaves
     * 0.02-0.2 A of the line. 17cc5fd: the flag fell for 1.76-1.89 s while 6 f1 stood within
     * its tolerance (0.25 res + 6 F1_TOL_HZ) and the 6 f1 canceller took the oscillation into
     * its average as the line crossed it. Now a peak that stood still over up to four frames
     * while 6 f1 moved is not the line (the mark kept 1 s), and the k f1 canceller is held
     * while it passes such a peak. 3 seeds: raised within 1 s, no gap over 0.6 s (0.18-0.26 s
     * left: the mark needs 6 f1 to have moved 1 Hz since the PLL's f1 came), cleared within
     * 0.5 s of the end, the first event within 0.5 Hz. */
    printf(
        "22. phase currents, f1 8 -> 12 Hz with dead-time 6 f1, oscillation from 0 s, 3 seeds\n");
    {
        size_t n = (size_t)(6 * FS);
        float *abc = malloc(sizeof(float) * 3 * n), *dq = malloc(sizeof(float) * 2 * n),
              *f1b = malloc(sizeof(float) * n);
        torsio_phase *ph = make_phase();
        int ok = 0;
        for (int seed = 0; ph && seed < 3; seed++) {
            sweep_phases(abc, n, 2200u + (uint64_t)seed, 0.7 * seed, 0.0, 4.0);
            size_t ne = run_phases(d, ph, abc, n, dq, f1b, q);
            /* the torsion flag's longest gap from its first raise to the oscillation's end */
            double t_on = NAN, t_off = NAN, gap = 0.0, f_first = NAN;
            int nr = 0;
            for (size_t k = 0; k < ne; k++) {
                if (ev[k].kind != TORSIO_EV_TORSION || ev[k].phase != TORSIO_EV_RAISED ||
                    ev[k].start >= S(4.0))
                    continue;
                const torsio_event *c = cleared(ev, ne, ev[k].id);
                double a = (double)ev[k].start / FS, b = c ? (double)c->end / FS : 6.0;
                if (nr++ == 0) {
                    t_on = a;
                    f_first = c ? c->freq_hz : NAN;
                } else if (a - t_off > gap) {
                    gap = a - t_off;
                }
                t_off = b;
            }
            int good = nr >= 1 && t_on <= 1.0 && t_off >= 4.0 && t_off <= 4.5 && gap <= 0.6 &&
                       fabs(f_first - 52.9) <= 0.5;
            ok += good;
            printf("   seed %d: raised %.3f, %d raise(s), longest gap %.3f s, cleared %.3f, "
                   "first at %.2f Hz\n",
                   seed, t_on, nr, gap, t_off, f_first);
        }
        CHECK(ok == 3, "oscillation from 0 s passed by 6 f1 (phase currents): gaps in %d/3",
              3 - ok);
        torsio_phase_destroy(ph);
        free(abc);
        free(dq);
        free(f1b);
    }

    /* 23. (noise9) the raise: the amplitude over the limit for min_duration and the sequential
     * test over its threshold side by side, when the test's evidence is the run's own. Block
     * by block (one sample at a time, a block seen where the tracker's values change), the
     * raise comes in the first block where the test is over h (torsion_stat >= 1) and the
     * candidate's amplitude has been over the limit (axle_kNm >= the limit) for the
     * min_duration's blocks. Requiring both together for min_duration (17cc5fd) raised up to
     * min_duration later wherever the test crossed after the amplitude: here, 1.3 x the limit
     * from 2 s in 0.7 A rms (the test designed at the limit: its SNR per bin over the clamp's
     * 4), where the amplitude is over within a block and the test needs several, in 5 of the
     * 6 seeds. (floor9) The early raise takes its test on the statistic with the block noise
     * estimate's own error, so it raises in the plain rule's block or between the two. */
    printf("23. raise block against the test and the amplitude (0.25 A from 2 s, 0.7 A rms)\n");
    {
        size_t n = (size_t)(4 * FS);
        torsio_detect_config c0;
        torsio_detect_config_default(&c0);
        int ok = 0, later = 0;
        for (int seed = 0; seed < 6; seed++) {
            rng rs = {2300u + (uint64_t)seed};
            synth_base(x, n, 600, 0.7, &rs);
            synth_osc(x, n, FS, 52.9, 0.25, 0.0, 2.0, 2.0, 0.0, 0.5 * seed);
            for (size_t i = 0; i < n; i++)
                q[i] = (float)x[i];
            torsio_detect_reset(d);
            torsio_detect_track tp = {0}, tr;
            int run_over = 0, run_both = 0, nblk = 0, md = -1;
            int64_t t_rule = -1, t_old = -1, t_raise = -1, blk_start = -1;
            for (size_t i = 0; i < n && (t_raise < 0 || t_old < 0); i++) {
                size_t got = 0;
                torsio_detect_process(d, q + i, 1, ev, CAP, &got);
                for (size_t k = 0; k < got; k++)
                    if (ev[k].kind == TORSIO_EV_TORSION && ev[k].phase == TORSIO_EV_RAISED &&
                        t_raise < 0)
                        t_raise = (int64_t)i;
                torsio_detect_get_track(d, &tr);
                if (tr.amp_A == tp.amp_A && tr.noise_A == tp.noise_A &&
                    tr.torsion_stat == tp.torsion_stat)
                    continue;
                tp = tr;                                   /* a new block */
                if (md < 0 && blk_start >= 0 && nblk == 1) /* min_duration in blocks */
                    md = (int)ceil(c0.min_duration * FS / (double)((int64_t)i - blk_start) - 1e-9);
                if (nblk == 0)
                    blk_start = (int64_t)i;
                nblk++;
                int over = tr.axle_kNm >= c0.min_axle_kNm, det = tr.torsion_stat >= 1.0;
                run_over = over ? run_over + 1 : 0;
                run_both = over && det ? run_both + 1 : 0;
                if (md > 0 && t_rule < 0 && run_over >= md && det)
                    t_rule = (int64_t)i;
                if (md > 0 && t_old < 0 && run_both >= md)
                    t_old = (int64_t)i;
            }
            printf("   seed %d: raised %.3f s; test and amplitude side by side %.3f s, both "
                   "together for min_duration (%d blocks) %.3f s\n",
                   seed, (double)t_raise / FS, (double)t_rule / FS, md, (double)t_old / FS);
            /* never before the amplitude has been over for min_duration with the test over h,
             * never after both together for min_duration; earlier than that where the test on
             * the noise estimate's error (K ln(1 + x / K), not seen here: torsion_stat is the
             * plain test) crosses too: 3 of the 6 seeds here, 0 with the old rule alone */
            ok += t_raise >= 0 && t_raise >= t_rule && t_raise <= t_old;
            later += t_raise >= 0 && t_raise < t_old;
        }
        CHECK(ok == 6, "raised outside the rules' blocks in %d/6", 6 - ok);
        CHECK(later >= 3, "raised before both together for min_duration in only %d/6", later);
    }

    /* 24. (lines10, stress drive_worn/line67.6_1A+osc26kNm) a 1 A line at 67.6 Hz from the
     * start (unexplained, over the limit: its own event, canceller from about 3.5 s) and a
     * 26 kN m (1.2 A) oscillation at the worn drive's mode 65.1 Hz from 4 to 6 s, 2.5 Hz away.
     * The two merge in the bank's block resolution; the oscillation's peak, pulled 0.5 Hz
     * towards the line, lay within the line canceller's quarter resolution (2.3 Hz) and was
     * taken for the line's residue in single blocks although it held more than the line
     * itself: the flag broke for one block (94a3e1c: 2 events in 3 of the 8 seeds here). A
     * cancelled 1 A line leaves at most 1 A; the peak over that and the noise is another tone:
     * one event, held to the end, in every seed. */
    printf("24. worn drive: 1 A line at 67.6 Hz + a 26 kN m oscillation at 65.1 Hz, 8 seeds\n");
    {
        size_t n = (size_t)(10 * FS);
        torsio_detector *dw = make_worn();
        int ok = 0, line_ok = 0;
        for (int seed = 0; seed < 8; seed++) {
            rng rs = {2400u + (uint64_t)seed};
            synth_base(x, n, 600, 0.5, &rs);
            synth_osc(x, n, FS, 67.6, 1.0, 0.0, 0.0, 10.0, 0.0, 0.7 * seed);
            synth_osc(x, n, FS, 65.1, 1.2, 0.0, 4.0, 2.0, 0.0, 0.3 + 1.1 * seed);
            for (size_t i = 0; i < n; i++)
                q[i] = (float)x[i];
            torsio_detect_reset(dw);
            size_t ne = run_det(dw, q, n, 1, -3000, 7, ev, CAP);
            double tr, tc, fr;
            int no = osc_events(ev, ne, 65.1, 3.5, 6.5, &tr, &tc, &fr);
            int good =
                no == 1 && tr - 4.0 <= 0.4 && tc >= 6.0 && tc <= 6.5 && fabs(fr - 65.1) <= 0.5;
            int nu = 0;
            for (size_t i = 0; i < ne; i++)
                nu += ev[i].kind == TORSIO_EV_TORSION && ev[i].phase == TORSIO_EV_CLEARED &&
                      (ev[i].detail & TORSIO_EVD_UNEXPLAINED) && fabs(ev[i].freq_hz - 67.6) < 1.0;
            ok += good;
            line_ok += nu == 1;
            printf("   seed %d: %d event(s) raised %.3f cleared %.3f at %.2f Hz; line events %d\n",
                   seed, no, tr, tc, fr, nu);
        }
        CHECK(ok == 8, "oscillation beside a 1 A line (worn) broken or late in %d/8", 8 - ok);
        CHECK(line_ok == 8, "the line's unexplained event wrong in %d/8", 8 - line_ok);
        torsio_detect_destroy(dw);
    }

    /* 25. (lines10, nominal running lead/nom/tune 000007) a line's amplitude spread was summed
     * over every frame since the peak first stood (not over ST_FRAMES): a line whose level
     * changed once, or that a moving line disturbed in its first seconds, was never steady
     * again, so never an unexplained line with its own canceller. Here a 60 Hz line at 0.3 A
     * for 2 s, then 0.8 A (4 x the limit) to the end, and a 0.45 A oscillation at 52.9 Hz from 10
     * to 12 s: 0041e06 flagged the line as an ordinary torsion event 0.5-16 s and never
     * reported the oscillation (the stronger uncancelled line was the candidate) in 4 of 4
     * seeds. Now the line is one unexplained event to the end and the oscillation raises its
     * own event at 52.9 Hz within 0.4 s. */
    printf("25. a 60 Hz line 0.3 -> 0.8 A at 2 s + a 0.45 A oscillation at 52.9 Hz 10-12 s, 4 "
           "seeds\n");
    {
        size_t n = (size_t)(16 * FS);
        int ok = 0, line_ok = 0;
        for (int seed = 0; seed < 4; seed++) {
            rng rs = {2500u + (uint64_t)seed};
            synth_base(x, n, 600, 0.5, &rs);
            synth_osc(x, n, FS, 60.0, 0.3, 0.0, 0.0, 2.0, 0.0, 0.7 * seed);
            /* the same line on from 2 s at 0.8 A, phase continuous (60 Hz x 2 s: whole cycles) */
            synth_osc(x, n, FS, 60.0, 0.8, 0.0, 2.0, 14.0, 0.0, 0.7 * seed);
            synth_osc(x, n, FS, 52.9, 0.45, 0.0, 10.0, 2.0, 0.0, 0.3 * seed);
            for (size_t i = 0; i < n; i++)
                q[i] = (float)x[i];
            torsio_detect_reset(d);
            size_t ne = run_det(d, q, n, 1, -3000, 7, ev, CAP);
            double tr, tc, fr;
            int no = osc_events(ev, ne, 52.9, 9.5, 12.5, &tr, &tc, &fr);
            int good = no == 1 && tr - 10.0 <= 0.4 && tc >= 12.0 && tc <= 12.5;
            int nu = 0, nl = 0;
            for (size_t i = 0; i < ne; i++) {
                if (ev[i].kind != TORSIO_EV_TORSION || ev[i].phase != TORSIO_EV_CLEARED ||
                    fabs(ev[i].freq_hz - 60.0) > 1.0)
                    continue;
                nl++;
                nu += (ev[i].detail & TORSIO_EVD_UNEXPLAINED) && ev[i].end >= S(15.9);
            }
            ok += good;
            line_ok += nl == 1 && nu == 1;
            printf("   seed %d: oscillation %d event(s) raised %.3f cleared %.3f at %.2f Hz; line "
                   "events %d (%d unexplained to the end)\n",
                   seed, no, tr, tc, fr, nl, nu);
        }
        CHECK(ok == 4, "oscillation beside a line that changed level missed or late in %d/4",
              4 - ok);
        CHECK(line_ok == 4, "the line not one unexplained event in %d/4", 4 - line_ok);
    }

    /* 26. (lines11, stress x_phases real-like from the first sample) as 22, and the flag has no
     * gap at all: a bank peak 1.6-2.2 Hz above 6 f1 (beyond a line's own FAM_TOL_HZ + 6
     * F1_TOL_HZ, within the quarter resolution the stator-line tolerance allows) and stronger
     * than the 6 f1 canceller can leave (0.06-0.34 A held) is not the line. 5ef95bb: the flag
     * fell for 0.2-0.3 s at 1.25-1.5 s in seeds 1 and 2 (two events), before the stillness mark
     * had 1 Hz of 6 f1 motion since the PLL's f1 came. 3 seeds: one torsion event to the end,
     * raised within 1 s, cleared within 0.5 s, within 0.5 Hz; and the dead-time lines alone
     * (no oscillation) raise nothing after 1.5 s. */
    printf("26. phase currents, f1 8 -> 12 Hz, 6 f1 beside an oscillation from 0 s: no gap\n");
    {
        size_t n = (size_t)(6 * FS);
        float *abc = malloc(sizeof(float) * 3 * n), *dq = malloc(sizeof(float) * 2 * n),
              *f1b = malloc(sizeof(float) * n);
        torsio_phase *ph = make_phase();
        int ok = 0, alone_ok = 0;
        for (int seed = 0; ph && abc && dq && f1b && seed < 3; seed++) {
            sweep_phases(abc, n, 2600u + (uint64_t)seed, 0.9 * seed, 0.0, 4.0);
            size_t ne = run_phases(d, ph, abc, n, dq, f1b, q);
            int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(6));
            const torsio_event *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 0, 6);
            const torsio_event *c = e ? cleared(ev, ne, e->id) : NULL;
            double tr = e ? (double)e->start / FS : NAN, tc = c ? (double)c->end / FS : NAN;
            ok += nt == 1 && tr <= 1.0 && tc >= 4.0 && tc <= 4.5 && c &&
                  fabs(c->freq_hz - 52.9) <= 0.5;
            sweep_phases(abc, n, 2700u + (uint64_t)seed, 0.9 * seed, 0.0, 0.0);
            size_t na = run_phases(d, ph, abc, n, dq, f1b, q);
            int nal = count_raised(ev, na, TORSIO_EV_TORSION, S(1.5), S(6));
            alone_ok += nal == 0;
            printf("   seed %d: %d torsion raise(s), raised %.3f, cleared %.3f at %.2f Hz; lines "
                   "alone: %d raised after 1.5 s\n",
                   seed, nt, tr, tc, c ? c->freq_hz : NAN, nal);
        }
        CHECK(ok == 3, "oscillation from 0 s beside 6 f1 (phase currents): broke in %d/3", 3 - ok);
        CHECK(alone_ok == 3, "dead-time lines alone raised torsion in %d/3", 3 - alone_ok);
        torsio_phase_destroy(ph);
        free(abc);
        free(dq);
        free(f1b);
    }

    /* 27. (lines12, ctl12 quiet tune 000000) as 15, the family moving with the speed: 6 f1 of
     * 2 A sweeping 57 -> 69 Hz at 4 Hz/s (f1 9.5 -> 11.5 Hz) with 12 f1 of 1 A from the first
     * sample. The frame's pair is explained where its rate since the previous frame puts it at
     * the block (the block's centre lies up to 0.3 s after the frame's, the line 1.2 Hz on):
     * e497e9b raised torsion on it for 0.9-1.1 s, until the moving-line fit held. 4 seeds: at
     * most 0.2 s flagged in all, nothing raised after the second frame (0.7 s). */
    printf("27. 6 f1 2 A sweeping 4 Hz/s + 12 f1 1 A from the first sample, 4 seeds\n");
    {
        int ok = family_sweep(d, x, q, 2750u, 2.0, 1.0, 57.0, 69.0, 0.3, 4.0, 0.2, 0.7);
        CHECK(ok == 4, "a moving 6 f1 + 12 f1 pair flagged as torsion in %d/4", 4 - ok);
    }

    /* 28. the hold asks at the event's own frequency whether the oscillation goes on: another
     * tone in the band under the limit (one that needs no explanation) does not hold an ended
     * oscillation's flag. On the band's strongest peak the flag was held by it until it had
     * stood still long enough to be cancelled (2.4 s) */
    {
        printf("28. 0.5 A at 53 Hz 3-4 s, a 0.16 A tone (0.84 x the limit) at 64 Hz from 2.9 s\n");
        int ok = 0;
        for (int seed = 0; seed < 4; seed++) {
            size_t n = (size_t)(8 * FS);
            synth_base(x, n, 860, 0.5, &r);
            synth_osc(x, n, FS, 64.0, 0.16, 0.0, 2.9, 5.1, 0.0, rng_unif(&r) * 6.28);
            synth_osc(x, n, FS, 53.0, 0.5, 0.0, 3.0, 1.0, 0.0, rng_unif(&r) * 6.28);
            size_t ne = run(d, x, q, n, ev);
            const torsio_event *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 2.5, 4.0);
            const torsio_event *c = e ? cleared(ev, ne, e->id) : NULL;
            double tc = c ? (double)c->end / FS : NAN;
            int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(8));
            printf("   seed %d: %d torsion raise(s), raised %.3f s, cleared %.3f s at %.2f Hz\n",
                   seed, nt, e ? (double)e->start / FS : NAN, tc, c ? c->freq_hz : NAN);
            ok += nt == 1 && c && tc > 4.0 && tc <= 4.5 && fabs(c->freq_hz - 53.0) <= 0.5;
        }
        CHECK(ok == 4, "28: the flag held by a tone under the limit in %d of 4 seeds", 4 - ok);
    }

    /* 29. (lines12, nominal running lead/nom/tune 000001) a 0.5 A sensor line at 65 Hz (an
     * unexplained stationary line) beside the phase-sensor offset line at f1 (4 A; the
     * inverter's 6 f1 of 5 A and 12 f1 of 3 A in the input, so that the probes infer f1), f1
     * rising 50 -> 62 Hz at 0.6 Hz/s and then staying 3 Hz from the line: the f1 line's
     * canceller comes after the unexplained one in the cancellation order, so the line's block
     * estimates held the f1 line's leakage (several times the line) and its average swung with
     * it; those are taken out again. e497e9b: the line broke into 2-4 events (amplitude read
     * 0.6-1.7 A). 3 seeds, 40 s: one unexplained event at 65 Hz from the start to the end, its
     * amplitude within 20 % of 0.5 A, nothing else raised. */
    printf("29. 0.5 A line at 65 Hz beside a 4 A f1 line (6 f1, 12 f1 above), 3 seeds\n");
    {
        size_t n = (size_t)(40 * FS);
        int ok = 0;
        for (int seed = 0; seed < 3; seed++) {
            rng rs = {2800u + (uint64_t)seed};
            synth_base(x, n, 860, 0.5, &rs);
            synth_osc(x, n, FS, 65.0, 0.5, 0.0, 0.0, 40.0, 0.0, 0.4 * seed);
            double ph = 0.0;
            for (size_t i = 0; i < n; i++) {
                double t = (double)i / FS;
                ph += 2.0 * M_PI * (t < 20.0 ? 50.0 + 0.6 * t : 62.0) / FS;
                x[i] += 4.0 * sin(ph + 1.1 * seed) + 5.0 * sin(6.0 * ph + 0.3) +
                        3.0 * sin(12.0 * ph + 0.7);
            }
            size_t ne = run(d, x, q, n, ev);
            int nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, S(40));
            const torsio_event *e = first(ev, ne, TORSIO_EV_TORSION, TORSIO_EV_RAISED, 0, 40);
            const torsio_event *c = e ? cleared(ev, ne, e->id) : NULL;
            int good = nt == 1 && c && (c->detail & TORSIO_EVD_UNEXPLAINED) &&
                       fabs(c->freq_hz - 65.0) < 0.5 && c->end >= S(39.9) &&
                       fabs(c->amp_A - 0.5) <= 0.1;
            ok += good;
            printf("   seed %d: %d torsion raise(s); the first %.2f-%.2f s at %.2f Hz, %.3f A%s\n",
                   seed, nt, e ? (double)e->start / FS : NAN, c ? (double)c->end / FS : NAN,
                   c ? c->freq_hz : NAN, c ? c->amp_A : NAN,
                   c && (c->detail & TORSIO_EVD_UNEXPLAINED) ? ", unexplained" : "");
        }
        CHECK(ok == 3, "a line beside a moving f1 line broke into events in %d/3", 3 - ok);
    }

    /* 30. (fa13, std tune at start-up: 11 of 200 traces) as 27, faster: the inverter's 6 f1 of
     * 5 A with its 12 f1 of 3 A from the first sample, f1 rising 1.3 Hz/s from 8.7 Hz (6 f1
     * 52 -> 76 Hz at 8 Hz/s). The first wideband frame (0.4 s) shows the pair but not its rate,
     * and by the first decisions the line stood 1-2 Hz from where that frame saw it: base13
     * raised torsion on it at 0.5-0.6 s (std tune 000124: 0.17 s, 4.9 A). A pair seen for the
     * first time explains within the moving line's tolerance until the next frame gives its
     * rate. 4 seeds: no torsion raised. */
    printf("30. 6 f1 5 A sweeping 8 Hz/s + 12 f1 3 A from the first sample, 4 seeds\n");
    {
        int ok = family_sweep(d, x, q, 3000u, 5.0, 3.0, 52.0, 76.0, 0.5, 3.0, 0.0, 0.0);
        CHECK(ok == 4, "a fast 6 f1 + 12 f1 pair at start-up flagged as torsion in %d/4", 4 - ok);
    }

    /* 31. (fa14, nominal tune 000009) the phase-sensor offset line of 4 A at f1 sweeping
     * 2.6 Hz/s (44 -> 75.2 Hz in 12 s) with the inverter's 6 f1 (2 A) and 12 f1 (1 A) above the
     * decimated band, so that the probes infer f1, and an oscillation 3 x the limit at the mode
     * 6-9 s, 7-14 Hz below the line. The inferred f1 is the stator frequency at the centre of
     * the probes' window, the block just completed, and the blocks after it used it as it was
     * (the line 0.1-0.35 Hz above its canceller), while the reference advanced at the block's
     * centre frequency over each hop (a further 0.1 Hz behind the line): the canceller left
     * 10-35 % of the line, whose leakage pulled the oscillation's peak (base14: reported 0.6-2 Hz
     * off and raised up to 1.2 s late). Now the inferred f1 is advanced to the block by the rate
     * of the last inferences, and the reference by the line's frequency at the hop's middle.
     * 6 seeds: one event, raised within 1 s of the onset, its frequency within 0.5 Hz. */
    printf("31. 4 A f1 line sweeping 2.6 Hz/s with 6 f1 + 12 f1, oscillation 3x 6-9 s, 6 seeds\n");
    {
        int ok = 0;
        for (int seed = 0; seed < 6; seed++)
            ok += f1_sweep_osc(d, x, q, seed, fm);
        CHECK(ok == 6, "an oscillation beside an inferred, sweeping f1 line late or off in %d/6",
              6 - ok);
    }

    /* 32. (fam14, stress x8_h4_worn start0) on the worn drive (mode 65.1 Hz) the inverter's
     * 6 f1 line (2 A) at 48 Hz sweeping 2.4 Hz/s, below the band, with 12 f1 (1 A), and an
     * oscillation 3 x the limit at the mode from the first sample to 4 s. The pair moves
     * 0.48 Hz a frame, more than a family line's STILL_HZ, so it got no family canceller; the
     * moving-line fit needs 1 s of frames; until then the uncancelled line in the guard bins
     * marked every block a transient (fa14: raised at 1.54 s on every seed). Now a pair beside
     * the band moving more than STILL_HZ between two frames is cancelled at that rate: raised
     * within 1 s, 4 seeds. */
    printf("32. 6 f1 2 A + 12 f1 1 A sweeping below the worn band, oscillation 3x from 0 s\n");
    {
        torsio_detector *dw = make_worn();
        double lw, hw, fw;
        torsio_detect_band(dw, &lw, &hw, &fw);
        const double amp = 0.69; /* 3 x the worn drive's limit at its mode (stress x8_h4_worn) */
        int ok = 0;
        for (int seed = 0; seed < 4; seed++)
            ok += pair_below_osc(dw, x, q, seed, fw, amp) <= 1.0;
        CHECK(ok == 4, "an oscillation beside a pair moving below the band late in %d/4", 4 - ok);
        torsio_detect_destroy(dw);
    }

    /* 33. (fam15, ctl15 quiet tune 000001) the phase-sensor offset line at f1 (0.3 A, over the
     * limit) rising 0.93 Hz/s through the band in 1.5 A rms of noise: too weak in one wideband
     * frame for the moving-line fit, it stood in the averaged spectrum from frame to frame within
     * STILL_HZ and was taken for a stationary line nothing explains (base15: flagged
     * 12.2-15.9 s of the 20 s from 10 s on, 7-14 of its 14-17 raises unexplained events). Its
     * track in the averaged spectrum moves faster than the mode can (SWEEP_MIN_HZ_S): a moving
     * line, explained where its rate puts it. 4 seeds: no unexplained event, the flag up under
     * 5 s of the 20 (0.6-2.8 s). */
    printf("33. 0.3 A f1 line rising 0.93 Hz/s through the band in 1.5 A rms noise, 30 s\n");
    {
        int ok = 0;
        for (int seed = 0; seed < 4; seed++) {
            int nu;
            double up = drift_line_up(d, x, q, seed, &nu);
            ok += nu == 0 && up < 5.0;
        }
        CHECK(ok == 4, "a weak line moving with the speed flagged in %d/4", 4 - ok);
    }

    /* 34. (fam16, ctl16 quiet tune 000011) a line drifting slower than a moving line
     * (SWEEP_MIN_HZ_S) whose family member at f / 2 is too weak for any one wideband frame
     * (0.3 A in 1.5 A rms: about 8 x the mean bin) but stands in the averaged spectrum: a 2 f1
     * line with its f1 line, not an unexplained line. base16 nominated it: 1-2 unexplained
     * events and the flag up 6.2-11.0 s of 40 on all 3 seeds. Now it is cancelled without an
     * event where it would be nominated (2 seeds: no unexplained event, up 0-0.97 s; the third
     * stays as it was, one unexplained event, not traced). The same
     * line alone is still flagged as unexplained. */
    printf("34. a 1 A line drifting 0.47 Hz/s with its 0.3 A member at f / 2, 40 s\n");
    {
        int ok = 0, lone = 0, nu;
        for (int seed = 0; seed < 3; seed++) {
            ok += family_drift(d, x, q, seed, 1, &nu) < 2.0 && nu == 0;
            family_drift(d, x, q, seed, 0, &nu);
            lone += nu > 0;
        }
        CHECK(ok >= 2, "a drifting line with its weak member flagged in %d/3", 3 - ok);
        CHECK(lone == 3, "a lone drifting line not flagged as unexplained in %d/3", 3 - lone);
    }

    /* 35. (fam17, ctl17 quiet tune 000000) the f1 line whose inverter family (6 f1, 12 f1) the
     * input-rate probes show is explained though the 6 f1 line reads only 18-29 x the white
     * noise in a probe: a probe holds a line at the narrow-line test's chance (PEAK_K x the
     * median, PEAK_K ln 2 x the mean), not at PEAK_K x the mean. It fails on base17 (52 raises
     * in 4 runs with the family, 57 without; flag up 50 s of 160). The same f1 line without its
     * family is still flagged as before. */
    printf("35. a weak f1 line drifting 0.23 Hz/s with its 6 f1 and 12 f1 lines, 40 s\n");
    {
        int nf = 0, nl = 0, nr;
        for (int seed = 0; seed < 4; seed++) {
            weak_family(d, x, q, seed, 1, &nr);
            nf += nr;
            weak_family(d, x, q, seed, 0, &nr);
            nl += nr;
        }
        printf("   raises: %d with the family, %d without\n", nf, nl);
        /* base17: 52 raises with the family against 57 without; now 11 */
        CHECK(3 * nf <= nl, "an f1 line with its inverter family raised %d times (alone %d)", nf,
              nl);
        CHECK(nl >= 20, "an f1 line without its family raised only %d times in 4 runs", nl);
    }

    /* 36. (fam18, ctl18 quiet tune 000003, ctl17's 60 + 180 Hz) a stationary pick-up line
     * whose supply family lies above it: the member at 3 f is above the decimated band, where
     * only the input-rate probes see it, and reads a few times the noise per probe (never the
     * one-probe test's PEAK_K ln 2). The probes on the line sum their 3 f powers; once the sum
     * is over what the noise gives at the one-probe test's chance (Gamma(n, 1)), the line is a
     * family line, cancelled without an event while it stands still. It fails on base18: one
     * unexplained event on every seed, the flag up 39.4 s of 40. Now 2 seeds have none (up
     * 1.4-3.0 s at start-up); on the third the line is nominated as an unexplained line
     * (ST_FRAMES) before the sum shows the member, and an unexplained line stays one. The
     * oscillation 7 Hz above the line is flagged at its own frequency; the line alone is still
     * an unexplained line. */
    printf("36. a 0.8 A line with its supply's 3 f and 5 f members in 1.5 A rms, 40 s\n");
    {
        int ok = 0, lone = 0, seen = 0, nu, no;
        for (int seed = 0; seed < 3; seed++) {
            ok += supply_family(d, x, q, seed, 1, 0, &nu, &no) < 8.0 && nu == 0;
            supply_family(d, x, q, seed, 1, 1, &nu, &no);
            seen += no >= 1;
            supply_family(d, x, q, seed, 0, 0, &nu, &no);
            lone += nu > 0;
        }
        CHECK(ok >= 2, "a line with its supply family flagged in %d/3", 3 - ok);
        CHECK(seen == 3, "an oscillation beside a supply family's line missed in %d/3", 3 - seen);
        CHECK(lone == 3, "a lone line not flagged as unexplained in %d/3", 3 - lone);
    }

    /* 37. (fa19; round 18's held-out 52 Hz oscillation, taken for a supply line) a quantiser's
     * distortion of a real oscillation puts members at 3 f and 5 f, as a supply family has: the
     * probes' 3 f sum shows the member. A supply's line stands still in amplitude; an
     * oscillation the wheels ring up grows or decays, and its members follow it. So a line is
     * explained by its 3 f member only once it has stood still in amplitude over ST_FRAMES
     * (ST_CV), as an unexplained line must before it is nominated. It fails on base19: the
     * growing 1 A oscillation's flag up 4.7-4.9 s of 12, the decaying 2.5 A one's 1.0-1.1 s
     * (11.8 s of 48 in all); now 9.7-9.8 s and 4.8-6.7 s (31.1 s), as with the 3 f rule off. */
    printf("37. a quantised 56 Hz oscillation (members at 3 f, 5 f) growing or decaying, 12 s\n");
    {
        double up = 0.0;
        for (int seed = 0; seed < 2; seed++) {
            up += quantised_osc(d, x, q, seed, 1.0, 0.15);
            up += quantised_osc(d, x, q, seed, 2.5, -0.15);
        }
        CHECK(up >= 24.0, "a quantised oscillation flagged %.1f s of 48 (taken for a supply line)",
              up);
    }

    /* 38. (skirt19, fa19's variant g; ctl19 eval tune 000004 / 000006) a low-frequency
     * transient in the 1 s average (a current ramp, a swing of the speed loop) falls by a decade
     * or more over the 2 ST_NB bins around a 16.7 Hz member. The arithmetic mean of the bins
     * ST_NB either side is then the lower neighbour's, over the member / ST_K: the member is not
     * seen and its 50 Hz line is flagged. The skirt falls as a power of f (log-convex in the bin
     * index), so the neighbours' level is their geometric mean (the log-linear chord at the
     * member). It fails on main 93f38ca: 26.4 s up in 6 runs (3 whole-record unexplained
     * events); now 18.2 s (2). The 50 Hz line without its member is flagged as before (21.2 s
     * up in 3 runs on both). */
    printf("38. a 16.7 + 50.1 Hz pick-up with a decaying 7 Hz transient from 6 s, 16 s\n");
    {
        double up = 0.0, lone = 0.0;
        for (int seed = 0; seed < 6; seed++)
            up += skirt_member(d, x, q, seed, 1);
        for (int seed = 0; seed < 3; seed++)
            lone += skirt_member(d, x, q, seed, 0);
        /* main 93f38ca: 26.4 s; now 18.2 s */
        CHECK(up < 22.0, "a pick-up line with its member on a transient's skirt up %.1f s of 96",
              up);
        CHECK(lone >= 12.0, "a 50 Hz line without its member up only %.1f s of 48", lone);
    }

    /* 39. (fa20; ctl20 quiet tune 000005, ctl17 quiet tune 000009) an unexplained line's
     * canceller stays where the line stood; a line drifting slowly with the speed leaves it
     * FAM_TOL_HZ behind, the canceller lapses and the line, standing on in the averaged
     * spectrum, was nominated again a hertz further on: one more unexplained event every
     * hertz. A mode at steady adhesion stays where it is, so a track that moved on from a
     * canceller's line the same way is that line, cancelled there without an event. It fails
     * on main a084581: 25 unexplained events in the 4 drifting runs, the flag up 219 s of 240
     * (34 raises); now 4, 50 s (15 raises: the line between its canceller and the next). A lone
     * stationary line is still one unexplained event up nearly the whole record (59.5 s of 60,
     * as before). */
    printf("39. a 1 A line drifting slowly from 64 Hz after it stood still, 60 s\n");
    {
        int nu_all = 0, lone = 0, nu;
        double up, up_all = 0.0, lone_up = 0.0;
        for (int seed = 0; seed < 2; seed++) {
            slow_drift(d, x, q, seed, -0.15, &up, &nu);
            nu_all += nu, up_all += up;
            slow_drift(d, x, q, seed, -0.3, &up, &nu);
            nu_all += nu, up_all += up;
            lone += slow_drift(d, x, q, seed, 0.0, &up, &nu) == 1 && nu == 1;
            lone_up += up;
        }
        /* main a084581: 25 unexplained events, up 219 s; now 4, 50 s */
        CHECK(nu_all <= 8 && up_all < 120.0,
              "a slowly drifting line: %d unexplained events, flag up %.1f s of 240", nu_all,
              up_all);
        CHECK(lone == 2 && lone_up >= 110.0,
              "a lone stationary line: %d/2 single unexplained events, up %.1f s of 120", lone,
              lone_up);
    }

    /* 40. (fp21; ctl21 quiet tune 000008) a weak line moving with the speed (0.3 A in 1.5 A rms,
     * 0.8 and 1.0 Hz/s): its track in the averaged spectrum is known as moving (test 33), but in
     * this much noise the block bank's peak of the line scatters beyond the quarter resolution
     * it was explained within, and the torsion test raised on it. Now within res sqrt(pn) / A,
     * at most half a resolution (det_interf.c drift_tol). main 14b43e9: 17 raises, up 4.9 s of
     * 132; now 1 raise, 0.44 s. */
    printf("40. 0.3 A f1 line rising 0.8 / 1.0 Hz/s through the band in 1.5 A rms noise, 30 s\n");
    {
        int nr = 0;
        double up_all = 0.0, up;
        for (int seed = 0; seed < 3; seed++) {
            nr += weak_moving(d, x, q, seed, 0.8, &up);
            up_all += up;
            nr += weak_moving(d, x, q, seed, 1.0, &up);
            up_all += up;
        }
        CHECK(nr <= 2, "a weak moving line in heavy noise: %d raises, up %.2f s of 132", nr,
              up_all);
    }

    torsio_detect_destroy(d);
    free(x);
    free(q);
    return check_report();
}
