/* `torsio export`: the CSV has a header t,<names> and every value of the trace exactly (float32
 * printed with 9 digits); the .npz is a stored zip whose members are .npy float32 arrays equal to
 * the channels, plus sample_rate, with correct CRC-32s; refused outputs (an input, no format)
 * exit 1 or 2 and create nothing. */
#include "trace_test.h"

#include <stdint.h>
#include <sys/wait.h>

static uint32_t crc32_of(const unsigned char *b, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t k = 0; k < n; k++) {
        c ^= b[k];
        for (int j = 0; j < 8; j++)
            c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    }
    return ~c;
}

static uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static int run(const char *args)
{
    char cmd[9000];
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' export %s >/dev/null 2>&1", test_dir, TORSIO_EXE,
             args);
    int st = system(cmd);
    return WEXITSTATUS(st);
}

int main(void)
{
    tt_setup("export");
    char msg[512];
    CHECK(tt_write_trace("x.flac", 10, 777, msg, sizeof msg) == 0, "trace: %s", msg);
    torsio_trace *t = NULL;
    CHECK(torsio_trace_read(test_path("x.flac"), &t, msg, sizeof msg) == 0, "read: %s", msg);
    if (!t)
        return check_report();
    CHECK(run("x.flac --csv") == 0 && tt_exists("x.csv"), "export --csv");
    FILE *f = fopen(test_path("x.csv"), "r");
    char line[4096];
    CHECK(f && fgets(line, sizeof line, f) &&
              strcmp(line, "t,ch0,ch1,ch2,ch3,ch4,ch5,ch6,ch7,ch8,ch9\n") == 0,
          "header: %s", line);
    int64_t rows = 0, bad = 0;
    while (f && fgets(line, sizeof line, f)) {
        char *p = line;
        double tt = strtod(p, &p);
        bad += fabs(tt - (double)rows / 5000.0) > 1e-12;
        for (int c = 0; c < t->n_channels; c++)
            bad += *p != ',' || (float)strtod(p + 1, &p) != t->data[c][rows];
        rows++;
    }
    if (f)
        fclose(f);
    CHECK(rows == t->frames && bad == 0, "CSV rows %lld, %lld mismatches", (long long)rows,
          (long long)bad);

    CHECK(run("x.flac --npz -o y.npz") == 0, "export --npz");
    size_t n;
    unsigned char *z = (unsigned char *)tt_read("y.npz", &n);
    int members = 0, ok = z != NULL;
    for (size_t pos = 0; ok && pos + 30 < n && le32(z + pos) == 0x04034b50u; members++) {
        uint32_t crc = le32(z + pos + 14), size = le32(z + pos + 18);
        unsigned nl = z[pos + 26] | (unsigned)z[pos + 27] << 8;
        const unsigned char *data = z + pos + 30 + nl;
        ok &= pos + 30 + nl + size <= n && crc32_of(data, size) == crc && z[pos + 8] == 0;
        if (members < t->n_channels && ok) {
            char want[48];
            snprintf(want, sizeof want, "%s.npy", t->names[members]);
            unsigned hl = data[8] | (unsigned)data[9] << 8;
            ok &= nl == strlen(want) && memcmp(z + pos + 30, want, nl) == 0 &&
                  memcmp(data, "\x93NUMPY\x01\x00", 8) == 0 && (10 + hl) % 64 == 0 &&
                  size == 10 + hl + 4 * (uint32_t)t->frames &&
                  memcmp(data + 10 + hl, t->data[members], 4 * (size_t)t->frames) == 0;
        }
        pos += 30 + nl + size;
    }
    CHECK(ok && members == t->n_channels + 1, "npz: %d members, ok %d", members, ok);
    free(z);
    torsio_trace_free(t);

    CHECK(run("x.flac") == 2, "no format: usage");
    CHECK(run("x.flac --csv --npz") == 2, "two formats: usage");
    CHECK(run("x.flac --csv -o x.flac.json") == 1, "output = sidecar refused");
    CHECK(run("x.flac --csv -o x.aux1.flac") == 1, "output = aux input refused");
    CHECK(run("nosuch.flac --csv") == 1 && !tt_exists("nosuch.csv"), "missing trace");
    CHECK(tt_temporaries() == 0, "no temporaries");
    return check_report();
}
