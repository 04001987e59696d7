/* `torsio sim --from TRACE.json` takes a trace's sidecar as the scenario (and drive) and
 * reproduces the trace byte for byte: every audio part and the sidecar, for FLAC (with aux parts)
 * and WAV, for a non-default scenario and drive; and the output checks run before simulating. */
#include "check.h"
#include "cli_common.h"

#include <sys/stat.h>

int main(void)
{
    if (cli_mkdir("simfrom") != 0)
        return 1;
    mkdir(test_path("a"), 0777);
    mkdir(test_path("b"), 0777);
    CHECK(cli_exec(NULL, "modes worn --print-drive") == 0, "print drive");
    {
        FILE *f = fopen(test_path("a/worn.json"), "w");
        fputs(cli_out, f);
        fclose(f);
    }
    int rc = cli_exec(
        NULL, "sim --duration 1.5 --level 0.3 --seed 11 --fast-antislip --drive a/worn.json "
              "-o a/x.flac");
    CHECK(rc == 0, "sim: %s", cli_errtxt);
    rc = cli_exec(NULL, "sim --from a/x.flac.json -o b/x.flac");
    CHECK(rc == 0, "sim --from: %s", cli_errtxt);
    static const char *const parts[] = {"x.flac", "x.flac.json", "x.aux1.flac", "x.aux2.flac",
                                        "x.aux3.flac"};
    for (size_t k = 0; k < sizeof parts / sizeof parts[0]; k++) {
        char a[64], b[64];
        snprintf(a, sizeof a, "a/%s", parts[k]);
        snprintf(b, sizeof b, "b/%s", parts[k]);
        CHECK(cli_same_file(a, b), "%s differs from %s", b, a);
    }
    /* A WAV trace with a channel selection. */
    rc = cli_exec(NULL, "sim --duration 0.8 --seed 5 --channels i1q,i1d,M_S -o a/y.wav");
    CHECK(rc == 0, "sim wav: %s", cli_errtxt);
    rc = cli_exec(NULL, "sim --from=a/y.wav.json -o b/y.wav");
    CHECK(rc == 0 && cli_same_file("a/y.wav", "b/y.wav") &&
              cli_same_file("a/y.wav.json", "b/y.wav.json"),
          "WAV --from: %s", cli_errtxt);
    /* Options still override the sidecar: another seed gives another trace. */
    rc = cli_exec(NULL, "sim --from a/y.wav.json --seed 6 -o b/z.wav");
    CHECK(rc == 0 && !cli_same_file("a/y.wav", "b/z.wav"), "--seed after --from ignored");
    /* The sidecar of the output may not be the --from input. */
    rc = cli_exec(NULL, "sim --from a/y.wav.json -o a/y.wav");
    CHECK(rc == 1 && strstr(cli_errtxt, "a/y.wav.json would be overwritten"), "from = out: %s",
          cli_errtxt);
    /* Output checked before simulating: an hour of simulation would time the test out. */
    rc = cli_exec(NULL, "sim --duration 3600 -o nodir/long.flac");
    CHECK(rc == 1 && strstr(cli_errtxt, "cannot write into folder nodir"), "late check: %s",
          cli_errtxt);
    cli_rmdir();
    return check_report();
}
