/* The streaming trace writer: FLAC with more than 8 channels (aux files) and float WAV read back
 * in physical units within the format's resolution (FLAC: scale / 2^23; WAV: exact), written in
 * random blocks byte-identical to one call, clipped samples counted, the extensible WAV header,
 * the sidecar's version and commit, and the channel description embedded in every audio file
 * (read without the sidecar); planar blocks (torsio_trace_writer_write_planar, with its
 * vectorised conversion for power-of-two scales) give the bytes and clip counts of interleaved
 * ones, with clipped, NaN, infinite, subnormal and half-step samples among them; libFLAC's own
 * decoder reads the files without an error (every frame's CRC), finds the STREAMINFO MD5 unset
 * (0: "not computed"; torsio does not compute it) and the samples libsndfile reads; the main
 * file's compression level (torsio_trace_set_flac_level) changes its bytes, not its samples. */
#include "torsio/recording.h"
#include "trace_test.h"

#include <FLAC/stream_decoder.h>
#include <sndfile.h>

#define NCH    11
#define FRAMES 20000

/* A writer of NCH channels at 5 kHz into the scratch folder; NULL (a failed check) if it cannot
 * be opened. */
static torsio_trace_writer *open_writer(const char *name, const torsio_trace_chan *ch)
{
    char msg[512];
    int err;
    torsio_trace_writer *w =
        torsio_trace_writer_open(test_path(name), 5000, NCH, ch, &err, msg, sizeof msg);
    CHECK(w != NULL, "open %s: %s", name, msg);
    return w;
}

static int write_stream(const char *name, int random_blocks, const double *scale)
{
    torsio_trace_chan ch[NCH];
    char names[NCH][16];
    for (int c = 0; c < NCH; c++) {
        snprintf(names[c], sizeof names[c], "ch%d", c);
        ch[c] = (torsio_trace_chan){names[c], c % 2 ? "rad/s" : "A", scale ? scale[c] : 512.0};
    }
    char msg[512];
    torsio_trace_writer *w = open_writer(name, ch);
    if (!w)
        return -1;
    static float buf[FRAMES * NCH];
    for (int64_t k = 0; k < FRAMES; k++)
        for (int c = 0; c < NCH; c++)
            buf[k * NCH + c] = tt_sample(c, k);
    unsigned seed = 7;
    for (int64_t k0 = 0; k0 < FRAMES;) {
        int64_t n = FRAMES;
        if (random_blocks) {
            seed = seed * 1103515245u + 12345u;
            n = 1 + (int64_t)((seed >> 8) % 3000);
        }
        if (n > FRAMES - k0)
            n = FRAMES - k0;
        if (torsio_trace_writer_write(w, buf + k0 * NCH, n, msg, sizeof msg) != 0) {
            CHECK(0, "write: %s", msg);
            torsio_trace_writer_abort(w);
            return -1;
        }
        k0 += n;
    }
    int rc = torsio_trace_writer_commit(w, "{\"labels\":[]}", msg, sizeof msg);
    CHECK(rc == 0, "commit %s: %s", name, msg);
    return rc;
}

/* name written from awkward samples, interleaved or planar in random blocks; the clip counts
 * into clipped[] */
static int write_awkward(const char *name, int planar, int64_t *clipped, int64_t *expect)
{
    /* power-of-two scales but channel 9 (300: the division path) */
    torsio_trace_chan ch[NCH];
    char names[NCH][16];
    for (int c = 0; c < NCH; c++) {
        snprintf(names[c], sizeof names[c], "ch%d", c);
        ch[c] = (torsio_trace_chan){names[c], "A", c == 9 ? 300.0 : 512.0};
    }
    static float buf[FRAMES * NCH], pl[NCH][FRAMES];
    for (int c = 0; c < NCH; c++)
        expect[c] = 0;
    for (int64_t k = 0; k < FRAMES; k++)
        for (int c = 0; c < NCH; c++) {
            float x = tt_sample(c, k);
            if (k % 997 == 3)
                x = NAN;
            else if (k % 1009 == 5)
                x = c % 2 ? -1e30f : 1e30f;
            else if (k % 1013 == 7)
                x = c % 2 ? -INFINITY : INFINITY;
            else if (k % 1019 == 11)
                x = 1e-42f; /* subnormal */
            else if (k % 1021 == 13)
                x = (float)((512.0 / 8388608.0) * (0.5 + (double)(k % 5))); /* half steps */
            else if (k % 1031 == 17)
                x = 512.0f * (c % 2 ? -1.0f : 1.0f); /* exactly full scale: clips */
            buf[k * NCH + c] = pl[c][k] = x;
            double r = (double)x / ch[c].scale;
            expect[c] += !(fabs(r) <= 8388607.0 / 8388608.0);
        }
    char msg[512];
    torsio_trace_writer *w = open_writer(name, ch);
    if (!w)
        return -1;
    unsigned seed = 11;
    for (int64_t k0 = 0; k0 < FRAMES;) {
        seed = seed * 1103515245u + 12345u;
        int64_t n = 1 + (int64_t)((seed >> 8) % 5000);
        if (n > FRAMES - k0)
            n = FRAMES - k0;
        const float *chp[NCH];
        for (int c = 0; c < NCH; c++)
            chp[c] = pl[c] + k0;
        int rc = planar ? torsio_trace_writer_write_planar(w, chp, n, msg, sizeof msg)
                        : torsio_trace_writer_write(w, buf + k0 * NCH, n, msg, sizeof msg);
        if (rc != 0) {
            CHECK(0, "write %s: %s", name, msg);
            torsio_trace_writer_abort(w);
            return -1;
        }
        k0 += n;
    }
    for (int c = 0; c < NCH; c++)
        clipped[c] = torsio_trace_writer_clipped(w, c);
    int rc = torsio_trace_writer_commit(w, NULL, msg, sizeof msg);
    CHECK(rc == 0, "commit %s: %s", name, msg);
    return rc;
}

/* libFLAC's decoder over a file: samples (channel-major, up to cap per channel), errors. */
typedef struct fdec {
    int32_t *x; /* [ch][cap] */
    int64_t cap, n;
    unsigned ch;
    int errors, md5_set;
} fdec;

static FLAC__StreamDecoderWriteStatus fd_write(const FLAC__StreamDecoder *d, const FLAC__Frame *f,
                                               const FLAC__int32 *const buf[], void *ud)
{
    (void)d;
    fdec *o = ud;
    o->ch = f->header.channels;
    for (unsigned c = 0; c < f->header.channels && c < 8; c++)
        for (unsigned k = 0; k < f->header.blocksize; k++)
            if (o->n + k < o->cap)
                o->x[c * o->cap + o->n + k] = buf[c][k];
    o->n += f->header.blocksize;
    return FLAC__STREAM_DECODER_WRITE_STATUS_CONTINUE;
}

static void fd_meta(const FLAC__StreamDecoder *d, const FLAC__StreamMetadata *m, void *ud)
{
    (void)d;
    fdec *o = ud;
    if (m->type == FLAC__METADATA_TYPE_STREAMINFO)
        for (int k = 0; k < 16; k++)
            o->md5_set |= m->data.stream_info.md5sum[k] != 0;
}

static void fd_error(const FLAC__StreamDecoder *d, FLAC__StreamDecoderErrorStatus st, void *ud)
{
    (void)d;
    (void)st;
    ((fdec *)ud)->errors++;
}

static int flac_decode(const char *name, fdec *o)
{
    FLAC__StreamDecoder *d = FLAC__stream_decoder_new();
    int ok = d != NULL;
    if (ok) {
        FLAC__stream_decoder_set_md5_checking(d, true);
        ok = FLAC__stream_decoder_init_file(d, test_path(name), fd_write, fd_meta, fd_error, o) ==
                 FLAC__STREAM_DECODER_INIT_STATUS_OK &&
             FLAC__stream_decoder_process_until_end_of_stream(d) && FLAC__stream_decoder_finish(d);
        FLAC__stream_decoder_delete(d);
    }
    return ok ? 0 : -1;
}

static int same_bytes(const char *a, const char *b)
{
    size_t na, nb;
    char *x = tt_read(a, &na), *y = tt_read(b, &nb);
    int same = x && y && na == nb && memcmp(x, y, na) == 0;
    free(x);
    free(y);
    return same;
}

int main(void)
{
    tt_setup("writer");
    char msg[512];
    /* FLAC, 11 channels: main file of 8 and one aux file of 3. */
    CHECK(write_stream("a.flac", 0, NULL) == 0, "a.flac");
    CHECK(write_stream("b.flac", 1, NULL) == 0, "b.flac");
    CHECK(tt_exists("a.flac") && tt_exists("a.aux1.flac") && tt_exists("a.flac.json"),
          "files of a.flac");
    CHECK(same_bytes("a.flac", "b.flac") && same_bytes("a.aux1.flac", "b.aux1.flac"),
          "random blocks give the same audio bytes as one block");
    {
        int64_t ci[NCH], cp[NCH], ex[NCH];
        CHECK(write_awkward("i.flac", 0, ci, ex) == 0 && write_awkward("p.flac", 1, cp, ex) == 0,
              "awkward traces");
        CHECK(same_bytes("i.flac", "p.flac") && same_bytes("i.aux1.flac", "p.aux1.flac"),
              "planar blocks give the bytes of interleaved ones");
        int same = 1;
        for (int c = 0; c < NCH; c++)
            same &= ci[c] == cp[c] && ci[c] == ex[c];
        /* NaN, +-1e30, +-inf and full scale: 81 samples per channel */
        CHECK(same && ex[0] == 81,
              "clip counts: interleaved %lld, planar %lld, expected %lld (ch0)", (long long)ci[0],
              (long long)cp[0], (long long)ex[0]);
    }
    {
        /* libFLAC reads what libsndfile reads (b.flac: 8 channels at scale 512) */
        static int32_t xb[8 * FRAMES], x0[8 * FRAMES];
        fdec db = {xb, FRAMES, 0, 0, 0, 0}, d0 = {x0, FRAMES, 0, 0, 0, 0};
        CHECK(flac_decode("b.flac", &db) == 0 && db.errors == 0 && db.n == FRAMES && db.ch == 8,
              "libFLAC decodes b.flac: %d errors, %lld frames, %u channels", db.errors,
              (long long)db.n, db.ch);
        CHECK(!db.md5_set, "STREAMINFO MD5 unset");
        double worst = 0.0;
        for (int c = 0; c < 8; c++)
            for (int64_t k = 0; k < FRAMES; k++)
                worst =
                    fmax(worst, fabs(xb[c * FRAMES + k] * (512.0 / 8388608.0) - tt_sample(c, k)));
        CHECK(worst <= 512.0 / 8388608.0, "libFLAC's samples off by %.3g A", worst);
        /* level 0 for the main file: other bytes, the same samples */
        CHECK(torsio_trace_set_flac_level(9) == -1 && torsio_trace_set_flac_level(0) == 5,
              "level setter");
        CHECK(write_stream("l0.flac", 1, NULL) == 0, "l0.flac");
        CHECK(torsio_trace_set_flac_level(5) == 0, "level back to 5");
        CHECK(flac_decode("l0.flac", &d0) == 0 && d0.errors == 0 && d0.n == FRAMES, "l0.flac");
        CHECK(memcmp(xb, x0, sizeof xb) == 0 && !same_bytes("b.flac", "l0.flac") &&
                  same_bytes("b.aux1.flac", "l0.aux1.flac"),
              "level 0: main file's bytes differ, samples and aux file equal");
    }
    torsio_trace *t = NULL;
    CHECK(torsio_trace_read(test_path("b.flac"), &t, msg, sizeof msg) == 0, "read: %s", msg);
    if (t) {
        CHECK(t->n_channels == NCH && t->frames == FRAMES, "%d x %lld", t->n_channels,
              (long long)t->frames);
        double worst = 0.0;
        for (int c = 0; c < NCH && c < t->n_channels; c++)
            for (int64_t k = 0; k < FRAMES; k++)
                worst = fmax(worst, fabs(t->data[c][k] - tt_sample(c, k)));
        CHECK(worst <= 512.0 / 8388608.0, "FLAC error %.3g A, resolution %.3g", worst,
              512.0 / 8388608.0);
        CHECK(strcmp(t->units[1], "rad/s") == 0 && strcmp(t->names[10], "ch10") == 0, "names");
    }
    torsio_trace_free(t);
    size_t n;
    char *side = tt_read("a.flac.json", &n);
    CHECK(side && strstr(side, "\"commit\":") && strstr(side, "\"version\":") &&
              strstr(side, "\"labels\":"),
          "sidecar has version, commit and the metadata");
    free(side);

    /* Clipping: channel 3 (peak 130 A) declared with a scale of 100 A. */
    double sc[NCH];
    for (int c = 0; c < NCH; c++)
        sc[c] = 512.0;
    sc[3] = 100.0;
    CHECK(write_stream("clip.flac", 0, sc) == 0, "clip.flac");
    side = tt_read("clip.flac.json", &n);
    CHECK(side != NULL, "clip.flac.json");
    char *p = side ? strstr(side, "\"ch3\"") : NULL;
    p = p ? strstr(p, "\"clipped\":") : NULL;
    long clipped = p ? strtol(p + 11, NULL, 10) : -1;
    long want = 0;
    for (int64_t k = 0; k < FRAMES; k++)
        want += fabs(tt_sample(3, k)) / 100.0 > 8388607.0 / 8388608.0;
    CHECK(clipped == want && want > 0, "ch3 clipped %ld, want %ld", clipped, want);
    free(side);

    /* FLAC needs scales up front. */
    torsio_trace_chan bad[1] = {{"x", "A", 0.0}};
    int err = 0;
    CHECK(!torsio_trace_writer_open(test_path("bad.flac"), 5000, 1, bad, &err, msg, sizeof msg) &&
              err == TORSIO_TRACE_ERR_ARG && strstr(msg, "FLAC needs a scale"),
          "scale 0: %s", msg);
    torsio_trace_chan dup[2] = {{"x", "A", 1.0}, {"x", "A", 1.0}};
    CHECK(!torsio_trace_writer_open(test_path("bad.flac"), 5000, 2, dup, &err, msg, sizeof msg) &&
              strstr(msg, "given twice"),
          "duplicate names: %s", msg);
    CHECK(!torsio_trace_writer_open(test_path("bad.flac"), 0.5, 1, dup, &err, msg, sizeof msg) &&
              strstr(msg, "sample rate"),
          "rate: %s", msg);
    CHECK(!tt_exists("bad.flac") && tt_temporaries() == 0, "nothing left by refused opens");

    /* WAV: physical values exactly, the extensible header, names inside the file. */
    CHECK(write_stream("w.wav", 1, NULL) == 0, "w.wav");
    char *wav = tt_read("w.wav", &n);
    CHECK(wav && n > 40 && (unsigned char)wav[20] == 0xFE && (unsigned char)wav[21] == 0xFF,
          "WAVE_FORMAT_EXTENSIBLE");
    free(wav);
    t = NULL;
    CHECK(torsio_trace_read(test_path("w.wav"), &t, msg, sizeof msg) == 0, "read wav: %s", msg);
    if (t) {
        int exact = 1;
        for (int c = 0; c < t->n_channels; c++)
            for (int64_t k = 0; k < t->frames; k++)
                exact &= t->data[c][k] == tt_sample(c, k);
        CHECK(exact && t->n_channels == NCH, "WAV holds the physical values");
    }
    torsio_trace_free(t);
    SF_INFO info = {0};
    SNDFILE *sf = sf_open(test_path("w.wav"), SFM_READ, &info);
    sf_command(sf, SFC_SET_NORM_FLOAT, NULL, SF_FALSE);
    float fr[NCH];
    sf_seek(sf, 157, SEEK_SET);
    CHECK(sf && sf_readf_float(sf, fr, 1) == 1 && fr[2] == tt_sample(2, 157),
          "any WAV reader sees amperes: %g vs %g", fr[2], tt_sample(2, 157));
    const char *sw = sf ? sf_get_string(sf, SF_STR_SOFTWARE) : NULL;
    CHECK(sw && strncmp(sw, "torsio ", 7) == 0, "software string %s", sw ? sw : "(none)");
    sf_close(sf);

    /* Without the sidecars the embedded description still names the channels and scales. */
    rename(test_path("b.flac.json"), test_path("b.hidden"));
    rename(test_path("w.wav.json"), test_path("w.hidden"));
    const char *files[] = {"b.flac", "w.wav"};
    for (int f = 0; f < 2; f++) {
        torsio_rec_opts o = {0};
        torsio_recording *r = torsio_rec_open(test_path(files[f]), &o, msg, sizeof msg);
        CHECK(r != NULL, "%s: %s", files[f], msg);
        if (!r)
            continue;
        CHECK(strcmp(torsio_rec_chan_name(r, 5), "ch5") == 0 && !torsio_rec_has_sidecar(r),
              "%s: embedded names", files[f]);
        float b[8 * NCH];
        long got = torsio_rec_read(r, b, 4, msg, sizeof msg);
        int nc = torsio_rec_nchan(r);
        CHECK(got == 4 && fabs(b[3 * nc + 2] - tt_sample(2, 3)) <= 512.0 / 8388608.0,
              "%s: embedded scale gives amperes (%g vs %g)", files[f], b[3 * nc + 2],
              tt_sample(2, 3));
        torsio_rec_close(r);
    }
    CHECK(tt_temporaries() == 0, "no temporaries left");
    return check_report();
}
