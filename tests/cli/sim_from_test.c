/* `torsio sim --from TRACE.json` takes a trace's sidecar as the scenario (and drive) and
 * reproduces the trace byte for byte: every audio part and the sidecar, for FLAC (with aux parts)
 * and WAV, for a non-default scenario and drive; and the output checks run before simulating. */
#include "check.h"
#include "run_cmd.h"

#include <sys/stat.h>

int main(void)
{
    if (rc_setup("simfrom") != 0)
        return 1;
    char p[4200];
    snprintf(p, sizeof p, "%s/a", rc_dir);
    mkdir(p, 0777);
    snprintf(p, sizeof p, "%s/b", rc_dir);
    mkdir(p, 0777);
    CHECK(rc_run("modes worn --print-drive") == 0, "print drive");
    {
        snprintf(p, sizeof p, "%s/a/worn.json", rc_dir);
        FILE *f = fopen(p, "w");
        fputs(rc_out, f);
        fclose(f);
    }
    int rc = rc_run("sim --duration 1.5 --level 0.3 --seed 11 --fast-antislip --drive a/worn.json "
                    "-o a/x.flac");
    CHECK(rc == 0, "sim: %s", rc_err);
    rc = rc_run("sim --from a/x.flac.json -o b/x.flac");
    CHECK(rc == 0, "sim --from: %s", rc_err);
    static const char *const parts[] = {"x.flac", "x.flac.json", "x.aux1.flac", "x.aux2.flac",
                                        "x.aux3.flac"};
    for (size_t k = 0; k < sizeof parts / sizeof parts[0]; k++) {
        char a[64], b[64];
        snprintf(a, sizeof a, "a/%s", parts[k]);
        snprintf(b, sizeof b, "b/%s", parts[k]);
        CHECK(rc_same_file(a, b), "%s differs from %s", b, a);
    }
    /* A WAV trace with a channel selection. */
    rc = rc_run("sim --duration 0.8 --seed 5 --channels i1q,i1d,M_S -o a/y.wav");
    CHECK(rc == 0, "sim wav: %s", rc_err);
    rc = rc_run("sim --from=a/y.wav.json -o b/y.wav");
    CHECK(rc == 0 && rc_same_file("a/y.wav", "b/y.wav") &&
              rc_same_file("a/y.wav.json", "b/y.wav.json"),
          "WAV --from: %s", rc_err);
    /* Options still override the sidecar: another seed gives another trace. */
    rc = rc_run("sim --from a/y.wav.json --seed 6 -o b/z.wav");
    CHECK(rc == 0 && !rc_same_file("a/y.wav", "b/z.wav"), "--seed after --from ignored");
    /* The sidecar of the output may not be the --from input. */
    rc = rc_run("sim --from a/y.wav.json -o a/y.wav");
    CHECK(rc == 1 && strstr(rc_err, "a/y.wav.json would be overwritten"), "from = out: %s", rc_err);
    /* Output checked before simulating: an hour of simulation would time the test out. */
    rc = rc_run("sim --duration 3600 -o nodir/long.flac");
    CHECK(rc == 1 && strstr(rc_err, "cannot write into folder nodir"), "late check: %s", rc_err);
    rc_cleanup();
    return check_report();
}
