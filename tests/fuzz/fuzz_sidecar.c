/* Fuzz target: the trace sidecar JSON next to an audio file. The bytes are the sidecar (named as
 * torsio_trace_sidecar_path names it) of a valid 32-bit float WAV "tr<N>.wav" (501 frames at
 * 5 kHz, as `torsio sim --duration 0.1` writes) with as many channels N as the sidecar has "unit"
 * keys (1..40, so that a sidecar of the seed corpus matches its audio). Both readers of sidecars
 * run on it: the recording reader of `torsio detect` (rec_check.h says what is checked) and
 * torsio_trace_read of the plots (a failure has a code and a message and no trace; a trace has a
 * positive finite rate, its channels each with data and a NUL-terminated name). */
#include <math.h>
#include <sndfile.h>

#include "rec_check.h"
#include "torsio/trace.h"

#define WAV_FRAMES 501
#define MAX_WAV_CH 40

static int count_units(const uint8_t *data, size_t size)
{
    static const char key[] = "\"unit\"";
    int n = 0;
    for (size_t i = 0; i + sizeof key - 1 <= size; i++)
        if (memcmp(data + i, key, sizeof key - 1) == 0)
            n++;
    return n < 1 ? 1 : n > MAX_WAV_CH ? MAX_WAV_CH : n;
}

/* tr<nch>.wav, written on first use: channel c holds a sine of frequency 10 (c + 1) Hz. */
static void make_wav(int nch, char *path, size_t len)
{
    static unsigned char made[MAX_WAV_CH + 1];
    snprintf(path, len, "%s/tr%d.wav", fuzz_dir(), nch);
    if (made[nch])
        return;
    SF_INFO info = {0};
    info.samplerate = 5000;
    info.channels = nch;
    info.format = SF_FORMAT_WAV | SF_FORMAT_FLOAT;
    SNDFILE *sf = sf_open(path, SFM_WRITE, &info);
    FUZZ_REQUIRE(sf != NULL, "cannot write %s: %s", path, sf_strerror(NULL));
    float *buf = malloc(sizeof(float) * WAV_FRAMES * (size_t)nch);
    FUZZ_REQUIRE(buf != NULL, "out of memory");
    for (int k = 0; k < WAV_FRAMES; k++)
        for (int c = 0; c < nch; c++)
            buf[k * nch + c] = (float)(0.5 * sin(2.0 * M_PI * 10.0 * (c + 1) * k / 5000.0));
    FUZZ_REQUIRE(sf_writef_float(sf, buf, WAV_FRAMES) == WAV_FRAMES, "short write");
    free(buf);
    FUZZ_REQUIRE(sf_close(sf) == 0, "close %s", path);
    made[nch] = 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    int nch = count_units(data, size);
    char wav[600], side[700], name[700];
    make_wav(nch, wav, sizeof wav);
    /* The sidecar's name as the trace library derives it from the audio file's. */
    FUZZ_REQUIRE(torsio_trace_sidecar_path(wav, side, sizeof side) == 0, "sidecar path of %s", wav);
    snprintf(name, sizeof name, "%s", side + strlen(fuzz_dir()) + 1);
    fuzz_write_file(name, data, size, side, sizeof side);

    torsio_rec_opts o = {0};
    fuzz_rec_check(wav, &o);

    torsio_trace *t = NULL;
    char msg[512] = "";
    int rc = torsio_trace_read(wav, &t, msg, sizeof msg);
    if (rc != 0) {
        FUZZ_REQUIRE(t == NULL, "code %d with a trace", rc);
        FUZZ_REQUIRE(msg[0] != '\0', "code %d without a message", rc);
    } else {
        FUZZ_REQUIRE(t != NULL, "success without a trace");
        FUZZ_REQUIRE(isfinite(t->fs) && t->fs > 0.0, "rate %g", t->fs);
        FUZZ_REQUIRE(t->frames >= 0 && t->n_channels >= 1, "%lld frames, %d channels",
                     (long long)t->frames, t->n_channels);
        FUZZ_REQUIRE(t->n_labels >= 0 && (t->n_labels == 0 || t->labels), "%d labels", t->n_labels);
        for (int c = 0; c < t->n_channels; c++) {
            FUZZ_REQUIRE(memchr(t->names[c], '\0', sizeof t->names[c]) != NULL, "name %d", c);
            FUZZ_REQUIRE(t->frames == 0 || t->data[c] != NULL, "channel %d has no data", c);
        }
        if (t->n_channels >= 1)
            FUZZ_REQUIRE(torsio_trace_channel(t, t->names[0]) != NULL, "channel by name");
    }
    torsio_trace_free(t);
    return 0;
}
