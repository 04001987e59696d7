/* Nothing silently wrong (issue 12): strict JSON for the drive, the scenario and the sidecar
 * (text after the value, a second object, NUL bytes, duplicate keys named by their path,
 * "nested too deeply", a directory given as the file), sidecar checks (duplicate channel names,
 * a scale of 1e300 named as such) and WAV headers whose rate is 0 or 2^31 named as such, each
 * with the message fragment expected and no file created. */
#include "json_strict.h"
#include "torsio/drive.h"
#include "torsio/recording.h"
#include "torsio/sim.h"
#include "trace_test.h"

#include <sndfile.h>

static void expect_json(const char *text, size_t len, const char *frag)
{
    if (len == 0)
        len = strlen(text);
    char msg[512] = "";
    cJSON *j = torsio_json_strict_parse(text, len, msg, sizeof msg);
    CHECK(!j == !!frag, "'%.30s': parsed=%d, want %s", text, j != NULL, frag ? "error" : "ok");
    if (frag)
        CHECK(strstr(msg, frag) != NULL, "'%.30s': message '%s' lacks '%s'", text, msg, frag);
    cJSON_Delete(j);
}

int main(void)
{
    tt_setup("strict");
    char msg[1024];
    expect_json("{\"a\": 1}", 0, NULL);
    expect_json("{\"a\": 1} x", 0, "text after the JSON value at line 1, column 10");
    expect_json("{\"a\": 1}\n{\"b\": 2}", 0,
                "a second JSON value after the first at line 2, column 1");
    expect_json("{\"a\": 1}\0 ", 10, "NUL byte at line 1, column 9 (byte 8)");
    expect_json("{\"a\": {\"b\": 1, \"b\": 2}}", 0, "duplicate key \"a.b\"");
    expect_json("[{\"k\": 1}, {\"k\": 2, \"k\": 3}]", 0, "duplicate key \"k\"");
    expect_json("{\"a\": [1, 2,]}", 0,
                "a comma before a closing bracket at line 1, column 12 (byte 11)");
    /* a trailing comma on an earlier line is named there, not where cJSON gave up (the end) */
    expect_json("{\n \"duration\": 2,\n \"v0\": 5,\n}\n", 0,
                "a comma before a closing bracket at line 3, column 9");
    expect_json("{\"a\": 1, \"b\": [\"x,]\"]}", 0, NULL);  /* inside a string it is text */
    expect_json("{\"a\": 1,\n  \"b\" 2}", 0, "near '2}'"); /* the quote stays on one line */
    expect_json("{\"a\": [1,\n 2]} x\ny", 0, "near 'x y'");
    expect_json("{\"a\": ", 0, "ends inside a value");
    static char deep[2 * 1100 + 1];
    for (int k = 0; k < 1100; k++) {
        deep[k] = '[';
        deep[2 * 1100 - 1 - k] = ']';
    }
    expect_json(deep, 2 * 1100, "nested too deeply (more than 1000 levels)");
    for (int k = 0; k < 999; k++) {
        deep[k] = '[';
        deep[2 * 999 - 1 - k] = ']';
    }
    expect_json(deep, 2 * 999, NULL);

    /* The drive, the scenario and the sidecar parsers use it. */
    torsio_drive d;
    CHECK(torsio_drive_from_json("{\"base\": \"default\"} {}", &d, msg, sizeof msg) != 0 &&
              strstr(msg, "a second JSON value"),
          "drive: %s", msg);
    CHECK(torsio_drive_from_json("{\"base\": \"default\", \"base\": \"worn\"}", &d, msg,
                                 sizeof msg) != 0 &&
              strstr(msg, "duplicate key \"base\""),
          "drive duplicate: %s", msg);
    mkdir(test_path("dir.json"), 0777);
    CHECK(torsio_drive_load(test_path("dir.json"), &d, msg, sizeof msg) != 0 &&
              strstr(msg, "is a directory"),
          "drive directory: %s", msg);
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    CHECK(torsio_scenario_load(test_path("dir.json"), &sc, msg, sizeof msg) != 0 &&
              strstr(msg, "is a directory"),
          "scenario directory: %s", msg);
    tt_write("nul.json", "{\"duration\": 2}\0", 16);
    CHECK(torsio_scenario_load(test_path("nul.json"), &sc, msg, sizeof msg) != 0 &&
              strstr(msg, "NUL byte at line 1, column 16"),
          "scenario NUL: %s", msg);
    CHECK(torsio_scenario_from_json("{\"duration\": 2, \"duration\": 3}", &sc, msg, sizeof msg) !=
                  0 &&
              strstr(msg, "duplicate key \"duration\""),
          "scenario duplicate: %s", msg);

    /* Sidecars. */
    CHECK(tt_write_trace("s.wav", 2, 500, msg, sizeof msg) == 0, "s.wav: %s", msg);
    size_t n;
    char *good = tt_read("s.wav.json", &n);
    struct {
        const char *from, *to, *frag;
    } bad[] = {
        {"\"name\":\t\"ch1\"", "\"name\":\t\"ch0\"", "channel name \"ch0\" appears twice"},
        {"\"scale\":\t1\n", "\"scale\":\t1e300\n", "\"scale\" 1e+300 is outside"},
        {"\"frames\":", "\"frames\": 1, \"frames\":", "duplicate key \"frames\""},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        const char *at = strstr(good, bad[k].from);
        CHECK(at != NULL, "pattern %s", bad[k].from);
        if (!at)
            continue;
        char text[20000];
        snprintf(text, sizeof text, "%.*s%s%s", (int)(at - good), good, bad[k].to,
                 at + strlen(bad[k].from));
        tt_write("s.wav.json", text, strlen(text));
        torsio_rec_opts o = {0};
        torsio_recording *r = torsio_rec_open(test_path("s.wav"), &o, msg, sizeof msg);
        CHECK(!r && strstr(msg, bad[k].frag), "recording reader: '%s' lacks '%s'", msg,
              bad[k].frag);
        torsio_rec_close(r);
        torsio_trace *t = NULL;
        int rc = torsio_trace_read(test_path("s.wav"), &t, msg, sizeof msg);
        CHECK(rc != 0 && !t && (strstr(msg, bad[k].frag) || (k == 1 && strstr(msg, "1e+300"))),
              "trace reader: '%s' (want '%s')", msg, bad[k].frag);
        torsio_trace_free(t);
    }
    tt_write("s.wav.json", good, n);
    free(good);
    /* A directory as the sidecar. */
    CHECK(tt_write_trace("q.wav", 1, 100, msg, sizeof msg) == 0, "q: %s", msg);
    remove(test_path("q.wav.json"));
    mkdir(test_path("q.wav.json"), 0777);
    torsio_trace *t = NULL;
    CHECK(torsio_trace_read(test_path("q.wav"), &t, msg, sizeof msg) != 0 &&
              strstr(msg, "is a directory"),
          "sidecar directory: %s", msg);
    /* The legacy name is still read. */
    remove(test_path("q.wav.json"));
    CHECK(tt_write_trace("l.wav", 1, 100, msg, sizeof msg) == 0, "l: %s", msg);
    rename(test_path("l.wav.json"), test_path("l.json"));
    CHECK(torsio_trace_read(test_path("l.wav"), &t, msg, sizeof msg) == 0 && t->n_channels == 1,
          "legacy l.json: %s", msg);
    torsio_trace_free(t);

    /* WAV header rates libsndfile reports only vaguely. */
    char *wav = tt_read("s.wav", &n);
    const unsigned rates[] = {0u, 2147483648u};
    for (int k = 0; k < 2 && wav; k++) {
        unsigned r = rates[k];
        wav[24] = (char)(r & 255);
        wav[25] = (char)(r >> 8 & 255);
        wav[26] = (char)(r >> 16 & 255);
        wav[27] = (char)(r >> 24 & 255);
        tt_write("rate.wav", wav, n);
        torsio_rec_opts o = {0};
        torsio_recording *rec = torsio_rec_open(test_path("rate.wav"), &o, msg, sizeof msg);
        char want[64];
        snprintf(want, sizeof want, "sample rate of %u Hz", r);
        CHECK(!rec && strstr(msg, want), "rate %u: %s", r, msg);
        torsio_rec_close(rec);
    }
    free(wav);
    CHECK(tt_temporaries() == 0, "no temporaries");
    return check_report();
}
