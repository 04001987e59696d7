/* The detector hook of `torsio demo` (see demo_detect.h). Until the streaming detector is
 * integrated, it says so and reports nothing. */
#include "demo_detect.h"

int sim_demo_detect(const torsio_drive *d, const float *i1q, int64_t n, double fs,
                    const torsio_sim_result *truth, FILE *out)
{
    (void)d;
    (void)i1q;
    (void)n;
    (void)fs;
    (void)truth;
    (void)out;
    return -1; /* no detector built in yet */
}
