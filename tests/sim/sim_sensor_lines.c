/* Phase current sensor errors (docs/model.md §5): offsets per phase sensor put a line at f1 into
 * i1d and i1q of amplitude |(2/3)(o_a + o_b a + o_c a^2)| (a = e^(j 2 pi/3)); unequal gains a line
 * at 2 f1 of |(g_a + g_b a^2 + g_c a)/3| |i1|. Two runs, with and without the errors (no noise,
 * no ADC, no inverter lines, same seed): the difference of their i1q and i1d is demodulated at
 * h f1 with the phase integrated from the f1 channel. Tolerance 3 % (the f1 channel is float and
 * the current varies a little over the run). The sidecar's line list (result.sensors) carries the
 * same amplitudes. */
#include "check.h"
#include "sim_common.h"

#include <complex.h>

static double line_amp(const torsio_sim_result *a, const torsio_sim_result *b, int ch, int h)
{
    double complex acc = 0.0;
    double g = 0.0, dt = 1.0 / a->fs;
    int64_t n = a->frames, k0 = n / 10;
    for (int64_t k = 0; k < n; k++) {
        if (k > 0)
            g += M_PI * dt * ((double)a->data[TORSIO_CH_F1][k] + a->data[TORSIO_CH_F1][k - 1]);
        if (k >= k0)
            acc += ((double)a->data[ch][k] - b->data[ch][k]) * cexp(-I * (double)h * g);
    }
    return 2.0 * cabs(acc) / (double)(n - k0);
}

int main(void)
{
    torsio_scenario base;
    torsio_scenario_default(&base);
    base.duration = 2.0;
    base.v0 = 10.0;
    base.n_points[0] = base.n_points[1] = 1;
    base.noise_A = 0.0;
    base.adc_bits = 0;
    base.n_lines = 0;
    base.q_rms = 0.0;
    for (int k = 0; k < 3; k++)
        base.offset_A[k] = base.gain_err[k] = 0.0;
    torsio_scenario off = base, gain = base;
    off.offset_A[0] = 3.0;
    off.offset_A[1] = -1.0;
    off.offset_A[2] = 0.5;
    gain.gain_err[0] = 0.01;
    gain.gain_err[1] = -0.004;
    gain.gain_err[2] = 0.0;
    torsio_sim_result *r0 = run_or_die(NULL, &base), *ro = run_or_die(NULL, &off),
                      *rg = run_or_die(NULL, &gain);
    const double complex a = cexp(2.0 * M_PI * I / 3.0);
    double want_o = cabs((2.0 / 3.0) * (3.0 - 1.0 * a + 0.5 * conj(a)));
    double i1 =
        hypot(r0->data[TORSIO_CH_I1D][r0->frames / 2], r0->data[TORSIO_CH_I1Q][r0->frames / 2]);
    double want_g = cabs((0.01 - 0.004 * conj(a)) / 3.0) * i1;
    for (int ch = TORSIO_CH_I1Q; ch <= TORSIO_CH_I1D; ch++) {
        const char *nm = torsio_sim_channel_name(ch);
        double o1 = line_amp(ro, r0, ch, 1), o2 = line_amp(ro, r0, ch, 2);
        double g1 = line_amp(rg, r0, ch, 1), g2 = line_amp(rg, r0, ch, 2);
        printf("%s: offsets: f1 %.3f A (want %.3f), 2 f1 %.3f A; gains: 2 f1 %.3f A (want %.3f), "
               "f1 %.3f A\n",
               nm, o1, want_o, o2, g2, want_g, g1);
        CHECK_REL(o1, want_o, 0.03, "offset line at f1");
        CHECK(o2 < 0.02 * want_o, "%s: offsets put %.3f A at 2 f1", nm, o2);
        CHECK_REL(g2, want_g, 0.03, "gain line at 2 f1");
        CHECK(g1 < 0.02 * want_g, "%s: gains put %.3f A at f1", nm, g1);
    }
    /* the line list the sidecar is written from */
    int found_o = 0, found_g = 0;
    for (int k = 0; k < ro->sensors.n_lines; k++)
        if (ro->sensors.line[k].kind == TORSIO_IFLINE_OFFSET) {
            found_o = 1;
            CHECK_REL(ro->sensors.line[k].amp, want_o, 1e-9, "listed offset line");
        }
    for (int k = 0; k < rg->sensors.n_lines; k++)
        if (rg->sensors.line[k].kind == TORSIO_IFLINE_GAIN) {
            found_g = 1;
            CHECK_REL(rg->sensors.line[k].rel * i1, want_g, 0.01, "listed gain line");
        }
    CHECK(found_o && found_g, "line list: offset %d, gain %d", found_o, found_g);
    CHECK(r0->sensors.n_lines == 0, "no lines listed without errors (%d)", r0->sensors.n_lines);
    torsio_sim_result_free(r0);
    torsio_sim_result_free(ro);
    torsio_sim_result_free(rg);
    return check_report();
}
