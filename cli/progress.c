/* Progress bar on a terminal (see progress.h). The rate is items per second since the start and
 * the ETA the remaining items at that rate: simple, and right for the equal-sized jobs it counts
 * (simulations of one scenario family, dataset traces, blocks of a recording). */
#define _POSIX_C_SOURCE 200809L
#include "progress.h"

#include <math.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void fmt_time(char *b, size_t n, double s)
{
    if (!isfinite(s) || s < 0.0)
        snprintf(b, n, "?");
    else if (s < 60.0)
        snprintf(b, n, "%.0f s", s);
    else if (s < 3600.0)
        snprintf(b, n, "%d min %02d s", (int)(s / 60.0), (int)fmod(s, 60.0));
    else
        snprintf(b, n, "%d h %02d min", (int)(s / 3600.0), (int)fmod(s / 60.0, 60.0));
}

void torsio_progress_format(char *buf, size_t len, const char *label, const char *unit, double done,
                            double total, double elapsed)
{
    enum { WIDTH = 30 };
    double frac = total > 0.0 ? done / total : 0.0;
    if (frac < 0.0)
        frac = 0.0;
    if (frac > 1.0)
        frac = 1.0;
    char bar[WIDTH + 1];
    int full = (int)(frac * WIDTH + 0.5);
    for (int k = 0; k < WIDTH; k++)
        bar[k] = k < full ? '#' : '.';
    bar[WIDTH] = '\0';
    double rate = elapsed > 0.0 ? done / elapsed : 0.0;
    char eta[32];
    if (rate > 0.0)
        fmt_time(eta, sizeof eta, (total - done) / rate);
    else
        snprintf(eta, sizeof eta, "?");
    snprintf(buf, len, "%s [%s] %.0f/%.0f %s  %.3g %s/s  ETA %s", label, bar, done, total, unit,
             rate, unit, eta);
}

static void draw(torsio_progress *p, double t)
{
    char line[256];
    torsio_progress_format(line, sizeof line, p->label, p->unit, p->done, p->total, t - p->t_start);
    /* \r and clear to the end of the line: the bar is redrawn in place. */
    fprintf(p->f, "\r%s\033[K", line);
    fflush(p->f);
    p->drawn = 1;
    p->t_drawn = t;
}

void torsio_progress_start(torsio_progress *p, FILE *f, const char *label, const char *unit,
                           double total, int quiet)
{
    memset(p, 0, sizeof *p);
    p->f = !quiet && f && isatty(fileno(f)) ? f : NULL;
    snprintf(p->label, sizeof p->label, "%s", label ? label : "");
    snprintf(p->unit, sizeof p->unit, "%s", unit ? unit : "items");
    p->total = total > 0.0 ? total : 1.0;
    p->t_start = now();
    p->delay = 1.0;
    pthread_mutex_init(&p->lock, NULL);
}

void torsio_progress_add(torsio_progress *p, double n)
{
    pthread_mutex_lock(&p->lock);
    p->done += n;
    if (p->f) {
        double t = now();
        if (t - p->t_start >= p->delay && (p->t_drawn == 0.0 || t - p->t_drawn >= 0.1))
            draw(p, t);
    }
    pthread_mutex_unlock(&p->lock);
}

void torsio_progress_end(torsio_progress *p)
{
    pthread_mutex_lock(&p->lock);
    if (p->f && p->drawn) {
        fprintf(p->f, "\r\033[K");
        fflush(p->f);
    }
    p->drawn = 0;
    pthread_mutex_unlock(&p->lock);
    pthread_mutex_destroy(&p->lock);
}
