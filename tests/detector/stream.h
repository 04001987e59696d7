/* A long deterministic i1q stream generated block by block (nothing stored): noise, 12-bit ADC,
 * every 60 s a sweeping inverter line, every 300 s a 1.5 s torsional burst at 53-65 Hz, every 97 s
 * a commanded torque ramp. Two generators with the same seed give the same samples. */
#ifndef TORSIO_DET_STREAM_H
#define TORSIO_DET_STREAM_H

#include "synth.h"

typedef struct stream_gen {
    rng r;
    double fs;
    int64_t i;      /* next sample */
    double ph_line; /* phase of the sweeping line */
    double dc;      /* commanded level [A] */
} stream_gen;

static inline void stream_init(stream_gen *g, uint64_t seed, double fs)
{
    g->r.s = seed;
    g->fs = fs;
    g->i = 0;
    g->ph_line = 0.0;
    g->dc = 860.0;
}

/* next n samples into x */
static inline void stream_next(stream_gen *g, float *x, size_t n)
{
    for (size_t k = 0; k < n; k++, g->i++) {
        double t = (double)g->i / g->fs;
        double v = g->dc + 0.5 * rng_gauss(&g->r);
        double tl = fmod(t, 60.0); /* line sweeping 30 -> 100 Hz over 10 s each minute */
        if (tl >= 20.0 && tl < 30.0) {
            double f = 30.0 + 7.0 * (tl - 20.0);
            g->ph_line += 2.0 * M_PI * f / g->fs;
            v += 0.6 * sin(g->ph_line);
        }
        double tb = fmod(t, 300.0); /* torsional burst */
        if (tb >= 150.0 && tb < 151.5) {
            double f = 53.0 + 12.0 * fmod(floor(t / 300.0) * 0.37, 1.0);
            double w = tb < 150.05 ? 0.5 - 0.5 * cos(M_PI * (tb - 150.0) / 0.05) : 1.0;
            v += w * 0.8 * sin(2.0 * M_PI * f * (tb - 150.0));
        }
        double tr = fmod(t, 97.0); /* commanded ramp down and back up */
        if (tr >= 40.0 && tr < 40.2)
            g->dc = 860.0 - 2000.0 * (tr - 40.0);
        else if (tr >= 41.0 && tr < 41.4)
            g->dc = 460.0 + 1000.0 * (tr - 41.0);
        else if (tr >= 41.4 && tr < 42.0)
            g->dc = 860.0;
        x[k] = adc12(v);
    }
}

/* Feed x[0..n) to d in chunks of random sizes 1..max_chunk drawn from r (the pieces a caller
 * cuts a stream into), events into ev (room for cap); returns the number of events. */
static inline size_t feed_random_chunks(torsio_detector *d, const float *x, size_t n,
                                        size_t max_chunk, rng *r, torsio_event *ev, size_t cap)
{
    size_t ne = 0;
    for (size_t k = 0; k < n;) {
        size_t m = 1 + (size_t)(rng_next(r) % max_chunk), got = 0;
        if (m > n - k)
            m = n - k;
        torsio_detect_process(d, x + k, m, ev + ne, cap - ne, &got);
        ne += got;
        k += m;
    }
    return ne;
}

#endif
