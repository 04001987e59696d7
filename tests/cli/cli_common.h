/* (Include check.h first.) Helpers of the tests that run the real torsio program: the scratch
 * folder (files.h), running a command line in it with stdout, stderr and exit status captured,
 * file writers and a test signal. */
#ifndef TORSIO_TESTS_CLI_COMMON_H
#define TORSIO_TESTS_CLI_COMMON_H

#include "files.h"

#include <ctype.h>
#include <math.h>
#include <sndfile.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

static char cli_out[1 << 16], cli_errtxt[1 << 15];

/* The scratch folder test_dir (TAG in its name); 0 or -1. */
static inline int cli_mkdir(const char *tag) { return test_mkdir(tag); }

/* Remove the scratch folder and the captured outputs beside it. */
static inline void cli_rmdir(void)
{
    char cmd[13000];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' '%s.out' '%s.err'", test_dir, test_dir, test_dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", test_dir);
}

/* The file name (under test_dir) or path p into buf, '\0'-terminated (empty if unreadable). */
static inline void cli_slurp_path(const char *p, char *buf, size_t len)
{
    buf[0] = '\0';
    FILE *f = fopen(p, "r");
    if (!f)
        return;
    size_t n = fread(buf, 1, len - 1, f);
    buf[n] = '\0';
    fclose(f);
}

static inline void cli_slurp(const char *name, char *buf, size_t len)
{
    cli_slurp_path(test_path(name), buf, len);
}

/* Run "cd DIR && [pre |] torsio ARGS" (stdin /dev/null without pre), stdout into cli_out and
 * stderr into cli_errtxt (through files beside DIR, so DIR holds only what torsio wrote); the
 * exit status, or -1 if the program did not exit normally (a crash). */
static inline int cli_exec(const char *pre, const char *args)
{
    char cmd[32768], o[4200], e[4200];
    snprintf(o, sizeof o, "%.4095s.out", test_dir);
    snprintf(e, sizeof e, "%.4095s.err", test_dir);
    snprintf(cmd, sizeof cmd, "cd '%.4095s' && %.2000s%s'%s' %.8190s >'%s' 2>'%s'%s", test_dir,
             pre ? pre : "", pre ? " | " : "", TORSIO_EXE, args, o, e, pre ? "" : " </dev/null");
    int st = system(cmd);
    cli_slurp_path(o, cli_out, sizeof cli_out);
    cli_slurp_path(e, cli_errtxt, sizeof cli_errtxt);
    /* In a sanitizer build, a report on stderr is a failure whatever the exit status. */
    CHECK(strstr(cli_errtxt, "Sanitizer") == NULL && strstr(cli_errtxt, "runtime error") == NULL,
          "%s: sanitizer report: %.2000s", args, cli_errtxt);
    if (st == -1 || !WIFEXITED(st))
        return -1;
    return WEXITSTATUS(st);
}

/* cli_exec of "torsio detect ARGS". */
static inline int cli_run(const char *pre, const char *args)
{
    char a[8192];
    snprintf(a, sizeof a, "detect %.8000s", args);
    return cli_exec(pre, a);
}

/* Byte-for-byte comparison of two files under test_dir; 1 if equal. */
static inline int cli_same_file(const char *a, const char *b)
{
    return test_same_file(test_path(a), test_path(b));
}

static inline void cli_write_text(const char *name, const char *text)
{
    FILE *f = fopen(test_path(name), "w");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

static uint64_t cli_rng = 0x2545f4914f6cdd1dull;
static inline double cli_urand(void)
{
    cli_rng = cli_rng * 6364136223846793005ull + 1442695040888963407ull;
    return ((double)(cli_rng >> 11) + 0.5) / 9007199254740992.0;
}
static inline double cli_gauss(void)
{
    return sqrt(-2.0 * log(cli_urand())) * cos(2.0 * M_PI * cli_urand());
}

/* i1q as the drive controller records it (docs/model.md §5): 860 A, white noise 0.5 A rms, 12-bit
 * ADC over +-2048 A (1 A steps); with osc, a 53 Hz oscillation whose amplitude grows
 * exponentially (2/s) from 0.02 A at 6 s to 2 A, holds to 11 s, and stops. */
static inline double cli_i1q(long k, double fs, int osc)
{
    double t = (double)k / fs, v = 860.0 + 0.5 * cli_gauss();
    if (osc && t >= 6.0 && t < 11.0) {
        double a = 0.02 * exp(2.0 * (t - 6.0));
        if (a > 2.0)
            a = 2.0;
        v += a * sin(2.0 * M_PI * 53.0 * t);
    }
    return round(v); /* 4096 steps over 4096 A */
}

/* A float WAV of nch channels, values v[frame*nch + c] / scale, plus its sidecar. */
static inline int cli_write_trace(const char *name, const float *v, int nch, long frames, int rate,
                                  const char *const *names, double scale)
{
    SF_INFO in;
    memset(&in, 0, sizeof in);
    in.samplerate = rate;
    in.channels = nch;
    in.format = SF_FORMAT_WAV | SF_FORMAT_FLOAT;
    SNDFILE *f = sf_open(test_path(name), SFM_WRITE, &in);
    if (!f)
        return -1;
    float *b = malloc((size_t)frames * (size_t)nch * sizeof *b);
    for (long i = 0; i < frames * nch; i++)
        b[i] = (float)(v[i] / scale);
    sf_writef_float(f, b, frames);
    sf_close(f);
    free(b);
    if (!names)
        return 0;
    char side[4200];
    snprintf(side, sizeof side, "%s", name);
    char *dot = strrchr(side, '.');
    if (dot)
        *dot = '\0';
    strcat(side, ".json");
    FILE *s = fopen(test_path(side), "w");
    fprintf(s, "{\"format\":\"torsio-trace\",\"sample_rate\":%d,\"channels\":[", rate);
    for (int c = 0; c < nch; c++)
        fprintf(s, "%s{\"name\":\"%s\",\"unit\":\"A\",\"scale\":%g}", c ? "," : "", names[c],
                scale);
    fprintf(s, "],\"labels\":[{\"kind\":\"torsion\",\"t0\":7.5,\"t1\":11.0}]}\n");
    fclose(s);
    return 0;
}

/* Raw little-endian float32. */
static inline void cli_put_f32(FILE *f, float v)
{
    uint32_t u;
    memcpy(&u, &v, 4);
    unsigned char b[4] = {(unsigned char)u, (unsigned char)(u >> 8), (unsigned char)(u >> 16),
                          (unsigned char)(u >> 24)};
    fwrite(b, 1, 4, f);
}

static inline int cli_contains(const char *hay, const char *needle)
{
    size_t n = strlen(needle);
    for (const char *p = hay; *p; p++) {
        size_t k = 0;
        while (k < n && p[k] && tolower((unsigned char)p[k]) == tolower((unsigned char)needle[k]))
            k++;
        if (k == n)
            return 1;
    }
    return n == 0;
}

/* 1 if the directory holds a file whose name contains ".tmp." (a leftover temporary). */
static inline int cli_tmp_left(void)
{
    char cmd[4300];
    snprintf(cmd, sizeof cmd, "ls -a '%s' | grep -q '\\.tmp\\.'", test_dir);
    return system(cmd) == 0;
}

#endif
