/* The seed scenario (20 s, Level drop at 10 s, slow protection) under each controller variant
 * (docs/model.md, "Control"; scenario keys motor.decoupling, motor.tau_speed, motor.f_bw_i,
 * antislip.speed_source): the slip cue in the noise-free controller currents (extreme change of
 * the 10 ms mean of i1q and i1d within 150 ms of the drop), the protection's first detection,
 * the peak axle-torque oscillation amplitude and i1q's transfer at the mode, for Levels 0.25 and
 * 0, averaged over seeds 1..N (default 3). Usage: torsio_bench_variants [seeds] */
#include "torsio/sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct variant {
    const char *name;
    int decoupling, source;
    double tau, bw;
} variant;

int main(int argc, char **argv)
{
    int seeds = argc > 1 ? atoi(argv[1]) : 3;
    if (seeds < 1 || seeds > 100)
        seeds = 3;
    static const variant vs[] = {
        {"classic (torsio 0.1)", 0, 0, 0.010, 150.0},
        {"decoupling measured", 1, 0, 0.010, 150.0},
        {"speed lag 1 ms", 0, 0, 0.001, 150.0},
        {"speed lag 20 ms", 0, 0, 0.020, 150.0},
        {"bandwidth 50 Hz", 0, 0, 0.010, 50.0},
        {"bandwidth 300 Hz", 0, 0, 0.010, 300.0},
        {"protection: true speed", 0, 1, 0.010, 150.0},
        {"protection: slowest axle", 0, 2, 0.010, 150.0},
    };
    static const double levels[] = {0.25, 0.0};
    printf("seed scenario, means over seeds 1..%d\n", seeds);
    printf("%-26s %5s %9s %9s %10s %12s %12s\n", "variant", "Level", "di1q [A]", "di1d [A]",
           "protect [s]", "axle [kN m]", "i1q [A/kN m]");
    for (size_t v = 0; v < sizeof vs / sizeof vs[0]; v++)
        for (int l = 0; l < 2; l++) {
            double s[5] = {0, 0, 0, 0, 0};
            int ns[5] = {0, 0, 0, 0, 0};
            for (int seed = 1; seed <= seeds; seed++) {
                torsio_scenario sc;
                torsio_scenario_default(&sc);
                torsio_scenario_classic_control(&sc);
                sc.decoupling = vs[v].decoupling;
                sc.as_speed_source = vs[v].source;
                sc.tau_speed = vs[v].tau;
                sc.f_bw_i = vs[v].bw;
                sc.seed = (uint64_t)seed;
                torsio_scenario_set_drop_level(&sc, levels[l]);
                torsio_sim_result *r = NULL;
                char msg[600];
                if (torsio_sim_run(NULL, &sc, &r, msg, sizeof msg) != 0) {
                    fprintf(stderr, "%s: %s\n", vs[v].name, msg);
                    return 1;
                }
                double x[5] = {r->truth.diq_drop, r->truth.did_drop, r->antislip_detect_time,
                               r->truth.peak_axle_amp / 1e3, r->truth.iq_per_axle * 1e3};
                for (int j = 0; j < 5; j++)
                    if (isfinite(x[j])) {
                        s[j] += x[j];
                        ns[j]++;
                    }
                torsio_sim_result_free(r);
            }
            double m[5];
            for (int j = 0; j < 5; j++)
                m[j] = ns[j] ? s[j] / ns[j] : NAN;
            printf("%-26s %5.2f %9.2f %9.2f %10.3f %12.1f %12.4f\n", vs[v].name, levels[l], m[0],
                   m[1], m[2], m[3], m[4]);
        }
    return 0;
}
