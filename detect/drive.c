/* Drive description: embedded defaults (docs/model.md §8, Skoda 109E-class), JSON load/save with cJSON
 * and validation. One table lists every parameter with its JSON path, place in the struct and
 * physical range, so that loading, saving and validation cannot disagree about a key. */
#include "torsio/drive.h"
#include "json_strict.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum ptype {
    P_NUM,   /* number */
    P_STIFF, /* number, or {"segments": [...]} */
    P_BOOL,  /* true / false, stored as int */
    P_INT,   /* integral number, stored as double */
    P_LAW,   /* "dexp" / "polach" */
    P_CHOICE /* one of the strings in choices[] for this path, stored as int (its index) */
};

struct param {
    const char *path; /* dotted JSON path */
    size_t off;       /* offset in torsio_drive */
    enum ptype type;
    double lo, hi;    /* physical range */
    int lo_open;      /* 1: lo itself is excluded */
    const char *what; /* unit and meaning, for messages */
};

#define OFF(f) offsetof(torsio_drive, f)
#define INF    HUGE_VAL

static const struct param params[] = {
    {"chain.i", OFF(i), P_NUM, 1.0, 20.0, 1, "gear ratio [-]"},
    {"chain.J_R", OFF(J_R), P_NUM, 0.0, 1e4, 1, "rotor inertia [kg m^2]"},
    {"chain.J_G", OFF(J_G), P_NUM, 0.0, 1e4, 1, "gear inertia [kg m^2]"},
    {"chain.c_G", OFF(c_G), P_STIFF, 0.0, 1e11, 1, "gear stiffness [N m/rad]"},
    {"chain.b_G", OFF(b_G), P_NUM, 0.0, 1e7, 0, "gear damping [N m s/rad]"},
    {"chain.c_Cr", OFF(c_Cr), P_STIFF, 0.0, 1e11, 1, "right clutch stiffness [N m/rad]"},
    {"chain.b_Cr", OFF(b_Cr), P_NUM, 0.0, 1e7, 0, "right clutch damping [N m s/rad]"},
    {"chain.J_HS", OFF(J_HS), P_NUM, 0.0, 1e4, 1, "hollow shaft inertia [kg m^2]"},
    {"chain.c_Cl", OFF(c_Cl), P_STIFF, 0.0, 1e11, 1, "left clutch stiffness [N m/rad]"},
    {"chain.b_Cl", OFF(b_Cl), P_NUM, 0.0, 1e7, 0, "left clutch damping [N m s/rad]"},
    {"chain.J_Cl", OFF(J_Cl), P_NUM, 0.0, 1e4, 0, "left clutch inertia [kg m^2]"},
    {"chain.J_Wl", OFF(J_Wl), P_NUM, 0.0, 1e4, 1, "left wheel inertia [kg m^2]"},
    {"chain.J_Wr", OFF(J_Wr), P_NUM, 0.0, 1e4, 1, "right wheel inertia [kg m^2]"},
    {"chain.J_S", OFF(J_S), P_NUM, 0.0, 1e4, 0, "axle inertia [kg m^2]"},
    {"chain.c_S", OFF(c_S), P_STIFF, 0.0, 1e11, 1, "axle stiffness [N m/rad]"},
    {"chain.b_S", OFF(b_S), P_NUM, 0.0, 1e7, 0, "axle damping [N m s/rad]"},
    {"chain.r_w", OFF(r_w), P_NUM, 0.1, 2.0, 0, "wheel radius [m]"},

    {"adhesion.law", OFF(law), P_LAW, 0, 0, 0, "\"dexp\" or \"polach\""},
    {"adhesion.v_min", OFF(v_min), P_NUM, 0.0, 10.0, 1, "creep floor speed [m/s]"},
    {"adhesion.Q0", OFF(Q0), P_NUM, 0.0, 1e6, 1, "wheel load [N]"},
    {"adhesion.q_rms", OFF(q_rms), P_NUM, 0.0, 0.5, 0, "wheel-load variation rms [-]"},
    {"adhesion.q_fmax", OFF(q_fmax), P_NUM, 0.0, 1000.0, 1, "wheel-load band edge [Hz]"},
    {"adhesion.eps_per_creep", OFF(eps_per_creep), P_NUM, 0.0, 1e6, 1,
     "Polach stress gradient [-]"},
    {"adhesion.dry.mu_MAX", OFF(dexp_dry.mu_MAX), P_NUM, 0.0, 1.5, 1, "[-]"},
    {"adhesion.dry.tau1", OFF(dexp_dry.tau1), P_NUM, 0.0, 1.0, 1, "[-]"},
    {"adhesion.dry.mu_RED", OFF(dexp_dry.mu_RED), P_NUM, 0.0, 1.5, 0, "[-]"},
    {"adhesion.dry.tau2", OFF(dexp_dry.tau2), P_NUM, 0.0, 10.0, 1, "[-]"},
    {"adhesion.dry.s0", OFF(dexp_dry.s0), P_NUM, 0.0, 1.0, 1, "[-]"},
    {"adhesion.wet.mu_MAX", OFF(dexp_wet.mu_MAX), P_NUM, 0.0, 1.5, 1, "[-]"},
    {"adhesion.wet.tau1", OFF(dexp_wet.tau1), P_NUM, 0.0, 1.0, 1, "[-]"},
    {"adhesion.wet.mu_RED", OFF(dexp_wet.mu_RED), P_NUM, 0.0, 1.5, 0, "[-]"},
    {"adhesion.wet.tau2", OFF(dexp_wet.tau2), P_NUM, 0.0, 10.0, 1, "[-]"},
    {"adhesion.wet.s0", OFF(dexp_wet.s0), P_NUM, 0.0, 1.0, 1, "[-]"},
    {"adhesion.polach_dry.k_A", OFF(polach_dry.k_A), P_NUM, 0.0, 100.0, 1, "[-]"},
    {"adhesion.polach_dry.k_S", OFF(polach_dry.k_S), P_NUM, 0.0, 100.0, 1, "[-]"},
    {"adhesion.polach_dry.mu0", OFF(polach_dry.mu0), P_NUM, 0.0, 1.5, 1, "[-]"},
    {"adhesion.polach_dry.A", OFF(polach_dry.A), P_NUM, 0.0, 1.0, 0, "[-]"},
    {"adhesion.polach_dry.B", OFF(polach_dry.B), P_NUM, 0.0, 100.0, 0, "[s/m]"},
    {"adhesion.polach_wet.k_A", OFF(polach_wet.k_A), P_NUM, 0.0, 100.0, 1, "[-]"},
    {"adhesion.polach_wet.k_S", OFF(polach_wet.k_S), P_NUM, 0.0, 100.0, 1, "[-]"},
    {"adhesion.polach_wet.mu0", OFF(polach_wet.mu0), P_NUM, 0.0, 1.5, 1, "[-]"},
    {"adhesion.polach_wet.A", OFF(polach_wet.A), P_NUM, 0.0, 1.0, 0, "[-]"},
    {"adhesion.polach_wet.B", OFF(polach_wet.B), P_NUM, 0.0, 100.0, 0, "[s/m]"},

    {"vehicle.m_loco", OFF(m_loco), P_NUM, 0.0, 1e7, 1, "locomotive mass [kg]"},
    {"vehicle.m_coaches", OFF(m_coaches), P_NUM, 0.0, 1e8, 0, "trailing mass [kg]"},
    {"vehicle.n_ws", OFF(n_ws), P_INT, 1.0, 32.0, 0, "driven wheelsets [-]"},
    {"vehicle.coach_mass_factor", OFF(coach_mass_factor), P_NUM, 1.0, 2.0, 0,
     "equivalent-mass factor of the trailing load [-]"},
    {"vehicle.a", OFF(res_a), P_NUM, 0.0, 1.0, 0, "resistance constant [-]"},
    {"vehicle.b", OFF(res_b), P_NUM, 0.0, 1.0, 0, "resistance linear [s/m]"},
    {"vehicle.c", OFF(res_c), P_NUM, 0.0, 1.0, 0, "resistance quadratic [s^2/m^2]"},

    {"motor.p_p", OFF(p_p), P_INT, 1.0, 16.0, 0, "pole pairs [-]"},
    {"motor.U_N", OFF(U_N), P_NUM, 0.0, 1e5, 1, "rated line voltage rms [V]"},
    {"motor.f_N", OFF(f_N), P_NUM, 0.0, 1e4, 1, "rated frequency [Hz]"},
    {"motor.R1", OFF(R1), P_NUM, 0.0, 100.0, 1, "stator resistance [ohm]"},
    {"motor.R2", OFF(R2), P_NUM, 0.0, 100.0, 1, "rotor resistance [ohm]"},
    {"motor.L1s", OFF(L1s), P_NUM, 0.0, 10.0, 1, "stator leakage [H]"},
    {"motor.L2s", OFF(L2s), P_NUM, 0.0, 10.0, 1, "rotor leakage [H]"},
    {"motor.Lh", OFF(Lh), P_NUM, 0.0, 100.0, 1, "magnetising inductance [H]"},
    {"motor.psi2_ref", OFF(psi2_ref), P_NUM, 0.0, 100.0, 1, "rotor-flux reference [Wb]"},
    {"motor.M_max", OFF(M_max), P_NUM, 0.0, 1e6, 1, "maximum torque [N m]"},
    {"motor.P_max", OFF(P_max), P_NUM, 0.0, 1e8, 1, "maximum power [W]"},

    {"control.f_bw_i", OFF(f_bw_i), P_NUM, 0.0, 1e4, 1, "current-loop bandwidth [Hz]"},
    {"control.tau_speed", OFF(tau_speed), P_NUM, 0.0, 1.0, 0, "measured-speed lag [s]"},
    {"control.speed_ff", OFF(speed_ff), P_BOOL, 0, 1, 0, "back-EMF feed-forward"},
    {"control.ideal_orient", OFF(ideal_orient), P_BOOL, 0, 1, 0, "ideal field orientation"},
    {"control.U_dc", OFF(U_dc), P_NUM, 0.0, 1e5, 1, "DC-link voltage [V]"},
    {"control.demand_ramp", OFF(demand_ramp), P_NUM, 0.0, 1e8, 1, "demand ramp [N m/s]"},
    {"control.decoupling", OFF(decouple_measured), P_CHOICE, 0, 1, 0,
     "\"reference\" or \"measured\""},
    {"control.fw_margin", OFF(fw_margin), P_NUM, 0.5, 1.0, 0,
     "share of the voltage limit field weakening plans with [-]"},
    {"control.fw_slip_allow", OFF(fw_slip_allow), P_NUM, 0.0, 20.0, 0,
     "slip velocity field weakening leaves voltage for [m/s]"},

    {"antislip.w_trigger", OFF(as_w_trigger), P_NUM, 0.0, 50.0, 1, "trigger slip velocity [m/s]"},
    {"antislip.a_trigger", OFF(as_a_trigger), P_NUM, 0.0, 1e3, 1, "trigger acceleration [m/s^2]"},
    {"antislip.delay", OFF(as_delay), P_NUM, 0.0, 10.0, 0, "reaction delay [s]"},
    {"antislip.ramp_down", OFF(as_ramp_down), P_NUM, 0.0, 1e8, 1, "ramp down [N m/s]"},
    {"antislip.w_release", OFF(as_w_release), P_NUM, 0.0, 50.0, 0, "release slip velocity [m/s]"},
    {"antislip.hold", OFF(as_hold), P_NUM, 0.0, 100.0, 0, "hold time [s]"},
    {"antislip.ramp_up", OFF(as_ramp_up), P_NUM, 0.0, 1e8, 1, "ramp up [N m/s]"},
    {"antislip.speed_source", OFF(as_speed_source), P_CHOICE, 0, 2, 0,
     "\"rotor_lagged\", \"true\" or \"slowest_axle\""},
    {"antislip.a_ref", OFF(as_a_ref), P_NUM, 0.0, 20.0, 1,
     "slowest-axle reference rise limit [m/s^2]"},
};
#define N_PARAMS (sizeof params / sizeof params[0])

/* String-valued parameters: the index of the string is stored. */
static const struct {
    const char *path;
    const char *names[4]; /* NULL terminated */
} choices[] = {
    {"control.decoupling", {"reference", "measured", NULL}},
    {"antislip.speed_source", {"rotor_lagged", "true", "slowest_axle", NULL}},
};

static const char *const *choice_names(const char *path)
{
    for (size_t k = 0; k < sizeof choices / sizeof choices[0]; k++)
        if (strcmp(choices[k].path, path) == 0)
            return choices[k].names;
    return NULL;
}

/* Keys added after the first drive format: a description without them (and without "base")
 * takes the embedded default's value, so that older files keep loading. */
static const char *const optional_keys[] = {
    "vehicle.coach_mass_factor",
    "control.decoupling",
    "control.fw_margin",
    "control.fw_slip_allow",
    "antislip.speed_source",
    "antislip.a_ref",
    NULL,
};

static int is_optional(const char *path)
{
    for (int k = 0; optional_keys[k]; k++)
        if (strcmp(optional_keys[k], path) == 0)
            return 1;
    return 0;
}

static const char *const errmsg[] = {
    "success",
    "drive file cannot be read or written",
    "malformed JSON in drive description",
    "required key missing from drive description",
    "unknown key in drive description",
    "wrong JSON type for a drive parameter",
    "drive parameter is not finite",
    "drive parameter out of physical range",
    "NULL argument",
    "out of memory",
};

const char *torsio_drive_strerror(int err)
{
    if (err < 0 || (size_t)err >= sizeof errmsg / sizeof errmsg[0])
        return "unknown drive error code";
    return errmsg[err];
}

void torsio_drive_default(torsio_drive *d)
{
    memset(d, 0, sizeof *d);
    snprintf(d->name, sizeof d->name, "%s", "Skoda 109E-class, new wheels");
    /* docs/model.md §8 */
    d->i = 4.1;
    d->J_R = 15.0;
    d->J_G = 1.7;
    d->c_G = 3.1e6;
    d->b_G = 50.0;
    d->c_Cr = 2.0e6;
    d->b_Cr = 700.0;
    d->J_HS = 15.0;
    d->c_Cl = 2.0e6;
    d->b_Cl = 700.0;
    d->J_Cl = 5.0;
    d->J_Wl = 150.0;
    d->J_Wr = 150.0;
    d->J_S = 2.7;
    d->c_S = 8.4e6;
    d->b_S = 300.0;
    d->r_w = 0.625;
    /* docs/model.md §2 */
    d->law = TORSIO_ADHESION_DEXP;
    d->dexp_dry = (torsio_dexp_set){0.446, 0.009, 0.296, 0.30, 0.036};
    d->dexp_wet = (torsio_dexp_set){0.249, 0.025, 0.073, 0.10, 0.097};
    d->polach_dry = (torsio_polach_set){1.00, 0.40, 0.55, 0.40, 0.60};
    d->polach_wet = (torsio_polach_set){0.30, 0.10, 0.30, 0.40, 0.20};
    /* Chosen so that the dry Polach curve peaks near the dexp fit's peak (mu 0.44 at s 0.036,
     * 10 m/s): stress gradient epsilon ~ 10 there. */
    d->eps_per_creep = 135.0;
    d->v_min = 1.0;
    d->Q0 = 107.9e3;
    d->q_rms = 0.05;
    d->q_fmax = 80.0;
    /* docs/model.md §3 */
    d->m_loco = 88e3;
    d->m_coaches = 400e3;
    d->n_ws = 4.0;
    /* Rotating mass of the coaches' wheelsets (about 2 t per 50 t coach: 4 wheelsets of
     * ~120 kg m^2 at r = 0.46 m); the locomotive's own chain is integrated in full. */
    d->coach_mass_factor = 1.04;
    d->res_a = 1.35e-3;
    d->res_b = 2.88e-6;
    d->res_c = 4.28e-6;
    /* docs/model.md §8 motor */
    d->p_p = 3.0;
    d->U_N = 2000.0;
    d->f_N = 92.0;
    d->R1 = 0.0224;
    d->R2 = 0.0190;
    d->L1s = 0.536e-3;
    d->L2s = 0.396e-3;
    d->Lh = 8.43e-3;
    /* Rated rotor flux: gives k = 11.6 N m/A, i.e. ~860 A of i1q at 10 kN m (docs/model.md §4). */
    d->psi2_ref = 2.7;
    d->M_max = 10e3;
    d->P_max = 1.6e6;
    /* docs/model.md §4 control */
    d->f_bw_i = 150.0;
    d->tau_speed = 0.010;
    d->speed_ff = 1;
    d->ideal_orient = 0;
    /* 3 kV DC catenary; phase limit 1732 V peak covers the rated 1633 V. */
    d->U_dc = 3000.0;
    d->demand_ramp = 20e3;
    d->decouple_measured = 0;
    /* 8 % of the voltage for the current loop's dynamics, the slip frequency and the stator
     * resistance drop that the steady-state voltage ellipse leaves out. */
    d->fw_margin = 0.95;
    /* A slip the protection has not yet acted on (trigger 1 m/s, reaction 0.2 s) takes the wheel
     * some 2 m/s above the train; without voltage for it the torque collapsed at the voltage
     * limit instead of the wheel slipping (the rotor flux cannot fall faster than T2). */
    d->fw_slip_allow = 2.0;
    /* docs/model.md §4 anti-slip, slow (default) setting */
    d->as_w_trigger = 1.0;
    d->as_a_trigger = 5.0;
    d->as_delay = 0.2;
    d->as_ramp_down = 50e3;
    d->as_w_release = 0.3;
    d->as_hold = 0.2;
    d->as_ramp_up = 5e3;
    d->as_speed_source = 0; /* TORSIO_AS_SRC_ROTOR_LAGGED */
    /* Above the train's largest acceleration at full effort (262 kN / 488 t = 0.54 m/s^2). */
    d->as_a_ref = 0.8;
}

void torsio_drive_default_worn(torsio_drive *d)
{
    torsio_drive_default(d);
    snprintf(d->name, sizeof d->name, "%s", "Skoda 109E-class, worn wheels");
    d->J_Wl = 95.0;
    d->J_Wr = 95.0;
    d->r_w = 0.585;
}

/* x clamped to [lo, hi] */
static double clamp_to(double x, double lo, double hi) { return x < lo ? lo : x > hi ? hi : x; }

void torsio_drive_at_wear(const torsio_drive *d, double x, torsio_drive *out)
{
    torsio_drive n, w;
    torsio_drive_default(&n);
    torsio_drive_default_worn(&w);
    double jn = 0.5 * (n.J_Wl + n.J_Wr), jw = 0.5 * (w.J_Wl + w.J_Wr);
    double jb = 0.5 * (d->J_Wl + d->J_Wr);
    /* ratios of the most worn wheels to d's, in (0, 1]: to the worn limit, but never more
     * than the embedded drive's own ratio (heavier wheels), never above 1 (lighter ones).
     * Scaling a worn drive by the ratios again gave wheels (J_W 60 kg m^2) past any wear
     * limit, where the model's wheelset mode merges with the hollow-shaft mode near 80 Hz. */
    double ej = clamp_to(jw / jb, jw / jn, 1.0), er = clamp_to(w.r_w / d->r_w, w.r_w / n.r_w, 1.0);
    x = clamp_to(x, 0.0, 1.0);
    double fj = 1.0 - x * (1.0 - ej), fr = 1.0 - x * (1.0 - er);
    if (out != d)
        *out = *d;
    out->J_Wl *= fj;
    out->J_Wr *= fj;
    out->r_w *= fr;
}

int torsio_drive_builtin(const char *name, torsio_drive *d)
{
    if (!name || !d)
        return -1;
    if (strcmp(name, "default") == 0)
        torsio_drive_default(d);
    else if (strcmp(name, "worn") == 0)
        torsio_drive_default_worn(d);
    else
        return -1;
    return 0;
}

static void setmsg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

static double *num_at(torsio_drive *d, const struct param *p)
{
    return (double *)(void *)((char *)d + p->off);
}

static const double *cnum_at(const torsio_drive *d, const struct param *p)
{
    return (const double *)(const void *)((const char *)d + p->off);
}

static int check_range(const struct param *p, double v, char *msg, size_t len)
{
    if (!isfinite(v)) {
        setmsg(msg, len, "%s: value is not finite", p->path);
        return TORSIO_DRIVE_ERR_NONFINITE;
    }
    int below = p->lo_open ? !(v > p->lo) : !(v >= p->lo);
    if (below || v > p->hi) {
        setmsg(msg, len, "%s = %g out of range %s%g, %g] (%s)", p->path, v, p->lo_open ? "(" : "[",
               p->lo, p->hi, p->what);
        return TORSIO_DRIVE_ERR_RANGE;
    }
    if (p->type == P_INT && v != floor(v)) {
        setmsg(msg, len, "%s = %g must be a whole number (%s)", p->path, v, p->what);
        return TORSIO_DRIVE_ERR_RANGE;
    }
    return TORSIO_DRIVE_OK;
}

int torsio_drive_validate(const torsio_drive *d, char *msg, size_t len)
{
    if (!d) {
        setmsg(msg, len, "drive is NULL");
        return TORSIO_DRIVE_ERR_ARG;
    }
    for (size_t k = 0; k < N_PARAMS; k++) {
        const struct param *p = &params[k];
        if (p->type == P_BOOL) {
            int v = *(const int *)(const void *)((const char *)d + p->off);
            if (v != 0 && v != 1) {
                setmsg(msg, len, "%s must be true or false", p->path);
                return TORSIO_DRIVE_ERR_RANGE;
            }
            continue;
        }
        if (p->type == P_CHOICE) {
            int v = *(const int *)(const void *)((const char *)d + p->off);
            if (v < (int)p->lo || v > (int)p->hi) {
                setmsg(msg, len, "%s must be %s", p->path, p->what);
                return TORSIO_DRIVE_ERR_RANGE;
            }
            continue;
        }
        if (p->type == P_LAW) {
            if (d->law != TORSIO_ADHESION_DEXP && d->law != TORSIO_ADHESION_POLACH) {
                setmsg(msg, len, "%s must be \"dexp\" or \"polach\"", p->path);
                return TORSIO_DRIVE_ERR_RANGE;
            }
            continue;
        }
        int rc = check_range(p, *cnum_at(d, p), msg, len);
        if (rc)
            return rc;
    }
    /* Relations between parameters. */
    const torsio_dexp_set *sets[2] = {&d->dexp_dry, &d->dexp_wet};
    const char *names[2] = {"dry", "wet"};
    for (int k = 0; k < 2; k++) {
        if (sets[k]->mu_RED >= sets[k]->mu_MAX) {
            setmsg(msg, len, "adhesion.%s.mu_RED = %g must be below mu_MAX = %g", names[k],
                   sets[k]->mu_RED, sets[k]->mu_MAX);
            return TORSIO_DRIVE_ERR_RANGE;
        }
    }
    if (d->as_w_release >= d->as_w_trigger) {
        setmsg(msg, len, "antislip.w_release = %g must be below antislip.w_trigger = %g",
               d->as_w_release, d->as_w_trigger);
        return TORSIO_DRIVE_ERR_RANGE;
    }
    /* The rated phase voltage must be reachable from the DC link (space-vector limit). */
    if (d->U_dc / sqrt(3.0) < 0.5 * d->U_N * sqrt(2.0 / 3.0)) {
        setmsg(msg, len, "control.U_dc = %g V cannot reach half the rated voltage motor.U_N = %g V",
               d->U_dc, d->U_N);
        return TORSIO_DRIVE_ERR_RANGE;
    }
    return TORSIO_DRIVE_OK;
}

double torsio_shaft_stiffness(size_t n, const double *d, const double *l, const double *G)
{
    if (n == 0 || !d || !l || !G)
        return -1.0;
    double compliance = 0.0;
    for (size_t k = 0; k < n; k++) {
        if (!(d[k] > 0.0) || !(l[k] > 0.0) || !(G[k] > 0.0) || !isfinite(d[k]) || !isfinite(l[k]) ||
            !isfinite(G[k]))
            return -1.0;
        double Jp = M_PI * pow(d[k], 4) / 32.0; /* polar moment, seed eq. 3 */
        compliance += l[k] / (G[k] * Jp);       /* seed eqs. 1-2 */
    }
    return 1.0 / compliance;
}

/* Find a dotted path's node in a JSON tree; NULL if any part is absent. */
static const cJSON *json_at(const cJSON *root, const char *path)
{
    char buf[128];
    snprintf(buf, sizeof buf, "%s", path);
    const cJSON *node = root;
    char *save = NULL;
    for (char *tok = strtok_r(buf, ".", &save); tok; tok = strtok_r(NULL, ".", &save)) {
        if (!cJSON_IsObject(node))
            return NULL;
        node = cJSON_GetObjectItemCaseSensitive(node, tok);
        if (!node)
            return NULL;
    }
    return node;
}

static int parse_stiffness(const cJSON *node, const char *path, double *out, char *msg, size_t len)
{
    const cJSON *seg = cJSON_GetObjectItemCaseSensitive(node, "segments");
    for (const cJSON *c = node->child; c; c = c->next) {
        if (strcmp(c->string, "segments") != 0) {
            setmsg(msg, len, "%s.%s: unknown key (a stiffness object holds only \"segments\")",
                   path, c->string);
            return TORSIO_DRIVE_ERR_UNKNOWN;
        }
    }
    if (!cJSON_IsArray(seg) || cJSON_GetArraySize(seg) == 0) {
        setmsg(msg, len, "%s.segments must be a non-empty array of {d, l, G}", path);
        return seg ? TORSIO_DRIVE_ERR_TYPE : TORSIO_DRIVE_ERR_MISSING;
    }
    double compliance = 0.0;
    int k = 0;
    for (const cJSON *s = seg->child; s; s = s->next, k++) {
        if (!cJSON_IsObject(s)) {
            setmsg(msg, len, "%s.segments[%d] must be an object {d, l, G}", path, k);
            return TORSIO_DRIVE_ERR_TYPE;
        }
        static const char *const keys[3] = {"d", "l", "G"};
        double v[3];
        for (int j = 0; j < 3; j++) {
            const cJSON *x = cJSON_GetObjectItemCaseSensitive(s, keys[j]);
            if (!x) {
                setmsg(msg, len, "%s.segments[%d].%s missing", path, k, keys[j]);
                return TORSIO_DRIVE_ERR_MISSING;
            }
            if (!cJSON_IsNumber(x)) {
                setmsg(msg, len, "%s.segments[%d].%s must be a number", path, k, keys[j]);
                return TORSIO_DRIVE_ERR_TYPE;
            }
            v[j] = x->valuedouble;
            if (!isfinite(v[j])) {
                setmsg(msg, len, "%s.segments[%d].%s is not finite", path, k, keys[j]);
                return TORSIO_DRIVE_ERR_NONFINITE;
            }
            if (!(v[j] > 0.0)) {
                setmsg(msg, len, "%s.segments[%d].%s = %g must be positive", path, k, keys[j],
                       v[j]);
                return TORSIO_DRIVE_ERR_RANGE;
            }
        }
        for (const cJSON *c = s->child; c; c = c->next) {
            if (strcmp(c->string, "d") && strcmp(c->string, "l") && strcmp(c->string, "G")) {
                setmsg(msg, len, "%s.segments[%d].%s: unknown key", path, k, c->string);
                return TORSIO_DRIVE_ERR_UNKNOWN;
            }
        }
        compliance += v[1] / (v[2] * M_PI * pow(v[0], 4) / 32.0);
    }
    *out = 1.0 / compliance;
    return TORSIO_DRIVE_OK;
}

static const struct param *find_param(const char *path)
{
    for (size_t k = 0; k < N_PARAMS; k++)
        if (strcmp(params[k].path, path) == 0)
            return &params[k];
    return NULL;
}

/* Is path the prefix of some parameter's path (a section)? */
static int is_section(const char *path)
{
    size_t n = strlen(path);
    for (size_t k = 0; k < N_PARAMS; k++)
        if (strncmp(params[k].path, path, n) == 0 && params[k].path[n] == '.')
            return 1;
    return 0;
}

/* Reject any key the table does not know; sections recurse. */
static int check_unknown(const cJSON *obj, const char *prefix, char *msg, size_t len)
{
    for (const cJSON *c = obj->child; c; c = c->next) {
        char path[128];
        if (prefix[0])
            snprintf(path, sizeof path, "%s.%s", prefix, c->string);
        else
            snprintf(path, sizeof path, "%s", c->string);
        if (!prefix[0] && (strcmp(c->string, "name") == 0 || strcmp(c->string, "base") == 0))
            continue;
        const struct param *p = find_param(path);
        if (p)
            continue; /* leaf; its type is checked when read */
        if (is_section(path)) {
            if (!cJSON_IsObject(c)) {
                setmsg(msg, len, "%s must be an object", path);
                return TORSIO_DRIVE_ERR_TYPE;
            }
            int rc = check_unknown(c, path, msg, len);
            if (rc)
                return rc;
            continue;
        }
        /* A parameter name in the wrong section: say where it belongs. */
        for (size_t k = 0; k < N_PARAMS; k++) {
            const char *leaf = strrchr(params[k].path, '.');
            if (leaf && strcmp(leaf + 1, c->string) == 0) {
                setmsg(msg, len, "%s: unknown key (did you mean %s?)", path, params[k].path);
                return TORSIO_DRIVE_ERR_UNKNOWN;
            }
        }
        setmsg(msg, len, "%s: unknown key", path);
        return TORSIO_DRIVE_ERR_UNKNOWN;
    }
    return TORSIO_DRIVE_OK;
}

int torsio_drive_from_json(const char *text, torsio_drive *out, char *msg, size_t len)
{
    if (!text || !out) {
        setmsg(msg, len, "NULL argument");
        return TORSIO_DRIVE_ERR_ARG;
    }
    char jm[400];
    cJSON *root = torsio_json_strict_parse(text, strlen(text), jm, sizeof jm);
    if (!root) {
        setmsg(msg, len, "%s", jm);
        return TORSIO_DRIVE_ERR_JSON;
    }
    int rc = TORSIO_DRIVE_OK;
    torsio_drive d;
    int have_base = 0;
    if (!cJSON_IsObject(root)) {
        setmsg(msg, len, "drive description must be a JSON object");
        rc = TORSIO_DRIVE_ERR_TYPE;
        goto cleanup;
    }
    const cJSON *base = cJSON_GetObjectItemCaseSensitive(root, "base");
    if (base) {
        if (!cJSON_IsString(base) || torsio_drive_builtin(base->valuestring, &d) != 0) {
            setmsg(msg, len, "base must be \"default\" or \"worn\"");
            rc = TORSIO_DRIVE_ERR_RANGE;
            goto cleanup;
        }
        have_base = 1;
    } else {
        torsio_drive_default(&d); /* only for fields outside the table; every key is required */
        d.name[0] = '\0';
    }
    const cJSON *name = cJSON_GetObjectItemCaseSensitive(root, "name");
    if (name) {
        if (!cJSON_IsString(name)) {
            setmsg(msg, len, "name must be a string");
            rc = TORSIO_DRIVE_ERR_TYPE;
            goto cleanup;
        }
        snprintf(d.name, sizeof d.name, "%s", name->valuestring);
    }
    rc = check_unknown(root, "", msg, len);
    if (rc)
        goto cleanup;
    for (size_t k = 0; k < N_PARAMS; k++) {
        const struct param *p = &params[k];
        const cJSON *node = json_at(root, p->path);
        if (!node) {
            if (have_base || is_optional(p->path))
                continue;
            setmsg(msg, len, "%s: missing (%s)", p->path, p->what);
            rc = TORSIO_DRIVE_ERR_MISSING;
            goto cleanup;
        }
        switch (p->type) {
        case P_BOOL:
            if (!cJSON_IsBool(node)) {
                setmsg(msg, len, "%s must be true or false", p->path);
                rc = TORSIO_DRIVE_ERR_TYPE;
                goto cleanup;
            }
            *(int *)(void *)((char *)&d + p->off) = cJSON_IsTrue(node) ? 1 : 0;
            break;
        case P_LAW:
            if (!cJSON_IsString(node)) {
                setmsg(msg, len, "%s must be a string, \"dexp\" or \"polach\"", p->path);
                rc = TORSIO_DRIVE_ERR_TYPE;
                goto cleanup;
            }
            if (strcmp(node->valuestring, "dexp") == 0)
                d.law = TORSIO_ADHESION_DEXP;
            else if (strcmp(node->valuestring, "polach") == 0)
                d.law = TORSIO_ADHESION_POLACH;
            else {
                setmsg(msg, len, "%s = \"%s\": must be \"dexp\" or \"polach\"", p->path,
                       node->valuestring);
                rc = TORSIO_DRIVE_ERR_RANGE;
                goto cleanup;
            }
            break;
        case P_CHOICE: {
            const char *const *names = choice_names(p->path);
            int found = -1;
            if (cJSON_IsString(node))
                for (int j = 0; names && names[j]; j++)
                    if (strcmp(names[j], node->valuestring) == 0)
                        found = j;
            if (found < 0) {
                setmsg(msg, len, "%s must be %s", p->path, p->what);
                rc = cJSON_IsString(node) ? TORSIO_DRIVE_ERR_RANGE : TORSIO_DRIVE_ERR_TYPE;
                goto cleanup;
            }
            *(int *)(void *)((char *)&d + p->off) = found;
            break;
        }
        case P_STIFF:
            if (cJSON_IsObject(node)) {
                rc = parse_stiffness(node, p->path, num_at(&d, p), msg, len);
                if (rc)
                    goto cleanup;
                break;
            }
            /* fall through */
        case P_NUM:
        case P_INT:
            if (!cJSON_IsNumber(node)) {
                setmsg(msg, len, "%s must be a number (%s)", p->path, p->what);
                rc = TORSIO_DRIVE_ERR_TYPE;
                goto cleanup;
            }
            *num_at(&d, p) = node->valuedouble;
            break;
        }
    }
    rc = torsio_drive_validate(&d, msg, len);
    if (rc == TORSIO_DRIVE_OK)
        *out = d;
cleanup:
    cJSON_Delete(root);
    return rc;
}

int torsio_drive_load(const char *path, torsio_drive *d, char *msg, size_t len)
{
    if (!path || !d) {
        setmsg(msg, len, "NULL argument");
        return TORSIO_DRIVE_ERR_ARG;
    }
    if (torsio_drive_builtin(path, d) == 0)
        return TORSIO_DRIVE_OK;
    size_t n = 0;
    char *buf = torsio_json_strict_read_file(path, (size_t)64 << 20, &n, msg, len);
    if (!buf)
        return TORSIO_DRIVE_ERR_IO;
    int rc = TORSIO_DRIVE_OK;
    if (strlen(buf) != n) { /* the strict parser names the NUL byte's place */
        char jm[400];
        torsio_json_strict_parse(buf, n, jm, sizeof jm);
        setmsg(msg, len, "%s: %s", path, jm);
        free(buf);
        return TORSIO_DRIVE_ERR_JSON;
    }
    rc = torsio_drive_from_json(buf, d, msg, len);
    if (rc && msg && len) {
        char tmp[512];
        snprintf(tmp, sizeof tmp, "%s", msg);
        setmsg(msg, len, "%s: %s", path, tmp);
    }
    if (rc == TORSIO_DRIVE_ERR_NOMEM)
        setmsg(msg, len, "%s: out of memory", path);
    free(buf);
    return rc;
}

/* Object for a dotted section path, created as needed. */
static cJSON *section(cJSON *root, const char *path, const char **leaf)
{
    char buf[128];
    snprintf(buf, sizeof buf, "%s", path);
    cJSON *node = root;
    char *p = buf, *dot;
    while ((dot = strchr(p, '.')) != NULL) {
        *dot = '\0';
        cJSON *next = cJSON_GetObjectItemCaseSensitive(node, p);
        if (!next) {
            next = cJSON_AddObjectToObject(node, p);
            if (!next)
                return NULL;
        }
        node = next;
        p = dot + 1;
    }
    *leaf = path + (p - buf);
    return node;
}

char *torsio_drive_to_json(const torsio_drive *d)
{
    if (!d)
        return NULL;
    cJSON *root = cJSON_CreateObject();
    if (!root)
        return NULL;
    char *out = NULL;
    if (!cJSON_AddStringToObject(root, "name", d->name))
        goto cleanup;
    for (size_t k = 0; k < N_PARAMS; k++) {
        const struct param *p = &params[k];
        const char *leaf = NULL;
        cJSON *sec = section(root, p->path, &leaf);
        if (!sec)
            goto cleanup;
        cJSON *item = NULL;
        switch (p->type) {
        case P_BOOL:
            item = cJSON_AddBoolToObject(sec, leaf,
                                         *(const int *)(const void *)((const char *)d + p->off));
            break;
        case P_LAW:
            item = cJSON_AddStringToObject(sec, leaf,
                                           d->law == TORSIO_ADHESION_POLACH ? "polach" : "dexp");
            break;
        case P_CHOICE:
            item = cJSON_AddStringToObject(
                sec, leaf,
                choice_names(p->path)[*(const int *)(const void *)((const char *)d + p->off)]);
            break;
        default: item = cJSON_AddNumberToObject(sec, leaf, *cnum_at(d, p)); break;
        }
        if (!item)
            goto cleanup;
    }
    out = cJSON_Print(root);
cleanup:
    cJSON_Delete(root);
    return out;
}

double torsio_drive_sigma_L1(const torsio_drive *d)
{
    double L1 = d->Lh + d->L1s, L2 = d->Lh + d->L2s;
    return L1 - d->Lh * d->Lh / L2;
}

double torsio_drive_torque_const(const torsio_drive *d)
{
    return 1.5 * d->p_p * d->Lh / (d->Lh + d->L2s) * d->psi2_ref;
}

double torsio_drive_voltage_limit_hz(const torsio_drive *d, double i1d, double i1q)
{
    if (!d || !isfinite(i1d) || !isfinite(i1q))
        return NAN;
    double L1 = d->Lh + d->L1s, sl = torsio_drive_sigma_L1(d), R = d->R1;
    double um = d->U_dc / sqrt(3.0);
    /* |u|^2 = (R i1d - w sl i1q)^2 + (R i1q + w L1 i1d)^2 = a w^2 + b w + c */
    double a = sl * sl * i1q * i1q + L1 * L1 * i1d * i1d;
    double b = 2.0 * R * i1d * i1q * (L1 - sl);
    double c = R * R * (i1d * i1d + i1q * i1q) - um * um;
    if (c >= 0.0)
        return 0.0;
    if (!(a > 0.0))
        return HUGE_VAL;
    double w = (-b + sqrt(b * b - 4.0 * a * c)) / (2.0 * a);
    return w / (2.0 * M_PI);
}

double torsio_drive_id_rated(const torsio_drive *d)
{
    return d && d->Lh > 0.0 ? d->psi2_ref / d->Lh : NAN;
}

double torsio_drive_J_left(const torsio_drive *d) { return d->J_Wl + d->J_Cl + 0.5 * d->J_S; }

double torsio_drive_J_right(const torsio_drive *d) { return d->J_Wr + 0.5 * d->J_S; }

/* ---- field weakening (the law of sim/model.c sim_fw_refs; docs/model.md §4.3) -------------- */

struct fw_consts {
    double L1, sL1, K, id0, U, w_allow, T2;
};

static void fw_consts(const torsio_drive *d, struct fw_consts *c)
{
    double L2 = d->Lh + d->L2s;
    c->L1 = d->Lh + d->L1s;
    c->sL1 = torsio_drive_sigma_L1(d);
    c->K = 1.5 * d->p_p * d->Lh * d->Lh / L2;
    c->id0 = d->psi2_ref / d->Lh;
    c->U = d->fw_margin * d->U_dc / sqrt(3.0);
    c->w_allow = d->fw_slip_allow * d->i / d->r_w;
    c->T2 = L2 / d->R2;
}

/* Flux the voltage allows at rotor speed w [rad/s], U_fw / w_e [Wb]. */
static double fw_flux(const torsio_drive *d, const struct fw_consts *c, double w)
{
    double we = d->p_p * (fabs(w) + c->w_allow);
    return we > 1e-6 ? c->U / we : HUGE_VAL;
}

int torsio_drive_fw_refs(const torsio_drive *d, double w_rotor, double M, double *i1d, double *i1q,
                         double *M_out)
{
    if (!d || !isfinite(w_rotor) || !isfinite(M))
        return -1;
    struct fw_consts c;
    fw_consts(d, &c);
    double Ua = fw_flux(d, &c, w_rotor), Mabs = fabs(M);
    double x = c.id0 * c.id0, iq0 = Mabs / (c.K * c.id0), Mo = M;
    int regime = TORSIO_FW_RATED;
    if (c.L1 * c.L1 * x + c.sL1 * c.sL1 * iq0 * iq0 > Ua * Ua) {
        double b = Ua * Ua, cc = c.sL1 * Mabs / c.K;
        double disc = b * b - 4.0 * c.L1 * c.L1 * cc * cc;
        if (disc >= 0.0) {
            x = (b + sqrt(disc)) / (2.0 * c.L1 * c.L1);
            regime = TORSIO_FW_WEAKENED;
        } else {
            x = b / (2.0 * c.L1 * c.L1);
            double Mv = c.K * sqrt(x) * Ua / (sqrt(2.0) * c.sL1);
            Mo = M > 0.0 ? Mv : -Mv;
            regime = TORSIO_FW_MAX_TORQUE;
        }
    }
    double id = sqrt(x);
    if (i1d)
        *i1d = id;
    if (i1q)
        *i1q = Mo / (c.K * id);
    if (M_out)
        *M_out = Mo;
    return regime;
}

double torsio_drive_fw_id_at_f1(const torsio_drive *d, double f1_hz, double i1q, double *w_rotor)
{
    if (w_rotor)
        *w_rotor = NAN;
    if (!d || !isfinite(f1_hz) || !isfinite(i1q))
        return NAN;
    struct fw_consts c;
    fw_consts(d, &c);
    /* Fixed point in i1d: the slip frequency i1q / (T2 i1d) is a few per cent of w1, so each
     * step shrinks the error by that much. */
    double id = c.id0, w = 0.0;
    for (int it = 0; it < 60; it++) {
        w = (2.0 * M_PI * f1_hz - i1q / (c.T2 * id)) / d->p_p;
        double Ua = fw_flux(d, &c, w), q = c.sL1 * i1q;
        double idn;
        if (c.L1 * c.L1 * c.id0 * c.id0 + q * q <= Ua * Ua)
            idn = c.id0;
        else if (q * q <= 0.5 * Ua * Ua)
            idn = sqrt(Ua * Ua - q * q) / c.L1;
        else
            idn = Ua / (sqrt(2.0) * c.L1);
        double dlt = fabs(idn - id);
        id = idn;
        if (dlt < 1e-9 * c.id0)
            break;
    }
    if (w_rotor)
        *w_rotor = (2.0 * M_PI * f1_hz - i1q / (c.T2 * id)) / d->p_p;
    return id;
}

double torsio_drive_fw_onset_hz(const torsio_drive *d, double i1q)
{
    if (!d || !isfinite(i1q))
        return NAN;
    struct fw_consts c;
    fw_consts(d, &c);
    double we = c.U / hypot(c.L1 * c.id0, c.sL1 * i1q); /* w_e where the rated flux meets it */
    double w = we / d->p_p - c.w_allow;
    if (w < 0.0)
        w = 0.0;
    return (d->p_p * w + i1q / (c.T2 * c.id0)) / (2.0 * M_PI);
}

double torsio_drive_fw_max_torque(const torsio_drive *d, double w_rotor)
{
    if (!d || !isfinite(w_rotor))
        return NAN;
    struct fw_consts c;
    fw_consts(d, &c);
    double Ua = fw_flux(d, &c, w_rotor);
    return isfinite(Ua) ? c.K * Ua * Ua / (2.0 * c.L1 * c.sL1) : HUGE_VAL;
}

double torsio_drive_torque_avail(const torsio_drive *d, double w_rotor)
{
    if (!d || !isfinite(w_rotor))
        return NAN;
    double M = d->M_max, aw = fabs(w_rotor);
    if (aw > 0.0 && d->P_max / aw < M)
        M = d->P_max / aw;
    double Mo;
    torsio_drive_fw_refs(d, w_rotor, M, NULL, NULL, &Mo);
    return Mo;
}

double torsio_drive_top_speed(const torsio_drive *d)
{
    if (!d)
        return NAN;
    const double g = 9.80665, mass = d->m_loco + d->m_coaches;
    /* surplus force (tractive - resistance) [N]; falls with v above the low-speed range */
    double lo = 0.0, hi = 200.0;
#define SURPLUS(v)                                                                                 \
    (d->n_ws * torsio_drive_torque_avail(d, (v)*d->i / d->r_w) * d->i / d->r_w -                   \
     mass * g * (d->res_a + d->res_b * (v) + d->res_c * (v) * (v)))
    if (SURPLUS(hi) > 0.0)
        return HUGE_VAL;
    if (!(SURPLUS(lo) > 0.0))
        return 0.0;
    for (int it = 0; it < 80; it++) {
        double mid = 0.5 * (lo + hi);
        if (SURPLUS(mid) > 0.0)
            lo = mid;
        else
            hi = mid;
    }
#undef SURPLUS
    return 0.5 * (lo + hi);
}
