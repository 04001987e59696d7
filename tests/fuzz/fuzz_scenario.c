/* Fuzz target: the scenario (torsio/sim.h). The bytes are parsed over the embedded seed scenario
 * as JSON text (torsio_scenario_from_json) and, through a file, with torsio_scenario_load (what
 * `torsio sim` does; the file keeps any NUL byte). Contract checked: a failure returns a code of
 * torsio_sim_err with a message and leaves the scenario untouched; a success validates, and
 * saving then loading gives the same scenario (torsio_scenario_to_json of both is the same
 * text). */
#include <string.h>

#include "fuzz.h"
#include "torsio/sim.h"

static void check_one(int rc, const torsio_scenario *sc, const torsio_scenario *before,
                      const char *msg, const char *how)
{
    if (rc != 0) {
        FUZZ_REQUIRE(rc > 0 && rc <= TORSIO_SIM_ERR_DRIVE, "%s: code %d", how, rc);
        FUZZ_REQUIRE(msg[0] != '\0', "%s: code %d without a message", how, rc);
        FUZZ_REQUIRE(memcmp(sc, before, sizeof *sc) == 0, "%s: failure changed the scenario", how);
        return;
    }
    char vmsg[256] = "";
    int v = torsio_scenario_validate(sc, vmsg, sizeof vmsg);
    FUZZ_REQUIRE(v == 0, "%s: accepted a scenario that does not validate: %s", how, vmsg);
    char *j1 = torsio_scenario_to_json(sc);
    FUZZ_REQUIRE(j1 != NULL, "%s: to_json", how);
    torsio_scenario s2;
    torsio_scenario_default(&s2);
    char m2[256] = "";
    int rc2 = torsio_scenario_from_json(j1, &s2, m2, sizeof m2);
    FUZZ_REQUIRE(rc2 == 0, "%s: its own JSON does not load back: %s\n%s", how, m2, j1);
    char *j2 = torsio_scenario_to_json(&s2);
    FUZZ_REQUIRE(j2 != NULL && strcmp(j1, j2) == 0, "%s: save/load/save differs:\n%s\n%s", how, j1,
                 j2 ? j2 : "(null)");
    free(j1);
    free(j2);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    torsio_scenario sc, before;
    torsio_scenario_default(&sc);
    before = sc;
    char *text = fuzz_text(data, size);
    char msg[256] = "";
    int rc = torsio_scenario_from_json(text, &sc, msg, sizeof msg);
    check_one(rc, &sc, &before, msg, "from_json");
    free(text);

    char path[600];
    fuzz_write_file("scenario.json", data, size, path, sizeof path);
    torsio_scenario s3 = before;
    msg[0] = '\0';
    rc = torsio_scenario_load(path, &s3, msg, sizeof msg);
    check_one(rc, &s3, &before, msg, "load");
    return 0;
}
