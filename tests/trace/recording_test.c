/* Readers of recorded currents (torsio/recording.h, library torsio_trace): WAV and FLAC written here with libsndfile, with
 * and without the torsio sidecar (naming, scales, labels, extra files), CSV with and without a time column, raw
 * float32; values come back in physical units block by block, whatever the block size; channels
 * are found by name and index; malformed input gets a message that names the problem. */
#define _POSIX_C_SOURCE 200809L
#include "check.h"
#include "torsio/recording.h"

#include <math.h>
#include <sndfile.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char dir[4096];

static const char *path_of(const char *name)
{
    static char p[8][4200];
    static int k;
    k = (k + 1) % 8;
    snprintf(p[k], sizeof p[k], "%s/%s", dir, name);
    return p[k];
}

static void write_text(const char *name, const char *text)
{
    FILE *f = fopen(path_of(name), "w");
    fputs(text, f);
    fclose(f);
}

/* Test signal: channel c of frame i, normalised to [-1, 1). */
static float sig(long i, int c) { return (float)(0.9 * sin(0.001 * (double)i * (c + 1) + c)); }

/* nch channels of the test signal, its channels c0, c0 + 1, ... */
static void write_audio_at(const char *name, int format, int nch, int c0, long frames, int rate)
{
    SF_INFO in;
    memset(&in, 0, sizeof in);
    in.samplerate = rate;
    in.channels = nch;
    in.format = format;
    SNDFILE *f = sf_open(path_of(name), SFM_WRITE, &in);
    CHECK(f != NULL, "sf_open %s: %s", name, sf_strerror(NULL));
    if (!f)
        return;
    float *b = malloc((size_t)frames * (size_t)nch * sizeof *b);
    for (long i = 0; i < frames; i++)
        for (int c = 0; c < nch; c++)
            b[i * nch + c] = sig(i, c0 + c);
    sf_writef_float(f, b, frames);
    sf_close(f);
    free(b);
}

static void write_audio(const char *name, int format, int nch, long frames, int rate)
{
    write_audio_at(name, format, nch, 0, frames, rate);
}

/* Read everything in blocks of `block` frames; compare with sig * scale[c] within tol. */
static void read_all(torsio_recording *r, size_t block, long want_frames, const double *scale,
                     double tol, const char *what)
{
    int nch = torsio_rec_nchan(r);
    float *b = malloc(block * (size_t)nch * sizeof *b);
    char msg[512];
    long total = 0, n;
    double worst = 0.0;
    while ((n = torsio_rec_read(r, b, block, msg, sizeof msg)) > 0) {
        for (long i = 0; i < n; i++)
            for (int c = 0; c < nch; c++) {
                double e = fabs(b[i * nch + c] - sig(total + i, c) * scale[c]);
                worst = e > worst ? e : worst;
            }
        total += n;
    }
    CHECK(n == 0, "%s: read error: %s", what, msg);
    CHECK(total == want_frames, "%s: %ld frames, want %ld", what, total, want_frames);
    CHECK(worst <= tol, "%s: worst error %g > %g", what, worst, tol);
    free(b);
}

static torsio_recording *open_ok(const char *name, const torsio_rec_opts *o)
{
    char msg[512];
    torsio_recording *r =
        torsio_rec_open(strcmp(name, "-") ? path_of(name) : name, o, msg, sizeof msg);
    CHECK(r != NULL, "open %s: %s", name, msg);
    return r;
}

static void open_bad(const char *name, const torsio_rec_opts *o, const char *needle)
{
    char msg[512];
    torsio_recording *r = torsio_rec_open(path_of(name), o, msg, sizeof msg);
    if (r) {
        /* Some problems show only while streaming (a bad row far down). */
        float b[4096 * 4];
        long n;
        while ((n = torsio_rec_read(r, b, 1024, msg, sizeof msg)) > 0) {
        }
        CHECK(n < 0, "%s: accepted, want an error naming '%s'", name, needle);
        torsio_rec_close(r);
        if (n >= 0)
            return;
    }
    CHECK(strstr(msg, needle) != NULL, "%s: message '%s' lacks '%s'", name, msg, needle);
}

static void test_wav_sidecar(void)
{
    write_audio("rec.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT, 3, 12345, 5000);
    write_text("rec.json", "{\"format\":\"torsio-trace\",\"sample_rate\":5000,\"channels\":["
                           "{\"name\":\"i1d\",\"unit\":\"A\",\"scale\":1000},"
                           "{\"name\":\"i1q\",\"unit\":\"A\",\"scale\":2048},"
                           "{\"name\":\"i1q_ref\",\"unit\":\"A\",\"scale\":2048}],"
                           "\"labels\":[{\"kind\":\"slip\",\"t0\":1.0,\"t1\":1.5},"
                           "{\"kind\":\"torsion\",\"start_sample\":6000,\"end_sample\":9000},"
                           "{\"what\":\"unusable\"}],\"drive\":{\"base\":\"worn\"}}");
    torsio_rec_opts o = {0};
    torsio_recording *r = open_ok("rec.wav", &o);
    if (!r)
        return;
    CHECK(torsio_rec_nchan(r) == 3, "3 channels");
    CHECK(torsio_rec_rate(r) == 5000.0, "rate %g", torsio_rec_rate(r));
    CHECK(torsio_rec_frames(r) == 12345, "frames");
    CHECK(torsio_rec_has_sidecar(r), "sidecar read");
    CHECK(strcmp(torsio_rec_format(r), "WAV") == 0, "format %s", torsio_rec_format(r));
    char msg[512];
    CHECK(torsio_rec_find(r, "i1q", msg, sizeof msg) == 1, "i1q by name");
    CHECK(torsio_rec_find(r, "2", msg, sizeof msg) == 2, "by index");
    CHECK(torsio_rec_find(r, "3", msg, sizeof msg) == -1 && strstr(msg, "out of range"),
          "index out of range: %s", msg);
    CHECK(torsio_rec_find(r, "iq", msg, sizeof msg) == -1 && strstr(msg, "not found") &&
              strstr(msg, "i1d, i1q, i1q_ref"),
          "unknown name lists the channels: %s", msg);
    CHECK(torsio_rec_drive_json(r) && strstr(torsio_rec_drive_json(r), "worn"), "sidecar drive");
    CHECK(torsio_rec_nlabels(r) == 2, "2 usable labels, got %zu", torsio_rec_nlabels(r));
    if (torsio_rec_nlabels(r) == 2) {
        const torsio_rec_label *l = torsio_rec_labels(r);
        CHECK(strcmp(l[0].kind, "slip") == 0 && l[0].t0 == 1.0 && l[0].t1 == 1.5, "label 0");
        CHECK(strcmp(l[1].kind, "torsion") == 0 && fabs(l[1].t0 - 1.2) < 1e-12 &&
                  fabs(l[1].t1 - 1.8) < 1e-12,
              "label 1 from samples");
    }
    double sc[3] = {1000, 2048, 2048};
    read_all(r, 1000, 12345, sc, 1e-3, "float WAV x sidecar scale");
    torsio_rec_close(r);

    /* --rate over the header: the rate read is the user's, the file's own still known (round
     * 17: torsio detect notes the difference; before, nothing told it). */
    torsio_rec_opts orate = {.rate = 5100};
    r = open_ok("rec.wav", &orate);
    if (r) {
        CHECK(torsio_rec_rate(r) == 5100.0 && torsio_rec_stated_rate(r) == 5000.0,
              "--rate 5100 over a 5000 Hz header: rate %g, stated %g", torsio_rec_rate(r),
              torsio_rec_stated_rate(r));
        torsio_rec_close(r);
    }

    /* Any block size gives the same samples. */
    r = open_ok("rec.wav", &o);
    if (r) {
        read_all(r, 7, 12345, sc, 1e-3, "blocks of 7");
        torsio_rec_close(r);
    }
}

static void test_flac_naming(void)
{
    /* "trace.v2.flac" -> "trace.v2.json"; a directory with a dot does not count as extension. */
    mkdir(path_of("run.d"), 0777);
    write_audio("run.d/trace.v2.flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_24, 2, 5000, 5000);
    write_text("run.d/trace.v2.json", "{\"format\":\"torsio-trace\",\"sample_rate\":5000,"
                                      "\"channels\":[{\"name\":\"a\",\"scale\":2048},"
                                      "{\"name\":\"b\",\"scale\":-4}]}");
    torsio_rec_opts o = {0};
    torsio_recording *r = open_ok("run.d/trace.v2.flac", &o);
    if (r) {
        CHECK(torsio_rec_has_sidecar(r), "sidecar of a dotted name");
        CHECK(strcmp(torsio_rec_chan_name(r, 1), "b") == 0, "name b");
        CHECK(strcmp(torsio_rec_format(r), "FLAC") == 0, "format %s", torsio_rec_format(r));
        double sc[2] = {2048, -4};
        read_all(r, 4096, 5000, sc, 3 * 2048.0 / 8388608.0, "24-bit FLAC x scale");
        torsio_rec_close(r);
    }
    write_audio("run.d/noext", SF_FORMAT_WAV | SF_FORMAT_PCM_16, 1, 100, 5000);
    write_text("run.d/noext.json",
               "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"i1q\"}]}");
    r = open_ok("run.d/noext", &o);
    if (r) {
        CHECK(torsio_rec_has_sidecar(r) && strcmp(torsio_rec_chan_name(r, 0), "i1q") == 0,
              "sidecar of a name without extension");
        torsio_rec_close(r);
    }
}

static void test_no_sidecar(void)
{
    write_audio("plain.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_16, 2, 3000, 4000);
    torsio_rec_opts o = {.scale = 100.0};
    torsio_recording *r = open_ok("plain.wav", &o);
    if (!r)
        return;
    char msg[512];
    CHECK(!torsio_rec_has_sidecar(r), "no sidecar");
    CHECK(torsio_rec_drive_json(r) == NULL, "no drive without a sidecar");
    CHECK(torsio_rec_rate(r) == 4000.0, "rate from header");
    CHECK(torsio_rec_find(r, "i1q", msg, sizeof msg) == -1 && strstr(msg, "no channel names"),
          "names need a sidecar: %s", msg);
    double sc[2] = {100, 100};
    read_all(r, 512, 3000, sc, 3 * 100.0 / 32768.0, "PCM16 x --scale");
    torsio_rec_close(r);

    /* Another container libsndfile knows. */
    write_audio("plain.aiff", SF_FORMAT_AIFF | SF_FORMAT_PCM_16, 2, 3000, 4000);
    torsio_rec_opts oa = {0};
    torsio_recording *ra = open_ok("plain.aiff", &oa);
    if (ra) {
        CHECK(strcmp(torsio_rec_format(ra), "AIFF") == 0, "format %s", torsio_rec_format(ra));
        double one[2] = {1, 1};
        read_all(ra, 100, 3000, one, 3.0 / 32768.0, "AIFF PCM16");
        torsio_rec_close(ra);
    }
    /* --rate overrides the header, also with a sidecar (checked against the header). */
    write_text("plain.json", "{\"format\":\"torsio-trace\",\"sample_rate\":4000,\"channels\":"
                             "[{\"name\":\"a\"},{\"name\":\"b\"}]}");
    o.rate = 5000;
    r = open_ok("plain.wav", &o);
    if (r) {
        CHECK(torsio_rec_rate(r) == 5000.0, "--rate overrides");
        torsio_rec_close(r);
    }
    /* A malformed sidecar is an error, unless ignored. */
    write_text("plain.json", "{\"format\":\"torsio-trace\",\"channels\":[");
    torsio_rec_opts o2 = {0};
    open_bad("plain.wav", &o2, "malformed JSON");
    o2.no_sidecar = 1;
    r = open_ok("plain.wav", &o2);
    torsio_rec_close(r);
}

static void test_csv(void)
{
    /* 2500 rows: more than the 1000 buffered at open, to cross the seam. t starts at 12.5 s. */
    FILE *f = fopen(path_of("t.csv"), "w");
    fprintf(f, "# recorded on a test rig\r\nt,i1q,\"i1d\"\r\n");
    for (long i = 0; i < 2500; i++)
        fprintf(f, "%.4f,%.7g,%.7g\r\n", 12.5 + (double)i / 5000.0, sig(i, 0) * 1.0,
                sig(i, 1) * 1.0);
    fclose(f);
    torsio_rec_opts o = {0};
    torsio_recording *r = open_ok("t.csv", &o);
    if (r) {
        CHECK(torsio_rec_nchan(r) == 2, "time column is not a channel");
        CHECK(torsio_rec_rate(r) == 5000.0, "rate from t: %.9g", torsio_rec_rate(r));
        CHECK(torsio_rec_t0(r) == 12.5, "t0");
        char msg[256];
        CHECK(torsio_rec_find(r, "i1d", msg, sizeof msg) == 1, "quoted header name");
        CHECK(torsio_rec_find(r, "0", msg, sizeof msg) == 0, "index 0 = first data column");
        double sc[2] = {1, 1};
        read_all(r, 333, 2500, sc, 1e-6, "CSV with time");
        torsio_rec_close(r);
    }
    write_text("bom.csv", "\xEF\xBB\xBFtime,i1q\n0,1\n0.0002,2\n");
    r = open_ok("bom.csv", &o);
    if (r) {
        CHECK(torsio_rec_nchan(r) == 1 && torsio_rec_rate(r) == 5000.0,
              "byte order mark before the header");
        torsio_rec_close(r);
    }
    write_text("semi.csv", "ia;ib;ic\n1;2;3\n4;5;6\n");
    torsio_rec_opts o2 = {.rate = 1000};
    r = open_ok("semi.csv", &o2);
    if (r) {
        float b[9];
        char msg[256];
        long n = torsio_rec_read(r, b, 3, msg, sizeof msg);
        CHECK(n == 2 && b[0] == 1 && b[5] == 6, "semicolon CSV without time, --rate");
        torsio_rec_close(r);
    }
    open_bad("semi.csv", &o, "pass --rate");
    write_text("rag.csv", "t,i1q\n0,1\n0.0002,2\n0.0004\n");
    open_bad("rag.csv", &o, "line 4 has 1 fields, the header has 2");
    write_text("nn.csv", "t,i1q\n0,1\n0.0002,abc\n");
    open_bad("nn.csv", &o, "line 3, column 2 (\"i1q\"): 'abc' is not a number");
    /* Dropped rows (a logger that lost samples): a time stamp whole sample steps after the
     * row before is preceded by that many frames of NaN (gaps), counted; among the first rows
     * too, where the rate comes from the median spacing. Before: "non-uniform time column". */
    f = fopen(path_of("gap.csv"), "w");
    fprintf(f, "time,i1q\n");
    for (long i = 0; i < 3000; i++)
        if (i != 7 && i != 8 && i != 2000)
            fprintf(f, "%.4f,%ld\n", (double)i / 5000.0, i);
    fclose(f);
    {
        char msg[256];
        torsio_recording *rr = torsio_rec_open(path_of("gap.csv"), &o, msg, sizeof msg);
        CHECK(rr != NULL, "gap.csv: %s", msg);
        if (rr) {
            static float b[4000];
            long n = 0, got;
            while ((got = torsio_rec_read(rr, b + n, 700, msg, sizeof msg)) > 0)
                n += got;
            uint64_t runs = 0, d = torsio_rec_dropped(rr, &runs);
            CHECK(got == 0 && n == 3000, "gap.csv: %ld frames (%s)", n, got < 0 ? msg : "");
            CHECK(torsio_rec_rate(rr) == 5000.0, "gap.csv: rate %g", torsio_rec_rate(rr));
            CHECK(d == 3 && runs == 2, "gap.csv: %llu dropped in %llu runs", (unsigned long long)d,
                  (unsigned long long)runs);
            CHECK(isnan(b[7]) && isnan(b[8]) && isnan(b[2000]) && b[6] == 6.0f && b[9] == 9.0f &&
                      b[1999] == 1999.0f && b[2001] == 2001.0f && b[2999] == 2999.0f,
                  "gap.csv: the dropped frames NaN, the others in place");
            CHECK(torsio_rec_is_dropped(rr, 2000) && !torsio_rec_is_dropped(rr, 2001),
                  "gap.csv: frame 2000 dropped, 2001 not");
            torsio_rec_close(rr);
        }
    }
    /* half a step off the grid is jitter, not a dropout; a jump over CSV_GAP_MAX_S refused */
    f = fopen(path_of("jit.csv"), "w");
    fprintf(f, "time,i1q\n");
    for (long i = 0; i < 3000; i++)
        fprintf(f, "%.5f,1\n", ((double)i + (i == 2500 ? 1.5 : 0.0)) / 5000.0);
    fclose(f);
    open_bad("jit.csv", &o, "non-uniform time");
    f = fopen(path_of("jump.csv"), "w");
    fprintf(f, "time,i1q\n");
    for (long i = 0; i < 1200; i++)
        fprintf(f, "%.4f,1\n", (double)i / 5000.0 + (i >= 1100 ? 61.0 : 0.0));
    fclose(f);
    open_bad("jump.csv", &o, "dropped rows is no dropout");
    write_text("dec.csv", "t,i1q\n0,1\n0.0002,2\n0.0001,3\n");
    open_bad("dec.csv", &o, "time not increasing");
    write_text("nohdr.csv", "0,1\n0.0002,2\n");
    open_bad("nohdr.csv", &o, "header line");
    write_text("dup.csv", "t,a,a\n0,1,2\n");
    open_bad("dup.csv", &o, "appears twice");
    write_text("hdronly.csv", "t,i1q\n");
    open_bad("hdronly.csv", &o, "no data rows");
    write_text("empty.csv", "");
    open_bad("empty.csv", &o, "empty CSV");
    /* A time stamp far beyond the others (fuzz_csv, round 18: 1e308 s among milliseconds made
     * the grid index overflow, undefined behaviour) is refused naming the rows. */
    write_text("tjump.csv", "t,i1q\n0,1\n0.001,2\n0.0025,3\n1e308,4\n");
    open_bad("tjump.csv", &o,
             "the time column jumps from 0.0025 s to 1e+308 s between data rows 3 and 4");
    /* --rate against a time column that disagrees. */
    torsio_rec_opts o3 = {.rate = 4000};
    open_bad("t.csv", &o3, "--rate 4000 Hz, but the time column \"t\" says 5000 Hz");
    torsio_rec_opts o4 = {.rate = 5000};
    r = open_ok("t.csv", &o4);
    if (r) {
        CHECK(torsio_rec_rate(r) == 5000.0 && torsio_rec_stated_rate(r) == 0.0,
              "--rate that agrees with the time column");
        torsio_rec_close(r);
    }
}

/* Time columns as loggers name them (round 17): the German Zeit and Zeitstempel, units spelt
 * sec / msec, "Zeit in s". Each was no time column before ("no time column (t or time): pass
 * --rate"). A column of the same words with another tail (temperature, "Zeitraum") is data. */
static void test_time_names(void)
{
    static const struct {
        const char *name;
        double unit; /* [s] per unit, 0: not a time column */
    } cases[] = {{"Zeit", 1.0},          {"Zeit [s]", 1.0},      {"Zeit/ms", 1e-3},
                 {"zeit in s", 1.0},     {"Zeit in ms", 1e-3},   {"Time (sec)", 1.0},
                 {"t_msec", 1e-3},       {"time [usec]", 1e-6},  {"Zeitstempel [ms]", 1e-3},
                 {"timestamp_us", 1e-6}, {"TIME ( ms )", 1e-3},  {"temp_s", 0.0},
                 {"Zeitraum", 0.0},      {"time in hours", 0.0}, {"tsec", 0.0}};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        FILE *f = fopen(path_of("tn.csv"), "w");
        fprintf(f, "%s;Ia [A]\n", cases[k].name);
        for (int i = 0; i < 20; i++)
            fprintf(f, "%.9g;%d\n", (double)i / 5000.0 / (cases[k].unit > 0 ? cases[k].unit : 1.0),
                    i);
        fclose(f);
        torsio_rec_opts o = {.rate = cases[k].unit > 0 ? 0.0 : 5000.0};
        torsio_recording *r = open_ok("tn.csv", &o);
        if (!r)
            continue;
        char msg[256];
        CHECK(torsio_rec_nchan(r) == (cases[k].unit > 0 ? 1 : 2) && torsio_rec_rate(r) == 5000.0,
              "\"%s\": %d channels at %g Hz", cases[k].name, torsio_rec_nchan(r),
              torsio_rec_rate(r));
        CHECK(torsio_rec_find(r, "Ia [A]", msg, sizeof msg) == (cases[k].unit > 0 ? 0 : 1),
              "\"%s\": the current by its unit-suffixed name: %s", cases[k].name, msg);
        torsio_rec_close(r);
    }
    write_text("tn.csv", "Zeit;Ia\n0;1\n");
    torsio_rec_opts o = {0};
    open_bad("tn.csv", &o, "one row cannot give the sample rate");
    write_text("tn.csv", "Zeitraum;Ia\n0;1\n");
    open_bad("tn.csv", &o, "no time column (t, time or Zeit");
    /* stamps in ms under a name that says seconds, with --rate: both rates and the unit named */
    FILE *f = fopen(path_of("tn.csv"), "w");
    fprintf(f, "t,ia\n");
    for (int i = 0; i < 50; i++)
        fprintf(f, "%.6g,%d\n", (double)i * 0.2, i);
    fclose(f);
    torsio_rec_opts oms = {.rate = 5000};
    open_bad("tn.csv", &oms, "says 5 Hz (its first 50 rows) (time stamps in ms");
}

/* Read a whole CSV; the frames of channel c into out (cap frames), their count or -1. */
static long read_chan(torsio_recording *r, int c, float *out, long cap, char *msg, size_t len)
{
    int nch = torsio_rec_nchan(r);
    float b[512 * 4];
    long total = 0, n;
    while ((n = torsio_rec_read(r, b, 512, msg, len)) > 0)
        for (long i = 0; i < n; i++, total++)
            if (total < cap)
                out[total] = b[i * nch + c];
    return n < 0 ? -1 : total;
}

/* A uniform draw in [-1, 1) from a linear congruential generator (reproducible anywhere). */
static double lcg_u(uint32_t *seed)
{
    *seed = *seed * 1664525u + 1013904223u;
    return (double)(*seed >> 8) / 16777216.0 * 2.0 - 1.0;
}

/* What loggers write (round 16): time stamps that jitter about a uniform clock, a status column
 * of text beside the currents, a decimal comma with ';' or tab between the fields. Each was
 * refused before ("non-uniform time column" after a few thousand rows of 5 % jitter, "'RUN' is
 * not a number", "a decimal comma?"). */
static void test_logger_csv(void)
{
    torsio_rec_opts o = {0};
    static float x[60000];
    char msg[512];
    uint32_t seed = 16501;
    /* jitter: +-0.05 and +-0.2 of a step at 5 kHz (20 000 rows), +-0.05 at 4999.7 Hz (60 000):
     * every row in place, the rate whole Hz where it is (else within 0.05 Hz: three standard errors of the slope over the first 1000 rows), nothing dropped */
    static const struct {
        double rate, jit;
        long rows;
    } jc[] = {{5000.0, 0.05, 20000}, {5000.0, 0.2, 20000}, {4999.7, 0.05, 60000}};
    for (int j = 0; j < 3; j++) {
        FILE *f = fopen(path_of("jitter.csv"), "w");
        fprintf(f, "t,i1a\n");
        for (long i = 0; i < jc[j].rows; i++) {
            fprintf(f, "%.9f,%ld\n", 7.0 + ((double)i + jc[j].jit * lcg_u(&seed)) / jc[j].rate,
                    i % 1000);
        }
        fclose(f);
        torsio_recording *r = torsio_rec_open(path_of("jitter.csv"), &o, msg, sizeof msg);
        CHECK(r != NULL, "jitter %g of a step at %g Hz: %s", jc[j].jit, jc[j].rate, r ? "" : msg);
        if (!r)
            continue;
        long n = read_chan(r, 0, x, 60000, msg, sizeof msg);
        CHECK(n == jc[j].rows, "jitter %g at %g Hz: %ld of %ld rows (%s)", jc[j].jit, jc[j].rate, n,
              jc[j].rows, n < 0 ? msg : "");
        int inplace = n == jc[j].rows;
        for (long i = 0; inplace && i < n; i++)
            inplace = x[i] == (float)(i % 1000);
        CHECK(inplace && torsio_rec_dropped(r, NULL) == 0, "jitter %g at %g Hz: rows in place",
              jc[j].jit, jc[j].rate);
        double rate = torsio_rec_rate(r);
        CHECK(jc[j].rate == 5000.0 ? rate == 5000.0 : fabs(rate - jc[j].rate) < 0.05,
              "jitter %g at %g Hz: rate %.6f", jc[j].jit, jc[j].rate, rate);
        torsio_rec_close(r);
    }
    /* jitter of 0.4 of a step is refused, the message saying how much the rows scatter */
    FILE *f = fopen(path_of("jitter4.csv"), "w");
    fprintf(f, "t,i1a\n");
    for (long i = 0; i < 3000; i++) {
        fprintf(f, "%.9f,1\n", ((double)i + 0.4 * lcg_u(&seed)) / 5000.0);
    }
    fclose(f);
    open_bad("jitter4.csv", &o, "sample steps rms about it");
    /* time stamps with fewer digits than the step needs */
    write_text("t3.csv", "t,i1a\n0.000,1\n0.000,2\n0.001,3\n");
    open_bad("t3.csv", &o, "the time stamps repeat");

    /* a status column of text: read as NaN, refused as a channel by name and by index */
    f = fopen(path_of("status.csv"), "w");
    fprintf(f, "time_ms,U_dc,i1a,status,i1b\n");
    for (long i = 0; i < 1500; i++)
        fprintf(f, "%.1f,1500.5,%ld,%s,%ld\n", 0.2 * (double)i, i, i % 7 ? "RUN" : "\"SLIP, 1\"",
                -i);
    fclose(f);
    torsio_recording *r = open_ok("status.csv", &o);
    if (r) {
        CHECK(torsio_rec_find(r, "i1b", msg, sizeof msg) == 3, "status.csv: i1b is channel 3");
        CHECK(torsio_rec_find(r, "status", msg, sizeof msg) == -1 &&
                  strstr(msg, "holds text, not numbers ('SLIP, 1'") != NULL,
              "status.csv: the status column refused by name: %s", msg);
        CHECK(torsio_rec_find(r, "2", msg, sizeof msg) == -1 && strstr(msg, "holds text"),
              "status.csv: and by index: %s", msg);
        CHECK(torsio_rec_chan_text(r, 2) && !torsio_rec_chan_text(r, 1) &&
                  !torsio_rec_chan_text(r, 3),
              "status.csv: only channel 2 is text");
        long n = read_chan(r, 3, x, 60000, msg, sizeof msg);
        CHECK(n == 1500 && x[1499] == -1499.0f && torsio_rec_rate(r) == 5000.0,
              "status.csv: %ld frames, i1b read (%s)", n, n < 0 ? msg : "");
        torsio_rec_close(r);
    }
    /* a number in a column of numbers is still one: text further down is an error */
    write_text("status2.csv", "t,i1a\n0,1\n0.0002,RUN\n");
    open_bad("status2.csv", &o, "line 3, column 2 (\"i1a\"): 'RUN' is not a number");

    /* a decimal comma with ';' and with tab between the fields; one convention a file */
    static const char *const dc[] = {
        "t;i1a;i1b\n0;1,5;-2\n0,0002;2,25;-3,5\n0,0004;1e3;4\n",
        "t\ti1a\ti1b\n0\t1,5\t-2\n0,0002\t2,25\t-3,5\n0,0004\t1e3\t4\n"};
    for (int k = 0; k < 2; k++) {
        write_text("dcomma.csv", dc[k]);
        r = open_ok("dcomma.csv", &o);
        if (!r)
            continue;
        float b[6];
        long n = torsio_rec_read(r, b, 3, msg, sizeof msg);
        CHECK(n == 3 && b[0] == 1.5f && b[2] == 2.25f && b[3] == -3.5f && b[4] == 1000.0f &&
                  torsio_rec_rate(r) == 5000.0,
              "decimal comma (%s): %ld frames %g %g %g", k ? "tab" : "';'", n, b[0], b[2], b[3]);
        torsio_rec_close(r);
    }
    write_text("dmix.csv", "t;i1a\n0;1,5\n0,0002;2.5\n");
    open_bad("dmix.csv", &o, "'2.5' has a decimal point, the numbers before a decimal comma");
    write_text("dmix2.csv", "t;i1a\n0.0;1.5\n0.0002;2,5\n");
    open_bad("dmix2.csv", &o, "'2,5' has a decimal comma, the numbers before a decimal point");
    /* with ',' between the fields a comma is never a decimal one */
    write_text("dcomma3.csv", "t,i1a\n0,1\n0.0002,\"2,5\"\n");
    open_bad("dcomma3.csv", &o, "'2,5' is not a number");
}

static void test_raw(void)
{
    FILE *f = fopen(path_of("x.f32"), "wb");
    for (long i = 0; i < 1000; i++)
        for (int c = 0; c < 2; c++) {
            float v = sig(i, c);
            unsigned char b[4];
            uint32_t u;
            memcpy(&u, &v, 4);
            for (int k = 0; k < 4; k++)
                b[k] = (unsigned char)(u >> (8 * k)); /* little endian */
            fwrite(b, 1, 4, f);
        }
    fclose(f);
    torsio_rec_opts o = {.rate = 5000, .raw_channels = 2, .scale = 3};
    torsio_recording *r = open_ok("x.f32", &o);
    if (r) {
        double sc[2] = {3, 3};
        read_all(r, 100, 1000, sc, 1e-5, "raw float32");
        torsio_rec_close(r);
    }
    torsio_rec_opts o1 = {.rate = 5000, .raw_channels = 3};
    open_bad("x.f32", &o1, "not a whole frame"); /* 2000 floats are not frames of 3 */
    torsio_rec_opts o0 = {.raw_channels = 2};
    open_bad("x.f32", &o0, "--rate");
}

/* A torsio trace of more than 8 channels: the main FLAC file and the extra files its sidecar
 * lists ("extra_files"), read as one recording (channels of the extra files after the main
 * file's), whatever the block size (pieces of 4096 frames inside); a missing extra file, one
 * with other channels or other frames is refused naming it. */
static void write_audio_off(const char *name, int nch, int c0, long frames)
{
    write_audio_at(name, SF_FORMAT_FLAC | SF_FORMAT_PCM_24, nch, c0, frames, 5000);
}

static void test_extra_files(void)
{
    write_audio_off("big.flac", 3, 0, 10000);
    write_audio_off("big.aux1.flac", 2, 3, 10000);
    const char *side = "{\"format\":\"torsio-trace\",\"sample_rate\":5000,\"channels\":["
                       "{\"name\":\"i1q\",\"scale\":2048},{\"name\":\"i1d\",\"scale\":1024},"
                       "{\"name\":\"f1\",\"scale\":128}],\"extra_files\":[{\"file\":"
                       "\"big.aux1.flac\",\"channels\":[{\"name\":\"i1a\",\"scale\":2048},"
                       "{\"name\":\"i1b\",\"scale\":-512}]}]}";
    write_text("big.flac.json", side);
    torsio_rec_opts o = {0};
    double sc[5] = {2048, 1024, 128, 2048, -512};
    const size_t blocks[3] = {1000, 4097, 7};
    for (int b = 0; b < 3; b++) {
        torsio_recording *r = open_ok("big.flac", &o);
        if (!r)
            return;
        char msg[512];
        CHECK(torsio_rec_nchan(r) == 5, "5 channels with the extra file, got %d",
              torsio_rec_nchan(r));
        CHECK(torsio_rec_find(r, "i1b", msg, sizeof msg) == 4, "i1b of the extra file: %s", msg);
        CHECK(torsio_rec_frames(r) == 10000, "frames");
        read_all(r, blocks[b], 10000, sc, 3 * 2048.0 / 8388608.0, "main + extra file");
        torsio_rec_close(r);
    }
    /* missing, other channels, other frames */
    write_text("big.flac.json", "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"a\"},"
                                "{\"name\":\"b\"},{\"name\":\"c\"}],\"extra_files\":[{\"file\":"
                                "\"gone.flac\",\"channels\":[{\"name\":\"d\"}]}]}");
    open_bad("big.flac", &o, "gone.flac");
    write_text("big.flac.json", "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"a\"},"
                                "{\"name\":\"b\"},{\"name\":\"c\"}],\"extra_files\":[{\"file\":"
                                "\"big.aux1.flac\",\"channels\":[{\"name\":\"d\"}]}]}");
    open_bad("big.flac", &o, "big.aux1.flac: 2 channels");
    write_audio_off("short.aux1.flac", 2, 3, 9000);
    write_text("big.flac.json", "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"a\"},"
                                "{\"name\":\"b\"},{\"name\":\"c\"}],\"extra_files\":[{\"file\":"
                                "\"short.aux1.flac\",\"channels\":[{\"name\":\"d\"},{\"name\":"
                                "\"e\"}]}]}");
    open_bad("big.flac", &o, "9000 frames");
    write_text("big.flac.json", "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"a\"},"
                                "{\"name\":\"b\"},{\"name\":\"c\"}],\"extra_files\":[{\"file\":"
                                "\"../big.aux1.flac\",\"channels\":[{\"name\":\"d\"}]}]}");
    open_bad("big.flac", &o, "a name in the same folder");
}

static void test_bad_audio(void)
{
    torsio_rec_opts o = {0};
    open_bad("nothere.wav", &o, "No such file");
    open_bad("run.d", &o, "is a directory");
    write_text("text.wav", "this is not audio\n");
    open_bad("text.wav", &o, "not a readable audio file");
    write_audio("zero.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT, 1, 0, 5000);
    open_bad("zero.wav", &o, "no samples");
    /* Cut a WAV in its data chunk. */
    write_audio("full.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT, 2, 10000, 5000);
    FILE *in = fopen(path_of("full.wav"), "rb"), *out = fopen(path_of("cut.wav"), "wb");
    char b[50000];
    size_t n = fread(b, 1, sizeof b, in);
    fwrite(b, 1, n, out);
    fclose(in);
    fclose(out);
    open_bad("cut.wav", &o, "truncated");
    write_audio("full.flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_24, 2, 20000, 5000);
    in = fopen(path_of("full.flac"), "rb");
    out = fopen(path_of("cut.flac"), "wb");
    n = fread(b, 1, sizeof b, in);
    n /= 2;
    fwrite(b, 1, n, out);
    fclose(in);
    fclose(out);
    open_bad("cut.flac", &o, "cut.flac");
    /* Sidecar problems. */
    write_audio("sc.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT, 2, 100, 5000);
    write_text("sc.json", "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"i1q\"}]}");
    open_bad("sc.wav", &o, "lists 1 channels, the audio file has 2");
    write_text("sc.json", "{\"format\":\"torsio-trace\",\"sample_rate\":4000,\"channels\":"
                          "[{\"name\":\"a\"},{\"name\":\"b\"}]}");
    open_bad("sc.wav", &o, "4000 Hz, but the audio file says 5000 Hz");
    write_text("sc.json", "{\"format\":\"torsio-trace\",\"channels\":"
                          "[{\"name\":\"a\",\"scale\":\"x\"},{\"name\":\"b\"}]}");
    open_bad("sc.wav", &o, "\"scale\" is not a number");
    write_text("sc.json", "{\"format\":\"other\",\"channels\":[]}");
    open_bad("sc.wav", &o, "torsio-trace");
    write_text("sc.json", "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"a\"},{}]}");
    open_bad("sc.wav", &o, "channels[1] has no \"name\"");
}

int main(void)
{
    const char *base = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/torsio-rec-XXXXXX", base && *base ? base : "/tmp");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    test_wav_sidecar();
    test_flac_naming();
    test_no_sidecar();
    test_csv();
    test_logger_csv();
    test_time_names();
    test_raw();
    test_bad_audio();
    test_extra_files();
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return check_report();
}
