/* File helpers shared by the test executables: compare two files byte for byte. Header only. */
#ifndef TORSIO_TESTS_FILES_H
#define TORSIO_TESTS_FILES_H

#include <stdio.h>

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
