/* The torsio program's sim, plot and demo subcommands on good and bad input: --help exits 0,
 * unknown options exit 2 with the usage, bad files exit non-zero with a message naming the
 * problem and leave no output behind, a short simulation writes a trace that plot draws.
 * argv[1]: the torsio executable; argv[2]: a scratch directory. */
#include "check.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static const char *exe, *dir;
static char err_text[8192];

static int run(const char *args)
{
    char cmd[4096], errf[1024];
    snprintf(errf, sizeof errf, "%s/stderr.txt", dir);
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' %s > /dev/null 2> '%s'", dir, exe, args, errf);
    int st = system(cmd);
    err_text[0] = '\0';
    FILE *f = fopen(errf, "r");
    if (f) {
        size_t n = fread(err_text, 1, sizeof err_text - 1, f);
        err_text[n] = '\0';
        fclose(f);
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static int exists(const char *name)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    return access(p, F_OK) == 0;
}

static void write_file(const char *name, const char *text)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "w");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

static void expect(const char *args, int code, const char *needle)
{
    int rc = run(args);
    CHECK(rc == code, "torsio %s: exit %d, want %d; stderr: %s", args, rc, code, err_text);
    if (needle)
        CHECK(strstr(err_text, needle) != NULL, "torsio %s: stderr lacks '%s': %s", args, needle,
              err_text);
}
#define EXPECT expect

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: sim_cli TORSIO DIR\n");
        return 2;
    }
    exe = argv[1];
    dir = argv[2];
    mkdir(dir, 0777);
    static const char *const old[] = {
        "x.flac",      "x.flac.json", "x.wav",       "x.png",       "y.flac",       "y.flac.json",
        "y.aux1.flac", "y.aux2.flac", "y.aux3.flac", "y.aux4.flac", "fam.png",      "m.png",
        "x.mp3",       "simfam.png",  "z.png",       "ph.flac",     "ph.flac.json", "ph.aux1.flac"};
    for (size_t k = 0; k < sizeof old / sizeof old[0]; k++) {
        char p[1024];
        snprintf(p, sizeof p, "%s/%s", dir, old[k]);
        remove(p);
    }
    EXPECT("sim --help", 0, NULL);
    EXPECT("plot --help", 0, NULL);
    EXPECT("demo --help", 0, NULL);
    EXPECT("sim --bogus -o x.flac", 2, "usage");
    EXPECT("plot --bogus", 2, "usage");
    EXPECT("demo --bogus", 2, "usage");
    EXPECT("plot", 2, NULL);
    EXPECT("sim", 2, "-o");
    EXPECT("sim -o x.mp3", 2, ".flac or .wav");
    CHECK(!exists("x.mp3"), "x.mp3 written");
    EXPECT("sim --level 1.5 -o x.flac", 2, "--level");
    EXPECT("sim --level nan -o x.flac", 2, "--level");
    EXPECT("sim --seed -3 -o x.flac", 2, "--seed");
    write_file("bad.json", "{\"duration\": 2,");
    EXPECT("sim bad.json -o x.flac", 1, "malformed");
    write_file("unknown.json", "{\"duration\": 2, \"bogus_key\": 1}");
    EXPECT("sim unknown.json -o x.flac", 1, "bogus_key");
    write_file("level.json", "{\"adhesion\": {\"both\": [[0, 1], [1, 1.7]]}}");
    EXPECT("sim level.json -o x.flac", 1, "adhesion.both[1]");
    write_file("level_r.json", "{\"adhesion\": {\"right\": [[0, 1], [1, -0.2]]}}");
    EXPECT("sim level_r.json -o x.flac", 1, "adhesion.right[1]");
    write_file("neg.json", "{\"duration\": -1}");
    EXPECT("sim neg.json -o x.flac", 1, "duration");
    write_file("rate.json", "{\"sensors\": {\"fs\": 5e7}}");
    EXPECT("sim rate.json -o x.flac", 1, "sensors.fs");
    EXPECT("sim no-such-file.json -o x.flac", 1, "no-such-file.json");
    write_file("budget.json", "{\"duration\": 0.5, \"solver\": {\"max_step\": 1e-7}}");
    EXPECT("sim budget.json -o x.flac", 1, "solver failed at t = ");
    EXPECT("sim --drive no-such-drive.json -o x.flac", 1, "no-such-drive.json");
    CHECK(!exists("x.flac") && !exists("x.flac.json"), "output left behind after failures");
    EXPECT("sim --duration 0.4 --channels i1q,M_S,w_l,w_r,M_ref,M_M -o x.wav", 0, NULL);
    CHECK(exists("x.wav") && exists("x.wav.json"), "x.wav / x.wav.json missing");
    EXPECT("sim --duration 0.4 -o y.flac", 0, NULL);
    CHECK(exists("y.flac") && exists("y.aux1.flac") && exists("y.flac.json"), "y.flac set missing");
    EXPECT("plot x.wav -o x.png", 0, NULL);
    EXPECT("plot x.wav -o z.png --from 0.1 --to 0.3", 0, NULL);
    CHECK(exists("z.png"), "z.png missing");
    EXPECT("plot x.wav -o z.png --from abc", 2, "--from");
    CHECK(exists("x.png"), "x.png missing");
    EXPECT("plot x.wav y.flac --family -o fam.png", 0, NULL);
    CHECK(exists("fam.png"), "fam.png missing");
    EXPECT("plot --family --seed 3 -o simfam.png", 0, NULL);
    CHECK(exists("simfam.png"), "simfam.png missing");
    EXPECT("plot x.wav -o x.jpg", 2, ".png");
    EXPECT("plot missing.flac -o m.png", 1, "missing");
    /* The optional phase currents: listed, written after the other channels (here into the
     * extra file ph.aux1.flac), and torsio detect --phases reads them from there. */
    EXPECT("sim --duration 2 --channels i1q,i1d,i1q_ref,i1d_ref,omega_R_meas,v,M_S,f1,i1a,i1b,i1c "
           "-o ph.flac",
           0, NULL);
    CHECK(exists("ph.aux1.flac"), "phase currents not in ph.aux1.flac");
    EXPECT("detect ph.flac --phases i1a,i1b,i1c", 0, "i1q from the phases' PLL");
    EXPECT("detect ph.flac --phases i1a,i1b", 0, "i1q from the phases' PLL");
    EXPECT("sim --duration 1 --channels i1q,i1x -o ph2.flac", 2, "unknown channel 'i1x'");
    CHECK(!exists("m.png"), "m.png written");
    return check_report();
}
