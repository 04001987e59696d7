/* Malformed input across the torsio commands, as a table (issues 11 and 12): each case runs the
 * real program in a scratch folder holding valid and broken fixtures and checks
 *   - the exit status (1: the work failed, 2: usage),
 *   - a fragment of the message on stderr that names what is wrong,
 *   - that no file was created, changed or lost in the folder (a snapshot of every file's name,
 *     size and content hash before and after),
 *   - and, in sanitizer builds, that stderr holds no sanitizer report.
 * Messages owned by other modules are matched on what they already say; a case fails if the
 * behaviour regresses (a crash, exit 0, partial output, an overwritten input). */
#define _POSIX_C_SOURCE 200809L
#include "check.h"

#include <dirent.h>
#include <errno.h>
#include <sndfile.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static char dir[4096];
static char err_text[1 << 15];

static const char *path(const char *name)
{
    static char p[4][4400];
    static int k;
    k = (k + 1) % 4;
    snprintf(p[k], sizeof p[k], "%s/%s", dir, name);
    return p[k];
}

static void write_file(const char *name, const char *text, size_t n)
{
    FILE *f = fopen(path(name), "wb");
    if (!f) {
        perror(name);
        exit(1);
    }
    fwrite(text, 1, n, f);
    fclose(f);
}
#define WRITE(name, lit) write_file(name, lit, sizeof lit - 1)

/* stdout and stderr go to files outside the scratch folder, so the snapshot sees only the
 * command's own effect. */
static char out_file[4200], err_file[4200];

static int run(const char *pre, const char *args)
{
    char cmd[20000];
    snprintf(cmd, sizeof cmd, "cd '%s' && %s '%s' %s >'%s' 2>'%s'%s", dir, pre ? pre : "",
             TORSIO_EXE, args, out_file, err_file, pre && strchr(pre, '|') ? "" : " </dev/null");
    int st = system(cmd);
    err_text[0] = '\0';
    FILE *f = fopen(err_file, "r");
    if (f) {
        size_t n = fread(err_text, 1, sizeof err_text - 1, f);
        err_text[n] = '\0';
        fclose(f);
    }
    if (st == -1 || !WIFEXITED(st))
        return -1;
    return WEXITSTATUS(st);
}

/* ---- snapshot of the folder (recursive) ---- */
typedef struct entry {
    char name[512];
    long long size;
    uint64_t hash;
    int is_dir;
} entry;
#define MAX_ENT 256
typedef struct snap {
    int n;
    entry e[MAX_ENT];
} snap;

static uint64_t fnv(const char *p)
{
    uint64_t h = 1469598103934665603ull;
    FILE *f = fopen(p, "rb");
    if (!f)
        return 0;
    int c;
    while ((c = getc(f)) != EOF)
        h = (h ^ (uint64_t)(unsigned char)c) * 1099511628211ull;
    fclose(f);
    return h;
}

static void take(snap *s, const char *rel)
{
    char full[4400];
    snprintf(full, sizeof full, "%s%s%s", dir, *rel ? "/" : "", rel);
    DIR *d = opendir(full);
    if (!d)
        return;
    struct dirent *de;
    while ((de = readdir(d)) != NULL && s->n < MAX_ENT) {
        if (strcmp(de->d_name, ".") == 0 || strcmp(de->d_name, "..") == 0)
            continue;
        entry *e = &s->e[s->n++];
        snprintf(e->name, sizeof e->name, "%s%s%s", rel, *rel ? "/" : "", de->d_name);
        char p[4400];
        snprintf(p, sizeof p, "%s/%s", dir, e->name);
        struct stat st;
        stat(p, &st);
        e->is_dir = S_ISDIR(st.st_mode);
        e->size = e->is_dir ? 0 : (long long)st.st_size;
        e->hash = e->is_dir ? 0 : fnv(p);
        if (e->is_dir)
            take(s, e->name);
    }
    closedir(d);
}

static const entry *find(const snap *s, const char *name)
{
    for (int k = 0; k < s->n; k++)
        if (strcmp(s->e[k].name, name) == 0)
            return &s->e[k];
    return NULL;
}

/* "" if equal, else what differs. */
static const char *diff(const snap *a, const snap *b)
{
    static char why[1024];
    why[0] = '\0';
    for (int k = 0; k < b->n; k++)
        if (!find(a, b->e[k].name)) {
            snprintf(why, sizeof why, "created %s", b->e[k].name);
            return why;
        }
    for (int k = 0; k < a->n; k++) {
        const entry *o = find(b, a->e[k].name);
        if (!o) {
            snprintf(why, sizeof why, "lost %s", a->e[k].name);
            return why;
        }
        if (o->size != a->e[k].size || o->hash != a->e[k].hash) {
            snprintf(why, sizeof why, "changed %s", a->e[k].name);
            return why;
        }
    }
    return why;
}

/* ---- the table ---- */
typedef struct bad_case {
    const char *pre;  /* put before the program: "env PATH=...", "printf abc |"; or NULL */
    const char *args; /* after "torsio" */
    int code;         /* expected exit status */
    const char *frag; /* expected in stderr */
} bad_case;

static const bad_case cases[] = {
    /* the program and its dispatcher */
    {NULL, "", 2, "usage: torsio"},
    {NULL, "smi -o a.flac", 2, "did you mean 'sim'"},
    {NULL, "detcet x.wav", 2, "did you mean 'detect'"},
    {NULL, "--bogus", 2, "unknown option '--bogus'"},
    {NULL, "help nosuch", 2, "unknown command 'nosuch'"},
    /* sim: options */
    {NULL, "sim --levl 0.5 -o a.flac", 2, "did you mean '--level'"},
    {NULL, "sim -o a.flac --level", 2, "'--level' needs a value"},
    {NULL, "sim --level=2 -o a.flac", 2, "outside [0, 1]"},
    {NULL, "sim --level=nan -o a.flac", 2, "not a finite number"},
    {NULL, "sim --seed=-1 -o a.flac", 2, "--seed"},
    {NULL, "sim --duration=abc -o a.flac", 2, "--duration"},
    {NULL, "sim --duration -1 -o a.flac", 2, "--duration: -1 is outside [0.001, 3600] s"},
    {NULL, "sim --duration 1e9 -o a.flac", 2, "outside [0.001, 3600] s"},
    {NULL, "sim --no-antislip=1 -o a.flac", 2, "takes no value"},
    {NULL, "sim -o a.mp3", 2, ".flac or .wav"},
    {NULL, "sim", 2, "no output file"},
    {NULL, "sim --channels i1q,bogus -o a.flac", 2, "unknown channel 'bogus'"},
    {NULL, "sim ok.json other.json -o a.flac", 2, "one scenario only"},
    {NULL, "sim -q -o a.flac", 2, "unknown option '-q'"},
    /* sim: scenario files */
    {NULL, "sim trunc.json -o a.flac", 1, "malformed JSON"},
    {NULL, "sim nul.json -o a.flac", 1, "nul.json"},
    {NULL, "sim deep.json -o a.flac", 1, "deep.json"},
    {NULL, "sim unknown.json -o a.flac", 1, "bogus_key"},
    {NULL, "sim absurd.json -o a.flac", 1, "duration"},
    {NULL, "sim negative.json -o a.flac", 1, "duration"},
    {NULL, "sim rate.json -o a.flac", 1, "sensors.fs"},
    {NULL, "sim level.json -o a.flac", 1, "adhesion.both[1]"},
    {NULL, "sim nosuch.json -o a.flac", 1, "nosuch.json"},
    {NULL, "sim adir -o a.flac", 1, "adir: is a folder"},
    {NULL, "sim --from ok.json -o a.flac", 1, "not the sidecar of a torsio trace"},
    {NULL, "sim --from trunc.json -o a.flac", 1, "malformed JSON"},
    {NULL, "sim --from dupkey.flac.json -o a.flac", 1, "duplicate key \"format\""},
    {NULL, "sim --from nul.json -o a.flac", 1, "NUL byte"},
    {NULL, "sim --from deep.json -o a.flac", 1, "nested too deeply"},
    {NULL, "sim --from badside.json -o a.flac", 1, "bogus_key"},
    /* sim: outputs */
    {NULL, "sim --from trace.wav.json -o trace.wav", 1,
     "the input trace.wav.json would be overwritten"},
    {NULL, "sim --from trace.wav.json -o ./sub/../trace.wav", 1,
     "trace.wav.json would be overwritten"},
    {NULL, "sim ok.json -o link.flac", 1, "ok.json would be overwritten"},
    {NULL, "sim --drive drive.wav.json -o drive.wav", 1, "drive.wav.json would be overwritten"},
    {NULL, "sim ok.flac.json -o ok.flac", 1, "the input ok.flac.json would be overwritten"},
    {NULL, "sim ok.json -o nodir/a.flac", 1, "cannot write into folder nodir"},
    {NULL, "sim ok.json -o dir.flac", 1, "dir.flac: is a folder"},
    /* drives */
    {NULL, "sim --drive nosuch_drive.json -o a.flac", 1, "nosuch_drive.json"},
    {NULL, "sim --drive baddrive.json -o a.flac", 1, "chain.bogus"},
    {NULL, "modes baddrive.json", 1, "chain.bogus"},
    {NULL, "modes adir", 1, "adir: is a folder"},
    {NULL, "modes trunc.json", 1, "trunc.json"},
    /* modes: options */
    {NULL, "modes --sweep dampnig", 2, "did you mean 'damping'"},
    {NULL, "modes --speed 0", 2, "out of range"},
    {NULL, "modes --f1 -30", 0, "depend on |f1| only"},
    {NULL, "modes --f1 30 --i1q 5000", 0, "beyond the drive's full torque at 30 Hz"},
    {NULL, "modes --creep 0.1 --damping 5", 2, "exclude each other"},
    {NULL, "modes --plot m.png", 2, "--sweep"},
    {NULL, "modes --sweep damping --plot m.jpg", 2, ".png, .svg or .pdf"},
    {NULL, "modes --sweep speed", 2, "needs --creep"},
    {NULL, "modes --jsn", 2, "did you mean '--json'"},
    {NULL, "modes --sweep wear --plot nodir/m.png", 1, "cannot write into folder nodir"},
    /* plot */
    {NULL, "plot", 2, "no output file"},
    {NULL, "plot trace.wav", 2, "no output file"},
    {NULL, "plot trace.wav -o fig.jpg", 2, ".png, .svg or .pdf"},
    {NULL, "plot nosuch.flac -o fig.png", 1, "nosuch"},
    {NULL, "plot trace.wav -o trace.wav.png --famly", 2, "did you mean '--family'"},
    {NULL, "plot trace.wav -o fig.png --from 50 --to 60", 1, "outside the trace"},
    {NULL, "plot trace.wav -o fig.png --from 0.3 --to 0.1", 2, "range is empty"},
    {NULL, "plot trace.wav -o fig.png --from abc", 2, "--from"},
    {NULL, "plot only_d.wav -o fig.png", 1, "none of the channels"},
    {NULL, "plot trace.wav -o fig.pdf --from -5 --to -1", 1, "outside the trace"},
    {NULL, "plot adir -o fig.png", 1, "adir: is a folder"},
    {NULL, "plot --family -j 0 -o fig.png", 2, "-j"},
    {NULL, "plot --family -j abc -o fig.png", 2, "-j"},
    {NULL, "plot cut.wav -o fig.png", 1, "sidecar cut.wav.json: No such file"},
    {NULL, "plot trace.wav -o nodir/fig.png", 1, "cannot write into folder nodir"},
    /* no gnuplot on PATH: said before any work, nothing written */
    {"env PATH=/nonexistent", "plot trace.wav -o fig.png", 1, "gnuplot is not installed"},
    {"env PATH=/nonexistent", "plot --family -o fig.png", 1, "gnuplot is not installed"},
    {"env PATH=/nonexistent", "modes --sweep wear --plot m.png", 1, "gnuplot is not installed"},
    {"env PATH=/nonexistent", "demo -o figs", 1, "--no-plots runs without them"},
    /* demo */
    {NULL, "demo extra", 2, "unexpected argument 'extra'"},
    {NULL, "demo -j abc", 2, "-j"},
    {NULL, "demo --seed=x", 2, "--seed"},
    {NULL, "demo --tarces", 2, "did you mean '--traces'"},
    {NULL, "demo -o plain.txt", 1, "plain.txt"},
    /* bench: options by torsio_getopt, the figures' folder checked before the run */
    {NULL, "bench acuracy adir", 2, "did you mean 'accuracy'"},
    {NULL, "bench speed --rnus 3", 2, "did you mean '--runs'"},
    {NULL, "bench accuracy adir --budget=-1", 2, "--budget must be a positive rate"},
    {NULL, "bench accuracy adir --plots nodir/figs", 1, "cannot write into folder nodir"},
    {NULL, "bench accuracy adir --plots plain.txt", 1, "plain.txt is not a folder"},
    /* detect (recordings) */
    {NULL, "detect", 2, "no input"},
    {NULL, "detect nosuch.wav", 1, "nosuch.wav"},
    {NULL, "detect adir", 1, "adir"},
    {NULL, "detect cut.wav", 1, "cut.wav"},
    {NULL, "detect nan.csv", 1, "NaN"},
    {NULL, "detect empty.csv", 1, "empty"},
    {NULL, "detect ragged.csv", 1, "ragged.csv"},
    /* CSV (RFC 4180, libcsv): each names the line and the column or byte */
    {NULL, "detect ragged.csv", 1, "line 3 has 1 fields, the header has 2: column 2 (\"i1q\")"},
    {NULL, "detect extra.csv", 1, "line 3 has 3 fields, the header has 2: column 3 is not in"},
    {NULL, "detect cell.csv", 1, "line 3, column 2 (\"i1q\"): empty cell"},
    {NULL, "detect crlf.csv", 1, "line 3, column 2 (\"i1q\"): empty cell"},
    {NULL, "detect stray.csv", 1, "line 3, byte 10 (column 2): stray double quote"},
    {NULL, "detect unclosed.csv", 1, "the quoted field opened in line 3 is not closed"},
    {NULL, "detect nulbyte.csv", 1, "line 3, byte 8: NUL byte"},
    {NULL, "detect dupcol.csv", 1, "column name \"i1q\" appears twice"},
    {NULL, "detect notnum.csv", 1, "line 3, column 2 (\"i1q\"): '8 60' is not a number"},
    /* the time column by its header's name (review15 finding 20: it said "time" for "t") */
    {NULL, "detect nott.csv", 1, "line 3, column 1 (\"t\"): 'foo' is not a number"},
    {NULL, "detect brk.csv", 1, "header column 2: the name contains a control character"},
    {NULL, "detect dir.csv", 1, "dir.csv is a directory"},
    {NULL, "detect mem.csv", 1, "line 1 cannot be read: Input/output error"},
    {NULL, "detect -", 2, "--rate"},
    {NULL, "detect x.f32", 2, "--rate"},
    {NULL, "detect trace.wav --bogus", 2, "--bogus"},
    {NULL, "detect trace.wav --rate abc", 2, "--rate"},
    {NULL, "detect trace.wav --channel nosuch", 1, "nosuch"},
    {NULL, "detect trace.wav extra.wav", 2, "one input only"},
    {"printf abc |", "detect - --rate 5000", 1, "not a whole frame"},
    {"cat nan.csv |", "detect - --rate 5000", 1, "stdin"},
};

static void fixtures(void)
{
    WRITE("ok.json", "{\"duration\": 0.3}");
    WRITE("ok.flac.json", "{\"duration\": 0.3}");
    WRITE("other.json", "{\"duration\": 0.3}");
    WRITE("trunc.json", "{\"duration\": 2,");
    WRITE("dupkey.flac.json", "{\"format\": \"torsio-trace\", \"format\": \"torsio-trace\", "
                              "\"scenario\": {\"duration\": 0.3}}");
    write_file("nul.json", "{\"duration\": 2\0}", 16);
    {
        static char deep[4001];
        for (int k = 0; k < 2000; k++) {
            deep[k] = '[';
            deep[2000 + k] = ']';
        }
        write_file("deep.json", deep, 4000);
    }
    WRITE("unknown.json", "{\"duration\": 2, \"bogus_key\": 1}");
    WRITE("absurd.json", "{\"duration\": 1e9}");
    WRITE("negative.json", "{\"duration\": -1}");
    WRITE("rate.json", "{\"sensors\": {\"fs\": 5e7}}");
    WRITE("level.json", "{\"adhesion\": {\"both\": [[0, 1], [1, 1.7]]}}");
    WRITE("badside.json", "{\"format\": \"torsio-trace\", \"scenario\": {\"bogus_key\": 1}}");
    WRITE("baddrive.json", "{\"chain\": {\"bogus\": 1}}");
    WRITE("plain.txt", "not a folder\n");
    WRITE("nan.csv", "t,i1q\n0,860\n0.0002,nan\n0.0004,860\n");
    WRITE("empty.csv", "");
    WRITE("ragged.csv", "t,i1q\n0,860\n0.0002\n0.0004,860\n");
    WRITE("extra.csv", "t,i1q\n0,860\n0.0002,860,1\n");
    WRITE("cell.csv", "t,i1q\n0,860\n0.0002,\n");
    WRITE("crlf.csv", "t,i1q\r\n0,860\r\n0.0002, \"\" \r\n");
    WRITE("stray.csv", "t,i1q\n0,860\n0.0002,86\"0\n");
    WRITE("unclosed.csv", "t,i1q\n0,860\n0.0002,\"860\n0.0004,860\n");
    write_file("nulbyte.csv", "t,i1q\n0,860\n0.0002,\0\n", 21);
    WRITE("dupcol.csv", "t,i1q,\"i1q\"\n0,860,860\n0.0002,860,860\n");
    WRITE("notnum.csv", "t,i1q\n0,860\n0.0002,8 60\n");
    WRITE("nott.csv", "t,i1q\n0,860\nfoo,bar\n");
    WRITE("brk.csv", "t,\"i1\nq\"\n0,860\n");
    mkdir(path("dir.csv"), 0777);
    if (symlink("/proc/self/mem", path("mem.csv")) != 0)
        perror("symlink");
    WRITE("x.f32", "\0\0\0\0");
    mkdir(path("adir"), 0777);
    mkdir(path("dir.flac"), 0777);
    mkdir(path("sub"), 0777);
    if (symlink("ok.json", path("link.flac.json")) != 0)
        perror("symlink");
    /* A valid drive file, and valid traces made by the program itself. */
    char args[512];
    snprintf(args, sizeof args, "modes --print-drive");
    if (run(NULL, args) != 0) {
        fprintf(stderr, "modes --print-drive failed: %s\n", err_text);
        exit(1);
    }
    {
        char cmd[9000];
        snprintf(cmd, sizeof cmd, "cp '%s' '%s'", out_file, path("drive.wav.json"));
        if (system(cmd) != 0)
            exit(1);
    }
    if (run(NULL, "sim --duration 0.3 --channels i1q,i1d,M_S,w_l,w_r,M_ref,M_M -o trace.wav") !=
            0 ||
        run(NULL, "sim --duration 0.3 --channels i1d -o only_d.wav") != 0) {
        fprintf(stderr, "fixture traces failed: %s\n", err_text);
        exit(1);
    }
    {
        /* a WAV cut inside its data chunk's header */
        FILE *f = fopen(path("trace.wav"), "rb");
        char head[40];
        size_t n = fread(head, 1, sizeof head, f);
        fclose(f);
        write_file("cut.wav", head, n);
    }
}

int main(void)
{
    const char *base = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/torsio-bad-XXXXXX", base && *base ? base : "/tmp");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    snprintf(out_file, sizeof out_file, "%s.out", dir);
    snprintf(err_file, sizeof err_file, "%s.err", dir);
    fixtures();
    /* link.flac's sidecar would be link.flac.json, a symbolic link to ok.json: same file, other
     * name (caught by st_dev/st_ino). ./sub/../trace.wav's sidecar is trace.wav.json by another
     * path. */
    size_t n = sizeof cases / sizeof cases[0];
    printf("%zu malformed-input cases\n", n);
    static snap before, after;
    for (size_t k = 0; k < n; k++) {
        const bad_case *c = &cases[k];
        before.n = after.n = 0;
        take(&before, "");
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        int rc = run(c->pre, c->args);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        double dt = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
        if (dt > 1.0)
            printf("slow case (%.1f s): torsio %s\n", dt, c->args);
        take(&after, "");
        const char *d = diff(&before, &after);
        CHECK(rc == c->code, "torsio %s: exit %d, want %d; stderr: %.500s", c->args, rc, c->code,
              err_text);
        CHECK(strstr(err_text, c->frag) != NULL, "torsio %s: stderr lacks \"%s\": %.500s", c->args,
              c->frag, err_text);
        CHECK(d[0] == '\0', "torsio %s: %s", c->args, d);
        CHECK(strstr(err_text, "Sanitizer") == NULL && strstr(err_text, "runtime error") == NULL,
              "torsio %s: sanitizer report: %.2000s", c->args, err_text);
        /* A restored fixture keeps the next case honest if this one changed it. */
        if (d[0] != '\0') {
            char cmd[9000];
            snprintf(cmd, sizeof cmd, "rm -rf '%s'/* && true", dir);
            if (system(cmd) != 0)
                break;
            fixtures();
        }
    }
    char cmd[14000];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' '%s' '%s'", dir, out_file, err_file);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return check_report();
}
