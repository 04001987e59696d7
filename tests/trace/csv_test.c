/* CSV recordings (RFC 4180 through libcsv): quoted fields with delimiters, doubled quotes and line
 * breaks, CRLF line ends, --scale; and files that are wrong in ways a line reader used to take for
 * the end of the file or for numbers: a NUL byte, an unreadable file, a failed allocation, an
 * empty cell, a ragged row, a stray or unclosed quote, duplicate names, a time column whose
 * spacing implies an infinite rate. Each is an error naming the line (and column or byte), never
 * a shorter recording. The reader streams: it returns rows of a pipe before the writer is done. */
#include "torsio/recording.h"
#include "trace_internal.h"
#include "trace_test.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>

/* Opens name with rate (0: from the file) and scale and reads it to the end in blocks of 7
 * frames into out (cap floats); the frame count, or -1 with msg. */
static long read_all(const char *name, double rate, double scale, float *out, size_t cap, char *msg,
                     size_t len)
{
    torsio_rec_opts o = {0};
    o.rate = rate;
    o.scale = scale;
    msg[0] = '\0';
    torsio_recording *r = torsio_rec_open(test_path(name), &o, msg, len);
    if (!r)
        return -1;
    long total = 0, got;
    float b[7 * 16];
    size_t nc = (size_t)torsio_rec_nchan(r);
    while ((got = torsio_rec_read(r, b, 7, msg, len)) > 0) {
        for (size_t i = 0; i < (size_t)got * nc; i++)
            if ((size_t)total * nc + i < cap)
                out[(size_t)total * nc + i] = b[i];
        total += got;
    }
    torsio_rec_close(r);
    return got < 0 ? -1 : total;
}

static void bad(const char *name, const char *text, size_t len, const char *frag)
{
    if (text)
        tt_write(name, text, len);
    char msg[1024] = "";
    float b[64];
    long got = read_all(name, strstr(name, "rate") ? 0.0 : 1000.0, 0.0, b, 64, msg, sizeof msg);
    CHECK(got < 0 && strstr(msg, frag), "%s: %ld frames, '%s' lacks '%s'", name, got, msg, frag);
}

#define BAD(name, lit, frag)                                                                       \
    {                                                                                              \
        name, lit, sizeof lit - 1, frag                                                            \
    }
static const struct bad_case {
    const char *name, *text;
    size_t len;
    const char *frag;
} cases[] = {
    /* A record with a quoted line break spans two lines; lines are still counted exactly. */
    BAD("span.csv", "a,b\n\"1\n\",2\n3,\n", "line 4, column 2 (\"b\"): empty cell"),
    /* A '#' inside a quoted field's second line is data, not a comment. */
    BAD("hash.csv", "a\n1\n\"x\n#y\"\n", "'x?#y' is not a number"),
    /* The old splitter's failures, still errors with line and column. */
    BAD("nul.csv", "i1q\n1\n2\n3\0\n4\n", "line 4, byte 2: NUL byte"),
    BAD("nulh.csv", "i\0q\n1\n", "line 1, byte 2: NUL byte"),
    BAD("nulq.csv", "a\n\"1\0\"\n", "line 2, byte 3: NUL byte"),
    BAD("empty.csv", "a,b\n1,2\n3,\n", "line 3, column 2 (\"b\"): empty cell"),
    BAD("empty2.csv", "a,b\n1,2\n,4\n", "line 3, column 1 (\"a\"): empty cell"),
    BAD("emptyq.csv", "a,b\n1,\"\"\n", "line 2, column 2 (\"b\"): empty cell"),
    BAD("blank.csv", "a,b\n1,   \n", "line 2, column 2 (\"b\"): empty cell"),
    BAD("emptycr.csv", "a,b\r\n1,2\r\n3,\r\n", "line 3, column 2 (\"b\"): empty cell"),
    BAD("rate.csv", "t,a\n0,1\n1e-320,2\n2e-320,3\n", "implies inf Hz"),
    /* Ragged rows name the line and the column that is missing or extra. */
    BAD("short.csv", "a,b,c\n1,2,3\n1,2\n",
        "line 3 has 2 fields, the header has 3: column 3 (\"c\") is missing"),
    BAD("long.csv", "a,b\n1,2,3\n", "line 2 has 3 fields, the header has 2: column 3 is not in"),
    BAD("trail.csv", "a,b\n1,2,\n", "line 2 has 3 fields, the header has 2"),
    /* Quotes RFC 4180 does not allow. */
    BAD("stray.csv", "a,b\n1,2\"3\n", "line 2, byte 4 (column 2): stray double quote"),
    BAD("after.csv", "a,b\n1,\"2\"x\n", "line 2, byte 6 (column 2): stray double quote"),
    BAD("open.csv", "a,b\n1,2\n3,\"4\n5,6\n",
        "the quoted field opened in line 3 is not closed at the end of the file"),
    /* A lone CR (old Mac line ends) is not a line end: the cell is not a number. */
    BAD("cr.csv", "a,b\n0,1\n1\r2,3\n", "line 3, column 1 (\"a\"): '1?2' is not a number"),
    /* Header names. */
    BAD("dup.csv", "a,\"a\"\n1,2\n", "column name \"a\" appears twice in the header"),
    BAD("dupt.csv", "t,x,y,x\n0,1,2,3\n", "\"x\" appears twice in the header (columns 2 and 4)"),
    BAD("noname.csv", "a,,b\n1,2,3\n", "header column 2 has no name"),
    BAD("brk.csv", "\"a\nb\",c\n1,2\n", "header column 1: the name contains a control character"),
    BAD("longname.csv",
        "a,bbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbb\n1,2\n",
        "header column 2: the name is longer than 63 bytes"),
    BAD("numhdr.csv", "\n# c\n1,2\n", "line 3 is numeric: a CSV needs a header line"),
};

/* ---- allocation failures: every allocation from the k-th on fails ---- */
static long alloc_calls, alloc_fail_from = -1;
static void *counting_realloc(void *p, size_t n)
{
    if (alloc_fail_from >= 0 && alloc_calls++ >= alloc_fail_from)
        return NULL;
    return realloc(p, n);
}

static void test_alloc_failures(void)
{
    /* Long enough that libcsv's field buffer and the line buffer grow while reading rows. */
    FILE *f = fopen(test_path("big.csv"), "w");
    fprintf(f, "t,\"a long column name, quoted\",b\n");
    for (int i = 0; i < 3000; i++)
        fprintf(f, "%.4f,\"%d.%0*d\",%d\n", i / 1000.0, i, i % 200 + 1, 0, -i);
    fclose(f);
    static float ref[3000 * 2], b[3000 * 2];
    char msg[1024];
    long want = read_all("big.csv", 0.0, 0.0, ref, 6000, msg, sizeof msg);
    CHECK(want == 3000, "big.csv: %ld rows: %s", want, msg);
    trace_set_alloc_hook(counting_realloc);
    int failures = 0, wrong = 0;
    long k;
    for (k = 0; k < 100; k++) {
        alloc_calls = 0;
        alloc_fail_from = k;
        long got = read_all("big.csv", 0.0, 0.0, b, 6000, msg, sizeof msg);
        if (alloc_calls <= k) { /* nothing failed: the whole file, as without the hook */
            CHECK(got == want && memcmp(b, ref, sizeof ref) == 0, "alloc %ld: %ld rows", k, got);
            break;
        }
        failures++;
        if (!(got < 0 && strstr(msg, "out of memory"))) {
            wrong++;
            CHECK(0, "allocation %ld failed: %ld frames, message '%s'", k, got, msg);
        }
    }
    alloc_fail_from = -1;
    trace_set_alloc_hook(NULL);
    CHECK(failures >= 5 && wrong == 0 && k < 100,
          "allocation failures: %d injected, %d not reported as out of memory", failures, wrong);
}

/* ---- streaming: rows of a pipe come out before its writer has finished ---- */
static void test_streaming(void)
{
    const char *fifo = test_path("pipe.csv");
    if (mkfifo(fifo, 0600) != 0) {
        CHECK(0, "mkfifo: %s", strerror(errno));
        return;
    }
    int go[2];
    if (pipe(go) != 0)
        return;
    pid_t pid = fork();
    if (pid == 0) {
        close(go[1]);
        FILE *f = fopen(fifo, "w");
        fprintf(f, "t,i1q\n");
        for (int i = 0; i < 1500; i++)
            fprintf(f, "%.4f,%d\n", i / 1000.0, i);
        fflush(f);
        char c;
        if (read(go[0], &c, 1) != 1) /* the reader has its first rows: write the rest */
            _exit(3);
        for (int i = 1500; i < 4000; i++)
            fprintf(f, "%.4f,%d\n", i / 1000.0, i);
        fclose(f);
        _exit(0);
    }
    close(go[0]);
    alarm(30); /* a reader that waits for the end of the file never gets there: fail, not hang */
    torsio_rec_opts o = {0};
    char msg[512];
    torsio_recording *r = torsio_rec_open(fifo, &o, msg, sizeof msg);
    float b[1200];
    long first = r ? torsio_rec_read(r, b, 1200, msg, sizeof msg) : -1;
    CHECK(r && first == 1200 && b[1199] == 1199.0f && torsio_rec_rate(r) == 1000.0,
          "first 1200 rows of a pipe: %ld (%s)", first, msg);
    if (write(go[1], "x", 1) != 1)
        CHECK(0, "write: %s", strerror(errno));
    long total = first > 0 ? first : 0, got;
    float last = -1.0f;
    while (r && (got = torsio_rec_read(r, b, 1000, msg, sizeof msg)) > 0) {
        total += got;
        last = b[got - 1];
    }
    CHECK(total == 4000 && last == 3999.0f, "rows through the pipe: %ld, last %g", total,
          (double)last);
    alarm(0);
    torsio_rec_close(r);
    close(go[1]);
    int st;
    waitpid(pid, &st, 0);
}

int main(void)
{
    tt_setup("csv");
    char msg[1024];
    float b[64];

    /* Quoted names and cells, a doubled quote, a delimiter inside quotes, spaces around quotes,
     * CRLF line ends, a UTF-8 byte order mark, comment and blank lines. */
    static const char quoted[] = "\xEF\xBB\xBF"
                                 "time,\"i1q, phase \"\"a\"\"\",b\r\n"
                                 "# logger v2\r\n"
                                 "0,\"1.5\",2\r\n"
                                 "\r\n"
                                 "0.001, \"3\" ,4\r\n"
                                 "0.002,5,\"6\"";
    tt_write("quoted.csv", quoted, sizeof quoted - 1);
    {
        torsio_rec_opts o = {0};
        torsio_recording *r = torsio_rec_open(test_path("quoted.csv"), &o, msg, sizeof msg);
        CHECK(r && torsio_rec_nchan(r) == 2 &&
                  strcmp(torsio_rec_chan_name(r, 0), "i1q, phase \"a\"") == 0 &&
                  torsio_rec_rate(r) == 1000.0,
              "quoted header: %s", r ? torsio_rec_chan_name(r, 0) : msg);
        torsio_rec_close(r);
    }
    long n = read_all("quoted.csv", 0.0, 0.0, b, 64, msg, sizeof msg);
    CHECK(n == 3 && b[0] == 1.5f && b[1] == 2.0f && b[2] == 3.0f && b[5] == 6.0f,
          "quoted.csv: %ld rows (%s)", n, msg);
    /* The same rows with LF line ends read the same. */
    static const char lf[] = "time,\"i1q, phase \"\"a\"\"\",b\n0,1.5,2\n0.001,3,4\n0.002,5,6\n";
    tt_write("lf.csv", lf, sizeof lf - 1);
    float c[64];
    CHECK(read_all("lf.csv", 0.0, 0.0, c, 64, msg, sizeof msg) == 3 && memcmp(b, c, 6 * 4) == 0,
          "CRLF and LF differ: %s", msg);
    /* --scale multiplies every data column, not the time. */
    CHECK(read_all("lf.csv", 0.0, 1000.0, c, 64, msg, sizeof msg) == 3 && c[0] == 1500.0f &&
              c[5] == 6000.0f,
          "scaled CSV: %g %g (%s)", (double)c[0], (double)c[5], msg);
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++)
        bad(cases[k].name, cases[k].text, cases[k].len, cases[k].frag);
    mkdir(test_path("dir.csv"), 0777);
    bad("dir.csv", NULL, 0, "dir.csv is a directory");
    {
        /* A line of more than 1 MiB is refused, not read into ever more memory. */
        size_t big = (1u << 20) + 10;
        char *t = malloc(big + 8);
        memcpy(t, "a\n", 2);
        memset(t + 2, '1', big);
        t[big + 2] = '\n';
        bad("huge.csv", t, big + 3, "line 2 is longer than 1048576 bytes");
        free(t);
    }
    /* A read error (EIO from the kernel) names the line it stopped at. */
    if (symlink("/proc/self/mem", test_path("mem.csv")) == 0)
        bad("mem.csv", NULL, 0, "line 1 cannot be read: Input/output error");
    else
        CHECK(0, "symlink: %s", strerror(errno));

    test_alloc_failures();
    test_streaming();

    /* A good file still reads to its end. */
    tt_write("ok.csv", "a,\"b\"\n1,2\n3,4\n", 14);
    torsio_rec_opts o = {0};
    o.rate = 10.0;
    torsio_recording *r = torsio_rec_open(test_path("ok.csv"), &o, msg, sizeof msg);
    float d[8];
    CHECK(r && torsio_rec_read(r, d, 4, msg, sizeof msg) == 2 && d[3] == 4.0f &&
              strcmp(torsio_rec_chan_name(r, 1), "b") == 0,
          "ok.csv: %s", msg);
    torsio_rec_close(r);
    char cmd[4400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", test_dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", test_dir);
    return check_report();
}
