/* Scenarios: the embedded seed scenario of docs/model.md §9, validation, and JSON load/save with
 * cJSON. Every key is optional (absent keys keep the default); every key present is checked and an
 * error names it by its dotted path. Values that default to the drive's are written as "drive". */
#include "json_strict.h"
#include "sim_internal.h"
#include "torsio/sim.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const errmsg[] = {
    "success",
    "file cannot be read or written",
    "malformed JSON",
    "unknown key",
    "wrong type",
    "value is not finite",
    "value out of range",
    "invalid argument",
    "out of memory",
    "solver failure",
    "no consistent initial state",
    "unsupported format",
    "invalid drive description",
};

const char *torsio_sim_strerror(int err)
{
    if (err < 0 || (size_t)err >= sizeof errmsg / sizeof errmsg[0])
        return "unknown error";
    return errmsg[err];
}

void torsio_scenario_default(torsio_scenario *sc)
{
    memset(sc, 0, sizeof *sc);
    snprintf(sc->name, sizeof sc->name, "%s", "seed: Level drop at 10 s (docs/model.md 9)");
    sc->duration = 20.0;
    sc->v0 = 5.0;
    sc->M_start = -1.0;  /* = demand */
    sc->M_demand = -1.0; /* = drive M_max */
    sc->grade = 0.0;
    sc->level_basis = TORSIO_BASIS_TIME;
    sc->level_ramp = 0.0;
    for (int w = 0; w < 2; w++) {
        sc->n_points[w] = 2;
        sc->points[w][0] = (torsio_level_point){0.0, 1.0};
        sc->points[w][1] = (torsio_level_point){10.0, 0.25};
    }
    sc->adhesion = TORSIO_SIM_ADH_DRIVE;
    sc->motor = TORSIO_SIM_MOTOR_FOC;
    sc->ideal_orient = -1;
    sc->speed_ff = -1;
    sc->tau_speed = -1.0;
    sc->decoupling = -1;
    sc->f_bw_i = -1.0;
    sc->as_speed_source = -1;
    sc->as_a_ref = -1.0;
    sc->q_rms = -1.0;
    sc->q_fmax = -1.0;
    sc->q_corr = 0.0;
    sc->axle_twist0 = 0.0;
    sc->antislip = 1;
    sc->as_use_accel = 0;
    sc->as_w_trigger = sc->as_a_trigger = sc->as_delay = sc->as_ramp_down = -1.0;
    sc->as_w_release = sc->as_hold = sc->as_ramp_up = -1.0;
    sc->fs = 5000.0;
    sc->noise_A = 0.5;
    sc->adc_bits = 12;
    sc->adc_range = 2048.0;
    /* Inverter interference at 6 f1 and 12 f1 (docs/model.md §5); amplitudes assumed. */
    sc->n_lines = 2;
    sc->line_A[0] = 2.0;
    sc->line_A[1] = 1.0;
    /* Phase current sensor errors, small but not zero (assumed: ~0.01 % of the 2048 A range,
     * 0.01 % gain spread): lines of 0.29 A at f1 and 0.005 % of |i1| (0.046 A at full torque) at
     * 2 f1. A 2 f1 line of 0.23 A (0.025 %) already made the detector flag torsion before the
     * adhesion drop as 2 f1 swept through the wheelset band (tests/detector/sim.c), and 0.9 A cost
     * it its torsion detections: datasets may raise them to exercise the detector. */
    sc->offset_A[0] = 0.3;
    sc->offset_A[1] = -0.2;
    sc->offset_A[2] = 0.1;
    sc->gain_err[0] = 0.0001;
    sc->gain_err[1] = -0.00005;
    sc->gain_err[2] = -0.00005;
    sc->n_stat = 0; /* no stationary lines by default */
    sc->enc_ppr = 1024.0;
    sc->enc_window = 0.005;
    sc->enc_noise = 0.02; /* [rad/s], assumed */
    sc->torsion_threshold = 5000.0;
    sc->torsion_band = 10.0;
    sc->rtol = 1e-5;
    sc->max_step = 0.0;
    sc->energy = 0;
    sc->seed = 1;
    sc->channel_mask_set = 0;
}

int torsio_scenario_set_drop_level(torsio_scenario *sc, double L)
{
    if (!sc || !(L >= 0.0 && L <= 1.0))
        return TORSIO_SIM_ERR_RANGE;
    for (int w = 0; w < 2; w++)
        for (int k = 1; k < sc->n_points[w]; k++)
            sc->points[w][k].level = L;
    return 0;
}

void torsio_scenario_classic_control(torsio_scenario *sc)
{
    sc->ideal_orient = 0;
    sc->speed_ff = 1;
    sc->tau_speed = 0.010;
    sc->decoupling = 0;
    sc->f_bw_i = 150.0;
    sc->as_speed_source = 0;
}

void torsio_scenario_control_drive(const torsio_scenario *sc, torsio_drive *d)
{
    if (sc->ideal_orient >= 0)
        d->ideal_orient = sc->ideal_orient;
    if (sc->speed_ff >= 0)
        d->speed_ff = sc->speed_ff;
    if (sc->tau_speed >= 0.0)
        d->tau_speed = sc->tau_speed;
    if (sc->decoupling >= 0)
        d->decouple_measured = sc->decoupling;
    if (sc->f_bw_i >= 0.0)
        d->f_bw_i = sc->f_bw_i;
}

void torsio_scenario_fast_antislip(torsio_scenario *sc)
{
    sc->as_w_trigger = 0.5;
    sc->as_delay = 0.02;
}

/* ---- validation -------------------------------------------------------------------------- */

static int chk(double x, double lo, double hi, int allow_neg_default, const char *key, char *msg,
               size_t len)
{
    if (!isfinite(x)) {
        sim_msg(msg, len, "%s: value is not finite", key);
        return TORSIO_SIM_ERR_NONFINITE;
    }
    if (allow_neg_default && x < 0.0)
        return 0;
    if (x < lo || x > hi) {
        sim_msg(msg, len, "%s: %g is out of range [%g, %g]", key, x, lo, hi);
        return TORSIO_SIM_ERR_RANGE;
    }
    return 0;
}

int torsio_scenario_validate(const torsio_scenario *sc, char *msg, size_t len)
{
    if (!sc) {
        sim_msg(msg, len, "NULL scenario");
        return TORSIO_SIM_ERR_ARG;
    }
    int rc;
#define C(x, lo, hi, neg, key)                                                                     \
    do {                                                                                           \
        if ((rc = chk((x), (lo), (hi), (neg), (key), msg, len)) != 0)                              \
            return rc;                                                                             \
    } while (0)
    C(sc->duration, 1e-3, 3600.0, 0, "duration");
    C(sc->v0, 0.0, 100.0, 0, "v0");
    C(sc->M_start, 0.0, 1e6, 1, "start_torque");
    C(sc->M_demand, 0.0, 1e6, 1, "demand");
    C(sc->grade, -0.1, 0.1, 0, "grade");
    C(sc->level_ramp, 0.0, 1e6, 0, "adhesion.ramp");
    static const char *const side[2] = {"adhesion.left", "adhesion.right"};
    for (int w = 0; w < 2; w++) {
        if (sc->n_points[w] < 1 || sc->n_points[w] > TORSIO_SIM_MAX_POINTS) {
            sim_msg(msg, len, "%s: needs 1 to %d points", side[w], TORSIO_SIM_MAX_POINTS);
            return TORSIO_SIM_ERR_RANGE;
        }
        for (int k = 0; k < sc->n_points[w]; k++) {
            char key[64];
            snprintf(key, sizeof key, "%s[%d]", side[w], k);
            const torsio_level_point *p = &sc->points[w][k];
            if (!isfinite(p->at) || !isfinite(p->level)) {
                sim_msg(msg, len, "%s: value is not finite", key);
                return TORSIO_SIM_ERR_NONFINITE;
            }
            if (p->level < 0.0 || p->level > 1.0) {
                sim_msg(msg, len, "%s: Level %g is outside [0, 1]", key, p->level);
                return TORSIO_SIM_ERR_RANGE;
            }
            if (p->at < 0.0 || p->at > 1e7) {
                sim_msg(msg, len, "%s: position %g is out of range [0, 1e7]", key, p->at);
                return TORSIO_SIM_ERR_RANGE;
            }
            if (k > 0 && p->at < sc->points[w][k - 1].at + sc->level_ramp) {
                sim_msg(msg, len, "%s: positions must ascend by at least the ramp (%g)", key,
                        sc->level_ramp);
                return TORSIO_SIM_ERR_RANGE;
            }
        }
    }
    if (sc->adhesion < TORSIO_SIM_ADH_DRIVE || sc->adhesion > TORSIO_SIM_ADH_NONE) {
        sim_msg(msg, len, "adhesion.law: invalid");
        return TORSIO_SIM_ERR_RANGE;
    }
    if (sc->motor != TORSIO_SIM_MOTOR_FOC && sc->motor != TORSIO_SIM_MOTOR_TORQUE) {
        sim_msg(msg, len, "motor.model: invalid");
        return TORSIO_SIM_ERR_RANGE;
    }
    if (sc->ideal_orient < -1 || sc->ideal_orient > 1 || sc->speed_ff < -1 || sc->speed_ff > 1) {
        sim_msg(msg, len, "motor: ideal_orient / speed_ff invalid");
        return TORSIO_SIM_ERR_RANGE;
    }
    C(sc->tau_speed, 0.0, 1.0, 1, "motor.tau_speed");
    C(sc->f_bw_i, 1.0, 1e4, 1, "motor.f_bw_i");
    if (sc->decoupling < -1 || sc->decoupling > 1) {
        sim_msg(msg, len, "motor.decoupling: invalid");
        return TORSIO_SIM_ERR_RANGE;
    }
    if (sc->as_speed_source < -1 || sc->as_speed_source > 2) {
        sim_msg(msg, len, "antislip.speed_source: invalid");
        return TORSIO_SIM_ERR_RANGE;
    }
    C(sc->as_a_ref, 1e-3, 20.0, 1, "antislip.a_ref");
    C(sc->q_rms, 0.0, 0.5, 1, "excitation.q_rms");
    C(sc->q_fmax, 1.0, 1000.0, 1, "excitation.q_fmax");
    C(sc->q_corr, 0.0, 1.0, 0, "excitation.q_corr");
    C(sc->axle_twist0, -0.1, 0.1, 0, "excitation.axle_twist0");
    if ((sc->antislip != 0 && sc->antislip != 1) ||
        (sc->as_use_accel != 0 && sc->as_use_accel != 1)) {
        sim_msg(msg, len, "antislip.enabled: invalid");
        return TORSIO_SIM_ERR_RANGE;
    }
    C(sc->as_w_trigger, 1e-3, 50.0, 1, "antislip.w_trigger");
    C(sc->as_a_trigger, 1e-3, 1e3, 1, "antislip.a_trigger");
    C(sc->as_delay, 0.0, 10.0, 1, "antislip.delay");
    C(sc->as_ramp_down, 1.0, 1e8, 1, "antislip.ramp_down");
    C(sc->as_w_release, 0.0, 50.0, 1, "antislip.w_release");
    C(sc->as_hold, 0.0, 100.0, 1, "antislip.hold");
    C(sc->as_ramp_up, 1.0, 1e8, 1, "antislip.ramp_up");
    C(sc->fs, 100.0, 100000.0, 0, "sensors.fs");
    if (sc->fs != floor(sc->fs)) {
        sim_msg(msg, len, "sensors.fs: %g is not a whole number of Hz", sc->fs);
        return TORSIO_SIM_ERR_RANGE;
    }
    C(sc->noise_A, 0.0, 1e4, 0, "sensors.noise_A");
    if (sc->adc_bits < 0 || sc->adc_bits > 24) {
        sim_msg(msg, len, "sensors.adc_bits: %d is out of range [0, 24]", sc->adc_bits);
        return TORSIO_SIM_ERR_RANGE;
    }
    C(sc->adc_range, 1.0, 1e6, 0, "sensors.adc_range");
    if (sc->n_lines < 0 || sc->n_lines > TORSIO_SIM_MAX_LINES) {
        sim_msg(msg, len, "sensors.lines_A: at most %d lines", TORSIO_SIM_MAX_LINES);
        return TORSIO_SIM_ERR_RANGE;
    }
    for (int k = 0; k < sc->n_lines; k++)
        C(sc->line_A[k], 0.0, 1e4, 0, "sensors.lines_A");
    if (sc->n_stat < 0 || sc->n_stat > TORSIO_SIM_MAX_STAT) {
        sim_msg(msg, len, "sensors.lines: at most %d lines", TORSIO_SIM_MAX_STAT);
        return TORSIO_SIM_ERR_RANGE;
    }
    for (int k = 0; k < sc->n_stat; k++) {
        if (!isfinite(sc->stat_hz[k]) || !isfinite(sc->stat_A[k])) {
            sim_msg(msg, len, "sensors.lines[%d]: value is not finite", k);
            return TORSIO_SIM_ERR_NONFINITE;
        }
        if (!(sc->stat_hz[k] > 0.0) || !(sc->stat_hz[k] < 0.5 * sc->fs)) {
            sim_msg(msg, len,
                    "sensors.lines[%d].hz: %g is outside (0, %g) (above 0, below half the sample "
                    "rate)",
                    k, sc->stat_hz[k], 0.5 * sc->fs);
            return TORSIO_SIM_ERR_RANGE;
        }
        if (!(sc->stat_A[k] >= 0.0) || sc->stat_A[k] > 1e4) {
            sim_msg(msg, len, "sensors.lines[%d].amp_A: %g is out of range [0, 10000]", k,
                    sc->stat_A[k]);
            return TORSIO_SIM_ERR_RANGE;
        }
    }
    for (int k = 0; k < 3; k++) {
        C(sc->offset_A[k], -1e3, 1e3, 0, "sensors.offset_A");
        C(sc->gain_err[k], -0.5, 0.5, 0, "sensors.gain_err");
    }
    C(sc->enc_ppr, 1.0, 1e6, 0, "sensors.enc_ppr");
    C(sc->enc_window, 1e-5, 1.0, 0, "sensors.enc_window");
    C(sc->enc_noise, 0.0, 1e3, 0, "sensors.enc_noise");
    C(sc->torsion_threshold, 0.0, 1e7, 0, "labels.torsion_threshold");
    C(sc->torsion_band, 0.5, 100.0, 0, "labels.torsion_band");
    C(sc->rtol, 1e-12, 1e-2, 0, "solver.rtol");
    C(sc->max_step, 0.0, 1.0, 0, "solver.max_step");
    if (sc->energy != 0 && sc->energy != 1) {
        sim_msg(msg, len, "solver.energy: invalid");
        return TORSIO_SIM_ERR_RANGE;
    }
    if (sc->seed > (1ull << 53)) {
        sim_msg(msg, len, "seed: above 2^53");
        return TORSIO_SIM_ERR_RANGE;
    }
    /* duration <= 3600 s and fs <= 100 kHz bound a run to 3.6e8 frames: torsio_sim_run_write
     * streams any of them in a block's memory; torsio_sim_run holds 132 bytes per frame and says
     * "out of memory for N frames" if the system cannot give them. */
#undef C
    return 0;
}

/* ---- JSON -------------------------------------------------------------------------------- */

typedef struct jctx {
    char *msg;
    size_t len;
} jctx;

static int unknown_keys(const cJSON *obj, const char *path, const char *const *keys, jctx *c)
{
    for (const cJSON *it = obj->child; it; it = it->next) {
        int ok = 0;
        for (int k = 0; keys[k]; k++)
            if (it->string && strcmp(it->string, keys[k]) == 0)
                ok = 1;
        if (!ok) {
            sim_msg(c->msg, c->len, "%s%s%s: unknown key", path, *path ? "." : "",
                    it->string ? it->string : "?");
            return TORSIO_SIM_ERR_UNKNOWN;
        }
    }
    return 0;
}

/* A number (or "drive" when allowed, stored as -1). Absent: untouched. */
static int get_num(const cJSON *obj, const char *path, const char *key, double *dst,
                   int allow_drive, jctx *c)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!it)
        return 0;
    const char *sep = *path ? "." : "";
    if (allow_drive && cJSON_IsString(it) && strcmp(it->valuestring, "drive") == 0) {
        *dst = -1.0;
        return 0;
    }
    if (!cJSON_IsNumber(it)) {
        sim_msg(c->msg, c->len, "%s%s%s: expected a number%s", path, sep, key,
                allow_drive ? " or \"drive\"" : "");
        return TORSIO_SIM_ERR_TYPE;
    }
    if (!isfinite(it->valuedouble)) {
        sim_msg(c->msg, c->len, "%s%s%s: value is not finite", path, sep, key);
        return TORSIO_SIM_ERR_NONFINITE;
    }
    if (allow_drive && it->valuedouble < 0.0) {
        sim_msg(c->msg, c->len, "%s%s%s: %g is negative", path, sep, key, it->valuedouble);
        return TORSIO_SIM_ERR_RANGE;
    }
    *dst = it->valuedouble;
    return 0;
}

static int get_int(const cJSON *obj, const char *path, const char *key, int *dst, jctx *c)
{
    double x = *dst;
    int rc = get_num(obj, path, key, &x, 0, c);
    if (rc)
        return rc;
    if (x != floor(x) || fabs(x) > 1e9) {
        sim_msg(c->msg, c->len, "%s.%s: %g is not an integer", path, key, x);
        return TORSIO_SIM_ERR_TYPE;
    }
    *dst = (int)x;
    return 0;
}

/* true/false (or "drive" = -1 when allowed). */
static int get_bool(const cJSON *obj, const char *path, const char *key, int *dst, int allow_drive,
                    jctx *c)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!it)
        return 0;
    if (allow_drive && cJSON_IsString(it) && strcmp(it->valuestring, "drive") == 0) {
        *dst = -1;
        return 0;
    }
    if (!cJSON_IsBool(it)) {
        sim_msg(c->msg, c->len, "%s.%s: expected true or false%s", path, key,
                allow_drive ? " or \"drive\"" : "");
        return TORSIO_SIM_ERR_TYPE;
    }
    *dst = cJSON_IsTrue(it) ? 1 : 0;
    return 0;
}

/* One of names[] (its index), or "drive" (-1). Absent: untouched. */
static int get_choice(const cJSON *obj, const char *path, const char *key, const char *const *names,
                      int *dst, jctx *c)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!it)
        return 0;
    if (cJSON_IsString(it)) {
        if (strcmp(it->valuestring, "drive") == 0) {
            *dst = -1;
            return 0;
        }
        for (int j = 0; names[j]; j++)
            if (strcmp(it->valuestring, names[j]) == 0) {
                *dst = j;
                return 0;
            }
    }
    char list[160] = "";
    for (int j = 0; names[j]; j++) {
        size_t n = strlen(list);
        snprintf(list + n, sizeof list - n, "\"%s\", ", names[j]);
    }
    sim_msg(c->msg, c->len, "%s.%s: expected %sor \"drive\"", path, key, list);
    return cJSON_IsString(it) ? TORSIO_SIM_ERR_RANGE : TORSIO_SIM_ERR_TYPE;
}

/* An array of three numbers (phases a, b, c). Absent: untouched. */
/* sensors.lines: [{"hz": F, "amp_A": A}, ...], stationary interference lines. */
static int get_stat_lines(const cJSON *o, torsio_scenario *sc, jctx *c)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, "lines");
    if (!it)
        return 0;
    int n = cJSON_IsArray(it) ? cJSON_GetArraySize(it) : -1;
    if (n < 0 || n > TORSIO_SIM_MAX_STAT) {
        sim_msg(c->msg, c->len,
                "sensors.lines: expected an array of at most %d objects {\"hz\": F, \"amp_A\": "
                "A}",
                TORSIO_SIM_MAX_STAT);
        return TORSIO_SIM_ERR_TYPE;
    }
    double hz[TORSIO_SIM_MAX_STAT], amp[TORSIO_SIM_MAX_STAT];
    int j = 0;
    for (const cJSON *p = it->child; p; p = p->next, j++) {
        char path[40];
        snprintf(path, sizeof path, "sensors.lines[%d]", j);
        if (!cJSON_IsObject(p)) {
            sim_msg(c->msg, c->len, "%s: expected an object {\"hz\": F, \"amp_A\": A}", path);
            return TORSIO_SIM_ERR_TYPE;
        }
        static const char *const k[] = {"hz", "amp_A", NULL};
        int rc = unknown_keys(p, path, k, c);
        if (rc)
            return rc;
        static const char *const need[2] = {"hz", "amp_A"};
        for (int q = 0; q < 2; q++)
            if (!cJSON_GetObjectItemCaseSensitive(p, need[q])) {
                sim_msg(c->msg, c->len, "%s.%s: missing (a line needs \"hz\" and \"amp_A\")", path,
                        need[q]);
                return TORSIO_SIM_ERR_TYPE;
            }
        if ((rc = get_num(p, path, "hz", &hz[j], 0, c)) ||
            (rc = get_num(p, path, "amp_A", &amp[j], 0, c)))
            return rc;
    }
    for (j = 0; j < n; j++) {
        sc->stat_hz[j] = hz[j];
        sc->stat_A[j] = amp[j];
    }
    sc->n_stat = n;
    return 0;
}

static int get_triple(const cJSON *obj, const char *path, const char *key, double *dst, jctx *c)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!it)
        return 0;
    if (!cJSON_IsArray(it) || cJSON_GetArraySize(it) != 3) {
        sim_msg(c->msg, c->len, "%s.%s: expected an array of 3 numbers (phases a, b, c)", path,
                key);
        return TORSIO_SIM_ERR_TYPE;
    }
    double v[3];
    int j = 0;
    for (const cJSON *p = it->child; p; p = p->next, j++) {
        if (!cJSON_IsNumber(p)) {
            sim_msg(c->msg, c->len, "%s.%s[%d]: expected a number", path, key, j);
            return TORSIO_SIM_ERR_TYPE;
        }
        if (!isfinite(p->valuedouble)) {
            sim_msg(c->msg, c->len, "%s.%s[%d]: value is not finite", path, key, j);
            return TORSIO_SIM_ERR_NONFINITE;
        }
        v[j] = p->valuedouble;
    }
    for (j = 0; j < 3; j++)
        dst[j] = v[j];
    return 0;
}

static const char *const decoupling_names[] = {"reference", "measured", NULL};
static const char *const speed_source_names[] = {"rotor_lagged", "true", "slowest_axle", NULL};

static const cJSON *get_obj(const cJSON *obj, const char *key, int *rc, jctx *c)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    *rc = 0;
    if (it && !cJSON_IsObject(it)) {
        sim_msg(c->msg, c->len, "%s: expected an object", key);
        *rc = TORSIO_SIM_ERR_TYPE;
        return NULL;
    }
    return it;
}

static int get_points(const cJSON *arr, const char *key, torsio_scenario *sc, int w, jctx *c)
{
    if (!cJSON_IsArray(arr)) {
        sim_msg(c->msg, c->len, "adhesion.%s: expected an array of [position, Level] pairs", key);
        return TORSIO_SIM_ERR_TYPE;
    }
    int n = cJSON_GetArraySize(arr);
    if (n < 1 || n > TORSIO_SIM_MAX_POINTS) {
        sim_msg(c->msg, c->len, "adhesion.%s: needs 1 to %d points", key, TORSIO_SIM_MAX_POINTS);
        return TORSIO_SIM_ERR_RANGE;
    }
    int k = 0;
    for (const cJSON *p = arr->child; p; p = p->next, k++) {
        if (!cJSON_IsArray(p) || cJSON_GetArraySize(p) != 2 ||
            !cJSON_IsNumber(cJSON_GetArrayItem(p, 0)) ||
            !cJSON_IsNumber(cJSON_GetArrayItem(p, 1))) {
            sim_msg(c->msg, c->len, "adhesion.%s[%d]: expected [position, Level]", key, k);
            return TORSIO_SIM_ERR_TYPE;
        }
        double at = cJSON_GetArrayItem(p, 0)->valuedouble;
        double L = cJSON_GetArrayItem(p, 1)->valuedouble;
        if (!isfinite(at) || !isfinite(L)) {
            sim_msg(c->msg, c->len, "adhesion.%s[%d]: value is not finite", key, k);
            return TORSIO_SIM_ERR_NONFINITE;
        }
        /* Checked here as well as in validation, so that the message names the key the user
         * wrote ("both" is stored as left and right). */
        if (!(L >= 0.0 && L <= 1.0)) {
            sim_msg(c->msg, c->len, "adhesion.%s[%d]: Level %g is outside [0, 1]", key, k, L);
            return TORSIO_SIM_ERR_RANGE;
        }
        sc->points[w][k].at = at;
        sc->points[w][k].level = L;
    }
    sc->n_points[w] = n;
    return 0;
}

static int parse(const cJSON *root, torsio_scenario *sc, jctx *c)
{
    static const char *const top[] = {"format",   "name",    "duration", "v0",     "start_torque",
                                      "demand",   "grade",   "adhesion", "motor",  "excitation",
                                      "antislip", "sensors", "labels",   "solver", "seed",
                                      "channels", NULL};
    int rc;
    if (!cJSON_IsObject(root)) {
        sim_msg(c->msg, c->len, "scenario: expected a JSON object");
        return TORSIO_SIM_ERR_TYPE;
    }
    if ((rc = unknown_keys(root, "", top, c)))
        return rc;
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(root, "name");
    if (it) {
        if (!cJSON_IsString(it)) {
            sim_msg(c->msg, c->len, "name: expected a string");
            return TORSIO_SIM_ERR_TYPE;
        }
        snprintf(sc->name, sizeof sc->name, "%s", it->valuestring);
    }
    if ((rc = get_num(root, "", "duration", &sc->duration, 0, c)) ||
        (rc = get_num(root, "", "v0", &sc->v0, 0, c)) ||
        (rc = get_num(root, "", "grade", &sc->grade, 0, c)))
        return rc;
    it = cJSON_GetObjectItemCaseSensitive(root, "start_torque");
    if (it && cJSON_IsString(it) && strcmp(it->valuestring, "demand") == 0)
        sc->M_start = -1.0;
    else if ((rc = get_num(root, "", "start_torque", &sc->M_start, 0, c)))
        return rc;
    it = cJSON_GetObjectItemCaseSensitive(root, "demand");
    if (it && cJSON_IsString(it) && strcmp(it->valuestring, "max") == 0)
        sc->M_demand = -1.0;
    else if ((rc = get_num(root, "", "demand", &sc->M_demand, 0, c)))
        return rc;
    it = cJSON_GetObjectItemCaseSensitive(root, "seed");
    if (it) {
        if (!cJSON_IsNumber(it) || !isfinite(it->valuedouble) || it->valuedouble < 0.0 ||
            it->valuedouble != floor(it->valuedouble) || it->valuedouble > 9007199254740992.0) {
            sim_msg(c->msg, c->len, "seed: expected an integer in [0, 2^53]");
            return TORSIO_SIM_ERR_RANGE;
        }
        sc->seed = (uint64_t)it->valuedouble;
    }

    const cJSON *o = get_obj(root, "adhesion", &rc, c);
    if (rc)
        return rc;
    if (o) {
        static const char *const k[] = {"law", "basis", "ramp", "left", "right", "both", NULL};
        if ((rc = unknown_keys(o, "adhesion", k, c)))
            return rc;
        it = cJSON_GetObjectItemCaseSensitive(o, "law");
        if (it) {
            static const char *const laws[] = {"drive", "dexp", "polach", "none"};
            int found = -2;
            if (cJSON_IsString(it))
                for (int j = 0; j < 4; j++)
                    if (strcmp(it->valuestring, laws[j]) == 0)
                        found = j - 1;
            if (found < -1) {
                sim_msg(c->msg, c->len,
                        "adhesion.law: expected \"drive\", \"dexp\", \"polach\" or \"none\"");
                return TORSIO_SIM_ERR_TYPE;
            }
            sc->adhesion = found;
        }
        it = cJSON_GetObjectItemCaseSensitive(o, "basis");
        if (it) {
            if (cJSON_IsString(it) && strcmp(it->valuestring, "time") == 0)
                sc->level_basis = TORSIO_BASIS_TIME;
            else if (cJSON_IsString(it) && strcmp(it->valuestring, "distance") == 0)
                sc->level_basis = TORSIO_BASIS_DISTANCE;
            else {
                sim_msg(c->msg, c->len, "adhesion.basis: expected \"time\" or \"distance\"");
                return TORSIO_SIM_ERR_TYPE;
            }
        }
        if ((rc = get_num(o, "adhesion", "ramp", &sc->level_ramp, 0, c)))
            return rc;
        it = cJSON_GetObjectItemCaseSensitive(o, "both");
        if (it) {
            if ((rc = get_points(it, "both", sc, 0, c)) || (rc = get_points(it, "both", sc, 1, c)))
                return rc;
        }
        it = cJSON_GetObjectItemCaseSensitive(o, "left");
        if (it && (rc = get_points(it, "left", sc, 0, c)))
            return rc;
        it = cJSON_GetObjectItemCaseSensitive(o, "right");
        if (it && (rc = get_points(it, "right", sc, 1, c)))
            return rc;
    }

    o = get_obj(root, "motor", &rc, c);
    if (rc)
        return rc;
    if (o) {
        static const char *const k[] = {"model",     "preset", "ideal_orient", "speed_ff",
                                        "tau_speed", "f_bw_i", "decoupling",   NULL};
        if ((rc = unknown_keys(o, "motor", k, c)))
            return rc;
        it = cJSON_GetObjectItemCaseSensitive(o, "preset");
        if (it) { /* applied first: the other keys of the object override it */
            if (cJSON_IsString(it) && strcmp(it->valuestring, "classic") == 0)
                torsio_scenario_classic_control(sc);
            else if (cJSON_IsString(it) && strcmp(it->valuestring, "drive") == 0) {
                sc->ideal_orient = sc->speed_ff = sc->decoupling = sc->as_speed_source = -1;
                sc->tau_speed = sc->f_bw_i = -1.0;
            } else {
                sim_msg(c->msg, c->len, "motor.preset: expected \"classic\" or \"drive\"");
                return TORSIO_SIM_ERR_TYPE;
            }
        }
        it = cJSON_GetObjectItemCaseSensitive(o, "model");
        if (it) {
            if (cJSON_IsString(it) && strcmp(it->valuestring, "foc") == 0)
                sc->motor = TORSIO_SIM_MOTOR_FOC;
            else if (cJSON_IsString(it) && strcmp(it->valuestring, "torque_source") == 0)
                sc->motor = TORSIO_SIM_MOTOR_TORQUE;
            else {
                sim_msg(c->msg, c->len, "motor.model: expected \"foc\" or \"torque_source\"");
                return TORSIO_SIM_ERR_TYPE;
            }
        }
        if ((rc = get_bool(o, "motor", "ideal_orient", &sc->ideal_orient, 1, c)) ||
            (rc = get_bool(o, "motor", "speed_ff", &sc->speed_ff, 1, c)) ||
            (rc = get_num(o, "motor", "tau_speed", &sc->tau_speed, 1, c)) ||
            (rc = get_num(o, "motor", "f_bw_i", &sc->f_bw_i, 1, c)) ||
            (rc = get_choice(o, "motor", "decoupling", decoupling_names, &sc->decoupling, c)))
            return rc;
    }

    o = get_obj(root, "excitation", &rc, c);
    if (rc)
        return rc;
    if (o) {
        static const char *const k[] = {"q_rms", "q_fmax", "q_corr", "axle_twist0", NULL};
        if ((rc = unknown_keys(o, "excitation", k, c)) ||
            (rc = get_num(o, "excitation", "q_rms", &sc->q_rms, 1, c)) ||
            (rc = get_num(o, "excitation", "q_fmax", &sc->q_fmax, 1, c)) ||
            (rc = get_num(o, "excitation", "q_corr", &sc->q_corr, 0, c)) ||
            (rc = get_num(o, "excitation", "axle_twist0", &sc->axle_twist0, 0, c)))
            return rc;
    }

    o = get_obj(root, "antislip", &rc, c);
    if (rc)
        return rc;
    if (o) {
        static const char *const k[] = {"enabled", "preset",    "w_trigger",    "a_trigger",
                                        "delay",   "ramp_down", "w_release",    "hold",
                                        "ramp_up", "a_ref",     "speed_source", NULL};
        if ((rc = unknown_keys(o, "antislip", k, c)) ||
            (rc = get_bool(o, "antislip", "enabled", &sc->antislip, 0, c)))
            return rc;
        it = cJSON_GetObjectItemCaseSensitive(o, "preset");
        if (it) {
            if (cJSON_IsString(it) && strcmp(it->valuestring, "fast") == 0)
                torsio_scenario_fast_antislip(sc);
            else if (cJSON_IsString(it) && strcmp(it->valuestring, "slow") == 0) {
                sc->as_w_trigger = sc->as_a_trigger = sc->as_delay = sc->as_ramp_down = -1.0;
                sc->as_w_release = sc->as_hold = sc->as_ramp_up = -1.0;
            } else {
                sim_msg(c->msg, c->len, "antislip.preset: expected \"slow\" or \"fast\"");
                return TORSIO_SIM_ERR_TYPE;
            }
        }
        it = cJSON_GetObjectItemCaseSensitive(o, "a_trigger");
        if (it && cJSON_IsString(it) && strcmp(it->valuestring, "off") == 0)
            sc->as_use_accel = 0;
        else if (it) {
            if ((rc = get_num(o, "antislip", "a_trigger", &sc->as_a_trigger, 1, c)))
                return rc;
            sc->as_use_accel = 1;
        }
        if ((rc = get_num(o, "antislip", "w_trigger", &sc->as_w_trigger, 1, c)) ||
            (rc = get_num(o, "antislip", "delay", &sc->as_delay, 1, c)) ||
            (rc = get_num(o, "antislip", "ramp_down", &sc->as_ramp_down, 1, c)) ||
            (rc = get_num(o, "antislip", "w_release", &sc->as_w_release, 1, c)) ||
            (rc = get_num(o, "antislip", "hold", &sc->as_hold, 1, c)) ||
            (rc = get_num(o, "antislip", "ramp_up", &sc->as_ramp_up, 1, c)) ||
            (rc = get_num(o, "antislip", "a_ref", &sc->as_a_ref, 1, c)) ||
            (rc = get_choice(o, "antislip", "speed_source", speed_source_names,
                             &sc->as_speed_source, c)))
            return rc;
    }

    o = get_obj(root, "sensors", &rc, c);
    if (rc)
        return rc;
    if (o) {
        static const char *const k[] = {"fs",      "noise_A",    "adc_bits",  "adc_range",
                                        "lines_A", "lines",      "offset_A",  "gain_err",
                                        "enc_ppr", "enc_window", "enc_noise", NULL};
        if ((rc = unknown_keys(o, "sensors", k, c)) ||
            (rc = get_num(o, "sensors", "fs", &sc->fs, 0, c)) ||
            (rc = get_num(o, "sensors", "noise_A", &sc->noise_A, 0, c)) ||
            (rc = get_int(o, "sensors", "adc_bits", &sc->adc_bits, c)) ||
            (rc = get_num(o, "sensors", "adc_range", &sc->adc_range, 0, c)) ||
            (rc = get_num(o, "sensors", "enc_ppr", &sc->enc_ppr, 0, c)) ||
            (rc = get_num(o, "sensors", "enc_window", &sc->enc_window, 0, c)) ||
            (rc = get_num(o, "sensors", "enc_noise", &sc->enc_noise, 0, c)))
            return rc;
        if ((rc = get_triple(o, "sensors", "offset_A", sc->offset_A, c)) ||
            (rc = get_triple(o, "sensors", "gain_err", sc->gain_err, c)))
            return rc;
        it = cJSON_GetObjectItemCaseSensitive(o, "lines_A");
        if (it) {
            int n = cJSON_IsArray(it) ? cJSON_GetArraySize(it) : -1;
            if (n < 0 || n > TORSIO_SIM_MAX_LINES) {
                sim_msg(c->msg, c->len, "sensors.lines_A: expected an array of at most %d numbers",
                        TORSIO_SIM_MAX_LINES);
                return TORSIO_SIM_ERR_TYPE;
            }
            int j = 0;
            for (const cJSON *p = it->child; p; p = p->next, j++) {
                if (!cJSON_IsNumber(p)) {
                    sim_msg(c->msg, c->len, "sensors.lines_A[%d]: expected a number", j);
                    return TORSIO_SIM_ERR_TYPE;
                }
                sc->line_A[j] = p->valuedouble;
            }
            sc->n_lines = n;
        }
        if ((rc = get_stat_lines(o, sc, c)))
            return rc;
    }

    o = get_obj(root, "labels", &rc, c);
    if (rc)
        return rc;
    if (o) {
        static const char *const k[] = {"torsion_threshold", "torsion_band", NULL};
        if ((rc = unknown_keys(o, "labels", k, c)) ||
            (rc = get_num(o, "labels", "torsion_threshold", &sc->torsion_threshold, 0, c)) ||
            (rc = get_num(o, "labels", "torsion_band", &sc->torsion_band, 0, c)))
            return rc;
    }

    o = get_obj(root, "solver", &rc, c);
    if (rc)
        return rc;
    if (o) {
        static const char *const k[] = {"rtol", "max_step", "energy", NULL};
        if ((rc = unknown_keys(o, "solver", k, c)) ||
            (rc = get_bool(o, "solver", "energy", &sc->energy, 0, c)) ||
            (rc = get_num(o, "solver", "rtol", &sc->rtol, 0, c)) ||
            (rc = get_num(o, "solver", "max_step", &sc->max_step, 0, c)))
            return rc;
    }

    it = cJSON_GetObjectItemCaseSensitive(root, "channels");
    if (it) {
        if (cJSON_IsString(it) && strcmp(it->valuestring, "all") == 0) {
            sc->channel_mask_set = 0;
        } else if (cJSON_IsArray(it)) {
            memset(sc->channel, 0, sizeof sc->channel);
            int j = 0;
            for (const cJSON *p = it->child; p; p = p->next, j++) {
                int ch = cJSON_IsString(p) ? torsio_sim_channel_index(p->valuestring) : -1;
                if (ch < 0) {
                    sim_msg(c->msg, c->len, "channels[%d]: unknown channel %s%s%s", j,
                            cJSON_IsString(p) ? "\"" : "", cJSON_IsString(p) ? p->valuestring : "",
                            cJSON_IsString(p) ? "\"" : "(not a string)");
                    return TORSIO_SIM_ERR_RANGE;
                }
                sc->channel[ch] = 1;
            }
            if (j == 0) {
                sim_msg(c->msg, c->len, "channels: empty list");
                return TORSIO_SIM_ERR_RANGE;
            }
            sc->channel_mask_set = 1;
        } else {
            sim_msg(c->msg, c->len, "channels: expected \"all\" or an array of channel names");
            return TORSIO_SIM_ERR_TYPE;
        }
    }
    return 0;
}

int torsio_scenario_from_json(const char *text, torsio_scenario *sc, char *msg, size_t msg_len)
{
    if (!text || !sc) {
        sim_msg(msg, msg_len, "NULL argument");
        return TORSIO_SIM_ERR_ARG;
    }
    char jm[400];
    cJSON *root = torsio_json_strict_parse(text, strlen(text), jm, sizeof jm);
    if (!root) {
        sim_msg(msg, msg_len, "%s", jm);
        return TORSIO_SIM_ERR_JSON;
    }
    torsio_scenario tmp = *sc;
    jctx c = {msg, msg_len};
    int rc = parse(root, &tmp, &c);
    cJSON_Delete(root);
    if (rc)
        return rc;
    rc = torsio_scenario_validate(&tmp, msg, msg_len);
    if (rc)
        return rc;
    *sc = tmp;
    return 0;
}

int torsio_scenario_load(const char *path, torsio_scenario *sc, char *msg, size_t msg_len)
{
    if (!path || !sc) {
        sim_msg(msg, msg_len, "NULL argument");
        return TORSIO_SIM_ERR_ARG;
    }
    size_t n = 0;
    char *buf = torsio_json_strict_read_file(path, 64u << 20, &n, msg, msg_len);
    if (!buf)
        return TORSIO_SIM_ERR_IO;
    if (strlen(buf) != n) { /* the strict parser names the NUL byte's place */
        char jm[400];
        torsio_json_strict_parse(buf, n, jm, sizeof jm);
        sim_msg(msg, msg_len, "%s: %s", path, jm);
        free(buf);
        return TORSIO_SIM_ERR_JSON;
    }
    char inner[400];
    int rc = torsio_scenario_from_json(buf, sc, inner, sizeof inner);
    free(buf);
    if (rc)
        sim_msg(msg, msg_len, "%s: %s", path, inner);
    return rc;
}

static cJSON *num_or(double x, const char *alt)
{
    return x < 0.0 ? cJSON_CreateString(alt) : cJSON_CreateNumber(x);
}

char *torsio_scenario_to_json(const torsio_scenario *sc)
{
    if (!sc)
        return NULL;
    cJSON *root = cJSON_CreateObject();
    if (!root)
        return NULL;
    cJSON_AddStringToObject(root, "format", "torsio-scenario");
    cJSON_AddStringToObject(root, "name", sc->name);
    cJSON_AddNumberToObject(root, "duration", sc->duration);
    cJSON_AddNumberToObject(root, "v0", sc->v0);
    cJSON_AddItemToObject(root, "start_torque", num_or(sc->M_start, "demand"));
    cJSON_AddItemToObject(root, "demand", num_or(sc->M_demand, "max"));
    cJSON_AddNumberToObject(root, "grade", sc->grade);
    cJSON_AddNumberToObject(root, "seed", (double)sc->seed);

    cJSON *a = cJSON_AddObjectToObject(root, "adhesion");
    static const char *const laws[] = {"drive", "dexp", "polach", "none"};
    cJSON_AddStringToObject(a, "law", laws[sc->adhesion + 1]);
    cJSON_AddStringToObject(a, "basis",
                            sc->level_basis == TORSIO_BASIS_DISTANCE ? "distance" : "time");
    cJSON_AddNumberToObject(a, "ramp", sc->level_ramp);
    static const char *const side[2] = {"left", "right"};
    for (int w = 0; w < 2; w++) {
        cJSON *arr = cJSON_AddArrayToObject(a, side[w]);
        for (int k = 0; k < sc->n_points[w]; k++) {
            double pr[2] = {sc->points[w][k].at, sc->points[w][k].level};
            cJSON_AddItemToArray(arr, cJSON_CreateDoubleArray(pr, 2));
        }
    }
    cJSON *mo = cJSON_AddObjectToObject(root, "motor");
    cJSON_AddStringToObject(mo, "model",
                            sc->motor == TORSIO_SIM_MOTOR_TORQUE ? "torque_source" : "foc");
    if (sc->ideal_orient < 0)
        cJSON_AddStringToObject(mo, "ideal_orient", "drive");
    else
        cJSON_AddBoolToObject(mo, "ideal_orient", sc->ideal_orient);
    if (sc->speed_ff < 0)
        cJSON_AddStringToObject(mo, "speed_ff", "drive");
    else
        cJSON_AddBoolToObject(mo, "speed_ff", sc->speed_ff);
    cJSON_AddItemToObject(mo, "tau_speed", num_or(sc->tau_speed, "drive"));
    cJSON_AddItemToObject(mo, "f_bw_i", num_or(sc->f_bw_i, "drive"));
    cJSON_AddStringToObject(mo, "decoupling",
                            sc->decoupling < 0 ? "drive" : decoupling_names[sc->decoupling]);

    cJSON *e = cJSON_AddObjectToObject(root, "excitation");
    cJSON_AddItemToObject(e, "q_rms", num_or(sc->q_rms, "drive"));
    cJSON_AddItemToObject(e, "q_fmax", num_or(sc->q_fmax, "drive"));
    cJSON_AddNumberToObject(e, "q_corr", sc->q_corr);
    cJSON_AddNumberToObject(e, "axle_twist0", sc->axle_twist0);

    cJSON *as = cJSON_AddObjectToObject(root, "antislip");
    cJSON_AddBoolToObject(as, "enabled", sc->antislip);
    cJSON_AddItemToObject(as, "w_trigger", num_or(sc->as_w_trigger, "drive"));
    if (sc->as_use_accel)
        cJSON_AddItemToObject(as, "a_trigger", num_or(sc->as_a_trigger, "drive"));
    else
        cJSON_AddStringToObject(as, "a_trigger", "off");
    cJSON_AddItemToObject(as, "delay", num_or(sc->as_delay, "drive"));
    cJSON_AddItemToObject(as, "ramp_down", num_or(sc->as_ramp_down, "drive"));
    cJSON_AddItemToObject(as, "w_release", num_or(sc->as_w_release, "drive"));
    cJSON_AddItemToObject(as, "hold", num_or(sc->as_hold, "drive"));
    cJSON_AddItemToObject(as, "ramp_up", num_or(sc->as_ramp_up, "drive"));
    cJSON_AddItemToObject(as, "a_ref", num_or(sc->as_a_ref, "drive"));
    cJSON_AddStringToObject(as, "speed_source",
                            sc->as_speed_source < 0 ? "drive"
                                                    : speed_source_names[sc->as_speed_source]);

    cJSON *s = cJSON_AddObjectToObject(root, "sensors");
    cJSON_AddNumberToObject(s, "fs", sc->fs);
    cJSON_AddNumberToObject(s, "noise_A", sc->noise_A);
    cJSON_AddNumberToObject(s, "adc_bits", sc->adc_bits);
    cJSON_AddNumberToObject(s, "adc_range", sc->adc_range);
    cJSON_AddItemToObject(s, "lines_A", cJSON_CreateDoubleArray(sc->line_A, sc->n_lines));
    cJSON *sl = cJSON_AddArrayToObject(s, "lines");
    for (int k = 0; k < sc->n_stat; k++) {
        cJSON *le = cJSON_CreateObject();
        cJSON_AddNumberToObject(le, "hz", sc->stat_hz[k]);
        cJSON_AddNumberToObject(le, "amp_A", sc->stat_A[k]);
        cJSON_AddItemToArray(sl, le);
    }
    cJSON_AddItemToObject(s, "offset_A", cJSON_CreateDoubleArray(sc->offset_A, 3));
    cJSON_AddItemToObject(s, "gain_err", cJSON_CreateDoubleArray(sc->gain_err, 3));
    cJSON_AddNumberToObject(s, "enc_ppr", sc->enc_ppr);
    cJSON_AddNumberToObject(s, "enc_window", sc->enc_window);
    cJSON_AddNumberToObject(s, "enc_noise", sc->enc_noise);

    cJSON *l = cJSON_AddObjectToObject(root, "labels");
    cJSON_AddNumberToObject(l, "torsion_threshold", sc->torsion_threshold);
    cJSON_AddNumberToObject(l, "torsion_band", sc->torsion_band);
    cJSON *so = cJSON_AddObjectToObject(root, "solver");
    cJSON_AddNumberToObject(so, "rtol", sc->rtol);
    cJSON_AddNumberToObject(so, "max_step", sc->max_step);
    cJSON_AddBoolToObject(so, "energy", sc->energy);
    if (!sc->channel_mask_set) {
        cJSON_AddStringToObject(root, "channels", "all");
    } else {
        cJSON *ch = cJSON_AddArrayToObject(root, "channels");
        for (int k = 0; k < TORSIO_CH_COUNT; k++)
            if (sc->channel[k])
                cJSON_AddItemToArray(ch, cJSON_CreateString(torsio_sim_channel_name(k)));
    }
    char *out = cJSON_Print(root);
    cJSON_Delete(root);
    return out;
}
