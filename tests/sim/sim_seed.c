/* The seed scenario (docs/model.md; 20 s, the drop at 10 s): for Levels 0.25 and 0
 * the slip velocity rises after 10 s, the slow protection detects it within 0.5 s and cuts the
 * torque, adhesion is regained; an oscillation at the wheelset frequency (within 3 % of
 * torsio_modes) with a peak amplitude above 7.5 kN m (1.5 times the 5 kN m threshold; docs/model.md §9
 * expects 10-35 kN m, varying with the noise seed) appears in the axle
 * torque and, small against its 860 A, in i1q; the peak slip velocity grows as the Level falls
 * across the family 1, 0.75, 0.5, 0.25, 0; Levels >= 0.5 need no protection; with the fast
 * protection (0.5 m/s, 20 ms) no oscillation above the threshold builds at Level 0.25, and at
 * Level 0 (where even the fast protection lets the creep pass the wet peak for a moment: 1.2 m/s
 * of slip velocity at 10 m/s against the peak's 0.97 m/s) the oscillation stays below half of the
 * slow protection's (5.9 against 14.7 kN m with seed 1). */
#include "check.h"
#include "sim_common.h"
#include "torsio/drive.h"

#include <pthread.h>

#define NR 7
static const double level[NR] = {1.0, 0.75, 0.5, 0.25, 0.0, 0.25, 0.0};

typedef struct job {
    torsio_scenario sc;
    torsio_sim_result *r;
} job;

static void *work(void *a)
{
    job *j = a;
    j->r = run_or_die(NULL, &j->sc);
    return NULL;
}

int main(void)
{
    job jobs[NR];
    pthread_t th[2];
    for (int k = 0; k < NR; k++) {
        torsio_scenario_default(&jobs[k].sc);
        jobs[k].sc.duration = 20.0;
        torsio_scenario_set_drop_level(&jobs[k].sc, level[k]);
        if (k >= 5)
            torsio_scenario_fast_antislip(&jobs[k].sc);
    }
    for (int k = 0; k < NR; k += 2) { /* two at a time */
        int n = k + 1 < NR ? 2 : 1;
        for (int j = 0; j < n; j++)
            pthread_create(&th[j], NULL, work, &jobs[k + j]);
        for (int j = 0; j < n; j++)
            pthread_join(th[j], NULL);
    }
    torsio_sim_result *r[NR];
    for (int k = 0; k < NR; k++) {
        r[k] = jobs[k].r;
        printf("Level %.2f %s: peak slip %.3f m/s, detect %.3f s, min torque %.0f N m, mode "
               "%.2f Hz, peak axle amplitude %.1f kN m, i1q %.4f A/kN m, i1d %.4f A/kN m\n",
               level[k], k < 5 ? "slow" : "fast", r[k]->truth.peak_slip_velocity,
               r[k]->antislip_detect_time, r[k]->antislip_min_torque, r[k]->truth.mode_freq,
               1e-3 * r[k]->truth.peak_axle_amp, 1e3 * r[k]->truth.iq_per_axle,
               1e3 * r[k]->truth.id_per_axle);
    }
    for (int k = 3; k <= 4; k++) {
        const torsio_sim_result *x = r[k];
        double fs = x->fs;
        int64_t k10 = (int64_t)(10.0 * fs);
        double before = 0, after = 0;
        for (int64_t i = 0; i < k10; i++)
            before = fmax(before, fmax(x->data[TORSIO_CH_W_L][i], x->data[TORSIO_CH_W_R][i]));
        for (int64_t i = k10; i < x->frames; i++)
            after = fmax(after, fmax(x->data[TORSIO_CH_W_L][i], x->data[TORSIO_CH_W_R][i]));
        CHECK(before < 0.3, "L %.2f: slip %.3f m/s before the drop", level[k], before);
        CHECK(after > 1.5, "L %.2f: peak slip only %.3f m/s after the drop", level[k], after);
        double td = x->antislip_detect_time;
        CHECK(td > 10.0 && td < 10.5, "L %.2f: detection at %.3f s", level[k], td);
        CHECK(x->antislip_min_torque < 0.2 * x->drive.M_max, "L %.2f: torque only cut to %.0f",
              level[k], x->antislip_min_torque);
        /* adhesion regained: the first slip label after the drop ends within 1.5 s */
        double end = -1;
        for (int j = 0; j < x->n_labels; j++)
            if (x->labels[j].kind == TORSIO_LABEL_SLIP && x->labels[j].start >= 10.0) {
                end = x->labels[j].end;
                break;
            }
        CHECK(end > 10.0 && end < 11.5, "L %.2f: slip label ends at %.3f s", level[k], end);
        int tors = 0;
        for (int j = 0; j < x->n_labels; j++)
            tors += x->labels[j].kind == TORSIO_LABEL_TORSION;
        CHECK(tors > 0, "L %.2f: no torsion label", level[k]);
        CHECK_REL(x->truth.mode_freq, x->truth.mode_freq_pred, 0.03, "oscillation frequency");
        CHECK(x->truth.peak_axle_amp > 1.5 * x->scenario.torsion_threshold,
              "L %.2f: peak axle amplitude %.0f N m", level[k], x->truth.peak_axle_amp);
        double iq = x->truth.iq_per_axle;
        CHECK(iq > 0.01e-3 && iq < 0.1e-3, "L %.2f: i1q transfer %.4g A/kN m", level[k], 1e3 * iq);
        CHECK(iq * x->truth.peak_axle_amp < 0.05 * 860.0, "L %.2f: i1q oscillation %.1f A",
              level[k], iq * x->truth.peak_axle_amp);
        CHECK(x->truth.id_per_axle > 0.005e-3 && x->truth.id_per_axle < 0.1e-3,
              "L %.2f: i1d transfer %.4g A/kN m", level[k], 1e3 * x->truth.id_per_axle);
    }
    for (int k = 1; k < 5; k++)
        CHECK(r[k]->truth.peak_slip_velocity > r[k - 1]->truth.peak_slip_velocity,
              "peak slip does not grow from Level %.2f (%.3f) to %.2f (%.3f)", level[k - 1],
              r[k - 1]->truth.peak_slip_velocity, level[k], r[k]->truth.peak_slip_velocity);
    for (int k = 0; k < 3; k++) {
        CHECK(isnan(r[k]->antislip_detect_time), "L %.2f: protection acted at %.3f", level[k],
              r[k]->antislip_detect_time);
        int slip = 0;
        for (int j = 0; j < r[k]->n_labels; j++)
            slip += r[k]->labels[j].kind == TORSIO_LABEL_SLIP;
        CHECK(slip == 0, "L %.2f: %d slip labels", level[k], slip);
    }
    for (int k = 5; k < 7; k++) {
        if (level[k] > 0.0)
            CHECK(r[k]->truth.peak_axle_amp < r[k]->scenario.torsion_threshold,
                  "fast L %.2f: oscillation %.0f N m built", level[k], r[k]->truth.peak_axle_amp);
        CHECK(r[k]->truth.peak_axle_amp < 0.5 * r[k - 2]->truth.peak_axle_amp,
              "fast L %.2f: oscillation %.0f N m, slow %.0f", level[k], r[k]->truth.peak_axle_amp,
              r[k - 2]->truth.peak_axle_amp);
        CHECK(r[k]->antislip_detect_time < r[k - 2]->antislip_detect_time,
              "fast L %.2f: not faster", level[k]);
        CHECK(r[k]->truth.peak_slip_velocity < r[k - 2]->truth.peak_slip_velocity,
              "fast L %.2f: peak slip not smaller", level[k]);
    }
    for (int k = 0; k < NR; k++)
        torsio_sim_result_free(r[k]);
    return check_report();
}
