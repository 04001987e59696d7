/* SHA-256 of files and buffers through Nettle (FIPS 180-4), for the dataset manifest. */
#define _POSIX_C_SOURCE 200809L
#include "ds_internal.h"

#include <errno.h>
#include <nettle/sha2.h>
#include <stdio.h>

static void hexify(const uint8_t *d, char hex[65])
{
    static const char digits[] = "0123456789abcdef";
    for (int k = 0; k < SHA256_DIGEST_SIZE; k++) {
        hex[2 * k] = digits[d[k] >> 4];
        hex[2 * k + 1] = digits[d[k] & 15];
    }
    hex[64] = '\0';
}

void ds_sha256_mem(const void *data, size_t len, char hex[65])
{
    struct sha256_ctx c;
    uint8_t d[SHA256_DIGEST_SIZE];
    sha256_init(&c);
    sha256_update(&c, len, data);
    sha256_digest(&c, sizeof d, d);
    hexify(d, hex);
}

int torsio_ds_sha256_file(const char *path, char hex[65], int64_t *bytes)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    struct sha256_ctx c;
    sha256_init(&c);
    unsigned char buf[1 << 16];
    int64_t total = 0;
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) {
        sha256_update(&c, n, buf);
        total += (int64_t)n;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        errno = EIO;
        return -1;
    }
    uint8_t d[SHA256_DIGEST_SIZE];
    sha256_digest(&c, sizeof d, d);
    hexify(d, hex);
    if (bytes)
        *bytes = total;
    return 0;
}
