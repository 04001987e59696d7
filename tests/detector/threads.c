/* Detectors created, run and destroyed from several threads at once give the same events as one
 * thread (issue 12). Each of THREADS threads runs ROUNDS times: create a detector (the FFTW
 * planning of create is where threads would collide), feed it the busy scenario of the chunking
 * test in chunks of its own random sizes, flush, destroy; and in between clones one mid-stream
 * (clone and destroy plan and free too). Every run must give exactly the events of the reference
 * run made first in the main thread, with no other thread alive. Nothing here calls FFTW or sets
 * up its thread safety: that is the library's job, as a program embedding it would expect. */
#include <pthread.h>

#include "check.h"
#include "scenario.h"
#include "stream.h"

#define THREADS 4
#define ROUNDS  20
#define CAP     256

static float *x;
static size_t n;
static torsio_event ref[CAP];
static size_t nref;

typedef struct job {
    int id;
    int runs, same, failures;
} job;

static int matches(const torsio_event *ev, size_t ne)
{
    if (ne != nref)
        return 0;
    for (size_t i = 0; i < ne; i++)
        if (!events_equal(&ev[i], &ref[i]))
            return 0;
    return 1;
}

static void *work(void *arg)
{
    job *j = arg;
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    static _Thread_local torsio_event ev[CAP], ev2[CAP];
    for (int r = 0; r < ROUNDS; r++) {
        int err;
        /* Bursts of bare create/destroy: planning in several threads at the same moment. */
        for (int q = 0; q < 4; q++) {
            torsio_detector *t = torsio_detect_create(&c, &err);
            j->failures += t == NULL;
            torsio_detect_destroy(t);
        }
        torsio_detector *d = torsio_detect_create(&c, &err);
        if (!d) {
            j->failures++;
            continue;
        }
        /* First half in chunks, then a clone, both continue to the end. */
        size_t half = n / 2 + (size_t)(j->id * 977 + r * 131);
        uint64_t seed = (uint64_t)(j->id * 100 + r + 1);
        rng cut = {seed};
        size_t ne = feed_random_chunks(d, x, half, 3000, &cut, ev, CAP);
        torsio_detector *cl = torsio_detect_clone(d);
        if (!cl) {
            j->failures++;
            torsio_detect_destroy(d);
            continue;
        }
        memcpy(ev2, ev, ne * sizeof ev[0]);
        size_t ne1 = ne + run_det(d, x + half, n - half, 1, -2048, seed, ev + ne, CAP - ne);
        size_t ne2 = ne + run_det(cl, x + half, n - half, 1, -17, seed + 7, ev2 + ne, CAP - ne);
        torsio_detect_destroy(cl);
        torsio_detect_destroy(d);
        j->runs += 2;
        j->same += matches(ev, ne1) + matches(ev2, ne2);
    }
    return NULL;
}

int main(void)
{
    x = busy_scenario(&n, 1, 11);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    CHECK(d != NULL, "create: %s", torsio_detect_strerror(err));
    if (!d) {
        free(x);
        return check_report();
    }
    nref = run_det(d, x, n, 1, 0, 0, ref, CAP);
    torsio_detect_destroy(d);
    printf("reference (one thread): %zu events\n", nref);
    CHECK(nref >= 4, "the busy scenario raises events: %zu", nref);

    pthread_t th[THREADS];
    job jobs[THREADS];
    int started[THREADS];
    for (int k = 0; k < THREADS; k++) {
        jobs[k] = (job){k, 0, 0, 0};
        started[k] = pthread_create(&th[k], NULL, work, &jobs[k]) == 0;
        CHECK(started[k], "thread %d started", k);
    }
    for (int k = 0; k < THREADS; k++) {
        if (!started[k])
            continue;
        pthread_join(th[k], NULL);
        printf("thread %d: %d runs, %d with the reference events, %d failed to create/clone\n", k,
               jobs[k].runs, jobs[k].same, jobs[k].failures);
        CHECK(jobs[k].failures == 0, "thread %d: create or clone failed", k);
        CHECK(jobs[k].runs == 2 * ROUNDS && jobs[k].same == jobs[k].runs,
              "thread %d: %d of %d runs gave the reference events", k, jobs[k].same, jobs[k].runs);
    }
    free(x);
    return check_report();
}
