/* The latency limits the detectors are compared with. Sequential: Lorden (1971, Ann. Math.
 * Statist. 42) showed that any procedure with mean time between false alarms T has worst-case
 * mean delay at least ~ ln(T I)/I, with I the Kullback-Leibler information per unit time, and that
 * CUSUM (Page 1954) attains it; Lai (1998, IEEE Trans. Inf. Theory 44) gives the refinement
 * (ln(T I) - 1)/I used here (Basseville & Nikiforov 1993, ch. 5, for the Gaussian case). For a
 * sinusoid of amplitude a in white Gaussian noise of one-sided density N0, I = C/N0, C = a^2/2.
 * Fixed window: the Neyman-Pearson detector of a known signal (Kay, Fundamentals of Statistical
 * Signal Processing vol. 2, 1998, §4.3: P_D = Q(Q^-1(P_FA) - sqrt(d^2)), d^2 = 2E/N0). */
#include "torsio/bench.h"

#include <math.h>

double torsio_bench_cusum_delay(double I, double T)
{
    if (!(I > 0) || !(T > 0) || !isfinite(I) || !isfinite(T) || T * I <= M_E)
        return NAN;
    return (log(T * I) - 1.0) / I;
}

/* Q(x) = P(N(0,1) > x) */
static double qfun(double x) { return 0.5 * erfc(x / M_SQRT2); }

double torsio_bench_qinv(double p)
{
    if (!(p > 0 && p < 1))
        return NAN;
    /* bisection on the monotone Q to full double precision: no closed form exists */
    double lo = -40, hi = 40;
    for (int k = 0; k < 200 && hi - lo > 1e-13; k++) {
        double m = 0.5 * (lo + hi);
        if (qfun(m) > p)
            lo = m;
        else
            hi = m;
    }
    return 0.5 * (lo + hi);
}

/* d(T) - (Q^-1(T/T_fa) - Q^-1(pd)): increasing in T; the root is the window */
static double np_gap(double T, double I, double Tfa, double qpd)
{
    return sqrt(2.0 * I * T) - (torsio_bench_qinv(T / Tfa) - qpd);
}

double torsio_bench_np_window(double I, double Tfa, double pd)
{
    if (!(I > 0) || !(Tfa > 0) || !(pd > 0 && pd < 1))
        return NAN;
    double qpd = torsio_bench_qinv(pd);
    double lo = Tfa * 1e-15, hi = 0.5 * Tfa;
    if (np_gap(lo, I, Tfa, qpd) >= 0)
        return lo;
    if (np_gap(hi, I, Tfa, qpd) < 0)
        return NAN;
    for (int k = 0; k < 200 && hi - lo > 1e-12 * hi; k++) {
        double m = sqrt(lo * hi); /* geometric: T spans many decades */
        if (np_gap(m, I, Tfa, qpd) < 0)
            lo = m;
        else
            hi = m;
    }
    return 0.5 * (lo + hi);
}

double torsio_bench_cusum_delay_varying(const double *I, int64_t n, double fs, double Tfa)
{
    if (!I || n <= 0 || !(fs > 0) || !(Tfa > 0))
        return NAN;
    double acc = 0; /* int_0^t I dt */
    for (int64_t k = 0; k < n; k++) {
        double Ik = I[k] > 0 && isfinite(I[k]) ? I[k] : 0.0;
        double t0 = (double)k / fs, dt = 1.0 / fs;
        double need0 = 0;
        /* within this sample the rate is constant: solve acc + Ik s = ln(Tfa Ibar) - 1 for s by
         * fixed point on the (slowly varying) log term */
        if (Ik <= 0) {
            continue;
        }
        double s = dt;
        for (int it = 0; it < 30; it++) {
            double D = t0 + s, Ibar = (acc + Ik * s) / D;
            need0 = Tfa * Ibar > M_E ? log(Tfa * Ibar) - 1.0 : INFINITY;
            double s_new = (need0 - acc) / Ik;
            if (!(s_new > 0))
                s_new = 0;
            if (fabs(s_new - s) < 1e-12)
                break;
            s = s_new;
        }
        if (s <= dt && isfinite(need0) && acc + Ik * s >= need0 - 1e-12)
            return t0 + s;
        acc += Ik * dt;
    }
    return NAN;
}
