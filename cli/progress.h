/* A progress bar on a terminal for the subcommands that run long (many simulations, a dataset,
 * a long recording): "label [#######.......]  37/120 runs  4.1 runs/s  ETA 20 s" redrawn in place
 * on stderr. It stays silent when stderr is not a terminal (a pipe, a file, CI logs), when quiet
 * is set, and during the first second of the work, so short runs print nothing. Thread-safe:
 * workers may call torsio_progress_add concurrently. */
#ifndef TORSIO_CLI_PROGRESS_H
#define TORSIO_CLI_PROGRESS_H

#include <pthread.h>
#include <stdio.h>

typedef struct torsio_progress {
    FILE *f;        /* where the bar goes (stderr), or NULL when silent */
    char label[48]; /* what is counted as a whole, e.g. "demo" */
    char unit[16];  /* one item, e.g. "runs" */
    double total;   /* items expected (> 0) */
    double done;    /* items finished */
    double t_start; /* [s] monotonic clock */
    double t_drawn; /* [s] last redraw, 0: never */
    double delay;   /* [s] silent before this much time has passed (1 s) */
    int drawn;      /* a bar is on the screen (to be cleared) */
    pthread_mutex_t lock;
} torsio_progress;

/* Start counting total items on f (normally stderr); silent unless f is a terminal and !quiet. */
void torsio_progress_start(torsio_progress *p, FILE *f, const char *label, const char *unit,
                           double total, int quiet);
/* n more items done; redraws at most 10 times a second. */
void torsio_progress_add(torsio_progress *p, double n);
/* Clear the bar (the line is left empty for the command's own output) and release the lock. */
void torsio_progress_end(torsio_progress *p);

/* Format the bar for done of total after elapsed seconds into buf (no redraw, no escape codes):
 * used by the drawing and by tests. */
void torsio_progress_format(char *buf, size_t len, const char *label, const char *unit, double done,
                            double total, double elapsed);

#endif
