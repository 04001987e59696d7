/* gnuplot figures of traces (see plot.h). Data go to a temporary file next to the PNG, the
 * figure to a temporary name renamed into place, so a failure leaves nothing behind. */
#define _POSIX_C_SOURCE 200809L
#include "plot.h"
#include "progress.h"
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
                              "\"%s\" fs transparent solid 0.22 noborder behind\n",
                              k + 1, l->start, l->end,
                              slip ? TORSIO_COLOR_SLIP : TORSIO_COLOR_TORSION);
    }
    return n;
}

/* The time range to draw: [t0, t1] with NaN ends filled from the trace; -1 with a message if
 * the range is empty or outside the trace. */
static int time_range(const char *cmd, const torsio_trace *t, double *t0, double *t1)
{
    double dur = t->fs > 0.0 ? (double)(t->frames - 1) / t->fs : 0.0;
    double a = isfinite(*t0) ? *t0 : 0.0, b = isfinite(*t1) ? *t1 : dur;
    if (!(b > a)) {
        torsio_err(cmd, "--from %g --to %g: the range is empty (--to must exceed --from)", a, b);
        return -1;
    }
    if (b <= 0.0 || a >= dur) {
        torsio_err(cmd, "--from %g --to %g s is outside the trace, which spans 0 .. %.3f s", a, b,
                   dur);
        return -1;
    }
    *t0 = a;
    *t1 = b;
    return 0;
}

/* Shared page set-up: terminal by extension, fixed margins so that the panels line up, keys
 * (legends) outside the plotting area, to the right, never over the data. */
static size_t page(const char *cmd, char *s, size_t cap, const char *fig, const char *tmp_esc,
                   const char *title_esc, int width, int height, int panels, int *bad)
{
    char term[200];
    if (torsio_plot_terminal(cmd, fig, width, height, term, sizeof term) != 0) {
        *bad = 1;
        return 0;
    }
    return (size_t)snprintf(s, cap,
                            "%sset output \"%s\"\nset multiplot layout %d,1 title \"%s\"\n"
                            "set grid\nset key outside right top vertical Left reverse noautotitle"
                            " samplen 2 spacing 1.1\n"
                            "set lmargin at screen 0.08\nset rmargin at screen 0.80\n",
                            term, tmp_esc, panels, title_esc);
}

/* Panels of the one-trace figure: the channels each needs (all must be present). */
static const struct {
    const char *need[2];
    const char *what;
} trace_panels[4] = {
    {{"w_l", "w_r"}, "slip velocity"},
    {{"M_S", NULL}, "axle torque"},
    {{"i1q", NULL}, "i1q"},
    {{"M_ref", "M_M"}, "torque"},
};

static int has_all(const torsio_trace *t, int p)
{
    for (int j = 0; j < 2; j++)
        if (trace_panels[p].need[j] && !torsio_trace_channel(t, trace_panels[p].need[j]))
            return 0;
    return 1;
}

int sim_plot_trace(const char *cmd, const torsio_trace *t, const char *png, const char *title,
                   double t0, double t1)
{
    int use[4], n_use = 0;
    char missing[200] = "";
    for (int p = 0; p < 4; p++) {
        use[p] = has_all(t, p);
        n_use += use[p];
        if (!use[p]) {
            size_t m = strlen(missing);
            snprintf(missing + m, sizeof missing - m, "%s%s (%s%s%s)", m ? ", " : "",
                     trace_panels[p].what, trace_panels[p].need[0],
                     trace_panels[p].need[1] ? "+" : "",
                     trace_panels[p].need[1] ? trace_panels[p].need[1] : "");
        }
    }
    if (n_use == 0) {
        torsio_err(cmd, "the trace has none of the channels a figure draws: %s", missing);
        return -1;
    }
    if (n_use < 4)
        torsio_err(cmd, "note: channels missing from the trace, panels left out: %s", missing);
    if (time_range(cmd, t, &t0, &t1) != 0)
        return -1;
    if (!torsio_have_gnuplot()) {
        torsio_err(cmd, "gnuplot is not installed (Debian: apt-get install gnuplot-nox; ./run "
                        "demo installs it): no figure written");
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
    int bad = 0;
    n = page(cmd, s, cap, png, pesc, esc, 1200, 350 * n_use, n_use, &bad);
    if (bad) {
        free(s);
        remove(dat);
        return -1;
    }
    n = shade(s, cap, n, t);
    n += (size_t)snprintf(s + n, cap - n, "set xrange [%.5f:%.5f]\n", t0, t1);
    if (isfinite(t->antislip_detect_time))
        n += (size_t)snprintf(s + n, cap - n,
                              "set arrow 100 from %.5f, graph 0 to %.5f, graph 1 nohead lc rgb "
                              "\"%s\" dt 2 lw 1.5\n",
                              t->antislip_detect_time, t->antislip_detect_time,
                              TORSIO_COLOR_ANTISLIP);
    /* The keys name the shading too: a line of each colour that draws nothing (NaN). */
    const char *strips = t->n_labels
                             ? ", NaN w l lw 8 lc rgb '" TORSIO_COLOR_SLIP
                               "' t 'slip label', NaN w l lw 8 lc rgb '" TORSIO_COLOR_TORSION
                               "' t 'torsion label'"
                             : "";
    const char *as = isfinite(t->antislip_detect_time)
                         ? ", NaN w l dt 2 lw 1.5 lc rgb '" TORSIO_COLOR_ANTISLIP
                           "' t 'anti-slip detection'"
                         : "";
    int last = 0;
    for (int p = 0; p < 4; p++)
        if (use[p])
            last = p;
    for (int p = 0; p < 4; p++) {
        if (!use[p])
            continue;
        if (p == last)
            n += (size_t)snprintf(s + n, cap - n, "set xlabel \"time [s]\"\n");
        switch (p) {
        case 0:
            n += (size_t)snprintf(s + n, cap - n,
                                  "set ylabel \"slip velocity [m/s]\"\n"
                                  "plot \"%s\" u 1:2 w l lw 1.2 lc rgb '#444444' t \"left wheel\","
                                  " \"\" u 1:3 w l lw 1.2 lc rgb '#e69f00' t \"right wheel\"%s%s\n",
                                  desc, strips, as);
            break;
        case 1:
            n += (size_t)snprintf(s + n, cap - n,
                                  "set ylabel \"axle torque [kN m]\"\n"
                                  "plot \"%s\" u 1:4 w l lw 0.8 lc rgb '#444444' t \"M_S\"%s%s%s\n",
                                  desc,
                                  torsio_trace_channel(t, "torsion_env")
                                      ? ", \"\" u 1:5 w l lw 1.5 lc rgb '#e69f00' t \"envelope of "
                                        "dynamic M_S\""
                                      : "",
                                  strips, as);
            break;
        case 2:
            n += (size_t)snprintf(s + n, cap - n,
                                  "set ylabel \"i1q [A]\"\n"
                                  "plot \"%s\" u 1:6 w l lw 0.8 lc rgb '#444444' t \"i1q "
                                  "(measured)\"%s%s%s\n",
                                  desc,
                                  torsio_trace_channel(t, "i1q_ref")
                                      ? ", \"\" u 1:7 w l lw 1.2 lc rgb '#e69f00' t \"i1q*\""
                                      : "",
                                  strips, as);
            break;
        default:
            n += (size_t)snprintf(s + n, cap - n,
                                  "set ylabel \"torque [kN m]\"\n"
                                  "plot \"%s\" u 1:8 w l lw 1.5 lc rgb '#e69f00' t \"command M*\","
                                  " \"\" u 1:9 w l lw 0.8 lc rgb '#444444' t \"motor M_M\"%s%s\n",
                                  desc, strips, as);
        }
    }
    n += (size_t)snprintf(s + n, cap - n, "unset multiplot\n");
    int rc = -1;
    if (n < cap) {
        char *dats[1] = {dat};
        rc = run(cmd, png, s, dats, 1);
    } else {
        torsio_err(cmd, "figure script too long (too many labels)");
        remove(dat);
    }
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
    static const struct {
        const char *col, *label, *lw, *need;
    } what[3] = {
        {"10", "slip velocity (larger wheel) [m/s]", "1.2", "w_l"},
        {"4", "axle torque [kN m]", "0.8", "M_S"},
        {"6", "i1q (measured) [A]", "0.8", "i1q"},
    };
    int use[3], n_use = 0;
    for (int p = 0; p < 3; p++) {
        use[p] = 1;
        for (int k = 0; k < n_tr; k++)
            if (!torsio_trace_channel(t[k], what[p].need)) {
                if (use[p])
                    torsio_err(cmd, "note: trace %d has no channel %s: that panel is left out",
                               k + 1, what[p].need);
                use[p] = 0;
            }
        n_use += use[p];
    }
    if (n_use == 0) {
        torsio_err(cmd, "the traces lack w_l, M_S and i1q: nothing to plot");
        return -1;
    }
    double a = t0, b = t1;
    for (int k = 0; k < n_tr; k++) {
        a = t0;
        b = t1;
        if (time_range(cmd, t[k], &a, &b) != 0)
            return -1;
    }
    if (!torsio_have_gnuplot()) {
        torsio_err(cmd, "gnuplot is not installed (Debian: apt-get install gnuplot-nox; ./run "
                        "demo installs it): no figure written");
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
    int bad = !s;
    if (s)
        n = page(cmd, s, cap, png, pesc, esc, 1200, 370 * n_use, n_use, &bad);
    if (bad) {
        for (int k = 0; k < n_tr; k++)
            remove(dat[k]);
        free(s);
        return -1;
    }
    if (isfinite(t0) || isfinite(t1))
        n += (size_t)snprintf(s + n, cap - n, "set xrange [%.5f:%.5f]\n", a, b);
    int last = 0;
    for (int p = 0; p < 3; p++)
        if (use[p])
            last = p;
    for (int p = 0; p < 3; p++) {
        if (!use[p])
            continue;
        if (p == last)
            n += (size_t)snprintf(s + n, cap - n, "set xlabel \"time [s]\"\n");
        n += (size_t)snprintf(s + n, cap - n, "set ylabel \"%s\"\nplot ", what[p].label);
        for (int k = 0; k < n_tr; k++) {
            char lab[64];
            if (isfinite(t[k]->level_after))
                snprintf(lab, sizeof lab, "Level %.2f", t[k]->level_after);
            else
                snprintf(lab, sizeof lab, "trace %d", k + 1);
            /* Line colours of a family: distinct, dark enough on white, and none of the
             * colours that mean slip, torsion or the protection in the other figures. */
            static const char *const pal[8] = {"#000000", "#e69f00", "#9467bd", "#8c564b",
                                               "#17becf", "#7f7f7f", "#bcbd22", "#e377c2"};
            n += (size_t)snprintf(s + n, cap - n, "%s\"%s\" u 1:%s w l lw %s lc rgb '%s' t \"%s\"",
                                  k ? ", " : "", desc[k], what[p].col, what[p].lw, pal[k % 8], lab);
        }
        n += (size_t)snprintf(s + n, cap - n, "\n");
    }
    n += (size_t)snprintf(s + n, cap - n, "unset multiplot\n");
    int rc = run(cmd, png, s, dats, n_tr);
    free(s);
    return rc;
}

typedef struct fam_pool {
    const torsio_drive *d;
    const sim_family_run *runs;
    uint64_t seed;
    int n, next;
    torsio_sim_result **res;
    int *rc;
    char (*msg)[600];
    pthread_mutex_t lock;
    torsio_progress *bar;
} fam_pool;

static void *fam_worker(void *arg)
{
    fam_pool *p = arg;
    for (;;) {
        pthread_mutex_lock(&p->lock);
        int k = p->next < p->n ? p->next++ : -1;
        pthread_mutex_unlock(&p->lock);
        if (k < 0)
            return NULL;
        torsio_scenario sc;
        torsio_scenario_default(&sc);
        torsio_scenario_set_drop_level(&sc, p->runs[k].level);
        sc.seed = p->seed;
        if (p->runs[k].fast)
            torsio_scenario_fast_antislip(&sc);
        p->rc[k] = torsio_sim_run(p->d, &sc, &p->res[k], p->msg[k], sizeof p->msg[k]);
        torsio_progress_add(p->bar, 1.0);
    }
}

int sim_run_family(const char *cmd, const torsio_drive *d, uint64_t seed,
                   const sim_family_run *runs, int n, int jobs, int quiet, torsio_sim_result **res)
{
    if (jobs < 1)
        jobs = 1;
    if (jobs > n)
        jobs = n;
    fam_pool p = {.d = d, .runs = runs, .seed = seed, .n = n, .res = res};
    p.rc = calloc((size_t)n, sizeof *p.rc);
    p.msg = calloc((size_t)n, sizeof *p.msg);
    pthread_t *th = calloc((size_t)jobs, sizeof *th);
    int *started = calloc((size_t)jobs, sizeof *started);
    if (!p.rc || !p.msg || !th || !started) {
        free(p.rc);
        free(p.msg);
        free(th);
        free(started);
        torsio_err(cmd, "out of memory");
        return -1;
    }
    for (int k = 0; k < n; k++)
        res[k] = NULL;
    torsio_progress bar;
    torsio_progress_start(&bar, stderr, cmd, "runs", n, quiet);
    p.bar = &bar;
    pthread_mutex_init(&p.lock, NULL);
    int any = 0;
    for (int k = 0; k < jobs; k++) {
        started[k] = pthread_create(&th[k], NULL, fam_worker, &p) == 0;
        any |= started[k];
    }
    if (!any) /* no thread could start: run them here */
        fam_worker(&p);
    for (int k = 0; k < jobs; k++)
        if (started[k])
            pthread_join(th[k], NULL);
    pthread_mutex_destroy(&p.lock);
    torsio_progress_end(&bar);
    int rc = 0;
    for (int k = 0; k < n; k++)
        if (p.rc[k] != 0 && rc == 0) {
            torsio_err(cmd, "Level %.2f: %s", runs[k].level, p.msg[k]);
            rc = -1;
        }
    free(p.rc);
    free(p.msg);
    free(th);
    free(started);
    return rc;
}

/* ---------------------------------------------------------------- torsio detect --plot */

/* One shaded interval [t0, t1] over a band of the panel height (graph y0..y1). */
static size_t detect_shade(char *s, size_t cap, size_t n, int *nobj, double t0, double t1,
                           const char *color, double y0, double y1, double alpha)
{
    if (*nobj >= DETECT_PLOT_MAX_SHADES || n >= cap)
        return n;
    if (t1 <= t0)
        t1 = t0 + 1e-3;
    return n + (size_t)snprintf(s + n, cap - n,
                                "set object %d rect from %.6f, graph %.3f to %.6f, graph %.3f "
                                "behind fc rgb '%s' fs transparent solid %.2f noborder\n",
                                ++*nobj, t0, y0, t1, y1, color, alpha);
}

static int detect_plot_data(const char *cmd, const char *dat, const detect_plot_pt *pt, size_t n)
{
    FILE *d = fopen(dat, "w");
    if (!d) {
        torsio_err(cmd, "--plot: cannot write %s", dat);
        return -1;
    }
    fprintf(d, "# t lo hi mean freq amp noise axle\n");
    for (size_t i = 0; i < n; i++) {
        const detect_plot_pt *q = &pt[i];
        /* no frequency until the tracker has one; a bucket of gaps only has no i1q */
        float v[] = {q->lo,  q->hi,    q->mean, q->freq > 0.0f ? q->freq : NAN,
                     q->amp, q->noise, q->axle};
        fprintf(d, "%.6f", q->t);
        for (int k = 0; k < 7; k++) {
            if (isfinite(v[k]))
                fprintf(d, " %.6g", v[k]);
            else
                fprintf(d, " NaN");
        }
        fputc('\n', d);
    }
    int bad = ferror(d);
    if (fclose(d) != 0 || bad) {
        torsio_err(cmd, "--plot: cannot write %s", dat);
        return -1;
    }
    return 0;
}

int detect_plot(const char *cmd, const char *fig, const detect_plot_pt *pt, size_t npt,
                const torsio_event *ev, size_t nev, const torsio_rec_label *lab, size_t nlab,
                double t0, double rate, double band_lo, double band_hi, const char *title)
{
    if (!torsio_have_gnuplot()) {
        torsio_err(cmd, "gnuplot is not installed (Debian: apt-get install gnuplot-nox): no "
                        "figure written");
        return -1;
    }
    char dat[4200], tmp[4200], esc[600], pesc[8600], desc[8600];
    snprintf(dat, sizeof dat, "%s.dat.%ld", fig, (long)getpid());
    if (detect_plot_data(cmd, dat, pt, npt) != 0) {
        remove(dat);
        return -1;
    }
    torsio_tmp_name(fig, tmp, sizeof tmp);
    gp_escape(esc, sizeof esc, title);
    gp_escape(pesc, sizeof pesc, tmp);
    gp_escape(desc, sizeof desc, dat);
    size_t cap = 1 << 20, n = 0;
    char *s = malloc(cap);
    if (!s) {
        remove(dat);
        torsio_err(cmd, "--plot: out of memory");
        return -1;
    }
    int bad = 0;
    n = page(cmd, s, cap, fig, pesc, esc, 1400, 1000, 3, &bad);
    if (bad) {
        free(s);
        remove(dat);
        return -1;
    }
    double tmax = npt ? pt[npt - 1].t : t0 + 1.0;
    n += (size_t)snprintf(s + n, cap - n, "set xrange [%.6f:%.6f]\n", t0,
                          tmax > t0 ? tmax : t0 + 1.0);
    /* Flags: torsion over the whole height, slip and warning as lanes at the bottom; sidecar
     * labels as lanes at the top; one colour per kind, the same as every torsio figure. */
    int nobj = 0;
    for (size_t i = 0; i < nev; i++) {
        const torsio_event *e = &ev[i];
        double y0 = 0.0, y1 = 1.0, alpha = 0.22;
        const char *c = TORSIO_COLOR_TORSION;
        if (e->kind == TORSIO_EV_SLIP) {
            y1 = 0.07;
            alpha = 0.8;
            c = TORSIO_COLOR_SLIP;
        } else if (e->kind != TORSIO_EV_TORSION) {
            y0 = 0.07;
            y1 = 0.14;
            alpha = 0.8;
            c = DETECT_COLOR_WARNING;
        }
        n = detect_shade(s, cap, n, &nobj, t0 + (double)e->start / rate, t0 + (double)e->end / rate,
                         c, y0, y1, alpha);
    }
    for (size_t i = 0; i < nlab; i++) {
        int slip = strstr(lab[i].kind, "slip") != NULL, tors = strstr(lab[i].kind, "tors") != NULL;
        const char *c = slip ? TORSIO_COLOR_SLIP : tors ? TORSIO_COLOR_TORSION : "#555555";
        double y1 = slip ? 1.0 : tors ? 0.93 : 0.86;
        n = detect_shade(s, cap, n, &nobj, lab[i].t0, lab[i].t1, c, y1 - 0.07, y1, 0.7);
    }
    /* The keys name the shading: lines of each colour that draw nothing (NaN). */
    const char *keys = ", NaN w l lw 8 lc rgb '" TORSIO_COLOR_TORSION "' t 'torsion flag',"
                       " NaN w l lw 8 lc rgb '" TORSIO_COLOR_SLIP "' t 'slip flag (bottom)',"
                       " NaN w l lw 8 lc rgb '" DETECT_COLOR_WARNING "' t 'warning (bottom)'";
    const char *lkeys = nlab ? ", NaN w l lw 4 lc rgb '" TORSIO_COLOR_SLIP
                               "' t 'slip label (top)', NaN w l lw 4 lc rgb '" TORSIO_COLOR_TORSION
                               "' t 'torsion label (top)'"
                             : "";
    n += (size_t)snprintf(s + n, cap - n,
                          "set ylabel 'i1q [A]'\nset format x ''\n"
                          "plot \"%s\" u 1:2:3 w filledcurves fc rgb '#aab4dd' t 'i1q min..max', "
                          "'' u 1:4 w l lc rgb '#1a237e' lw 1 t 'i1q mean'%s%s\n",
                          desc, keys, lkeys);
    n += (size_t)snprintf(s + n, cap - n, "set ylabel 'frequency [Hz]'\n");
    if (band_hi > band_lo)
        n += (size_t)snprintf(s + n, cap - n,
                              "plot \"%s\" u 1:5 w l lw 1.5 lc rgb '" TORSIO_COLOR_TORSION
                              "' t 'tracked mode frequency', %.6g w l dt 2 lc rgb 'gray' t 'band "
                              "%.1f-%.1f Hz', %.6g w l dt 2 lc rgb 'gray' notitle\n",
                              desc, band_lo, band_lo, band_hi, band_hi);
    else
        n += (size_t)snprintf(s + n, cap - n,
                              "plot \"%s\" u 1:5 w l lw 1.5 lc rgb '" TORSIO_COLOR_TORSION
                              "' t 'tracked mode frequency'\n",
                              desc);
    n += (size_t)snprintf(s + n, cap - n,
                          "set ylabel 'amplitude [A]'\nset format x '%%g'\nset xlabel 'time [s]'\n"
                          "plot \"%s\" u 1:6 w l lw 1.5 lc rgb '" TORSIO_COLOR_TORSION
                          "' t 'i1q amplitude at the mode', '' u 1:7 w l dt 2 lc rgb '#555555' "
                          "t 'noise floor in the band'\nunset multiplot\n",
                          desc);
    if (n >= cap) {
        free(s);
        remove(dat);
        torsio_err(cmd, "--plot: script too long");
        return -1;
    }
    char *dats[1] = {dat};
    int rc = run(cmd, fig, s, dats, 1);
    free(s);
    return rc;
}
