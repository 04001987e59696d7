/* Detector planning (create only): the wheelset band from the linear model over wheel wear and
 * contact damping (torsio_modes_compute, docs/model.md §6), the tables mapping frequency to the
 * i1q-per-axle-torque transfer and damping to contact damping, the decimation filter
 * (Blackman-windowed sinc), the analysis block and its Goertzel bins, the wideband FFT size, and
 * the validation of the config. */
#include "det_internal.h"

#include <stdlib.h>

#define BAND_MIN_HZ 5.0 /* lowest predicted band edge accepted [Hz] */

double det_interp1(const double *x, const double *y, int n, double xi)
{
    /* x ascending or descending; clamps at the ends */
    int asc = x[n - 1] > x[0];
    for (int i = 0; i + 1 < n; i++) {
        double a = x[i], b = x[i + 1];
        if ((asc && xi <= b) || (!asc && xi >= b) || i + 2 == n) {
            double t = (b != a) ? (xi - a) / (b - a) : 0.0;
            if (t < 0.0 && i == 0)
                t = 0.0;
            if (t > 1.0)
                t = 1.0;
            return y[i] + t * (y[i + 1] - y[i]);
        }
    }
    return y[0];
}

/* Frequency response magnitude squared of the decimation FIR at f. */
static double hdec2_at(const double *h, int L, double fs, double f)
{
    double complex s = 0;
    for (int j = 0; j < L; j++)
        s += h[j] * cexp(-I * 2.0 * M_PI * f / fs * j);
    double a = cabs(s);
    return a * a;
}

/* Wheel wear sweep: torsio_drive_at_wear (drive.h) from the given drive's wheels (x = 0) to their
 * wear limit (x = 1). */

/* The wheelset mode of the linear model at contact damping dw, or NULL. At dw = 0 the chain is
 * free (rigid-body eigenvalue pair at 0), and dgeev may return it as a complex pair of a few
 * 1e-7 Hz that carries most axle energy and is then taken for the wheelset mode, with a
 * meaningless i1q-per-axle transfer (3e-10 A/(N m)). A mode below MODE_FMIN is no torsional
 * mode: then the model is evaluated at a physically negligible damping instead. */
#define MODE_FMIN 1.0 /* [Hz] */
static const torsio_mode *wheelset_at(const torsio_drive *d, double dw, torsio_modes *m)
{
    char msg[128];
    for (int attempt = 0; attempt < 2; attempt++) {
        torsio_op op;
        torsio_op_free(&op);
        op.electrical = 1;
        op.d_w[0] = op.d_w[1] = dw + (attempt ? 1.0 : 0.0);
        if (torsio_modes_compute(d, &op, m, msg, sizeof msg) != 0 || m->wheelset < 0)
            return NULL;
        const torsio_mode *ws = &m->mode[m->wheelset];
        if (ws->freq >= MODE_FMIN && m->iq_per_axle > 0.0)
            return ws;
    }
    return NULL;
}

/* The current loop's gain over the stator frequency (docs/model.md §4.2, torsio_modes_current_at_f1):
 * decoupling from the references leaves a cross-coupling W_k sigma L1 and the current-model
 * observer a frame error that both grow with f1, so the i1q per axle torque at speed differs from
 * the standstill value (the default drive -12 % at 20 m/s, an ideal-orientation 100 Hz loop to
 * 0.63 at 30 m/s). Tabulated from f1 = 0 to F1_TAB_TOP times the top of the constant-flux range
 * f1_vlim (torsio_drive_voltage_limit_hz at rated flux, no torque: 96 Hz, 31 m/s for the default
 * drive), far enough for field weakening up to twice the base speed and for wheels running away
 * past it; beyond, the last value holds. Without f1 (i1q alone) the speed is unknown and the
 * limit keeps the standstill gain. */
#define F1_TAB_TOP 2.0 /* table top over f1_vlim */
static void gain_over_f1(torsio_detector *det, const torsio_drive *d, const torsio_modes *m, int w)
{
    for (int j = 0; j < N_F1TAB; j++) {
        double g = torsio_modes_current_at_f1(d, m, j * det->f1_step, NULL);
        det->wear_iqf1[w][j] = is_fin(g) && g > 0.0 ? g : det->wear_iq[w];
    }
}

/* The largest |i1q - i1q*| a closed current loop shows (docs/model.md §4.2): in a slip the rotor
 * accelerates at most at alpha = M_max / J_eq (the chain referred to the rotor, wheels free), and
 * the back-EMF the lagged feed-forward leaves, k_e tau alpha, drives the loop's error through
 * sigma L1 w_c: k_e tau alpha / (sigma L1 w_c); without feed-forward the whole back-EMF change,
 * k_e alpha / (Rs w_c) (gain9, round 9: within 4-25 % of simulated sags; their peak without
 * feed-forward 1.5 x this steady value): 25 A for the default drive. SAG_K covers the rule's error
 * and the transient peak; SAG_FLOOR_A keeps the bound over a commanded ramp's lag (the default
 * demand ramp 20 kA/s through a 150 Hz loop: 21 A) and a fast loop's few-A sag. On d7 eval_tune the
 * 10 ms means of i1q - i1q* stay within 26 A outside slips and 37.5 A inside them (the protection's
 * ramps are in the reference), and reach 320-380 A in the runaways at the voltage limit. */
#define SAG_K       2.0  /* bound over the rule's steady sag */
#define SAG_FLOOR_A 50.0 /* [A] least bound */
static double closed_loop_sag(const torsio_drive *d)
{
    double L2 = d->Lh + d->L2s, ke = d->p_p * d->Lh / L2 * d->psi2_ref;
    double Rs = d->R1 + (d->Lh / L2) * (d->Lh / L2) * d->R2, wc = 2.0 * M_PI * d->f_bw_i;
    double Jeq = d->J_R + d->J_G +
                 (d->J_HS + torsio_drive_J_left(d) + torsio_drive_J_right(d)) / (d->i * d->i);
    double alpha = Jeq > 0.0 ? d->M_max / Jeq : 0.0;
    double sag = d->speed_ff ? ke * d->tau_speed * alpha / (torsio_drive_sigma_L1(d) * wc)
                             : ke * alpha / (Rs * wc);
    return is_fin(sag) ? fmax(SAG_K * sag, SAG_FLOOR_A) : SAG_FLOOR_A;
}

int det_plan_model(torsio_detector *det)
{
    static const double dgrid[N_DAMP] = {2e4, 1e4, 5e3, 2e3, 0.0, -500., -1e3, -2e3, -4e3};
    double flo = 1e9, fhi = 0.0;
    {
        const torsio_drive *dr = &det->drive;
        double fv = torsio_drive_voltage_limit_hz(dr, torsio_drive_id_rated(dr), 0.0);
        det->f1_vlim = is_fin(fv) && fv > 0.0 ? fv : dr->f_N;
        det->f1_step = F1_TAB_TOP * det->f1_vlim / (N_F1TAB - 1);
    }
    det->loop_sag_A = closed_loop_sag(&det->drive);
    for (int w = 0; w < N_WEAR; w++) {
        torsio_drive d;
        torsio_drive_at_wear(&det->drive, (double)w / (N_WEAR - 1), &d);
        for (int k = 0; k < N_DAMP; k++) {
            torsio_modes m;
            det->tab_d[k] = dgrid[k];
            const torsio_mode *ws = wheelset_at(&d, dgrid[k], &m);
            if (!ws) {
                det->tab_z[w][k] = k > 0 ? det->tab_z[w][k - 1] : 1.0;
                continue;
            }
            det->tab_z[w][k] = ws->zeta;
            if (dgrid[k] == 0.0) {
                det->wear_f0[w] = ws->freq;
                det->wear_iq[w] = m.iq_per_axle;
                det->wear_iqo[w] = det_open_gain(&d, &m);
                gain_over_f1(det, &d, &m, w);
            }
            if (ws->zeta < 0.15) { /* lightly damped enough to ring */
                if (ws->freq < flo)
                    flo = ws->freq;
                if (ws->freq > fhi)
                    fhi = ws->freq;
            }
            /* (round 20) at an avoided crossing (docs/model.md 6.1) the axle's strain energy is
             * shared by the wheelset mode and its partner, the other branch: either rings as the
             * wheelset's oscillation, and wear carries the label from one to the other, so the
             * band covers a lightly damped partner too (a drive with a clear mode has none) */
            const int pt = torsio_modes_mixed(&m) ? torsio_modes_partner(&m) : -1;
            if (pt >= 0 && m.mode[pt].freq >= MODE_FMIN && m.mode[pt].zeta < 0.15) {
                if (m.mode[pt].freq < flo)
                    flo = m.mode[pt].freq;
                if (m.mode[pt].freq > fhi)
                    fhi = m.mode[pt].freq;
            }
        }
        if (!(det->wear_f0[w] > 0.0) || !(det->wear_iq[w] > 0.0))
            return TORSIO_DETECT_ERR_MODEL;
    }
    if (!(fhi > 0.0))
        return TORSIO_DETECT_ERR_MODEL;
    det->f_mode = det->wear_f0[0];
    if (det->cfg.band_lo == 0.0 && det->cfg.band_hi == 0.0) {
        det->band_lo = flo - fmax(2.5, 0.05 * flo);
        det->band_hi = fhi + fmax(2.5, 0.05 * fhi);
        /* A drive whose wheelset mode sits within a few Hz of 0 (a very soft axle) cannot be
         * watched with blocks of a fraction of a second; it is refused, not clamped into a band
         * that would not contain its mode. */
        if (det->band_lo < BAND_MIN_HZ)
            return TORSIO_DETECT_ERR_MODEL_BAND;
    } else {
        det->band_lo = det->cfg.band_lo;
        det->band_hi = det->cfg.band_hi;
        if (det->f_mode < det->band_lo || det->f_mode > det->band_hi)
            det->f_mode = 0.5 * (det->band_lo + det->band_hi);
    }
    return 0;
}

int det_plan_dsp(torsio_detector *det)
{
    double fs = det->fs;
    double target = fmax(FD_TARGET, 4.5 * det->band_hi);
    int D = (int)floor(fs / target);
    if (D < 1)
        D = 1;
    /* above DEC_MAX: pre-decimation by R, the polyphase stage at f_s / R (det_internal.h) */
    int R = 1;
    if (D > DEC_MAX) {
        R = (D + DEC_MAX - 1) / DEC_MAX;
        D = R * (int)floor(fs / R / target);
    }
    det->D = D;
    det->R = R;
    det->fd = fs / D;
    double fd = det->fd;
    /* from here on the polyphase stage's factor and input rate (the taps' gains below are
     * its own; R = 1: f_s and D) */
    D /= R;
    fs /= R;
    /* decimation FIR: Blackman-windowed sinc, cutoff 0.3 f_d, DC gain 1 */
    int L = D * DEC_K;
    double *h = malloc(sizeof(double) * (size_t)L);
    det->taps = aligned_alloc(16, sizeof(float) * (size_t)(DEC_PHASES(D) * DEC_K));
    if (!h || !det->taps) {
        free(h);
        return TORSIO_DETECT_ERR_NOMEM;
    }
    double fc = (D == 1) ? 0.45 * fs : 0.3 * fd, sum = 0.0;
    for (int j = 0; j < L; j++) {
        double t = j - 0.5 * (L - 1);
        double x = 2.0 * fc / fs * t;
        double sinc = fabs(x) < 1e-12 ? 1.0 : sin(M_PI * x) / (M_PI * x);
        double w = (L == 1) ? 1.0
                            : 0.42 - 0.5 * cos(2 * M_PI * j / (L - 1)) +
                                  0.08 * cos(4 * M_PI * j / (L - 1));
        h[j] = sinc * w;
        sum += h[j];
    }
    for (int j = 0; j < L; j++)
        h[j] /= sum;
    /* phase p, tap k: h[k D + D-1-p]; phase D-1-p's tap DEC_K-1-k is h[L-1 - (k D + D-1-p)],
     * the same tap of the symmetric filter, so half the phases are stored (the decimator reads
     * the others reversed). The double h[j] and h[L-1-j] can differ in their last bits (the
     * window's cosines); their floats were equal on every D <= 256 at 102 400 random rates
     * (round 20, state20; decisions byte-identical on 370 tune traces). */
    const double pre_gain = 1.0 / ((double)R * R); /* the triangle's DC gain R^2, undone */
    for (int p = 0; p < DEC_PHASES(D); p++)
        for (int k = 0; k < DEC_K; k++)
            det->taps[p * DEC_K + k] = (float)(h[k * D + D - 1 - p] * pre_gain);

    /* analysis block: about seven periods of the mode, a multiple of LAG */
    double periods = fmax(4.0, round(0.13 * det->f_mode));
    int N = (int)lround(periods * fd / det->f_mode);
    N = (N / LAG) * LAG;
    if (N > BLOCK_MAX)
        N = (BLOCK_MAX / LAG) * LAG;
    if (N < 4 * LAG)
        N = 4 * LAG;
    det->N = N;
    det->H = N / LAG;
    double sw = 0.0, sw2 = 0.0;
    for (int n = 0; n < N; n++) {
        double w = 0.5 - 0.5 * cos(2.0 * M_PI * (n + 0.5) / N);
        det->win[n] = (float)w;
        sw += (double)det->win[n];
        sw2 += (double)det->win[n] * (double)det->win[n];
    }
    det->amp2_gain = 4.0 / (sw * sw);
    /* Lag correlation a resonance of decay rate sigma gives between blocks LAG hops apart,
     * through the window: sum_k a_w(k) e^{-sigma |Delta + k|} / sum_k a_w(k) e^{-sigma |k|},
     * a_w the window's autocorrelation (narrowband approximation at the peak bin). */
    for (int q = 0; q < N_SIG; q++) {
        double sg = 0.25 * pow(1.17, q) - 0.25; /* 0 .. ~400 1/s */
        double num = 0.0, den = 0.0;
        for (int k = -(N - 1); k <= N - 1; k++) {
            double aw = 0.0;
            for (int n = 0; n < N; n++)
                if (n + k >= 0 && n + k < N)
                    aw += (double)det->win[n] * (double)det->win[n + k];
            num += aw * exp(-sg * fabs((double)(N + k)) / fd);
            den += aw * exp(-sg * fabs((double)k) / fd);
        }
        det->sig_tab[q] = sg;
        det->rho_tab[q] = num / den;
    }
    det->pn_per_S = fd * sw2 * det->amp2_gain;
    /* Gram matrix of 1, t, t^2 with t in [-1, 1] */
    double G[3][3] = {{0}};
    for (int n = 0; n < N; n++) {
        double t = 2.0 * n / (N - 1) - 1.0, b[3] = {1.0, t, t * t};
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                G[i][j] += b[i] * b[j];
    }
    {
        double a = G[0][0], b = G[0][1], c = G[0][2], d = G[1][0], e = G[1][1], f = G[1][2],
               g = G[2][0], hh = G[2][1], k = G[2][2];
        double det3 = a * (e * k - f * hh) - b * (d * k - f * g) + c * (d * hh - e * g);
        det->ginv[0][0] = (e * k - f * hh) / det3;
        det->ginv[0][1] = (c * hh - b * k) / det3;
        det->ginv[0][2] = (b * f - c * e) / det3;
        det->ginv[1][0] = (f * g - d * k) / det3;
        det->ginv[1][1] = (a * k - c * g) / det3;
        det->ginv[1][2] = (c * d - a * f) / det3;
        det->ginv[2][0] = (d * hh - e * g) / det3;
        det->ginv[2][1] = (b * g - a * hh) / det3;
        det->ginv[2][2] = (a * e - b * d) / det3;
    }
    /* Goertzel bins: a quarter of the block resolution apart across the band, plus one bin
     * beyond each edge, so that a tone at an edge is an interior peak like any other */
    double res = fd / N, df = 0.25 * res;
    det->res = res;
    int M = (int)ceil((det->band_hi - det->band_lo) / df - 1e-9) + 1;
    if (M > MAX_BINS - 2) {
        M = MAX_BINS - 2;
        df = (det->band_hi - det->band_lo) / (M - 1);
    }
    if (M < 3) {
        M = 3;
        df = (det->band_hi - det->band_lo) / 2.0;
    }
    det->M = M + 2;
    det->b_lo = 1;
    det->b_hi = M;
    det->bin_df = df;
    for (int b = 0; b < M + 2; b++)
        det->bin_f[b] = det->band_lo + (b - 1) * df;
    M = det->M;
    /* guards: two block resolutions outside the band, kept above 5 Hz and below 0.45 f_d */
    det->bin_f[M] = fmax(5.0, det->band_lo - 2.5 * res);
    det->bin_f[M + 1] = fmin(0.45 * fd, det->band_hi + 2.5 * res);
    /* noise probes: N_PROBE bins spread over [8 Hz, 0.4 f_d] outside the band and its main
     * lobes (band +- 2 resolutions), in proportion to the room on each side */
    {
        double lo_a = 8.0, lo_b = det->band_lo - 2.0 * res;
        double hi_a = det->band_hi + 2.0 * res, hi_b = 0.4 * fd;
        double wl = fmax(0.0, lo_b - lo_a), wh = fmax(0.0, hi_b - hi_a);
        int nl = wl + wh > 0 ? (int)lround(N_PROBE * wl / (wl + wh)) : 0;
        for (int k = 0; k < N_PROBE; k++) {
            double f;
            if (k < nl)
                f = lo_a + (k + 0.5) * wl / nl;
            else if (wh > 0)
                f = hi_a + (k - nl + 0.5) * wh / (N_PROBE - nl);
            else /* no room above: probes on the upper guard side */
                f = fmin(0.45 * fd, det->band_hi + (2.5 + k) * res);
            det->bin_f[M + N_GUARD + k] = f;
        }
    }
    /* local-floor bins: the bank's grid continued 2 resolutions beyond it on each side */
    {
        int ns = (int)lround(2.0 * res / df);
        if (ns < 1)
            ns = 1;
        if (ns > N_SIDE)
            ns = N_SIDE;
        det->n_side = ns;
        for (int i = 0; i < 2 * ns; i++) {
            double f =
                i < ns ? det->bin_f[0] - (ns - i) * df : det->bin_f[M - 1] + (i - ns + 1) * df;
            f = clampd(f, 1.0, 0.48 * fd);
            double om = 2.0 * M_PI * f / fd;
            det->side_f[i] = f;
            det->side_c[i] = 2.0 * cos(om);
            det->side_e[i] = cexp(-I * om);
            det->side_g[i] = sqrt(det->amp2_gain / hdec2_at(h, L, fs, f));
        }
        for (int i = 2 * ns; i < NS_PAD; i++)
            det->side_c[i] = 0.0;
    }
    for (int b = 0; b < M + N_GUARD + N_PROBE; b++) {
        double om = 2.0 * M_PI * det->bin_f[b] / fd;
        det->bin_c[b] = 2.0 * cos(om);
        det->bin_e[b] = cexp(-I * om);
        double g2 = hdec2_at(h, L, fs, det->bin_f[b]);
        det->bin_g[b] = sqrt(det->amp2_gain / g2);
    }
    /* wideband FFT: FFT_S (0.4 s), an even length (FFTW plans any size) */
    int NF = 2 * (int)lround(0.5 * FFT_S * fd);
    if (NF > NFFT_MAX)
        NF = NFFT_MAX;
    if (NF < 64)
        NF = 64;
    det->NF = NF;
    double sf2 = 0.0;
    for (int n = 0; n < NF; n++) {
        det->fwin[n] = (float)(0.5 - 0.5 * cos(2.0 * M_PI * (n + 0.5) / NF));
        sf2 += (double)det->fwin[n] * (double)det->fwin[n];
    }
    det->fft_norm = fd * sf2;
    for (int k = 0; k <= NF / 2; k++) {
        double g2 = hdec2_at(h, L, fs, k * fd / NF);
        det->fginv[k] = (float)(g2 > 1e-3 ? 1.0 / g2 : 0.0);
    }
    det->fft_lo = (int)ceil(10.0 * NF / fd);
    det->fft_hi = (int)floor(fmin(0.35 * fd, 2.5 * det->band_hi) * NF / fd);
    det->fft_nlo = (int)fmax(1.0, floor((det->band_lo - 25.0) * NF / fd));
    det->fft_nhi = (int)fmin(NF / 2 - 1, ceil((det->band_hi + 25.0) * NF / fd));
    free(h);
    return 0;
}

int det_validate(const torsio_detect_config *c)
{
    if ((c->inputs & TORSIO_IN_IQ) == 0 ||
        (c->inputs &
         ~(unsigned)(TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF | TORSIO_IN_ID_REF)))
        return TORSIO_DETECT_ERR_INPUTS;
    if (!is_fin(c->sample_rate) || c->sample_rate < 200.0)
        return TORSIO_DETECT_ERR_RATE;
    if (c->sample_rate > 1e7)
        return TORSIO_DETECT_ERR_RATE_HIGH;
    if (!is_fin(c->band_lo) || !is_fin(c->band_hi))
        return TORSIO_DETECT_ERR_BAND;
    if (!(c->band_lo == 0.0 && c->band_hi == 0.0)) {
        if (c->band_lo <= 0.0 || c->band_hi <= c->band_lo || c->band_hi >= 0.5 * c->sample_rate)
            return TORSIO_DETECT_ERR_BAND;
        if (c->sample_rate <= 4.0 * c->band_hi)
            return TORSIO_DETECT_ERR_RATE;
    }
    if (!is_fin(c->false_alarm_per_h) || c->false_alarm_per_h <= 0.0 ||
        c->false_alarm_per_h > 3600.0)
        return TORSIO_DETECT_ERR_FALARM;
    if (!is_fin(c->min_amp_A) || c->min_amp_A < 0.0 || !is_fin(c->min_axle_kNm) ||
        c->min_axle_kNm < 0.0)
        return TORSIO_DETECT_ERR_AMPLITUDE;
    if (!is_fin(c->min_duration) || c->min_duration < 0.0 || c->min_duration > 60.0)
        return TORSIO_DETECT_ERR_DURATION;
    if (!is_fin(c->range_A) || c->range_A <= 0.0)
        return TORSIO_DETECT_ERR_RANGE;
    if (c->n_lines < 0 || c->n_lines > TORSIO_DETECT_MAX_LINES)
        return TORSIO_DETECT_ERR_LINES;
    for (int i = 0; i < c->n_lines; i++)
        if (!is_fin(c->lines_hz[i]) || c->lines_hz[i] <= 0.0 ||
            c->lines_hz[i] >= 0.5 * c->sample_rate)
            return TORSIO_DETECT_ERR_LINES;
    return 0;
}

/* i1q per axle torque [A/(N m)] at mode frequency f through the loop running now: at the stator
 * frequency given (torsio_detect_set_stator_hz), else at standstill. */
static double loop_gain(const torsio_detector *det, double f)
{
    double f1 = det->f1_hz;
    if (f1 >= 0.0 && det->f1_step > 0.0) { /* NaN: unknown */
        double y[N_WEAR], x = f1 / det->f1_step;
        if (!(x < N_F1TAB - 1.0)) /* beyond the table (compared before the cast) */
            x = N_F1TAB - 1.0;
        int j = (int)x < N_F1TAB - 2 ? (int)x : N_F1TAB - 2;
        double t = x - j;
        for (int w = 0; w < N_WEAR; w++)
            y[w] = det->wear_iqf1[w][j] + t * (det->wear_iqf1[w][j + 1] - det->wear_iqf1[w][j]);
        return det_interp1(det->wear_f0, y, N_WEAR, f);
    }
    return det_interp1(det->wear_f0, det->wear_iq, N_WEAR, f);
}

/* The same for the reported axle torque: NaN while the reference shows the loop open
 * (det_loop_mean), where i1q carries 3-10 x more per kN m than the closed loop's gain (a figure
 * through that gain read 117-150 % high): the event then takes the open loop's gain instead
 * (det_events.c fill_event, det_open_gain); the limit keeps the closed loop's gain (the open
 * loop's is larger: the safe side). */
double det_iq_per_axle(const torsio_detector *det, double f)
{
    return det->loop_open ? NAN : loop_gain(det, f);
}

/* Is the current loop open? Only the reference can prove it: a closed loop holds i1q within
 * loop_sag_A of i1q* (closed_loop_sag), in a slip and through the protection's ramps, which are
 * in the reference; at the inverter's voltage limit it cannot (a runaway slip: i1q 150-300 A
 * under its reference for seconds). Through i1q alone a commanded ramp down sags i1q as the
 * voltage limit does (gain10's rule from the level before the slip nulled the axle torque of
 * every event inside a protected slip: reverted, 7e77b4c), so without the reference the loop is
 * taken as closed. LOOP_N means in a row over (under) the bound open (close) it: a step of the
 * reference leaves its error for a fraction of one mean (1 / (2 pi f_bw_i) = 1 ms at 150 Hz). */
#define LOOP_N 2 /* 10 ms means in a row to change the loop's state */
void det_loop_mean(torsio_detector *det, double mq)
{
    if (det->iq_ref < 0)
        return;
    int open = fabs(mq) > det->loop_sag_A; /* NaN: closed */
    det->loop_run = open == det->loop_open ? 0 : det->loop_run + 1;
    if (det->loop_run >= LOOP_N) {
        det->loop_open = open;
        det->loop_run = 0;
    }
}

/* Amplitude limit in A at frequency f. */
double det_amp_limit(const torsio_detector *det, double f)
{
    double a = 0.0, b = 0.0;
    if (det->cfg.min_amp_A > 0.0)
        a = det->cfg.min_amp_A;
    if (det->cfg.min_axle_kNm > 0.0)
        b = det->cfg.min_axle_kNm * 1e3 * loop_gain(det, f);
    if (a > 0.0 && b > 0.0)
        return fmin(a, b);
    return a > 0.0 ? a : b;
}

double det_zeta_to_d(const torsio_detector *det, double f, double zeta)
{
    int w = 0;
    double best = 1e9;
    for (int i = 0; i < N_WEAR; i++)
        if (fabs(det->wear_f0[i] - f) < best) {
            best = fabs(det->wear_f0[i] - f);
            w = i;
        }
    return det_interp1(det->tab_z[w], det->tab_d, N_DAMP, zeta);
}
