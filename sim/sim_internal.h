/* Internal interfaces of the simulator: the state vector, the model (parameters resolved from a
 * drive and a scenario, plus the event-driven state of the anti-slip supervisor), its right-hand
 * side, the seeded random generator and the offline post-processing. Not installed. */
#ifndef TORSIO_SIM_INTERNAL_H
#define TORSIO_SIM_INTERNAL_H

#include "torsio/sim.h"

#include <stddef.h>
#include <stdint.h>

/* Wheel-load tables: knots per chunk, chunks kept, anti-causal margin [knots] (model.c). */
enum { QG_CHUNK = 1024, QG_SLOTS = 3, QG_MARGIN = 128 };

/* State vector. Twists rather than absolute angles keep every state O(1) in its own unit over
 * any run length; the electrical states are in the controller's (estimated rotor-flux) frame, in
 * which they are slowly varying, so the solver does not have to follow the stator frequency. */
enum sim_state {
    X_TG,   /* gear twist phi_R - phi_G [rad] */
    X_TCR,  /* right clutch twist phi_G / i - phi_HS [rad] */
    X_TCL,  /* left clutch twist phi_HS - phi_Wl [rad] */
    X_TS,   /* axle twist phi_Wl - phi_Wr [rad] */
    X_WR,   /* rotor speed [rad/s] */
    X_WG,   /* gear stage, motor side [rad/s] */
    X_WHS,  /* hollow shaft [rad/s] */
    X_WL,   /* left wheel [rad/s] */
    X_WRW,  /* right wheel [rad/s] */
    X_V,    /* vehicle speed [m/s] */
    X_P1D,  /* stator flux, controller frame, d [Wb] */
    X_P1Q,  /* q [Wb] */
    X_P2D,  /* rotor flux d [Wb] */
    X_P2Q,  /* rotor flux q [Wb] */
    X_ID,   /* PI integrator, d [V] */
    X_IQ,   /* PI integrator, q [V] */
    X_PH,   /* observer rotor-flux magnitude [Wb] */
    X_WM,   /* measured (lagging) rotor speed [rad/s] */
    X_X,    /* distance [m]: integrated only for distance-based Level schedules, the slowest-axle
               reference or the energy balance */
    X_VREF, /* anti-slip reference speed of the slowest-axle variant [m/s] (integrated with it) */
    X_EM,   /* motor work [J] */
    X_ED,   /* damper dissipation [J] */
    X_EA,   /* work through the contacts [J] */
    NX
};

typedef struct sim_model {
    torsio_drive d;
    torsio_scenario sc;
    int nx; /* states integrated: NX with the energy balance, X_EM with the slowest-axle
               reference, X_VREF on a distance basis, else X_X */
    /* resolved options */
    int adhesion; /* TORSIO_SIM_ADH_DEXP/POLACH/NONE */
    int motor;
    int ideal, ff;
    int dec_meas;    /* 1: decoupling terms from the measured currents, 0: from the references */
    int as_src;      /* enum torsio_as_speed_source */
    double tau;      /* measured-speed lag [s] */
    double a_ref;    /* slowest-axle reference: acceleration limit [m/s^2] */
    double f_bw;     /* current-loop bandwidth [Hz] */
    double U_fw;     /* voltage the field weakening plans with (margin below u_max) [V] */
    double w_allow;  /* rotor-speed allowance it plans with (fw_slip_allow at the rotor) [rad/s] */
    double K_t;      /* torque per d and q current, (3/2) p_p Lh^2 / L2 [N m/A^2] */
    double id_rated; /* rated magnetising current psi2_ref / Lh [A] */
    /* derived constants */
    double JL, JRw;                /* wheel inertias incl. clutch and half axle [kg m^2] */
    double L1, L2, D, sL1, Rs, T2; /* motor inductances [H], det [H^2], transient R [ohm], T2 [s] */
    double kp, ki, kaw;            /* PI gains [V/A], [V/(A s)], anti-windup [1/s] */
    double u_max;                  /* phase voltage limit [V] */
    double mass;                   /* train mass [kg] */
    double mass_eq;                /* equivalent (inertial) mass, coaches' rotating mass in [kg] */
    double F_grade;                /* m g sin(grade) [N] */
    double M0, M_target, ramp, t_ramp_end; /* demand [N m], [N m/s], [s] */
    /* anti-slip parameters */
    int as_on;
    double as_wt, as_at, as_delay, as_rd, as_wr, as_hold, as_ru;
    /* anti-slip supervisor state (changes only at events) */
    int as_state;
    int as_limited; /* 1: the limit m0 + slope (t - t0), floored at 0, applies */
    double as_m0, as_slope, as_t0;
    double as_timer; /* time of the next supervisor event [s], or HUGE_VAL */
    /* wheel-load variation: B-spline tables made chunk by chunk (model.c; NULL: none) */
    struct sim_qgen *qg;
    /* distance-basis Level events */
    double x_next; /* next distance [m] where a schedule changes slope, or HUGE_VAL */
} sim_model;

/* Everything derived from a state, for the right-hand side and for the outputs. */
typedef struct sim_aux {
    double M_G, M_Cr, M_Cl, M_S, M_M, M_ref, M_dem;
    double w[2], s[2], mu[2], dmu[2], L[2], q[2], T[2];
    double i1d, i1q;           /* controller frame [A] */
    double i1d_true, i1q_true; /* true rotor-flux frame [A] */
    double i1d_ref, i1q_ref;   /* [A] */
    double omega_k;            /* frame (stator) angular frequency [rad/s] */
    double w_meas;             /* measured rotor speed [rad/s] */
    double slip_meas;          /* anti-slip's measured slip velocity [m/s] */
    double acc_meas;           /* its measured wheel acceleration above the vehicle's [m/s^2] */
} sim_aux;

/* Fill ydot (may be NULL) and aux (may be NULL). Returns 0, or 1 if anything is not finite. */
int sim_eval(const sim_model *m, double t, const double *y, double *ydot, sim_aux *aux);

/* Level of wheel w at time t and distance x. */
double sim_level(const sim_model *m, int w, double t, double x);

/* Anti-slip torque limit at t [N m] (HUGE_VAL when not limiting). */
double sim_as_limit(const sim_model *m, double t);

/* Resolve a model from a drive and a scenario (allocates the wheel-load tables). */
int sim_model_init(sim_model *m, const torsio_drive *d, const torsio_scenario *sc, char *msg,
                   size_t msg_len);
void sim_model_free(sim_model *m);

/* Consistent initial state at the start speed and torque (steady acceleration). */
int sim_initial_state(const sim_model *m, double *y, char *msg, size_t msg_len);

/* Field weakening and voltage limit (docs/model.md, "Field weakening"): the rotor-flux reference
 * [Wb] and the current references [A] for torque command M [N m] at measured rotor speed wm
 * [rad/s]; *M_out [N m] is the torque the references produce (M, or less where the voltage
 * ellipse cannot give it). */
void sim_fw_refs(const sim_model *m, double wm, double M, double *psi, double *id, double *iq,
                 double *M_out);

/* Wheel speed the anti-slip protection measures, as a slip velocity against its reference
 * [m/s], from the state. */
double sim_as_slip(const sim_model *m, const double *y);

/* Kinetic + strain energy of the chain [J]. */
double sim_stored_energy(const sim_model *m, const double *y);

/* xoshiro256** seeded through splitmix64: deterministic on every platform. */
typedef struct sim_rng {
    uint64_t s[4];
    int have_spare;
    double spare;
} sim_rng;
void sim_rng_seed(sim_rng *r, uint64_t seed, uint64_t stream);
double sim_rng_uniform(sim_rng *r); /* [0, 1) */
double sim_rng_gauss(sim_rng *r);   /* N(0, 1) */

/* Band-limited Gaussian noise drawn in order (model.c): sample k is g sum_i h_i G(k - H + i), G
 * the white noise of fixed blocks seeded by (seed, stream, block), so it depends only on (seed,
 * stream, k): a longer record starts with the samples of a shorter one. */
enum { NOISE_H = 64 };
typedef struct noise_stream {
    uint64_t seed, stream;
    double h[2 * NOISE_H + 1], g; /* windowed-sinc taps, gain */
    sim_rng r;
    int64_t cur;  /* white-noise block r is in */
    int64_t next; /* next sample */
    size_t nw;    /* white noise held in w */
    double w[QG_CHUNK + QG_MARGIN + 2 * NOISE_H];
} noise_stream;

/* The wheel-load tables (model.c): B-spline coefficients of both wheels, QG_CHUNK knots per
 * chunk, the last QG_SLOTS chunks kept; the causal recursion's values from the knot before the
 * next chunk on. */
typedef struct sim_qgen {
    double rate; /* [Hz] */
    size_t nq;   /* knots of the whole table */
    double cc, cs;
    noise_stream ns[2];
    int64_t made; /* last chunk made (-1: none) */
    long restarts;
    double coef[2][QG_SLOTS][QG_CHUNK];
    double cz[2][QG_CHUNK + QG_MARGIN + 2];
    size_t c_k0, c_n;
    double raw[2][QG_CHUNK + QG_MARGIN];
    double anti[QG_CHUNK + QG_MARGIN];
} sim_qgen;

/* One OpenBLAS thread and its idle worker pool shut down, once per process, unless the user set
 * OPENBLAS_NUM_THREADS (post.c): called at the start of every run. */
void sim_blas_one_thread(void);

/* FFTW planner calls are not thread-safe; every plan in sim/ is made under this lock. */
void sim_fftw_lock(void);
void sim_fftw_unlock(void);

/* FFTW_ESTIMATE plans cached by kind and size (planning was ~4 % of a run), for execution with
 * fftw_execute_dft_r2c / _c2r / fftw_execute_dft on arrays from fftw_malloc or 64-byte aligned
 * workspace (the alignment rule of FFTW's new-array execute). in/out are the arrays the plan is
 * made with when not yet cached. Returns an fftw_plan (as void *), NULL on failure. */
enum { SIM_PLAN_R2C = 1, SIM_PLAN_C2R = 2, SIM_PLAN_C2C_BACKWARD = 3 };
void *sim_cached_plan(int kind, size_t n, void *in, void *out);

/* Page-aligned memory for the channels: new mappings are prefaulted, released ones are kept
 * for reuse by later runs of the same size, so the memory is NOT zeroed: every element is written
 * before it is read. Released with sim_unmap (same bytes). */
void *sim_map(size_t bytes);
/* 1 if the scenario writes any phase-current channel (then all three are computed). */
int sim_want_phases(const torsio_scenario *sc);
/* Channels a run computes: TORSIO_CH_COUNT with the phase currents, else the default set. */
int sim_channels_computed(const torsio_scenario *sc);
void sim_unmap(void *p, size_t bytes);

/* Post-processing in blocks (post.c). The integration fills the current block's channel arrays
 * (sim_post_cur, sim_post_block_frames frames each; i1q/i1d noise free, the sensor and truth
 * channels unset) and pushes it; every block comes out once, complete, in order, through the
 * sink, one block after it was pushed (the torsion envelope's look-ahead); sim_post_finish
 * flushes the last and fills the result's labels, truth, sensors and anti-slip minimum torque.
 * detect_first points at the integration's first protection detection time (NaN until then). */
typedef int (*sim_sink_fn)(void *ud, int64_t k0, int64_t n, float *const *ch, char *msg,
                           size_t len);
typedef struct sim_post sim_post;
sim_post *sim_post_new(const sim_model *m, torsio_sim_result *r, const double *detect_first,
                       sim_sink_fn sink, void *ud, char *msg, size_t len);
int64_t sim_post_block_frames(const sim_post *p);
float *const *sim_post_cur(sim_post *p);
int sim_post_push(sim_post *p, int64_t n, char *msg, size_t len); /* n <= block; < only last */
int sim_post_finish(sim_post *p, char *msg, size_t len);
void sim_post_free(sim_post *p);

/* A run through the block post-processing into sink (torsio_sim_run: sink NULL, the channels
 * kept in the result; torsio_sim_run_write: the trace writer, no channels kept). */
int sim_run_core(const torsio_drive *d, const torsio_scenario *sc, int keep_data, sim_sink_fn sink,
                 void *ud, torsio_sim_result **out, char *msg, size_t len);

void sim_msg(char *msg, size_t len, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

#endif
