/* The torsion event's reported amplitude and frequency (detect/det_events.c, det_decide.c): the
 * peak of the amplitude at the event's own frequency over min_duration, over the windows without
 * a transient block where the oscillation shows in them, and the frequency. Synthesised i1q: 800 A
 * DC, white noise, an oscillation at the default drive's wheelset mode growing at 1.8 /s from 0.05
 * A to a known peak of 0.6 A and decaying at 1 /s after it (self-excitation, slip evidence: the
 * slip context, where a transient block is decided on), and two commanded ramp downs of 300 A in
 * 30 ms inside the event, as the protection's torque cuts are. A ramp corner's spectrum over the
 * band is what base13 reported as the oscillation (2.96 A at 50.2 Hz on one of these); without the
 * ramps the same oscillation reads its peak either way; the frequency is the phase advance over
 * the hops clear of the ramps (round 14). Last, with the stator frequency given, the axle torque
 * through the gain at the f1 of the moment the amplitude was taken, not of the clear. */
#include "check.h"
#include "synth.h"
#include "torsio/modes.h"

#define FS  5000.0
#define CAP 256

static torsio_event ev[CAP];

/* i1q per axle torque [A/(N m)] with the current loop open, from the machine alone: the back-EMF
 * p_p (Lh / L2) psi2 w_R over the transient impedance Rs + s sigma L1 at the wheelset mode of the
 * drive with its loop (s its eigenvalue), per axle torque through the mode's rotor speed */
static double open_loop_gain(const torsio_drive *d)
{
    torsio_op op;
    torsio_op_free(&op);
    op.electrical = 1;
    torsio_modes m;
    if (torsio_modes_compute(d, &op, &m, NULL, 0) != 0 || m.wheelset < 0)
        return NAN;
    const double L2 = d->Lh + d->L2s, k = d->Lh / L2, w = 2.0 * M_PI * m.mode[m.wheelset].freq;
    const double re = d->R1 + k * k * d->R2 + m.mode[m.wheelset].sigma * torsio_drive_sigma_L1(d);
    return m.rotor_per_axle * d->p_p * k * d->psi2_ref / hypot(re, w * torsio_drive_sigma_L1(d));
}

/* the first torsion event raised in [3, 6) s: its CLEARED report; 0 if none */
static int first_event(size_t ne, torsio_event *out)
{
    uint64_t id = 0;
    int raised = 0;
    for (size_t i = 0; i < ne; i++) {
        if (ev[i].kind != TORSIO_EV_TORSION)
            continue;
        if (!raised && ev[i].phase == TORSIO_EV_RAISED && ev[i].start >= 3 * FS &&
            ev[i].start < 6 * FS) {
            raised = 1;
            id = ev[i].id;
        }
        if (raised && ev[i].phase == TORSIO_EV_CLEARED && ev[i].id == id) {
            *out = ev[i];
            return 1;
        }
    }
    return 0;
}

/* x as float into q, the detector reset and run on it: the number of events in ev */
static size_t run_synth(torsio_detector *d, const double *x, float *q, size_t n, uint64_t seed)
{
    for (size_t i = 0; i < n; i++)
        q[i] = (float)x[i];
    torsio_detect_reset(d);
    return run_det(d, q, n, 1, 4096, seed, ev, CAP);
}

/* Adds to x an oscillation at f growing at g from b0 at t0 to 1 A and decaying at decay [1/s]
 * after, passes it through a 150 Hz current loop, runs the detector on it; its first event in
 * [3, 6) s into e: 0 if none */
static int ringing_event(torsio_detector *d, double *x, float *q, size_t n, double f, double b0,
                         double g, double t0, double decay, uint64_t seed, torsio_event *e)
{
    const double tq = t0 + log(1.0 / b0) / g;
    synth_osc(x, n, FS, f, b0, g, t0, tq - t0, 0.0, 0.0);
    synth_osc(x, n, FS, f, 1.0, -decay, tq, 10.0 - tq, 0.0, 2.0 * M_PI * f * (tq - t0));
    synth_loop(x, n, FS, 150.0);
    for (size_t i = 0; i < n; i++)
        q[i] = (float)x[i];
    torsio_detect_reset(d);
    return first_event(run_det(d, q, n, 1, 4096, seed, ev, CAP), e);
}

int main(void)
{
    torsio_drive dd;
    torsio_drive_default(&dd);
    torsio_modes md;
    CHECK(torsio_modes_compute(&dd, NULL, &md, NULL, 0) == 0 && md.wheelset >= 0, "modes");
    const double f = md.mode[md.wheelset].freq;
    const double a0 = 0.05, g = 1.8, ap = 0.6, tp = 3.0 + log(ap / a0) / g;
    const size_t n = (size_t)(10 * FS);
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    CHECK(d != NULL, "create: %s", torsio_detect_strerror(err));
    if (!d || !x || !q)
        return check_report();
    for (int ramps = 1; ramps >= 0; ramps--)
        for (uint64_t seed = 13540; seed < 13543; seed++) {
            rng r = {seed};
            synth_base(x, n, 800.0, 0.5, &r);
            synth_osc(x, n, FS, f, a0, g, 3.0, tp - 3.0, 0.0, 0.0);
            synth_osc(x, n, FS, f, ap, -1.0, tp, 10.0 - tp, 0.0, 2.0 * M_PI * f * (tp - 3.0));
            if (ramps) {
                synth_ramp(x, n, FS, tp + 0.1, 0.03, -300.0);
                synth_ramp(x, n, FS, tp + 0.5, 0.03, -300.0);
            }
            for (size_t i = 0; i < n; i++)
                q[i] = (float)x[i];
            torsio_detect_reset(d);
            size_t ne = run_det(d, q, n, 1, 4096, seed, ev, CAP);
            torsio_event e;
            int got = first_event(ne, &e);
            printf("  seed %llu, %s: %s amp %.3f A (%.3f), %.2f Hz (%.2f)\n",
                   (unsigned long long)seed, ramps ? "two ramp downs" : "no ramp",
                   got ? "event" : "no event", got ? e.amp_A : NAN, ap, got ? e.freq_hz : NAN, f);
            CHECK(got, "seed %llu ramps %d: the oscillation flagged", (unsigned long long)seed,
                  ramps);
            if (!got)
                continue;
            /* the peak within 25 % (noise, the min_duration average's lag on a growing envelope);
             * the frequency within 0.5 Hz (issue 7's goal for oscillations of 0.5 s and more),
             * the ramps' too: the phase advance over the hops clear of a ramp's samples (round
             * 14: 52.87-52.90 Hz); the clean blocks' averaged spectrum read 53.7 Hz here (the
             * block after a ramp's last transient block still holds its tail), the phase
             * advance over every pair 51.6 Hz (a ramp turns each bin by the bin's own frequency) */
            CHECK_REL(e.amp_A, ap, 0.25, "reported amplitude");
            CHECK_NEAR(e.freq_hz, f, 0.5, "reported frequency");
        }
    /* With the stator frequency given, the axle torque through the loop's gain at the f1 of the
     * moment the amplitude was taken: 0.6 A for 0.6 s, then decaying at 1.5 /s (its peak before
     * 2.7 s) with f1 20 Hz, switched to 180 Hz at 3.2 s (field weakening: 0.0314 against 0.0371
     * A per kN m, torsio modes --electrical --f1) before the flag clears; base13 divided by the
     * gain at the clear, 18 % high */
    {
        double g20 = torsio_modes_current_at_f1(&dd, &md, 20.0, NULL);
        double g180 = torsio_modes_current_at_f1(&dd, &md, 180.0, NULL);
        CHECK(g20 > 1.1 * g180, "the gain falls with f1: %g, %g A per N m", g20, g180);
        rng r = {13545};
        synth_base(x, n, 800.0, 0.5, &r);
        synth_osc(x, n, FS, f, ap, 0.0, 2.0, 0.6, 0.05, 0.0);
        synth_osc(x, n, FS, f, ap, -1.5, 2.6, 1.0, 0.0, 2.0 * M_PI * f * 0.6);
        for (size_t i = 0; i < n; i++)
            q[i] = (float)x[i];
        torsio_detect_reset(d);
        size_t i0 = (size_t)(3.2 * FS), ne = 0, got = 0;
        CHECK(torsio_detect_set_stator_hz(d, 20.0) == 0, "set f1");
        torsio_detect_process(d, q, i0, ev, CAP, &got);
        ne += got;
        CHECK(torsio_detect_set_stator_hz(d, 180.0) == 0, "set f1");
        torsio_detect_process(d, q + i0, n - i0, ev + ne, CAP - ne, &got);
        ne += got;
        torsio_detect_flush(d, ev + ne, CAP - ne, &got);
        ne += got;
        torsio_event e = {0};
        int ok = 0;
        for (size_t i = 0; i < ne; i++)
            if (ev[i].kind == TORSIO_EV_TORSION && ev[i].phase == TORSIO_EV_CLEARED &&
                ev[i].start < 3.2 * FS && !ok) {
                e = ev[i];
                ok = 1;
            }
        printf("  f1 20 -> 180 Hz: %s, end %.2f s, amp %.3f A, axle %.2f kN m (amp / gain at 20 Hz "
               "%.2f, at 180 Hz %.2f)\n",
               ok ? "event" : "no event", ok ? (double)e.end / FS : NAN, ok ? e.amp_A : NAN,
               ok ? e.axle_kNm : NAN, ok ? e.amp_A / g20 / 1e3 : NAN,
               ok ? e.amp_A / g180 / 1e3 : NAN);
        CHECK(ok && e.end > 3.2 * FS, "an event raised before the switch, cleared after it");
        if (ok) /* the detector's table is linear in f1 between 13 points */
            CHECK_REL(e.axle_kNm, e.amp_A / g20 / 1e3, 0.03, "axle torque through the gain then");
    }
    /* Inside a loop-open runaway (round 14): |i1q| falls 400 A over 0.1 s at 3 s as the current
     * loop loses i1q at the voltage limit and climbs back at 150 A/s for 0.4 s, then 20 A/s (the
     * loop-open runaway cue, det_slip.c, holds from ~1 s after the fall), and the oscillation
     * grows from 4.3 s at 1.8 /s to 1 A. With the loop open i1q carries 3-10 x the closed
     * loop's current per axle torque, so the event reports TORSIO_EVD_LOOP_OPEN and its axle
     * torque through the open loop's gain (round 16, det_open_gain: the back-EMF over the
     * machine's transient impedance; base15 reported it unknown, NaN, and base14 divided by the
     * closed loop's gain, 3-4 x high), amp_A still i1q's. The same oscillation on a steady 860
     * A: the axle torque through the closed loop's gain, not marked. Last (round 15, fall = 2),
     * the same runaway with the oscillation already ringing at the fall: 0.3 A at 3 s growing at
     * 1.8 /s to 1 A at 3.67 s, then decaying at 1 /s. Its peak is taken while the fall is under
     * way, before the cue recognises the runaway; the event is still up when it does, so that
     * amplitude too was the open loop's and takes the open loop's gain (base15 reported it
     * through the closed loop's gain). Then (round 21, fall = 3) the same ringing oscillation
     * decaying at 8 /s on a 600 A fall that climbs back 56 A within the protection's hold (280
     * A/s for 0.25 s, then 20 A/s; ctl21 tune runaways 43-97 A): the flag clears at ~4.2 s, before
     * the cue takes the fall for the loop open, but the climb exceeds a closed loop's sag (50 A,
     * det_plan.c closed_loop_sag), which a held reference cannot: the loop is taken open for the
     * report (base21: the closed loop's gain, not marked; ctl21 tune 000098, 000080). The same
     * fall held at its bottom (fall = 4: a commanded hold, no climb back), and a cut of all 860 A
     * climbing back the same way (fall = 5: the reference cut to no torque and ramped up, which
     * needs no voltage): the loop stays closed for the report. */
    const double g_open = open_loop_gain(&dd);
    printf("  open loop's gain %.4f A per kN m, closed %.4f\n", 1e3 * g_open, 1e3 * md.iq_per_axle);
    CHECK(g_open > 3.0 * md.iq_per_axle, "the open loop's gain over 3 x the closed loop's");
    for (int fall = 5; fall >= 0; fall--) {
        rng r = {13546};
        synth_base(x, n, 860.0, 0.5, &r);
        if (fall)
            for (size_t i = (size_t)(3.0 * FS); i < n; i++) {
                const double t = (double)i / FS - 3.0, u = t < 0.1 ? t / 0.1 : 1.0;
                x[i] -= (fall == 5 ? 860.0 : fall >= 3 ? 600.0 : 400.0) * u * u * (3.0 - 2.0 * u);
                if (t > 0.1 && fall >= 3 && fall != 4) /* 56 A within the hold */
                    x[i] += 280.0 * fmin(t - 0.1, 0.25) + 20.0 * fmax(t - 0.35, 0.0);
                else if (t > 0.1 && fall != 4)
                    x[i] += 150.0 * fmin(t - 0.1, 0.4) + 20.0 * fmax(t - 0.5, 0.0);
            }
        torsio_event e = {0};
        int got = ringing_event(d, x, q, n, f, fall >= 2 ? 0.3 : a0, g, fall >= 2 ? 3.0 : 4.3,
                                fall >= 3 ? 8.0 : 1.0, 13546, &e);
        const char *what = fall == 5   ? "cut to zero, cleared before the cue"
                           : fall == 4 ? "fall held, cleared before the cue"
                           : fall == 3 ? "runaway, cleared before the cue"
                           : fall == 2 ? "runaway, ringing at the fall"
                           : fall      ? "runaway"
                                       : "steady";
        printf("  %s: %s at %.2f-%.2f s, amp %.3f A, axle %.2f kN m, loop_open %d\n", what,
               got ? "event" : "no event", got ? (double)e.start / FS : NAN,
               got ? (double)e.end / FS : NAN, got ? e.amp_A : NAN, got ? e.axle_kNm : NAN,
               got ? (e.detail & TORSIO_EVD_LOOP_OPEN) != 0 : -1);
        CHECK(got, "%s: the oscillation flagged", what);
        if (!got)
            continue;
        CHECK(isfinite(e.amp_A) && e.amp_A > 0.5, "%s: amp_A reported", what);
        if (fall && fall < 4) {
            CHECK(e.detail & TORSIO_EVD_LOOP_OPEN, "%s: the loop marked open", what);
            CHECK_REL(e.axle_kNm, e.amp_A / g_open / 1e3, 0.03,
                      "runaway: axle torque through the open loop's gain");
        } else
            CHECK(isfinite(e.axle_kNm) && !(e.detail & TORSIO_EVD_LOOP_OPEN),
                  "%s: axle torque through the gain, the loop closed", what);
    }
    /* The runaway ends (est17): the same fall and climb, the oscillation ringing at the fall
     * (0.3 A at 3 s growing at 1.8 /s to 1 A, then decaying at 0.3 /s), re-slips stepping |i1q|
     * by 20 A over 20 ms every 30-70 ms while the loop is open (a transient block after another,
     * as in ctl17's t14-drive runaways), and at 5.6 s |i1q| returns to its level over 0.2 s (the
     * wheels grip again, the loop closes). The clean windows' peak is then taken after the
     * return, on what is left of the oscillation, with the loop closed; every window's peak
     * inside the open stretch. The event reports the latter through the open loop's gain, marked
     * open (base17: the clean windows' 0.41 A through the closed loop's gain, 10.8 kN m, not
     * marked; now 0.76 A, 6.4 kN m). */
    {
        rng r = {13547};
        synth_base(x, n, 860.0, 0.5, &r);
        for (size_t i = (size_t)(3.0 * FS); i < n; i++) {
            const double t = (double)i / FS - 3.0, u = t < 0.1 ? t / 0.1 : 1.0;
            const double v = t < 2.6 ? 0.0 : t < 2.8 ? (t - 2.6) / 0.2 : 1.0;
            const double climb =
                t > 0.1 ? 150.0 * fmin(t - 0.1, 0.4) + 20.0 * fmax(t - 0.5, 0.0) : 0.0;
            const double down = 400.0 * u * u * (3.0 - 2.0 * u) - climb; /* below the level */
            x[i] -= down * (1.0 - v * v * (3.0 - 2.0 * v));
        }
        /* the re-slips inside the open stretch: steps of 30 A up and down every 30-70 ms */
        double sgn = 1.0;
        for (double t = 3.2; t < 5.5; t += 0.03 + 0.04 * rng_unif(&r), sgn = -sgn)
            synth_ramp(x, n, FS, t, 0.02, 20.0 * sgn);
        torsio_event e = {0};
        int got = ringing_event(d, x, q, n, f, 0.3, g, 3.0, 0.3, 13547, &e);
        printf("  runaway, returned: %s at %.2f-%.2f s, amp %.3f A, axle %.2f kN m, loop_open %d\n",
               got ? "event" : "no event", got ? (double)e.start / FS : NAN,
               got ? (double)e.end / FS : NAN, got ? e.amp_A : NAN, got ? e.axle_kNm : NAN,
               got ? (e.detail & TORSIO_EVD_LOOP_OPEN) != 0 : -1);
        CHECK(got && e.end > 6.0 * FS, "returned: the oscillation flagged past the return");
        if (got) {
            CHECK(e.amp_A > 0.6, "returned: the open stretch's peak reported, not the clean one");
            CHECK(e.detail & TORSIO_EVD_LOOP_OPEN, "returned: the loop marked open");
            CHECK_REL(e.axle_kNm, e.amp_A / g_open / 1e3, 0.03,
                      "returned: axle torque through the open loop's gain");
        }
    }
    /* The frequency of a long event in noise (est18): the same growing oscillation to 0.8 A,
     * decaying at 0.3 /s, four commanded ramp downs of 300 A 0.4 s apart, in 2 A rms of noise.
     * The noise keeps the hops' products from turning together to FP_COH (det_decide.c), so
     * base18 reported the averaged spectrum's peak instead, 0.58 Hz off on seed 18500's first
     * event (1.7 s) and 0.57 Hz on 18502's second; over that many pairs the phase advance's
     * standard error is within what FP_COH allows over min_duration of pairs, and it is taken
     * (0.39, 0.39 Hz off). Every event of 0.5 s or more within 0.5 Hz: issue 7's goal. */
    for (uint64_t seed = 18500; seed < 18504; seed++) {
        rng r = {seed};
        const double a8 = 0.8, t8 = 3.0 + log(a8 / a0) / g;
        synth_base(x, n, 800.0, 2.0, &r);
        synth_osc(x, n, FS, f, a0, g, 3.0, t8 - 3.0, 0.0, 0.0);
        synth_osc(x, n, FS, f, a8, -0.3, t8, 10.0 - t8, 0.0, 2.0 * M_PI * f * (t8 - 3.0));
        for (int k = 0; k < 4; k++)
            synth_ramp(x, n, FS, t8 + 0.1 + 0.4 * k, 0.03, -300.0);
        size_t ne = run_synth(d, x, q, n, seed);
        int nlong = 0;
        for (size_t i = 0; i < ne; i++) {
            const torsio_event *e = &ev[i];
            if (e->kind != TORSIO_EV_TORSION || e->phase != TORSIO_EV_CLEARED ||
                e->end - e->start < (int64_t)(0.5 * FS))
                continue;
            nlong++;
            printf("  noise 2 A, seed %llu: %.2f-%.2f s, %.3f Hz (%.3f)\n",
                   (unsigned long long)seed, (double)e->start / FS, (double)e->end / FS, e->freq_hz,
                   f);
            CHECK(fabs(e->freq_hz - f) <= 0.5, "seed %llu, event at %.2f s: %.3f Hz, the mode %.3f",
                  (unsigned long long)seed, (double)e->start / FS, e->freq_hz, f);
        }
        CHECK(nlong > 0, "seed %llu: the oscillation flagged for 0.5 s or more",
              (unsigned long long)seed);
    }
    /* A flag raised as the oscillation ends (est20): a 0.15 s burst of 0.45 A at the mode, then a
     * weaker tone (0.16 A) at 61 Hz, 8 Hz above it, from the burst's end on. The raising blocks'
     * candidates are the mode's; after the raise the band's strongest peak is the 61 Hz tone, so
     * the raised blocks' window of candidate weight and their estimates sat there, and base20
     * reported 60.5-60.6 Hz for the mode's flag on seeds 20500-20501 (ctl20 tune 000046: 69.6 Hz
     * for a 60.4 Hz mode). The raising blocks' weight counts in their own window for the report
     * (det_events.c raise_window): the mode's frequency within 0.5 Hz. */
    for (uint64_t seed = 20500; seed < 20502; seed++) {
        rng r = {seed};
        synth_base(x, n, 800.0, 0.5, &r);
        synth_osc(x, n, FS, f, 0.45, 0.0, 3.0, 0.15, 0.02, 0.0);
        synth_osc(x, n, FS, 61.0, 0.16, 0.0, 3.15, 6.85, 0.02, 0.0);
        size_t ne = run_synth(d, x, q, n, seed);
        int nev = 0;
        for (size_t i = 0; i < ne; i++) {
            const torsio_event *e = &ev[i];
            if (e->kind != TORSIO_EV_TORSION || e->phase != TORSIO_EV_CLEARED ||
                e->start < (int64_t)(3.0 * FS) || e->start > (int64_t)(3.5 * FS))
                continue;
            nev++;
            printf("  burst ending at the raise, seed %llu: %.2f-%.2f s, %.3f Hz (%.3f)\n",
                   (unsigned long long)seed, (double)e->start / FS, (double)e->end / FS, e->freq_hz,
                   f);
            CHECK(fabs(e->freq_hz - f) <= 0.5, "seed %llu, the burst's flag at %.2f s: %.3f Hz",
                  (unsigned long long)seed, (double)e->start / FS, e->freq_hz);
        }
        CHECK(nev == 1, "seed %llu: the burst flagged once (%d)", (unsigned long long)seed, nev);
    }
    torsio_detect_destroy(d);
    free(x);
    free(q);
    return check_report();
}
