/* 24 h at 5 kHz (4.32e8 samples) through two detectors, one fed in 4096-sample chunks and one in
 * random chunks of 1..4096: the events must be identical, every burst flagged and nothing else,
 * and the state size constant. The same stream as tests/detector/stream.c (1 h there). Prints
 * the wall time. Usage: detect_stream24 [hours] */
#include <stdio.h>
#include <time.h>
#include <unistd.h>

#include "detector/stream.h"

#define CAP 65536

static torsio_event ea[CAP], eb[CAP];
static float buf[4096];

int main(int argc, char **argv)
{
    if (!getenv("OPENBLAS_NUM_THREADS")) { /* see detect_speed.c */
        setenv("OPENBLAS_NUM_THREADS", "1", 1);
        execv("/proc/self/exe", argv);
    }
    double hours = argc > 1 ? atof(argv[1]) : 24.0, fs = 5000.0;
    int64_t total = (int64_t)(hours * 3600.0 * fs);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    int err;
    torsio_detector *a = torsio_detect_create(&c, &err), *b = torsio_detect_create(&c, &err);
    if (!a || !b)
        return 1;
    size_t sb0 = torsio_detect_state_bytes(a), na = 0, nb = 0, got;
    int size_ok = 1;
    stream_gen g;
    stream_init(&g, 99, fs);
    rng rc = {5};
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    double det_s = 0.0;
    for (int64_t i = 0; i < total; i += 4096) {
        size_t n = (size_t)(total - i < 4096 ? total - i : 4096);
        stream_next(&g, buf, n);
        struct timespec d0, d1;
        clock_gettime(CLOCK_MONOTONIC, &d0);
        torsio_detect_process(a, buf, n, ea + na, CAP - na, &got);
        na += got;
        clock_gettime(CLOCK_MONOTONIC, &d1);
        det_s += (double)(d1.tv_sec - d0.tv_sec) + 1e-9 * (double)(d1.tv_nsec - d0.tv_nsec);
        nb += feed_random_chunks(b, buf, n, 4096, &rc, eb + nb, CAP - nb);
        size_ok &= torsio_detect_state_bytes(a) == sb0 && torsio_detect_state_bytes(b) == sb0;
    }
    torsio_detect_flush(a, ea + na, CAP - na, &got);
    na += got;
    torsio_detect_flush(b, eb + nb, CAP - nb, &got);
    nb += got;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    int same = na == nb;
    for (size_t i = 0; same && i < na; i++)
        same = events_equal(&ea[i], &eb[i]);
    int bursts = (int)(hours * 3600.0 / 300.0), hit = 0, other = 0;
    for (int k = 0; k < bursts; k++)
        hit += count_raised(ea, na, TORSIO_EV_TORSION, (int64_t)((150.0 + 300.0 * k) * fs),
                            (int64_t)((152.0 + 300.0 * k) * fs)) > 0;
    for (size_t i = 0; i < na; i++) {
        double t = fmod((double)ea[i].start / fs, 300.0);
        if (ea[i].phase == TORSIO_EV_RAISED && !(t >= 150.0 && t < 152.5))
            other++;
    }
    double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    printf("%.1f h at 5 kHz = %lld samples: wall %.1f s (generation + 2 detectors), detector A "
           "alone %.2f s = %.3g samples/s\n",
           hours, (long long)total, wall, det_s, (double)total / det_s);
    printf("events %zu (chunked run %zu): %s; bursts flagged %d/%d; raised elsewhere %d; state "
           "%zu B constant: %s; overflow %llu\n",
           na, nb, same ? "identical" : "DIFFERENT", hit, bursts, other, sb0,
           size_ok ? "yes" : "NO", (unsigned long long)torsio_detect_overflow(a));
    torsio_detect_destroy(a);
    torsio_detect_destroy(b);
    return same && size_ok && hit == bursts && other == 0 ? 0 : 1;
}
