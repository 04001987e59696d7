/* `torsio export`: a trace (audio + sidecar, all aux files joined, physical units) as CSV, which
 * every tool reads, or as a NumPy .npz archive. The .npz is a zip (PKWARE APPNOTE 6.3.x, method 0
 * "stored", no compression) of .npy files (NumPy's format 1.0: magic, little-endian header
 * length, a Python dict literal padded to 64 bytes, then the raw array), one float32 array per
 * channel and a float64 scalar sample_rate; numpy.load reads it. CRC-32 as zip defines it
 * (polynomial 0xEDB88320, reflected). Outputs appear whole or not at all (temporary + rename). */
#include "commands.h"
#include "torsio/trace.h"
#include "util.h"

#include <getopt.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CMD "export"

static void usage(FILE *f)
{
    fprintf(f, "usage: torsio export TRACE (--csv | --npz) [-o OUT]\n\n"
               "Write a trace (TRACE.flac or TRACE.wav with its sidecar; aux files joined) in\n"
               "physical units for tools that read neither:\n"
               "  --csv       CSV: header t,<channel>,..., one row per frame, time in seconds\n"
               "  --npz       NumPy archive: one float32 array per channel, sample_rate\n"
               "  -o OUT      output file (default: TRACE with .csv or .npz in place of the\n"
               "              extension)\n"
               "  -h, --help  this text\n\n"
               "Formats: docs/formats.md. Exit status: 0 written, 1 unreadable trace or output,\n"
               "2 usage.\n");
}

static uint32_t crc_table[256];

static void crc_init(void)
{
    for (uint32_t n = 0; n < 256; n++) {
        uint32_t c = n;
        for (int k = 0; k < 8; k++)
            c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        crc_table[n] = c;
    }
}

static uint32_t crc_update(uint32_t crc, const void *p, size_t n)
{
    const unsigned char *b = p;
    crc = ~crc;
    for (size_t k = 0; k < n; k++)
        crc = crc_table[(crc ^ b[k]) & 255u] ^ (crc >> 8);
    return ~crc;
}

static void put16(unsigned char *p, unsigned v)
{
    p[0] = (unsigned char)(v & 255u);
    p[1] = (unsigned char)(v >> 8 & 255u);
}

static void put32(unsigned char *p, uint32_t v)
{
    for (int k = 0; k < 4; k++)
        p[k] = (unsigned char)(v >> (8 * k) & 255u);
}

/* The .npy header for shape (n,) of descr ("<f4"), or a scalar if n < 0; returns its length. */
static size_t npy_header(char *h, size_t cap, const char *descr, int64_t n)
{
    char dict[160], shape[48];
    if (n < 0)
        snprintf(shape, sizeof shape, "()");
    else
        snprintf(shape, sizeof shape, "(%lld,)", (long long)n);
    int dl = snprintf(dict, sizeof dict, "{'descr': '%s', 'fortran_order': False, 'shape': %s, }",
                      descr, shape);
    size_t total = 10 + (size_t)dl + 1;
    total = (total + 63) / 64 * 64;
    if (total > cap)
        return 0;
    memcpy(h, "\x93NUMPY\x01\x00", 8);
    put16((unsigned char *)h + 8, (unsigned)(total - 10));
    memcpy(h + 10, dict, (size_t)dl);
    memset(h + 10 + dl, ' ', total - 10 - (size_t)dl - 1);
    h[total - 1] = '\n';
    return total;
}

typedef struct {
    char name[48];
    uint32_t crc, size, offset;
} zentry;
_Static_assert(sizeof(((torsio_trace *)0)->names[0]) + sizeof ".npy" <= sizeof(((zentry *)0)->name),
               "an .npz member name (channel name + .npy) must fit a zip entry whole");

/* One stored zip entry holding an .npy file (header + data). */
static int zip_add(FILE *f, zentry *e, const char *name, const char *hdr, size_t hl,
                   const void *data, size_t dl, uint32_t *pos)
{
    if (hl + dl > 0xFFFFFFFFu - 1024u || *pos > 0xFFFFFFFFu - 1024u - hl - dl)
        return -1; /* would need zip64 */
    snprintf(e->name, sizeof e->name, "%s", name);
    e->crc = crc_update(crc_update(0, hdr, hl), data, dl);
    e->size = (uint32_t)(hl + dl);
    e->offset = *pos;
    size_t nl = strlen(e->name);
    unsigned char lh[30] = {0};
    put32(lh, 0x04034b50u);
    put16(lh + 4, 20); /* version needed: 2.0 */
    put16(lh + 10, 0); /* time and date 0: equal inputs, equal bytes */
    put16(lh + 12, 0x21);
    put32(lh + 14, e->crc);
    put32(lh + 18, e->size);
    put32(lh + 22, e->size);
    put16(lh + 26, (unsigned)nl);
    if (fwrite(lh, 1, 30, f) != 30 || fwrite(e->name, 1, nl, f) != nl ||
        fwrite(hdr, 1, hl, f) != hl || (dl && fwrite(data, 1, dl, f) != dl))
        return -1;
    *pos += (uint32_t)(30 + nl) + e->size;
    return 0;
}

static int zip_finish(FILE *f, const zentry *e, int n, uint32_t pos)
{
    uint32_t cd = pos, cdsize = 0;
    for (int k = 0; k < n; k++) {
        size_t nl = strlen(e[k].name);
        unsigned char ch[46] = {0};
        put32(ch, 0x02014b50u);
        put16(ch + 4, 20);
        put16(ch + 6, 20);
        put16(ch + 14, 0x21);
        put32(ch + 16, e[k].crc);
        put32(ch + 20, e[k].size);
        put32(ch + 24, e[k].size);
        put16(ch + 28, (unsigned)nl);
        put32(ch + 42, e[k].offset);
        if (fwrite(ch, 1, 46, f) != 46 || fwrite(e[k].name, 1, nl, f) != nl)
            return -1;
        cdsize += (uint32_t)(46 + nl);
    }
    unsigned char end[22] = {0};
    put32(end, 0x06054b50u);
    put16(end + 8, (unsigned)n);
    put16(end + 10, (unsigned)n);
    put32(end + 12, cdsize);
    put32(end + 16, cd);
    return fwrite(end, 1, 22, f) == 22 ? 0 : -1;
}

static int write_npz(FILE *f, const torsio_trace *t)
{
    crc_init();
    zentry *e = calloc((size_t)t->n_channels + 1, sizeof *e);
    if (!e)
        return -1;
    uint32_t pos = 0;
    /* A member name is a channel name (at most 31 bytes, trace.h) plus ".npy": it fits the
     * zip entry's 48 bytes whole (the old 64-byte buffer made the compiler warn of a cut). */
    char hdr[256], name[sizeof t->names[0] + sizeof ".npy"];
    int rc = 0;
    for (int c = 0; c < t->n_channels && !rc; c++) {
        size_t hl = npy_header(hdr, sizeof hdr, "<f4", t->frames);
        snprintf(name, sizeof name, "%s.npy", t->names[c]);
        for (char *p = name; *p; p++)
            if (*p == '/' || *p == '\\')
                *p = '_'; /* a member name, not a path */
        rc = zip_add(f, &e[c], name, hdr, hl, t->data[c], (size_t)t->frames * sizeof(float), &pos);
    }
    if (!rc) {
        double fs = t->fs;
        size_t hl = npy_header(hdr, sizeof hdr, "<f8", -1);
        rc = zip_add(f, &e[t->n_channels], "sample_rate.npy", hdr, hl, &fs, sizeof fs, &pos);
    }
    if (!rc)
        rc = zip_finish(f, e, t->n_channels + 1, pos);
    free(e);
    return rc;
}

static int write_csv(FILE *f, const torsio_trace *t)
{
    fputs("t", f);
    for (int c = 0; c < t->n_channels; c++)
        fprintf(f, ",%s", t->names[c]);
    fputc('\n', f);
    for (int64_t k = 0; k < t->frames; k++) {
        fprintf(f, "%.10g", (double)k / t->fs);
        for (int c = 0; c < t->n_channels; c++)
            fprintf(f, ",%.9g", (double)t->data[c][k]);
        if (fputc('\n', f) == EOF)
            return -1;
    }
    return ferror(f) ? -1 : 0;
}

int torsio_cmd_export(int argc, char **argv)
{
    enum { O_CSV = 256, O_NPZ };
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        {"csv", no_argument, NULL, O_CSV},
        {"npz", no_argument, NULL, O_NPZ},
        {"output", required_argument, NULL, 'o'},
        {NULL, 0, NULL, 0},
    };
    int c, st = 0, fmt = 0;
    const char *out = NULL;
    while ((c = torsio_getopt(CMD, &st, argc, argv, "ho:", longopts)) != -1) {
        switch (c) {
        case 'h': usage(stdout); return TORSIO_EXIT_OK;
        case O_CSV:
        case O_NPZ:
            if (fmt && fmt != c) {
                torsio_err(CMD, "--csv and --npz: choose one");
                return TORSIO_EXIT_USAGE;
            }
            fmt = c;
            break;
        case 'o': out = optarg; break;
        default: return TORSIO_EXIT_USAGE;
        }
    }
    if (optind != argc - 1) {
        torsio_err(CMD, optind >= argc ? "no trace given (torsio export --help)"
                                       : "one trace only (torsio export --help)");
        return TORSIO_EXIT_USAGE;
    }
    if (!fmt) {
        torsio_err(CMD, "say --csv or --npz");
        return TORSIO_EXIT_USAGE;
    }
    const char *in = argv[optind];
    char def[4200], side[4200];
    if (!out) {
        const char *slash = strrchr(in, '/'), *dot = strrchr(in, '.');
        size_t stem = dot && (!slash || dot > slash) ? (size_t)(dot - in) : strlen(in);
        snprintf(def, sizeof def, "%.*s%s", (int)stem, in, fmt == O_CSV ? ".csv" : ".npz");
        out = def;
    }
    if (torsio_check_not_dir(CMD, "trace", in) != 0)
        return TORSIO_EXIT_FAIL;
    /* Inputs: the audio file, its sidecar and the aux files a FLAC trace may have. */
    enum { NAUX = TORSIO_TRACE_MAX_CHANNELS / TORSIO_TRACE_FLAC_MAX_CH };
    static char aux[NAUX][4200];
    const char *ins[NAUX + 2] = {in, side};
    torsio_trace_find_sidecar(in, side, sizeof side);
    const char *slash = strrchr(in, '/'), *dot = strrchr(in, '.');
    size_t stem = dot && (!slash || dot > slash) ? (size_t)(dot - in) : strlen(in);
    for (int k = 1; k < NAUX; k++) {
        snprintf(aux[k], sizeof aux[k], "%.*s.aux%d.flac", (int)stem, in, k);
        ins[k + 1] = aux[k];
    }
    const char *outs[] = {out};
    if (torsio_check_outputs(CMD, outs, 1, ins, NAUX + 1) != 0)
        return TORSIO_EXIT_FAIL;
    char msg[1024];
    torsio_trace *t = NULL;
    if (torsio_trace_read(in, &t, msg, sizeof msg) != 0) {
        torsio_err(CMD, "%s", msg);
        return TORSIO_EXIT_FAIL;
    }
    torsio_outfile o;
    if (torsio_out_open(&o, out, "wb") != 0) {
        torsio_trace_free(t);
        return TORSIO_EXIT_FAIL;
    }
    int bad = fmt == O_CSV ? write_csv(o.f, t) : write_npz(o.f, t);
    int64_t frames = t->frames;
    int nch = t->n_channels;
    torsio_trace_free(t);
    if (bad) {
        torsio_out_abort(&o);
        torsio_err(CMD, "%s: write failed%s", out,
                   fmt == O_NPZ ? " (or the archive would exceed 4 GiB, which needs zip64)" : "");
        return TORSIO_EXIT_FAIL;
    }
    if (torsio_out_commit(&o) != 0) {
        torsio_err(CMD, "%s: cannot put the output in place", out);
        return TORSIO_EXIT_FAIL;
    }
    printf("wrote %s: %d channels x %lld frames\n", out, nch, (long long)frames);
    return TORSIO_EXIT_OK;
}
