/* Level schedules: on a distance basis the Level changes where the vehicle has travelled the
 * given distance (checked against the integral of v, within two samples), per wheel (only the
 * left wheel drops here), and with a ramp the change is linear over the ramp length. The Polach
 * law runs through the same scenario and the slip label follows its own peak. */
#include "check.h"
#include "sim_common.h"

#include <string.h>

int main(void)
{
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    char msg[300];
    int rc = torsio_scenario_from_json(
        "{\"duration\": 6, \"adhesion\": {\"basis\": \"distance\", \"ramp\": 5, "
        "\"left\": [[0, 1], [20, 0.6]], \"right\": [[0, 1]]}}",
        &sc, msg, sizeof msg);
    CHECK(rc == 0, "scenario: %s", msg);
    torsio_sim_result *r = run_or_die(NULL, &sc);
    const float *v = r->data[TORSIO_CH_V], *ll = r->data[TORSIO_CH_LEVEL_L];
    const float *lr = r->data[TORSIO_CH_LEVEL_R];
    double x = 0, t20 = -1, t25 = -1, tl0 = -1, tl1 = -1;
    int right_ok = 1;
    for (int64_t k = 1; k < r->frames; k++) {
        x += 0.5 * (v[k] + v[k - 1]) / r->fs;
        double t = (double)k / r->fs;
        if (t20 < 0 && x >= 20.0)
            t20 = t;
        if (t25 < 0 && x >= 25.0)
            t25 = t;
        if (tl0 < 0 && ll[k] < 1.0f)
            tl0 = t;
        if (tl1 < 0 && ll[k] <= 0.6f + 1e-6f)
            tl1 = t;
        right_ok &= lr[k] == 1.0f;
    }
    CHECK(fabs(tl0 - t20) <= 2.0 / r->fs, "Level starts falling at %.4f s, x = 20 m at %.4f s", tl0,
          t20);
    CHECK(fabs(tl1 - t25) <= 2.0 / r->fs, "Level reaches 0.6 at %.4f s, x = 25 m at %.4f s", tl1,
          t25);
    CHECK(right_ok, "right wheel Level changed");
    int64_t km = (int64_t)(0.5 * (t20 + t25) * r->fs);
    CHECK_NEAR(ll[km], 0.8, 0.02, "Level mid-ramp");
    printf("distance schedule: ramp %.4f .. %.4f s (x = 20 .. 25 m at %.4f .. %.4f s)\n", tl0, tl1,
           t20, t25);
    torsio_sim_result_free(r);

    /* Polach law: dry start, drop to wet at 2 s; slip beyond its peak gets labelled */
    torsio_scenario_default(&sc);
    sc.duration = 5.0;
    sc.adhesion = TORSIO_SIM_ADH_POLACH;
    sc.points[0][1].at = sc.points[1][1].at = 2.0;
    torsio_scenario_set_drop_level(&sc, 0.0);
    r = run_or_die(NULL, &sc);
    int slip = 0;
    for (int j = 0; j < r->n_labels; j++)
        slip += r->labels[j].kind == TORSIO_LABEL_SLIP && r->labels[j].start >= 2.0;
    CHECK(slip > 0, "Polach wet: no slip label");
    CHECK(r->antislip_detect_time > 2.0, "Polach wet: protection at %.3f", r->antislip_detect_time);
    printf("Polach: peak slip %.3f m/s, detection %.3f s, %d slip labels\n",
           r->truth.peak_slip_velocity, r->antislip_detect_time, slip);
    torsio_sim_result_free(r);
    return check_report();
}
