/* The integration driver: CVODE BDF with a dense direct solver (SUNDIALS 6.4, after the serial
 * examples cvRoberts_dns.c / cvRocket_dns.c), one step at a time, outputs by interpolation
 * (CVodeGetDky) at the sample rate. Discontinuities are events: at known times (Level steps and
 * ramp ends on a time basis, the end of the demand ramp, the anti-slip supervisor's delay, hold
 * and ramp ends) by CVodeSetStopTime + CVodeReInit; at unknown times by root finding (anti-slip
 * trigger on measured slip velocity or acceleration, its release, Level changes on a distance
 * basis), each followed by CVodeReInit. The supervisor's state is constant between events, so the
 * right-hand side stays smooth between them.
 *
 * Cost (perf, seed scenario): the step is set by the lightly damped 230 Hz gear mode, h ~ 0.5 ms
 * at BDF order 5 whatever the tolerances (halving c_G halves the steps; rtol 1e-4 .. 1e-7 and
 * loosened twist tolerances leave it unchanged; lower maximum orders or stability-limit
 * detection take more steps). The difference-quotient Jacobian is kept: it costs ~20 % of the
 * right-hand-side evaluations, which are ~5 % of the run time, so an analytic one would save
 * ~1 %. The time goes to CVODE's own vector work and dense back-substitutions (~55 % with the
 * library's; its back-substitution and two fused vector operations are now compiled here, below,
 * with the same arithmetic: ~40 %), the interpolated outputs at 5 kHz (~15 %, half of it writing
 * the channel arrays) and the post-processing (~13 %). Tolerances, orders and the Jacobian
 * schedule are as they were: any change there moves every step, and so every sample. */
#include "sim_internal.h"

#include <cvode/cvode.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_dense.h>
#include <sundials/sundials_linearsolver.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sys/mman.h>
#include <time.h>

static const struct {
    const char *name, *unit;
} channels[TORSIO_CH_COUNT] = {
    {"i1q", "A"},
    {"i1d", "A"},
    {"i1q_ref", "A"},
    {"i1d_ref", "A"},
    {"omega_R_meas", "rad/s"},
    {"v", "m/s"},
    {"omega_R", "rad/s"},
    {"omega_G", "rad/s"},
    {"omega_HS", "rad/s"},
    {"omega_Wl", "rad/s"},
    {"omega_Wr", "rad/s"},
    {"w_l", "m/s"},
    {"w_r", "m/s"},
    {"s_l", "1"},
    {"s_r", "1"},
    {"mu_l", "1"},
    {"mu_r", "1"},
    {"dmu_l", "1"},
    {"dmu_r", "1"},
    {"level_l", "1"},
    {"level_r", "1"},
    {"q_l", "1"},
    {"q_r", "1"},
    {"M_S", "N m"},
    {"M_M", "N m"},
    {"M_ref", "N m"},
    {"i1q_true", "A"},
    {"i1d_true", "A"},
    {"f1", "Hz"},
    {"antislip_state", "1"},
    {"torsion_env", "N m"},
    {"torsion_freq", "Hz"},
    {"i1q_mode_env", "A"},
    {"i1a", "A"},
    {"i1b", "A"},
    {"i1c", "A"},
};

int torsio_sim_channel_selected(const torsio_scenario *sc, int ch)
{
    if (!sc || ch < 0 || ch >= TORSIO_CH_COUNT)
        return 0;
    return sc->channel_mask_set ? sc->channel[ch] != 0 : ch < TORSIO_CH_DEFAULT_COUNT;
}

int sim_want_phases(const torsio_scenario *sc)
{
    return torsio_sim_channel_selected(sc, TORSIO_CH_I1A) ||
           torsio_sim_channel_selected(sc, TORSIO_CH_I1B) ||
           torsio_sim_channel_selected(sc, TORSIO_CH_I1C);
}

int sim_channels_computed(const torsio_scenario *sc)
{
    return sim_want_phases(sc) ? TORSIO_CH_COUNT : TORSIO_CH_DEFAULT_COUNT;
}

const char *torsio_sim_channel_name(int ch)
{
    return ch >= 0 && ch < TORSIO_CH_COUNT ? channels[ch].name : NULL;
}

const char *torsio_sim_channel_unit(int ch)
{
    return ch >= 0 && ch < TORSIO_CH_COUNT ? channels[ch].unit : NULL;
}

int torsio_sim_channel_index(const char *name)
{
    if (!name)
        return -1;
    for (int k = 0; k < TORSIO_CH_COUNT; k++)
        if (strcmp(name, channels[k].name) == 0)
            return k;
    return -1;
}

/* Released blocks are kept (up to 4, 512 MiB in all) for the next run in the process: on this VM
 * the first write to never-touched memory costs ~2.1 ms per MB in 4 KiB pages (a fault each) and
 * a rewrite ~0.1 ms, and the ~22 MB of a seed-scenario run made first touches a quarter of its
 * time. Blocks of 1 MiB and more are 2 MiB-aligned, a whole number of 2 MiB, and asked for as
 * transparent huge pages (MADV_HUGEPAGE; the kernel's default here is "madvise"): one fault per
 * 2 MiB, 0.06 ms per MB when the kernel has huge pages free; without, the 4 KiB pages as before.
 * They are prefaulted by writing one byte per page (MAP_POPULATE would fault them in before the
 * advice). */
#define MAP_CACHE     4
#define MAP_CACHE_MAX ((size_t)512 << 20)
#define MAP_HUGE      ((size_t)2 << 20)
static pthread_mutex_t map_mutex = PTHREAD_MUTEX_INITIALIZER;
static struct {
    void *p;
    size_t n;
} map_cache[MAP_CACHE];

static size_t map_size(size_t bytes)
{
    if (bytes >= MAP_HUGE / 2)
        return (bytes + MAP_HUGE - 1) & ~(MAP_HUGE - 1);
    return (bytes + 4095) & ~(size_t)4095;
}

void *sim_map(size_t bytes)
{
    size_t n = map_size(bytes);
    pthread_mutex_lock(&map_mutex);
    for (int k = 0; k < MAP_CACHE; k++)
        if (map_cache[k].p && map_cache[k].n == n) {
            void *p = map_cache[k].p;
            map_cache[k].p = NULL;
            pthread_mutex_unlock(&map_mutex);
            return p;
        }
    pthread_mutex_unlock(&map_mutex);
    if (n % MAP_HUGE != 0) {
        void *p = mmap(NULL, n, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE,
                       -1, 0);
        return p == MAP_FAILED ? NULL : p;
    }
    /* over-allocate by 2 MiB and trim to an aligned block */
    char *q = mmap(NULL, n + MAP_HUGE, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (q == MAP_FAILED)
        return NULL;
    char *p = (char *)(((uintptr_t)q + MAP_HUGE - 1) & ~(uintptr_t)(MAP_HUGE - 1));
    if (p > q)
        munmap(q, (size_t)(p - q));
    if (p + n < q + n + MAP_HUGE)
        munmap(p + n, (size_t)(q + n + MAP_HUGE - (p + n)));
#ifdef MADV_HUGEPAGE
    madvise(p, n, MADV_HUGEPAGE); /* advice only: without it, 4 KiB pages */
#endif
    for (size_t k = 0; k < n; k += 4096)
        ((volatile char *)p)[k] = 0;
    return p;
}

void sim_unmap(void *p, size_t bytes)
{
    if (!p)
        return;
    size_t n = map_size(bytes);
    pthread_mutex_lock(&map_mutex);
    size_t total = 0;
    int free_slot = -1;
    for (int k = 0; k < MAP_CACHE; k++) {
        if (map_cache[k].p)
            total += map_cache[k].n;
        else if (free_slot < 0)
            free_slot = k;
    }
    if (free_slot >= 0 && total + n <= MAP_CACHE_MAX) {
        map_cache[free_slot].p = p;
        map_cache[free_slot].n = n;
        p = NULL;
    }
    pthread_mutex_unlock(&map_mutex);
    if (p)
        munmap(p, n);
}

void torsio_sim_result_free(torsio_sim_result *r)
{
    if (!r)
        return;
    sim_unmap(r->priv_block, r->priv_bytes);
    free(r->labels);
    free(r);
}

/* ---- CVODE callbacks ---------------------------------------------------------------------- */

typedef struct run_ctx {
    sim_model *m;
    char err[256]; /* last CVODE error message */
} run_ctx;

static int rhs(sunrealtype t, N_Vector y, N_Vector yd, void *ud)
{
    run_ctx *c = ud;
    return sim_eval(c->m, t, N_VGetArrayPointer(y), N_VGetArrayPointer(yd), NULL);
}

enum { R_TRIG_W, R_TRIG_A, R_RELEASE, R_DIST, NROOTS };

static int trigger_active(int st)
{
    return st == TORSIO_AS_NORMAL || st == TORSIO_AS_HOLD || st == TORSIO_AS_RAMP_UP;
}

static int roots(sunrealtype t, N_Vector yv, sunrealtype *g, void *ud)
{
    run_ctx *c = ud;
    const sim_model *m = c->m;
    const double *y = N_VGetArrayPointer(yv);
    int st = m->as_state;
    /* The slip-velocity roots need only two states; the full model is evaluated only for the
     * optional acceleration trigger. */
    double slip = sim_as_slip(m, y);
    g[R_TRIG_W] = m->as_on && trigger_active(st) ? slip - m->as_wt : -1.0;
    g[R_TRIG_A] = -1.0;
    if (m->as_on && m->sc.as_use_accel && trigger_active(st)) {
        sim_aux a;
        if (sim_eval(m, t, y, NULL, &a) != 0)
            return 1;
        g[R_TRIG_A] = a.acc_meas - m->as_at;
    }
    g[R_RELEASE] =
        m->as_on && (st == TORSIO_AS_RAMP_DOWN || st == TORSIO_AS_ZERO) ? slip - m->as_wr : 1.0;
    g[R_DIST] = isfinite(m->x_next) ? y[X_X] - m->x_next : -1.0;
    return 0;
}

static void errh(int code, const char *module, const char *function, char *msg, void *ud)
{
    (void)code;
    run_ctx *c = ud;
    snprintf(c->err, sizeof c->err, "%s/%s: %s", module, function, msg);
}

/* ---- linear solver ------------------------------------------------------------------------
 * SUNDIALS' dense direct solver (SUNLinSol_Dense) with its back-substitution compiled here: the
 * same LU factorisation (SUNDlsMat_denseGETRF, called as SUNLinSol_Dense calls it) and the same
 * operations in the same order in the solve, so the same doubles; but the library's solve, built
 * for any machine without vectorisation, was 10 % of a seed-scenario run (~4 solves per step,
 * 19 x 19), and this one, whose inner loops the compiler vectorises, takes half that. */

typedef struct dls {
    sunindextype n;
    sunindextype *piv;
    sunindextype last;
} dls;

static SUNLinearSolver_Type dls_type(SUNLinearSolver S)
{
    (void)S;
    return SUNLINEARSOLVER_DIRECT;
}

static SUNLinearSolver_ID dls_id(SUNLinearSolver S)
{
    (void)S;
    return SUNLINEARSOLVER_CUSTOM;
}

static int dls_init(SUNLinearSolver S)
{
    ((dls *)S->content)->last = SUNLS_SUCCESS;
    return SUNLS_SUCCESS;
}

static int dls_setup(SUNLinearSolver S, SUNMatrix A)
{
    dls *c = S->content;
    sunindextype f = SUNDlsMat_denseGETRF(SUNDenseMatrix_Cols(A), SUNDenseMatrix_Rows(A),
                                          SUNDenseMatrix_Columns(A), c->piv);
    c->last = f;
    return f > 0 ? SUNLS_LUFACT_FAIL : SUNLS_SUCCESS;
}

/* SUNDlsMat_denseGETRS's operations, in its order. */
static int dls_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, sunrealtype tol)
{
    (void)tol;
    dls *c = S->content;
    const sunindextype n = c->n, *p = c->piv;
    sunrealtype **a = SUNDenseMatrix_Cols(A);
    sunrealtype *restrict v = N_VGetArrayPointer(x);
    const sunrealtype *bb = N_VGetArrayPointer(b);
    for (sunindextype k = 0; k < n; k++)
        v[k] = bb[k];
    for (sunindextype k = 0; k < n; k++) {
        sunindextype pk = p[k];
        if (pk != k) {
            sunrealtype t = v[k];
            v[k] = v[pk];
            v[pk] = t;
        }
    }
    for (sunindextype k = 0; k < n - 1; k++) {
        const sunrealtype *restrict col = a[k];
        const sunrealtype vk = v[k];
        for (sunindextype i = k + 1; i < n; i++)
            v[i] -= col[i] * vk;
    }
    for (sunindextype k = n - 1; k > 0; k--) {
        const sunrealtype *restrict col = a[k];
        v[k] /= col[k];
        const sunrealtype vk = v[k];
        for (sunindextype i = 0; i < k; i++)
            v[i] -= col[i] * vk;
    }
    v[0] /= a[0][0];
    c->last = SUNLS_SUCCESS;
    return SUNLS_SUCCESS;
}

static sunindextype dls_last(SUNLinearSolver S) { return ((dls *)S->content)->last; }

static int dls_free(SUNLinearSolver S)
{
    if (!S)
        return SUNLS_SUCCESS;
    if (S->content) {
        free(((dls *)S->content)->piv);
        free(S->content);
        S->content = NULL;
    }
    SUNLinSolFreeEmpty(S);
    return SUNLS_SUCCESS;
}

static SUNLinearSolver dls_new(sunindextype n, SUNContext ctx)
{
    SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
    dls *c = calloc(1, sizeof *c);
    if (!S || !c || !(c->piv = calloc((size_t)n, sizeof *c->piv))) {
        free(c);
        if (S)
            SUNLinSolFreeEmpty(S);
        return NULL;
    }
    c->n = n;
    S->content = c;
    S->ops->gettype = dls_type;
    S->ops->getid = dls_id;
    S->ops->initialize = dls_init;
    S->ops->setup = dls_setup;
    S->ops->solve = dls_solve;
    S->ops->lastflag = dls_last;
    S->ops->free = dls_free;
    return S;
}

/* ---- vector operations ----------------------------------------------------------------------
 * Two fused operations of the serial N_Vector, CVODE's most used (the Nordsieck history in the
 * predictor and in every interpolated output; 9 % of a seed-scenario run), compiled here with the
 * serial vector's operations in its order, special cases included, so the same doubles: the
 * library's loops over the 19 states are not vectorised. */

static int nv_lincomb(int nvec, sunrealtype *c, N_Vector *X, N_Vector z)
{
    if (nvec < 1)
        return -1;
    if (nvec == 1) {
        N_VScale_Serial(c[0], X[0], z);
        return 0;
    }
    if (nvec == 2) {
        N_VLinearSum_Serial(c[0], X[0], c[1], X[1], z);
        return 0;
    }
    const sunindextype n = NV_LENGTH_S(z);
    sunrealtype *restrict zd = NV_DATA_S(z);
    if (X[0] == z) {
        const sunrealtype c0 = c[0];
        if (c0 != 1.0) /* z = z + sum c_i X_i needs no scaling (x * 1 is x exactly) */
            for (sunindextype j = 0; j < n; j++)
                zd[j] *= c0;
    } else {
        const sunrealtype *restrict xd = NV_DATA_S(X[0]);
        const sunrealtype c0 = c[0];
        for (sunindextype j = 0; j < n; j++)
            zd[j] = c0 * xd[j];
    }
    for (int i = 1; i < nvec; i++) {
        const sunrealtype *restrict xd = NV_DATA_S(X[i]);
        const sunrealtype ci = c[i];
        for (sunindextype j = 0; j < n; j++)
            zd[j] += ci * xd[j];
    }
    return 0;
}

static int nv_scaleaddmulti(int nvec, sunrealtype *a, N_Vector x, N_Vector *Y, N_Vector *Z)
{
    if (nvec < 1)
        return -1;
    if (nvec == 1) {
        N_VLinearSum_Serial(a[0], x, 1.0, Y[0], Z[0]);
        return 0;
    }
    const sunindextype n = NV_LENGTH_S(x);
    const sunrealtype *restrict xd = NV_DATA_S(x);
    for (int i = 0; i < nvec; i++) {
        const sunrealtype ai = a[i];
        sunrealtype *restrict zd = NV_DATA_S(Z[i]);
        if (Y == Z) {
            for (sunindextype j = 0; j < n; j++)
                zd[j] += ai * xd[j];
        } else {
            const sunrealtype *restrict yd = NV_DATA_S(Y[i]);
            for (sunindextype j = 0; j < n; j++)
                zd[j] = ai * xd[j] + yd[j];
        }
    }
    return 0;
}

/* Serial vector with the two operations above (CVODE's clones inherit them). */
static void nv_fast(N_Vector v)
{
    N_VEnableFusedOps_Serial(v, SUNTRUE);
    v->ops->nvlinearcombination = nv_lincomb;
    v->ops->nvscaleaddmulti = nv_scaleaddmulti;
}

/* ---- events ------------------------------------------------------------------------------- */

/* Next distance (> x) where a Level schedule changes slope. */
static double next_distance(const sim_model *m, double x)
{
    double best = HUGE_VAL;
    if (m->sc.level_basis != TORSIO_BASIS_DISTANCE)
        return best;
    for (int w = 0; w < 2; w++)
        for (int k = 1; k < m->sc.n_points[w]; k++) {
            double e[2] = {m->sc.points[w][k].at, m->sc.points[w][k].at + m->sc.level_ramp};
            for (int j = 0; j < (m->sc.level_ramp > 0.0 ? 2 : 1); j++)
                if (e[j] > x + 1e-9 && e[j] < best)
                    best = e[j];
        }
    return best;
}

/* Next known event time (> t), HUGE_VAL if none. The run's end is not an event: stopping the
 * solver there would make the last steps (and so the samples before the end) depend on the
 * duration; the solver steps past it and the last samples are interpolated. */
static double next_time(const sim_model *m, double t)
{
    const double eps = 1e-12 * (1.0 + fabs(t));
    double best = HUGE_VAL;
    if (m->sc.level_basis == TORSIO_BASIS_TIME)
        for (int w = 0; w < 2; w++)
            for (int k = 1; k < m->sc.n_points[w]; k++) {
                double e[2] = {m->sc.points[w][k].at, m->sc.points[w][k].at + m->sc.level_ramp};
                for (int j = 0; j < (m->sc.level_ramp > 0.0 ? 2 : 1); j++)
                    if (e[j] > t + eps && e[j] < best)
                        best = e[j];
            }
    if (m->t_ramp_end > t + eps && m->t_ramp_end < best)
        best = m->t_ramp_end;
    if (m->as_timer > t + eps && m->as_timer < best)
        best = m->as_timer;
    return best;
}

typedef struct as_log {
    double first;
    int n;
    double times[TORSIO_SIM_MAX_DETECT];
    double min_torque;
} as_log;

/* Anti-slip: slip detected at t. */
static void as_trigger(sim_model *m, double t, as_log *log)
{
    if (log->n == 0)
        log->first = t;
    if (log->n < TORSIO_SIM_MAX_DETECT)
        log->times[log->n] = t;
    log->n++;
    m->as_state = TORSIO_AS_DELAY;
    m->as_timer = t + m->as_delay;
    /* During the reaction delay the command keeps doing what it did (limit unchanged). */
}

static void as_start_ramp_down(sim_model *m, double t, const sim_aux *a)
{
    m->as_state = TORSIO_AS_RAMP_DOWN;
    m->as_limited = 1;
    m->as_m0 = a->M_ref;
    m->as_slope = -m->as_rd;
    m->as_t0 = t;
    m->as_timer = a->M_ref > 0.0 ? t + a->M_ref / m->as_rd : t;
}

static void as_hold(sim_model *m, double t, const sim_aux *a)
{
    m->as_state = TORSIO_AS_HOLD;
    m->as_limited = 1;
    m->as_m0 = a->M_ref;
    m->as_slope = 0.0;
    m->as_t0 = t;
    m->as_timer = t + m->as_hold;
}

/* Handle supervisor timers due at t (state aux a at t). */
static void as_timer_due(sim_model *m, double t, const sim_aux *a)
{
    switch (m->as_state) {
    case TORSIO_AS_DELAY:
        as_start_ramp_down(m, t, a);
        if (a->slip_meas < m->as_wr)
            as_hold(m, t, a);
        break;
    case TORSIO_AS_RAMP_DOWN:
        m->as_state = TORSIO_AS_ZERO;
        m->as_m0 = 0.0;
        m->as_slope = 0.0;
        m->as_t0 = t;
        m->as_timer = HUGE_VAL;
        break;
    case TORSIO_AS_HOLD:
        m->as_state = TORSIO_AS_RAMP_UP;
        m->as_m0 = a->M_ref;
        m->as_slope = m->as_ru;
        m->as_t0 = t;
        m->as_timer = a->M_ref < m->M_target ? t + (m->M_target - a->M_ref) / m->as_ru : t;
        break;
    case TORSIO_AS_RAMP_UP:
        m->as_state = TORSIO_AS_NORMAL;
        m->as_limited = 0;
        m->as_timer = HUGE_VAL;
        break;
    default: m->as_timer = HUGE_VAL; break;
    }
}

/* ---- run ---------------------------------------------------------------------------------- */

/* Samples are staged frame by frame in a small block (L1/L2 resident) and written to the
 * post-processing block's channel arrays in runs of OB_BLOCK, so each array sees sequential
 * bursts instead of one store per sample across 29 arrays (which made the stores a tenth of the
 * run time). */
#define OB_BLOCK 256
#define OB_CH    29

typedef struct outbuf {
    sim_post *post;
    int64_t B;    /* post-processing block [frames] */
    int64_t fill; /* frames in the current post-processing block */
    int64_t k;    /* next sample */
    int nb;       /* staged frames */
    float blk[OB_BLOCK][OB_CH];
} outbuf;

static const int ob_map[OB_CH] = {
    TORSIO_CH_I1Q_REF, TORSIO_CH_I1D_REF, TORSIO_CH_V, TORSIO_CH_OMEGA_R, TORSIO_CH_OMEGA_G,
    TORSIO_CH_OMEGA_HS, TORSIO_CH_OMEGA_WL, TORSIO_CH_OMEGA_WR, TORSIO_CH_W_L, TORSIO_CH_W_R,
    TORSIO_CH_S_L, TORSIO_CH_S_R, TORSIO_CH_MU_L, TORSIO_CH_MU_R, TORSIO_CH_DMU_L, TORSIO_CH_DMU_R,
    TORSIO_CH_LEVEL_L, TORSIO_CH_LEVEL_R, TORSIO_CH_Q_L, TORSIO_CH_Q_R, TORSIO_CH_M_S,
    TORSIO_CH_M_M, TORSIO_CH_M_REF, TORSIO_CH_I1Q_TRUE, TORSIO_CH_I1D_TRUE, TORSIO_CH_F1,
    TORSIO_CH_ANTISLIP,
    /* Controller-frame currents (noise free) held here until post-processing replaces them
     * with what the ADC records. */
    TORSIO_CH_I1Q, TORSIO_CH_I1D};

static int flush(outbuf *o, char *msg, size_t len)
{
    float *const *cur = sim_post_cur(o->post);
    for (int c = 0; c < OB_CH; c++) {
        float *dst = cur[ob_map[c]] + o->fill;
        for (int j = 0; j < o->nb; j++)
            dst[j] = o->blk[j][c];
    }
    o->fill += o->nb;
    o->nb = 0;
    if (o->fill == o->B) {
        o->fill = 0;
        return sim_post_push(o->post, o->B, msg, len);
    }
    return 0;
}

static int emit(outbuf *o, const sim_model *m, double t, const double *y, char *msg, size_t len)
{
    sim_aux a;
    sim_eval(m, t, y, NULL, &a);
    float *b = o->blk[o->nb];
    const double v[OB_CH] = {a.i1q_ref,
                             a.i1d_ref,
                             y[X_V],
                             y[X_WR],
                             y[X_WG],
                             y[X_WHS],
                             y[X_WL],
                             y[X_WRW],
                             a.w[0],
                             a.w[1],
                             a.s[0],
                             a.s[1],
                             a.mu[0],
                             a.mu[1],
                             a.dmu[0],
                             a.dmu[1],
                             a.L[0],
                             a.L[1],
                             a.q[0],
                             a.q[1],
                             a.M_S,
                             a.M_M,
                             a.M_ref,
                             a.i1q_true,
                             a.i1d_true,
                             a.omega_k / (2.0 * M_PI),
                             (double)m->as_state,
                             a.i1q,
                             a.i1d};
    for (int c = 0; c < OB_CH; c++)
        b[c] = (float)v[c];
    o->k++;
    if (++o->nb == OB_BLOCK || o->fill + o->nb == o->B)
        return flush(o, msg, len);
    return 0;
}

/* The in-memory result: every block copied into the result's channel arrays. */
static int keep_sink(void *ud, int64_t k0, int64_t n, float *const *ch, char *msg, size_t len)
{
    (void)msg;
    (void)len;
    torsio_sim_result *r = ud;
    for (int c = 0; c < TORSIO_CH_COUNT; c++)
        if (r->data[c])
            memcpy(r->data[c] + k0, ch[c], (size_t)n * sizeof(float));
    return 0;
}

static void add_stats(void *mem, torsio_sim_stats *s)
{
    long v;
    if (CVodeGetNumSteps(mem, &v) == CV_SUCCESS)
        s->steps += v;
    if (CVodeGetNumRhsEvals(mem, &v) == CV_SUCCESS)
        s->rhs_evals += v;
    if (CVodeGetNumJacEvals(mem, &v) == CV_SUCCESS)
        s->jac_evals += v;
    if (CVodeGetNumLinRhsEvals(mem, &v) == CV_SUCCESS)
        s->rhs_evals_jac += v;
    if (CVodeGetNumNonlinSolvIters(mem, &v) == CV_SUCCESS)
        s->nonlin_iters += v;
    if (CVodeGetNumNonlinSolvConvFails(mem, &v) == CV_SUCCESS)
        s->nonlin_fails += v;
    if (CVodeGetNumErrTestFails(mem, &v) == CV_SUCCESS)
        s->err_fails += v;
    double h;
    if (CVodeGetLastStep(mem, &h) == CV_SUCCESS)
        s->last_step = h;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int torsio_sim_run(const torsio_drive *d, const torsio_scenario *sc, torsio_sim_result **out,
                   char *msg, size_t msg_len)
{
    return sim_run_core(d, sc, 1, NULL, NULL, out, msg, msg_len);
}

int sim_run_core(const torsio_drive *din, const torsio_scenario *sc, int keep_data,
                 sim_sink_fn sink, void *sink_ud, torsio_sim_result **out, char *msg,
                 size_t msg_len)
{
    if (!sc || !out) {
        sim_msg(msg, msg_len, "NULL argument");
        return TORSIO_SIM_ERR_ARG;
    }
    *out = NULL;
    torsio_drive ddef;
    if (!din) {
        torsio_drive_default(&ddef);
        din = &ddef;
    }
    char vm[300];
    if (torsio_drive_validate(din, vm, sizeof vm) != 0) {
        sim_msg(msg, msg_len, "drive: %s", vm);
        return TORSIO_SIM_ERR_DRIVE;
    }
    int rc = torsio_scenario_validate(sc, vm, sizeof vm);
    if (rc) {
        sim_msg(msg, msg_len, "scenario: %s", vm);
        return rc;
    }

    sim_blas_one_thread();
    double t0wall = now();
    sim_model *m = calloc(1, sizeof *m);
    torsio_sim_result *r = calloc(1, sizeof *r);
    outbuf ob;
    memset(&ob, 0, sizeof ob);
    SUNContext ctx = NULL;
    N_Vector y = NULL, atol = NULL, ytmp = NULL;
    SUNMatrix A = NULL;
    SUNLinearSolver LS = NULL;
    void *mem = NULL;
    run_ctx rctx;
    memset(&rctx, 0, sizeof rctx);
    as_log log;
    memset(&log, 0, sizeof log);
    log.first = NAN;
    if (!m || !r) {
        free(m);
        free(r);
        sim_msg(msg, msg_len, "out of memory");
        return TORSIO_SIM_ERR_NOMEM;
    }
    rc = sim_model_init(m, din, sc, msg, msg_len);
    if (rc) {
        free(m);
        free(r);
        return rc;
    }
    rctx.m = m;
    r->scenario = *sc;
    r->drive = *din;
    r->fs = sc->fs;
    r->frames = (int64_t)llround(sc->duration * sc->fs) + 1;
    r->antislip_detect_time = NAN;
    r->antislip_min_torque = NAN;
    size_t nf = (size_t)r->frames;
    if (keep_data) {
        /* One populated mapping for the channels, kept by the result. */
        size_t ch_bytes = (nf * sizeof(float) + 63) & ~(size_t)63;
        const int nch = sim_channels_computed(sc); /* the phase currents only when asked */
        r->priv_bytes = ch_bytes * (size_t)nch;
        r->priv_block = sim_map(r->priv_bytes);
        if (!r->priv_block) {
            rc = TORSIO_SIM_ERR_NOMEM;
            sim_msg(msg, msg_len, "out of memory for %lld frames", (long long)r->frames);
            goto cleanup;
        }
        for (int k = 0; k < nch; k++)
            r->data[k] = (float *)((char *)r->priv_block + (size_t)k * ch_bytes);
        sink = keep_sink;
        sink_ud = r;
    }
    ob.post = sim_post_new(m, r, &log.first, sink, sink_ud, msg, msg_len);
    if (!ob.post) {
        rc = TORSIO_SIM_ERR_DRIVE; /* or out of memory: the message says which */
        goto cleanup;
    }
    ob.B = sim_post_block_frames(ob.post);

    double y0[NX];
    rc = sim_initial_state(m, y0, msg, msg_len);
    if (rc)
        goto cleanup;
    {
        sim_aux a0;
        sim_eval(m, 0.0, y0, NULL, &a0);
        r->truth.static_axle_torque = a0.M_S;
    }
    r->energy.stored_start = sim_stored_energy(m, y0);
    m->x_next = next_distance(m, -1.0);

#define CK(call)                                                                                   \
    do {                                                                                           \
        int f_ = (call);                                                                           \
        if (f_ < 0) {                                                                              \
            sim_msg(msg, msg_len, "CVODE set-up failed in %s (%s)", #call,                         \
                    CVodeGetReturnFlagName(f_));                                                   \
            rc = TORSIO_SIM_ERR_SOLVER;                                                            \
            goto cleanup;                                                                          \
        }                                                                                          \
    } while (0)

    if (SUNContext_Create(NULL, &ctx) != 0 || !ctx) {
        sim_msg(msg, msg_len, "SUNContext_Create failed");
        rc = TORSIO_SIM_ERR_SOLVER;
        goto cleanup;
    }
    const sunindextype nx = m->nx;
    y = N_VNew_Serial(nx, ctx);
    atol = N_VNew_Serial(nx, ctx);
    ytmp = N_VNew_Serial(nx, ctx);
    A = SUNDenseMatrix(nx, nx, ctx);
    mem = CVodeCreate(CV_BDF, ctx);
    if (!y || !atol || !ytmp || !A || !mem) {
        sim_msg(msg, msg_len, "out of memory for the solver");
        rc = TORSIO_SIM_ERR_NOMEM;
        goto cleanup;
    }
    LS = dls_new(nx, ctx);
    if (!LS) {
        sim_msg(msg, msg_len, "out of memory for the linear solver");
        rc = TORSIO_SIM_ERR_SOLVER;
        goto cleanup;
    }
    memcpy(N_VGetArrayPointer(y), y0, (size_t)nx * sizeof(double));
    /* Fused vector operations: CVODE's many short (19-element) vector operations become fewer
     * calls; the clones CVODE makes inherit the setting. */
    nv_fast(y);
    nv_fast(ytmp);
    {
        /* Absolute tolerances per state, scaled to each state's natural size at rtol 1e-5: the
         * twists to ~1e-4 of the twist of 1 kN m, speeds to 1e-5 rad/s, fluxes to 1e-5 Wb. */
        double *at = N_VGetArrayPointer(atol);
        double s = sc->rtol / 1e-5;
        const torsio_drive *d = din;
        const double tw = 0.1; /* [N m] equivalent torque */
        at[X_TG] = tw / d->c_G;
        at[X_TCR] = tw / d->c_Cr;
        at[X_TCL] = tw / d->c_Cl;
        at[X_TS] = tw / d->c_S;
        for (int k = X_WR; k <= X_WRW; k++)
            at[k] = 1e-5;
        at[X_V] = 1e-6;
        if (nx > X_X)
            at[X_X] = 1e-3;
        if (nx > X_VREF)
            at[X_VREF] = 1e-6;
        for (int k = X_P1D; k <= X_P2Q; k++)
            at[k] = 1e-5;
        at[X_ID] = at[X_IQ] = 1e-3;
        at[X_PH] = 1e-5;
        at[X_WM] = 1e-5;
        if (nx == NX)
            at[X_EM] = at[X_ED] = at[X_EA] = 1.0; /* [J] */
        for (int k = 0; k < nx; k++)
            at[k] *= s;
    }
    CK(CVodeInit(mem, rhs, 0.0, y));
    CK(CVodeSVtolerances(mem, sc->rtol, atol));
    CK(CVodeSetUserData(mem, &rctx));
    CK(CVodeSetErrHandlerFn(mem, errh, &rctx));
    CK(CVodeSetLinearSolver(mem, LS, A));
    CK(CVodeSetMaxNumSteps(mem, 200000));
    CK(CVodeSetMaxErrTestFails(mem, 20));
    CK(CVodeSetMaxConvFails(mem, 20));
    /* Linear-solver set-up every 50 steps instead of 20: the iteration matrix changes slowly
     * (the model is mildly nonlinear) and this saved ~15 % of the run time. */
    CK(CVodeSetLSetupFrequency(mem, 50));
    if (sc->max_step > 0.0)
        CK(CVodeSetMaxStep(mem, sc->max_step));
    CK(CVodeRootInit(mem, NROOTS, roots));
    {
        int dir[NROOTS] = {1, 1, -1, 1};
        CK(CVodeSetRootDirection(mem, dir));
    }
    CK(CVodeSetNoInactiveRootWarn(mem));

    const double T = (double)(r->frames - 1) / sc->fs;
    /* Step budget: 25 times what the seed scenario needs per simulated second (~2 100), so that a
     * drive with an absurdly stiff, undamped element fails with a message instead of running for
     * hours. */
    const double max_steps = 1e5 + 5e4 * sc->duration;
    double nstep_total = 0.0;
    double t = 0.0;
#define EMIT(t_, y_)                                                                               \
    do {                                                                                           \
        if ((rc = emit(&ob, m, (t_), (y_), msg, msg_len)) != 0)                                    \
            goto cleanup;                                                                          \
    } while (0)
    EMIT(0.0, y0);
    while (t < T && ob.k < r->frames) {
        double tstop = next_time(m, t);
        /* CVODE sizes the first step after (re)initialisation from tout - t: a horizon that does
         * not depend on the duration keeps the steps, and so the samples, of a run's first T
         * seconds the same whatever its length. */
        double tout = tstop < t + 1.0 ? tstop : t + 1.0;
        if (isfinite(tstop))
            CK(CVodeSetStopTime(mem, tstop));
        else
            CK(CVodeSetStopTime(mem, t + 1e9));
        for (;;) {
            double tret;
            int flag = CVode(mem, tout, y, &tret, CV_ONE_STEP);
            if (flag >= 0 && ++nstep_total > max_steps) {
                sim_msg(
                    msg, msg_len,
                    "solver failed at t = %.6f s: more than %.0f steps (%.0f per simulated "
                    "second): the drive or the solver settings need smaller steps than the budget",
                    tret, max_steps, max_steps / sc->duration);
                rc = TORSIO_SIM_ERR_SOLVER;
                goto cleanup;
            }
            if (flag < 0) {
                sim_msg(msg, msg_len, "solver failed at t = %.6f s: %s%s%s", tret,
                        CVodeGetReturnFlagName(flag), rctx.err[0] ? ": " : "", rctx.err);
                rc = TORSIO_SIM_ERR_SOLVER;
                goto cleanup;
            }
            while (ob.k < r->frames) {
                double tk = (double)ob.k / sc->fs;
                if (tk > tret)
                    break;
                if (CVodeGetDky(mem, tk, 0, ytmp) != CV_SUCCESS) {
                    sim_msg(msg, msg_len, "interpolation failed at t = %.6f s", tk);
                    rc = TORSIO_SIM_ERR_SOLVER;
                    goto cleanup;
                }
                EMIT(tk, N_VGetArrayPointer(ytmp));
            }
            if (ob.k >= r->frames) { /* past the end: the last samples are out */
                t = tret;
                add_stats(mem, &r->stats);
                break;
            }
            if (flag == CV_ROOT_RETURN || flag == CV_TSTOP_RETURN || tret >= tstop) {
                t = tret;
                add_stats(mem, &r->stats);
                double *yy = N_VGetArrayPointer(y);
                sim_aux a;
                double yd[NX];
                sim_eval(m, t, yy, yd, &a);
                if (flag == CV_ROOT_RETURN) {
                    int found[NROOTS];
                    CK(CVodeGetRootInfo(mem, found));
                    r->stats.roots++;
                    if ((found[R_TRIG_W] || found[R_TRIG_A]) && trigger_active(m->as_state))
                        as_trigger(m, t, &log);
                    else if (found[R_RELEASE] &&
                             (m->as_state == TORSIO_AS_RAMP_DOWN || m->as_state == TORSIO_AS_ZERO))
                        as_hold(m, t, &a);
                    if (found[R_DIST])
                        m->x_next = next_distance(m, yy[X_X]);
                    if (m->as_state == TORSIO_AS_DELAY && m->as_delay <= 0.0)
                        as_timer_due(m, t, &a);
                } else {
                    if (m->as_timer <= t + 1e-12 * (1.0 + t))
                        as_timer_due(m, t, &a);
                    /* A zero-length follow-up (e.g. delay 0 then release) */
                    sim_eval(m, t, yy, yd, &a);
                    if (m->as_timer <= t + 1e-12 * (1.0 + t))
                        as_timer_due(m, t, &a);
                }
                if (t < T) {
                    CK(CVodeReInit(mem, t, y));
                    r->stats.reinits++;
                }
                break;
            }
        }
    }
    /* Samples at the very end (rounding of T) */
    while (ob.k < r->frames)
        EMIT((double)ob.k / sc->fs, N_VGetArrayPointer(y));
    if ((ob.nb > 0 && (rc = flush(&ob, msg, msg_len)) != 0) ||
        (ob.fill > 0 && (rc = sim_post_push(ob.post, ob.fill, msg, msg_len)) != 0))
        goto cleanup;
    {
        /* the state at the end of the run, interpolated in the last step */
        if (t > T && CVodeGetDky(mem, T, 0, ytmp) == CV_SUCCESS)
            N_VScale(1.0, ytmp, y);
        const double *yy = N_VGetArrayPointer(y);
        r->energy.work_motor = nx == NX ? yy[X_EM] : NAN;
        r->energy.dissipated = nx == NX ? yy[X_ED] : NAN;
        r->energy.contact = nx == NX ? yy[X_EA] : NAN;
        r->energy.stored_end = sim_stored_energy(m, yy);
    }
    r->antislip_detect_time = log.first;
    r->n_detect = log.n < TORSIO_SIM_MAX_DETECT ? log.n : TORSIO_SIM_MAX_DETECT;
    memcpy(r->detect_time, log.times, sizeof log.times);
    r->stats.wall = now() - t0wall;

    rc = sim_post_finish(ob.post, msg, msg_len);

cleanup:
    if (mem)
        CVodeFree(&mem);
    if (LS)
        SUNLinSolFree(LS);
    if (A)
        SUNMatDestroy(A);
    if (y)
        N_VDestroy(y);
    if (atol)
        N_VDestroy(atol);
    if (ytmp)
        N_VDestroy(ytmp);
    if (ctx)
        SUNContext_Free(&ctx);
    sim_post_free(ob.post);
    sim_model_free(m);
    free(m);
    if (rc) {
        torsio_sim_result_free(r);
        return rc;
    }
    *out = r;
    return 0;
}
