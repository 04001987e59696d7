/* Fuzz target: the drive description (torsio/drive.h). The bytes are parsed as JSON text with
 * torsio_drive_from_json and, through a file, with torsio_drive_load (what the program does; the
 * file keeps any NUL byte). Contract checked: a failure returns a code from torsio_drive_err with
 * a message and leaves *d untouched; a success validates, and saving then loading gives the same
 * drive (torsio_drive_to_json of both is the same text). */
#include <string.h>

#include "fuzz.h"
#include "torsio/drive.h"

static void check_one(int rc, const torsio_drive *d, const torsio_drive *before, const char *msg,
                      const char *how)
{
    if (rc != 0) {
        FUZZ_REQUIRE(rc > 0 && rc <= TORSIO_DRIVE_ERR_NOMEM, "%s: code %d", how, rc);
        FUZZ_REQUIRE(msg[0] != '\0', "%s: code %d without a message", how, rc);
        FUZZ_REQUIRE(memcmp(d, before, sizeof *d) == 0, "%s: failure changed *d", how);
        return;
    }
    char vmsg[256] = "";
    int v = torsio_drive_validate(d, vmsg, sizeof vmsg);
    FUZZ_REQUIRE(v == 0, "%s: accepted a drive that does not validate: %s", how, vmsg);
    char *j1 = torsio_drive_to_json(d);
    FUZZ_REQUIRE(j1 != NULL, "%s: to_json", how);
    torsio_drive d2;
    char m2[256] = "";
    int rc2 = torsio_drive_from_json(j1, &d2, m2, sizeof m2);
    FUZZ_REQUIRE(rc2 == 0, "%s: its own JSON does not load back: %s\n%s", how, m2, j1);
    char *j2 = torsio_drive_to_json(&d2);
    FUZZ_REQUIRE(j2 != NULL && strcmp(j1, j2) == 0, "%s: save/load/save differs", how);
    free(j1);
    free(j2);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = fuzz_text(data, size);
    torsio_drive d, before;
    /* A recognisable pattern, to see that a failure leaves *d untouched. */
    memset(&d, 0x5a, sizeof d);
    before = d;
    char msg[256] = "";
    int rc = torsio_drive_from_json(text, &d, msg, sizeof msg);
    check_one(rc, &d, &before, msg, "from_json");
    free(text);

    char path[600];
    fuzz_write_file("drive.json", data, size, path, sizeof path);
    torsio_drive d3;
    memset(&d3, 0x5a, sizeof d3);
    msg[0] = '\0';
    rc = torsio_drive_load(path, &d3, msg, sizeof msg);
    check_one(rc, &d3, &before, msg, "load");
    return 0;
}
