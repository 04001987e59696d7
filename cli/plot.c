/* gnuplot figures of traces (see plot.h). Data go to a temporary file next to the PNG, the
 * figure to a temporary name renamed into place, so a failure leaves nothing behind. */
#define _POSIX_C_SOURCE 200809L
#include "plot.h"
#include "util.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void sim_trace_view(const torsio_sim_result *r, torsio_trace *t, char (*names)[32],
                    char (*units)[16], float **data)
{
    memset(t, 0, sizeof *t);
    t->fs = r->fs;
    t->frames = r->frames;
    int n = 0;
    for (int k = 0; k < TORSIO_CH_COUNT; k++) {
        if (!r->data[k])
            continue;
        snprintf(names[n], 32, "%s", torsio_sim_channel_name(k));
        snprintf(units[n], 16, "%s", torsio_sim_channel_unit(k));
        data[n] = r->data[k];
        n++;
    }
    t->n_channels = n;
    t->names = names;
    t->units = units;
    t->data = data;
    t->n_labels = r->n_labels;
    t->labels = r->labels;
    t->antislip_detect_time = r->antislip_detect_time;
    t->level_after = r->scenario.points[0][r->scenario.n_points[0] - 1].level;
    t->peak_slip_velocity = r->truth.peak_slip_velocity;
    t->mode_freq = r->truth.mode_freq;
    t->peak_axle_amp = r->truth.peak_axle_amp;
}

/* Column k of trace t at sample i, scaled, or NaN if the channel is absent. */
static double col(const float *c, int64_t i, double scale)
{
    return c ? (double)c[i] * scale : NAN;
}

static int write_data(const char *cmd, const char *path, const torsio_trace *t)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        torsio_err(cmd, "%s: cannot write plot data", path);
        return -1;
    }
    const float *wl = torsio_trace_channel(t, "w_l"), *wr = torsio_trace_channel(t, "w_r");
    const float *ms = torsio_trace_channel(t, "M_S"), *env = torsio_trace_channel(t, "torsion_env");
    const float *iq = torsio_trace_channel(t, "i1q"), *iqr = torsio_trace_channel(t, "i1q_ref");
    const float *mr = torsio_trace_channel(t, "M_ref"), *mm = torsio_trace_channel(t, "M_M");
    /* 2.5 kHz is plenty for a 53 Hz oscillation on a page. */
    int64_t step = t->fs > 2500.0 ? (int64_t)(t->fs / 2500.0) : 1;
    for (int64_t i = 0; i < t->frames; i += step)
        fprintf(f, "%.5f %.4f %.4f %.4f %.4f %.2f %.2f %.4f %.4f %.4f\n", (double)i / t->fs,
                col(wl, i, 1.0), col(wr, i, 1.0), col(ms, i, 1e-3), col(env, i, 1e-3),
                col(iq, i, 1.0), col(iqr, i, 1.0), col(mr, i, 1e-3), col(mm, i, 1e-3),
                wl && wr ? fmax(wl[i], wr[i]) : col(wl, i, 1.0));
    int bad = ferror(f);
    if (fclose(f) != 0 || bad) {
        torsio_err(cmd, "%s: write failed", path);
        return -1;
    }
    return 0;
}

static void gp_escape(char *out, size_t len, const char *in)
{
    size_t j = 0;
    for (size_t i = 0; in && in[i] && j + 2 < len; i++) {
        if (in[i] == '"' || in[i] == '\\')
            out[j++] = '\\';
        out[j++] = in[i];
    }
    out[j] = '\0';
}

static int run(const char *cmd, const char *png, char *script, char **dat, int ndat)
{
    char tmp[4200];
    torsio_tmp_name(png, tmp, sizeof tmp);
    int rc = torsio_gnuplot(cmd, script);
    if (rc == 0 && rename(tmp, png) != 0) {
        torsio_err(cmd, "%s: cannot rename the figure into place", png);
        rc = -1;
    }
    remove(tmp);
    for (int k = 0; k < ndat; k++)
        remove(dat[k]);
    return rc;
}

static size_t shade(char *s, size_t cap, size_t n, const torsio_trace *t)
{
    for (int k = 0; k < t->n_labels && n < cap; k++) {
        const torsio_sim_label *l = &t->labels[k];
        int slip = l->kind == TORSIO_LABEL_SLIP;
        n += (size_t)snprintf(s + n, cap - n,
                              "set object %d rect from %.5f, graph 0 to %.5f, graph 1 fc rgb "
                              "\"%s\" fs transparent solid 0.25 noborder behind\n",
                              k + 1, l->start, l->end, slip ? "#e03030" : "#3060e0");
    }
    return n;
}

static size_t xrange(char *s, size_t cap, size_t n, double t0, double t1)
{
    if (isfinite(t0) && isfinite(t1) && t1 > t0)
        n += (size_t)snprintf(s + n, cap - n, "set xrange [%.4f:%.4f]\n", t0, t1);
    return n;
}

int sim_plot_trace(const char *cmd, const torsio_trace *t, const char *png, const char *title,
                   double t0, double t1)
{
    if (!torsio_trace_channel(t, "M_S") && !torsio_trace_channel(t, "i1q")) {
        torsio_err(cmd, "the trace has neither M_S nor i1q: nothing to plot");
        return -1;
    }
    char dat[4200], tmp[4200], esc[512], pesc[8600];
    snprintf(dat, sizeof dat, "%s.dat.%ld", png, (long)getpid());
    if (write_data(cmd, dat, t) != 0) {
        remove(dat);
        return -1;
    }
    torsio_tmp_name(png, tmp, sizeof tmp);
    gp_escape(esc, sizeof esc, title);
    gp_escape(pesc, sizeof pesc, tmp);
    size_t cap = 65536, n = 0;
    char *s = malloc(cap);
    if (!s) {
        remove(dat);
        return -1;
    }
    char desc[8600];
    gp_escape(desc, sizeof desc, dat);
    n += (size_t)snprintf(s + n, cap - n,
                          "set terminal pngcairo size 1200,1400 font \",10\"\n"
                          "set output \"%s\"\nset multiplot layout 4,1 title \"%s\"\n"
                          "set grid\nset key top left\nset lmargin 10\n",
                          pesc, esc);
    n = shade(s, cap, n, t);
    n = xrange(s, cap, n, t0, t1);
    if (isfinite(t->antislip_detect_time))
        n += (size_t)snprintf(s + n, cap - n,
                              "set arrow 100 from %.5f, graph 0 to %.5f, graph 1 nohead lc rgb "
                              "\"#208020\" dt 2\n",
                              t->antislip_detect_time, t->antislip_detect_time);
    n += (size_t)snprintf(
        s + n, cap - n,
        "set ylabel \"slip velocity [m/s]\"\n"
        "plot \"%s\" u 1:2 w l lw 1.2 t \"left wheel\", \"\" u 1:3 w l lw 1.2 t \"right wheel\"\n"
        "set ylabel \"axle torque [kN m]\"\n"
        "plot \"%s\" u 1:4 w l lw 0.8 t \"M_S\", \"\" u 1:5 w l lw 1.5 t \"envelope of dynamic "
        "M_S\"\n"
        "set ylabel \"i1q [A]\"\n"
        "plot \"%s\" u 1:6 w l lw 0.8 t \"i1q (measured)\", \"\" u 1:7 w l lw 1.2 t \"i1q*\"\n"
        "set ylabel \"torque [kN m]\"\nset xlabel \"time [s]\"\n"
        "plot \"%s\" u 1:8 w l lw 1.5 t \"command M*\", \"\" u 1:9 w l lw 0.8 t \"motor M_M\"\n"
        "unset multiplot\n",
        desc, desc, desc, desc);
    char *dats[1] = {dat};
    int rc = run(cmd, png, s, dats, 1);
    free(s);
    return rc;
}

int sim_plot_family(const char *cmd, const torsio_trace *const *t, int n_tr, const char *png,
                    const char *title, double t0, double t1)
{
    if (n_tr < 1 || n_tr > 16) {
        torsio_err(cmd, "a family needs 1 to 16 traces");
        return -1;
    }
    char dat[16][4200], tmp[4200], esc[512], pesc[8600], desc[16][8600];
    char *dats[16];
    for (int k = 0; k < n_tr; k++) {
        snprintf(dat[k], sizeof dat[k], "%s.dat%d.%ld", png, k, (long)getpid());
        dats[k] = dat[k];
        gp_escape(desc[k], sizeof desc[k], dat[k]);
        if (write_data(cmd, dat[k], t[k]) != 0) {
            for (int j = 0; j <= k; j++)
                remove(dat[j]);
            return -1;
        }
    }
    torsio_tmp_name(png, tmp, sizeof tmp);
    gp_escape(esc, sizeof esc, title);
    gp_escape(pesc, sizeof pesc, tmp);
    size_t cap = 65536, n = 0;
    char *s = malloc(cap);
    if (!s) {
        for (int k = 0; k < n_tr; k++)
            remove(dat[k]);
        return -1;
    }
    n += (size_t)snprintf(s + n, cap - n,
                          "set terminal pngcairo size 1200,1100 font \",10\"\n"
                          "set output \"%s\"\nset multiplot layout 3,1 title \"%s\"\n"
                          "set grid\nset key top left\nset lmargin 10\n",
                          pesc, esc);
    n = xrange(s, cap, n, t0, t1);
    static const char *const what[3][3] = {
        {"10", "slip velocity (larger wheel) [m/s]", "1.2"},
        {"4", "axle torque [kN m]", "0.8"},
        {"6", "i1q (measured) [A]", "0.8"},
    };
    for (int p = 0; p < 3; p++) {
        if (p == 2)
            n += (size_t)snprintf(s + n, cap - n, "set xlabel \"time [s]\"\n");
        n += (size_t)snprintf(s + n, cap - n, "set ylabel \"%s\"\nplot ", what[p][1]);
        for (int k = 0; k < n_tr; k++) {
            char lab[64];
            if (isfinite(t[k]->level_after))
                snprintf(lab, sizeof lab, "Level %.2f", t[k]->level_after);
            else
                snprintf(lab, sizeof lab, "trace %d", k + 1);
            n += (size_t)snprintf(s + n, cap - n, "%s\"%s\" u 1:%s w l lw %s t \"%s\"",
                                  k ? ", " : "", desc[k], what[p][0], what[p][2], lab);
        }
        n += (size_t)snprintf(s + n, cap - n, "\n");
    }
    n += (size_t)snprintf(s + n, cap - n, "unset multiplot\n");
    int rc = run(cmd, png, s, dats, n_tr);
    free(s);
    return rc;
}

typedef struct fam_job {
    const torsio_drive *d;
    torsio_scenario sc;
    torsio_sim_result *res;
    int rc;
    char msg[600];
} fam_job;

static void *fam_worker(void *arg)
{
    fam_job *j = arg;
    j->rc = torsio_sim_run(j->d, &j->sc, &j->res, j->msg, sizeof j->msg);
    return NULL;
}

int sim_run_family(const char *cmd, const torsio_drive *d, uint64_t seed, const double *levels,
                   int n, int fast, torsio_sim_result **res)
{
    fam_job *jobs = calloc((size_t)n, sizeof *jobs);
    pthread_t *th = calloc((size_t)n, sizeof *th);
    int *started = calloc((size_t)n, sizeof *started);
    if (!jobs || !th || !started) {
        free(jobs);
        free(th);
        free(started);
        torsio_err(cmd, "out of memory");
        return -1;
    }
    for (int k = 0; k < n; k++) {
        jobs[k].d = d;
        torsio_scenario_default(&jobs[k].sc);
        torsio_scenario_set_drop_level(&jobs[k].sc, levels[k]);
        jobs[k].sc.seed = seed;
        if (fast)
            torsio_scenario_fast_antislip(&jobs[k].sc);
        started[k] = pthread_create(&th[k], NULL, fam_worker, &jobs[k]) == 0;
        if (!started[k])
            fam_worker(&jobs[k]);
    }
    int rc = 0;
    for (int k = 0; k < n; k++) {
        if (started[k])
            pthread_join(th[k], NULL);
        res[k] = jobs[k].res;
        if (jobs[k].rc != 0 && rc == 0) {
            torsio_err(cmd, "Level %.2f: %s", levels[k], jobs[k].msg);
            rc = -1;
        }
    }
    free(jobs);
    free(th);
    free(started);
    return rc;
}
