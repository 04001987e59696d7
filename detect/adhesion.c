/* Wheel-rail adhesion laws of docs/model.md §2: the seed's double-exponential slip characteristic
 * (Fridrichovsky & Sulc, eqs 17-18) and Polach's law (Wear 258 (2005) 992-1000, eqs 4 and 12),
 * each with the adhesion Level interpolating every parameter linearly between the wet (L = 0) and
 * dry (L = 1) sets, extended to negative creep as odd functions. Derivatives are analytic, since
 * the linearisation and the simulator's Jacobian both need dmu/ds. */
#include "torsio/drive.h"

#include <math.h>

static double lerp(double wet, double dry, double level) { return wet + (dry - wet) * level; }

static double clamp01(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }

/* Seed eq. 17 for s >= 0. */
static double dexp_mu(const torsio_drive *d, double L, double s, double *dmu)
{
    double mu_max = lerp(d->dexp_wet.mu_MAX, d->dexp_dry.mu_MAX, L);
    double tau1 = lerp(d->dexp_wet.tau1, d->dexp_dry.tau1, L);
    double mu_red = lerp(d->dexp_wet.mu_RED, d->dexp_dry.mu_RED, L);
    double tau2 = lerp(d->dexp_wet.tau2, d->dexp_dry.tau2, L);
    double s0 = lerp(d->dexp_wet.s0, d->dexp_dry.s0, L);
    double e1 = exp(-s / tau1);
    double mu = mu_max * (1.0 - e1);
    double g = mu_max / tau1 * e1;
    if (s > s0) { /* h(s - s0), seed eq. 18 */
        double e2 = exp(-(s - s0) / tau2);
        mu -= mu_red * (1.0 - e2);
        g -= mu_red / tau2 * e2;
    }
    *dmu = g;
    return mu;
}

/* Polach 2005 for s >= 0 at creep-floor speed V. */
static double polach_mu(const torsio_drive *d, double L, double s, double V, double *dmu)
{
    double kA = lerp(d->polach_wet.k_A, d->polach_dry.k_A, L);
    double kS = lerp(d->polach_wet.k_S, d->polach_dry.k_S, L);
    double mu0 = lerp(d->polach_wet.mu0, d->polach_dry.mu0, L);
    double A = lerp(d->polach_wet.A, d->polach_dry.A, L);
    double B = lerp(d->polach_wet.B, d->polach_dry.B, L);
    double w = s * V; /* slip velocity [m/s] */
    double eb = exp(-B * w);
    double m = mu0 * ((1.0 - A) * eb + A);     /* friction falling with slip velocity (eq. 12) */
    double dm = -mu0 * (1.0 - A) * B * V * eb; /* dm/ds */
    double K = d->eps_per_creep;
    double eps = K * s / m; /* gradient of tangential stress in the contact */
    double deps = K / m - K * s * dm / (m * m);
    double ka = kA * eps, ks = kS * eps;
    /* Denominator 1 + (k_A eps)^2, not the mis-transcribed 1 + k_A eps^2. */
    double f = ka / (1.0 + ka * ka) + atan(ks);
    double df = kA * (1.0 - ka * ka) / ((1.0 + ka * ka) * (1.0 + ka * ka)) + kS / (1.0 + ks * ks);
    *dmu = 2.0 / M_PI * (dm * f + m * df * deps);
    return 2.0 / M_PI * m * f;
}

double torsio_adhesion_mu(const torsio_drive *d, double level, double s, double v, double *dmu_ds)
{
    double L = clamp01(level);
    double sign = s < 0.0 ? -1.0 : 1.0;
    double a = fabs(s), g = 0.0, mu;
    if (d->law == TORSIO_ADHESION_POLACH) {
        double V = fabs(v) > d->v_min ? fabs(v) : d->v_min;
        mu = polach_mu(d, L, a, V, &g);
    } else {
        mu = dexp_mu(d, L, a, &g);
    }
    if (dmu_ds)
        *dmu_ds = g; /* even derivative of an odd function */
    return sign * mu;
}

void torsio_adhesion_peak(const torsio_drive *d, double level, double v, double *s_peak,
                          double *mu_peak)
{
    /* Coarse log-spaced scan, then golden-section refinement around the best sample. */
    double best_s = 1e-4, best = -1.0;
    const int n = 400;
    for (int k = 0; k <= n; k++) {
        double s = 1e-4 * pow(1e4, (double)k / n);
        double mu = torsio_adhesion_mu(d, level, s, v, NULL);
        if (mu > best) {
            best = mu;
            best_s = s;
        }
    }
    double ratio = pow(1e4, 1.0 / n);
    double a = best_s / ratio, b = best_s * ratio;
    const double gr = 0.5 * (sqrt(5.0) - 1.0);
    for (int it = 0; it < 60; it++) {
        double x1 = b - gr * (b - a), x2 = a + gr * (b - a);
        if (torsio_adhesion_mu(d, level, x1, v, NULL) > torsio_adhesion_mu(d, level, x2, v, NULL))
            b = x2;
        else
            a = x1;
    }
    double s = 0.5 * (a + b);
    double mu = torsio_adhesion_mu(d, level, s, v, NULL);
    if (mu < best) { /* a kink (dexp at s0) can sit between samples; keep the best seen */
        s = best_s;
        mu = best;
    }
    if (s_peak)
        *s_peak = s;
    if (mu_peak)
        *mu_peak = mu;
}

double torsio_contact_damping(const torsio_drive *d, double level, double s, double v)
{
    double g = 0.0;
    torsio_adhesion_mu(d, level, s, v, &g);
    double V = fabs(v) > d->v_min ? fabs(v) : d->v_min;
    return d->Q0 * g * d->r_w * d->r_w / V;
}
