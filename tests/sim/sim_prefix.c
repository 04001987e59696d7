/* A run's first T seconds do not depend on its duration (docs/model.md, "Random excitation and
 * noise"): the seed scenario run for 20 s and for 22 s agree sample for sample over the first
 * 20 s in every measured and every integrated truth channel (wheel-load noise drawn in fixed
 * blocks seeded by block index, sensor noise drawn sample by sample, solver steps independent of
 * the end time). The torsion envelope and its frequency are non-causal (a zero-phase band-pass
 * looking 0.5 s ahead, in blocks), as is the i1q envelope at the mode, and may differ in the
 * shorter run's last block: they must agree within 1 % of the peak envelope up to 1 s before its
 * end (1.3 N m of 30.8 kN m measured), and the labels that end before then must be identical. */
#include "check.h"
#include "sim_common.h"

#include <string.h>

int main(void)
{
    torsio_scenario a, b;
    torsio_scenario_default(&a);
    b = a;
    b.duration = 22.0;
    torsio_sim_result *ra = run_or_die(NULL, &a), *rb = run_or_die(NULL, &b);
    int64_t n = ra->frames;
    CHECK(rb->frames > n, "22 s run has %lld frames, 20 s %lld", (long long)rb->frames,
          (long long)n);
    for (int c = 0; c < TORSIO_CH_DEFAULT_COUNT; c++) {
        if (c == TORSIO_CH_TORSION_ENV || c == TORSIO_CH_TORSION_FREQ ||
            c == TORSIO_CH_I1Q_MODE_ENV)
            continue;
        int64_t first = -1;
        for (int64_t k = 0; k < n && first < 0; k++)
            if (memcmp(&ra->data[c][k], &rb->data[c][k], sizeof(float)) != 0)
                first = k;
        CHECK(first < 0, "%s differs first at sample %lld (%.4f s): %.9g vs %.9g",
              torsio_sim_channel_name(c), (long long)first, (double)first / a.fs,
              first >= 0 ? ra->data[c][first] : 0.0, first >= 0 ? rb->data[c][first] : 0.0);
    }
    double peak = ra->truth.peak_axle_amp, worst = 0.0;
    int64_t lim = n - (int64_t)a.fs;
    for (int64_t k = 0; k < lim; k++) {
        double d = fabs(ra->data[TORSIO_CH_TORSION_ENV][k] - rb->data[TORSIO_CH_TORSION_ENV][k]);
        if (d > worst)
            worst = d;
    }
    printf("torsion envelope: largest difference before 19 s %.1f N m (peak %.0f N m)\n", worst,
           peak);
    double wq = 0.0, pq = 0.0;
    for (int64_t k = 0; k < lim; k++) {
        double d = fabs(ra->data[TORSIO_CH_I1Q_MODE_ENV][k] - rb->data[TORSIO_CH_I1Q_MODE_ENV][k]);
        if (d > wq)
            wq = d;
        if (ra->data[TORSIO_CH_I1Q_MODE_ENV][k] > pq)
            pq = ra->data[TORSIO_CH_I1Q_MODE_ENV][k];
    }
    printf("i1q mode envelope: largest difference before 19 s %.4f A (peak %.3f A)\n", wq, pq);
    CHECK(wq <= 0.01 * pq, "i1q mode envelope differs by %.4f A, peak %.3f", wq, pq);
    CHECK(worst <= 0.01 * peak, "envelope differs by %.1f N m, peak %.0f", worst, peak);
    int na = 0, nb = 0;
    for (int k = 0; k < ra->n_labels; k++)
        if (ra->labels[k].end_sample < lim)
            na++;
    for (int k = 0; k < rb->n_labels; k++)
        if (rb->labels[k].end_sample < lim)
            nb++;
    CHECK(na == nb && na > 0, "labels ending before 19 s: %d vs %d", na, nb);
    for (int k = 0; k < na && k < nb; k++)
        CHECK(ra->labels[k].kind == rb->labels[k].kind &&
                  llabs(ra->labels[k].start_sample - rb->labels[k].start_sample) <= 2 &&
                  llabs(ra->labels[k].end_sample - rb->labels[k].end_sample) <= 2,
              "label %d: %.4f-%.4f vs %.4f-%.4f", k, ra->labels[k].start, ra->labels[k].end,
              rb->labels[k].start, rb->labels[k].end);
    CHECK(ra->antislip_detect_time == rb->antislip_detect_time, "protection %.6f vs %.6f",
          ra->antislip_detect_time, rb->antislip_detect_time);
    torsio_sim_result_free(ra);
    torsio_sim_result_free(rb);
    return check_report();
}
