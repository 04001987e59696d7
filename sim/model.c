/* The nonlinear drive-chain model of docs/model.md: hollow-shaft drive chain §1 (full, corrected
 * equations, twists as states), adhesion per wheel §2 (torsio_adhesion_mu with Level schedules,
 * wheel load Q0 (1 + q(t)) with independent band-limited q per wheel), vehicle §3, induction
 * motor §4 in flux form in the controller's rotating frame (seed eqs 19-21 transformed by the
 * frame angle; the outputs are the same as in the stator frame) with field-oriented control:
 * current-model flux observer on the measured speed or ideal orientation, PI current controllers
 * with decoupling and back-EMF feed-forward, voltage limit, field weakening, demand ramp with
 * torque and power limits, and the anti-slip torque limit whose state changes only at events
 * (run.c). Also: the consistent initial state, the seeded generator and band-limited noise.
 *
 * Modelling choices beyond docs/model.md, each justified where it is made:
 * - The drive controller is modelled in continuous time (PI integrators as states), not as a
 *   2-5 kHz sample-and-hold: at the 150 Hz current-loop bandwidth a zero-order hold of one
 *   period adds 0.1-0.25 ms of delay (2-5 degrees of phase at the 53 Hz mode), while a ReInit
 *   per control period would cost 40 000-100 000 solver restarts per 20 s run.
 * - The controller sees the currents without the ADC noise and the 6 f1 lines: those are
 *   properties of the recording (post.c); in the loop, 0.5 A of white noise through a 150 Hz
 *   loop is negligible, and a noisy right-hand side would stall the solver.
 * - The controller's measured speed is the true rotor speed behind the first-order lag of
 *   docs/model.md §4 (state X_WM); the encoder's count quantisation and noise are added to the
 *   recorded omega_R_meas only.
 * - The anti-slip protection compares the lagged rotor speed with the true v by default (a real
 *   drive takes v from unpowered axles or radar); antislip.speed_source selects the unlagged
 *   speed or a slowest-axle reference instead (sim_as_slip).
 * - The train's inertial mass is m_loco + coach_mass_factor m_coaches (the coaches' wheelsets);
 *   the inertias of the simulated wheelset's chain are integrated in the chain; the n_ws copies
 *   carry the same contact forces.
 * - Running resistance sign(v) is smoothed over 1 cm/s.
 * - PI gains by pole-zero cancellation on sigma L1 and R1 + (Lh/L2)^2 R2 (the resistance the
 *   stator current sees with the rotor flux held); field weakening on the steady-state voltage
 *   ellipse (sim_fw_refs) instead of the seed's psi2* ~ 1/omega above the base speed, which ran
 *   the inverter into its limit from 25 m/s; i1q* = M* / k with k from psi2* (docs/model.md §4). */
#include "sim_internal.h"

#include <fftw3.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define G_ACC 9.80665 /* standard gravity [m/s^2] */

void sim_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || !len)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

static pthread_mutex_t fftw_mutex = PTHREAD_MUTEX_INITIALIZER;
static pthread_once_t fftw_once = PTHREAD_ONCE_INIT;
/* Other components of the process (the detector) plan with FFTW too, without our lock: FFTW's own
 * switch makes every planner call in the process thread-safe. */
static void fftw_safe(void)
{
#ifdef TORSIO_HAVE_FFTW3_THREADS
    fftw_make_planner_thread_safe();
#endif
}
void sim_fftw_lock(void)
{
    pthread_once(&fftw_once, fftw_safe);
    pthread_mutex_lock(&fftw_mutex);
}
void sim_fftw_unlock(void) { pthread_mutex_unlock(&fftw_mutex); }

#define PLAN_CACHE 16
static struct {
    int kind;
    size_t n;
    fftw_plan p;
} plan_cache[PLAN_CACHE];
static int plan_next;

void *sim_cached_plan(int kind, size_t n, void *in, void *out)
{
    sim_fftw_lock();
    fftw_plan p = NULL;
    for (int k = 0; k < PLAN_CACHE && !p; k++)
        if (plan_cache[k].p && plan_cache[k].kind == kind && plan_cache[k].n == n)
            p = plan_cache[k].p;
    if (!p) {
        /* FFTW_ESTIMATE: the plan (and so every rounding) does not depend on timing
         * measurements, which keeps the output byte-identical from run to run. */
        if (kind == SIM_PLAN_R2C)
            p = fftw_plan_dft_r2c_1d((int)n, in, out, FFTW_ESTIMATE);
        else if (kind == SIM_PLAN_C2R)
            p = fftw_plan_dft_c2r_1d((int)n, in, out, FFTW_ESTIMATE);
        else
            p = fftw_plan_dft_1d((int)n, in, out, FFTW_BACKWARD, FFTW_ESTIMATE);
        if (p) {
            if (plan_cache[plan_next].p)
                fftw_destroy_plan(plan_cache[plan_next].p);
            plan_cache[plan_next].kind = kind;
            plan_cache[plan_next].n = n;
            plan_cache[plan_next].p = p;
            plan_next = (plan_next + 1) % PLAN_CACHE;
        }
    }
    sim_fftw_unlock();
    return p;
}

/* ---- random numbers ---------------------------------------------------------------------- */

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

void sim_rng_seed(sim_rng *r, uint64_t seed, uint64_t stream)
{
    uint64_t x = seed ^ (stream * 0xD1B54A32D192ED03ull);
    for (int k = 0; k < 4; k++)
        r->s[k] = splitmix64(&x);
    r->have_spare = 0;
    r->spare = 0.0;
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static uint64_t next_u64(sim_rng *r)
{
    uint64_t *s = r->s;
    uint64_t result = rotl(s[1] * 5, 7) * 9;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

double sim_rng_uniform(sim_rng *r) { return (double)(next_u64(r) >> 11) * 0x1.0p-53; }

double sim_rng_gauss(sim_rng *r)
{
    if (r->have_spare) {
        r->have_spare = 0;
        return r->spare;
    }
    double u, v, q;
    do { /* Marsaglia's polar method */
        u = 2.0 * sim_rng_uniform(r) - 1.0;
        v = 2.0 * sim_rng_uniform(r) - 1.0;
        q = u * u + v * v;
    } while (q >= 1.0 || q == 0.0);
    double f = sqrt(-2.0 * log(q) / q);
    r->spare = v * f;
    r->have_spare = 1;
    return u * f;
}

/* White noise in fixed blocks of SIM_NOISE_BLOCK samples, block b drawn from its own generator
 * (seed, stream, b): sample j is the same whatever the length of the record it is drawn for, so
 * a run's first T seconds do not depend on its duration. Blocks from b = -1 cover the filter's
 * reach before t = 0. */
#define SIM_NOISE_BLOCK 4096

static double block_gauss(uint64_t seed, uint64_t stream, int64_t j, sim_rng *r, int64_t *cur)
{
    int64_t b = j >= 0 ? j / SIM_NOISE_BLOCK : -1 - (-1 - j) / SIM_NOISE_BLOCK;
    if (b != *cur) {
        sim_rng_seed(r, seed, (stream << 40) ^ (uint64_t)(b + 1));
        *cur = b;
        /* advance to the block's first sample when entering mid-block (only at the start) */
        for (int64_t k = b * SIM_NOISE_BLOCK; k < j; k++)
            (void)sim_rng_gauss(r);
    }
    return sim_rng_gauss(r);
}

/* Windowed-sinc low-pass (Blackman window, 2 H + 1 taps, H = 64: the transition band is ~5.5 rate
 * / (2 H) wide, 28 Hz at the default 640 Hz table rate), normalised so that the output of unit
 * white noise has the requested rms: sum h^2 = 1. */
static void noise_filter(noise_stream *ns, double rate, double fmax, double rms)
{
    double e = 0.0;
    double fc = fmax / rate < 0.5 ? fmax / rate : 0.5;
    for (int k = -NOISE_H; k <= NOISE_H; k++) {
        double x = 2.0 * fc * (k == 0 ? 1.0 : sin(2.0 * M_PI * fc * k) / (2.0 * M_PI * fc * k));
        double w =
            0.42 + 0.5 * cos(M_PI * k / (NOISE_H + 1)) + 0.08 * cos(2.0 * M_PI * k / (NOISE_H + 1));
        ns->h[k + NOISE_H] = x * w;
        e += ns->h[k + NOISE_H] * ns->h[k + NOISE_H];
    }
    ns->g = rms / sqrt(e);
}

static void noise_reset(noise_stream *ns)
{
    ns->cur = INT64_MIN;
    ns->next = 0;
    ns->nw = 0;
}

/* The next n samples of band-limited noise (sample k: g sum_i h_i G(k - H + i), G(j) the block
 * white noise) into out; the white noise is drawn once, in order, the last 2 H values kept. */
static void noise_next(noise_stream *ns, double *out, size_t n)
{
    /* ns->w holds G(next - H) .. G(next - H + nw - 1) */
    for (size_t j = ns->nw; j < n + 2 * NOISE_H; j++)
        ns->w[j] =
            block_gauss(ns->seed, ns->stream, ns->next - NOISE_H + (int64_t)j, &ns->r, &ns->cur);
    for (size_t k = 0; k < n; k++) {
        double acc = 0.0;
        for (int i = 0; i <= 2 * NOISE_H; i++)
            acc += ns->h[i] * ns->w[k + (size_t)i];
        out[k] = ns->g * acc;
    }
    memmove(ns->w, ns->w + n, 2 * NOISE_H * sizeof *ns->w);
    ns->nw = 2 * NOISE_H;
    ns->next += (int64_t)n;
}

/* ---- schedules and limits ---------------------------------------------------------------- */

double sim_level(const sim_model *m, int w, double t, double x)
{
    const torsio_scenario *sc = &m->sc;
    double u = sc->level_basis == TORSIO_BASIS_DISTANCE ? x : t;
    int n = sc->n_points[w];
    const torsio_level_point *p = sc->points[w];
    int k = 0;
    while (k + 1 < n && p[k + 1].at <= u)
        k++;
    if (k == 0 || sc->level_ramp <= 0.0)
        return p[k].level;
    double f = (u - p[k].at) / sc->level_ramp;
    if (f >= 1.0)
        return p[k].level;
    return p[k - 1].level + (p[k].level - p[k - 1].level) * f;
}

double sim_as_limit(const sim_model *m, double t)
{
    if (!m->as_on || !m->as_limited)
        return HUGE_VAL;
    double lim = m->as_m0 + m->as_slope * (t - m->as_t0);
    return lim > 0.0 ? lim : 0.0;
}

/* ---- wheel-load tables, made chunk by chunk -----------------------------------------------
 * The interpolating cubic B-spline (Unser, IEEE SP Mag. 1999: causal and anti-causal first-order
 * recursions with pole z = sqrt(3) - 2, gain 6) through the band-limited noise at q_rate, made
 * QG_CHUNK knots at a time as the run reaches them, QG_SLOTS chunks kept: memory of a chunk, not
 * of the run. The causal recursion runs once through the whole table, in order, as the
 * whole-table recursion did (its state carries from chunk to chunk); the anti-causal one of a
 * chunk starts QG_MARGIN knots past the chunk's end (at the table's end if that is nearer, as
 * before), where the whole-table recursion started at the table's end: its influence decays as
 * |z|^k = 0.27^k, below 1e-70 after 128 knots, so both reach the same doubles long before the
 * chunk (the same property that made a run's first T seconds independent of its duration, where
 * the table's end moved). Knot k is at t = (k - 2) / q_rate (two knots of margin before t = 0). */

static void qg_reset(sim_qgen *g)
{
    for (int w = 0; w < 2; w++)
        noise_reset(&g->ns[w]);
    g->made = -1;
    g->c_k0 = 0;
    g->c_n = 0;
}

/* Causal values up to knot `upto` (exclusive, at most nq) appended to the causal buffer. */
static void qg_causal_to(sim_qgen *g, size_t upto)
{
    const double z = sqrt(3.0) - 2.0;
    size_t have = g->c_k0 + g->c_n;
    if (upto <= have)
        return;
    size_t n = upto - have;
    noise_next(&g->ns[0], g->raw[0], n);
    noise_next(&g->ns[1], g->raw[1], n);
    /* Right wheel: correlation q_corr with the left, same rms (docs/model.md: independent). */
    for (size_t k = 0; k < n; k++)
        g->raw[1][k] = g->cc * g->raw[0][k] + g->cs * g->raw[1][k];
    for (int w = 0; w < 2; w++) {
        double *c = g->cz[w] + g->c_n;
        const double *x = g->raw[w];
        size_t k = 0;
        if (have == 0) {
            /* the first knot: the sum over the first 40 samples (|z|^40 < 1e-22) */
            double sum = 0.0, zk = 1.0;
            for (size_t j = 0; j < n && j < 40; j++) {
                sum += x[j] * zk;
                zk *= z;
            }
            c[0] = sum;
            k = 1;
        }
        for (; k < n; k++)
            c[k] = x[k] + z * (k > 0 ? c[k - 1] : g->cz[w][g->c_n - 1]);
    }
    g->c_n += n;
}

/* Chunk j (the next after g->made) into its slot. */
static void qg_make(sim_qgen *g, int64_t j)
{
    const double z = sqrt(3.0) - 2.0;
    size_t a = (size_t)j * QG_CHUNK;
    size_t e = a + QG_CHUNK + QG_MARGIN;
    if (e > g->nq)
        e = g->nq;
    qg_causal_to(g, e);
    /* cz holds the causal values from c_k0 (<= a - 1 for j > 0) to e */
    for (int w = 0; w < 2; w++) {
        const double *c = g->cz[w] - g->c_k0; /* c[k]: knot k */
        double *out = g->coef[w][j % QG_SLOTS];
        double *s = g->anti; /* s[k - a], k in [a, e) */
        size_t n = e - a;
        s[n - 1] = z / (z * z - 1.0) * (c[e - 1] + z * c[e - 2]);
        for (size_t k = n - 1; k-- > 0;)
            s[k] = z * (s[k + 1] - c[a + k]);
        size_t m = n < QG_CHUNK ? n : QG_CHUNK;
        for (size_t k = 0; k < m; k++)
            out[k] = 6.0 * s[k];
    }
    /* keep the causal values from the knot before the next chunk on */
    size_t keep0 = a + QG_CHUNK - 1;
    if (keep0 > g->c_k0 && keep0 < g->c_k0 + g->c_n) {
        size_t drop = keep0 - g->c_k0;
        for (int w = 0; w < 2; w++)
            memmove(g->cz[w], g->cz[w] + drop, (g->c_n - drop) * sizeof(double));
        g->c_k0 = keep0;
        g->c_n -= drop;
    }
    g->made = j;
}

/* Coefficient k of wheel w's table, making chunks as needed. */
static double qg_coef(sim_qgen *g, int w, size_t k)
{
    int64_t j = (int64_t)(k / QG_CHUNK);
    if (j <= g->made - QG_SLOTS) {
        /* Before the chunks kept (the solver never steps back that far): made again from the
         * start, in order. */
        g->restarts++;
        qg_reset(g);
    }
    while (g->made < j)
        qg_make(g, g->made + 1);
    return g->coef[w][j % QG_SLOTS][k % QG_CHUNK];
}

/* Cubic B-spline through the uniform table: C2, so the solver sees a load whose first two
 * derivatives are continuous; a C1 interpolant doubled the number of steps through
 * third-derivative jumps at every knot. */
static double table(sim_qgen *g, int w, double t)
{
    if (!g || g->nq < 4)
        return 0.0;
    size_t n = g->nq;
    double u = t * g->rate + 2.0; /* two knots of margin before t = 0 */
    if (u < 1.0)
        u = 1.0;
    size_t k = (size_t)u;
    if (k + 2 >= n) {
        k = n - 3;
        u = (double)k + 1.0;
    }
    double f = u - (double)k, h = 1.0 - f, f2 = f * f, f3 = f2 * f;
    return (h * h * h * qg_coef(g, w, k - 1) + (3.0 * f3 - 6.0 * f2 + 4.0) * qg_coef(g, w, k) +
            (-3.0 * f3 + 3.0 * f2 + 3.0 * f + 1.0) * qg_coef(g, w, k + 1) +
            f3 * qg_coef(g, w, k + 2)) /
           6.0;
}

/* ---- field weakening --------------------------------------------------------------------- */

/* Steady state in the rotor-flux frame (psi2 = Lh i_d, psi2q = 0): psi1d = L1 i_d,
 * psi1q = sigma L1 i_q, and with the resistance and slip frequency left to the margin in U_fw the
 * voltage is u = omega_e (L1 i_d, sigma L1 i_q): the currents must lie inside the ellipse
 * (L1 i_d)^2 + (sigma L1 i_q)^2 <= (U_fw / omega_e)^2, omega_e = p_p |w_m|. For torque
 * M = K i_d i_q (K = (3/2) p_p Lh^2 / L2) that reads, with x = i_d^2,
 *     L1^2 x^2 - (U/omega)^2 x + (sigma L1 M / K)^2 <= 0,
 * so i_d is the rated current if that satisfies it, else the larger root (the least weakening
 * that fits), and where there is no root (the torque is above what the voltage allows at this
 * speed, M > K U^2 / (2 omega^2 L1 sigma L1)) the maximum-torque point of the ellipse,
 * i_d = U / (sqrt 2 omega L1), i_q = U / (sqrt 2 omega sigma L1). Continuous in M and w_m, so the
 * right-hand side stays continuous. Below the speed where the rated flux first hits the ellipse
 * this is the rated flux exactly, as before. */
void sim_fw_refs(const sim_model *m, double wm, double M, double *psi, double *id, double *iq,
                 double *M_out)
{
    const torsio_drive *d = &m->d;
    const double L1 = m->L1, sL1 = m->sL1, K = m->K_t;
    double id0 = m->id_rated;
    double w = d->p_p * (fabs(wm) + m->w_allow);
    double Ua = w > 1e-6 ? m->U_fw / w : HUGE_VAL; /* flux the voltage allows [Wb] */
    double Mabs = fabs(M);
    double x = id0 * id0;
    double iq0 = Mabs / (K * id0);
    double Mo = M;
    if (L1 * L1 * x + sL1 * sL1 * iq0 * iq0 > Ua * Ua) {
        double b = Ua * Ua, c = sL1 * Mabs / K;
        double disc = b * b - 4.0 * L1 * L1 * c * c;
        if (disc >= 0.0) {
            x = (b + sqrt(disc)) / (2.0 * L1 * L1);
        } else {
            x = b / (2.0 * L1 * L1);
            double Mv = K * sqrt(x) * Ua / (sqrt(2.0) * sL1);
            Mo = M > 0.0 ? Mv : -Mv;
        }
    }
    *id = sqrt(x);
    *psi = d->Lh * *id;
    *iq = Mo / (K * *id);
    if (M_out)
        *M_out = Mo;
}

double sim_as_slip(const sim_model *m, const double *y)
{
    const torsio_drive *d = &m->d;
    double wm = m->tau > 0.0 ? y[X_WM] : y[X_WR];
    switch (m->as_src) {
    case TORSIO_AS_SRC_TRUE: return y[X_WR] * d->r_w / d->i - y[X_V];
    case TORSIO_AS_SRC_SLOWEST_AXLE: return wm * d->r_w / d->i - y[X_VREF];
    default: return wm * d->r_w / d->i - y[X_V];
    }
}

/* ---- right-hand side --------------------------------------------------------------------- */

int sim_eval(const sim_model *m, double t, const double *y, double *ydot, sim_aux *a)
{
    const torsio_drive *d = &m->d;
    sim_aux loc;
    if (!a)
        a = &loc;
    const double wR = y[X_WR], wG = y[X_WG], wHS = y[X_WHS], wWl = y[X_WL], wWr = y[X_WRW];
    const double v = y[X_V];
    const double r = d->r_w;

    /* §1 elastic elements */
    double dTG = wR - wG, dTCr = wG / d->i - wHS, dTCl = wHS - wWl, dTS = wWl - wWr;
    a->M_G = d->c_G * y[X_TG] + d->b_G * dTG;
    a->M_Cr = d->c_Cr * y[X_TCR] + d->b_Cr * dTCr;
    a->M_Cl = d->c_Cl * y[X_TCL] + d->b_Cl * dTCl;
    a->M_S = d->c_S * y[X_TS] + d->b_S * dTS;

    /* §2 contacts. Creep per docs/model.md [fix]: s = (r w - v) / max(|v|, v_min). */
    double V = fabs(v) > d->v_min ? fabs(v) : d->v_min;
    double wW[2] = {wWl, wWr};
    for (int k = 0; k < 2; k++) {
        a->L[k] = sim_level(m, k, t, m->nx > X_X ? y[X_X] : 0.0);
        a->w[k] = r * wW[k] - v;
        a->s[k] = a->w[k] / V;
        a->q[k] = table(m->qg, k, t);
        if (m->adhesion == TORSIO_SIM_ADH_NONE) {
            a->mu[k] = 0.0;
            a->dmu[k] = 0.0;
        } else {
            a->mu[k] = torsio_adhesion_mu(d, a->L[k], a->s[k], v, &a->dmu[k]);
        }
        a->T[k] = a->mu[k] * d->Q0 * (1.0 + a->q[k]);
    }

    /* §3 vehicle: running resistance O(v) m g (a + b v + c v^2) sign(v), with the sign smoothed
     * over 1 cm/s so that a start from rest stays differentiable. */
    double av = fabs(v);
    double sgn = v / sqrt(v * v + 1e-4);
    double O = m->mass * G_ACC * (d->res_a + d->res_b * av + d->res_c * av * av) * sgn;
    double vdot = (d->n_ws * (a->T[0] + a->T[1]) - O - m->F_grade) / m->mass_eq;

    /* §4 measurement, demand, anti-slip limit */
    double wm = m->tau > 0.0 ? y[X_WM] : wR;
    a->w_meas = wm;
    double wm_dot = m->tau > 0.0 ? (wR - wm) / m->tau : 0.0;
    a->slip_meas = sim_as_slip(m, y);
    /* Slowest-axle reference (all driven axles are copies of this one, so the slowest is this
     * one): follows the measured wheel speed with 20 ms, its rise limited smoothly to a_ref. */
    double vref_dot = 0.0;
    if (m->as_src == TORSIO_AS_SRC_SLOWEST_AXLE) {
        double rate = (wm * r / d->i - y[X_VREF]) / 0.020;
        vref_dot = rate > 0.0 ? m->a_ref * tanh(rate / m->a_ref) : rate;
    }
    a->acc_meas = wm_dot * r / d->i - (m->as_src == TORSIO_AS_SRC_SLOWEST_AXLE ? vref_dot : vdot);
    double Mdem =
        t >= m->t_ramp_end ? m->M_target : m->M0 + (m->M_target > m->M0 ? 1 : -1) * m->ramp * t;
    double awm = fabs(wm) > 1e-3 ? fabs(wm) : 1e-3;
    double Mpow = d->P_max / awm;
    if (Mdem > Mpow)
        Mdem = Mpow;
    a->M_dem = Mdem;
    double Mref = Mdem;
    double lim = sim_as_limit(m, t);
    if (Mref > lim)
        Mref = lim;
    a->M_ref = Mref;

    /* Field weakening inside the voltage ellipse (sim_fw_refs); the command the references carry
     * is M_ref (lower than asked only where the voltage cannot give more). */
    double psi_ref;
    sim_fw_refs(m, wm, Mref, &psi_ref, &a->i1d_ref, &a->i1q_ref, &a->M_ref);

    double dp1d = 0, dp1q = 0, dp2d = 0, dp2q = 0, dxd = 0, dxq = 0, dph = 0;
    if (m->motor == TORSIO_SIM_MOTOR_TORQUE) {
        a->M_M = a->M_ref = Mref;
        a->i1d = a->i1d_true = a->i1d_ref;
        a->i1q = a->i1q_true = a->i1q_ref;
        a->omega_k = d->p_p * wR;
    } else {
        const double p1d = y[X_P1D], p1q = y[X_P1Q], p2d = y[X_P2D], p2q = y[X_P2Q];
        double i1d = (m->L2 * p1d - d->Lh * p2d) / m->D;
        double i1q = (m->L2 * p1q - d->Lh * p2q) / m->D;
        double i2d = (m->L1 * p2d - d->Lh * p1d) / m->D;
        double i2q = (m->L1 * p2q - d->Lh * p1q) / m->D;
        a->i1d = i1d;
        a->i1q = i1q;
        a->M_M = 1.5 * d->p_p * (p1d * i1q - p1q * i1d); /* seed eq. 21 in any frame */
        /* true flux angle delta in the controller frame: cos and sin from the flux vector */
        double p2m = sqrt(p2d * p2d + p2q * p2q);
        double cd = p2m > 0.0 ? p2d / p2m : 1.0, sd = p2m > 0.0 ? p2q / p2m : 0.0;
        a->i1d_true = i1d * cd + i1q * sd;
        a->i1q_true = -i1d * sd + i1q * cd;
        double psih = y[X_PH];
        double psi_min = 0.02 * d->psi2_ref;
        double wk, psi_c;
        if (m->ideal) {
            /* Frame locked to the true rotor flux: d psi2q/dt = 0 (seed eq. 20, psi2q = 0). */
            double p2 = p2d > psi_min ? p2d : psi_min;
            wk = d->p_p * wR - d->R2 * i2q / p2;
            psi_c = p2d;
        } else {
            /* Current-model observer on the measured speed: slip frequency Lh i1q / (T2 psi). */
            double ph = psih > psi_min ? psih : psi_min;
            wk = d->p_p * wm + d->Lh * i1q / (m->T2 * ph);
            psi_c = psih;
        }
        a->omega_k = wk;
        /* Decoupling and back-EMF feed-forward (the latter from the measured speed):
         * u = Rs i + sL1 di/dt + j wk sL1 i + (Lh/L2)(j p w - R2/L2) psi2. */
        double cpq = m->dec_meas ? i1q : a->i1q_ref, cpd = m->dec_meas ? i1d : a->i1d_ref;
        double ffd = -wk * m->sL1 * cpq - d->Lh * d->R2 / (m->L2 * m->L2) * psi_c;
        double ffq = wk * m->sL1 * cpd;
        if (m->ff)
            ffq += d->p_p * wm * d->Lh / m->L2 * psi_c;
        double ed = a->i1d_ref - i1d, eq = a->i1q_ref - i1q;
        double ud0 = m->kp * ed + y[X_ID] + ffd;
        double uq0 = m->kp * eq + y[X_IQ] + ffq;
        double ud = ud0, uq = uq0;
        /* Averaged inverter at its voltage limit, d axis first: the flux-producing voltage is
         * kept and the torque-producing one takes what is left (scaling both, as torsio 0.1
         * did, let the flux run away at the limit and the torque collapse). */
        if (ud > m->u_max)
            ud = m->u_max;
        else if (ud < -m->u_max)
            ud = -m->u_max;
        double uqm = sqrt(m->u_max * m->u_max - ud * ud);
        if (uq > uqm)
            uq = uqm;
        else if (uq < -uqm)
            uq = -uqm;
        dxd = m->ki * ed + m->kaw * (ud - ud0); /* back-calculation anti-windup */
        dxq = m->ki * eq + m->kaw * (uq - uq0);
        double slip = wk - d->p_p * wR;
        dp1d = ud - d->R1 * i1d + wk * p1q;
        dp1q = uq - d->R1 * i1q - wk * p1d;
        dp2d = -d->R2 * i2d + slip * p2q;
        dp2q = -d->R2 * i2q - slip * p2d;
        dph = (d->Lh * i1d - psih) / m->T2;
    }

    if (ydot) {
        ydot[X_TG] = dTG;
        ydot[X_TCR] = dTCr;
        ydot[X_TCL] = dTCl;
        ydot[X_TS] = dTS;
        ydot[X_WR] = (a->M_M - a->M_G) / d->J_R;
        ydot[X_WG] = (a->M_G - a->M_Cr / d->i) / d->J_G;       /* [fix] seed (6) */
        ydot[X_WHS] = (a->M_Cr - a->M_Cl) / d->J_HS;           /* [fix] seed (8) */
        ydot[X_WL] = (a->M_Cl - a->M_S - r * a->T[0]) / m->JL; /* [fix] seed (12) */
        ydot[X_WRW] = (a->M_S - r * a->T[1]) / m->JRw;         /* [fix] seed (14) */
        ydot[X_V] = vdot;
        ydot[X_P1D] = dp1d;
        ydot[X_P1Q] = dp1q;
        ydot[X_P2D] = dp2d;
        ydot[X_P2Q] = dp2q;
        ydot[X_ID] = dxd;
        ydot[X_IQ] = dxq;
        ydot[X_PH] = dph;
        ydot[X_WM] = wm_dot;
        if (m->nx > X_X)
            ydot[X_X] = v;
        if (m->nx > X_VREF)
            ydot[X_VREF] = vref_dot;
        if (m->nx == NX) {
            ydot[X_EM] = a->M_M * wR;
            ydot[X_ED] = d->b_G * dTG * dTG + d->b_Cr * dTCr * dTCr + d->b_Cl * dTCl * dTCl +
                         d->b_S * dTS * dTS;
            ydot[X_EA] = r * (a->T[0] * wWl + a->T[1] * wWr);
        }
        for (int k = 0; k < m->nx; k++)
            if (!isfinite(ydot[k]))
                return 1;
    }
    return isfinite(a->M_M) && isfinite(a->T[0]) && isfinite(a->T[1]) ? 0 : 1;
}

double sim_stored_energy(const sim_model *m, const double *y)
{
    const torsio_drive *d = &m->d;
    double ke = 0.5 * (d->J_R * y[X_WR] * y[X_WR] + d->J_G * y[X_WG] * y[X_WG] +
                       d->J_HS * y[X_WHS] * y[X_WHS] + m->JL * y[X_WL] * y[X_WL] +
                       m->JRw * y[X_WRW] * y[X_WRW]);
    double pe = 0.5 * (d->c_G * y[X_TG] * y[X_TG] + d->c_Cr * y[X_TCR] * y[X_TCR] +
                       d->c_Cl * y[X_TCL] * y[X_TCL] + d->c_S * y[X_TS] * y[X_TS]);
    return ke + pe;
}

/* ---- set-up ------------------------------------------------------------------------------ */

int sim_model_init(sim_model *m, const torsio_drive *d, const torsio_scenario *sc, char *msg,
                   size_t msg_len)
{
    memset(m, 0, sizeof *m);
    m->d = *d;
    m->sc = *sc;
    m->adhesion = sc->adhesion == TORSIO_SIM_ADH_DRIVE ? (int)d->law : sc->adhesion;
    if (m->adhesion == TORSIO_SIM_ADH_DEXP)
        m->d.law = TORSIO_ADHESION_DEXP;
    else if (m->adhesion == TORSIO_SIM_ADH_POLACH)
        m->d.law = TORSIO_ADHESION_POLACH;
    m->motor = sc->motor;
    /* The energy integrals never feed back; without them the solver's vectors and matrices are
     * 19 long instead of 22, which saves ~10 % of the run time. */
    m->as_src = sc->as_speed_source >= 0 ? sc->as_speed_source : d->as_speed_source;
    m->a_ref = sc->as_a_ref >= 0.0 ? sc->as_a_ref : d->as_a_ref;
    m->nx = sc->energy                                 ? NX
            : m->as_src == TORSIO_AS_SRC_SLOWEST_AXLE  ? X_EM
            : sc->level_basis == TORSIO_BASIS_DISTANCE ? X_VREF
                                                       : X_X;
    torsio_drive ctl = *d; /* the controller the scenario runs (torsio_scenario_control_drive) */
    torsio_scenario_control_drive(sc, &ctl);
    m->ideal = ctl.ideal_orient;
    m->dec_meas = ctl.decouple_measured;
    m->f_bw = ctl.f_bw_i;
    m->ff = ctl.speed_ff;
    m->tau = ctl.tau_speed;
    if (m->tau < 1e-6)
        m->tau = 0.0; /* measured speed = true speed */
    m->JL = torsio_drive_J_left(d);
    m->JRw = torsio_drive_J_right(d);
    m->L1 = d->Lh + d->L1s;
    m->L2 = d->Lh + d->L2s;
    m->D = m->L1 * m->L2 - d->Lh * d->Lh;
    m->sL1 = torsio_drive_sigma_L1(d);
    /* Resistance the stator current sees with the rotor flux held: R1 + (Lh/L2)^2 R2. */
    m->Rs = d->R1 + (d->Lh / m->L2) * (d->Lh / m->L2) * d->R2;
    m->T2 = m->L2 / d->R2;
    double wc = 2.0 * M_PI * m->f_bw;
    /* Pole-zero cancellation: closed current loop wc / (s + wc) (docs/model.md §4 bandwidth). */
    m->kp = m->sL1 * wc;
    m->ki = m->Rs * wc;
    m->kaw = wc;
    m->u_max = d->U_dc / sqrt(3.0);
    m->U_fw = d->fw_margin * m->u_max;
    m->w_allow = d->fw_slip_allow * d->i / d->r_w;
    m->K_t = 1.5 * d->p_p * d->Lh * d->Lh / m->L2;
    m->id_rated = d->psi2_ref / d->Lh;
    m->mass = d->m_loco + d->m_coaches;
    m->mass_eq = d->m_loco + d->coach_mass_factor * d->m_coaches;
    m->F_grade = m->mass * G_ACC * sin(atan(sc->grade));
    m->M_target = sc->M_demand >= 0.0 ? sc->M_demand : d->M_max;
    m->M0 = sc->M_start >= 0.0 ? sc->M_start : m->M_target;
    m->ramp = d->demand_ramp;
    m->t_ramp_end = m->ramp > 0.0 ? fabs(m->M_target - m->M0) / m->ramp : 0.0;
    m->as_on = sc->antislip;
    m->as_wt = sc->as_w_trigger >= 0.0 ? sc->as_w_trigger : d->as_w_trigger;
    m->as_at = sc->as_a_trigger >= 0.0 ? sc->as_a_trigger : d->as_a_trigger;
    m->as_delay = sc->as_delay >= 0.0 ? sc->as_delay : d->as_delay;
    m->as_rd = sc->as_ramp_down >= 0.0 ? sc->as_ramp_down : d->as_ramp_down;
    m->as_wr = sc->as_w_release >= 0.0 ? sc->as_w_release : d->as_w_release;
    m->as_hold = sc->as_hold >= 0.0 ? sc->as_hold : d->as_hold;
    m->as_ru = sc->as_ramp_up >= 0.0 ? sc->as_ramp_up : d->as_ramp_up;
    m->as_state = TORSIO_AS_NORMAL;
    m->as_timer = HUGE_VAL;
    m->x_next = HUGE_VAL;

    double q_rms = sc->q_rms >= 0.0 ? sc->q_rms : d->q_rms;
    double q_fmax = sc->q_fmax >= 0.0 ? sc->q_fmax : d->q_fmax;
    if (q_rms > 0.0) {
        sim_qgen *g = m->qg = calloc(1, sizeof *m->qg);
        if (!g) {
            sim_msg(msg, msg_len, "out of memory for the wheel-load tables");
            return TORSIO_SIM_ERR_NOMEM;
        }
        /* Table rate: 8 points per period at the band edge, at least 250 Hz. */
        g->rate = 8.0 * q_fmax > 250.0 ? 8.0 * q_fmax : 250.0;
        /* 72 knots past the end (2 before t = 0, 64 of margin for the anti-causal recursion,
         * which starts at the table's end, and the interpolation's reach): the length the whole
         * table had, kept for its last chunk and the clamp at the end. */
        g->nq = (size_t)ceil(sc->duration * g->rate) + 72;
        g->cc = sc->q_corr;
        g->cs = sqrt(1.0 - sc->q_corr * sc->q_corr);
        const uint64_t streams[2] = {1, 5};
        for (int w = 0; w < 2; w++) {
            g->ns[w].seed = sc->seed;
            g->ns[w].stream = streams[w];
            noise_filter(&g->ns[w], g->rate, q_fmax, q_rms);
        }
        qg_reset(g);
    }
    return 0;
}

void sim_model_free(sim_model *m)
{
    free(m->qg);
    m->qg = NULL;
}

/* Rising-branch creep where mu(s) = target, by bisection in [0, s_peak]. */
static int creep_for(const torsio_drive *d, double L, double v, double target, double *s)
{
    double sp, mup;
    torsio_adhesion_peak(d, L, v, &sp, &mup);
    if (target > mup)
        return -1;
    double lo = 0.0, hi = sp;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (torsio_adhesion_mu(d, L, mid, v, NULL) < target)
            lo = mid;
        else
            hi = mid;
    }
    *s = 0.5 * (lo + hi);
    return 0;
}

int sim_initial_state(const sim_model *m, double *y, char *msg, size_t msg_len)
{
    const torsio_drive *d = &m->d;
    const double r = d->r_w, v = m->sc.v0;
    /* The start torque obeys the power limit the command obeys (P_max over the rotor speed). */
    double wR0 = d->i * fabs(v) / r;
    double M0 = wR0 > 1e-3 && d->P_max / wR0 < m->M0 ? d->P_max / wR0 : m->M0;
    /* ... and the voltage limit the field weakening obeys. */
    double psi, i1d, i1q;
    if (m->motor == TORSIO_SIM_MOTOR_FOC)
        sim_fw_refs(m, wR0, M0, &psi, &i1d, &i1q, &M0);
    memset(y, 0, NX * sizeof *y);
    /* Steady acceleration of the whole chain (all speeds equal after the gear, both wheels at
     * the same creep): i M0 = J_w alpha + 2 r T with J_w = i^2 (J_R + J_G) + J_HS + J_L + J_Rw
     * and alpha = vdot / r, vdot = (2 n T - F) / m. */
    double Jw = d->i * d->i * (d->J_R + d->J_G) + d->J_HS + m->JL + m->JRw;
    double F =
        m->mass * G_ACC * (d->res_a + d->res_b * v + d->res_c * v * v) * (v / sqrt(v * v + 1e-4)) +
        m->F_grade;
    double T = 0.0, s = 0.0, alpha;
    double q0[2] = {table(m->qg, 0, 0.0), table(m->qg, 1, 0.0)};
    if (m->adhesion == TORSIO_SIM_ADH_NONE) {
        alpha = d->i * M0 / Jw;
    } else {
        T = (d->i * M0 + Jw * F / (m->mass_eq * r)) /
            (2.0 * r + 2.0 * d->n_ws * Jw / (m->mass_eq * r));
        alpha = (2.0 * d->n_ws * T - F) / (m->mass_eq * r);
        double L = sim_level(m, 0, 0.0, 0.0);
        double mu = T / (d->Q0 * (1.0 + 0.5 * (q0[0] + q0[1])));
        if (mu < 0.0) {
            sim_msg(msg, msg_len,
                    "start torque %.0f N m does not overcome the running resistance at %.3g m/s",
                    M0, v);
            return TORSIO_SIM_ERR_INIT;
        }
        if (creep_for(d, L, v, mu, &s) != 0) {
            sim_msg(msg, msg_len,
                    "start torque %.0f N m needs adhesion %.3f, above the peak at Level %.3g: "
                    "no steady start",
                    M0, mu, L);
            return TORSIO_SIM_ERR_INIT;
        }
    }
    double V = fabs(v) > d->v_min ? fabs(v) : d->v_min;
    double wW = (v + s * V) / r;
    double M_G = M0 - d->J_R * d->i * alpha;
    double M_Cr = d->i * (M_G - d->J_G * d->i * alpha);
    double M_Cl = M_Cr - d->J_HS * alpha;
    double M_S = m->JRw * alpha + r * T;
    y[X_TG] = M_G / d->c_G;
    y[X_TCR] = M_Cr / d->c_Cr;
    y[X_TCL] = M_Cl / d->c_Cl;
    y[X_TS] = M_S / d->c_S + m->sc.axle_twist0;
    y[X_WR] = y[X_WG] = d->i * wW;
    y[X_WHS] = y[X_WL] = y[X_WRW] = wW;
    y[X_V] = v;
    y[X_X] = 0.0;
    y[X_WM] = y[X_WR];

    /* Electrical steady state in the rotor-flux frame at the start torque. */
    double wm = y[X_WR];
    y[X_VREF] = wW * r;
    sim_fw_refs(m, wm, M0, &psi, &i1d, &i1q, NULL);
    i1q = M0 / (m->K_t * i1d); /* the torque the mechanics above were set up with */
    double i2d = 0.0, i2q = -d->Lh * i1q / m->L2;
    double p1d = m->L1 * i1d + d->Lh * i2d, p1q = m->L1 * i1q + d->Lh * i2q;
    y[X_P1D] = p1d;
    y[X_P1Q] = p1q;
    y[X_P2D] = psi;
    y[X_P2Q] = 0.0;
    y[X_PH] = psi;
    double wk = d->p_p * wm + d->Lh * i1q / (m->T2 * psi);
    double ud = d->R1 * i1d - wk * p1q, uq = d->R1 * i1q + wk * p1d;
    if (sqrt(ud * ud + uq * uq) > m->u_max && m->motor == TORSIO_SIM_MOTOR_FOC) {
        sim_msg(msg, msg_len,
                "start state needs %.0f V, above the inverter limit %.0f V: lower start_torque "
                "or v0",
                sqrt(ud * ud + uq * uq), m->u_max);
        return TORSIO_SIM_ERR_INIT;
    }
    double ffd = -wk * m->sL1 * i1q - d->Lh * d->R2 / (m->L2 * m->L2) * psi;
    double ffq = wk * m->sL1 * i1d + (m->ff ? d->p_p * wm * d->Lh / m->L2 * psi : 0.0);
    y[X_ID] = ud - ffd;
    y[X_IQ] = uq - ffq;
    return 0;
}
