/* Shared parts of the libFuzzer targets in tests/fuzz/: the entry point's prototype, a reader that
 * takes typed values from the fuzzer's bytes (running out yields zeros, so every input is valid),
 * a per-process scratch folder for targets that must go through a file, and FUZZ_REQUIRE, which
 * aborts with a message when a documented contract is broken (libFuzzer and the replay driver
 * report an abort as a crash and keep the input). Header only. */
#ifndef TORSIO_FUZZ_H
#define TORSIO_FUZZ_H

#include <dirent.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_REQUIRE(cond, ...)                                                                    \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "fuzz: contract broken at %s:%d: %s: ", __FILE__, __LINE__, #cond);    \
            fprintf(stderr, __VA_ARGS__);                                                          \
            fputc('\n', stderr);                                                                   \
            abort();                                                                               \
        }                                                                                          \
    } while (0)

typedef struct fuzz_bytes {
    const uint8_t *p;
    size_t n;
} fuzz_bytes;

static inline uint8_t fuzz_u8(fuzz_bytes *b)
{
    if (b->n == 0)
        return 0;
    b->n--;
    return *b->p++;
}

static inline uint16_t fuzz_u16(fuzz_bytes *b)
{
    uint16_t lo = fuzz_u8(b);
    return (uint16_t)(lo | (uint16_t)(fuzz_u8(b) << 8));
}

static inline uint32_t fuzz_u32(fuzz_bytes *b)
{
    uint32_t lo = fuzz_u16(b);
    return lo | ((uint32_t)fuzz_u16(b) << 16);
}

/* Any bit pattern, NaN and infinities included. */
static inline double fuzz_f64(fuzz_bytes *b)
{
    uint64_t u = fuzz_u32(b);
    u |= (uint64_t)fuzz_u32(b) << 32;
    double x;
    memcpy(&x, &u, sizeof x);
    return x;
}

static inline float fuzz_f32(fuzz_bytes *b)
{
    uint32_t u = fuzz_u32(b);
    float x;
    memcpy(&x, &u, sizeof x);
    return x;
}

/* A NUL-terminated copy of the bytes (embedded NULs stay and end the C string early). */
static inline char *fuzz_text(const uint8_t *data, size_t size)
{
    char *t = malloc(size + 1);
    if (!t)
        abort();
    if (size)
        memcpy(t, data, size);
    t[size] = '\0';
    return t;
}

static char fuzz_dir_path[512];

/* At exit: the scratch folder and the files in it go. */
static inline void fuzz_dir_remove(void)
{
    DIR *d = opendir(fuzz_dir_path);
    if (d) {
        struct dirent *e;
        char path[1024];
        while ((e = readdir(d)) != NULL) {
            if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
                snprintf(path, sizeof path, "%s/%s", fuzz_dir_path, e->d_name);
                unlink(path);
            }
        }
        closedir(d);
    }
    rmdir(fuzz_dir_path);
}

/* A folder of this process's own under TMPDIR (or /dev/shm, or /tmp), made on first use and reused (the files
 * in it are overwritten input after input), removed at exit. */
static inline const char *fuzz_dir(void)
{
    char *dir = fuzz_dir_path;
    if (!dir[0]) {
        /* Memory-backed /dev/shm unless TMPDIR says otherwise: a file per input on a disk makes
         * a fuzzer wait for the disk (300 instead of 2000 inputs per second here). */
        const char *tmp = getenv("TMPDIR");
        if (!tmp || !*tmp)
            tmp = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
        snprintf(dir, sizeof fuzz_dir_path, "%s/torsio-fuzz.XXXXXX", tmp);
        if (!mkdtemp(dir)) {
            perror("fuzz: mkdtemp");
            abort();
        }
        atexit(fuzz_dir_remove);
    }
    return dir;
}

/* Write bytes to fuzz_dir()/name; the full path goes to out. */
static inline void fuzz_write_file(const char *name, const uint8_t *data, size_t size, char *out,
                                   size_t out_len)
{
    int w = snprintf(out, out_len, "%s/%s", fuzz_dir(), name);
    if (w < 0 || (size_t)w >= out_len) {
        fprintf(stderr, "fuzz: path of %s too long\n", name);
        abort();
    }
    FILE *f = fopen(out, "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f) != 0) {
        perror(out);
        abort();
    }
}

/* Remove fuzz_dir()/name if it is there. */
static inline void fuzz_remove_file(const char *name)
{
    char path[600];
    snprintf(path, sizeof path, "%s/%s", fuzz_dir(), name);
    unlink(path);
}

#endif
