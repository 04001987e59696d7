/* Bad input through the API: malformed scenario JSON, unknown keys, wrong types, non-finite
 * values, Level outside [0, 1], negative duration, absurd output rate, bad output extension, a
 * start torque the adhesion cannot carry. Each gives its own code, a message naming the key, and
 * leaves the scenario (or the file system) untouched. */
#include "check.h"
#include "sim_common.h"

#include <string.h>
#include <unistd.h>

static void expect(const char *json, int code, const char *needle)
{
    torsio_scenario sc, orig;
    torsio_scenario_default(&sc);
    orig = sc;
    char msg[400] = "";
    int rc = torsio_scenario_from_json(json, &sc, msg, sizeof msg);
    CHECK(rc == code, "%s: code %d (%s), want %d", json, rc, msg, code);
    CHECK(!needle || strstr(msg, needle), "%s: message '%s' lacks '%s'", json, msg, needle);
    CHECK(memcmp(&sc, &orig, sizeof sc) == 0, "%s: scenario modified on failure", json);
}

int main(void)
{
    expect("{", TORSIO_SIM_ERR_JSON, "malformed");
    expect("[1, 2]", TORSIO_SIM_ERR_TYPE, "object");
    expect("{\"durations\": 3}", TORSIO_SIM_ERR_UNKNOWN, "durations");
    expect("{\"sensors\": {\"fss\": 3}}", TORSIO_SIM_ERR_UNKNOWN, "sensors.fss");
    expect("{\"v0\": \"fast\"}", TORSIO_SIM_ERR_TYPE, "v0");
    expect("{\"duration\": -5}", TORSIO_SIM_ERR_RANGE, "duration");
    expect("{\"duration\": 1e999}", TORSIO_SIM_ERR_NONFINITE, "duration");
    expect("{\"sensors\": {\"fs\": 1e9}}", TORSIO_SIM_ERR_RANGE, "sensors.fs");
    expect("{\"sensors\": {\"fs\": 0.5}}", TORSIO_SIM_ERR_RANGE, "sensors.fs");
    expect("{\"adhesion\": {\"left\": [[0, 1], [5, 1.5]]}}", TORSIO_SIM_ERR_RANGE,
           "adhesion.left[1]");
    expect("{\"adhesion\": {\"both\": [[0, -0.1]]}}", TORSIO_SIM_ERR_RANGE, "adhesion");
    expect("{\"adhesion\": {\"left\": [[5, 1], [2, 0.5]]}}", TORSIO_SIM_ERR_RANGE, "ascend");
    expect("{\"adhesion\": {\"law\": \"ice\"}}", TORSIO_SIM_ERR_TYPE, "adhesion.law");
    expect("{\"antislip\": {\"delay\": -1}}", TORSIO_SIM_ERR_RANGE, "antislip.delay");
    expect("{\"channels\": [\"i1q\", \"nope\"]}", TORSIO_SIM_ERR_RANGE, "nope");
    expect("{\"seed\": 1.5}", TORSIO_SIM_ERR_RANGE, "seed");

    /* A good one parses, round-trips through to_json and keeps its values. */
    torsio_scenario sc, back;
    torsio_scenario_default(&sc);
    char msg[400];
    CHECK(torsio_scenario_from_json("{\"duration\": 3, \"adhesion\": {\"basis\": \"distance\", "
                                    "\"left\": [[0, 1], [50, 0.2]]}, \"antislip\": {\"preset\": "
                                    "\"fast\"}, \"channels\": [\"i1q\", \"M_S\"]}",
                                    &sc, msg, sizeof msg) == 0,
          "good scenario: %s", msg);
    CHECK(sc.duration == 3.0 && sc.level_basis == TORSIO_BASIS_DISTANCE &&
              sc.points[0][1].level == 0.2 && sc.as_w_trigger == 0.5 && sc.channel_mask_set,
          "good scenario values");
    char *j = torsio_scenario_to_json(&sc);
    torsio_scenario_default(&back);
    CHECK(j && torsio_scenario_from_json(j, &back, msg, sizeof msg) == 0, "round trip: %s", msg);
    CHECK(memcmp(&sc, &back, sizeof sc) == 0, "round trip changed the scenario");
    free(j);

    /* NaN and out-of-range values set through the API are caught by validation and the run. */
    torsio_scenario_default(&sc);
    sc.duration = NAN;
    CHECK(torsio_scenario_validate(&sc, msg, sizeof msg) == TORSIO_SIM_ERR_NONFINITE &&
              strstr(msg, "duration"),
          "NaN duration: %s", msg);
    torsio_sim_result *r = (torsio_sim_result *)1;
    CHECK(torsio_sim_run(NULL, &sc, &r, msg, sizeof msg) == TORSIO_SIM_ERR_NONFINITE && !r,
          "run with NaN duration");
    torsio_scenario_default(&sc);
    CHECK(torsio_scenario_set_drop_level(&sc, 1.5) == TORSIO_SIM_ERR_RANGE, "drop level 1.5");
    CHECK(torsio_scenario_set_drop_level(&sc, NAN) == TORSIO_SIM_ERR_RANGE, "drop level NaN");
    sc.points[0][1].level = 2.0;
    CHECK(torsio_scenario_validate(&sc, msg, sizeof msg) == TORSIO_SIM_ERR_RANGE &&
              strstr(msg, "adhesion.left[1]"),
          "Level 2: %s", msg);

    /* Start torque the adhesion cannot carry: no consistent initial state. */
    torsio_scenario_default(&sc);
    sc.n_points[0] = sc.n_points[1] = 1;
    sc.points[0][0].level = sc.points[1][0].level = 0.0;
    CHECK(torsio_sim_run(NULL, &sc, &r, msg, sizeof msg) == TORSIO_SIM_ERR_INIT && !r,
          "start above adhesion: %s", msg);

    /* A run that exhausts the solver's step budget (here by a 0.1 us maximum step) fails with
     * the simulated time and leaves no result. */
    torsio_scenario_default(&sc);
    sc.duration = 0.5;
    sc.max_step = 1e-7;
    r = (torsio_sim_result *)1;
    msg[0] = '\0';
    CHECK(torsio_sim_run(NULL, &sc, &r, msg, sizeof msg) == TORSIO_SIM_ERR_SOLVER && !r &&
              strstr(msg, "t = "),
          "step budget: %s", msg);
    printf("step budget: %s\n", msg);

    /* Invalid drive */
    torsio_drive d;
    torsio_drive_default(&d);
    d.c_S = -1.0;
    torsio_scenario_default(&sc);
    CHECK(torsio_sim_run(&d, &sc, &r, msg, sizeof msg) == TORSIO_SIM_ERR_DRIVE && !r,
          "bad drive: %s", msg);

    /* Bad output extension: error, nothing written. */
    torsio_scenario_default(&sc);
    sc.duration = 0.2;
    r = run_or_die(NULL, &sc);
    char dir[] = "/tmp/torsio_sim_bad_XXXXXX";
    CHECK(mkdtemp(dir) != NULL, "mkdtemp");
    char path[600];
    snprintf(path, sizeof path, "%s/out.mp3", dir);
    CHECK(torsio_sim_write(r, path, msg, sizeof msg) == TORSIO_SIM_ERR_FORMAT, "mp3: %s", msg);
    CHECK(access(path, F_OK) != 0, "out.mp3 exists");
    snprintf(path, sizeof path, "%s/no/such/dir/out.flac", dir);
    CHECK(torsio_sim_write(r, path, msg, sizeof msg) == TORSIO_SIM_ERR_IO, "bad dir: %s", msg);
    torsio_trace *t = (torsio_trace *)1;
    CHECK(torsio_trace_read(path, &t, msg, sizeof msg) != 0 && !t, "read missing trace");
    torsio_sim_result_free(r);
    rmdir(dir);

    /* Every code has its own message. */
    for (int a = 0; a <= TORSIO_SIM_ERR_DRIVE; a++) {
        CHECK(torsio_sim_strerror(a) != NULL, "strerror(%d) NULL", a);
        for (int b = 0; b < a; b++)
            CHECK(strcmp(torsio_sim_strerror(a), torsio_sim_strerror(b)) != 0,
                  "codes %d and %d share a message", a, b);
    }
    CHECK(torsio_sim_strerror(-1) != NULL && torsio_sim_strerror(999) != NULL, "strerror range");
    torsio_sim_result_free(NULL);
    torsio_trace_free(NULL);
    return check_report();
}
