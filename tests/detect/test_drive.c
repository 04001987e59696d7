/* Drive description: the embedded drives validate, JSON round-trips exactly, shaft stiffness from
 * segments follows docs/model.md eqs (1)-(3), and every kind of invalid description is rejected with
 * its own code and a message that names the offending key. */
#include "check.h"
#include "torsio/drive.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static char *full_json(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    return torsio_drive_to_json(&d);
}

/* Apply a mutation to the default drive's JSON at a dotted path: replace with item (NULL
 * deletes). Returns the new text (caller frees). */
static char *mutate(const char *path, cJSON *item)
{
    char *text = full_json();
    cJSON *root = cJSON_Parse(text);
    free(text);
    char buf[128];
    snprintf(buf, sizeof buf, "%s", path);
    cJSON *node = root;
    char *save = NULL, *tok = strtok_r(buf, ".", &save), *next;
    while ((next = strtok_r(NULL, ".", &save)) != NULL) {
        cJSON *child = cJSON_GetObjectItemCaseSensitive(node, tok);
        if (!child)
            child = cJSON_AddObjectToObject(node, tok);
        node = child;
        tok = next;
    }
    if (item) {
        if (cJSON_GetObjectItemCaseSensitive(node, tok))
            cJSON_ReplaceItemInObjectCaseSensitive(node, tok, item);
        else
            cJSON_AddItemToObject(node, tok, item);
    } else {
        cJSON_DeleteItemFromObjectCaseSensitive(node, tok);
    }
    char *out = cJSON_Print(root);
    cJSON_Delete(root);
    return out;
}

static void expect(const char *text, int code, const char *key, const char *what)
{
    torsio_drive d;
    torsio_drive_default(&d);
    d.i = -123.0; /* sentinel: must be untouched on failure */
    char msg[512] = "";
    int rc = torsio_drive_from_json(text, &d, msg, sizeof msg);
    CHECK(rc == code, "%s: code %d (%s), want %d; message: %s", what, rc, torsio_drive_strerror(rc),
          code, msg);
    if (key)
        CHECK(strstr(msg, key) != NULL, "%s: message '%s' names '%s'", what, msg, key);
    CHECK(d.i == -123.0, "%s: output untouched on failure", what);
}

static void test_defaults(void)
{
    torsio_drive d;
    char msg[256];
    torsio_drive_default(&d);
    CHECK(torsio_drive_validate(&d, msg, sizeof msg) == 0, "default validates: %s", msg);
    torsio_drive_default_worn(&d);
    CHECK(torsio_drive_validate(&d, msg, sizeof msg) == 0, "worn validates: %s", msg);
    CHECK(d.J_Wl == 95.0 && d.r_w == 0.585, "worn wheels");
    CHECK(torsio_drive_builtin("nonesuch", &d) == -1, "unknown builtin");
    /* docs/model.md §4: ~860 A of i1q at the 10 kN m maximum torque. */
    torsio_drive_default(&d);
    double iq = d.M_max / torsio_drive_torque_const(&d);
    CHECK(iq > 820.0 && iq < 900.0, "i1q at M_max = %.1f A", iq);
}

static void test_roundtrip(void)
{
    torsio_drive a, b;
    torsio_drive_default_worn(&a);
    a.law = TORSIO_ADHESION_POLACH;
    a.speed_ff = 0;
    char *text = torsio_drive_to_json(&a);
    CHECK(text != NULL, "to_json");
    char msg[256] = "";
    int rc = torsio_drive_from_json(text, &b, msg, sizeof msg);
    CHECK(rc == 0, "from_json of to_json: %s", msg);
    CHECK(memcmp(&a, &b, sizeof a) == 0, "round trip is exact");
    free(text);
}

static void test_segments(void)
{
    /* Axle 0.20 m over 1.5 m, G = 80 GPa (docs/model.md §8): k = G pi d^4 / (32 l). */
    double dd = 0.2, l = 1.5, G = 80e9;
    double k = torsio_shaft_stiffness(1, &dd, &l, &G);
    CHECK_REL(k, G * M_PI * pow(dd, 4) / (32.0 * l), 1e-12, "one segment");
    CHECK_REL(k, 8.4e6, 0.005, "docs/model.md axle stiffness 8.4e6");
    double d2[2] = {0.2, 0.2}, l2[2] = {0.75, 0.75}, G2[2] = {80e9, 80e9};
    CHECK_REL(torsio_shaft_stiffness(2, d2, l2, G2), k, 1e-12, "halves in series");
    double bad = -1.0;
    CHECK(torsio_shaft_stiffness(1, &bad, &l, &G) < 0.0, "negative diameter rejected");

    cJSON *seg = cJSON_Parse("{\"segments\":[{\"d\":0.2,\"l\":0.5,\"G\":80e9},"
                             "{\"d\":0.18,\"l\":1.0,\"G\":80e9}]}");
    char *text = mutate("chain.c_S", seg);
    torsio_drive d;
    char msg[256] = "";
    CHECK(torsio_drive_from_json(text, &d, msg, sizeof msg) == 0, "segments accepted: %s", msg);
    double want =
        1.0 / (0.5 / (80e9 * M_PI * pow(0.2, 4) / 32) + 1.0 / (80e9 * M_PI * pow(0.18, 4) / 32));
    CHECK_REL(d.c_S, want, 1e-12, "stiffness from two segments");
    free(text);

    text = mutate("chain.c_S", cJSON_Parse("{\"segments\":[{\"d\":0.2,\"l\":0.5}]}"));
    expect(text, TORSIO_DRIVE_ERR_MISSING, "chain.c_S.segments[0].G", "segment without G");
    free(text);
    text = mutate("chain.c_S", cJSON_Parse("{\"segments\":[{\"d\":0.2,\"l\":-0.5,\"G\":8e10}]}"));
    expect(text, TORSIO_DRIVE_ERR_RANGE, "chain.c_S.segments[0].l", "negative segment length");
    free(text);
    text = mutate("chain.c_S", cJSON_Parse("{\"segs\":[]}"));
    expect(text, TORSIO_DRIVE_ERR_UNKNOWN, "chain.c_S.segs", "unknown key in stiffness object");
    free(text);
}

static void test_invalid(void)
{
    char *t;
    expect("{\"chain\": {", TORSIO_DRIVE_ERR_JSON, "malformed JSON", "truncated JSON");
    expect("[1, 2]", TORSIO_DRIVE_ERR_TYPE, "object", "not an object");

    t = mutate("chain.J_R", NULL);
    expect(t, TORSIO_DRIVE_ERR_MISSING, "chain.J_R", "missing J_R");
    free(t);
    t = mutate("antislip.ramp_up", NULL);
    expect(t, TORSIO_DRIVE_ERR_MISSING, "antislip.ramp_up", "missing ramp_up");
    free(t);
    t = mutate("chain.J_Rotor", cJSON_CreateNumber(1.0));
    expect(t, TORSIO_DRIVE_ERR_UNKNOWN, "chain.J_Rotor", "unknown key");
    free(t);
    t = mutate("gearbox.i", cJSON_CreateNumber(4.1));
    expect(t, TORSIO_DRIVE_ERR_UNKNOWN, "gearbox", "unknown section");
    free(t);
    t = mutate("chain.J_R", cJSON_CreateString("15"));
    expect(t, TORSIO_DRIVE_ERR_TYPE, "chain.J_R", "string for a number");
    free(t);
    t = mutate("control.speed_ff", cJSON_CreateNumber(1));
    expect(t, TORSIO_DRIVE_ERR_TYPE, "control.speed_ff", "number for a boolean");
    free(t);
    t = mutate("adhesion", cJSON_CreateNumber(1));
    expect(t, TORSIO_DRIVE_ERR_TYPE, "adhesion", "number for a section");
    free(t);
    /* JSON has no NaN; an overflowing literal parses as infinity. */
    t = mutate("chain.c_S", cJSON_CreateRaw("1e999"));
    expect(t, TORSIO_DRIVE_ERR_NONFINITE, "chain.c_S", "infinite stiffness");
    free(t);
    t = mutate("chain.J_Wl", cJSON_CreateNumber(-150.0));
    expect(t, TORSIO_DRIVE_ERR_RANGE, "chain.J_Wl", "negative inertia");
    free(t);
    t = mutate("chain.i", cJSON_CreateNumber(0.0));
    expect(t, TORSIO_DRIVE_ERR_RANGE, "chain.i", "gear ratio 0");
    free(t);
    t = mutate("chain.i", cJSON_CreateNumber(-4.1));
    expect(t, TORSIO_DRIVE_ERR_RANGE, "chain.i", "negative gear ratio");
    free(t);
    t = mutate("adhesion.dry.mu_MAX", cJSON_CreateNumber(0.0));
    expect(t, TORSIO_DRIVE_ERR_RANGE, "adhesion.dry.mu_MAX", "zero mu_MAX");
    free(t);
    t = mutate("adhesion.wet.mu_RED", cJSON_CreateNumber(0.3));
    expect(t, TORSIO_DRIVE_ERR_RANGE, "adhesion.wet.mu_RED", "mu_RED above mu_MAX");
    free(t);
    t = mutate("adhesion.law", cJSON_CreateString("coulomb"));
    expect(t, TORSIO_DRIVE_ERR_RANGE, "adhesion.law", "unknown law");
    free(t);
    t = mutate("motor.p_p", cJSON_CreateNumber(2.5));
    expect(t, TORSIO_DRIVE_ERR_RANGE, "motor.p_p", "fractional pole pairs");
    free(t);
    t = mutate("antislip.w_release", cJSON_CreateNumber(2.0));
    expect(t, TORSIO_DRIVE_ERR_RANGE, "antislip.w_release", "release above trigger");
    free(t);
    t = mutate("control.U_dc", cJSON_CreateNumber(100.0));
    expect(t, TORSIO_DRIVE_ERR_RANGE, "control.U_dc", "DC link far too low");
    free(t);
    t = mutate("adhesion.q_rms", cJSON_CreateNumber(0.9));
    expect(t, TORSIO_DRIVE_ERR_RANGE, "adhesion.q_rms", "absurd load variation");
    free(t);
}

static void test_base(void)
{
    torsio_drive d;
    char msg[256] = "";
    int rc =
        torsio_drive_from_json("{\"base\":\"worn\",\"chain\":{\"J_R\":20}}", &d, msg, sizeof msg);
    CHECK(rc == 0, "partial file on a base: %s", msg);
    CHECK(d.J_R == 20.0 && d.J_Wl == 95.0, "base filled in, override applied");
    rc = torsio_drive_from_json("{\"base\":\"shiny\"}", &d, msg, sizeof msg);
    CHECK(rc == TORSIO_DRIVE_ERR_RANGE && strstr(msg, "base"), "unknown base: %s", msg);
    rc = torsio_drive_from_json("{\"base\":\"default\",\"chain\":{\"J_R\":-1}}", &d, msg,
                                sizeof msg);
    CHECK(rc == TORSIO_DRIVE_ERR_RANGE && strstr(msg, "chain.J_R"), "override validated: %s", msg);
}

static void test_misplaced_key(void)
{
    torsio_drive d;
    char msg[256] = "";
    int rc = torsio_drive_from_json("{\"base\":\"default\",\"J_Wl\":120}", &d, msg, sizeof msg);
    CHECK(rc == TORSIO_DRIVE_ERR_UNKNOWN && strstr(msg, "did you mean chain.J_Wl"),
          "misplaced key points to its section: %s", msg);
}

static void test_load(void)
{
    torsio_drive d;
    char msg[512] = "";
    int rc = torsio_drive_load("/nonexistent/drive.json", &d, msg, sizeof msg);
    CHECK(rc == TORSIO_DRIVE_ERR_IO && strstr(msg, "/nonexistent/drive.json"),
          "missing file named: %s", msg);
    CHECK(torsio_drive_load("worn", &d, msg, sizeof msg) == 0 && d.r_w == 0.585, "builtin name");
    const char *path = "test_drive_tmp.json";
    FILE *f = fopen(path, "wb");
    fputs("{\"base\":\"default\",\"chain\":{\"J_R\":nan}}", f);
    fclose(f);
    rc = torsio_drive_load(path, &d, msg, sizeof msg);
    CHECK(rc == TORSIO_DRIVE_ERR_JSON && strstr(msg, path), "NaN literal is malformed: %s", msg);
    f = fopen(path, "wb");
    fwrite("{\"base\":\"default\"}\0junk", 1, 24, f);
    fclose(f);
    rc = torsio_drive_load(path, &d, msg, sizeof msg);
    CHECK(rc == TORSIO_DRIVE_ERR_JSON && strstr(msg, "NUL"), "NUL byte rejected: %s", msg);
    remove(path);
}

static void test_strerror(void)
{
    for (int a = 0; a <= TORSIO_DRIVE_ERR_NOMEM; a++) {
        CHECK(torsio_drive_strerror(a) != NULL, "message for %d", a);
        for (int b = 0; b < a; b++)
            CHECK(strcmp(torsio_drive_strerror(a), torsio_drive_strerror(b)) != 0,
                  "codes %d and %d share a message", a, b);
    }
    CHECK(torsio_drive_strerror(-1) != NULL && torsio_drive_strerror(999) != NULL,
          "out-of-range codes still get a message");
}

/* The inverter's voltage limit (docs/model.md §4): at the frequency returned the steady-state
 * stator voltage of the currents is U_dc / sqrt(3), below it less; the default drive's
 * constant-flux range ends at 96 Hz (31 m/s); more current, or torque, lowers it. */
static void test_voltage_limit(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    double id0 = torsio_drive_id_rated(&d);
    CHECK_REL(id0, d.psi2_ref / d.Lh, 1e-12, "rated magnetising current");
    double L1 = d.Lh + d.L1s, sl = torsio_drive_sigma_L1(&d), um = d.U_dc / sqrt(3.0);
    static const double iq[] = {0.0, 300.0, -300.0, 900.0};
    double f0 = NAN;
    for (int k = 0; k < 4; k++) {
        double f = torsio_drive_voltage_limit_hz(&d, id0, iq[k]);
        double w = 2.0 * M_PI * f;
        double ud = d.R1 * id0 - w * sl * iq[k], uq = d.R1 * iq[k] + w * L1 * id0;
        CHECK_REL(sqrt(ud * ud + uq * uq), um, 1e-9, "|u| at the voltage-limit frequency");
        if (k == 0)
            f0 = f;
        else if (iq[k] > 0.0)
            CHECK(f < f0, "torque current lowers the limit: %g < %g Hz", f, f0);
    }
    CHECK(f0 > 90.0 && f0 < 100.0, "default drive: constant flux to %.2f Hz", f0);
    CHECK(torsio_drive_voltage_limit_hz(&d, 0.5 * id0, 0.0) > 1.9 * f0,
          "half the flux: twice the frequency");
    CHECK(torsio_drive_voltage_limit_hz(&d, 1e6, 0.0) == 0.0, "past the limit at standstill: 0");
    CHECK(isnan(torsio_drive_voltage_limit_hz(&d, NAN, 0.0)), "NaN current: NaN");
}

/* Field weakening (docs/model.md §4.3): the law from speed and torque and from f1 and i1q agree,
 * the flux is rated below the onset, the torque delivered never exceeds what the ellipse allows. */
static void test_field_weakening(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    double id0 = torsio_drive_id_rated(&d), id, iq, Mo;
    CHECK(torsio_drive_fw_refs(&d, 50.0, 8000.0, &id, &iq, &Mo) == TORSIO_FW_RATED,
          "rated flux at 50 rad/s");
    CHECK_REL(id, id0, 1e-12, "rated i1d");
    CHECK_REL(Mo, 8000.0, 1e-12, "torque kept");
    double f_on = torsio_drive_fw_onset_hz(&d, 0.0);
    CHECK(f_on > 80.0 && f_on < 96.0, "no-torque onset %.2f Hz below the rated-flux voltage limit",
          f_on);
    CHECK(torsio_drive_fw_onset_hz(&d, 800.0) < f_on, "torque brings the onset down");
    /* round trip: refs at (w, M) -> f1 = p_p w / 2pi + slip -> i1d from f1, i1q */
    double ws[] = {150.0, 200.0, 260.0, 330.0};
    double Ms[] = {0.0, 3000.0, 6000.0};
    double L2 = d.Lh + d.L2s, T2 = L2 / d.R2;
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 3; b++) {
            int reg = torsio_drive_fw_refs(&d, ws[a], Ms[b], &id, &iq, &Mo);
            CHECK(reg >= 0 && id <= id0 * (1.0 + 1e-12), "regime and i1d <= rated");
            double f1 = (d.p_p * ws[a] + iq / (T2 * id)) / (2.0 * M_PI), wr;
            double id2 = torsio_drive_fw_id_at_f1(&d, f1, iq, &wr);
            CHECK_REL(id2, id, 1e-6, "i1d from f1 and i1q");
            CHECK_REL(wr, ws[a], 1e-6, "rotor speed from f1 and i1q");
        }
    /* the maximum-torque point: asking more gives the ellipse's most */
    CHECK(torsio_drive_fw_refs(&d, 330.0, 1e5, &id, &iq, &Mo) == TORSIO_FW_MAX_TORQUE,
          "maximum-torque point");
    CHECK(Mo < 1e5 && Mo > 0.0, "less torque than asked: %.0f", Mo);
    CHECK_REL(torsio_drive_torque_avail(&d, 330.0), fmin(Mo, d.P_max / 330.0), 1e-9,
              "available torque at 330 rad/s: the power limit or the ellipse");
    CHECK_REL(torsio_drive_torque_avail(&d, 10.0), d.M_max, 1e-12, "M_max at low speed");
    /* the ellipse's most: what the law gives for an unreachable demand */
    double Mbig;
    torsio_drive_fw_refs(&d, 330.0, 1e30, NULL, NULL, &Mbig);
    CHECK_REL(torsio_drive_fw_max_torque(&d, 330.0), Mbig, 1e-9, "maximum torque at 330 rad/s");
    CHECK(torsio_drive_fw_refs(&d, 330.0, HUGE_VAL, NULL, NULL, NULL) < 0,
          "an infinite demand is bad input");
    double vt = torsio_drive_top_speed(&d);
    CHECK(vt > 40.0 && vt < 80.0, "default drive's top speed on level track %.1f m/s", vt);
    CHECK(isnan(torsio_drive_fw_id_at_f1(&d, NAN, 0.0, NULL)), "NaN f1: NaN");
    CHECK(torsio_drive_fw_refs(&d, NAN, 0.0, NULL, NULL, NULL) < 0, "NaN speed: -1");
}

int main(void)
{
    test_field_weakening();
    test_voltage_limit();
    test_defaults();
    test_roundtrip();
    test_segments();
    test_invalid();
    test_base();
    test_misplaced_key();
    test_load();
    test_strerror();
    return check_report();
}
