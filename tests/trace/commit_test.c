/* Committing a trace (issue 12, "nothing lost"): a 2-channel trace written over a 32-channel one
 * removes the earlier aux files; a rename that fails half-way leaves the previous trace byte for
 * byte and no temporary, with the errno text in the message; stale temporaries of the same
 * outputs from a process that is gone are removed on the next open (others are kept); an output
 * that would replace an input is refused, under another spelling and through a link too. */
#include "trace_internal.h"
#include "trace_test.h"

#include <errno.h>
#include <sys/wait.h>

static int calls, fail_at;
static int failing_rename(const char *a, const char *b)
{
    if (++calls == fail_at) {
        errno = EXDEV;
        return -1;
    }
    return rename(a, b);
}

static char *snapshot(const char *const *names, int n, size_t *total)
{
    size_t cap = 1 << 20, used = 0;
    char *all = malloc(cap);
    for (int k = 0; k < n; k++) {
        size_t m;
        char *b = tt_read(names[k], &m);
        if (!b)
            continue;
        while (used + m + 64 > cap)
            all = realloc(all, cap *= 2);
        used += (size_t)snprintf(all + used, 64, "%s:%zu:", names[k], m);
        memcpy(all + used, b, m);
        used += m;
        free(b);
    }
    *total = used;
    return all;
}

int main(void)
{
    tt_setup("commit");
    char msg[600];
    CHECK(tt_write_trace("x.flac", 32, 3000, msg, sizeof msg) == 0, "32 ch: %s", msg);
    CHECK(tt_exists("x.aux3.flac"), "32 channels use x.aux1..3.flac");
    CHECK(tt_write_trace("x.flac", 2, 3000, msg, sizeof msg) == 0, "2 ch: %s", msg);
    CHECK(tt_exists("x.flac") && tt_exists("x.flac.json") && !tt_exists("x.aux1.flac") &&
              !tt_exists("x.aux2.flac") && !tt_exists("x.aux3.flac"),
          "the earlier trace's aux files are gone");
    torsio_trace *t = NULL;
    CHECK(torsio_trace_read(test_path("x.flac"), &t, msg, sizeof msg) == 0 && t->n_channels == 2,
          "2-channel trace reads: %s", msg);
    torsio_trace_free(t);

    /* A WAV next to it has its own sidecar and leaves the FLAC's alone. */
    size_t n0, n1;
    char *before = tt_read("x.flac.json", &n0);
    CHECK(tt_write_trace("x.wav", 3, 1000, msg, sizeof msg) == 0, "wav: %s", msg);
    char *after = tt_read("x.flac.json", &n1);
    CHECK(before && after && n0 == n1 && memcmp(before, after, n0) == 0 && tt_exists("x.wav.json"),
          "x.wav did not touch x.flac.json");
    free(before);
    free(after);

    /* Failure at each rename of a 20-channel trace over the 32-channel one: all kept. */
    CHECK(tt_write_trace("y.flac", 32, 2000, msg, sizeof msg) == 0, "y: %s", msg);
    static const char *const yfiles[] = {"y.flac", "y.aux1.flac", "y.aux2.flac", "y.aux3.flac",
                                         "y.flac.json"};
    size_t s0;
    char *snap0 = snapshot(yfiles, 5, &s0);
    for (fail_at = 1; fail_at <= 4; fail_at++) {
        calls = 0;
        trace_set_rename_hook(failing_rename);
        int rc = tt_write_trace("y.flac", 20, 1500, msg, sizeof msg);
        trace_set_rename_hook(NULL);
        size_t s1;
        char *snap1 = snapshot(yfiles, 5, &s1);
        CHECK(rc == TORSIO_TRACE_ERR_IO && strstr(msg, strerror(EXDEV)) &&
                  strstr(msg, "previous trace is kept"),
              "rename %d fails: rc %d, %s", fail_at, rc, msg);
        CHECK(s1 == s0 && memcmp(snap0, snap1, s0) == 0, "rename %d fails: previous trace intact",
              fail_at);
        CHECK(tt_temporaries() == 0, "rename %d fails: no temporaries left", fail_at);
        free(snap1);
    }
    free(snap0);

    /* Stale temporaries: of a process that is gone (removed), of a live one and of other
     * outputs (kept). */
    pid_t child = fork();
    if (child == 0)
        _exit(0);
    waitpid(child, NULL, 0);
    char dead[32], live[32];
    snprintf(dead, sizeof dead, "%ld", (long)child);
    snprintf(live, sizeof live, "%ld", (long)getppid());
    const char *stale[] = {"z.flac.tmp", "z.flac.json.tmp", "z.aux2.flac.tmp", "z.aux1.flac.old"};
    char name[128];
    for (int k = 0; k < 4; k++) {
        snprintf(name, sizeof name, "%s%s", stale[k], dead);
        tt_write(name, "x", 1);
    }
    snprintf(name, sizeof name, "z.flac.tmp%s", live);
    tt_write(name, "x", 1);
    snprintf(name, sizeof name, "zz.flac.tmp%s", dead);
    tt_write(name, "x", 1);
    tt_write("z.flac.tmpx", "x", 1);
    CHECK(torsio_trace_clean_stale(test_path("z.flac")) == 4, "4 stale temporaries removed");
    snprintf(name, sizeof name, "z.flac.tmp%s", live);
    CHECK(tt_exists(name), "a live process's temporary kept");
    snprintf(name, sizeof name, "zz.flac.tmp%s", dead);
    CHECK(tt_exists(name) && tt_exists("z.flac.tmpx"), "other outputs' files kept");
    for (int k = 0; k < 4; k++) {
        snprintf(name, sizeof name, "%s%s", stale[k], dead);
        CHECK(!tt_exists(name), "%s removed", name);
    }

    /* Outputs against inputs. */
    tt_write("in.flac.json", "{}", 2);
    const char *in1[] = {test_path("in.flac.json")};
    CHECK(torsio_trace_check_output(test_path("in.flac"), in1, 1, msg, sizeof msg) != 0 &&
              strstr(msg, "would replace the input"),
          "sidecar = input: %s", msg);
    char other[4300];
    snprintf(other, sizeof other, "%s/./sub/../in.flac", test_dir);
    mkdir(test_path("sub"), 0777);
    CHECK(torsio_trace_check_output(other, in1, 1, msg, sizeof msg) != 0, "other spelling: %s",
          msg);
    symlink(test_path("in.flac.json"), test_path("ln.flac.json"));
    CHECK(torsio_trace_check_output(test_path("ln.flac"), in1, 1, msg, sizeof msg) != 0,
          "through a link: %s", msg);
    const char *in2[] = {test_path("y.aux2.flac")};
    CHECK(torsio_trace_check_output(test_path("y.flac"), in2, 1, msg, sizeof msg) != 0,
          "an aux file of the trace replaced: %s", msg);
    CHECK(torsio_trace_check_output(test_path("fresh.flac"), in1, 1, msg, sizeof msg) == 0,
          "a fresh name passes: %s", msg);
    CHECK(torsio_trace_check_output(test_path("nodir/a.flac"), NULL, 0, msg, sizeof msg) != 0 &&
              strstr(msg, "nodir"),
          "missing folder: %s", msg);
    CHECK(torsio_trace_check_output(test_path("sub"), NULL, 0, msg, sizeof msg) != 0,
          "no extension: %s", msg);
    mkdir(test_path("d.flac"), 0777);
    CHECK(torsio_trace_check_output(test_path("d.flac"), NULL, 0, msg, sizeof msg) != 0 &&
              strstr(msg, "directory"),
          "a directory: %s", msg);
    CHECK(torsio_path_same_file(test_path("ln.flac.json"), test_path("in.flac.json")) == 1 &&
              torsio_path_same_file(test_path("x.flac"), test_path("in.flac.json")) == 0,
          "same file");
    /* A sidecar name that is a directory: refused before anything is replaced. */
    CHECK(tt_write_trace("e.flac", 2, 100, msg, sizeof msg) == 0, "e: %s", msg);
    mkdir(test_path("f.flac.json"), 0777);
    CHECK(tt_write_trace("f.flac", 2, 100, msg, sizeof msg) != 0 && strstr(msg, "directory") &&
              !tt_exists("f.flac"),
          "sidecar path a directory: %s", msg);
    CHECK(tt_temporaries() == 3, "only the planted temporaries remain (%d)", tt_temporaries());
    return check_report();
}
