/* Helpers shared by the trace-library tests: a scratch folder, file existence and contents,
 * a small multichannel test signal, and a count of leftover temporaries. Header only. */
#ifndef TORSIO_TRACE_TEST_H
#define TORSIO_TRACE_TEST_H

#define _POSIX_C_SOURCE 200809L
#include "check.h"
#include "files.h"
#include "torsio/trace.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* The scratch folder: test_dir, paths in it test_path(name) (files.h). */
static inline void tt_setup(const char *name)
{
    if (test_mkdir(name) != 0)
        exit(2);
}

static inline int tt_exists(const char *name)
{
    struct stat st;
    return stat(test_path(name), &st) == 0;
}

/* Whole file, malloc'd, size in *n; NULL if unreadable. */
static inline char *tt_read(const char *name, size_t *n)
{
    FILE *f = fopen(test_path(name), "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long sz = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)sz + 1);
    if (b && fread(b, 1, (size_t)sz, f) != (size_t)sz) {
        free(b);
        b = NULL;
    }
    fclose(f);
    if (b)
        b[sz] = '\0';
    *n = (size_t)sz;
    return b;
}

static inline void tt_write(const char *name, const char *text, size_t n)
{
    FILE *f = fopen(test_path(name), "wb");
    if (f) {
        fwrite(text, 1, n, f);
        fclose(f);
    }
}

/* Entries of the scratch folder whose name contains ".tmp" or ".old". */
static inline int tt_temporaries(void)
{
    DIR *d = opendir(test_dir);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)) != NULL)
        if (strstr(e->d_name, ".tmp") || strstr(e->d_name, ".old"))
            n++;
    if (d)
        closedir(d);
    return n;
}

/* Channel c, frame k of the test signal: a sine per channel at a physical amplitude. */
static inline float tt_sample(int c, int64_t k)
{
    return (float)((100.0 + 10.0 * c) * sin(0.01 * (double)(k + 1) * (1.0 + 0.1 * c)));
}

/* A trace of nch channels "ch<k>" [A] of frames frames, written in one go; 0 on success. */
static inline int tt_write_trace(const char *name, int nch, int64_t frames, char *msg, size_t len)
{
    torsio_trace_chan ch[64];
    char names[64][16];
    float **data = calloc((size_t)nch, sizeof *data);
    for (int c = 0; c < nch; c++) {
        snprintf(names[c], sizeof names[c], "ch%d", c);
        ch[c].name = names[c];
        ch[c].unit = "A";
        ch[c].scale = 0.0;
        data[c] = malloc((size_t)frames * sizeof(float));
        for (int64_t k = 0; k < frames; k++)
            data[c][k] = tt_sample(c, k);
    }
    int rc = torsio_trace_write(test_path(name), 5000.0, frames, nch, ch,
                                (const float *const *)data, "{\"note\":\"test\"}", msg, len);
    for (int c = 0; c < nch; c++)
        free(data[c]);
    free(data);
    return rc;
}

#endif
