/* A trace write interrupted by SIGTERM, SIGINT, SIGHUP (a user's signals) or SIGXFSZ (the file
 * size limit) leaves no "*.tmp<PID>" file and no partial trace, and the earlier trace of the same
 * name is intact; the process still dies of the signal. */
#include "trace_test.h"

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>

static void child_write(int sig, const char *name)
{
    torsio_trace_chan ch[2] = {{"a", "A", 1000.0}, {"b", "A", 1000.0}};
    char msg[512];
    torsio_trace_writer *w =
        torsio_trace_writer_open(test_path(name), 5000, 2, ch, NULL, msg, sizeof msg);
    if (!w)
        _exit(3);
    static float buf[2 * 4096];
    for (int k = 0; k < 2 * 4096; k++)
        buf[k] = tt_sample(k % 2, k / 2);
    if (sig == SIGXFSZ) {
        struct rlimit rl = {64 * 1024, 64 * 1024};
        setrlimit(RLIMIT_FSIZE, &rl);
        for (int k = 0; k < 1000; k++) /* white-ish data so FLAC cannot shrink it */
            if (torsio_trace_writer_write(w, buf, 4096, msg, sizeof msg) != 0)
                _exit(4);
        _exit(5);
    }
    torsio_trace_writer_write(w, buf, 4096, msg, sizeof msg);
    raise(sig);
    _exit(6);
}

int main(void)
{
    tt_setup("signals");
    char msg[512];
    CHECK(tt_write_trace("old.flac", 2, 1000, msg, sizeof msg) == 0, "old: %s", msg);
    size_t n0;
    char *old0 = tt_read("old.flac", &n0);
    const int sigs[] = {SIGTERM, SIGINT, SIGHUP, SIGXFSZ};
    const char *names[] = {"old.flac", "t.flac", "t.wav", "x.flac"};
    for (int s = 0; s < 4; s++) {
        pid_t pid = fork();
        if (pid == 0)
            child_write(sigs[s], names[s]);
        int st = 0;
        waitpid(pid, &st, 0);
        CHECK(WIFSIGNALED(st) && WTERMSIG(st) == sigs[s], "signal %d: child status %#x", sigs[s],
              (unsigned)st);
        CHECK(tt_temporaries() == 0, "signal %d: %d temporaries left", sigs[s], tt_temporaries());
    }
    CHECK(!tt_exists("t.flac") && !tt_exists("t.wav") && !tt_exists("x.flac") &&
              !tt_exists("t.flac.json") && !tt_exists("x.flac.json"),
          "no partial trace");
    size_t n1;
    char *old1 = tt_read("old.flac", &n1);
    CHECK(old0 && old1 && n0 == n1 && memcmp(old0, old1, n0) == 0 && tt_exists("old.flac.json"),
          "the earlier trace is intact");
    free(old0);
    free(old1);
    return check_report();
}
