/* Determinism: the same scenario and seed give byte-identical trace files (FLAC with its
 * auxiliary files, WAV, sidecars); another seed gives different ones. The trace read back equals
 * the result within the 24-bit quantisation of its per-channel scale. */
#include "check.h"
#include "files.h"
#include "sim_common.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static long file_size(const char *p)
{
    FILE *f = fopen(p, "rb");
    if (!f)
        return -1;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fclose(f);
    return n;
}

int main(void)
{
    char dir[] = "/tmp/torsio_sim_det_XXXXXX";
    if (!mkdtemp(dir))
        return 1;
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = 11.0;
    char msg[600], p[4][512];
    const char *ext[2] = {"flac", "wav"};
    torsio_sim_result *r[3];
    for (int run = 0; run < 3; run++) {
        if (run == 2)
            sc.seed = 2;
        r[run] = run_or_die(NULL, &sc);
        char sub[600];
        snprintf(sub, sizeof sub, "%s/run%d", dir, run);
        mkdir(sub, 0777);
        for (int e = 0; e < 2; e++) {
            char path[600];
            snprintf(path, sizeof path, "%s/run%d/trace%s.%s", dir, run, e ? "w" : "", ext[e]);
            int rc = torsio_sim_write(r[run], path, msg, sizeof msg);
            CHECK(rc == 0, "write %s: %s", path, msg);
        }
    }
    /* Same names in per-run directories: the sidecar names its auxiliary files. */
    const char *files[] = {"run%d/trace.flac",      "run%d/trace.aux1.flac",
                           "run%d/trace.aux2.flac", "run%d/trace.aux3.flac",
                           "run%d/trace.flac.json", "run%d/tracew.wav",
                           "run%d/tracew.wav.json"};
    for (size_t f = 0; f < sizeof files / sizeof files[0]; f++) {
        char name[64];
        for (int run = 0; run < 3; run++) {
            snprintf(name, sizeof name, files[f], run);
            snprintf(p[run], sizeof p[run], "%s/%s", dir, name);
        }
        CHECK(file_size(p[0]) > 0, "%s missing", p[0]);
        CHECK(test_same_file(p[0], p[1]), "%s and %s differ", p[0], p[1]);
        CHECK(!test_same_file(p[0], p[2]), "%s and %s (another seed) are equal", p[0], p[2]);
    }
    /* round trip */
    torsio_trace *t = NULL;
    snprintf(p[0], sizeof p[0], "%s/run0/trace.flac", dir);
    CHECK(torsio_trace_read(p[0], &t, msg, sizeof msg) == 0, "read: %s", msg);
    if (t) {
        CHECK(t->n_channels == TORSIO_CH_DEFAULT_COUNT, "%d channels", t->n_channels);
        CHECK(t->frames == r[0]->frames, "%lld frames", (long long)t->frames);
        CHECK(t->n_labels == r[0]->n_labels, "%d labels", t->n_labels);
        for (int ch = 0; ch < TORSIO_CH_DEFAULT_COUNT; ch++) {
            const float *x = torsio_trace_channel(t, torsio_sim_channel_name(ch));
            CHECK(x != NULL, "channel %s missing", torsio_sim_channel_name(ch));
            if (!x)
                continue;
            double mx = 0, err = 0;
            for (int64_t k = 0; k < t->frames; k++) {
                mx = fmax(mx, fabs(r[0]->data[ch][k]));
                err = fmax(err, fabs(x[k] - r[0]->data[ch][k]));
            }
            CHECK(err <= 2.0 * mx / 8388608.0 + 1e-30, "%s: round-trip error %g of %g",
                  torsio_sim_channel_name(ch), err, mx);
        }
        torsio_trace_free(t);
    }
    snprintf(p[0], sizeof p[0], "%s/run0/tracew.wav", dir);
    CHECK(torsio_trace_read(p[0], &t, msg, sizeof msg) == 0, "read wav: %s", msg);
    if (t) {
        const float *x = torsio_trace_channel(t, "i1q");
        double err = 0;
        for (int64_t k = 0; x && k < t->frames; k++)
            err = fmax(err, fabs(x[k] - r[0]->data[TORSIO_CH_I1Q][k]));
        CHECK(x && err < 1e-3, "wav i1q round trip %g", err);
        torsio_trace_free(t);
    }
    for (int run = 0; run < 3; run++) {
        for (size_t f = 0; f < sizeof files / sizeof files[0]; f++) {
            char name[64];
            snprintf(name, sizeof name, files[f], run);
            snprintf(p[0], sizeof p[0], "%s/%s", dir, name);
            remove(p[0]);
        }
        torsio_sim_result_free(r[run]);
        snprintf(p[0], sizeof p[0], "%s/run%d", dir, run);
        rmdir(p[0]);
    }
    rmdir(dir);
    return check_report();
}
