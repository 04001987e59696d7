/* A long stream at 5 kHz (default 1 h = 1.8e7 samples; `detector_stream 24` for the 24 h run of
 * issue 4, 4.3e8 samples, registered as detector_stream24 outside sanitizer builds), faster than
 * real time, gives the same events fed in 4096-sample chunks and in random chunks of 1..4096,
 * every burst is flagged, nothing else is, and the state size stays what it was after create.
 * (bench/detect_stream24 times the same run.) */
#include "stream.h"
#include "check.h"

#include <stdlib.h>

#define CAP 4096

int main(int argc, char **argv)
{
    const double fs = 5000.0, hours = argc > 1 ? atof(argv[1]) : 1.0;
    if (!(hours > 0.0 && hours <= 48.0)) {
        fprintf(stderr, "usage: detector_stream [hours in (0, 48]]\n");
        return 2;
    }
    const int64_t total = (int64_t)(hours * 3600.0 * fs);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    int err;
    torsio_detector *a = torsio_detect_create(&c, &err), *b = torsio_detect_create(&c, &err);
    CHECK(a && b, "create");
    size_t sb0 = torsio_detect_state_bytes(a);
    static torsio_event ea[CAP], eb[CAP];
    static float buf[8192];
    size_t na = 0, nb = 0;
    stream_gen g;
    stream_init(&g, 99, fs);
    rng rc = {5};
    /* generate in 4096 blocks; a takes each block whole, b in random pieces */
    for (int64_t i = 0; i < total; i += 4096) {
        size_t n = (size_t)(total - i < 4096 ? total - i : 4096), got;
        stream_next(&g, buf, n);
        torsio_detect_process(a, buf, n, ea + na, CAP - na, &got);
        na += got;
        nb += feed_random_chunks(b, buf, n, 4096, &rc, eb + nb, CAP - nb);
        if (torsio_detect_state_bytes(a) != sb0 || torsio_detect_state_bytes(b) != sb0) {
            CHECK(0, "state size changed at sample %lld", (long long)i);
            break;
        }
    }
    size_t got;
    torsio_detect_flush(a, ea + na, CAP - na, &got);
    na += got;
    torsio_detect_flush(b, eb + nb, CAP - nb, &got);
    nb += got;
    CHECK(torsio_detect_position(a) == total && torsio_detect_position(b) == total, "positions");
    int same = na == nb;
    for (size_t i = 0; same && i < na; i++)
        same = events_equal(&ea[i], &eb[i]);
    CHECK(same, "chunked run differs: %zu vs %zu events", na, nb);
    CHECK(torsio_detect_overflow(a) == 0, "no overflow");
    /* every burst (at 150 s + k 300 s) raised torsion; nothing raised elsewhere */
    int bursts = (int)(hours * 3600.0 / 300.0), hit = 0, other = 0;
    for (int k = 0; k < bursts; k++)
        hit += count_raised(ea, na, TORSIO_EV_TORSION, (int64_t)((150.0 + 300.0 * k) * fs),
                            (int64_t)((152.0 + 300.0 * k) * fs)) > 0;
    for (size_t i = 0; i < na; i++) {
        if (ea[i].phase != TORSIO_EV_RAISED)
            continue;
        double t = fmod((double)ea[i].start / fs, 300.0);
        if (!(t >= 150.0 && t < 152.5)) {
            other++;
            printf("  outside: kind %d at %.3f s (%.3f in the 60 s cycle, %.3f in the 97 s) f %.2f "
                   "A %.3f\n",
                   ea[i].kind, (double)ea[i].start / fs, fmod((double)ea[i].start / fs, 60.0),
                   fmod((double)ea[i].start / fs, 97.0), ea[i].freq_hz, ea[i].amp_A);
        }
    }
    printf(
        "%.4g h stream: %zu events, %d/%d bursts flagged, %d raised outside bursts, state %zu B\n",
        hours, na, hit, bursts, other, sb0);
    CHECK(hit == bursts, "bursts flagged %d/%d", hit, bursts);
    CHECK(other == 0, "%d flags outside the bursts", other);
    torsio_detect_destroy(a);
    torsio_detect_destroy(b);
    return check_report();
}
