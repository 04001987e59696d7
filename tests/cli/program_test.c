/* `torsio detect` as a program: the readers through the real executable (WAV + sidecar, FLAC,
 * CSV, raw float32 on stdin through a pipe), --help, and a table of malformed inputs and usage
 * errors, each checked for its exit status (1 bad data, 2 usage), a message on stderr that names
 * the problem, nothing on stdout, and no plot or temporary file left behind. */
#define _POSIX_C_SOURCE 200809L
#include "check.h"
#include "cli_common.h"

#include <sys/stat.h>

static int have_det; /* the detector library is linked into torsio */

/* A float WAV header announcing nch channels and `frames` frames, with that much zero data. */
static void write_wav_header(const char *name, unsigned nch, unsigned frames)
{
    FILE *f = fopen(test_path(name), "wb");
    unsigned data = 4u * nch * frames;
    unsigned char h[44];
    memcpy(h, "RIFF", 4);
    unsigned v[] = {36u + data};
    memcpy(h + 4, v, 4); /* the hosts this runs on are little endian, as is WAV */
    memcpy(h + 8, "WAVEfmt ", 8);
    unsigned fmtlen = 16, rate = 5000, brate = 5000u * 4u * nch;
    unsigned short tag = 3, ch = (unsigned short)nch, align = (unsigned short)(4u * nch), bits = 32;
    memcpy(h + 16, &fmtlen, 4);
    memcpy(h + 20, &tag, 2);
    memcpy(h + 22, &ch, 2);
    memcpy(h + 24, &rate, 4);
    memcpy(h + 28, &brate, 4);
    memcpy(h + 32, &align, 2);
    memcpy(h + 34, &bits, 2);
    memcpy(h + 36, "data", 4);
    memcpy(h + 40, &data, 4);
    fwrite(h, 1, 44, f);
    for (unsigned i = 0; i < data && i < (1u << 22); i++)
        fputc(0, f);
    fclose(f);
}

static void copy_prefix(const char *from, const char *to, double frac)
{
    FILE *in = fopen(test_path(from), "rb");
    fseek(in, 0, SEEK_END);
    long n = ftell(in);
    fseek(in, 0, SEEK_SET);
    long keep = (long)((double)n * frac);
    char *b = malloc((size_t)n);
    size_t got = fread(b, 1, (size_t)n, in);
    fclose(in);
    FILE *out = fopen(test_path(to), "wb");
    fwrite(b, 1, (size_t)keep < got ? (size_t)keep : got, out);
    fclose(out);
    free(b);
}

static void setup(void)
{
    const double fs = 5000.0;
    const long n = 10000; /* 2 s */
    float *v = malloc((size_t)n * 3 * sizeof *v);
    for (long k = 0; k < n; k++) {
        v[3 * k] = (float)(320.0 + 0.5 * cli_gauss());
        v[3 * k + 1] = (float)cli_i1q(k, fs, 0);
        v[3 * k + 2] = 860.0f;
    }
    const char *names[] = {"i1d", "i1q", "i1q_ref"};
    cli_write_trace("good.wav", v, 3, n, 5000, names, 2048.0);
    cli_write_trace("nosc.wav", v, 3, n, 5000, NULL, 2048.0); /* no sidecar */
    /* FLAC, 24 bit, with a sidecar scale */
    SF_INFO in;
    memset(&in, 0, sizeof in);
    in.samplerate = 5000;
    in.channels = 3;
    in.format = SF_FORMAT_FLAC | SF_FORMAT_PCM_24;
    SNDFILE *f = sf_open(test_path("good.flac"), SFM_WRITE, &in);
    float *b = malloc((size_t)n * 3 * sizeof *b);
    for (long i = 0; i < 3 * n; i++)
        b[i] = v[i] / 2048.0f;
    sf_writef_float(f, b, n);
    sf_close(f);
    cli_write_text("good.json.tmpl", ""); /* a file name that is not a sidecar */
    remove(test_path("good.json.tmpl"));
    FILE *s = fopen(test_path("good.json"), "r");
    char side[2048];
    size_t sl = fread(side, 1, sizeof side - 1, s);
    side[sl] = '\0';
    fclose(s);
    /* good.flac shares good.json, as out.flac -> out.json */

    /* CSV with a time column, 2 s */
    FILE *c = fopen(test_path("good.csv"), "w");
    fprintf(c, "t,i1q,i1d\n");
    for (long k = 0; k < n; k++)
        fprintf(c, "%.4f,%g,%g\n", (double)k / fs, v[3 * k + 1], v[3 * k]);
    fclose(c);
    /* Raw float32, 2 channels */
    FILE *r = fopen(test_path("good.f32"), "wb");
    for (long k = 0; k < n; k++) {
        cli_put_f32(r, v[3 * k + 1]);
        cli_put_f32(r, v[3 * k]);
    }
    fclose(r);

    /* Malformed inputs */
    cli_write_text("text.wav", "this is not audio\n");
    cli_write_text("empty.wav", "");
    write_wav_header("zero.wav", 1, 0);
    write_wav_header("ch0.wav", 0, 100);
    write_wav_header("chhuge.wav", 60000, 1);
    copy_prefix("good.wav", "cut.wav", 0.5);
    copy_prefix("good.flac", "cut.flac", 0.5);
    v[3 * 777 + 1] = INFINITY;
    cli_write_trace("inf.wav", v, 3, n, 5000, names, 1.0);
    v[3 * 777 + 1] = 860.0f;
    /* raw float32 (channels without names): one NaN alone at 500, a run of 10 at 2000 */
    r = fopen(test_path("nan.f32"), "wb");
    for (long k = 0; k < n; k++)
        cli_put_f32(r, k == 500 || (k >= 2000 && k < 2010) ? NAN : 860.0f);
    fclose(r);
    r = fopen(test_path("nan1.f32"), "wb"); /* one NaN alone */
    for (long k = 0; k < n; k++)
        cli_put_f32(r, k == 500 ? NAN : 860.0f);
    fclose(r);
    {
        float *nv = malloc((size_t)n * 3 * sizeof *nv);
        for (long k = 0; k < 3 * n; k++)
            nv[k] = NAN;
        cli_write_trace("allnan.wav", nv, 3, n, 5000, names, 1.0);
        free(nv);
    }
    c = fopen(test_path("nan.csv"), "w");
    fprintf(c, "time,i1q\n");
    for (long k = 0; k < 3000; k++)
        fprintf(c, "%.4f,%s\n", (double)k / fs, k == 1234 ? "nan" : "860");
    fclose(c);
    cli_write_text("rag.csv", "t,i1q\n0,860\n0.0002,860,1\n");
    cli_write_text("nn.csv", "t,i1q\n0,860\n0.0002,8x60\n");
    /* a decimal comma is read (round 16); a file mixing it with points is not */
    cli_write_text("dcomma.csv", "t;i1q\n0,0000;860,5\n0.0002;860.5\n");
    cli_write_text("nohdr.csv", "0,860\n0.0002,860\n");
    cli_write_text("notime.csv", "i1q\n860\n860\n");
    c = fopen(test_path("jitter.csv"), "w");
    fprintf(c, "t,i1q\n");
    for (long k = 0; k < 2000; k++)
        fprintf(c, "%.6f,860\n", (double)k / fs + (k == 1500 ? 0.0001 : 0.0));
    fclose(c);
    cli_write_trace("badsc.wav", v, 3, 100, 5000, NULL, 1.0);
    cli_write_text("badsc.json",
                   "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"i1q\",}]}");
    cli_write_trace("mism.wav", v, 3, 100, 5000, NULL, 1.0);
    cli_write_text("mism.json", "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"i1q\"}]}");
    cli_write_trace("scdrv.wav", v, 3, 100, 5000, NULL, 1.0);
    cli_write_text("scdrv.json", "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"a\"},"
                                 "{\"name\":\"i1q\"},{\"name\":\"c\"}],\"drive\":{\"base\":"
                                 "\"default\",\"r_w\":-1}}");
    cli_write_trace("worn.wav", v, 3, n, 5000, NULL, 2048.0);
    cli_write_text("worn.json", "{\"format\":\"torsio-trace\",\"channels\":[{\"name\":\"i1d\","
                                "\"scale\":2048},{\"name\":\"i1q\",\"scale\":2048},{\"name\":"
                                "\"ref\",\"scale\":2048}],\"drive\":{\"base\":\"worn\"}}");
    cli_write_text("bad_drive.json", "{\"base\":\"default\",\"no_such_key\":1}");
    mkdir(test_path("adir"), 0777);
    free(v);
    free(b);
}

typedef struct bad_case {
    const char *what, *pre, *args;
    int code;
    const char *needle;
    int needs_det; /* the message comes from the detector's create */
} bad_case;

static const bad_case bad[] = {
    {"missing file", NULL, "nothere.wav", 1, "No such file", 0},
    {"a directory", NULL, "adir", 1, "is a directory", 0},
    {"text as .wav", NULL, "text.wav", 1, "not a readable audio file", 0},
    {"empty .wav", NULL, "empty.wav", 1, "not a readable audio file", 0},
    {"0 frames", NULL, "zero.wav", 1, "no samples", 0},
    {"0 channels", NULL, "ch0.wav", 1, "ch0.wav", 0},
    {"60000 channels", NULL, "chhuge.wav", 1, "chhuge.wav", 0},
    {"truncated WAV", NULL, "cut.wav", 1, "truncated", 0},
    {"truncated FLAC", NULL, "cut.flac --no-sidecar", 1,
     "cut.flac: truncated or damaged: read error after", 0},
    {"ragged CSV row", NULL, "rag.csv", 1, "line 3 has 3 fields, the header has 2", 0},
    {"non-numeric CSV field", NULL, "nn.csv", 1, "'8x60' is not a number", 0},
    {"CSV without header", NULL, "nohdr.csv", 1, "header line", 0},
    {"CSV without time or rate", NULL, "notime.csv", 1, "pass --rate", 0},
    {"non-uniform time", NULL, "jitter.csv", 1, "non-uniform time column", 0},
    {"--rate against the time column", NULL, "good.csv --rate 4000", 1,
     "--rate 4000 Hz, but the time column \"t\" says 5000 Hz", 0},
    {"malformed sidecar", NULL, "badsc.wav", 1, "badsc.json: malformed JSON", 0},
    {"sidecar channel count", NULL, "mism.wav", 1, "lists 1 channels, the audio file has 3", 0},
    {"channel name not found", NULL, "good.wav --channel iq", 1,
     "channel \"iq\" not found in good.wav (channels: i1d, i1q, i1q_ref)", 0},
    {"name without sidecar", NULL, "nosc.wav --channel i1q", 1, "no channel names", 0},
    {"channel index out of range", NULL, "good.wav --channel 3", 1, "channel index 3 out of range",
     0},
    {"--d-channel not found", NULL, "good.csv --d-channel id", 1, "--d-channel: channel \"id\"", 0},
    {"--reference out of range", NULL, "good.csv --reference 9", 1, "--reference: channel index 9",
     0},
    {"--phases not found", NULL, "good.csv --phases ia,ib,ic", 1, "--phases: channel \"ia\"", 0},
    {"--phases with a channel twice", NULL, "good.csv --phases i1q,i1d,i1q", 1,
     "\"i1q\" and \"i1q\" are the same channel (0)", 0},
    {"--phases on raw without --channels", NULL, "good.f32 --rate 5000 --phases 0,1", 1,
     "raw float32 frames need --channels K", 0},
    {"decimal comma and point in one CSV", NULL, "dcomma.csv", 1,
     "'0.0002' has a decimal point, the numbers before a decimal comma", 0},
    {"bad drive", NULL, "good.csv --drive bad_drive.json", 1, "no_such_key", 0},
    {"bad drive in the sidecar", NULL, "scdrv.wav", 1, "the sidecar's \"drive\"", 0},
    {"missing drive", NULL, "good.csv --drive none.json", 1, "none.json", 0},
    {"rate too low for the band", NULL, "notime.csv --rate 100", 1, "sample rate 100 Hz", 1},
    {"raw stdin without --rate", "cat good.f32", "- --channels 2", 2, "--rate HZ is required", 0},
    {"raw stdin cut mid-frame", "head -c 4099 good.f32", "- --rate 5000 --channels 2", 1,
     "truncated: 3 bytes", 0},
    {"raw stdin empty", "printf ''", "- --rate 5000", 1, "no samples", 0},
    {"raw file without rate", NULL, "good.f32", 2, "--rate HZ is required", 0},
    {"raw file with rate 0", NULL, "good.f32 --rate 0", 2, "want a sample rate in (0, 10 MHz]", 0},
    {"file with rate 0", NULL, "good.wav --rate 0", 2, "want a sample rate in (0, 10 MHz]", 0},
    {"negative rate", NULL, "good.csv --rate -5", 2, "want a sample rate in (0, 10 MHz]", 0},
    {"rate above 10 MHz", NULL, "good.csv --rate 1e12", 2, "want a sample rate in (0, 10 MHz]", 0},
    {"rate not a number", NULL, "good.csv --rate fast", 2, "'fast' is not a finite number", 0},
    {"no input", NULL, "", 2, "no input", 0},
    {"two inputs", NULL, "good.csv good.wav", 2, "one input only", 0},
    {"unknown option", NULL, "good.csv --frobnicate", 2, "unknown option '--frobnicate'", 0},
    {"option without value", NULL, "good.csv --channel", 2, "--channel needs a value", 0},
    {"--min-axle with --min-amp", NULL, "good.csv --min-axle 5 --min-amp 1", 2, "exclude", 0},
    {"--phases with one channel", NULL, "good.csv --phases i1q", 2, "two or three", 0},
    {"--phases with --channel", NULL, "good.csv --phases a,b --channel 0", 2, "replaces", 0},
    {"--braking without --phases", NULL, "good.csv --braking", 2, "--braking is for --phases only",
     0},
    {"--channels on a file", NULL, "good.csv --channels 2", 2, "raw float32 input only", 0},
    {"--plot not a figure format", NULL, "good.csv --plot out.txt", 2, ".png, .svg or .pdf", 0},
    {"--plot into a missing folder", NULL, "good.csv --plot nodir/p.png", 1,
     "--plot: cannot write nodir/p.png: No such file", 0},
    {"false-alarm target out of range", NULL, "good.csv --false-alarm -1", 2, "detector:", 1},
    {"--lines not a number", NULL, "good.csv --lines 50,abc", 2,
     "--lines: 'abc' is not a frequency > 0 in Hz", 0},
    {"--lines negative", NULL, "good.csv --lines=-50", 2, "is not a frequency > 0", 0},
    {"--lines empty item", NULL, "good.csv --lines 50,,150", 2, "separated by commas", 0},
    {"--lines too many", NULL, "good.csv --lines 1,2,3,4,5,6,7,8,9", 2, "at most 8 lines", 0},
    {"--lines above Nyquist", NULL, "good.csv --lines 50,3000", 2,
     "--lines: 3000 Hz is not below half the sample rate (2500 Hz)", 1},
};

static void test_bad(void)
{
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        const bad_case *b = &bad[i];
        if (b->needs_det && !have_det) {
            printf("SKIP %s (no detector in this build)\n", b->what);
            continue;
        }
        char args[1024];
        snprintf(args, sizeof args, "%s%s", b->args,
                 strstr(b->args, "--plot") || !*b->args ? "" : " --plot bad.png");
        int code = cli_run(b->pre, args);
        CHECK(code == b->code, "%s: exit %d, want %d (stderr: %s)", b->what, code, b->code,
              cli_errtxt);
        CHECK(cli_contains(cli_errtxt, b->needle), "%s: stderr lacks '%s': %s", b->what, b->needle,
              cli_errtxt);
        CHECK(strstr(cli_errtxt, "torsio detect: ") == cli_errtxt, "%s: message format: %s",
              b->what, cli_errtxt);
        if (!b->pre)
            CHECK(cli_out[0] == '\0', "%s: partial output on stdout: %.200s", b->what, cli_out);
        CHECK(access(test_path("bad.png"), F_OK) != 0, "%s: plot left behind", b->what);
        CHECK(!cli_tmp_left(), "%s: temporary file left behind", b->what);
        printf("ok   %-34s exit %d: %.160s", b->what, code, cli_errtxt);
        if (!strchr(cli_errtxt, '\n'))
            putchar('\n');
    }
}

/* Non-finite samples are gaps (issue 7): named on stderr, the run goes on and reports. */
static void test_gaps(void)
{
    static const struct {
        const char *args, *needle;
    } g[] = {{"inf.wav", "sample 777 of channel 1 (\"i1q\") is infinite: a gap"},
             {"nan.csv", "sample 1234 of channel 0 (\"i1q\") is NaN: a gap"}};
    for (size_t i = 0; i < sizeof g / sizeof g[0]; i++) {
        int code = cli_run(NULL, g[i].args);
        CHECK(code == 0, "%s: exit %d (stderr: %s)", g[i].args, code, cli_errtxt);
        CHECK(cli_contains(cli_errtxt, g[i].needle), "%s: stderr lacks '%s': %s", g[i].args,
              g[i].needle, cli_errtxt);
        CHECK(cli_contains(cli_errtxt, "held like a single glitch"), "%s: no summary: %s",
              g[i].args, cli_errtxt);
        CHECK(strncmp(cli_out, "phase,id,kind", 13) == 0, "%s: no events table: %.100s", g[i].args,
              cli_out);
        printf("ok   gap in %-26s exit %d\n", g[i].args, code);
    }
    /* review15 finding 19: a channel without a name is named by its index alone (not '("")'); a
     * bad sample alone is held like a glitch, in no gap ("1 ... in 0 gaps" read as a
     * contradiction); a WAV of nothing but NaN is not called a misaligned raw stream */
    int code = cli_run(NULL, "nan.f32 --rate 5000");
    CHECK(code == 0 && cli_contains(cli_errtxt, "sample 500 of channel 0 is NaN: a gap") &&
              cli_contains(cli_errtxt, "sample 2000 of channel 0 is NaN") &&
              cli_contains(cli_errtxt, "in 1 gap;") && !cli_contains(cli_errtxt, "(\"\")"),
          "nan.f32: exit %d: %s", code, cli_errtxt);
    code = cli_run(NULL, "nan1.f32 --rate 5000");
    CHECK(code == 0 && cli_contains(cli_errtxt, "each alone: held like a single glitch") &&
              !cli_contains(cli_errtxt, "in 0 gaps"),
          "nan1.f32: exit %d: %s", code, cli_errtxt);
    code = cli_run(NULL, "allnan.wav");
    CHECK(code == 1 && cli_contains(cli_errtxt, "not a recording of currents") &&
              !cli_contains(cli_errtxt, "raw stream"),
          "allnan.wav: exit %d: %s", code, cli_errtxt);
    printf("ok   unnamed channel, single bad sample, all-NaN WAV\n");
}

static void test_good(void)
{
    int code = cli_run(NULL, "--help");
    CHECK(code == 0 && strstr(cli_out, "usage: torsio detect") &&
              strstr(cli_out, "phase,id,kind,start,end"),
          "--help: exit %d", code);
    if (!have_det) {
        printf("SKIP good-input runs: the detector is not in this build (%s)\n", cli_errtxt);
        return;
    }
    const char *hdr = "phase,id,kind,start,end,t_start,t_end,onset,t_onset,freq_hz,amp_A,"
                      "axle_kNm,zeta,growth_per_s,confidence,stationary,unexplained,loop_open\n";
    static const struct {
        const char *what, *pre, *args, *stderr_has;
    } good[] = {
        {"WAV + sidecar, i1q by default", NULL, "good.wav",
         "10000 frames at 5000 Hz (2.000 s), "
         "i1q from i1q"},
        {"WAV + sidecar, with i1d and i1q*", NULL,
         "good.wav --channel i1q --d-channel i1d --reference 2", "i1q from i1q"},
        {"FLAC 24 bit + sidecar", NULL, "good.flac", "(FLAC): 10000 frames"},
        {"WAV without sidecar, --scale", NULL, "nosc.wav --channel 1 --scale 2048", "10000 frames"},
        {"CSV with time column", NULL, "good.csv", "(CSV): 10000 frames at 5000 Hz"},
        {"CSV, --json", NULL, "good.csv --json", "10000 frames"},
        {"raw file", NULL, "good.f32 --rate 5000 --channels 2", "(raw float32): 10000 frames"},
        {"raw stdin, live", "cat good.f32", "- --rate 5000 --channels 2", "stdin"},
        {"drive from the sidecar", NULL, "worn.wav", "(drive: sidecar)"},
        {"--drive over the sidecar's", NULL, "worn.wav --drive default", "(drive: default)"},
        {"known lines", NULL, "good.csv --lines 50,150", "10000 frames"},
    };
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
        code = cli_run(good[i].pre, good[i].args);
        CHECK(code == 0, "%s: exit %d: %s", good[i].what, code, cli_errtxt);
        CHECK(strstr(cli_errtxt, good[i].stderr_has), "%s: stderr '%s' lacks '%s'", good[i].what,
              cli_errtxt, good[i].stderr_has);
        if (strstr(good[i].args, "--json"))
            CHECK(cli_out[0] == '\0' || cli_out[0] == '{', "%s: JSON Lines: %.100s", good[i].what,
                  cli_out);
        else
            CHECK(strncmp(cli_out, hdr, strlen(hdr)) == 0, "%s: CSV header: %.200s", good[i].what,
                  cli_out);
        printf("ok   %-34s exit %d: %s", good[i].what, code, cli_errtxt);
    }
    /* A plot appears whole, and nothing else is left. */
    remove(test_path("p.png"));
    code = cli_run(NULL, "good.wav --plot p.png");
    struct stat st;
    CHECK(code == 0 && stat(test_path("p.png"), &st) == 0 && st.st_size > 1000,
          "--plot writes a PNG: exit %d: %s", code, cli_errtxt);
    CHECK(!cli_tmp_left(), "--plot: temporaries removed");
}

int main(void)
{
    if (cli_mkdir("cli") != 0)
        return 1;
    setup();
    /* Is the detector linked? The command says so after checking the input. */
    cli_run(NULL, "good.csv");
    have_det = strstr(cli_errtxt, "not part of this build") == NULL; /* older builds */
    test_good();
    test_bad();
    test_gaps();
    cli_rmdir();
    return check_report();
}
