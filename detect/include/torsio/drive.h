/* torsio drive description: every parameter of the drive chain, adhesion, vehicle, motor, control
 * and anti-slip protection of docs/model.md (drive chain, adhesion, vehicle, motor and control, default drive), in SI units, with JSON load and
 * save (cJSON) under the parameter names of docs/model.md and validation that names the offending key.
 * Shared by the simulator (sim/) and the detector (detect/); this header has no dependency beyond
 * the C library. */
#ifndef TORSIO_DRIVE_H
#define TORSIO_DRIVE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define TORSIO_VERSION_MAJOR  0
#define TORSIO_VERSION_MINOR  1
#define TORSIO_VERSION_PATCH  0
#define TORSIO_VERSION_STRING "0.1.0"

/* Double-exponential slip characteristic (seed eq. 17), one adhesion condition. */
typedef struct torsio_dexp_set {
    double mu_MAX; /* asymptotic rising-branch coefficient [-] */
    double tau1;   /* creep constant of the rising branch [-] */
    double mu_RED; /* reduction past the peak [-] */
    double tau2;   /* creep constant of the falling branch [-] */
    double s0;     /* creep where the reduction starts [-] */
} torsio_dexp_set;

/* Polach (Wear 258, 2005) parameters, one adhesion condition. */
typedef struct torsio_polach_set {
    double k_A; /* reduction factor in the adhesion area [-] */
    double k_S; /* reduction factor in the slip area [-] */
    double mu0; /* friction coefficient at zero slip velocity [-] */
    double A;   /* ratio of limit friction at infinite slip velocity to mu0 [-] */
    double B;   /* exponential friction decrease rate [s/m] */
} torsio_polach_set;

typedef enum torsio_adhesion_law {
    TORSIO_ADHESION_DEXP = 0,  /* seed eq. 17 with Level interpolation */
    TORSIO_ADHESION_POLACH = 1 /* Polach 2005 with Level interpolation */
} torsio_adhesion_law;

/* What the anti-slip protection compares (drive antislip.speed_source). */
typedef enum torsio_as_speed_source {
    TORSIO_AS_SRC_ROTOR_LAGGED = 0, /* lagged measured rotor speed against the true vehicle speed
                                       (the behaviour of torsio 0.1) */
    TORSIO_AS_SRC_TRUE = 1,         /* true wheel speed (rotor speed without the lag) against the
                                       true vehicle speed: radar and a fast speed channel */
    TORSIO_AS_SRC_SLOWEST_AXLE = 2  /* lagged rotor speed against a reference that follows the
                                       slowest axle, its rise limited to as_a_ref */
} torsio_as_speed_source;

typedef struct torsio_drive {
    char name[64]; /* free text, for reports */

    /* §1 drive chain. Angles of the gear stage are motor side (phi_G), output phi_G / i. */
    double i;    /* gear ratio, motor speed over hollow-shaft speed, > 1 [-] */
    double J_R;  /* rotor + pinion inertia [kg m^2] */
    double J_G;  /* gear stage inertia, motor side [kg m^2] */
    double c_G;  /* gear stage stiffness, motor side [N m/rad] */
    double b_G;  /* gear stage damping [N m s/rad] */
    double c_Cr; /* right (motor-side) clutch stiffness [N m/rad] */
    double b_Cr; /* right clutch damping [N m s/rad] */
    double J_HS; /* hollow shaft + hubs [kg m^2] */
    double c_Cl; /* left (wheel-side) clutch stiffness [N m/rad] */
    double b_Cl; /* left clutch damping [N m s/rad] */
    double J_Cl; /* left clutch inertia, carried by the left wheel [kg m^2] */
    double J_Wl; /* left wheel [kg m^2] */
    double J_Wr; /* right wheel [kg m^2] */
    double J_S;  /* axle, half to each wheel [kg m^2] */
    double c_S;  /* axle torsional stiffness [N m/rad] */
    double b_S;  /* axle structural damping [N m s/rad] */
    double r_w;  /* wheel rolling radius [m] */

    /* §2 adhesion */
    torsio_adhesion_law law;
    torsio_dexp_set dexp_dry, dexp_wet;       /* Level 1 and Level 0 */
    torsio_polach_set polach_dry, polach_wet; /* Level 1 and Level 0 */
    double
        eps_per_creep; /* Polach: epsilon = eps_per_creep * s / mu, i.e. (2/3) C pi a^2 b / Q [-] */
    double v_min;      /* creep denominator floor [m/s] */
    double Q0;         /* static wheel load [N] */
    double q_rms;      /* relative wheel-load variation, rms [-] */
    double q_fmax;     /* its upper band edge [Hz] */

    /* §3 vehicle */
    double m_loco;            /* locomotive mass [kg] */
    double m_coaches;         /* trailing load [kg] */
    double n_ws;              /* driven wheelsets, copies of the simulated one [-] */
    double coach_mass_factor; /* equivalent-mass factor of the trailing load (its wheelsets'
                                 rotating mass): m_eq = m_loco + factor m_coaches [-] */
    double res_a;             /* running resistance, constant term [-] */
    double res_b;             /* linear term [s/m] */
    double res_c;             /* quadratic term [s^2/m^2] */

    /* §4 motor (per phase, star equivalent) */
    double p_p;      /* pole pairs [-] */
    double U_N;      /* rated line voltage, rms [V] */
    double f_N;      /* rated stator frequency [Hz] */
    double R1, R2;   /* stator, rotor resistance [ohm] */
    double L1s, L2s; /* stator, rotor leakage inductance [H] */
    double Lh;       /* magnetising inductance [H] */
    double psi2_ref; /* rotor-flux reference below base speed [Wb] */
    double M_max;    /* maximum motor torque [N m] */
    double P_max;    /* maximum motor power [W] */

    /* §4 control */
    double f_bw_i;    /* current-loop bandwidth [Hz] */
    double tau_speed; /* measured-speed lag, first order [s] */
    int speed_ff;     /* back-EMF feed-forward from the measured speed: 1 on, 0 off */
    int ideal_orient; /* 1: ideal field orientation; 0: current-model observer on measured speed */
    double U_dc;      /* DC-link voltage; phase voltage limit U_dc / sqrt(3) [V] */
    double demand_ramp;    /* traction demand ramp rate, motor side [N m/s] */
    int decouple_measured; /* cross-coupling compensation from the measured currents (1) or from
                              the current references (0, the behaviour of torsio 0.1) */
    double fw_margin;      /* fraction of the phase voltage limit the field weakening plans
                              with, the rest is the current loop's headroom [-] */
    double fw_slip_allow;  /* slip velocity the field weakening leaves voltage for: the flux is
                              planned for the rotor speed of a wheel slipping this fast [m/s] */

    /* §4 anti-slip protection (speed based) */
    double as_w_trigger; /* measured slip velocity that triggers [m/s] */
    double as_a_trigger; /* measured wheel acceleration above the vehicle's that triggers [m/s^2] */
    double as_delay;     /* reaction delay [s] */
    double as_ramp_down; /* torque ramp down, motor side [N m/s] */
    double as_w_release; /* slip velocity below which the ramp down ends [m/s] */
    double as_hold;      /* hold time before ramping up [s] */
    double as_ramp_up;   /* torque ramp up, motor side [N m/s] */
    int as_speed_source; /* enum torsio_as_speed_source */
    double as_a_ref;     /* slowest-axle reference: largest rise of the reference [m/s^2] */
} torsio_drive;

/* Error codes; 0 is success; codes are only ever appended. */
typedef enum torsio_drive_err {
    TORSIO_DRIVE_OK = 0,
    TORSIO_DRIVE_ERR_IO = 1,        /* file cannot be read or written */
    TORSIO_DRIVE_ERR_JSON = 2,      /* malformed JSON */
    TORSIO_DRIVE_ERR_MISSING = 3,   /* a required key is absent */
    TORSIO_DRIVE_ERR_UNKNOWN = 4,   /* a key that the description does not have */
    TORSIO_DRIVE_ERR_TYPE = 5,      /* a value of the wrong JSON type */
    TORSIO_DRIVE_ERR_NONFINITE = 6, /* NaN or infinite value */
    TORSIO_DRIVE_ERR_RANGE = 7,     /* value outside its physical range */
    TORSIO_DRIVE_ERR_ARG = 8,       /* NULL argument */
    TORSIO_DRIVE_ERR_NOMEM = 9      /* allocation failed */
} torsio_drive_err;

/* Message for a code; never NULL. */
const char *torsio_drive_strerror(int err);

/* The embedded drives: the Skoda 109E-class default of docs/model.md §8, and the same with worn
 * wheels (J_Wl = J_Wr = 95 kg m^2, r_w = 0.585 m). */
void torsio_drive_default(torsio_drive *d);
void torsio_drive_default_worn(torsio_drive *d);

/* The drive d with its wheels worn a fraction x in [0, 1] of the way to their wear limit (out may
 * be d). Wear only goes one way: x = 0 is d's wheels, x = 1 the embedded worn wheels (J_W 95
 * kg m^2, r_w 0.585 m) when d's wheels lie between the embedded new and worn ones; wheels heavier
 * than the embedded new ones (another locomotive class) wear by the embedded ratios (95/150,
 * 0.585/0.625); wheels already at or past the worn limit do not change. The detector's band
 * covers x in [0, 1] of the drive it is given; `torsio modes --sweep wear` sweeps the same. */
void torsio_drive_at_wear(const torsio_drive *d, double x, torsio_drive *out);

/* Look up an embedded drive by name ("default", "worn"); 0 on success, -1 if unknown. */
int torsio_drive_builtin(const char *name, torsio_drive *d);

/* Check every value against its physical range. Returns 0 or a code; on failure the offending
 * key (dotted JSON path) and reason go into msg (may be NULL) of msg_len bytes. */
int torsio_drive_validate(const torsio_drive *d, char *msg, size_t msg_len);

/* Parse a drive from JSON text (NUL terminated). Every key is required, unless the top-level
 * key "base" names an embedded drive ("default" or "worn"), whose values fill in what is absent.
 * Stiffnesses c_G, c_Cr, c_Cl, c_S may be numbers [N m/rad] or {"segments": [{"d": m, "l": m,
 * "G": Pa}, ...]} per docs/model.md eqs (1)-(3). The result is validated. On failure *d is untouched,
 * a code is returned and msg names the key. */
int torsio_drive_from_json(const char *text, torsio_drive *d, char *msg, size_t msg_len);

/* Read and parse a file; "default"/"worn" as path give the embedded drives. */
int torsio_drive_load(const char *path, torsio_drive *d, char *msg, size_t msg_len);

/* Serialise to JSON (all keys, stiffnesses as numbers). Returns a malloc'd string the caller
 * frees, or NULL on allocation failure. */
char *torsio_drive_to_json(const torsio_drive *d);

/* Axle torsional stiffness from segments in series (docs/model.md eqs 1-3): 1/k = sum l_i/(G_i J_p,i),
 * J_p = pi d^4/32. Returns the stiffness [N m/rad], or -1 if any value is not positive. */
double torsio_shaft_stiffness(size_t n, const double *d, const double *l, const double *G);

/* Derived motor quantities. */
double torsio_drive_sigma_L1(const torsio_drive *d);     /* L1 - Lh^2/L2 [H] */
double torsio_drive_torque_const(const torsio_drive *d); /* (3/2) p_p (Lh/L2) psi2_ref [N m/A] */

/* The stator frequency [Hz] at which the steady-state stator voltage of currents i1d, i1q [A] in
 * the rotor-flux frame (rotor flux Lh i1d: u_d = R1 i1d - w1 sigma L1 i1q, u_q = R1 i1q + w1 L1
 * i1d) reaches the inverter's phase limit U_dc / sqrt(3) (docs/model.md §4). Above it the current
 * loop cannot hold its reference: u is clipped and the loop is open. With i1d = psi2_ref / Lh and
 * i1q = 0 it is the top of the constant-flux range. NaN for non-finite input, 0 when even w1 = 0
 * exceeds the limit. */
double torsio_drive_voltage_limit_hz(const torsio_drive *d, double i1d, double i1q);

/* The rated magnetising current psi2_ref / Lh [A] (the i1d below field weakening). */
double torsio_drive_id_rated(const torsio_drive *d);

/* Field weakening (docs/model.md §4.3): the drive controller's steady current references, the law
 * of the simulator (sim/model.c sim_fw_refs) written out here so that detect/ needs no sim/. In the
 * rotor-flux frame the steady stator voltage is w_e (L1 i1d, sigma L1 i1q) (resistance and slip
 * frequency left to the margin), so the currents must lie inside the ellipse
 *   (L1 i1d)^2 + (sigma L1 i1q)^2 <= (U_fw / w_e)^2,
 *   U_fw = fw_margin U_dc / sqrt(3),   w_e = p_p (|w_rotor| + fw_slip_allow i / r_w).
 * i1d is the rated psi2_ref / Lh where that fits, else the ellipse's larger root for the torque
 * M = K i1d i1q (K = (3/2) p_p Lh^2 / L2), else (M above what the voltage allows) the ellipse's
 * maximum-torque point i1d = Ua / (sqrt 2 L1), i1q = Ua / (sqrt 2 sigma L1), Ua = U_fw / w_e. */
typedef enum torsio_fw_regime {
    TORSIO_FW_RATED = 0,     /* rated flux */
    TORSIO_FW_WEAKENED = 1,  /* on the ellipse, the torque held */
    TORSIO_FW_MAX_TORQUE = 2 /* the ellipse's maximum-torque point: less torque than asked */
} torsio_fw_regime;

/* References at mechanical rotor speed w_rotor [rad/s] (the controller's measured speed) and
 * torque M [N m]: i1d, i1q [A] and the torque they give (M, or less at the maximum-torque point).
 * Any output may be NULL. Returns the regime, or -1 for non-finite input. */
int torsio_drive_fw_refs(const torsio_drive *d, double w_rotor, double M, double *i1d, double *i1q,
                         double *M_out);

/* The same seen from the stator: the i1d [A] the law gives at stator frequency f1 [Hz] with q
 * current i1q [A] (what phase currents or a stator-frequency input and the mean i1q tell a
 * detector), solving p_p w_rotor = 2 pi f1 - i1q / (T2 i1d) (the slip frequency) with the law; an
 * i1q above the ellipse's maximum-torque point takes that point's i1d. w_rotor (may be NULL)
 * receives the rotor speed [rad/s]. NaN for non-finite input. */
double torsio_drive_fw_id_at_f1(const torsio_drive *d, double f1_hz, double i1q, double *w_rotor);

/* The stator frequency [Hz] at which field weakening starts for q current i1q [A] (the rated
 * flux meets the ellipse). NaN for non-finite input. */
double torsio_drive_fw_onset_hz(const torsio_drive *d, double i1q);

/* The ellipse's maximum torque [N m] at rotor speed w_rotor [rad/s], K Ua^2 / (2 L1 sigma L1)
 * (HUGE_VAL at standstill without slip allowance). NaN for non-finite input. */
double torsio_drive_fw_max_torque(const torsio_drive *d, double w_rotor);

/* The torque [N m] the drive gives at most at rotor speed w_rotor [rad/s]: min(M_max,
 * P_max / |w_rotor|, the ellipse's maximum torque). */
double torsio_drive_torque_avail(const torsio_drive *d, double w_rotor);

/* The vehicle's top speed [m/s] on level track: where the n_ws wheelsets' tractive force at the
 * torque the drive gives (torsio_drive_torque_avail) meets the running resistance of the train
 * (m_loco + m_coaches) g (a + b v + c v^2). HUGE_VAL if the resistance never catches up below
 * 200 m/s, NaN for a NULL drive. */
double torsio_drive_top_speed(const torsio_drive *d);

/* Equivalent inertias of the wheels (docs/model.md §1): left J_Wl + J_Cl + J_S/2, right J_Wr + J_S/2. */
double torsio_drive_J_left(const torsio_drive *d);
double torsio_drive_J_right(const torsio_drive *d);

/* Adhesion: friction coefficient at creep s [-] and Level L in [0,1], for slip velocity w [m/s]
 * (used by the Polach law's velocity dependence; w = s * max(|v|, v_min)). Odd in s. If dmu_ds is
 * not NULL it receives the partial derivative with respect to s at constant vehicle speed. */
double torsio_adhesion_mu(const torsio_drive *d, double level, double s, double v, double *dmu_ds);

/* Peak of mu(s) for s > 0 at Level L and speed v: creep at the peak and its value. */
void torsio_adhesion_peak(const torsio_drive *d, double level, double v, double *s_peak,
                          double *mu_peak);

/* Linearised contact damping of one wheel (docs/model.md §2): d = Q (dmu/ds) r_w^2 / max(|v|, v_min)
 * [N m s/rad]. */
double torsio_contact_damping(const torsio_drive *d, double level, double s, double v);

#ifdef __cplusplus
}
#endif
#endif
