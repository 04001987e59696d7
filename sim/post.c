/* Post-processing of an integrated run in blocks (docs/model.md §5 and §7), as the integration
 * delivers them, so a run of any length needs the memory of two blocks: what the sensors record
 * (current noise, ADC quantisation, interference lines at multiples of 6 f1 with the stator phase
 * integrated from the frame frequency, stationary lines, phase sensor errors, pulse-counting
 * encoder behind the measured-speed lag), computed causally as each block completes; and the
 * non-causal ground truth, one block later when its 0.5 s look-ahead has arrived: zero-phase
 * band-pass of the axle torque around the predicted wheelset mode (torsio_modes_compute) by FFTW
 * over the block and 0.5 s either side (overlap-save), envelope and instantaneous frequency from
 * the analytic signal, the torsion and slip labels by streaming interval mergers, and the summary
 * figures from running sums (no second pass). */
#include "sim_internal.h"
#include "torsio/modes.h"

#include <complex.h>
#include <fftw3.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define GAP_MERGE 0.020 /* intervals closer than this are one event [s] */
#define NHIST     4     /* band-pass histories: M_S, i1q, i1d, i1q less the reference's response */
#define NENV      5 /* envelope arrays: M_S, its frequency, i1q, i1d, i1q less the reference's */

static double bandgain(double f, double f0, double half, double taper)
{
    double x = fabs(f - f0);
    if (x <= half)
        return 1.0;
    if (taper > 0.0 && x < half + taper)
        return 0.5 * (1.0 + cos(M_PI * (x - half) / taper));
    return 0.0;
}

/* The predicted wheelset mode (free wheels, torque-source motor) and the i1q transfer of the
 * electrical model, cached for the last drive: LAPACK (OpenBLAS) wakes its thread pool on every
 * call, which cost as much CPU as the rest of the post-processing. */
static pthread_mutex_t modes_mutex = PTHREAD_MUTEX_INITIALIZER;

/* OpenBLAS (behind LAPACKE) runs dgeev on a pool of spinning worker threads by default: on a
 * two-core machine they took the second core and the first call cost more than the rest of the
 * post-processing. The simulator needs one thread (several runs in parallel are the way to use
 * more cores), so it asks OpenBLAS for one, if OpenBLAS is the LAPACK in the process (weak
 * references: with another BLAS, or none linked, nothing is called). OPENBLAS_NUM_THREADS set by
 * the user is respected. Asking is not enough: OpenBLAS starts its workers when it is loaded,
 * before main, and each spins in sched_yield for its timeout (2^28 cycles, ~0.1 s) waiting for
 * work that never comes (a third of the CPU time of `torsio sim -o seed.flac`, most of it system
 * time, and a competitor for the core under taskset), so the idle pool is also shut down. It
 * would be started again by a call that wanted more than one thread, which no caller makes. */
extern void openblas_set_num_threads(int) __attribute__((weak));
extern int blas_thread_shutdown_(void) __attribute__((weak));
static pthread_once_t blas_once = PTHREAD_ONCE_INIT;
static void blas_one_thread(void)
{
    if (openblas_set_num_threads && !getenv("OPENBLAS_NUM_THREADS")) {
        openblas_set_num_threads(1);
        if (blas_thread_shutdown_)
            blas_thread_shutdown_();
    }
}
void sim_blas_one_thread(void) { pthread_once(&blas_once, blas_one_thread); }
static struct {
    int valid;
    torsio_drive d;
    double f0, fp, iq;
} modes_cache;

/* The wheelset mode f0 and, when it is mixed (docs/model.md §6.1: at an avoided crossing the
 * axle's strain energy is split between two branches, neither holding over 1/2), the other
 * branch fp (else NaN): both are axle torsion of comparable share, so the torsion band covers
 * both. */
static int predicted_mode(const torsio_drive *d, double *f0, double *fp, double *iq, char *msg,
                          size_t len)
{
    pthread_mutex_lock(&modes_mutex);
    if (modes_cache.valid && memcmp(&modes_cache.d, d, sizeof *d) == 0) {
        *f0 = modes_cache.f0;
        *fp = modes_cache.fp;
        *iq = modes_cache.iq;
        pthread_mutex_unlock(&modes_mutex);
        return 0;
    }
    pthread_mutex_unlock(&modes_mutex);
    sim_blas_one_thread();
    torsio_modes md;
    if (torsio_modes_compute(d, NULL, &md, msg, len) != 0)
        return -1;
    if (md.wheelset < 0) {
        sim_msg(msg, len, "overdamped or absent");
        return -1;
    }
    *f0 = md.mode[md.wheelset].freq;
    const int pt = torsio_modes_partner(&md);
    *fp = torsio_modes_mixed(&md) && pt >= 0 ? md.mode[pt].freq : NAN;
    torsio_op op;
    torsio_op_free(&op);
    op.electrical = 1;
    torsio_modes me;
    *iq =
        torsio_modes_compute(d, &op, &me, NULL, 0) == 0 && me.wheelset >= 0 ? me.iq_per_axle : NAN;
    pthread_mutex_lock(&modes_mutex);
    modes_cache.d = *d;
    modes_cache.f0 = *f0;
    modes_cache.fp = *fp;
    modes_cache.iq = *iq;
    modes_cache.valid = 1;
    pthread_mutex_unlock(&modes_mutex);
    return 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int cmp_label(const void *a, const void *b)
{
    const torsio_sim_label *x = a, *y = b;
    if (x->start_sample != y->start_sample)
        return x->start_sample < y->start_sample ? -1 : 1;
    return x->kind - y->kind;
}

static double quantise(double x, int bits, double range)
{
    if (bits <= 0)
        return x;
    double lsb = 2.0 * range / ldexp(1.0, bits);
    double q = nearbyint(x / lsb) * lsb;
    if (q > range - lsb)
        q = range - lsb;
    if (q < -range)
        q = -range;
    return q;
}

/* ---- streaming interval merger (labels) ---------------------------------------------------- */

/* Runs of flagged samples closer than GAP_MERGE are one interval; fed sample by sample. */
typedef struct merger {
    int kind, open;
    int64_t s, e; /* current interval [s, e) */
    int64_t gap;
} merger;

static int label_add(sim_post *p, int kind, int64_t s, int64_t e);

static int merge_flag(sim_post *p, merger *g, int64_t k)
{
    if (g->open && k - g->e < g->gap) {
        g->e = k + 1;
        return 0;
    }
    int rc = g->open ? label_add(p, g->kind, g->s, g->e) : 0;
    g->open = 1;
    g->s = k;
    g->e = k + 1;
    return rc;
}

static int merge_end(sim_post *p, merger *g)
{
    int rc = g->open ? label_add(p, g->kind, g->s, g->e) : 0;
    g->open = 0;
    return rc;
}

/* ---- the post-processing state -------------------------------------------------------------- */

#define RES_CAP ((size_t)1 << 17) /* (envelope, frequency) pairs kept for the mode frequency */

struct sim_post {
    const sim_model *m;
    torsio_sim_result *r;
    sim_sink_fn sink;
    void *sink_ud;
    const double *detect_first; /* the integration's first protection detection [s] (NaN) */
    int64_t n, B, P, N;         /* frames, block, look-ahead (either side), FFT size */
    double fs;
    void *arena; /* the block arrays below, one mapping */
    size_t arena_bytes;
    /* blocks: cur is filled by the integration, pend waits for its look-ahead */
    float *blk[2][TORSIO_CH_COUNT];
    int cur;
    int64_t cur_k0, cur_n, pend_k0, pend_n;
    int have_pend;
    /* causal sensor state */
    int started;
    double g, ph; /* stator phase, rotor angle [rad] */
    float f1_prev, wR_prev;
    sim_rng rn, rl, re;
    double complex rq[TORSIO_SIM_MAX_LINES], rd[TORSIO_SIM_MAX_LINES];
    double st_q[TORSIO_SIM_MAX_STAT], st_d[TORSIO_SIM_MAX_STAT];
    int sens_err;
    int want_ph;  /* the phase-current channels are computed */
    double z_rms; /* their zero-sequence noise [A] */
    sim_rng rz;   /* its generator (its own stream: the other channels do not change) */
    int64_t W;
    double cpr, phi0, phi_w, held, filt, a_enc;
    double sum_i1;
    /* slip labels */
    double peak_w, cL[2], cv[2], cs[2];
    merger slip, tors;
    int lab_cap;
    /* drop transient */
    float level0[2];
    double td; /* first Level change [s] (NaN until seen) */
    /* history of the noise-free axle torque, i1q, i1d and i1q less the loop's response to its
     * reference (below) for the band-pass: samples [h_k0, h_k0 + h_n); before the record the
     * first value, after it the last, is held */
    double *hist[NHIST];
    double ref_y, ref_x; /* the loop's response to i1q* (w_c / (s + w_c)) and the last i1q* */
    double ref_c;        /* its Tustin coefficient w_c / f_s */
    int64_t h_k0, h_n, h_cap;
    double *seg, *env4; /* FFT input; NENV envelope arrays of B */
    fftw_complex *X, *Z;
    double *gain; /* 2 G(f) / N per bin k of the torsion band, [kl, kh] */
    long kl, kh;
    double f0;
    /* torsion summaries */
    double peak;
    int64_t kp;
    double sm, sq, sd; /* sums of the M_S, i1q, i1d band envelopes where the label is on */
    double sqm;        /* and of i1q less the loop's response to i1q* */
    double *res_env, *res_frq;
    int64_t *res_k;
    size_t res_n;
    int64_t res_stride;
    double mn_ref; /* lowest M_ref after the first detection */
};

static int label_add(sim_post *p, int kind, int64_t s, int64_t e)
{
    torsio_sim_result *r = p->r;
    if (r->n_labels == p->lab_cap) {
        int nc = p->lab_cap ? 2 * p->lab_cap : 16;
        torsio_sim_label *nl = realloc(r->labels, (size_t)nc * sizeof *nl);
        if (!nl)
            return -1;
        r->labels = nl;
        p->lab_cap = nc;
    }
    torsio_sim_label *l = &r->labels[r->n_labels++];
    l->kind = kind;
    l->start_sample = s;
    l->end_sample = e;
    l->start = (double)s / r->fs;
    l->end = (double)e / r->fs;
    return 0;
}

static size_t arena_round(size_t bytes) { return (bytes + 63) & ~(size_t)63; }

int64_t sim_post_block_frames(const sim_post *p) { return p->B; }

float *const *sim_post_cur(sim_post *p) { return p->blk[p->cur]; }

void sim_post_free(sim_post *p)
{
    if (!p)
        return;
    sim_unmap(p->arena, p->arena_bytes);
    free(p->gain);
    free(p->res_env);
    free(p->res_frq);
    free(p->res_k);
    free(p);
}

sim_post *sim_post_new(const sim_model *m, torsio_sim_result *r, const double *detect_first,
                       sim_sink_fn sink, void *ud, char *msg, size_t len)
{
    sim_post *p = calloc(1, sizeof *p);
    if (!p) {
        sim_msg(msg, len, "out of memory");
        return NULL;
    }
    const torsio_scenario *sc = &m->sc;
    p->m = m;
    p->r = r;
    p->sink = sink;
    p->sink_ud = ud;
    p->detect_first = detect_first;
    p->n = r->frames;
    p->fs = r->fs;
    /* Band-pass look-ahead 0.5 s either side (the torsion band's impulse response, with 5 Hz
     * raised-cosine edges, has decayed far below the float resolution of the envelope by then),
     * FFT of N = 2^k >= 4 P samples, blocks of B = N - 2 P >= 2 P samples (at 5 kHz: 16384 and
     * 11384, 2.28 s). */
    p->P = (int64_t)ceil(0.5 * p->fs);
    p->N = 1;
    while (p->N < 4 * p->P)
        p->N *= 2;
    p->B = p->N - 2 * p->P;
    double f0, fp, iq_pred;
    char mm[200];
    if (predicted_mode(&m->d, &f0, &fp, &iq_pred, mm, sizeof mm) != 0) {
        sim_msg(msg, len, "no wheelset mode for this drive: %s", mm);
        free(p);
        return NULL;
    }
    p->f0 = f0;
    r->truth.mode_freq_pred = f0;
    r->truth.iq_per_axle_pred = iq_pred;
    r->truth.mode_partner_pred = fp;
    /* Every block array in one mapping (4.6 MB at 5 kHz: huge pages, reused by the next run of
     * the process, run.c), each array 64-byte aligned (FFTW's new-array execute). */
    p->h_cap = 2 * p->B + 3 * p->P;
    const size_t a_blk = arena_round((size_t)p->B * sizeof(float));
    const size_t a_hist = arena_round((size_t)p->h_cap * sizeof(double));
    const size_t a_seg = arena_round((size_t)p->N * sizeof(double));
    const size_t a_env = arena_round((size_t)p->B * NENV * sizeof(double));
    const size_t a_X = arena_round((size_t)(p->N / 2 + 1) * sizeof(fftw_complex));
    const size_t a_Z = arena_round((size_t)p->N * sizeof(fftw_complex));
    /* the phase-current blocks only when they are asked for (NULL otherwise) */
    p->want_ph = sim_want_phases(sc);
    const int nch = sim_channels_computed(sc);
    p->arena_bytes = 2 * (size_t)nch * a_blk + NHIST * a_hist + a_seg + a_env + a_X + a_Z;
    p->arena = sim_map(p->arena_bytes);
    int ok = p->arena != NULL;
    if (ok) {
        char *a = p->arena;
        for (int b = 0; b < 2; b++)
            for (int c = 0; c < nch; c++, a += a_blk)
                p->blk[b][c] = (float *)(void *)a;
        for (int c = 0; c < NHIST; c++, a += a_hist)
            p->hist[c] = (double *)(void *)a;
        p->seg = (double *)(void *)a;
        a += a_seg;
        p->env4 = (double *)(void *)a;
        a += a_env;
        p->X = (fftw_complex *)(void *)a;
        a += a_X;
        p->Z = (fftw_complex *)(void *)a;
    }
    /* the torsion band: torsion_band either side of the wheelset mode, or of both branches of a
     * mixed one (its centre fc between them, its half width widened by half their distance) */
    double fc = f0, half = sc->torsion_band;
    if (isfinite(fp)) {
        fc = 0.5 * (f0 + fp);
        half += 0.5 * fabs(f0 - fp);
    }
    double W = half + 5.0;
    p->kl = (long)ceil((fc - W) * (double)p->N / p->fs);
    p->kh = (long)floor((fc + W) * (double)p->N / p->fs);
    if (p->kl < 1)
        p->kl = 1;
    if (p->kh > (long)(p->N / 2) - 1)
        p->kh = (long)(p->N / 2) - 1;
    p->gain = malloc((size_t)(p->kh >= p->kl ? p->kh - p->kl + 1 : 1) * sizeof(double));
    ok &= p->seg && p->env4 && p->X && p->Z && p->gain;
    if (!ok) {
        sim_msg(msg, len, "out of memory for the post-processing blocks");
        sim_post_free(p);
        return NULL;
    }
    for (long k = p->kl; k <= p->kh; k++)
        p->gain[k - p->kl] =
            2.0 * bandgain((double)k * p->fs / (double)p->N, fc, half, 5.0) / (double)p->N;
    /* sensors */
    sim_rng_seed(&p->rn, sc->seed, 2);
    sim_rng_seed(&p->rl, sc->seed, 3);
    sim_rng_seed(&p->re, sc->seed, 4);
    sim_rng_seed(&p->rz, sc->seed, 6);
    /* Phase-sensor noise: i.i.d. per phase with rms noise_A sqrt(3/2), so that its Park
     * transform is the i1q/i1d channels' own noise (noise_A per axis); its stator-frame part is
     * that noise rotated back, its zero-sequence part (rms noise_A / sqrt 2, which the 3-phase
     * Clarke transform removes) is drawn here. */
    p->z_rms = sc->noise_A / sqrt(2.0);
    double ph_q[TORSIO_SIM_MAX_LINES], ph_d[TORSIO_SIM_MAX_LINES];
    for (int j = 0; j < TORSIO_SIM_MAX_LINES; j++) {
        ph_q[j] = 2.0 * M_PI * sim_rng_uniform(&p->rl);
        ph_d[j] = 2.0 * M_PI * sim_rng_uniform(&p->rl);
    }
    for (int j = 0; j < TORSIO_SIM_MAX_LINES; j++) {
        p->rq[j] = cexp(I * ph_q[j]);
        p->rd[j] = cexp(I * ph_d[j]);
    }
    /* Stationary lines: fixed frequency in i1q and i1d, phases from their own stream (so adding
     * one changes nothing else of the run). */
    sim_rng rs;
    sim_rng_seed(&rs, sc->seed, 5);
    for (int j = 0; j < sc->n_stat; j++) {
        p->st_q[j] = sim_rng_uniform(&rs);
        p->st_d[j] = sim_rng_uniform(&rs);
    }
    const double *og = sc->offset_A, *gg = sc->gain_err;
    p->sens_err = og[0] != 0.0 || og[1] != 0.0 || og[2] != 0.0 || gg[0] != 0.0 || gg[1] != 0.0 ||
                  gg[2] != 0.0;
    p->cpr = 4.0 * sc->enc_ppr;
    p->phi0 = 2.0 * M_PI * sim_rng_uniform(&p->re);
    p->W = (int64_t)llround(sc->enc_window * p->fs);
    if (p->W < 1)
        p->W = 1;
    p->a_enc = m->tau > 0.0 ? exp(-1.0 / (p->fs * m->tau)) : 0.0;
    p->peak_w = -HUGE_VAL;
    p->cL[0] = p->cL[1] = p->cv[0] = p->cv[1] = NAN;
    int64_t gap = (int64_t)(GAP_MERGE * p->fs);
    p->slip = (merger){TORSIO_LABEL_SLIP, 0, 0, 0, gap};
    p->tors = (merger){TORSIO_LABEL_TORSION, 0, 0, 0, gap};
    p->td = NAN;
    p->res_stride = 1;
    p->mn_ref = HUGE_VAL;
    p->cur = 0;
    r->truth.diq_drop = r->truth.did_drop = NAN;
    r->truth.t_diq_drop = r->truth.t_did_drop = NAN;
    return p;
}

/* The causal part of a block as soon as it is complete: the sensors (§5: noise, ADC,
 * interference lines with the stator phase integrated from the frame frequency, phase sensor
 * errors, the pulse-counting encoder), the slip flags and labels, the first Level change. The
 * noise-free controller-frame currents and the axle torque go to the band-pass history. */
static int causal(sim_post *p, float *const *D, int64_t k0, int64_t nb)
{
    const sim_model *m = p->m;
    const torsio_scenario *sc = &m->sc;
    const double fs = p->fs, dt = 1.0 / fs;
    const double h3 = 0.5 * sqrt(3.0);
    const double *og = sc->offset_A, *gg = sc->gain_err;
    if (!p->started) {
        p->started = 1;
        p->f1_prev = D[TORSIO_CH_F1][0];
        p->wR_prev = D[TORSIO_CH_OMEGA_R][0];
        p->held = p->filt = D[TORSIO_CH_OMEGA_R][0];
        p->level0[0] = D[TORSIO_CH_LEVEL_L][0];
        p->level0[1] = D[TORSIO_CH_LEVEL_R][0];
        /* the band-pass sees the first value held before the record */
        p->h_k0 = -p->P;
        p->h_n = p->P;
        p->ref_y = p->ref_x = D[TORSIO_CH_I1Q_REF][0]; /* the loop settled on the first i1q* */
        p->ref_c = 2.0 * M_PI * m->f_bw / fs;
        for (int c = 0; c < NHIST; c++) {
            double x0 = c == 0   ? D[TORSIO_CH_M_S][0]
                        : c == 1 ? D[TORSIO_CH_I1Q][0]
                        : c == 2 ? D[TORSIO_CH_I1D][0]
                                 : D[TORSIO_CH_I1Q][0] - p->ref_y;
            for (int64_t j = 0; j < p->P; j++)
                p->hist[c][j] = x0;
        }
    }
    double *hM = p->hist[0] + p->h_n, *hq = p->hist[1] + p->h_n, *hd = p->hist[2] + p->h_n;
    double *hm = p->hist[3] + p->h_n;
    for (int64_t j = 0; j < nb; j++) {
        int64_t k = k0 + j;
        float f1 = D[TORSIO_CH_F1][j], wR = D[TORSIO_CH_OMEGA_R][j];
        if (k > 0) {
            p->g += M_PI * dt * ((double)f1 + (double)p->f1_prev);
            p->ph += 0.5 * dt * ((double)wR + (double)p->wR_prev);
        }
        p->f1_prev = f1;
        p->wR_prev = wR;
        double iq = D[TORSIO_CH_I1Q][j], id = D[TORSIO_CH_I1D][j];
        const double iq_c = iq, id_c = id; /* controller frame, noise free */
        hM[j] = D[TORSIO_CH_M_S][j];
        hq[j] = iq;
        hd[j] = id;
        /* The closed loop passes its reference through C / Z = w_c / (s + w_c) (PI gains
         * sigma L1 w_c, Rs w_c; modes.c loop_response), by the trapezoidal rule: i1q less that is
         * the part the mechanics drive (docs/model.md §4.2), the reference's own band content
         * (the protection's cuts, demand steps) removed. */
        const double xr = D[TORSIO_CH_I1Q_REF][j], cr = p->ref_c;
        p->ref_y = ((2.0 - cr) * p->ref_y + cr * (xr + p->ref_x)) / (2.0 + cr);
        p->ref_x = xr;
        hm[j] = iq - p->ref_y;
        p->sum_i1 += hypot(id, iq);
        double complex e1 = cexp(I * p->g);
        if (p->sens_err) {
            double complex ab = (id + I * iq) * e1;
            double ia = creal(ab), ib = -0.5 * creal(ab) + h3 * cimag(ab);
            double ic = -0.5 * creal(ab) - h3 * cimag(ab);
            ia = (1.0 + gg[0]) * ia + og[0];
            ib = (1.0 + gg[1]) * ib + og[1];
            ic = (1.0 + gg[2]) * ic + og[2];
            double complex m2 =
                ((2.0 / 3.0) * (ia - 0.5 * (ib + ic)) + I * (ib - ic) / sqrt(3.0)) * conj(e1);
            id = creal(m2);
            iq = cimag(m2);
        }
        const double iq_s = iq, id_s = id; /* what the phase sensors' errors leave */
        iq += sc->noise_A * sim_rng_gauss(&p->rn);
        id += sc->noise_A * sim_rng_gauss(&p->rn);
        /* line j at (j + 1) 6 f1: powers of e^{j 6 gamma} */
        double complex ez2 = e1 * e1, z1 = ez2 * ez2 * ez2, z = z1;
        for (int q = 0; q < sc->n_lines; q++, z *= z1) {
            iq += sc->line_A[q] * cimag(z * p->rq[q]);
            id += sc->line_A[q] * cimag(z * p->rd[q]);
        }
        for (int q = 0; q < sc->n_stat; q++) {
            /* phase in cycles, reduced before scaling: exact over any run length */
            double cyc = fmod(sc->stat_hz[q] * ((double)k / fs), 1.0);
            iq += sc->stat_A[q] * sin(2.0 * M_PI * (cyc + p->st_q[q]));
            id += sc->stat_A[q] * sin(2.0 * M_PI * (cyc + p->st_d[q]));
        }
        if (p->want_ph) {
            /* The phase sensors (docs/model.md §5): the stator current vector (the controller
             * frame's currents turned by its angle) on the three phase axes, each phase's gain
             * error and offset, then the noise and lines added above in dq, turned back to the
             * stator frame (6 f1 lines: the inverter's 5 and 7 f1, ...), the zero-sequence noise
             * and the ADC per phase. Their Park transform with the angle g is iq, id above,
             * before the dq quantisation, to rounding. */
            double complex ab = (id_c + I * iq_c) * e1, pe = ((id - id_s) + I * (iq - iq_s)) * e1;
            const double ph[3] = {creal(ab), -0.5 * creal(ab) + h3 * cimag(ab),
                                  -0.5 * creal(ab) - h3 * cimag(ab)};
            const double pp[3] = {creal(pe), -0.5 * creal(pe) + h3 * cimag(pe),
                                  -0.5 * creal(pe) - h3 * cimag(pe)};
            double z0 = p->z_rms * sim_rng_gauss(&p->rz);
            for (int c = 0; c < 3; c++)
                D[TORSIO_CH_I1A + c][j] = (float)quantise(
                    (1.0 + gg[c]) * ph[c] + og[c] + pp[c] + z0, sc->adc_bits, sc->adc_range);
        }
        D[TORSIO_CH_I1Q][j] = (float)quantise(iq, sc->adc_bits, sc->adc_range);
        D[TORSIO_CH_I1D][j] = (float)quantise(id, sc->adc_bits, sc->adc_range);
        /* Encoder: quadrature counts of the rotor angle over a counting window, held, then the
         * controller's first-order speed filter; the count quantisation is what the recording
         * adds to the lagging speed the controller uses. */
        if (k % p->W == 0) {
            if (k >= p->W) {
                double c1 = floor((p->ph + p->phi0) * p->cpr / (2.0 * M_PI));
                double c0 = floor((p->phi_w + p->phi0) * p->cpr / (2.0 * M_PI));
                p->held = (c1 - c0) * 2.0 * M_PI / p->cpr * fs / (double)p->W;
            }
            p->phi_w = p->ph;
        }
        p->filt = p->a_enc * p->filt + (1.0 - p->a_enc) * p->held;
        D[TORSIO_CH_OMEGA_R_MEAS][j] = (float)(p->filt + sc->enc_noise * sim_rng_gauss(&p->re));
        /* §7 slip: some wheel's creep past the peak of its current mu(s, L). */
        int flag = 0;
        double v = D[TORSIO_CH_V][j];
        for (int w = 0; w < 2; w++) {
            double wv = D[TORSIO_CH_W_L + w][j];
            if (wv > p->peak_w)
                p->peak_w = wv;
            if (m->adhesion == TORSIO_SIM_ADH_NONE)
                continue;
            double L = D[TORSIO_CH_LEVEL_L + w][j];
            /* The peak depends on the Level and (Polach) on speed: cache it. */
            if (L != p->cL[w] ||
                (m->d.law == TORSIO_ADHESION_POLACH && fabs(v - p->cv[w]) > 0.05)) {
                torsio_adhesion_peak(&m->d, L, v, &p->cs[w], NULL);
                p->cL[w] = L;
                p->cv[w] = v;
            }
            if (fabs(D[TORSIO_CH_S_L + w][j]) > p->cs[w])
                flag = 1;
        }
        if (flag && merge_flag(p, &p->slip, k) != 0)
            return -1;
        if (isnan(p->td) && k > 0 &&
            (D[TORSIO_CH_LEVEL_L][j] != p->level0[0] || D[TORSIO_CH_LEVEL_R][j] != p->level0[1]))
            p->td = (double)(k - 1) / fs;
    }
    p->h_n += nb;
    return 0;
}

/* Band envelope (and frequency, if freq) of history channel c for the block [k0, k0 + nb): the
 * segment [k0 - P, k0 - P + N) detrended (the line through the means of its first and last
 * 10 ms), transformed, the analytic signal of the band taken back at full rate; the block is its
 * middle, P samples from either end, where the circular wrap has decayed. */
static int band_block(sim_post *p, int c, int64_t k0, int64_t nb, double *env, double *freq)
{
    const int64_t N = p->N, P = p->P;
    const double *x = p->hist[c] + (k0 - P - p->h_k0);
    int64_t mm = (int64_t)(0.01 * p->fs);
    if (mm < 1)
        mm = 1;
    double a = 0.0, b = 0.0;
    for (int64_t k = 0; k < mm; k++) {
        a += x[k];
        b += x[N - 1 - k];
    }
    a /= (double)mm;
    b /= (double)mm;
    /* the line through (mm/2, a) and (N - mm/2, b), near enough: through (0, a), (N - 1, b) */
    for (int64_t k = 0; k < N; k++)
        p->seg[k] = x[k] - (a + (b - a) * (double)k / (double)(N - 1));
    fftw_plan fw = sim_cached_plan(SIM_PLAN_R2C, (size_t)N, p->seg, p->X);
    fftw_plan bw = sim_cached_plan(SIM_PLAN_C2C_BACKWARD, (size_t)N, p->Z, p->Z);
    if (!fw || !bw)
        return -1;
    fftw_execute_dft_r2c(fw, p->seg, p->X);
    memset(p->Z, 0, (size_t)N * sizeof *p->Z);
    for (long k = p->kl; k <= p->kh; k++)
        p->Z[k] = p->gain[k - p->kl] * p->X[k];
    fftw_execute_dft(bw, p->Z, p->Z);
    const fftw_complex *z = p->Z + P;
    for (int64_t k = 0; k < nb; k++) {
        env[k] = cabs(z[k]);
        if (freq) /* central difference of the phase */
            freq[k] = carg(z[k + 1] * conj(z[k - 1])) * p->fs / (4.0 * M_PI);
    }
    return 0;
}

/* Extreme deviation of a 10 ms trailing mean within [t0, t0 + 0.15 s] from the mean over the
 * 50 ms before t0, from the history (which holds the 0.5 s around the block of t0). */
static void drop_transient(const sim_post *p, int c, double t0, double *dev, double *tdev)
{
    const double fs = p->fs;
    *dev = NAN;
    *tdev = NAN;
    int64_t k0 = (int64_t)llround(t0 * fs), nb = (int64_t)(0.05 * fs), na = (int64_t)(0.15 * fs);
    int64_t w = (int64_t)(0.01 * fs);
    if (w < 1)
        w = 1;
    if (k0 - nb < 0 || k0 + na >= p->n)
        return;
    const double *x = p->hist[c] - p->h_k0; /* x[k]: sample k */
    double base = 0.0;
    for (int64_t k = k0 - nb; k < k0; k++)
        base += x[k];
    base /= (double)nb;
    double best = 0.0;
    int64_t kb = k0;
    for (int64_t k = k0; k <= k0 + na; k++) {
        double s = 0.0;
        for (int64_t j = k - w + 1; j <= k; j++)
            s += x[j];
        double d = s / (double)w - base;
        if (fabs(d) > fabs(best)) {
            best = d;
            kb = k;
        }
    }
    *dev = best;
    *tdev = (double)kb / fs;
}

/* Keep (env, freq) at sample k for the mode frequency, if within 3 dB of the peak so far. The
 * peak only grows, so pairs below it are dropped when the store is full; if it is still more
 * than half full, every other stored sample is dropped and only every 2nd (4th, ...) sample is
 * kept from then on: the median stays that of a uniform subsample. */
static int reservoir(sim_post *p, int64_t k, double env, double freq)
{
    if (env < p->peak / sqrt(2.0) || k % p->res_stride != 0)
        return 0;
    if (!p->res_env) {
        p->res_env = malloc(RES_CAP * sizeof(double));
        p->res_frq = malloc(RES_CAP * sizeof(double));
        p->res_k = malloc(RES_CAP * sizeof(int64_t));
        if (!p->res_env || !p->res_frq || !p->res_k)
            return -1;
    }
    if (p->res_n == RES_CAP) {
        size_t q = 0;
        for (size_t j = 0; j < p->res_n; j++)
            if (p->res_env[j] >= p->peak / sqrt(2.0)) {
                p->res_env[q] = p->res_env[j];
                p->res_frq[q] = p->res_frq[j];
                p->res_k[q++] = p->res_k[j];
            }
        p->res_n = q;
        while (p->res_n > RES_CAP / 2) {
            p->res_stride *= 2;
            q = 0;
            for (size_t j = 0; j < p->res_n; j++)
                if (p->res_k[j] % p->res_stride == 0) {
                    p->res_env[q] = p->res_env[j];
                    p->res_frq[q] = p->res_frq[j];
                    p->res_k[q++] = p->res_k[j];
                }
            p->res_n = q;
        }
        if (k % p->res_stride != 0)
            return 0;
    }
    p->res_env[p->res_n] = env;
    p->res_frq[p->res_n] = freq;
    p->res_k[p->res_n++] = k;
    return 0;
}

/* Time of the first Level change: the sample before it changes in the data (seen so far), or on
 * a time basis the schedule's first change if earlier (its exact time). */
static double first_change(const sim_post *p)
{
    const torsio_scenario *sc = &p->m->sc;
    double td = p->td;
    if (sc->level_basis == TORSIO_BASIS_TIME)
        for (int w = 0; w < 2; w++)
            for (int k = 1; k < sc->n_points[w]; k++)
                if (sc->points[w][k].level != sc->points[w][k - 1].level &&
                    (isnan(td) || sc->points[w][k].at < td)) {
                    td = sc->points[w][k].at;
                    break;
                }
    return td;
}

/* The delayed part of the pending block (its look-ahead is in the history): the torsion
 * envelope and frequency, the i1q envelope at the mode, torsion labels and summaries, the drop
 * transient, the lowest command after the detection; then the block goes to the sink. */
static int delayed(sim_post *p, char *msg, size_t len)
{
    const torsio_scenario *sc = &p->m->sc;
    float *const *D = p->blk[p->cur ^ 1];
    const int64_t k0 = p->pend_k0, nb = p->pend_n;
    double *e = p->env4, *eM = e, *fM = e + nb, *eq = e + 2 * nb, *ed = e + 3 * nb;
    double *em = e + 4 * nb;
    if (band_block(p, 0, k0, nb, eM, fM) != 0 || band_block(p, 1, k0, nb, eq, NULL) != 0 ||
        band_block(p, 2, k0, nb, ed, NULL) != 0 || band_block(p, 3, k0, nb, em, NULL) != 0) {
        sim_msg(msg, len, "out of memory in the band-pass");
        return TORSIO_SIM_ERR_NOMEM;
    }
    int rc = 0;
    for (int64_t j = 0; j < nb && !rc; j++) {
        int64_t k = k0 + j;
        D[TORSIO_CH_TORSION_ENV][j] = (float)eM[j];
        D[TORSIO_CH_TORSION_FREQ][j] = (float)fM[j];
        D[TORSIO_CH_I1Q_MODE_ENV][j] = (float)eq[j];
        if (eM[j] > p->peak) {
            p->peak = eM[j];
            p->kp = k;
        }
        if (eM[j] > sc->torsion_threshold) {
            p->sm += eM[j];
            p->sq += eq[j];
            p->sd += ed[j];
            p->sqm += em[j];
            if (merge_flag(p, &p->tors, k) != 0)
                rc = -1;
        }
        if (eM[j] > sc->torsion_threshold / sqrt(2.0) && reservoir(p, k, eM[j], fM[j]) != 0)
            rc = -1;
    }
    if (rc) {
        sim_msg(msg, len, "out of memory for the labels");
        return TORSIO_SIM_ERR_NOMEM;
    }
    /* drop transient, once the first Level change is known and inside this block */
    double td = first_change(p);
    if (isfinite(td)) {
        int64_t kd = (int64_t)llround(td * p->fs);
        if (kd >= k0 && kd < k0 + nb) {
            drop_transient(p, 1, td, &p->r->truth.diq_drop, &p->r->truth.t_diq_drop);
            drop_transient(p, 2, td, &p->r->truth.did_drop, &p->r->truth.t_did_drop);
        }
    }
    /* lowest command after the first detection (known: the integration is a block ahead) */
    if (isfinite(*p->detect_first)) {
        int64_t kd = (int64_t)(*p->detect_first * p->fs);
        for (int64_t j = kd > k0 ? kd - k0 : 0; j < nb; j++)
            if (D[TORSIO_CH_M_REF][j] < p->mn_ref)
                p->mn_ref = D[TORSIO_CH_M_REF][j];
    }
    if (p->sink && (rc = p->sink(p->sink_ud, k0, nb, D, msg, len)) != 0)
        return rc;
    /* the history from P before the next block on */
    int64_t keep0 = k0 + nb - p->P;
    int64_t drop = keep0 - p->h_k0;
    if (drop > 0) {
        for (int c = 0; c < NHIST; c++)
            memmove(p->hist[c], p->hist[c] + drop, (size_t)(p->h_n - drop) * sizeof(double));
        p->h_k0 += drop;
        p->h_n -= drop;
    }
    p->have_pend = 0;
    return 0;
}

/* Hold the last value until the history reaches sample `upto` (the end of the record). */
static void hold_to(sim_post *p, int64_t upto)
{
    while (p->h_k0 + p->h_n < upto) {
        for (int c = 0; c < NHIST; c++)
            p->hist[c][p->h_n] = p->hist[c][p->h_n - 1];
        p->h_n++;
    }
}

int sim_post_push(sim_post *p, int64_t nb, char *msg, size_t len)
{
    if (nb <= 0)
        return 0;
    if (causal(p, p->blk[p->cur], p->cur_k0, nb) != 0) {
        sim_msg(msg, len, "out of memory for the labels");
        return TORSIO_SIM_ERR_NOMEM;
    }
    int64_t k0 = p->cur_k0;
    if (p->have_pend) { /* its look-ahead has arrived with this block (B >= P) */
        int rc;
        hold_to(p, p->pend_k0 + p->B + p->P); /* only at the end: a short last block */
        if ((rc = delayed(p, msg, len)) != 0)
            return rc;
    }
    p->cur ^= 1;
    p->have_pend = 1;
    p->pend_k0 = k0;
    p->pend_n = nb;
    p->cur_k0 = k0 + nb;
    return 0;
}

int sim_post_finish(sim_post *p, char *msg, size_t len)
{
    torsio_sim_result *r = p->r;
    int rc;
    if (p->have_pend) {
        hold_to(p, p->pend_k0 + p->B + p->P);
        if ((rc = delayed(p, msg, len)) != 0)
            return rc;
    }
    if (merge_end(p, &p->slip) != 0 || merge_end(p, &p->tors) != 0) {
        sim_msg(msg, len, "out of memory for the labels");
        return TORSIO_SIM_ERR_NOMEM;
    }
    const torsio_scenario *sc = &p->m->sc;
    r->truth.peak_slip_velocity = p->peak_w;
    r->truth.peak_axle_amp = p->peak;
    r->truth.peak_axle_amp_t = (double)p->kp / p->fs;
    r->truth.mode_freq = NAN;
    r->truth.iq_per_axle = r->truth.id_per_axle = r->truth.iq_per_axle_mech = NAN;
    if (p->peak > sc->torsion_threshold) {
        /* median instantaneous frequency where the envelope is within 3 dB of its peak */
        size_t cnt = 0;
        for (size_t j = 0; j < p->res_n; j++)
            if (p->res_env[j] >= p->peak / sqrt(2.0))
                p->res_frq[cnt++] = p->res_frq[j];
        qsort(p->res_frq, cnt, sizeof *p->res_frq, cmp_double);
        r->truth.mode_freq = cnt ? p->res_frq[cnt / 2] : p->f0;
        /* transfer axle torque -> currents at the mode: ratio of the band envelopes summed
         * where the torsion label is on */
        if (p->sm > 0.0) {
            r->truth.iq_per_axle = p->sq / p->sm;
            r->truth.id_per_axle = p->sd / p->sm;
            r->truth.iq_per_axle_mech = p->sqm / p->sm;
        }
    }
    double td = first_change(p);
    r->truth.t_drop = td;
    /* What the sensors added, for oracles and benchmarks. */
    torsio_sim_sensors *ss = &r->sensors;
    memset(ss, 0, sizeof *ss);
    ss->noise_rms = sc->noise_A;
    ss->noise_asd = sc->noise_A * sqrt(2.0 / p->fs);
    ss->quant_rms =
        sc->adc_bits > 0 ? 2.0 * sc->adc_range / ldexp(1.0, sc->adc_bits) / sqrt(12.0) : 0.0;
    for (int j = 0; j < sc->n_lines; j++)
        ss->line[ss->n_lines++] =
            (torsio_sim_ifline){TORSIO_IFLINE_INVERTER, 6 * (j + 1), sc->line_A[j], 0.0, 0.0};
    const double complex a = cexp(2.0 * M_PI * I / 3.0);
    const double *o = sc->offset_A, *g = sc->gain_err;
    double oa = cabs((2.0 / 3.0) * (o[0] + o[1] * a + o[2] * conj(a)));
    double gn = cabs((g[0] + g[1] * conj(a) + g[2] * a) / 3.0);
    if (oa > 0.0)
        ss->line[ss->n_lines++] = (torsio_sim_ifline){TORSIO_IFLINE_OFFSET, 1, oa, 0.0, 0.0};
    if (gn > 0.0) /* at the run's mean |i1| */
        ss->line[ss->n_lines++] =
            (torsio_sim_ifline){TORSIO_IFLINE_GAIN, 2, gn * p->sum_i1 / (double)p->n, gn, 0.0};
    for (int j = 0; j < sc->n_stat; j++)
        ss->line[ss->n_lines++] =
            (torsio_sim_ifline){TORSIO_IFLINE_STATIONARY, 0, sc->stat_A[j], 0.0, sc->stat_hz[j]};
    if (r->n_labels > 1)
        qsort(r->labels, (size_t)r->n_labels, sizeof *r->labels, cmp_label);
    if (isfinite(*p->detect_first))
        r->antislip_min_torque = p->mn_ref;
    return 0;
}
