/* Chunking invariance (random chunk sizes 1..4096 give identical events), reset = fresh, clone
 * mid-stream = original; for i1q alone and for i1q + i1d + i1q*. */
#include "check.h"
#include "scenario.h"

#define CAP 256

static void one(unsigned inputs, int nin)
{
    size_t n;
    float *x = busy_scenario(&n, nin, 11);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.inputs = inputs;
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    CHECK(d != NULL, "create: %s", torsio_detect_strerror(err));
    if (!d)
        return;
    static torsio_event ref[CAP], ev[CAP];
    size_t nref = run_det(d, x, n, (size_t)nin, 0, 0, ref, CAP);
    printf("inputs %u: %zu events in one call\n", inputs, nref);
    for (size_t i = 0; i < nref; i++)
        printf("  id %llu kind %d phase %d start %.3f end %.3f f %.2f A %.3f kNm %.1f zeta %.4f\n",
               (unsigned long long)ref[i].id, ref[i].kind, ref[i].phase,
               (double)ref[i].start / 5000.0, (double)ref[i].end / 5000.0, ref[i].freq_hz,
               ref[i].amp_A, ref[i].axle_kNm, ref[i].zeta);
    CHECK(nref >= 4, "the busy scenario raises events: %zu", nref);
    for (size_t i = 0; i < nref; i++)
        CHECK(ref[i].start >= torsio_detect_warmup(d), "event before the warm-up ends");
    long chunks[] = {1, 7, 64, 4096, -4096, -4096, -300, -1};
    for (size_t k = 0; k < sizeof chunks / sizeof chunks[0]; k++) {
        torsio_detect_reset(d);
        size_t ne = run_det(d, x, n, (size_t)nin, chunks[k], 100 + k, ev, CAP);
        int same = ne == nref;
        for (size_t i = 0; same && i < ne; i++)
            same = events_equal(&ev[i], &ref[i]);
        CHECK(same, "chunk %ld: %zu events vs %zu, differ", chunks[k], ne, nref);
    }
    /* reset = fresh */
    torsio_detector *fresh = torsio_detect_create(&c, &err);
    torsio_detect_reset(d);
    size_t ne = run_det(fresh, x, n, (size_t)nin, -1000, 5, ev, CAP);
    int same = ne == nref;
    for (size_t i = 0; same && i < ne; i++)
        same = events_equal(&ev[i], &ref[i]);
    CHECK(same, "fresh detector = reset detector");
    /* clone mid-stream: both continue identically */
    torsio_detect_reset(d);
    size_t half = n / 2 + 1234, got1 = 0;
    torsio_detect_process(d, x, half, ev, CAP, &got1);
    torsio_detector *cl = torsio_detect_clone(d);
    CHECK(cl != NULL, "clone");
    static torsio_event e1[CAP], e2[CAP];
    size_t n1 = run_det(d, x + half * (size_t)nin, n - half, (size_t)nin, -2048, 1, e1, CAP);
    size_t n2 = run_det(cl, x + half * (size_t)nin, n - half, (size_t)nin, -17, 2, e2, CAP);
    same = n1 == n2 && got1 + n1 == nref;
    for (size_t i = 0; same && i < n1; i++)
        same = events_equal(&e1[i], &e2[i]) && events_equal(&e1[i], &ref[got1 + i]);
    CHECK(same, "clone continues as the original (%zu, %zu, %zu + %zu vs %zu)", n1, n2, got1, n1,
          nref);
    CHECK(torsio_detect_position(cl) == (int64_t)n, "clone position");
    CHECK(torsio_detect_state_bytes(cl) == torsio_detect_state_bytes(d), "clone state bytes");
    /* the original keeps working after the clone is gone, and vice versa */
    torsio_detect_destroy(cl);
    torsio_detect_reset(d);
    ne = run_det(d, x, n, (size_t)nin, 333, 0, ev, CAP);
    CHECK(ne == nref, "original after clone destroyed");
    torsio_detect_destroy(fresh);
    torsio_detect_destroy(d);
    free(x);
}

/* Above 64 kHz the decimator's pre-decimation stage (det_internal.h, DEC_MAX): at 96 kHz an
 * oscillation raises torsion, and chunking, reset and a clone mid-stream (inside the pre-stage's
 * R samples) give the same events. */
static void high_rate(void)
{
    const double fs = 96000;
    size_t n;
    float *q = synth_lone_osc(fs, 8, 21, 4.0, 3.0, &n);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.sample_rate = fs;
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    CHECK(d != NULL, "create at 96 kHz: %s", torsio_detect_strerror(err));
    if (!d) {
        free(q);
        return;
    }
    static torsio_event ref[CAP], ev[CAP];
    size_t nref = run_det(d, q, n, 1, 0, 0, ref, CAP), ntor = 0;
    for (size_t i = 0; i < nref; i++)
        ntor += ref[i].kind == TORSIO_EV_TORSION;
    printf("96 kHz: %zu events, %zu torsion\n", nref, ntor);
    CHECK(ntor >= 1, "96 kHz: the oscillation raises torsion (%zu events)", nref);
    long chunks[] = {7, 4096, -4096, -301};
    for (size_t k = 0; k < sizeof chunks / sizeof chunks[0]; k++) {
        torsio_detect_reset(d);
        size_t ne = run_det(d, q, n, 1, chunks[k], 200 + k, ev, CAP);
        int same = ne == nref;
        for (size_t i = 0; same && i < ne; i++)
            same = events_equal(&ev[i], &ref[i]);
        CHECK(same, "96 kHz chunk %ld: %zu events vs %zu, differ", chunks[k], ne, nref);
    }
    torsio_detect_reset(d);
    size_t half = n / 2 + 1, got1 = 0; /* mid-way through the pre-stage's R = 2 samples */
    torsio_detect_process(d, q, half, ev, CAP, &got1);
    torsio_detector *cl = torsio_detect_clone(d);
    CHECK(cl != NULL, "clone at 96 kHz");
    static torsio_event e1[CAP], e2[CAP];
    size_t n1 = run_det(d, q + half, n - half, 1, -2048, 1, e1, CAP);
    size_t n2 = cl ? run_det(cl, q + half, n - half, 1, -17, 2, e2, CAP) : 0;
    int same = n1 == n2 && got1 + n1 == nref;
    for (size_t i = 0; same && i < n1; i++)
        same = events_equal(&e1[i], &e2[i]) && events_equal(&e1[i], &ref[got1 + i]);
    CHECK(same, "96 kHz clone continues as the original (%zu, %zu, %zu + %zu vs %zu)", n1, n2, got1,
          n1, nref);
    torsio_detect_destroy(cl);
    torsio_detect_destroy(d);
    free(q);
}

int main(void)
{
    high_rate();
    one(TORSIO_IN_IQ, 1);
    one(TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF, 3);
    return check_report();
}
