/* File helpers shared by the test executables: one scratch folder per test program and paths in
 * it, and comparing two files byte for byte. Header only. */
#ifndef TORSIO_TESTS_FILES_H
#define TORSIO_TESTS_FILES_H

#include <stdio.h>
#include <stdlib.h>

/* The scratch folder made by test_mkdir (unused in a program that only compares files). */
static char test_dir[4096] __attribute__((unused));

/* Make a new scratch folder $TMPDIR/torsio-TAG-XXXXXX (/tmp without TMPDIR) into test_dir;
 * 0, or -1 with the reason on stderr. */
static inline int test_mkdir(const char *tag)
{
    const char *base = getenv("TMPDIR");
    snprintf(test_dir, sizeof test_dir, "%.3000s/torsio-%.200s-XXXXXX",
             base && *base ? base : "/tmp", tag);
    if (!mkdtemp(test_dir)) {
        perror("mkdtemp");
        return -1;
    }
    return 0;
}

/* "test_dir/name"; the results of the last eight calls stay valid at once. */
static inline const char *test_path(const char *name)
{
    static char p[8][4400];
    static int k;
    k = (k + 1) % 8;
    snprintf(p[k], sizeof p[k], "%.4095s/%.200s", test_dir, name);
    return p[k];
}

/* 1 if both files can be read and hold the same bytes, else 0. */
static inline int test_same_file(const char *a, const char *b)
{
    FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
    int same = fa && fb;
    while (same) {
        int ca = getc(fa), cb = getc(fb);
        if (ca != cb)
            same = 0;
        if (ca == EOF || cb == EOF)
            break;
    }
    if (fa)
        fclose(fa);
    if (fb)
        fclose(fb);
    return same;
}

#endif
