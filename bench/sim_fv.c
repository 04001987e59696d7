/* Tractive effort curve of a drive (docs/model.md, "Field weakening and the voltage limit"):
 * steady full-demand runs from standstill to the top speed (1 s each, no wheel-load variation,
 * no protection, Level 1), the mean force at the rail n_ws Q0 sum mu (1 + q) over the last third
 * against the ideal min(n_ws i M_max / r_w, n_ws P_max / v); and one acceleration run from rest
 * (Level 1, default excitation) whose force, filtered over 1 s, is the curve a user would see.
 * Prints the table and writes gnuplot data and, with gnuplot installed, the figure.
 * Usage: torsio_bench_fv [out.png] [accel_seconds]   (default docs/fv.png, 600 s) */
#include "torsio/sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static double rail_force(const torsio_drive *d, const torsio_sim_result *r, int64_t k)
{
    return d->n_ws * d->Q0 *
           (r->data[TORSIO_CH_MU_L][k] * (1.0 + r->data[TORSIO_CH_Q_L][k]) +
            r->data[TORSIO_CH_MU_R][k] * (1.0 + r->data[TORSIO_CH_Q_R][k]));
}

static double ideal(const torsio_drive *d, double v)
{
    double F = d->n_ws * d->i * d->M_max / d->r_w;
    return v > 0.0 && d->n_ws * d->P_max / v < F ? d->n_ws * d->P_max / v : F;
}

int main(int argc, char **argv)
{
    const char *png = argc > 1 ? argv[1] : "docs/fv.png";
    double T = argc > 2 ? atof(argv[2]) : 600.0;
    if (!(T > 1.0 && T <= 3600.0)) {
        fprintf(stderr, "accel_seconds must be in (1, 3600]\n");
        return 2;
    }
    torsio_drive d;
    torsio_drive_default(&d);
    const double vmax = 200.0 / 3.6;
    char dat[600], dat2[600];
    snprintf(dat, sizeof dat, "%s.steady.dat", png);
    snprintf(dat2, sizeof dat2, "%s.accel.dat", png);
    FILE *f = fopen(dat, "w"), *g = fopen(dat2, "w");
    if (!f || !g) {
        perror(dat);
        return 1;
    }
    printf("%8s %10s %10s %8s\n", "v km/h", "F kN", "ideal kN", "dev %");
    double worst = 0.0;
    for (int j = 0; j <= 40; j++) {
        torsio_scenario sc;
        torsio_scenario_default(&sc);
        sc.duration = 1.0;
        sc.v0 = vmax * j / 40.0;
        sc.n_points[0] = sc.n_points[1] = 1;
        sc.q_rms = 0.0;
        sc.antislip = 0;
        sc.fs = 1000.0;
        torsio_sim_result *r = NULL;
        char msg[600];
        if (torsio_sim_run(&d, &sc, &r, msg, sizeof msg) != 0) {
            fprintf(stderr, "v0 %.2f: %s\n", sc.v0, msg);
            return 1;
        }
        int64_t n = r->frames, k0 = n - n / 3;
        double F = 0.0, v = 0.0;
        for (int64_t k = k0; k < n; k++) {
            F += rail_force(&d, r, k);
            v += r->data[TORSIO_CH_V][k];
        }
        F /= (double)(n - k0);
        v /= (double)(n - k0);
        double Fi = ideal(&d, v);
        if (fabs(F / Fi - 1.0) > worst)
            worst = fabs(F / Fi - 1.0);
        printf("%8.1f %10.1f %10.1f %8.2f\n", 3.6 * v, F / 1e3, Fi / 1e3, 100.0 * (F / Fi - 1.0));
        fprintf(f, "%.4f %.4f %.4f\n", 3.6 * v, F / 1e3, Fi / 1e3);
        torsio_sim_result_free(r);
    }
    printf("steady points: worst deviation %.2f %%\n", 100.0 * worst);

    /* acceleration from rest on dry rail */
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = T;
    sc.v0 = 0.0;
    sc.n_points[0] = sc.n_points[1] = 1;
    sc.fs = 200.0;
    torsio_sim_result *r = NULL;
    char msg[600];
    if (torsio_sim_run(&d, &sc, &r, msg, sizeof msg) != 0) {
        fprintf(stderr, "acceleration run: %s\n", msg);
        return 1;
    }
    int64_t w = (int64_t)sc.fs; /* 1 s mean */
    double vend = 0.0;
    for (int64_t k = 0; k + w <= r->frames; k += w / 2) {
        double F = 0.0, v = 0.0;
        for (int64_t j = k; j < k + w; j++) {
            F += rail_force(&d, r, j);
            v += r->data[TORSIO_CH_V][j];
        }
        F /= (double)w;
        v /= (double)w;
        vend = v;
        fprintf(g, "%.4f %.4f %.3f\n", 3.6 * v, F / 1e3, (double)k / sc.fs);
    }
    printf("acceleration from rest: %.0f km/h after %.0f s\n", 3.6 * vend, T);
    torsio_sim_result_free(r);
    fclose(f);
    fclose(g);
    char cmd[4096];
    snprintf(cmd, sizeof cmd,
             "gnuplot -e \"set terminal pngcairo size 900,560 font 'DejaVu Sans,11'; "
             "set output '%s'; set xlabel 'speed [km/h]'; set ylabel 'tractive effort [kN]'; "
             "set grid; set key top right; set xrange [0:210]; set yrange [0:300]; "
             "set title 'Default drive (4 x 1.6 MW): tractive effort at the rail'; "
             "plot '%s' u 1:3 w l lw 2 lc rgb '#999999' t 'min(F_{max}, P/v)', "
             "'%s' u 1:2 w l lw 1.5 lc rgb '#1f77b4' t 'acceleration from rest, 1 s means', "
             "'%s' u 1:2 w p pt 7 ps 0.8 lc rgb '#d62728' t 'steady runs'\"",
             png, dat, dat2, dat);
    if (system(cmd) != 0) {
        fprintf(stderr, "gnuplot failed; the data are in %s and %s\n", dat, dat2);
        return 1;
    }
    remove(dat);
    remove(dat2);
    printf("wrote %s\n", png);
    return 0;
}
