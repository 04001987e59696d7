/* Park transform with a PLL-tracked angle (cli/phases.h): a synthesised three-phase current of a
 * field-oriented drive — constant i1d, i1q = 860 A plus a 5 A modulation at 53 Hz, white noise of
 * 0.5 A on each phase — with the stator frequency sweeping 10 -> 90 Hz in 10 s (8 Hz/s, faster
 * than a slipping wheelset drives it) must give back the modulation. Stated tolerances, per 1 s
 * window (53 whole periods) after the first second:
 *   - modulation amplitude at 53 Hz within 3 % of 5 A (right id0), and of 5 A * iq/|i| (id0 = 0);
 *   - slow i1q within 1 % of 860 A (right id0), of |i| (id0 = 0);
 *   - modulation phase within 0.1 rad of the truth;
 *   - PLL frequency within 0.5 Hz of f1;
 * for three and for two recorded phases, forward and reverse rotation, and a wrong id0 (-20 %)
 * still within 3 % on the modulation (the error goes as 1 - cos of the angle error).
 * And the anti-slip protection's torque ramps (860 -> 100 A in 0.3 s and back, docs/model.md §4) at
 * f1 = 30 Hz: i1q followed within 1 A rms and 3 A peak of the truth (noise included), with no
 * more than 0.2 A of error at 53 Hz in any 0.2 s window: the transform adds nothing in the band
 * that the detector would have to reject. */
#include "check.h"
#include "phases.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define FS    5000.0
#define T_END 10.0
#define ID    320.0
#define IQ    860.0
#define AMOD  5.0
#define FMOD  53.0

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static double urand(void)
{
    rng = rng * 6364136223846793005ull + 1442695040888963407ull;
    return ((double)(rng >> 11) + 0.5) / 9007199254740992.0;
}
static double gauss(void) { return sqrt(-2.0 * log(urand())) * cos(2.0 * M_PI * urand()); }

typedef struct result {
    double amp_err_max;   /* worst relative amplitude error over the windows */
    double mean_err_max;  /* worst relative error of the slow i1q */
    double phase_err_max; /* worst modulation phase error [rad] */
    double freq_err_max;  /* worst PLL frequency error [Hz] */
} result;

/* Run one case; dir = +1 forward, -1 reverse. want_amp, want_mean: what i1q should show. */
static result run(int nphase, int dir, double id0, double want_amp, double want_mean)
{
    torsio_phases p;
    result r = {0, 0, 0, 0};
    CHECK(torsio_phases_init(&p, FS, nphase, id0, 0.0, 0.0) == 0, "init");
    long n = (long)(FS * T_END), win = (long)FS; /* 1 s = 53 whole periods */
    double sum = 0.0, re = 0.0, im = 0.0, fsum = 0.0, f1sum = 0.0;
    for (long k = 0; k < n; k++) {
        double t = (double)k / FS;
        double f1 = 10.0 + 8.0 * t;
        double th = dir * 2.0 * M_PI * (10.0 * t + 4.0 * t * t);
        double iq = IQ + AMOD * sin(2.0 * M_PI * FMOD * t);
        /* Flux frame -> stator: the current leads the flux in the direction of rotation. */
        double al = ID * cos(th) - dir * iq * sin(th), be = ID * sin(th) + dir * iq * cos(th);
        double abc[3] = {al, -0.5 * al + 0.5 * sqrt(3.0) * be, -0.5 * al - 0.5 * sqrt(3.0) * be};
        for (int j = 0; j < 3; j++)
            abc[j] += 0.5 * gauss();
        double q;
        torsio_phases_step(&p, abc, NULL, &q);
        if (k < (long)FS)
            continue; /* start-up */
        sum += q;
        re += q * sin(2.0 * M_PI * FMOD * t);
        im += q * cos(2.0 * M_PI * FMOD * t);
        fsum += dir * torsio_phases_freq(&p);
        f1sum += f1;
        if ((k + 1) % win == 0) {
            double amp = 2.0 * hypot(re, im) / (double)win, ph = atan2(im, re);
            double mean = sum / (double)win;
            double ea = fabs(amp - want_amp) / want_amp, em = fabs(mean - want_mean) / want_mean;
            double ef = fabs(fsum - f1sum) / (double)win;
            r.amp_err_max = ea > r.amp_err_max ? ea : r.amp_err_max;
            r.mean_err_max = em > r.mean_err_max ? em : r.mean_err_max;
            r.phase_err_max = fabs(ph) > r.phase_err_max ? fabs(ph) : r.phase_err_max;
            r.freq_err_max = ef > r.freq_err_max ? ef : r.freq_err_max;
            sum = re = im = fsum = f1sum = 0.0;
        }
    }
    return r;
}

static void expect(const char *what, result r, double amp_tol, double mean_tol)
{
    printf("%-34s amplitude err %.2f %%, slow i1q err %.2f %%, phase err %.3f rad, "
           "f1 err %.3f Hz\n",
           what, 100 * r.amp_err_max, 100 * r.mean_err_max, r.phase_err_max, r.freq_err_max);
    CHECK(r.amp_err_max <= amp_tol, "%s: modulation amplitude error %.3f %%", what,
          100 * r.amp_err_max);
    if (mean_tol > 0)
        CHECK(r.mean_err_max <= mean_tol, "%s: slow i1q error %.3f %%", what, 100 * r.mean_err_max);
    CHECK(r.phase_err_max <= 0.1, "%s: modulation phase error %.3f rad", what, r.phase_err_max);
    CHECK(r.freq_err_max <= 0.5, "%s: PLL frequency error %.3f Hz", what, r.freq_err_max);
}

/* Torque ramps: the error of the reconstructed i1q against the truth. */
static void ramps(void)
{
    torsio_phases p;
    CHECK(torsio_phases_init(&p, FS, 3, ID, 0.0, 0.0) == 0, "init");
    double th = 0.0, sq = 0.0, peak = 0.0, re = 0.0, im = 0.0, worst = 0.0;
    long n = (long)(5.0 * FS), cnt = 0, win = (long)(0.2 * FS);
    for (long k = 0; k < n; k++) {
        double t = (double)k / FS;
        double iq = t < 2.0   ? IQ
                    : t < 2.3 ? IQ - 760.0 * (t - 2.0) / 0.3
                    : t < 3.5 ? 100.0
                    : t < 3.8 ? 100.0 + 760.0 * (t - 3.5) / 0.3
                              : IQ;
        double al = ID * cos(th) - iq * sin(th), be = ID * sin(th) + iq * cos(th);
        double abc[3] = {al, -0.5 * al + 0.5 * sqrt(3.0) * be, -0.5 * al - 0.5 * sqrt(3.0) * be};
        for (int j = 0; j < 3; j++)
            abc[j] += 0.5 * gauss();
        th += 2.0 * M_PI * 30.0 / FS;
        double q;
        torsio_phases_step(&p, abc, NULL, &q);
        if (t < 1.0)
            continue;
        double e = q - iq;
        sq += e * e;
        cnt++;
        peak = fabs(e) > peak ? fabs(e) : peak;
        re += e * sin(2.0 * M_PI * FMOD * t);
        im += e * cos(2.0 * M_PI * FMOD * t);
        if ((k + 1) % win == 0) {
            double a = 2.0 * hypot(re, im) / (double)win;
            worst = a > worst ? a : worst;
            re = im = 0.0;
        }
    }
    double rms = sqrt(sq / (double)cnt);
    printf("%-34s i1q error %.2f A rms, %.2f A peak, %.3f A at 53 Hz\n",
           "torque ramps 860->100->860 A", rms, peak, worst);
    CHECK(rms <= 1.0, "ramps: i1q error %.2f A rms", rms);
    CHECK(peak <= 3.0, "ramps: i1q error %.2f A peak", peak);
    CHECK(worst <= 0.2, "ramps: %.3f A of error at 53 Hz", worst);
}

int main(void)
{
    double mag = hypot(ID, IQ);
    expect("3 phases, id0 right", run(3, +1, ID, AMOD, IQ), 0.03, 0.01);
    expect("2 phases, id0 right", run(2, +1, ID, AMOD, IQ), 0.03, 0.01);
    expect("3 phases, reverse rotation", run(3, -1, ID, AMOD, IQ), 0.03, 0.01);
    expect("3 phases, id0 = 0 (|i|)", run(3, +1, 0.0, AMOD * IQ / mag, mag), 0.03, 0.01);
    expect("3 phases, id0 20 % low", run(3, +1, 0.8 * ID, AMOD, IQ), 0.03, 0.0);

    ramps();

    torsio_phases p;
    CHECK(torsio_phases_init(&p, FS, 4, ID, 0, 0) != 0, "4 phases rejected");
    CHECK(torsio_phases_init(&p, 0.0, 3, ID, 0, 0) != 0, "rate 0 rejected");
    CHECK(torsio_phases_init(&p, FS, 3, -1.0, 0, 0) != 0, "negative id0 rejected");
    CHECK(torsio_phases_init(&p, 20.0, 3, ID, 0, 0) != 0, "rate too low for the PLL rejected");
    /* Zero current: no NaN out. */
    CHECK(torsio_phases_init(&p, FS, 3, ID, 0, 0) == 0, "init");
    double z[3] = {0, 0, 0}, d = 1, q = 1;
    for (int k = 0; k < 10; k++)
        torsio_phases_step(&p, z, &d, &q);
    CHECK(isfinite(d) && isfinite(q), "zero current gives finite output");
    return check_report();
}
