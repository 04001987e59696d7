/* Fuzz target: CSV recordings (torsio/recording.h). The bytes are the file; it is opened as the program
 * does, with the rate from its time column and with --rate 2000 Hz, and read to the end
 * (rec_check.h says what is checked). */
#include "rec_check.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[600];
    fuzz_write_file("rec.csv", data, size, path, sizeof path);
    torsio_rec_opts o = {0};
    fuzz_rec_check(path, &o);
    o.rate = 2000.0;
    fuzz_rec_check(path, &o);
    return 0;
}
