/* The benchmark's undoing of a dataset's wheel wear (bench_trace_unwear): under w = 0.999 the
 * wheels are inverted from the simulated ones; at w = 1 the simulated wheels are the embedded worn
 * ones whatever the drive was, so the base wheels come from the set's spec.json (bench_list:
 * builtin drives, drive files, copies that perturb no wheel parameter), and without them the
 * simulated wheels stay. Until round 16 w = 1 handed every drive the embedded new wheels, a worn
 * base drive too. */
#include "bench_internal.h"
#include "check.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int put(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fputs(text, f);
    return fclose(f);
}

static const bench_item *find(const bench_item *it, int n, const char *drive)
{
    for (int i = 0; i < n; i++)
        if (strcmp(it[i].drive, drive) == 0)
            return &it[i];
    return NULL;
}

int main(void)
{
    torsio_drive worn, fresh;
    torsio_drive_default_worn(&worn);
    torsio_drive_default(&fresh);
    CHECK(fabs(worn.J_Wl - fresh.J_Wl) > 1.0, "the embedded wheels differ");

    /* a set whose spec names a worn builtin, the default one, and perturbed copies of a file
     * drive: with and without a wheel parameter perturbed */
    char dir[] = "/tmp/torsio-unwear-XXXXXX";
    CHECK(mkdtemp(dir) != NULL, "temporary directory");
    char p[256], q[256], drv[256];
    snprintf(drv, sizeof drv, "%s/d.json", dir);
    char *dj = torsio_drive_to_json(&worn);
    CHECK(dj && put(drv, dj) == 0, "drive file");
    free(dj);
    snprintf(p, sizeof p, "%s/spec.json", dir);
    char spec[1024];
    snprintf(
        spec, sizeof spec,
        "{\"drives\": {\"w\": {\"builtin\": \"worn\"}, \"n\": {\"builtin\": \"default\"},"
        " \"f\": {\"file\": \"d.json\", \"copies\": 2, \"perturb\": {\"chain.c_S\": [0.9, 1.1]}},"
        " \"g\": {\"file\": \"%s\", \"copies\": 2, \"perturb\": {\"chain.J_Wl\": [0.9, 1.1]}}}}",
        drv);
    CHECK(put(p, spec) == 0, "spec.json");
    snprintf(q, sizeof q, "%s/manifest.json", dir);
    const char *man =
        "{\"traces\": ["
        "{\"path\": \"a.flac\", \"drive\": \"w\", \"status\": \"ok\", \"params\": {\"wear\": 1}},"
        "{\"path\": \"b.flac\", \"drive\": \"n\", \"status\": \"ok\", \"params\": {\"wear\": 1}},"
        "{\"path\": \"c.flac\", \"drive\": \"f.2\", \"status\": \"ok\", \"params\": {\"wear\": 1}},"
        "{\"path\": \"d.flac\", \"drive\": \"g.1\", \"status\": \"ok\", \"params\": {\"wear\": 1}},"
        "{\"path\": \"e.flac\", \"drive\": \"x\", \"status\": \"ok\", \"params\": {\"wear\": 1}},"
        "{\"path\": \"f.flac\", \"drive\": \"g.2\", \"status\": \"ok\", \"params\": {\"wear\": "
        "0.5},"
        " \"wheels_new\": {\"J_Wl\": 230, \"J_Wr\": 210, \"r_w\": 0.6}}]}";
    CHECK(put(q, man) == 0, "manifest.json");
    bench_item *it = NULL;
    int n = 0;
    char msg[256] = "";
    CHECK(bench_list(dir, &it, &n, msg, sizeof msg) == 0 && n == 6, "bench_list: %s (%d)", msg, n);
    {
        const bench_item *ih = find(it, n, "g.2");
        CHECK(ih && ih->base_wheels[0] == 230 && ih->base_wheels[1] == 210 &&
                  ih->base_wheels[2] == 0.6 && ih->base_wheels[3] == 1.0,
              "the manifest's wheels_new of a wheel-perturbed copy");
        CHECK(find(it, n, "w")->base_wheels[3] == 0.0, "spec.json wheels are not exact");
    }
    const bench_item *iw = find(it, n, "w"), *in = find(it, n, "n"), *iff = find(it, n, "f.2"),
                     *ig = find(it, n, "g.1"), *ix = find(it, n, "x");
    CHECK(iw && in && iff && ig && ix, "every item listed");
    if (iw && in && iff && ig && ix) {
        CHECK(iw->base_wheels[0] == worn.J_Wl && iw->base_wheels[2] == worn.r_w, "worn base %g",
              iw->base_wheels[0]);
        CHECK(in->base_wheels[0] == fresh.J_Wl && in->base_wheels[2] == fresh.r_w,
              "default base %g", in->base_wheels[0]);
        CHECK(iff->base_wheels[1] == worn.J_Wr, "a file drive's copy, wheels not perturbed: %g",
              iff->base_wheels[1]);
        CHECK(isnan(ig->base_wheels[0]), "wheels perturbed: unknown (%g)", ig->base_wheels[0]);
        CHECK(isnan(ix->base_wheels[0]), "a drive the spec does not name: unknown");

        /* w = 1 on a worn base drive: the worn wheels (the round-15 harness gave the new ones) */
        bench_trace bt;
        memset(&bt, 0, sizeof bt);
        bt.drive = worn;
        bt.det_drive = worn;
        bench_trace_unwear(&bt, 1.0, iw->base_wheels);
        CHECK(bt.det_drive.J_Wl == worn.J_Wl && bt.det_drive.J_Wr == worn.J_Wr &&
                  bt.det_drive.r_w == worn.r_w,
              "worn base at w = 1: J_Wl %g (want %g)", bt.det_drive.J_Wl, worn.J_Wl);
        /* the default base at w = 1: its new wheels */
        bt.det_drive = worn;
        bench_trace_unwear(&bt, 1.0, in->base_wheels);
        CHECK(bt.det_drive.J_Wl == fresh.J_Wl && bt.det_drive.r_w == fresh.r_w,
              "default base at w = 1: J_Wl %g", bt.det_drive.J_Wl);
        /* unknown base at w = 1: the simulated wheels stay */
        bt.det_drive = worn;
        bench_trace_unwear(&bt, 1.0, ig->base_wheels);
        CHECK(bt.det_drive.J_Wl == worn.J_Wl, "unknown base: simulated wheels %g",
              bt.det_drive.J_Wl);
        bench_trace_unwear(&bt, 1.0, NULL);
        CHECK(bt.det_drive.J_Wl == worn.J_Wl, "no base: simulated wheels");
    }
    /* wheels the manifest gives (wheels_new, [3] = 1) are taken as they are at any wear: a heavy
     * drive worn by the round-22 generator (ratio 95/150) is not inverted by the old rule */
    {
        bench_trace bt;
        memset(&bt, 0, sizeof bt);
        bt.drive = fresh;
        bt.drive.J_Wl = bt.drive.J_Wr = 220.0 * (1 - 0.5 * (1 - 95.0 / 150));
        bt.det_drive = bt.drive;
        const double wn[4] = {220.0, 220.0, 0.625, 1.0};
        bench_trace_unwear(&bt, 0.5, wn);
        CHECK(bt.det_drive.J_Wl == 220.0 && bt.det_drive.J_Wr == 220.0 && bt.det_drive.r_w == 0.625,
              "manifest wheels at w = 0.5: J_Wl %g", bt.det_drive.J_Wl);
    }
    /* w = 0.5 of the default drive: inverted to its new wheels */
    {
        bench_trace bt;
        memset(&bt, 0, sizeof bt);
        bt.drive = fresh;
        bt.drive.J_Wl += 0.5 * (worn.J_Wl - fresh.J_Wl);
        bt.drive.J_Wr += 0.5 * (worn.J_Wr - fresh.J_Wr);
        bt.drive.r_w += 0.5 * (worn.r_w - fresh.r_w);
        bt.det_drive = bt.drive;
        bench_trace_unwear(&bt, 0.5, NULL);
        CHECK_REL(bt.det_drive.J_Wl, fresh.J_Wl, 1e-12, "w = 0.5 inverted J_Wl");
        CHECK_REL(bt.det_drive.r_w, fresh.r_w, 1e-12, "w = 0.5 inverted r_w");
    }
    free(it);

    /* a split directory (DIR/tune, no manifest of its own) takes its traces' drive, wear and
     * base wheels from DIR/manifest.json, as DIR does: the tune and test splits are measured
     * with the wear undone too (until round 16 a split directory never undid it) */
    char sd[300], fa[340], fb[340], fas[360], fbs[360];
    snprintf(sd, sizeof sd, "%s/tune", dir);
    CHECK(mkdir(sd, 0700) == 0, "split directory");
    snprintf(fa, sizeof fa, "%s/a.flac", sd);
    snprintf(fb, sizeof fb, "%s/b.flac", sd);
    snprintf(fas, sizeof fas, "%s.json", fa);
    snprintf(fbs, sizeof fbs, "%s.json", fb);
    CHECK(put(fa, "") == 0 && put(fb, "") == 0 && put(fas, "{}") == 0 && put(fbs, "{}") == 0,
          "split traces");
    const char *man2 = "{\"traces\": ["
                       "{\"path\": \"tune/a.flac\", \"drive\": \"w\", \"status\": \"ok\","
                       " \"params\": {\"wear\": 0.3, \"drop_level\": 0.12}},"
                       "{\"path\": \"tune/b.flac\", \"drive\": \"n\", \"status\": \"ok\","
                       " \"params\": {\"wear\": 1}}]}";
    CHECK(put(q, man2) == 0, "manifest.json with split paths");
    for (int slash = 0; slash < 2; slash++) {
        char arg[310];
        snprintf(arg, sizeof arg, "%s%s", sd, slash ? "/" : "");
        it = NULL;
        n = 0;
        CHECK(bench_list(arg, &it, &n, msg, sizeof msg) == 0 && n == 2, "split bench_list: %s (%d)",
              msg, n);
        if (n == 2) {
            CHECK(strcmp(it[0].drive, "w") == 0 && strcmp(it[1].drive, "n") == 0,
                  "split: drives from the parent manifest ('%s', '%s')", it[0].drive, it[1].drive);
            CHECK(it[0].wear == 0.3 && it[1].wear == 1.0, "split: wear %g %g", it[0].wear,
                  it[1].wear);
            CHECK(it[0].drop_level == 0.12, "split: Level drop %g", it[0].drop_level);
            CHECK(it[0].base_wheels[0] == worn.J_Wl && it[1].base_wheels[0] == fresh.J_Wl,
                  "split: base wheels %g %g", it[0].base_wheels[0], it[1].base_wheels[0]);
            CHECK(it[0].split[0] == 0, "split: the directory is the set (split '%s')", it[0].split);
        }
        free(it);
    }
    remove(fa);
    remove(fb);
    remove(fas);
    remove(fbs);
    rmdir(sd);
    remove(p);
    remove(q);
    remove(drv);
    rmdir(dir);
    return check_report();
}
