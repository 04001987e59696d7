/* Shared command-line helpers (see util.h). */
#define _POSIX_C_SOURCE 200809L
#include "util.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/wait.h>
#include <unistd.h>

void torsio_err(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "torsio %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

int torsio_parse_double(const char *cmd, const char *opt, const char *s, double *out)
{
    if (!s || !*s) {
        torsio_err(cmd, "%s needs a number", opt);
        return -1;
    }
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (*end != '\0' || errno == ERANGE || !isfinite(v)) {
        torsio_err(cmd, "%s: '%s' is not a finite number", opt, s);
        return -1;
    }
    *out = v;
    return 0;
}

int torsio_parse_long(const char *cmd, const char *opt, const char *s, long lo, long hi, long *out)
{
    if (!s || !*s) {
        torsio_err(cmd, "%s needs a whole number", opt);
        return -1;
    }
    char *end = NULL;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (*end != '\0' || errno == ERANGE || v < lo || v > hi) {
        torsio_err(cmd, "%s: '%s' is not a whole number in [%ld, %ld]", opt, s, lo, hi);
        return -1;
    }
    *out = v;
    return 0;
}

void torsio_tmp_name(const char *path, char *tmp, size_t len)
{
    snprintf(tmp, len, "%s.tmp.%ld", path, (long)getpid());
}

int torsio_out_open(torsio_outfile *o, const char *path, const char *mode)
{
    memset(o, 0, sizeof *o);
    if (strlen(path) >= sizeof o->path) {
        errno = ENAMETOOLONG;
        return -1;
    }
    snprintf(o->path, sizeof o->path, "%s", path);
    torsio_tmp_name(path, o->tmp, sizeof o->tmp);
    o->f = fopen(o->tmp, mode);
    return o->f ? 0 : -1;
}

int torsio_out_commit(torsio_outfile *o)
{
    if (!o->f)
        return -1;
    int bad = ferror(o->f);
    if (fclose(o->f) != 0)
        bad = 1;
    o->f = NULL;
    if (bad || rename(o->tmp, o->path) != 0) {
        remove(o->tmp);
        return -1;
    }
    return 0;
}

void torsio_out_abort(torsio_outfile *o)
{
    if (o->f) {
        fclose(o->f);
        o->f = NULL;
    }
    if (o->tmp[0])
        remove(o->tmp);
}

int torsio_gnuplot(const char *cmd, const char *script)
{
    FILE *p = popen("gnuplot 2>&1", "w");
    if (!p) {
        torsio_err(cmd, "cannot start gnuplot: %s", strerror(errno));
        return -1;
    }
    fputs(script, p);
    int st = pclose(p);
    if (st == -1 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        torsio_err(cmd, "gnuplot failed (is it installed? the README's commands install it)");
        return -1;
    }
    return 0;
}

int torsio_has_suffix(const char *name, const char *suffix)
{
    size_t n = strlen(name), m = strlen(suffix);
    return n >= m && strcasecmp(name + n - m, suffix) == 0;
}
