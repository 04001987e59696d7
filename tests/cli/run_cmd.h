/* (Include check.h first.) Run "cd DIR && torsio ARGS" with stdout and stderr captured in
 * memory; for the tests of the program's conventions. */
#ifndef TORSIO_TESTS_RUN_CMD_H
#define TORSIO_TESTS_RUN_CMD_H

#include "files.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

static char rc_dir[4096];
static char rc_out[1 << 17], rc_err[1 << 15];

static inline void rc_slurp(const char *p, char *buf, size_t len)
{
    buf[0] = '\0';
    FILE *f = fopen(p, "r");
    if (!f)
        return;
    size_t n = fread(buf, 1, len - 1, f);
    buf[n] = '\0';
    fclose(f);
}

static inline int rc_setup(const char *tag)
{
    const char *base = getenv("TMPDIR");
    snprintf(rc_dir, sizeof rc_dir, "%s/torsio-%s-XXXXXX", base && *base ? base : "/tmp", tag);
    return mkdtemp(rc_dir) ? 0 : -1;
}

static inline void rc_cleanup(void)
{
    char cmd[13000];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' '%s.out' '%s.err'", rc_dir, rc_dir, rc_dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", rc_dir);
}

/* Exit status, or -1 if the program did not exit normally (a crash). */
static inline int rc_run(const char *args)
{
    char cmd[16384], o[4200], e[4200];
    snprintf(o, sizeof o, "%s.out", rc_dir);
    snprintf(e, sizeof e, "%s.err", rc_dir);
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' %s >'%s' 2>'%s' </dev/null", rc_dir, TORSIO_EXE,
             args, o, e);
    int st = system(cmd);
    rc_slurp(o, rc_out, sizeof rc_out);
    rc_slurp(e, rc_err, sizeof rc_err);
    if (st == -1 || !WIFEXITED(st))
        return -1;
    return WEXITSTATUS(st);
}

/* Byte-for-byte comparison of two files under rc_dir; 1 if equal. */
static inline int rc_same_file(const char *a, const char *b)
{
    char pa[4200], pb[4200];
    snprintf(pa, sizeof pa, "%s/%s", rc_dir, a);
    snprintf(pb, sizeof pb, "%s/%s", rc_dir, b);
    return test_same_file(pa, pb);
}

#endif
