/* Streamed traces (torsio_sim_run_write, what `torsio sim -o` uses):
 * - the same files byte for byte as torsio_sim_run + torsio_sim_write (FLAC with aux parts and a
 *   channel subset, and WAV), the same summary (labels, truth, protection, sensors);
 * - memory of a block, not of the run: the peak RSS of a child process running 60 s is less than
 *   2 MB above one running 12 s (both past the first blocks' warm-up), where the in-memory
 *   result alone grows by 32 MB (132 bytes per frame); the in-memory run is measured the same way
 *   to show the check can fail; and (plain build) 600 s streamed within 1 MB of 60 s, where the
 *   whole-run wheel-load tables of torsio before the chunked ones grew by 6.7 MB (15 kB per
 *   simulated second at the default 640 Hz table rate: two tables and the noise temporaries);
 * - a run that cannot write its spool (folder missing) fails with a message naming the folder
 *   and leaves nothing behind. */
#include "check.h"
#include "sim_common.h"

#include <dirent.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#if defined(__SANITIZE_ADDRESS__)
#define TORSIO_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TORSIO_UNDER_ASAN 1
#endif
#endif
#ifndef TORSIO_UNDER_ASAN
#define TORSIO_UNDER_ASAN 0
#endif

static int same_file(const char *a, const char *b)
{
    FILE *x = fopen(a, "rb"), *y = fopen(b, "rb");
    int same = x && y;
    static char bx[1 << 16], by[1 << 16];
    while (same) {
        size_t nx = fread(bx, 1, sizeof bx, x), ny = fread(by, 1, sizeof by, y);
        same = nx == ny && memcmp(bx, by, nx) == 0;
        if (nx == 0)
            break;
    }
    if (x)
        fclose(x);
    if (y)
        fclose(y);
    return same;
}

/* a sidecar, with the file names' "mem." made "str." */
static size_t sidecar(const char *path, char *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(buf, 1, cap - 1, f) : 0;
    if (f)
        fclose(f);
    buf[n] = '\0';
    for (char *q = buf; (q = strstr(q, "mem.")); q += 4)
        memcpy(q, "str.", 4);
    return n;
}

static int count_files(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    for (struct dirent *e; d && (e = readdir(d));)
        n += e->d_name[0] != '.';
    if (d)
        closedir(d);
    return n;
}

static void clean(const char *dir)
{
    DIR *d = opendir(dir);
    char p[600];
    for (struct dirent *e; d && (e = readdir(d));)
        if (e->d_name[0] != '.') {
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
            unlink(p);
        }
    if (d)
        closedir(d);
}

static void compare(const char *dir, const torsio_scenario *sc, const char *ext)
{
    char a[300], b[300];
    snprintf(a, sizeof a, "%s/mem.%s", dir, ext);
    snprintf(b, sizeof b, "%s/str.%s", dir, ext);
    char msg[600];
    torsio_sim_result *rm = run_or_die(NULL, sc), *rs = NULL;
    int rc = torsio_sim_write(rm, a, msg, sizeof msg);
    CHECK(rc == 0, "in-memory write: %s", msg);
    rc = torsio_sim_run_write(NULL, sc, b, &rs, msg, sizeof msg);
    CHECK(rc == 0 && rs, "streamed write: %s", msg);
    if (rc || !rs) {
        torsio_sim_result_free(rm);
        return;
    }
    CHECK(rs->data[0] == NULL, "the streamed result holds no channels");
    CHECK(rs->n_labels == rm->n_labels && rm->n_labels > 0, "labels %d vs %d", rs->n_labels,
          rm->n_labels);
    for (int k = 0; k < rm->n_labels && k < rs->n_labels; k++)
        CHECK(rm->labels[k].start_sample == rs->labels[k].start_sample &&
                  rm->labels[k].end_sample == rs->labels[k].end_sample,
              "label %d differs", k);
    CHECK(memcmp(&rm->truth, &rs->truth, sizeof rm->truth) == 0, "truth differs");
    CHECK(memcmp(&rm->sensors, &rs->sensors, sizeof rm->sensors) == 0, "sensors differ");
    CHECK(rm->antislip_detect_time == rs->antislip_detect_time &&
              rm->antislip_min_torque == rs->antislip_min_torque,
          "protection differs");
    /* every file: main, aux parts, sidecar (its "file" names differ: compare after renaming) */
    int files = 0;
    for (int k = 0; k <= 5; k++) {
        char fa[320], fb[320];
        if (k == 0) {
            snprintf(fa, sizeof fa, "%s", a);
            snprintf(fb, sizeof fb, "%s", b);
        } else {
            snprintf(fa, sizeof fa, "%s/mem.aux%d.flac", dir, k);
            snprintf(fb, sizeof fb, "%s/str.aux%d.flac", dir, k);
        }
        struct stat st;
        int ea = stat(fa, &st) == 0, eb = stat(fb, &st) == 0;
        CHECK(ea == eb, "%s exists %d, %s exists %d", fa, ea, fb, eb);
        if (ea && eb) {
            CHECK(same_file(fa, fb), "%s and %s differ", fa, fb);
            files++;
        }
    }
    char sa[330], sb[330];
    snprintf(sa, sizeof sa, "%s.json", a);
    snprintf(sb, sizeof sb, "%s.json", b);
    static char x[1 << 20], y[1 << 20];
    size_t na = sidecar(sa, x, sizeof x), nb = sidecar(sb, y, sizeof y);
    CHECK(na > 100 && na == nb && memcmp(x, y, na) == 0, "sidecars differ (%zu, %zu bytes)", na,
          nb);
    printf("%s: %d audio files and the sidecar identical, %d labels\n", ext, files, rs->n_labels);
    torsio_sim_result_free(rm);
    torsio_sim_result_free(rs);
    clean(dir);
}

/* peak RSS [kB] of a child that runs duration D, streamed or in memory */
static long child_rss(const char *dir, double D, int streamed)
{
    int fd[2];
    if (pipe(fd) != 0)
        return -1;
    pid_t pid = fork();
    if (pid == 0) {
        close(fd[0]);
        torsio_scenario sc;
        torsio_scenario_default(&sc);
        sc.duration = D;
        sc.n_points[0] = sc.n_points[1] = 1; /* no drop: steady running */
        char path[300], msg[600];
        snprintf(path, sizeof path, "%s/rss.flac", dir);
        torsio_sim_result *r = NULL;
        int rc = streamed ? torsio_sim_run_write(NULL, &sc, path, &r, msg, sizeof msg)
                          : torsio_sim_run(NULL, &sc, &r, msg, sizeof msg);
        struct rusage ru;
        getrusage(RUSAGE_SELF, &ru);
        long v = rc == 0 ? ru.ru_maxrss : -1;
        if (write(fd[1], &v, sizeof v) != (ssize_t)sizeof v)
            _exit(1);
        _exit(0);
    }
    close(fd[1]);
    long v = -1;
    if (read(fd[0], &v, sizeof v) != (ssize_t)sizeof v)
        v = -1;
    close(fd[0]);
    int st;
    waitpid(pid, &st, 0);
    clean(dir);
    return v;
}

int main(void)
{
    char dir[] = "/tmp/sim_stream_XXXXXX";
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    sc.duration = 12.0; /* the drop at 10 s: slip and torsion labels, five blocks */
    compare(dir, &sc, "flac");
    compare(dir, &sc, "wav");
    sc.channel_mask_set = 1;
    memset(sc.channel, 0, sizeof sc.channel);
    sc.channel[TORSIO_CH_I1Q] = sc.channel[TORSIO_CH_TORSION_ENV] = sc.channel[TORSIO_CH_V] = 1;
    compare(dir, &sc, "flac");

    long s12 = child_rss(dir, 12.0, 1), s60 = child_rss(dir, 60.0, 1);
    long m12 = child_rss(dir, 12.0, 0), m60 = child_rss(dir, 60.0, 0);
    printf("peak RSS: streamed 12 s %ld kB, 60 s %ld kB (%+ld); in memory 12 s %ld kB, 60 s %ld kB "
           "(%+ld)\n",
           s12, s60, s60 - s12, m12, m60, m60 - m12);
    CHECK(s12 > 0 && s60 > 0 && m12 > 0 && m60 > 0, "child runs failed");
#if TORSIO_UNDER_ASAN
    /* AddressSanitizer keeps freed blocks in its quarantine (up to 256 MB) and maps shadow memory
     * for them, so a program that frees and reallocates per block grows in RSS under it: the
     * bound is asserted in the plain build (./run test), not here. */
    printf("note: AddressSanitizer build: the streamed memory bound is checked in the plain "
           "build only\n");
#else
    CHECK(s60 - s12 < 2048, "streamed: 48 s more cost %ld kB", s60 - s12);
    /* Ten times longer: flat (the 600 s run takes ~6 s of CPU; not under the sanitizers, whose
     * RSS grows anyway, see above). */
    long s600 = child_rss(dir, 600.0, 1);
    printf("peak RSS: streamed 600 s %ld kB (%+ld against 60 s)\n", s600, s600 - s60);
    CHECK(s600 > 0 && s600 - s60 < 1024, "streamed: 540 s more cost %ld kB", s600 - s60);
#endif
    CHECK(m60 - m12 > 25000, "in memory: 48 s more cost only %ld kB (the check cannot fail?)",
          m60 - m12);

    /* spool folder missing: a message naming it, nothing written */
    char bad[400], msg[600];
    snprintf(bad, sizeof bad, "%s/missing/x.flac", dir);
    torsio_scenario_default(&sc);
    sc.duration = 0.5;
    torsio_sim_result *r = NULL;
    int rc = torsio_sim_run_write(NULL, &sc, bad, &r, msg, sizeof msg);
    CHECK(rc == TORSIO_SIM_ERR_IO && r == NULL && strstr(msg, "missing"),
          "missing folder: rc %d, '%s'", rc, msg);
    CHECK(count_files(dir) == 0, "files left behind: %d", count_files(dir));
    rmdir(dir);
    return check_report();
}
