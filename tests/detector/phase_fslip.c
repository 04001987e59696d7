/* The stator-frequency slip cue (detect/det_fslip.c) behind the phase transform, as torsio detect
 * --phases runs them (f1 handed to the detector every 10 ms). Synthesised phase currents of the
 * default drive at 5 kHz, i1d 320 A, i1q 600 A, 0.5 A rms noise per phase, f1 from 20 Hz:
 *   - an adhesion drop as the phase currents show it (our 8 kHz tune set, /work/data/phase7): the
 *     rotor spins up, f1 rising by 2.3 Hz within 40 ms and then at 10 Hz/s (wheel acceleration
 *     about 15 m/s^2, then 4.4 m/s^2: the embedded drive's loco alone manages 2.9), while the
 *     transform's i1q RISES by 15 A for 60 ms (the controller's i1d runs up 3-5 times more than
 *     its i1q sags): a slip flag within 0.1 s of the drop; without f1 handed over (the i1q cues
 *     alone, as on main) none within 0.3 s;
 *   - normal running: f1 ramping at 2 Hz/s (0.6 m/s^2), a torque step 600 -> 300 A and back
 *     through a 150 Hz loop: no slip flag; and steps 600 -> 100 A and 600 -> 0 A and back: no
 *     slip flag (FSLIP_DQ, FSLIP_HOLD: at such a step the transform's f1 swings for tens of ms,
 *     and flagged a slip before).
 * The stator frequency is the rotor's electrical frequency plus the slip frequency, which follows
 * i1q: (R2 / L2) i1q / (2 pi id0), 0.92 Hz at 860 A for the default drive (synthesised so). */
#include "check.h"
#include "phase_synth.h"
#include "torsio/detect.h"
#include "torsio/phase.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define FS  5000.0
#define DUR 8.0

/* f1 [Hz] and its angle: f0 + f1_dot t (f0 0: 20 Hz); at t_drop a spin-up of jump Hz (0: 2.3)
 * over 40 ms (raised cosine), then f1 rising at 10 Hz/s more, or (settle) at f1_dot again: the
 * wheel at its new stable creep. */
typedef struct scase {
    double f1_dot, t_drop, t_step, step_A; /* the step: to 600 + step_A at t_step for 1 s */
    double f0, jump;
    int settle;
    int fall;  /* the jump (and the run on) downwards: f1 falls (a wheel sliding when braking, or,
                 motoring, its creep coming back) */
    int brake; /* regenerative braking: i1q -600 A (and the transform told so) */
} scase;

/* the default drive's slip frequency per ampere of i1q [Hz/A]: R2 / L2 / (2 pi id0), L2 = Lh +
 * L2s, id0 = psi2_ref / Lh */
#define SLIP_HZ_PER_A (0.019 / (0.00843 + 0.000396) / (2.0 * M_PI * (2.7 / 0.00843)))

static double f1_at(const scase *c, double t)
{
    double f = (c->f0 > 0.0 ? c->f0 : 20.0) + c->f1_dot * t, j = c->jump > 0.0 ? c->jump : 2.3;
    if (c->t_drop >= 0.0 && t > c->t_drop) {
        double u = t - c->t_drop;
        f += (c->fall ? -1.0 : 1.0) * (u < 0.04 ? j * 0.5 * (1.0 - cos(M_PI * u / 0.04))
                                                : j + (c->settle ? 0.0 : 10.0 * (u - 0.04)));
    }
    return f;
}

/* Slip raise times (s) of transform + detector on case c, f1 handed over or not; returns the
 * first slip raise, or -1. */
/* the confidence of the first slip event first_slip() saw raised */
static double first_conf = -1.0;

static double first_slip(const scase *c, int hand_f1)
{
    long n = (long)(DUR * FS);
    float *abc = malloc((size_t)n * 3 * sizeof *abc), *dq = malloc((size_t)n * 2 * sizeof *dq);
    float *iq = malloc((size_t)n * sizeof *iq), *f1 = malloc((size_t)n * sizeof *f1);
    psynth ps = {12345};
    double th = 0.3, loop = 0.0, a = 1.0 - exp(-2.0 * M_PI * 150.0 / FS);
    for (long k = 0; k < n; k++) {
        double t = (double)k / FS;
        double cmd = c->t_step >= 0.0 && t >= c->t_step && t < c->t_step + 1.0 ? c->step_A : 0.0;
        loop += a * (cmd - loop);
        double q = (c->brake ? -600.0 : 600.0) + loop;
        if (c->t_drop >= 0.0 && t > c->t_drop && t < c->t_drop + 0.06)
            q += (c->brake ? -15.0 : 15.0) * sin(M_PI * (t - c->t_drop) / 0.06);
        th += 2.0 * M_PI * (f1_at(c, t) + SLIP_HZ_PER_A * q) / FS;
        ps_frame(&ps, th, 1, 320.0, q, 0.5, 3, abc + 3 * k);
    }
    torsio_phase_config pc;
    torsio_phase_config_default(&pc);
    pc.sample_rate = FS;
    pc.braking = c->brake;
    torsio_phase *p = torsio_phase_create(&pc, NULL);
    torsio_phase_process(p, abc, (size_t)n, dq, f1);
    torsio_phase_destroy(p);
    for (long k = 0; k < n; k++)
        iq[k] = dq[2 * k + 1];
    torsio_detect_config dc;
    torsio_detect_config_default(&dc);
    dc.sample_rate = FS;
    int err = 0;
    torsio_detector *d = torsio_detect_create(&dc, &err);
    CHECK(d != NULL, "detector: %s", torsio_detect_strerror(err));
    double first = -1.0;
    long step = (long)(FS / 100.0);
    torsio_event ev[32];
    size_t cnt = 0;
    for (long k = 0; d && k < n; k += step) {
        if (hand_f1)
            torsio_detect_set_stator_hz(d, f1[k]);
        torsio_detect_process(d, iq + k, (size_t)(n - k < step ? n - k : step), ev, 32, &cnt);
        for (size_t j = 0; j < cnt; j++)
            if (ev[j].kind == TORSIO_EV_SLIP && ev[j].phase == TORSIO_EV_RAISED && first < 0.0) {
                first = (double)ev[j].start / FS;
                first_conf = ev[j].confidence;
            }
    }
    torsio_detect_destroy(d);
    free(abc);
    free(dq);
    free(iq);
    free(f1);
    return first;
}

int main(void)
{
    scase drop = {2.0, 5.0, -1.0, 0.0, 0.0, 0.0, 0, 0, 0};
    double t = first_slip(&drop, 1), t0 = first_slip(&drop, 0);
    printf("spin-up at 5 s, i1q rising 15 A: slip raised at %.3f s with f1 handed over, %.3f s "
           "without\n",
           t, t0);
    CHECK(t >= 5.0 && t <= 5.1, "spin-up: slip raised at %.3f s (want 5.0 .. 5.1)", t);
    first_slip(&drop, 1);
    /* raised from f1 alone: its confidence is the cue's (|a| over 1.2 a_max for two means,
     * 1 - exp(-2) = 0.86 at the limit), not the i1q cues' zero */
    printf("spin-up: the slip event's confidence %.3f\n", first_conf);
    CHECK(first_conf >= 0.8 && first_conf <= 1.0,
          "spin-up: slip raised from f1 with confidence %.3f (want 0.8 .. 1)", first_conf);
    CHECK(t0 < 0.0 || t0 > 5.3, "without f1 the i1q cues alone: %.3f s", t0);
    /* A slip label is a creep past its adhesion curve's peak, not a spin-up (round 15). At 60 Hz
     * (19 m/s on the default drive) the driest curve peaks at a slip velocity of 0.036 x 19 m/s =
     * 0.68 m/s, 2.1 Hz of f1: a wheel that gains 1.5 Hz (0.48 m/s) within 40 ms and then runs on
     * at its new creep (an adhesion drop the new curve still carries; the protection tripping on
     * the acceleration) passed no peak and raises no slip (the cue before round 15 did: 12 m/s^2
     * over its limit for three means). The same spin-up running on (2.3 Hz, then 10 Hz/s) is past
     * that peak within the 40 ms and is flagged as at 20 Hz. */
    scase settle = {2.0, 5.0, -1.0, 0.0, 60.0, 1.5, 1, 0, 0};
    double ts = first_slip(&settle, 1);
    printf("spin-up of 0.48 m/s at 19 m/s that settles: first slip %.3f s\n", ts);
    CHECK(ts < 0.0, "spin-up short of every adhesion peak: slip raised at %.3f s", ts);
    scase run60 = {2.0, 5.0, -1.0, 0.0, 60.0, 0.0, 0, 0, 0};
    double tr = first_slip(&run60, 1);
    printf("spin-up running on at 19 m/s: slip raised at %.3f s\n", tr);
    CHECK(tr >= 5.0 && tr <= 5.1, "spin-up past the peak at 19 m/s: slip raised at %.3f s", tr);
    /* The wheel's acceleration counts in the direction its torque drives it (round 16): motoring,
     * f1 falling by 2.3 Hz within 40 ms and settling (0.74 m/s at 6.4 m/s, 18 m/s^2: over the
     * limit and past the least peak, 0.23 m/s, had it been a spin-up) is the creep coming back,
     * the adhesion returning or the torque cut after a slip: no slip (the cue before round 16
     * flagged it at 5.0 s). Braking at -600 A, the same fall running on is the wheel sliding:
     * flagged as the spin-up is. */
    scase back = {2.0, 5.0, -1.0, 0.0, 0.0, 0.0, 1, 1, 0};
    double tb = first_slip(&back, 1);
    printf("motoring, f1 falling 2.3 Hz within 40 ms and settling: first slip %.3f s\n", tb);
    CHECK(tb < 0.0, "motoring, the creep coming back: slip raised at %.3f s", tb);
    scase slide = {-2.0, 5.0, -1.0, 0.0, 0.0, 0.0, 0, 1, 1};
    double tl = first_slip(&slide, 1);
    printf("braking, f1 falling 2.3 Hz within 40 ms, then 10 Hz/s: slip raised at %.3f s\n", tl);
    CHECK(tl >= 5.0 && tl <= 5.1, "braking, the wheel sliding: slip raised at %.3f s", tl);
    const double steps[3] = {-300.0, -500.0, -600.0};
    for (int i = 0; i < 3; i++) {
        scase quiet = {2.0, -1.0, 3.0, steps[i], 0.0, 0.0, 0, 0, 0};
        double q = first_slip(&quiet, 1);
        printf("f1 ramp 2 Hz/s, torque step 600 -> %.0f -> 600 A: first slip %.3f s\n",
               600.0 + steps[i], q);
        CHECK(q < 0.0, "normal running, step to %.0f A: slip raised at %.3f s", 600.0 + steps[i],
              q);
    }
    return check_report();
}
