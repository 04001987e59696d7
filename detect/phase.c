/* Phase currents to field-oriented i1d, i1q and f1 (torsio/phase.h has the method): Clarke, a
 * rotor-flux angle estimate from the current vector and an assumed magnetising current, an
 * FFT-based acquisition of frequency, angle and ramp, a type-2 PLL with an atan2 phase detector
 * as in grid-synchronisation practice, and Park into the PLL's frame. */
#include "torsio/phase.h"

#include "fftw_lock.h"

#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define N_SUB  10   /* sub-blocks of the acquisition's phase fit */
#define COH_OK 0.5  /* coherence an acquisition window needs (a tone: ~1, noise: ~1/sqrt(N)) */
#define E_STEP 0.02 /* largest change of the loop's phase error per sample [rad] */
/* smallest |i| / id0 given the magnitude-only i1q while acquiring (less: no drive at work,
 * noise alone: a gap) */
#define MAG_MIN 0.05

struct torsio_phase {
    torsio_phase_config cfg;
    /* derived in create */
    double kp, ki;   /* loop filter: proportional [1/s], integral [1/s^2] */
    double c_slow;   /* one-pole coefficient of the slow means, per sample */
    double c_frame;  /* one-pole coefficient of the frame correction's two stages, per sample */
    double min_load; /* min_load_deg [rad] */
    int N, L, NF;    /* acquisition frames, sub-block length, FFT size */
    double *acq;     /* N (alpha, beta) pairs of the window being acquired */
    fftw_complex *fin, *fout;
    fftw_plan plan;
    /* state */
    uint64_t frames, gap_frames, unlocked, acquisitions;
    int locked;
    int nacq;        /* frames collected in the acquisition window */
    int64_t gap_run; /* consecutive gap frames */
    double dir;      /* +1 forward, -1 reverse rotation (from the acquisition) */
    double lsign;    /* the load angle's sign along the rotation: +1 motoring, -1 braking */
    double theta;    /* loop angle, the prediction for the next sample [rad] */
    double omega;    /* loop integrator [rad/s] */
    double err_lp;   /* slow mean of the loop's phase error [rad] (f1's ramp correction) */
    double err_f1;   /* the error low-passed at frame_hz, first stage [rad] */
    double err_f2;   /* second stage: the frame correction [rad] */
    double e_prev;   /* phase error the loop acted on last [rad] */
    int mag_ok;      /* while acquiring, output the magnitude-only estimate (the stream's first
                        window, and re-acquisitions after a lock; not after a failed window) */
};

const char *torsio_phase_strerror(int err)
{
    switch (err) {
    case TORSIO_PHASE_OK: return "success";
    case TORSIO_PHASE_ERR_NULL: return "a required pointer argument is NULL";
    case TORSIO_PHASE_ERR_RATE:
        return "sample rate not finite, or below 10 x the loop's natural frequency or slow corner";
    case TORSIO_PHASE_ERR_PHASES: return "the number of phases must be 2 or 3";
    case TORSIO_PHASE_ERR_ID0: return "magnetising current id0 negative or not finite";
    case TORSIO_PHASE_ERR_LOOP:
        return "loop frequency, frame corner or slow corner not in (0, 100] Hz";
    case TORSIO_PHASE_ERR_ACQUIRE:
        return "acquisition window not in [0.02, 2] s or shorter than 20 samples";
    case TORSIO_PHASE_ERR_ANGLE: return "minimum load angle not in [0, 60] degrees";
    case TORSIO_PHASE_ERR_RANGE: return "plausible current range not finite or <= 0";
    case TORSIO_PHASE_ERR_NOMEM: return "out of memory (or FFTW planning failed)";
    default: return "unknown phase-transform error code";
    }
}

void torsio_phase_config_default(torsio_phase_config *cfg)
{
    if (!cfg)
        return;
    memset(cfg, 0, sizeof *cfg);
    cfg->sample_rate = 5000.0;
    cfg->n_phases = 3;
    cfg->id0_A = 2.7 / 8.43e-3; /* psi2_ref / Lh of the embedded drive, 320 A */
    cfg->min_load_deg = 15.0;
    cfg->pll_hz = 10.0;
    cfg->slow_hz = 1.0;
    cfg->frame_hz = 20.0;
    cfg->acquire_s = 0.1;
    cfg->range_A = 1e4;
}

static double wrap_pi(double a)
{
    /* angles here move by far less than 2 pi per step; the loop only guards odd input */
    while (a >= M_PI)
        a -= 2.0 * M_PI;
    while (a < -M_PI)
        a += 2.0 * M_PI;
    return a;
}

static int validate(const torsio_phase_config *c)
{
    if (!(c->n_phases == 2 || c->n_phases == 3))
        return TORSIO_PHASE_ERR_PHASES;
    if (!isfinite(c->id0_A) || c->id0_A < 0.0)
        return TORSIO_PHASE_ERR_ID0;
    if (!(c->pll_hz > 0.0 && c->pll_hz <= 100.0) || !(c->slow_hz > 0.0 && c->slow_hz <= 100.0) ||
        !(c->frame_hz > 0.0 && c->frame_hz <= 100.0))
        return TORSIO_PHASE_ERR_LOOP;
    if (!isfinite(c->sample_rate) || !(c->sample_rate >= 10.0 * c->pll_hz) ||
        !(c->sample_rate >= 10.0 * c->slow_hz) || !(c->sample_rate >= 10.0 * c->frame_hz))
        return TORSIO_PHASE_ERR_RATE;
    if (!(c->acquire_s >= 0.02 && c->acquire_s <= 2.0) || c->acquire_s * c->sample_rate < 20.0)
        return TORSIO_PHASE_ERR_ACQUIRE;
    if (!(c->min_load_deg >= 0.0 && c->min_load_deg <= 60.0))
        return TORSIO_PHASE_ERR_ANGLE;
    if (!isfinite(c->range_A) || !(c->range_A > 0.0))
        return TORSIO_PHASE_ERR_RANGE;
    return 0;
}

static int alloc_buffers(torsio_phase *p)
{
    p->acq = malloc(2 * (size_t)p->N * sizeof *p->acq);
    p->fin = fftw_malloc(sizeof(fftw_complex) * (size_t)p->NF);
    p->fout = fftw_malloc(sizeof(fftw_complex) * (size_t)p->NF);
    if (!p->acq || !p->fin || !p->fout)
        return -1;
    torsio_fftw_lock();
    p->plan = fftw_plan_dft_1d(p->NF, p->fin, p->fout, FFTW_FORWARD, FFTW_ESTIMATE);
    torsio_fftw_unlock();
    return p->plan ? 0 : -1;
}

void torsio_phase_destroy(torsio_phase *p)
{
    if (!p)
        return;
    if (p->plan) {
        torsio_fftw_lock();
        fftw_destroy_plan(p->plan);
        torsio_fftw_unlock();
    }
    if (p->fin)
        fftw_free(p->fin);
    if (p->fout)
        fftw_free(p->fout);
    free(p->acq);
    free(p);
}

void torsio_phase_reset(torsio_phase *p)
{
    if (!p)
        return;
    p->frames = p->gap_frames = p->unlocked = p->acquisitions = 0;
    p->locked = 0;
    p->nacq = 0;
    p->gap_run = 0;
    p->dir = 1.0;
    p->lsign = p->cfg.braking ? -1.0 : 1.0;
    p->mag_ok = 1;
    p->theta = p->omega = p->err_lp = p->err_f1 = p->err_f2 = p->e_prev = 0.0;
}

torsio_phase *torsio_phase_create(const torsio_phase_config *cfg, int *err)
{
    int e = cfg ? validate(cfg) : TORSIO_PHASE_ERR_NULL;
    torsio_phase *p = NULL;
    if (!e) {
        p = calloc(1, sizeof *p);
        if (!p)
            e = TORSIO_PHASE_ERR_NOMEM;
    }
    if (!e) {
        p->cfg = *cfg;
        double fs = cfg->sample_rate, wn = 2.0 * M_PI * cfg->pll_hz;
        p->kp = 2.0 * wn; /* damping 1 */
        p->ki = wn * wn;
        p->c_slow = 1.0 - exp(-2.0 * M_PI * cfg->slow_hz / fs);
        /* two equal one-pole stages with a -3 dB corner at frame_hz: each at frame_hz / 0.644 */
        p->c_frame = 1.0 - exp(-2.0 * M_PI * cfg->frame_hz / 0.6436 / fs);
        p->min_load = cfg->min_load_deg * M_PI / 180.0;
        p->L = (int)(cfg->acquire_s * fs / N_SUB);
        if (p->L < 2)
            p->L = 2;
        p->N = p->L * N_SUB;
        p->NF = 1;
        while (p->NF < 2 * p->N)
            p->NF *= 2;
        if (alloc_buffers(p) != 0) {
            torsio_phase_destroy(p);
            p = NULL;
            e = TORSIO_PHASE_ERR_NOMEM;
        } else {
            torsio_phase_reset(p);
        }
    }
    if (err)
        *err = e;
    return p;
}

torsio_phase *torsio_phase_clone(const torsio_phase *src)
{
    if (!src)
        return NULL;
    torsio_phase *p = malloc(sizeof *p);
    if (!p)
        return NULL;
    *p = *src;
    p->acq = NULL;
    p->fin = p->fout = NULL;
    p->plan = NULL;
    if (alloc_buffers(p) != 0) {
        torsio_phase_destroy(p);
        return NULL;
    }
    memcpy(p->acq, src->acq, 2 * (size_t)p->N * sizeof *p->acq);
    return p;
}

int64_t torsio_phase_warmup(const torsio_phase *p) { return p ? p->N : 0; }

int torsio_phase_get_stats(const torsio_phase *p, torsio_phase_stats *out)
{
    if (!p || !out)
        return TORSIO_PHASE_ERR_NULL;
    out->frames = p->frames;
    out->gap_frames = p->gap_frames;
    out->unlocked = p->unlocked;
    out->acquisitions = p->acquisitions;
    out->locked = p->locked;
    out->f1_hz = p->locked ? (p->omega + p->kp * p->err_lp) / (2.0 * M_PI) : NAN;
    return 0;
}

/* The load angle the current vector leads the rotor flux by, for magnitude m [A]: acos(id0 / m)
 * under field orientation with i1d = id0, but never less than min_load_deg (where m is below
 * id0 / cos(min_load_deg) the split is assumed, not known: no clamp to the current vector). */
static double load_angle(const torsio_phase *p, double m)
{
    double r = m > 0.0 ? p->cfg.id0_A / m : 1.0;
    double a = r < 1.0 ? acos(r) : 0.0;
    return a > p->min_load ? a : p->min_load;
}

/* Solve the 3x3 system a x = b (Gaussian elimination with partial pivoting); -1 if singular. */
static int solve3(double a[3][3], double b[3], double x[3])
{
    for (int c = 0; c < 3; c++) {
        int piv = c;
        for (int r = c + 1; r < 3; r++)
            if (fabs(a[r][c]) > fabs(a[piv][c]))
                piv = r;
        if (!(fabs(a[piv][c]) > 1e-300))
            return -1;
        for (int k = 0; k < 3; k++) {
            double t = a[c][k];
            a[c][k] = a[piv][k];
            a[piv][k] = t;
        }
        double t = b[c];
        b[c] = b[piv];
        b[piv] = t;
        for (int r = c + 1; r < 3; r++) {
            double f = a[r][c] / a[c][c];
            for (int k = c; k < 3; k++)
                a[r][k] -= f * a[c][k];
            b[r] -= f * b[c];
        }
    }
    for (int r = 2; r >= 0; r--) {
        double s = b[r];
        for (int k = r + 1; k < 3; k++)
            s -= a[r][k] * x[k];
        x[r] = s / a[r][r];
    }
    return 0;
}

/* Analyse the full acquisition window; on success the loop starts locked at its end. */
static int acquire(torsio_phase *p)
{
    const int N = p->N, L = p->L, NF = p->NF;
    const double fs = p->cfg.sample_rate;
    /* 1. Coarse frequency and direction: the strongest bin of the Hann-windowed current vector. */
    double msum = 0.0;
    for (int k = 0; k < NF; k++) {
        double w = 0.0, al = 0.0, be = 0.0;
        if (k < N) {
            w = 0.5 - 0.5 * cos(2.0 * M_PI * (k + 0.5) / N);
            al = p->acq[2 * k];
            be = p->acq[2 * k + 1];
            msum += hypot(al, be);
        }
        p->fin[k][0] = w * al;
        p->fin[k][1] = w * be;
    }
    if (!(msum > 0.0))
        return -1;
    fftw_execute(p->plan);
    int kb = 0;
    double best = -1.0;
    for (int k = 0; k < NF; k++) {
        double v = p->fout[k][0] * p->fout[k][0] + p->fout[k][1] * p->fout[k][1];
        if (v > best) {
            best = v;
            kb = k;
        }
    }
    double ya = hypot(p->fout[(kb + NF - 1) % NF][0], p->fout[(kb + NF - 1) % NF][1]);
    double yb = hypot(p->fout[kb][0], p->fout[kb][1]);
    double yc = hypot(p->fout[(kb + 1) % NF][0], p->fout[(kb + 1) % NF][1]);
    double den = ya - 2.0 * yb + yc, delta = den < 0.0 ? 0.5 * (ya - yc) / den : 0.0;
    double kf = (kb < NF / 2 ? kb : kb - NF) + delta;
    double wc = 2.0 * M_PI * kf / NF; /* [rad/sample] */
    double dir = wc < 0.0 ? -1.0 : 1.0;

    /* 2. The flux-angle estimate demodulated by wc, summed per sub-block. */
    double zr[N_SUB], zi[N_SUB], tot_r = 0.0, tot_i = 0.0;
    for (int s = 0; s < N_SUB; s++) {
        double sr = 0.0, si = 0.0;
        for (int k = s * L; k < (s + 1) * L; k++) {
            double al = p->acq[2 * k], be = p->acq[2 * k + 1], m = hypot(al, be);
            if (!(m > 0.0))
                continue;
            double a = atan2(be, al) - dir * p->lsign * load_angle(p, m) - wc * k;
            sr += m * cos(a);
            si += m * sin(a);
        }
        zr[s] = sr;
        zi[s] = si;
        tot_r += sr;
        tot_i += si;
    }
    if (hypot(tot_r, tot_i) < COH_OK * msum)
        return -1; /* no steadily rotating current in this window */

    /* 3. Quadratic fit of the unwrapped sub-block phases against time from the window's end,
     * x in units of the window (well conditioned). */
    double ata[3][3] = {{0}}, atb[3] = {0}, x[3];
    double prev = 0.0;
    for (int s = 0; s < N_SUB; s++) {
        double ph = atan2(zi[s], zr[s]);
        if (s > 0)
            ph = prev + wrap_pi(ph - prev);
        prev = ph;
        double t = ((double)s * L + 0.5 * (L - 1) - (N - 1)) / N;
        double v[3] = {1.0, t, t * t};
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++)
                ata[i][j] += v[i] * v[j];
            atb[i] += v[i] * ph;
        }
    }
    if (solve3(ata, atb, x) != 0)
        return -1;
    double th_end = wc * (N - 1) + x[0];                  /* [rad] at the last frame */
    double w_end = (wc + x[1] / N) * fs;                  /* [rad/s] */
    double wdot = 2.0 * x[2] / ((double)N * N) * fs * fs; /* [rad/s^2] */
    double e_ss = wdot / p->ki;                           /* the loop's steady ramp error */

    p->dir = dir;
    p->omega = w_end - p->kp * e_ss;
    p->theta = wrap_pi(th_end + w_end / fs - e_ss);
    p->err_lp = p->err_f1 = p->err_f2 = e_ss;
    p->e_prev = e_ss;
    return 0;
}

static void coast(torsio_phase *p)
{
    p->theta = wrap_pi(p->theta + (p->omega + p->kp * p->err_lp) / p->cfg.sample_rate);
}

int torsio_phase_process(torsio_phase *p, const float *abc, size_t n, float *dq, float *f1_hz)
{
    if (!p || (n > 0 && (!abc || !dq)))
        return TORSIO_PHASE_ERR_NULL;
    const int np = p->cfg.n_phases;
    const double fs = p->cfg.sample_rate, range = p->cfg.range_A;
    for (size_t j = 0; j < n; j++) {
        const float *x = abc + j * (size_t)np;
        float *o = dq + 2 * j;
        p->frames++;
        int bad = 0;
        for (int k = 0; k < np; k++)
            if (!(fabsf(x[k]) <= range)) /* NaN too */
                bad = 1;
        if (bad) {
            p->gap_frames++;
            p->gap_run++;
            o[0] = o[1] = NAN;
            if (f1_hz)
                f1_hz[j] = NAN;
            if (p->locked) {
                coast(p);
                if (p->gap_run > p->N) /* too long to coast: acquire again */
                    p->locked = 0;
            } else {
                p->nacq = 0; /* the window must be whole */
            }
            if (!p->locked)
                p->unlocked++;
            continue;
        }
        p->gap_run = 0;
        double ia = x[0], ib = x[1], al, be;
        if (np == 3) {
            double ic = x[2];
            al = (2.0 * ia - ib - ic) / 3.0;
            be = (ib - ic) / sqrt(3.0);
        } else {
            al = ia;
            be = (ia + 2.0 * ib) / sqrt(3.0);
        }
        if (!p->locked) {
            p->unlocked++;
            /* While the angle is acquired, i1d and i1q from the magnitude alone: under field
             * orientation with i1d = id0, i1q = sqrt(|i|^2 - id0^2) needs no angle (the load
             * angle's floor as in the loop). Only for a current of at least MAG_MIN id0 (a drive
             * at work), so that no current, or noise alone, stays a gap. */
            double m = hypot(al, be);
            if (p->mag_ok && m > 0.0 && m >= MAG_MIN * p->cfg.id0_A) {
                double la = load_angle(p, m);
                o[0] = (float)(m * cos(la));
                o[1] = (float)(p->lsign * m * sin(la));
            } else {
                o[0] = o[1] = NAN;
            }
            if (f1_hz)
                f1_hz[j] = NAN;
            p->acq[2 * p->nacq] = al;
            p->acq[2 * p->nacq + 1] = be;
            if (++p->nacq == p->N) {
                p->nacq = 0;
                if (acquire(p) == 0) {
                    p->locked = 1;
                    p->acquisitions++;
                    p->mag_ok = 1;
                } else {
                    p->mag_ok = 0; /* no rotating current: the next windows are gaps */
                }
            }
            continue;
        }
        double m = hypot(al, be), ang = atan2(be, al);
        if (!(m > 0.0)) {
            /* no current vector: nothing to lock to, the loop coasts */
            coast(p);
            o[0] = o[1] = 0.0f;
            if (f1_hz)
                f1_hz[j] = (float)((p->omega + p->kp * p->err_lp) / (2.0 * M_PI));
            continue;
        }
        double flux = wrap_pi(ang - p->dir * p->lsign * load_angle(p, m));
        double e = wrap_pi(flux - p->theta), de = e - p->e_prev;
        if (de > E_STEP)
            e = p->e_prev + E_STEP;
        else if (de < -E_STEP)
            e = p->e_prev - E_STEP;
        p->e_prev = e;
        /* The frame is the loop's angle plus its error low-passed at frame_hz (second order):
         * it follows the flux estimate below frame_hz (frequency ramps, slip, torque changes:
         * the loop's lag is added back) and not the 45-75 Hz band (-17 dB at 53 Hz with the
         * default 15 Hz). The slow mean of the error corrects f1 for the loop's ramp lag. */
        p->err_lp += p->c_slow * (e - p->err_lp);
        p->err_f1 += p->c_frame * (e - p->err_f1);
        p->err_f2 += p->c_frame * (p->err_f1 - p->err_f2);
        double frame = p->theta + p->err_f2;
        p->omega += p->ki * e / fs;
        p->theta = wrap_pi(p->theta + (p->omega + p->kp * e) / fs);
        double d = ang - frame;
        o[0] = (float)(m * cos(d));
        o[1] = (float)(p->dir * m * sin(d));
        if (f1_hz)
            f1_hz[j] = (float)((p->omega + p->kp * p->err_lp) / (2.0 * M_PI));
    }
    return 0;
}
