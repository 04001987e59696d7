/* The torsion limit in A follows the current loop actually running (detect/det_plan.c,
 * docs/model.md §4.2): with the stator frequency f1 given (torsio_detect_set_stator_hz) the
 * axle-torque limit is converted through the loop's i1q per axle torque at that f1, and so is the
 * reported axle torque (the reference i1q* given, null while i1q strays from it further than a
 * closed loop can: the loop open at the voltage limit). The drive is one where the gain falls much with f1: ideal orientation, a
 * 100 Hz loop, 3 ms speed lag, decoupling from the references (the cross-coupling W_k sigma L1
 * cuts i1q per kN m to 0.62 at 96 Hz and 0.39 at 150 Hz). Tones synthesised at the wheelset mode,
 * white noise, no quantiser. */
#include "check.h"
#include "synth.h"
#include "torsio/modes.h"

#define FS  5000.0
#define CAP 64

static torsio_event ev[CAP];

static torsio_detector *make(const torsio_drive *dv)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.drive = dv;
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d) {
        fprintf(stderr, "create: %s\n", torsio_detect_strerror(err));
        exit(1);
    }
    return d;
}

/* 8 s of 860 A DC and 0.2 A rms white noise with a tone of amplitude a at f from 2 s for 4 s;
 * the detector reset, given f1 (NaN: none), run in chunks; returns the events */
static size_t run_tone(torsio_detector *d, double f, double a, double f1, long chunk, float *q,
                       double *x, uint64_t seed)
{
    size_t n = (size_t)(8 * FS);
    rng r = {seed};
    synth_base(x, n, 860, 0.2, &r);
    synth_osc(x, n, FS, f, a, 0.0, 2.0, 4.0, 0.05, 1.0);
    for (size_t i = 0; i < n; i++)
        q[i] = (float)x[i];
    torsio_detect_reset(d);
    CHECK(torsio_detect_set_stator_hz(d, f1) == 0, "set f1 %g", f1);
    return run_det(d, q, n, 1, chunk, seed, ev, CAP);
}

/* the torsion raises in [2, 6.5) s; *axle receives the first one's cleared axle torque */
static int raises(size_t ne, double *axle)
{
    int nr = 0;
    uint64_t id = 0;
    *axle = NAN;
    for (size_t i = 0; i < ne; i++) {
        if (ev[i].kind != TORSIO_EV_TORSION)
            continue;
        if (ev[i].phase == TORSIO_EV_RAISED && ev[i].start >= 2 * FS && ev[i].start < 6.5 * FS &&
            nr++ == 0)
            id = ev[i].id;
        if (ev[i].phase == TORSIO_EV_CLEARED && nr && ev[i].id == id && !isfinite(*axle))
            *axle = ev[i].axle_kNm;
    }
    return nr;
}

int main(void)
{
    torsio_drive dv;
    torsio_drive_default(&dv);
    dv.ideal_orient = 1;
    dv.f_bw_i = 100.0;
    dv.tau_speed = 0.003;
    dv.decouple_measured = 0;
    torsio_op op;
    torsio_op_free(&op);
    op.electrical = 1;
    torsio_modes m;
    CHECK(torsio_modes_compute(&dv, &op, &m, NULL, 0) == 0 && m.wheelset >= 0, "modes");
    double fm = m.mode[m.wheelset].freq, g0 = m.iq_per_axle;
    double fv = torsio_drive_voltage_limit_hz(&dv, torsio_drive_id_rated(&dv), 0.0);
    double genv = g0;
    for (int j = 0; j <= 600; j++) {
        double g = torsio_modes_current_at_f1(&dv, &m, fv * j / 600.0, NULL);
        genv = g < genv ? g : genv;
    }
    const double F1 = 150.0;
    double g150 = torsio_modes_current_at_f1(&dv, &m, F1, NULL);
    printf("mode %.2f Hz; i1q per kN m: standstill %.5f A, least over f1 0 .. %.1f Hz %.5f A, at "
           "f1 %.0f Hz %.5f A\n",
           fm, 1e3 * g0, fv, 1e3 * genv, F1, 1e3 * g150);
    CHECK(genv < 0.7 * g0 && g150 < 0.8 * genv, "the drive's loop gain falls with f1");

    torsio_detector *d = make(&dv);
    size_t n = (size_t)(8 * FS);
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n);
    double axle;
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    double lim_kNm = c.min_axle_kNm;

    /* (a) f1 given: a tone 1.4 x the limit at f1 = 150 Hz (0.55 x the standstill limit) is
     * flagged with f1 given and its axle torque is the loop's at f1; without f1, or at f1 = 0
     * (standstill), it stays under the limit */
    double a = 1.4 * lim_kNm * 1e3 * g150;
    size_t ne = run_tone(d, fm, a, F1, 4096, q, x, 11);
    int nr = raises(ne, &axle);
    printf("  %.3f A, f1 %.0f Hz: %d raise(s), axle %.2f kN m (true %.2f)\n", a, F1, nr, axle,
           1.4 * lim_kNm);
    CHECK(nr == 1, "1.4 x the limit at f1 %.0f Hz flagged once: %d", F1, nr);
    CHECK_REL(axle, 1.4 * lim_kNm, 0.06, "axle torque through the loop at f1");
    ne = run_tone(d, fm, a, NAN, 4096, q, x, 11);
    nr = raises(ne, &axle);
    CHECK(nr == 0, "without f1 (limit %.3f A) a %.3f A tone is not flagged: %d", 5e3 * g0, a, nr);
    ne = run_tone(d, fm, a, 0.0, 4096, q, x, 11);
    nr = raises(ne, &axle);
    CHECK(nr == 0, "at f1 0 (limit %.3f A) a %.3f A tone is not flagged: %d", 5e3 * g0, a, nr);
    /* any chunking gives the same events with f1 given */
    {
        static torsio_event ref[CAP];
        size_t n1 = run_tone(d, fm, a, F1, 4096, q, x, 12);
        memcpy(ref, ev, sizeof(torsio_event) * n1);
        size_t n2 = run_tone(d, fm, a, F1, -777, q, x, 12);
        int same = n1 == n2;
        for (size_t i = 0; same && i < n1; i++)
            same = events_equal(&ref[i], &ev[i]);
        CHECK(same && n1 > 0, "f1 given: chunking changes no event (%zu, %zu)", n1, n2);
    }

    torsio_detect_destroy(d);

    /* (c) the voltage limit, provable only with the reference: i1q 250 A under i1q* (a closed
     * loop holds it within the 50 A bound, det_plan.c closed_loop_sag) gives an oscillation then
     * marked loop_open, its axle torque through the open loop's gain (round 16, det_open_gain;
     * null until round 15), 3-10 x below the closed loop's figure; a commanded ramp down of 250 A
     * that i1q follows, or the same sag seen through i1q alone, keeps the closed loop's figure,
     * unmarked */
    {
        torsio_drive dd;
        torsio_drive_default(&dd);
        torsio_modes md;
        CHECK(torsio_modes_compute(&dd, &op, &md, NULL, 0) == 0 && md.wheelset >= 0, "modes");
        const double fd = md.mode[md.wheelset].freq;
        size_t nn = (size_t)(10 * FS);
        double *xi = malloc(sizeof(double) * nn), *xr = malloc(sizeof(double) * nn);
        float *fr = malloc(sizeof(float) * 2 * nn);
        static const char *what[] = {"i1q 250 A under i1q*", "i1q* ramped down, i1q following",
                                     "the sag through i1q alone"};
        for (int k = 0; k < 3; k++) {
            rng r = {21};
            synth_base(xi, nn, 860, 0.5, &r);
            for (size_t i = 0; i < nn; i++)
                xr[i] = 860.0;
            synth_ramp(xi, nn, FS, 5.1, 0.4, -250.0);
            if (k == 1)
                synth_ramp(xr, nn, FS, 5.1, 0.4, -250.0);
            synth_osc(xi, nn, FS, fd, 0.6, 0.0, 6.0, 2.0, 0.05, 0.0);
            torsio_detect_config c2;
            torsio_detect_config_default(&c2);
            c2.inputs = k < 2 ? TORSIO_IN_IQ | TORSIO_IN_IQ_REF : TORSIO_IN_IQ;
            int err;
            torsio_detector *d2 = torsio_detect_create(&c2, &err);
            CHECK(d2 != NULL, "create: %s", torsio_detect_strerror(err));
            if (!d2)
                continue;
            const size_t nin = k < 2 ? 2 : 1;
            for (size_t i = 0; i < nn; i++) {
                fr[nin * i] = (float)xi[i];
                if (nin == 2)
                    fr[nin * i + 1] = (float)xr[i];
            }
            static torsio_event e2[256];
            size_t n2 = run_det(d2, fr, nn, nin, 4096, 0, e2, 256);
            int tors = 0, open = -1;
            double ax = -1.0, amp = NAN;
            for (size_t i = 0; i < n2; i++)
                if (e2[i].kind == TORSIO_EV_TORSION && e2[i].phase == TORSIO_EV_CLEARED &&
                    e2[i].start >= 5.5 * FS && e2[i].start < 8.0 * FS && tors++ == 0) {
                    ax = e2[i].axle_kNm;
                    amp = e2[i].amp_A;
                    open = (e2[i].detail & TORSIO_EVD_LOOP_OPEN) != 0;
                }
            const double closed = amp / md.iq_per_axle / 1e3; /* through the closed loop's gain */
            printf(
                "  %s: %d torsion event(s), axle %g kN m (closed loop's gain: %g), loop_open %d\n",
                what[k], tors, ax, closed, open);
            CHECK(tors == 1, "%s: the oscillation flagged once: %d", what[k], tors);
            if (k == 0)
                CHECK(open == 1 && isfinite(ax) && ax > 0.0 && ax < closed / 3.0,
                      "%s: loop open, axle torque through the open loop's gain: %g", what[k], ax);
            else
                CHECK(open == 0 && isfinite(ax) && ax > 0.0, "%s: axle torque kept: %g", what[k],
                      ax);
            torsio_detect_destroy(d2);
        }
        free(xi);
        free(xr);
        free(fr);
    }
    free(x);
    free(q);
    return check_report();
}
