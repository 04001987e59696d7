/* Helpers shared by the simulator tests: scenarios for closed-form checks. Header only. */
#ifndef TORSIO_TEST_SIM_COMMON_H
#define TORSIO_TEST_SIM_COMMON_H

#include "torsio/sim.h"

#include <stdio.h>
#include <stdlib.h>

/* A scenario with nothing but the mechanics: ideal torque source at M [N m], no contact, no
 * wheel-load variation, no protection, constant Level 1. */
static inline void bare_scenario(torsio_scenario *sc, double M, double duration)
{
    torsio_scenario_default(sc);
    sc->duration = duration;
    sc->v0 = 10.0;
    sc->M_start = M;
    sc->M_demand = M;
    sc->motor = TORSIO_SIM_MOTOR_TORQUE;
    sc->adhesion = TORSIO_SIM_ADH_NONE;
    sc->q_rms = 0.0;
    sc->antislip = 0;
    sc->n_points[0] = sc->n_points[1] = 1;
    sc->points[0][0].level = sc->points[1][0].level = 1.0;
}

/* Ideal sensors: no noise, no ADC, no sensor lines, no phase-sensor offsets or gain errors. */
static inline void ideal_sensors(torsio_scenario *sc)
{
    sc->noise_A = 0.0;
    sc->adc_bits = 0;
    sc->n_lines = 0;
    for (int k = 0; k < 3; k++)
        sc->offset_A[k] = sc->gain_err[k] = 0.0;
}

static inline torsio_sim_result *run_or_die(const torsio_drive *d, const torsio_scenario *sc)
{
    torsio_sim_result *r = NULL;
    char msg[600];
    int rc = torsio_sim_run(d, sc, &r, msg, sizeof msg);
    if (rc != 0) {
        fprintf(stderr, "torsio_sim_run failed (%d): %s\n", rc, msg);
        exit(1);
    }
    return r;
}

#endif
