/* Fuzz target: raw little-endian float32 recordings (torsio/recording.h). The first byte gives the
 * interleaved channels (1 + byte % 4) and whether --scale is 1 or 1e30 (any float, NaN and
 * infinities included, comes through as it is); the rest is the file, opened at --rate 5000 and
 * read to the end (rec_check.h says what is checked). */
#include "rec_check.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_bytes b = {data, size};
    uint8_t sel = fuzz_u8(&b);
    char path[600];
    fuzz_write_file("rec.f32", b.p, b.n, path, sizeof path);
    torsio_rec_opts o = {0};
    o.rate = 5000.0;
    o.raw_channels = 1 + sel % 4;
    o.scale = (sel & 0x80) ? 1e30 : 0.0;
    fuzz_rec_check(path, &o);
    return 0;
}
