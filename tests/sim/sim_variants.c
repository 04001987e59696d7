/* Controller variants (docs/scenario.md, docs/model.md §4-§5): each key's physical effect.
 *
 * Current loop (FOC motor, Level 1, sensors off, demand ramp 3 -> 10 kN m at the drive's
 * 20 kN m/s, 10 m/s):
 * - motor.f_bw_i: the PI gains (sigma L1 w_c, Rs w_c) make the closed loop w_c / (s + w_c), so a
 *   reference ramping at S [A/s] is followed with the lag S / (2 pi f). With the true speed in
 *   the feed-forward and observer (tau_speed 0): within 1 % at 50, 150 and 300 Hz.
 * - motor.tau_speed: the lagged speed in the back-EMF feed-forward and the observer adds to that
 *   lag in proportion to tau (2, 5, 10 ms: ratios 2.5 and 2 within 5 %; 79-82 A/s per s measured).
 * - motor.decoupling: after a torque step (drive demand_ramp 1e6 N m/s, 20 m/s) i1q lags its
 *   reference; decoupling from the references leaves the coupling voltage -w_k sigma L1 (i1q* -
 *   i1q) in the d axis, from the measured currents not. The i1d difference of the two runs is
 *   that voltage through the d loop, w_c / (s + w_c) . s / (s + Rs / sigma L1) / sigma L1,
 *   integrated from the run's own f1 and currents: peak within 10 %, correlation > 0.75 (0.85
 *   measured; the q error itself differs a little between the runs).
 * Protection (ideal torque source at 1 kN m, free wheels: the slip velocity ramps linearly):
 * - antislip.speed_source "rotor_lagged" with tau_speed: a first-order lag of tau delays a ramp
 *   by tau, so the detection comes tau after "true" (the unlagged rotor speed): 10 and 20 ms
 *   within 1 ms.
 * - antislip.speed_source "slowest_axle" and antislip.a_ref: the detection time equals the
 *   documented rule (reference rising at most a_ref) replayed on the run's rotor speed within
 *   3 ms, and a_ref 3 m/s^2 detects later than 0.8.
 * - the encoder channel omega_R_meas follows the controller's lag: in steady acceleration a it
 *   trails omega_R by a (tau + window) within 3 % (half a window from counting over it, half from
 *   holding the count).
 * - motor.preset "classic" equals the same keys set one by one, sample for sample, on a drive
 *   whose own settings differ. */
#include "check.h"
#include "sim_common.h"

#include <string.h>

static void foc_ramp(torsio_scenario *sc, double v0)
{
    torsio_scenario_default(sc);
    sc->duration = 0.6;
    sc->v0 = v0;
    sc->M_start = 3000.0;
    sc->M_demand = 10000.0;
    sc->n_points[0] = sc->n_points[1] = 1;
    sc->points[0][0].level = sc->points[1][0].level = 1.0;
    sc->q_rms = 0.0;
    ideal_sensors(sc);
}

/* mean of x_ref - x and slope of x_ref over [t0, t1] */
static void lag_and_slope(const torsio_sim_result *r, int ch, int ch_ref, double t0, double t1,
                          double *lag, double *slope)
{
    int64_t k0 = (int64_t)(t0 * r->fs), k1 = (int64_t)(t1 * r->fs);
    double s = 0.0;
    for (int64_t k = k0; k < k1; k++)
        s += (double)r->data[ch_ref][k] - r->data[ch][k];
    *lag = s / (double)(k1 - k0);
    *slope = ((double)r->data[ch_ref][k1] - r->data[ch_ref][k0]) / (t1 - t0);
}

static double ramp_lag(double f_bw, double tau, double *S)
{
    torsio_scenario sc;
    foc_ramp(&sc, 10.0);
    sc.f_bw_i = f_bw;
    sc.tau_speed = tau;
    sc.decoupling = 1;
    torsio_sim_result *r = run_or_die(NULL, &sc);
    double lag;
    lag_and_slope(r, TORSIO_CH_I1Q, TORSIO_CH_I1Q_REF, 0.1, 0.3, &lag, S);
    torsio_sim_result_free(r);
    return lag;
}

static void current_loop(void)
{
    /* bandwidth: lag of a ramp (true speed in the feed-forward and observer: first order) */
    static const double fb[3] = {50.0, 150.0, 300.0};
    for (int j = 0; j < 3; j++) {
        double S, lag = ramp_lag(fb[j], 0.0, &S);
        double want = S / (2.0 * M_PI * fb[j]);
        printf("f_bw_i %3.0f Hz: i1q* slope %.0f A/s, lag %.4f A (S / 2 pi f = %.4f A)\n", fb[j], S,
               lag, want);
        CHECK(S > 1000.0, "the reference ramps (%.0f A/s)", S);
        CHECK_REL(lag, want, 0.01, "current-loop lag of a ramp");
    }
    /* speed lag: the lagged speed in the back-EMF feed-forward and the observer adds a tracking
     * error that grows in proportion to tau (measured: 82, 81, 79 A/s at 2, 5, 10 ms) */
    static const double tau[3] = {0.002, 0.005, 0.010};
    double ex[3];
    for (int j = 0; j < 3; j++) {
        double S, lag = ramp_lag(150.0, tau[j], &S);
        ex[j] = lag - S / (2.0 * M_PI * 150.0);
        printf("tau_speed %2.0f ms: extra lag %.4f A (%.1f A/s per s of lag)\n", 1e3 * tau[j],
               ex[j], ex[j] / tau[j]);
    }
    CHECK(ex[0] > 0.05, "a speed lag adds a tracking error (%.4f A)", ex[0]);
    CHECK_REL(ex[1] / ex[0], 2.5, 0.05, "extra lag proportional to tau (5 vs 2 ms)");
    CHECK_REL(ex[2] / ex[1], 2.0, 0.05, "extra lag proportional to tau (10 vs 5 ms)");

    /* decoupling: the d-current difference between the variants is the d loop's response to
     * the coupling voltage the reference decoupling leaves, -w_k sigma L1 (i1q* - i1q): with the
     * PI gains sigma L1 w_c, Rs w_c the d error obeys e' = -w_c e - w_k (i1q* - i1q) (the plant's
     * sigma L1 cancels) behind the high pass s / (s + Rs / sigma L1) of the integral action,
     * integrated here from the reference run's f1 and i1q channels. */
    torsio_drive dq;
    torsio_drive_default(&dq);
    dq.demand_ramp = 1e6; /* 3 -> 10 kN m in 7 ms: a q error of tens of A */
    torsio_sim_result *rr[2];
    for (int dm = 0; dm < 2; dm++) {
        torsio_scenario sc;
        foc_ramp(&sc, 20.0);
        sc.decoupling = dm;
        rr[dm] = run_or_die(&dq, &sc);
    }
    const torsio_sim_result *r0 = rr[0], *r1 = rr[1];
    double wc = 2.0 * M_PI * dq.f_bw_i, dt = 1.0 / r0->fs, e = 0.0;
    double ea = exp(-wc * dt), eb = (1.0 - ea) / wc; /* exact for input held over a sample */
    /* and the plant's own pole a = Rs / sigma L1, the integral action's high pass s / (s + a) */
    double L2 = dq.Lh + dq.L2s, Rs = dq.R1 + (dq.Lh / L2) * (dq.Lh / L2) * dq.R2;
    double pa = Rs / torsio_drive_sigma_L1(&dq), pe = exp(-pa * dt), lp = 0.0;
    double pk_pred = 0.0, pk_got = 0.0, pk_eq = 0.0, sgp = 0.0, sgg = 0.0, spp = 0.0;
    for (int64_t k = 0; k < (int64_t)(0.1 * r0->fs); k++) {
        double eq = (double)r0->data[TORSIO_CH_I1Q_REF][k] - r0->data[TORSIO_CH_I1Q][k];
        double wk = 2.0 * M_PI * r0->data[TORSIO_CH_F1][k];
        double u = -wk * eq;
        lp = pe * lp + (1.0 - pe) / pa * u;
        e = ea * e + eb * (u - pa * lp);
        double got = (double)r0->data[TORSIO_CH_I1D][k] - r1->data[TORSIO_CH_I1D][k];
        pk_eq = fmax(pk_eq, fabs(eq));
        pk_pred = fmax(pk_pred, fabs(e));
        pk_got = fmax(pk_got, fabs(got));
        sgp += got * e;
        sgg += got * got;
        spp += e * e;
    }
    double corr = sgp / sqrt(sgg * spp);
    printf("decoupling: peak q error %.1f A; i1d(reference) - i1d(measured): peak %.3f A, "
           "predicted %.3f A, correlation %.3f\n",
           pk_eq, pk_got, pk_pred, corr);
    CHECK(pk_eq > 20.0, "the step gives a q error (%.1f A)", pk_eq);
    CHECK(pk_got > 0.5, "the decoupling variants differ (%.3f A)", pk_got);
    CHECK_REL(pk_got, pk_pred, 0.10, "peak d-current difference of the decoupling variants");
    CHECK(corr > 0.75, "d-current difference and its prediction correlate %.3f", corr);
    torsio_sim_result_free(rr[0]);
    torsio_sim_result_free(rr[1]);
}

/* Torque source, free wheels, protection on: the slip velocity ramps from 0. */
static void free_spin(torsio_scenario *sc)
{
    bare_scenario(sc, 1000.0, 1.0);
    sc->antislip = 1;
    sc->noise_A = 0.0;
}

static double detect(const torsio_scenario *sc, torsio_sim_result **keep)
{
    torsio_sim_result *r = run_or_die(NULL, sc);
    double t = r->antislip_detect_time;
    if (keep)
        *keep = r;
    else
        torsio_sim_result_free(r);
    return t;
}

static void protection(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    torsio_scenario sc;
    free_spin(&sc);
    sc.as_speed_source = TORSIO_AS_SRC_TRUE;
    torsio_sim_result *rt = NULL;
    double t_true = detect(&sc, &rt);
    CHECK(isfinite(t_true) && t_true > 0.1, "true-speed detection at %.4f s", t_true);
    sc.as_speed_source = TORSIO_AS_SRC_ROTOR_LAGGED;
    static const double tau[2] = {0.010, 0.020};
    for (int j = 0; j < 2; j++) {
        sc.tau_speed = tau[j];
        double t = detect(&sc, NULL);
        printf("protection: true speed %.4f s, rotor lagged by %.0f ms %.4f s (+%.2f ms)\n", t_true,
               1e3 * tau[j], t, 1e3 * (t - t_true));
        CHECK_NEAR(t - t_true, tau[j], 0.001, "detection delay of the speed lag");
    }
    /* slowest axle: crossing predicted from the trace */
    static const double aref[2] = {0.8, 3.0};
    double t_sa[2];
    for (int j = 0; j < 2; j++) {
        free_spin(&sc);
        sc.as_speed_source = TORSIO_AS_SRC_SLOWEST_AXLE;
        sc.as_a_ref = aref[j];
        torsio_sim_result *rs = NULL;
        t_sa[j] = detect(&sc, &rs);
        /* the documented rule replayed on the run's own rotor speed (the same as without
         * protection until the detection): lagged speed wm' = (wR -
         * wm) / tau, reference v' = a_ref tanh(rate / a_ref) (rate = (wm r / i - v) / 20 ms) */
        double tp = NAN, dt = 1.0 / rs->fs, tauj = d.tau_speed;
        double wm = rs->data[TORSIO_CH_OMEGA_R][0], vr = wm * d.r_w / d.i;
        for (int64_t k = 1; k < rs->frames; k++) {
            double wr = rs->data[TORSIO_CH_OMEGA_R][k - 1];
            double rate = (wm * d.r_w / d.i - vr) / 0.020;
            vr += dt * (rate > 0.0 ? aref[j] * tanh(rate / aref[j]) : rate);
            wm += dt * (wr - wm) / tauj;
            if (wm * d.r_w / d.i - vr >= d.as_w_trigger) {
                tp = (double)k * dt;
                break;
            }
        }
        printf("protection: slowest axle a_ref %.1f m/s^2 detects at %.4f s (predicted %.4f s)\n",
               aref[j], t_sa[j], tp);
        CHECK_NEAR(t_sa[j], tp, 0.003, "slowest-axle detection");
        torsio_sim_result_free(rs);
    }
    CHECK(t_sa[1] > t_sa[0] + 0.002, "a larger a_ref detects later: %.4f vs %.4f s", t_sa[1],
          t_sa[0]);
    torsio_sim_result_free(rt);

    /* encoder channel: lag tau + window in steady acceleration (the count over a window lags
     * by half a window, holding it for the next window by another half) */
    for (int j = 0; j < 2; j++) {
        free_spin(&sc);
        sc.antislip = 0;
        sc.tau_speed = tau[j];
        sc.enc_noise = 0.0;
        torsio_sim_result *r = run_or_die(NULL, &sc);
        int64_t k0 = (int64_t)(0.3 * r->fs), k1 = (int64_t)(0.9 * r->fs);
        double lag = 0.0;
        for (int64_t k = k0; k < k1; k++)
            lag += (double)r->data[TORSIO_CH_OMEGA_R][k] - r->data[TORSIO_CH_OMEGA_R_MEAS][k];
        lag /= (double)(k1 - k0);
        double a = ((double)r->data[TORSIO_CH_OMEGA_R][k1] - r->data[TORSIO_CH_OMEGA_R][k0]) /
                   ((double)(k1 - k0) / r->fs);
        double want = a * (tau[j] + sc.enc_window);
        printf("encoder: omega_R rises %.2f rad/s^2, omega_R_meas trails by %.4f rad/s (want "
               "%.4f)\n",
               a, lag, want);
        CHECK_REL(lag, want, 0.03, "encoder channel lag");
        torsio_sim_result_free(r);
    }
}

static void classic_preset(void)
{
    torsio_scenario a, b;
    torsio_scenario_default(&a);
    a.duration = 0.5;
    b = a;
    char msg[300];
    int rc =
        torsio_scenario_from_json("{\"motor\": {\"preset\": \"classic\"}}", &a, msg, sizeof msg);
    CHECK(rc == 0, "preset classic: %s", msg);
    b.ideal_orient = 0;
    b.speed_ff = 1;
    b.tau_speed = 0.010;
    b.decoupling = 0;
    b.f_bw_i = 150.0;
    b.as_speed_source = TORSIO_AS_SRC_ROTOR_LAGGED;
    torsio_drive d;
    torsio_drive_default(&d);
    d.decouple_measured = 1; /* a drive that differs: the preset must override it */
    d.f_bw_i = 80.0;
    torsio_sim_result *ra = run_or_die(&d, &a), *rb = run_or_die(&d, &b);
    int same = ra->frames == rb->frames;
    for (int ch = 0; same && ch < TORSIO_CH_DEFAULT_COUNT; ch++)
        same = memcmp(ra->data[ch], rb->data[ch], (size_t)ra->frames * sizeof(float)) == 0;
    CHECK(same, "preset classic differs from its keys set one by one");
    torsio_sim_result_free(ra);
    torsio_sim_result_free(rb);
}

int main(void)
{
    current_loop();
    protection();
    classic_preset();
    return check_report();
}
