/* Phase current sensor errors (docs/model.md §5): offsets per phase sensor put a line at f1 into
 * i1d and i1q of amplitude |(2/3)(o_a + o_b a + o_c a^2)| (a = e^(j 2 pi/3)); unequal gains a line
 * at 2 f1 of |(g_a + g_b a^2 + g_c a)/3| |i1|. Two runs, with and without the errors (no noise,
 * no ADC, no inverter lines, same seed): the difference of their i1q and i1d is demodulated at
 * h f1 with the phase integrated from the f1 channel. Tolerance 3 % (the f1 channel is float and
 * the current varies a little over the run). The sidecar's line list (result.sensors) carries the
 * same amplitudes.
 * Stationary lines (scenario sensors.lines [{"hz", "amp_A"}]): the difference of a run with two
 * lines (60 Hz 1 A, 17.5 Hz 0.4 A) and without, demodulated at the fixed frequencies, is each line
 * at its amplitude within 0.5 % in i1q and i1d (only float rounding separates them; nothing else of
 * the run changes: the reference currents are bit-identical), the sidecar lists them with kind
 * "stationary" and "hz", and bad line specs are refused naming the key. */
#include "check.h"
#include "sim_common.h"

#include <complex.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* amplitude at a fixed frequency f [Hz] of channel ch of a minus b (whole record) */
static double fixed_amp(const torsio_sim_result *a, const torsio_sim_result *b, int ch, double f)
{
    double complex acc = 0.0;
    int64_t n = a->frames;
    for (int64_t k = 0; k < n; k++)
        acc += ((double)a->data[ch][k] - b->data[ch][k]) *
               cexp(-2.0 * M_PI * I * f * (double)k / a->fs);
    return 2.0 * cabs(acc) / (double)n;
}

static void stationary_lines(const torsio_scenario *base, const torsio_sim_result *r0)
{
    torsio_scenario st = *base;
    char msg[600];
    int rc = torsio_scenario_from_json(
        "{\"sensors\": {\"lines\": [{\"hz\": 60, \"amp_A\": 1.0}, {\"hz\": 17.5, "
        "\"amp_A\": 0.4}]}}",
        &st, msg, sizeof msg);
    CHECK(rc == 0, "sensors.lines parse: %s", msg);
    CHECK(st.n_stat == 2 && st.stat_hz[1] == 17.5 && st.stat_A[0] == 1.0, "parsed %d lines",
          st.n_stat);
    torsio_sim_result *rs = run_or_die(NULL, &st);
    /* 2 s record: whole numbers of cycles of both lines, so the demodulation has no leakage */
    for (int ch = TORSIO_CH_I1Q; ch <= TORSIO_CH_I1D; ch++) {
        double a60 = fixed_amp(rs, r0, ch, 60.0), a17 = fixed_amp(rs, r0, ch, 17.5);
        double a40 = fixed_amp(rs, r0, ch, 40.0);
        printf("%s: stationary lines 60 Hz %.4f A (want 1), 17.5 Hz %.4f A (want 0.4), 40 Hz "
               "%.5f A\n",
               torsio_sim_channel_name(ch), a60, a17, a40);
        CHECK_REL(a60, 1.0, 0.005, "stationary line 60 Hz");
        CHECK_REL(a17, 0.4, 0.005, "stationary line 17.5 Hz");
        CHECK(a40 < 0.005, "nothing at 40 Hz: %.4f A", a40);
    }
    CHECK(memcmp(rs->data[TORSIO_CH_I1Q_REF], r0->data[TORSIO_CH_I1Q_REF],
                 (size_t)r0->frames * sizeof(float)) == 0,
          "the lines change the references");
    int nst = 0;
    for (int k = 0; k < rs->sensors.n_lines; k++)
        if (rs->sensors.line[k].kind == TORSIO_IFLINE_STATIONARY) {
            CHECK(rs->sensors.line[k].harmonic == 0, "stationary harmonic %d",
                  rs->sensors.line[k].harmonic);
            CHECK(rs->sensors.line[k].hz == st.stat_hz[nst] &&
                      rs->sensors.line[k].amp == st.stat_A[nst],
                  "listed line %d: %g Hz %g A", nst, rs->sensors.line[k].hz,
                  rs->sensors.line[k].amp);
            nst++;
        }
    CHECK(nst == 2, "%d stationary lines listed", nst);
    /* the sidecar records them for the bench's oracle */
    char dir[] = "/tmp/sim_lines_XXXXXX";
    CHECK(mkdtemp(dir) != NULL, "mkdtemp");
    char path[256], side[300];
    snprintf(path, sizeof path, "%s/l.flac", dir);
    rc = torsio_sim_write(rs, path, msg, sizeof msg);
    CHECK(rc == 0, "write: %s", msg);
    snprintf(side, sizeof side, "%s.json", path);
    FILE *f = fopen(side, "rb");
    static char text[1 << 20];
    size_t nt = f ? fread(text, 1, sizeof text - 1, f) : 0;
    if (f)
        fclose(f);
    size_t m = 0; /* the sidecar is indented: compare without white space */
    for (size_t k = 0; k < nt; k++)
        if (text[k] != ' ' && text[k] != '\t' && text[k] != '\n')
            text[m++] = text[k];
    text[m] = '\0';
    CHECK(strstr(text, "{\"kind\":\"stationary\",\"harmonic\":0,\"amp\":1,\"hz\":60}") &&
              strstr(text, "{\"kind\":\"stationary\",\"harmonic\":0,\"amp\":0.4,\"hz\":17.5}"),
          "sidecar sensors.lines lacks the stationary lines");
    CHECK(strstr(text, "\"lines\":[{\"hz\":60,\"amp_A\":1},{\"hz\":17.5,\"amp_A\":0.4}]") != NULL,
          "sidecar scenario lacks sensors.lines");
    char aux[300];
    for (int k = 1; k <= 4; k++) {
        snprintf(aux, sizeof aux, "%s/l.aux%d.flac", dir, k);
        unlink(aux);
    }
    unlink(side);
    unlink(path);
    rmdir(dir);
    torsio_sim_result_free(rs);

    /* bad specs, each naming the key */
    static const struct {
        const char *json, *frag;
    } bad[] = {
        {"{\"sensors\": {\"lines\": [{\"hz\": 2500, \"amp_A\": 1}]}}", "sensors.lines[0].hz"},
        {"{\"sensors\": {\"lines\": [{\"hz\": 0, \"amp_A\": 1}]}}", "sensors.lines[0].hz"},
        {"{\"sensors\": {\"lines\": [{\"hz\": 50, \"amp_A\": -1}]}}", "sensors.lines[0].amp_A"},
        {"{\"sensors\": {\"lines\": [{\"hz\": 50}]}}", "sensors.lines[0].amp_A: missing"},
        {"{\"sensors\": {\"lines\": [{\"hz\": 50, \"amp_A\": 1, \"f\": 2}]}}",
         "sensors.lines[0].f: unknown key"},
        {"{\"sensors\": {\"lines\": [{\"hz\": 50, \"amp_A\": 1}, 3]}}", "sensors.lines[1]"},
        {"{\"sensors\": {\"lines\": {\"hz\": 50}}}", "sensors.lines"},
        {"{\"sensors\": {\"lines\": [{\"hz\": \"50\", \"amp_A\": 1}]}}",
         "sensors.lines[0].hz: expected a number"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        torsio_scenario sb;
        torsio_scenario_default(&sb);
        msg[0] = '\0';
        rc = torsio_scenario_from_json(bad[k].json, &sb, msg, sizeof msg);
        if (rc == 0)
            rc = torsio_scenario_validate(&sb, msg, sizeof msg);
        CHECK(rc != 0 && strstr(msg, bad[k].frag), "%s: rc %d, message '%s' (want '%s')",
              bad[k].json, rc, msg, bad[k].frag);
    }
}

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
    base.q_rms = 0.0;
    ideal_sensors(&base);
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
    stationary_lines(&base, r0);
    torsio_sim_result_free(r0);
    torsio_sim_result_free(ro);
    torsio_sim_result_free(rg);
    return check_report();
}
