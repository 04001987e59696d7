/* CSV recordings that are wrong in ways a line reader used to take for the end of the file or
 * for numbers: a NUL byte, an unreadable file, an empty cell, a time column whose spacing implies
 * an infinite rate; each is an error naming the line (and column), never a shorter recording. */
#include "torsio/recording.h"
#include "trace_test.h"

static void bad(const char *name, const char *text, size_t len, const char *frag)
{
    if (text)
        tt_write(name, text, len);
    torsio_rec_opts o = {0};
    o.rate = strstr(name, "rate") ? 0.0 : 1000.0;
    char msg[1024] = "";
    torsio_recording *r = torsio_rec_open(tt_path(name), &o, msg, sizeof msg);
    long got = 0;
    if (r) {
        float b[4096];
        while ((got = torsio_rec_read(r, b, 1000, msg, sizeof msg)) > 0) {
        }
        torsio_rec_close(r);
    }
    CHECK((!r || got < 0) && strstr(msg, frag), "%s: '%s' lacks '%s'", name, msg, frag);
}

int main(void)
{
    tt_setup("csv");
    static const char nul[] = "i1q\n1\n2\n3\0\n4\n";
    bad("nul.csv", nul, sizeof nul - 1, "line 4, byte 2: NUL byte");
    static const char nulh[] = "i\0q\n1\n";
    bad("nulh.csv", nulh, sizeof nulh - 1, "line 1, byte 2: NUL byte");
    const char *empty = "a,b\n1,2\n3,\n";
    bad("empty.csv", empty, strlen(empty), "line 3, column 2 (\"b\"): empty cell");
    const char *empty2 = "a,b\n1,2\n,4\n";
    bad("empty2.csv", empty2, strlen(empty2), "line 3, column 1 (\"a\"): empty cell");
    const char *fast = "t,a\n0,1\n1e-320,2\n2e-320,3\n";
    bad("rate.csv", fast, strlen(fast), "implies inf Hz");
    mkdir(tt_path("dir.csv"), 0777);
    bad("dir.csv", NULL, 0, "dir.csv is a directory");
    /* A good file still reads to its end. */
    tt_write("ok.csv", "a,\"b\"\n1,2\n3,4\n", 14);
    torsio_rec_opts o = {0};
    o.rate = 10.0;
    char msg[512];
    torsio_recording *r = torsio_rec_open(tt_path("ok.csv"), &o, msg, sizeof msg);
    float b[8];
    CHECK(r && torsio_rec_read(r, b, 4, msg, sizeof msg) == 2 && b[3] == 4.0f &&
              strcmp(torsio_rec_chan_name(r, 1), "b") == 0,
          "ok.csv: %s", msg);
    torsio_rec_close(r);
    return check_report();
}
