/* Helpers shared by the torsio subcommands: error messages, number parsing with range checks,
 * running gnuplot, and output files that appear whole or not at all. */
#ifndef TORSIO_CLI_UTIL_H
#define TORSIO_CLI_UTIL_H

#include <stdio.h>

/* Print "torsio <cmd>: message" to stderr. */
void torsio_err(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Parse a finite double from the whole string; 0 on success, -1 (with a message naming opt)
 * on failure. */
int torsio_parse_double(const char *cmd, const char *opt, const char *s, double *out);
int torsio_parse_long(const char *cmd, const char *opt, const char *s, long lo, long hi, long *out);

/* An output file written to "<path>.tmp.<pid>" and renamed onto path on commit, so that a failure
 * leaves nothing behind. */
typedef struct torsio_outfile {
    FILE *f;
    char path[4096];
    char tmp[4200];
} torsio_outfile;

int torsio_out_open(torsio_outfile *o, const char *path, const char *mode);
int torsio_out_commit(torsio_outfile *o); /* 0 ok; on failure the temporary is removed */
void torsio_out_abort(torsio_outfile *o);

/* Temporary path next to path, for writers (libsndfile) that open files themselves. */
void torsio_tmp_name(const char *path, char *tmp, size_t len);

/* Run gnuplot on a script (text); the script's "set output" names the PNG. Returns 0 if gnuplot
 * ran and exited 0, else -1 with a message. */
int torsio_gnuplot(const char *cmd, const char *script);

/* 1 if the name ends with the suffix (case-insensitive). */
int torsio_has_suffix(const char *name, const char *suffix);

#endif
