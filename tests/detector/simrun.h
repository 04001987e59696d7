/* Run the detector over a simulated trace (torsio_sim) and compare with its labels. */
#ifndef TORSIO_DET_SIMRUN_H
#define TORSIO_DET_SIMRUN_H

#include <stdio.h>

#include "synth.h"
#include "torsio/sim.h"

/* Frames for the detector from a result: i1q [, i1d, i1q*] by the input mask. Caller frees. */
static inline float *sim_frames(const torsio_sim_result *r, unsigned inputs, int *nin)
{
    int k = 1;
    int ch[4] = {TORSIO_CH_I1Q, -1, -1, -1};
    if (inputs & TORSIO_IN_ID)
        ch[k++] = TORSIO_CH_I1D;
    if (inputs & TORSIO_IN_IQ_REF)
        ch[k++] = TORSIO_CH_I1Q_REF;
    if (inputs & TORSIO_IN_ID_REF)
        ch[k++] = TORSIO_CH_I1D_REF;
    float *f = malloc(sizeof(float) * (size_t)r->frames * (size_t)k);
    for (int64_t i = 0; i < r->frames; i++)
        for (int c = 0; c < k; c++)
            f[i * k + c] = r->data[ch[c]][i];
    *nin = k;
    return f;
}

static inline torsio_sim_result *sim_seed(double level, uint64_t seed, int fast, double demand)
{
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    torsio_scenario_set_drop_level(&sc, level);
    sc.seed = seed;
    if (fast)
        torsio_scenario_fast_antislip(&sc);
    if (demand >= 0)
        sc.M_demand = demand;
    torsio_sim_result *r = NULL;
    char msg[256];
    if (torsio_sim_run(NULL, &sc, &r, msg, sizeof msg) != 0) {
        fprintf(stderr, "sim: %s\n", msg);
        return NULL;
    }
    return r;
}

/* first label of a kind, or NULL */
static inline const torsio_sim_label *sim_label(const torsio_sim_result *r, int kind)
{
    const torsio_sim_label *best = NULL;
    for (int i = 0; i < r->n_labels; i++)
        if (r->labels[i].kind == kind && (!best || r->labels[i].start < best->start))
            best = &r->labels[i];
    return best;
}

/* Is [start of event] inside some label of kind (widened by slack seconds at both ends)? */
static inline int in_label(const torsio_sim_result *r, int kind, double t, double slack)
{
    for (int i = 0; i < r->n_labels; i++)
        if (r->labels[i].kind == kind && t >= r->labels[i].start - slack &&
            t <= r->labels[i].end + slack)
            return 1;
    return 0;
}

#endif
