/* Not a test: the detector over simulated seed scenarios, events against labels. */
#include "simrun.h"

int main(int argc, char **argv)
{
    double level = argc > 1 ? atof(argv[1]) : 0.25;
    unsigned inputs = argc > 2 ? (unsigned)atoi(argv[2]) : 1u;
    uint64_t seed = argc > 3 ? (uint64_t)atoll(argv[3]) : 1;
    int fast = argc > 4 ? atoi(argv[4]) : 0;
    torsio_sim_result *r = sim_seed(level, seed, fast, -1);
    if (!r)
        return 1;
    for (int i = 0; i < r->n_labels; i++)
        printf("label %s %.3f..%.3f\n", r->labels[i].kind ? "torsion" : "slip", r->labels[i].start,
               r->labels[i].end);
    printf("antislip %.3f; truth diq %.2f A at %.3f, did %.2f A at %.3f; peak axle %.1f kNm\n",
           r->antislip_detect_time, r->truth.diq_drop, r->truth.t_diq_drop, r->truth.did_drop,
           r->truth.t_did_drop, r->truth.peak_axle_amp / 1e3);
    int nin;
    float *f = sim_frames(r, inputs, &nin);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.inputs = inputs;
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    torsio_event ev[256];
    double fs = r->fs;
    size_t step = 250;
    for (int64_t i = 0; i < r->frames; i += (int64_t)step) {
        size_t m = (size_t)(r->frames - i) < step ? (size_t)(r->frames - i) : step, got;
        torsio_detect_process(d, f + i * nin, m, ev, 256, &got);
        for (size_t k = 0; k < got; k++)
            printf(
                "  EVENT kind %d phase %d start %.3f onset %.3f end %.3f f %.2f amp %.3f axle %.1f "
                "zeta %.4f\n",
                ev[k].kind, ev[k].phase, (double)ev[k].start / fs, (double)ev[k].onset / fs,
                (double)ev[k].end / fs, ev[k].freq_hz, ev[k].amp_A, ev[k].axle_kNm, ev[k].zeta);
        torsio_detect_track t;
        torsio_detect_get_track(d, &t);
        double tt = (double)(i + (int64_t)m) / fs;
        if (getenv("TRACK") && tt > atof(getenv("TRACK")) && tt < atof(getenv("TRACK")) + 1.2)
            printf("%6.2f f %6.2f A %.3f n %.3f z %7.4f ts %6.2f ss %5.2f L%d T%d fl %u M %.0f env "
                   "%.1f\n",
                   tt, t.freq_hz, t.amp_A, t.noise_A, t.zeta, t.torsion_stat, t.slip_stat, t.line,
                   t.transient, t.flags, r->data[TORSIO_CH_M_REF][i],
                   r->data[TORSIO_CH_TORSION_ENV][i] / 1e3);
    }
    torsio_detect_destroy(d);
    free(f);
    torsio_sim_result_free(r);
    return 0;
}
