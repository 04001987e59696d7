/* Shared by the recording fuzz targets: open a file with the recording reader (torsio/recording.h),
 * check what it reports, read it to the end in blocks of varying size, and check the reader's
 * contract on the way: a failure has a message; channels 1..TORSIO_REC_MAX_CHANNELS, each with a
 * name string; a rate that is finite and not negative; no read returns more frames than asked;
 * when the number of frames is known ahead and the read ends without an error, that many came.
 * Header only. */
#ifndef TORSIO_FUZZ_REC_CHECK_H
#define TORSIO_FUZZ_REC_CHECK_H

#include <math.h>

#include "fuzz.h"
#include "torsio/recording.h"

/* More frames than any seed has: a file that claims more is read this far only (a limit of the
 * fuzz target's time per input, not of the reader). */
#define FUZZ_REC_MAX_FRAMES 200000

static inline void fuzz_rec_check(const char *path, const torsio_rec_opts *opts)
{
    char msg[512] = "";
    torsio_recording *r = torsio_rec_open(path, opts, msg, sizeof msg);
    if (!r) {
        FUZZ_REQUIRE(msg[0] != '\0', "open %s failed without a message", path);
        return;
    }
    int nch = torsio_rec_nchan(r);
    FUZZ_REQUIRE(nch >= 1 && nch <= TORSIO_REC_MAX_CHANNELS, "%d channels", nch);
    for (int k = 0; k < nch; k++)
        FUZZ_REQUIRE(torsio_rec_chan_name(r, k) != NULL, "channel %d has no name string", k);
    double rate = torsio_rec_rate(r);
    FUZZ_REQUIRE(isfinite(rate) && rate >= 0.0, "rate %g", rate);
    FUZZ_REQUIRE(isfinite(torsio_rec_t0(r)), "t0 %g", torsio_rec_t0(r));
    FUZZ_REQUIRE(torsio_rec_format(r) != NULL, "format NULL");
    size_t nl = torsio_rec_nlabels(r);
    FUZZ_REQUIRE(nl == 0 || torsio_rec_labels(r) != NULL, "%zu labels, NULL array", nl);
    char fmsg[512] = "";
    int k0 = torsio_rec_find(r, "0", fmsg, sizeof fmsg);
    /* a CSV column of text (its first data cell not a number) is refused by name and index */
    FUZZ_REQUIRE(torsio_rec_chan_text(r, 0) ? k0 == -1 && fmsg[0] != '\0' : k0 == 0,
                 "channel \"0\" of %d: %d (%s)", nch, k0, fmsg);
    fmsg[0] = '\0';
    int kq = torsio_rec_find(r, "i1q", fmsg, sizeof fmsg);
    FUZZ_REQUIRE(kq >= 0 ? kq < nch : fmsg[0] != '\0', "find i1q: %d", kq);

    /* Blocks of 1, 7, 64, 1000 frames in turn: the reader must not depend on them. */
    static const size_t blocks[] = {1, 7, 64, 1000};
    float *buf = malloc(sizeof(float) * 1000 * (size_t)nch);
    FUZZ_REQUIRE(buf != NULL, "out of memory");
    int64_t total = 0;
    long got = 0;
    for (unsigned i = 0; total < FUZZ_REC_MAX_FRAMES; i++) {
        size_t max = blocks[i % 4];
        msg[0] = '\0';
        got = torsio_rec_read(r, buf, max, msg, sizeof msg);
        FUZZ_REQUIRE(got >= -1 && got <= (long)max, "read %ld of at most %zu", got, max);
        if (got <= 0)
            break;
        total += got;
    }
    if (got < 0)
        FUZZ_REQUIRE(msg[0] != '\0', "read failed without a message");
    int64_t frames = torsio_rec_frames(r);
    if (got == 0 && frames >= 0)
        FUZZ_REQUIRE(total == frames, "%lld frames announced, %lld read", (long long)frames,
                     (long long)total);
    free(buf);
    torsio_rec_close(r);
}

#endif
