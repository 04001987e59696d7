/* Dataset specs: the seed hash against SplitMix64's published reference outputs, deterministic
 * expansion, the tune/test separation, and bad specs rejected before anything is simulated with a
 * message naming the key (unknown key, empty range, negative count, a drive that does not
 * validate, a scenario value out of range). */
#include "check.h"
#include "torsio/datasets.h"
#include "torsio/trace.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BASE   "\"name\": \"t\", \"base\": {\"duration\": 1}, "
#define SPLITS "\"splits\": [{\"name\": \"a\", \"seed\": 1, \"count\": 2}]"

/* Parse text; expect failure with code err and msg containing want. */
static void bad(const char *text, int err, const char *want)
{
    char msg[600] = "";
    int e = 0;
    torsio_ds_spec *s = torsio_ds_spec_parse(text, strlen(text), NULL, &e, msg, sizeof msg);
    CHECK(s == NULL && e == err, "spec should fail with %d, got %d (%s): %s", err, e, msg, text);
    CHECK(strstr(msg, want) != NULL, "message '%s' should name '%s'", msg, want);
    torsio_ds_spec_free(s);
}

/* d as a drive file at path */
static void write_drive(const char *path, const torsio_drive *d)
{
    char *dj = torsio_drive_to_json(d);
    FILE *f = fopen(path, "w");
    CHECK(dj && f && fputs(dj, f) >= 0, "write the drive file %s", path);
    if (f)
        fclose(f);
    free(dj);
}

int main(void)
{
    /* Vigna's splitmix64.c from seed 1234567: 6457827717110365317, 3203168211198807973 */
    CHECK(torsio_ds_splitmix64(1234567, 1) == 6457827717110365317ULL, "splitmix64 #1");
    CHECK(torsio_ds_splitmix64(1234567, 2) == 3203168211198807973ULL, "splitmix64 #2");
    CHECK(torsio_ds_item_seed(11, 0) == 2848476260233222ULL,
          "item seed = splitmix64(split seed, j + 1) >> 11 (value from an independent "
          "implementation)");
    CHECK(torsio_ds_item_seed(11, 1) < (1ULL << 53), "53-bit seeds");

    /* a good spec: counts, order, determinism, disjoint splits */
    const char *good =
        "{" BASE "\"drives\": {\"n\": {\"builtin\": \"default\"}, \"w\": {\"builtin\": \"worn\"},"
        " \"p\": {\"builtin\": \"default\", \"seed\": 3, \"copies\": 2,"
        "        \"perturb\": {\"chain.c_S\": [0.8, 1.2]}}},"
        "\"splits\": [{\"name\": \"tune\", \"seed\": 5, \"drives\": [\"n\", \"p\"], \"count\": 3},"
        "            {\"name\": \"test\", \"seed\": 6, \"drives\": [\"w\"], \"count\": 2}],"
        "\"vary\": {\"drop_level\": {\"grid\": [0, 0.5]}, \"drop_time\": {\"uniform\": [0.2, 0.8]},"
        "          \"v0\": {\"linspace\": [2, 10, 3]}, \"protection\": {\"choice\": [\"fast\", "
        "\"none\"]}}}";
    char msg[600] = "";
    int e = -1;
    torsio_ds_spec *s1 = torsio_ds_spec_parse(good, strlen(good), NULL, &e, msg, sizeof msg);
    torsio_ds_spec *s2 = torsio_ds_spec_parse(good, strlen(good), NULL, &e, msg, sizeof msg);
    CHECK(s1 && s2, "good spec: %s", msg);
    if (s1 && s2) {
        /* tune: 3 drives x 6 cells x 3; test: 1 x 6 x 2 */
        CHECK(torsio_ds_spec_count(s1) == 54 + 12, "count %lld",
              (long long)torsio_ds_spec_count(s1));
        int same = 1, tune_w = 0, test_not_w = 0;
        for (int64_t i = 0; i < torsio_ds_spec_count(s1); i++) {
            const torsio_ds_item *a = torsio_ds_spec_item(s1, i), *b = torsio_ds_spec_item(s2, i);
            same &= a->seed == b->seed && strcmp(a->params, b->params) == 0 &&
                    strcmp(a->drive, b->drive) == 0 && a->index == i;
            tune_w += strcmp(a->split, "tune") == 0 && strcmp(a->drive, "w") == 0;
            test_not_w += strcmp(a->split, "test") == 0 && strcmp(a->drive, "w") != 0;
        }
        CHECK(same, "two parses of one spec expand identically");
        CHECK(tune_w == 0 && test_not_w == 0, "splits keep their own drives");
        const torsio_ds_item *i0 = torsio_ds_spec_item(s1, 0), *i18 = torsio_ds_spec_item(s1, 18);
        CHECK(strcmp(i0->drive, "n") == 0 && strcmp(i18->drive, "p.1") == 0, "drive order: %s, %s",
              i0->drive, i18->drive);
        CHECK(strstr(i0->params, "\"drop_level\":0,") && strstr(i0->params, "\"v0\":2,"),
              "first cell: %s", i0->params);
        CHECK(strcmp(torsio_ds_spec_item(s1, 60)->split, "test") == 0, "test split after tune");
        torsio_scenario sc;
        torsio_drive d, d2;
        CHECK(torsio_ds_item_build(s1, 18, &sc, &d, msg, sizeof msg) == 0, "build: %s", msg);
        CHECK(torsio_ds_item_build(s1, 36, &sc, &d2, msg, sizeof msg) == 0, "build: %s", msg);
        torsio_drive def;
        torsio_drive_default(&def);
        CHECK(d.c_S != def.c_S && d.c_S >= 0.8 * def.c_S && d.c_S <= 1.2 * def.c_S &&
                  d.c_S != d2.c_S,
              "perturbed copies: c_S %g, %g (default %g)", d.c_S, d2.c_S, def.c_S);
        CHECK(sc.seed == torsio_ds_spec_item(s1, 36)->seed, "the scenario gets the item seed");
    }
    torsio_ds_spec_free(s1);
    torsio_ds_spec_free(s2);

    /* a drive file, relative to the spec's folder */
    {
        torsio_drive w;
        torsio_drive_default_worn(&w);
        w.c_S *= 1.1;
        write_drive("spec_test_drive.json", &w);
        const char *fs = "{" BASE "\"drives\": {\"mine\": {\"file\": \"spec_test_drive.json\"}}, "
                         "\"splits\": [{\"name\": \"a\", \"seed\": 1, \"count\": 1}]}";
        torsio_ds_spec *sf = torsio_ds_spec_parse(fs, strlen(fs), ".", &e, msg, sizeof msg);
        torsio_scenario sc;
        torsio_drive d;
        CHECK(sf && torsio_ds_item_build(sf, 0, &sc, &d, msg, sizeof msg) == 0, "file drive: %s",
              msg);
        if (sf)
            CHECK(d.c_S == w.c_S && d.J_Wl == w.J_Wl && strcmp(d.name, "mine") == 0,
                  "the file's drive: c_S %g (want %g), name %s", d.c_S, w.c_S, d.name);
        torsio_ds_spec_free(sf);
        remove("spec_test_drive.json");
    }

    /* wheel wear by the detector's rule (torsio_drive_at_wear): a heavy drive's worn wheels at its
     * own limit (the embedded ratio 95/150 of 220 kg m^2); until round 22 every drive's wheels went
     * to the embedded 95 kg m^2, a mode above the band the detector plans for the drive */
    {
        torsio_drive h, want;
        torsio_drive_default(&h);
        h.J_Wl = h.J_Wr = 220.0;
        torsio_drive_at_wear(&h, 1.0, &want);
        write_drive("spec_test_heavy.json", &h);
        const char *fs = "{" BASE "\"drives\": {\"h\": {\"file\": \"spec_test_heavy.json\"}}, "
                         "\"splits\": [{\"name\": \"a\", \"seed\": 1, \"count\": 1}], "
                         "\"vary\": {\"wear\": {\"grid\": [1, 0.5]}}}";
        torsio_ds_spec *sf = torsio_ds_spec_parse(fs, strlen(fs), ".", &e, msg, sizeof msg);
        torsio_scenario sc;
        torsio_drive d, b;
        CHECK(sf && torsio_ds_item_build(sf, 0, &sc, &d, msg, sizeof msg) == 0, "heavy drive: %s",
              msg);
        if (sf) {
            CHECK(d.J_Wl == want.J_Wl && d.r_w == want.r_w &&
                      fabs(d.J_Wl - 220.0 * 95 / 150) < 1e-9,
                  "worn heavy wheels: J_Wl %g (want %g), r_w %g", d.J_Wl, want.J_Wl, d.r_w);
            CHECK(torsio_ds_item_build(sf, 1, &sc, &d, msg, sizeof msg) == 0 &&
                      fabs(d.J_Wl - 220.0 * (1 - 0.5 * (1 - 95.0 / 150))) < 1e-9,
                  "half-worn heavy wheels: J_Wl %g", d.J_Wl);
            CHECK(torsio_ds_item_base_drive(sf, 1, &b) == 0 && b.J_Wl == 220.0 && b.J_Wr == 220.0,
                  "the item's wheels before the wear: %g", b.J_Wl);
        }
        torsio_ds_spec_free(sf);
        remove("spec_test_heavy.json");
    }

    /* "channels": a group sets the scenario's write mask */
    {
        const char *cs = "{" BASE SPLITS ", \"channels\": \"bench\"}";
        const char *ms = "{" BASE SPLITS ", \"channels\": [\"i1q\", \"v\"]}";
        torsio_ds_spec *sc1 = torsio_ds_spec_parse(cs, strlen(cs), NULL, &e, msg, sizeof msg);
        torsio_ds_spec *sc2 = torsio_ds_spec_parse(ms, strlen(ms), NULL, &e, msg, sizeof msg);
        torsio_scenario sc;
        torsio_drive d;
        CHECK(sc1 && torsio_ds_item_build(sc1, 1, &sc, &d, msg, sizeof msg) == 0,
              "channels group: %s", msg);
        if (sc1) {
            int n = 0;
            for (int c = 0; c < TORSIO_CH_COUNT; c++)
                n += sc.channel[c];
            /* what torsio bench reads (bench/lib_traces.c), nothing else: one FLAC file */
            static const int want[] = {TORSIO_CH_I1Q,          TORSIO_CH_I1D,
                                       TORSIO_CH_I1Q_REF,      TORSIO_CH_V,
                                       TORSIO_CH_F1,           TORSIO_CH_TORSION_ENV,
                                       TORSIO_CH_TORSION_FREQ, TORSIO_CH_I1Q_MODE_ENV};
            int all = 1;
            for (size_t k = 0; k < sizeof want / sizeof want[0]; k++)
                all &= sc.channel[want[k]];
            CHECK(sc.channel_mask_set && n == 8 && n <= TORSIO_TRACE_FLAC_MAX_CH && all,
                  "\"bench\": the 8 channels torsio bench reads (%d set)", n);
        }
        CHECK(sc2 && torsio_ds_item_build(sc2, 0, &sc, &d, msg, sizeof msg) == 0,
              "channels list: %s", msg);
        if (sc2)
            CHECK(sc.channel_mask_set && sc.channel[TORSIO_CH_V] && !sc.channel[TORSIO_CH_I1D],
                  "a channel list is the mask");
        torsio_ds_spec_free(sc1);
        torsio_ds_spec_free(sc2);
    }

    /* bad specs name the key */
    bad("{" BASE SPLITS ", \"channels\": \"truth\"}", TORSIO_DS_ERR_SPEC, "channels: expected");
    bad("{" BASE SPLITS ", \"channels\": [\"i1q\", \"i9\"]}", TORSIO_DS_ERR_SPEC, "channels");
    bad("{\"name\": \"t\", \"base\": {\"channels\": \"all\"}, " SPLITS
        ", \"channels\": \"measured\"}",
        TORSIO_DS_ERR_SPEC, "channels: given both");
    /* a choice value no scenario draws is still checked (2 scenarios, 3 choices) */
    bad("{" BASE SPLITS ", \"vary\": {\"motor.decoupling\": {\"choice\": [\"reference\", "
        "\"measured\", \"measurd\"]}}}",
        TORSIO_DS_ERR_SPEC, "vary.motor.decoupling: value 2");
    bad("{" BASE SPLITS ", \"colour\": 1}", TORSIO_DS_ERR_SPEC, "colour: unknown key");
    bad("{" BASE SPLITS ", \"vary\": {\"v0\": {\"uniform\": [5, 2]}}}", TORSIO_DS_ERR_SPEC,
        "vary.v0.uniform");
    bad("{" BASE SPLITS ", \"vary\": {\"v0\": {\"grid\": []}}}", TORSIO_DS_ERR_SPEC,
        "vary.v0.grid");
    bad("{" BASE SPLITS ", \"vary\": {\"v0\": {\"normal\": [1, 2]}}}", TORSIO_DS_ERR_SPEC,
        "vary.v0.normal");
    bad("{" BASE "\"splits\": [{\"name\": \"a\", \"seed\": 1, \"count\": -3}]}", TORSIO_DS_ERR_SPEC,
        "splits[0].count");
    bad("{" BASE "\"splits\": [{\"name\": \"a\", \"seed\": 1, \"count\": 1, \"size\": 2}]}",
        TORSIO_DS_ERR_SPEC, "splits[0].size: unknown key");
    bad("{" BASE "\"drives\": {\"x\": {\"builtin\": \"default\", \"perturb\": {\"chain.J_R\": "
        "[-1, -0.5]}}}, " SPLITS "}",
        TORSIO_DS_ERR_SPEC, "drives.x.perturb.chain.J_R");
    bad("{" BASE "\"drives\": {\"x\": {\"builtin\": \"default\", \"perturb\": {\"chain.i\": "
        "[0.1, 0.2]}}}, " SPLITS "}",
        TORSIO_DS_ERR_SPEC, "drives.x: perturbed drive does not validate");
    bad("{" BASE "\"drives\": {\"x\": {\"file\": \"/nonexistent/drive.json\"}}, " SPLITS "}",
        TORSIO_DS_ERR_SPEC, "drives.x.file");
    bad("{" BASE SPLITS ", \"vary\": {\"v0\": {\"uniform\": [50, 500]}}}", TORSIO_DS_ERR_SPEC,
        "v0");
    bad("{" BASE SPLITS ", \"vary\": {\"sensors.colour\": 3}}", TORSIO_DS_ERR_SPEC,
        "sensors.colour");
    bad("{" BASE SPLITS ", \"vary\": {\"protection\": {\"choice\": [\"slow\", \"medium\"]}}}",
        TORSIO_DS_ERR_SPEC, "vary.protection");
    bad("{" BASE "\"drives\": {\"n\": {\"builtin\": \"default\"}, \"m\": {\"builtin\": "
        "\"default\"}}, \"splits\": [{\"name\": \"tune\", \"seed\": 1, \"drives\": [\"n\"], "
        "\"count\": 1}, {\"name\": \"test\", \"seed\": 2, \"drives\": [\"m\"], \"count\": 1}]}",
        TORSIO_DS_ERR_SPEC, "splits share no drive");
    bad("{" BASE "\"drives\": {\"n\": {\"builtin\": \"default\"}, \"m\": {\"builtin\": "
        "\"worn\"}}, \"splits\": [{\"name\": \"tune\", \"seed\": 1, \"drives\": [\"n\"], "
        "\"count\": 1}, {\"name\": \"test\", \"seed\": 1, \"drives\": [\"m\"], \"count\": 1}]}",
        TORSIO_DS_ERR_SPEC, "splits[1].seed");
    bad("{" BASE "\"drives\": {\"n\": {\"builtin\": \"default\"}}, \"splits\": [{\"name\": "
        "\"tune\", \"seed\": 1, \"drives\": [\"n\"], \"count\": 1}, {\"name\": \"test\", "
        "\"seed\": 2, \"drives\": [\"n\"], \"count\": 1}]}",
        TORSIO_DS_ERR_SPEC, "drive 'n' is also in split 'tune'");
    bad("{" BASE SPLITS ",}", TORSIO_DS_ERR_SPEC, "malformed JSON");
    bad("{\"name\": \"t\", \"base\": {\"duration\": -1}, " SPLITS "}", TORSIO_DS_ERR_SPEC,
        "base: duration");
    bad("{" BASE SPLITS ", \"vary\": {\"drop_level\": 0.5}}", TORSIO_DS_ERR_SPEC, "vary.drop_time");
    bad("{" BASE SPLITS ", \"vary\": {\"offset\": 2}}", TORSIO_DS_ERR_SPEC, "vary.offset");
    return check_report();
}
