/* Not a test: prints the tracker over a synthetic scenario (for tuning). */
#include "synth.h"
#include <stdio.h>

int main(int argc, char **argv)
{
    int scen = argc > 1 ? atoi(argv[1]) : 0;
    double fs = 5000, T = argc > 2 ? atof(argv[2]) : 12;
    size_t n = (size_t)(fs * T);
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n);
    rng r = {getenv("SEED") ? (uint64_t)atoll(getenv("SEED")) : 42};
    synth_base(x, n, 860, 0.5, &r);
    switch (scen) {
    case 1: synth_osc(x, n, fs, 52.9, 0.4, 0, 5, 2, 0.05, 0); break;
    case 2: synth_osc(x, n, fs, 52.9, 0.05, 3.0, 5, 1.5, 0, 0); break;
    case 3: synth_resonance(x, n, fs, 53, 0.05, 0.3, &r); break;
    case 4: synth_sweep(x, n, fs, 1.0, 30, 90, 3, 6); break;
    case 5: synth_osc(x, n, fs, 57, 0.8, 0, 0, 12, 0, 0); break;
    case 6:
        synth_ramp(x, n, fs, 5, 0.2, -860);
        synth_ramp(x, n, fs, 6, 1.0, 600);
        synth_loop(x, n, fs, 150);
        break;
    case 7:
        synth_ramp(x, n, fs, 5, 0.0, -50);
        synth_ramp(x, n, fs, 7, 0.0, 40);
        synth_loop(x, n, fs, 150);
        break;
    case 10:
        synth_sweep(x, n, fs, 0.8, 40, 80, 1, 20);
        synth_sweep(x, n, fs, 0.4, 80, 160, 1, 20);
        break;
    case 11: synth_osc(x, n, fs, 52.9, 0.3, 0, 0, 60, 0, 0); break;
    case 12: synth_resonance(x, n, fs, 53, 0.05, 0.1, &r); break;
    case 8: synth_ramp(x, n, fs, 5, 0.07, -5); break;
    case 14:
        synth_osc(x, n, fs, 30.0, 2.0, 0.0, 0.0, T, 0.0, 0.1);
        synth_osc(x, n, fs, 60.0, 1.0, 0.0, 0.0, T, 0.0, 0.7);
        synth_osc(x, n, fs, 52.9, 1.1, 0.0, 5.0, 2.0, 0.0, 0.0);
        break;
    case 13:
        synth_sweep(x, n, fs, 1.0, 35, 85, 4, 50.0 / 3.0);
        synth_sweep(x, n, fs, 0.5, 70, 170, 4, 50.0 / 3.0);
        break;
    }
    synth_quantise(x, q, n);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    if (!d) {
        printf("create: %s\n", torsio_detect_strerror(err));
        return 1;
    }
    double lo, hi, fm;
    torsio_detect_band(d, &lo, &hi, &fm);
    printf("band %.2f-%.2f mode %.2f state %zu B\n", lo, hi, fm, torsio_detect_state_bytes(d));
    torsio_event ev[64];
    size_t step = 250;
    for (size_t i = 0; i < n; i += step) {
        size_t got;
        torsio_detect_process(d, q + i, step, ev, 64, &got);
        for (size_t k = 0; k < got; k++)
            printf("  EVENT kind %d phase %d start %.3f end %.3f f %.2f amp %.3f axle %.1f zeta "
                   "%.4f conf %.2f\n",
                   ev[k].kind, ev[k].phase, ev[k].start / fs, ev[k].end / fs, ev[k].freq_hz,
                   ev[k].amp_A, ev[k].axle_kNm, ev[k].zeta, ev[k].confidence);
        torsio_detect_track t;
        torsio_detect_get_track(d, &t);
        if ((i / step) % (getenv("EVERY") ? atoi(getenv("EVERY")) : 4) == 0)
            printf("%6.2f f %6.2f A %.3f n %.3f z %7.4f cd %8.0f ts %6.2f ss %5.2f L%d T%d fl %u "
                   "fft %.1f\n",
                   (double)(i + step) / fs, t.freq_hz, t.amp_A, t.noise_A, t.zeta, t.contact_d,
                   t.torsion_stat, t.slip_stat, t.line, t.transient, t.flags, t.fft_peak_hz);
    }
    torsio_detect_destroy(d);
    return 0;
}
