/* The streaming detector in `torsio demo`. The demo calls it for every simulated trace with the
 * measured current i1q (n samples at fs) and the ground truth; it runs the detector of detect/ on
 * i1q alone and prints its events, their latency against the labels and against the speed-based
 * protection, and the events that match no label. */
#ifndef TORSIO_SIM_DEMO_DETECT_H
#define TORSIO_SIM_DEMO_DETECT_H

#include "torsio/sim.h"

#include <stdint.h>
#include <stdio.h>

/* Run the detector on i1q [A] (n samples at fs [Hz]) of a trace simulated with drive d; print its
 * events to out. Returns the number of events. */
int sim_demo_detect(const torsio_drive *d, const float *i1q, int64_t n, double fs,
                    const torsio_sim_result *truth, FILE *out);

#endif
