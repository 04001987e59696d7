/* Fuzz target: audio recordings through libsndfile (torsio/recording.h): the bytes are the file (WAV,
 * FLAC, AIFF, ... as libsndfile recognises the header), opened without a sidecar, once with the
 * file's rate and once with --rate 5000 --scale 2048, and read to the end (rec_check.h says what
 * is checked). */
#include "rec_check.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[600];
    fuzz_write_file("rec.wav", data, size, path, sizeof path);
    torsio_rec_opts o = {0};
    o.no_sidecar = 1;
    fuzz_rec_check(path, &o);
    o.rate = 5000.0;
    o.scale = 2048.0;
    fuzz_rec_check(path, &o);
    return 0;
}
