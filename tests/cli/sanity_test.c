/* Input sanity warnings (cli/sanity.h): each rule fires on the data it is meant for and stays
 * quiet on a plausible traction current; streaming in chunks gives the same verdict as one call;
 * and through the program, `torsio detect` warns on stderr and still exits 0. */
#include "check.h"
#include "cli_common.h"
#include "sanity.h"

#include <fcntl.h>

/* ---- stderr capture ---- */
static char captured[1 << 14];
static int saved_fd = -1;
static FILE *cap_file;

static void cap_begin(void)
{
    fflush(stderr);
    cap_file = tmpfile();
    saved_fd = dup(2);
    dup2(fileno(cap_file), 2);
}

static const char *cap_end(void)
{
    fflush(stderr);
    dup2(saved_fd, 2);
    close(saved_fd);
    rewind(cap_file);
    size_t n = fread(captured, 1, sizeof captured - 1, cap_file);
    captured[n] = '\0';
    fclose(cap_file);
    return captured;
}

static uint32_t rng = 12345;
static double urand(void) /* [-1, 1) */
{
    rng = rng * 1664525u + 1013904223u;
    return (double)(rng >> 8) / 8388608.0 - 1.0;
}

#define N 20000
static float x[N];

/* A plausible i1q: 860 A with a 53 Hz ripple of 15 A and 2 A of noise at 5 kHz. */
static void current(double scale)
{
    for (int i = 0; i < N; i++)
        x[i] =
            (float)(scale * (860.0 + 15.0 * sin(2.0 * M_PI * 53.0 * i / 5000.0) + 2.0 * urand()));
}

static int report(const char **text)
{
    torsio_sanity s;
    torsio_sanity_init(&s);
    torsio_sanity_feed(&s, x, N, 1);
    cap_begin();
    int k = torsio_sanity_report("test", "x", &s);
    *text = cap_end();
    return k;
}

int main(void)
{
    const char *t;
    current(1.0);
    CHECK(report(&t) == 0, "a plausible current warns: %s", t);

    current(1.0 / 1000.0); /* normalised to the ~1 kA full scale */
    CHECK(report(&t) == 1 && strstr(t, "never reaches 1 A") && strstr(t, "--scale"),
          "normalised current: %s", t);

    current(1.0);
    for (int i = 0; i < N; i++) /* ADC full scale at 870 A */
        if (x[i] > 870.0f)
            x[i] = 870.0f;
    CHECK(report(&t) == 1 && strstr(t, "clipped"), "clipped current: %s", t);

    /* Quantised to 1 A and slowly varying: values repeat, also at the top, without clipping. */
    for (int i = 0; i < N; i++)
        x[i] = (float)floor(860.0 + 5.0 * sin(2.0 * M_PI * 0.5 * i / 5000.0));
    CHECK(report(&t) == 0, "quantised slow current taken for clipped: %s", t);

    /* A raw stream shifted by one byte: bit patterns of neighbouring floats mixed. */
    current(1.0);
    {
        static unsigned char bytes[N * 4 + 4];
        memcpy(bytes + 1, x, sizeof x);
        memcpy(x, bytes, sizeof x);
    }
    CHECK(report(&t) >= 1 && strstr(t, "implausible") && strstr(t, "most of them"),
          "misaligned raw stream: %s", t);

    /* NaN samples are not data: a trace of NaN with a few small values is unscaled. */
    current(1e-3);
    for (int i = 0; i < N; i += 2)
        x[i] = NAN;
    CHECK(report(&t) == 1 && strstr(t, "never reaches"), "NaN mixed: %s", t);

    /* Chunked feeding = one call. */
    current(1.0);
    for (int i = 0; i < N; i++)
        if (x[i] > 870.0f)
            x[i] = 870.0f;
    {
        torsio_sanity a, b;
        torsio_sanity_init(&a);
        torsio_sanity_init(&b);
        torsio_sanity_feed(&a, x, N, 1);
        for (size_t i = 0; i < N;) {
            size_t m = 1 + (size_t)((urand() + 1.0) * 300.0);
            if (i + m > N)
                m = N - i;
            torsio_sanity_feed(&b, x + i, m, 1);
            i += m;
        }
        cap_begin();
        int ka = torsio_sanity_report("test", "x", &a);
        int kb = torsio_sanity_report("test", "x", &b);
        cap_end();
        CHECK(ka == kb && a.clip_hi == b.clip_hi && a.runs_hi == b.runs_hi && a.n == b.n,
              "chunked: %d/%d warnings, %lld/%lld clipped", ka, kb, (long long)a.clip_hi,
              (long long)b.clip_hi);
    }
    /* Stride: channel 1 of 2 interleaved. */
    {
        static float two[2 * N];
        current(1.0);
        for (int i = 0; i < N; i++) {
            two[2 * i] = 1e-4f; /* a channel that is not the current */
            two[2 * i + 1] = x[i];
        }
        torsio_sanity s;
        torsio_sanity_init(&s);
        torsio_sanity_feed(&s, two + 1, N, 2);
        cap_begin();
        int k = torsio_sanity_report("test", "x", &s);
        cap_end();
        CHECK(k == 0 && s.n == N && s.max_abs > 800.0, "stride 2: %d warnings, max %g", k,
              s.max_abs);
    }

    /* Audio headers and channel names. */
    const char *kind = NULL;
    CHECK(torsio_sanity_audio_magic("RIFF\x24\0\0\0WAVE", 12, &kind) && strcmp(kind, "WAV") == 0,
          "RIFF");
    CHECK(torsio_sanity_audio_magic("fLaC", 4, &kind) && strcmp(kind, "FLAC") == 0, "fLaC");
    {
        float f = 860.25f;
        CHECK(!torsio_sanity_audio_magic(&f, 4, &kind), "a float sample taken for a header");
    }
    cap_begin();
    int w1 = torsio_sanity_channel("test", "f", "mu_l");
    int w2 = torsio_sanity_channel("test", "f", "i1q");
    int w3 = torsio_sanity_channel("test", "f", "speed_motor");
    int w4 = torsio_sanity_channel("test", "f", "ia");
    int w5 = torsio_sanity_channel("test", "f", "M_S");
    t = cap_end();
    CHECK(w1 == 1 && w2 == 0 && w3 == 1 && w4 == 0 && w5 == 1, "channels %d%d%d%d%d: %s", w1, w2,
          w3, w4, w5, t);
    CHECK(strstr(t, "'mu_l' is not a current") != NULL, "mu_l message: %s", t);

    /* Through the program: warnings on stderr, exit 0. */
    if (cli_mkdir("sanity") != 0)
        return 1;
    {
        FILE *f = fopen(test_path("small.csv"), "w");
        fprintf(f, "t,i1q\n");
        for (int i = 0; i < 15000; i++)
            fprintf(f, "%.6f,%.6f\n", i / 5000.0,
                    0.86 + 0.015 * sin(2.0 * M_PI * 53.0 * i / 5000.0) + 0.002 * urand());
        fclose(f);
    }
    int rc = cli_run(NULL, "small.csv");
    CHECK(rc == 0 && strstr(cli_errtxt, "warning") && strstr(cli_errtxt, "--scale"),
          "unscaled CSV: exit %d, %s", rc, cli_errtxt);
    rc = cli_run(NULL, "small.csv --scale 1000"); /* the CSV reader applies --scale */
    CHECK(rc == 0 && !strstr(cli_errtxt, "warning"), "scaled CSV warns: exit %d, %s", rc,
          cli_errtxt);
    {
        /* A 16-bit WAV normalised to a 1 kA full scale, as a data logger writes it. */
        SF_INFO info = {
            .samplerate = 5000, .channels = 1, .format = SF_FORMAT_WAV | SF_FORMAT_PCM_16};
        SNDFILE *sf = sf_open(test_path("norm.wav"), SFM_WRITE, &info);
        current(1.0 / 1000.0);
        sf_write_float(sf, x, N);
        sf_close(sf);
    }
    rc = cli_run(NULL, "norm.wav");
    CHECK(rc == 0 && strstr(cli_errtxt, "never reaches 1 A"), "normalised WAV: exit %d, %s", rc,
          cli_errtxt);
    rc = cli_run(NULL, "norm.wav --scale 1000");
    CHECK(rc == 0 && !strstr(cli_errtxt, "warning"), "scaled WAV warns: exit %d, %s", rc,
          cli_errtxt);
    {
        /* A float WAV piped into raw input. */
        SF_INFO info = {
            .samplerate = 5000, .channels = 1, .format = SF_FORMAT_WAV | SF_FORMAT_FLOAT};
        SNDFILE *sf = sf_open(test_path("x.wav"), SFM_WRITE, &info);
        current(1.0);
        sf_write_float(sf, x, N);
        sf_close(sf);
    }
    rc = cli_run("cat x.wav", "- --rate 5000");
    CHECK(strstr(cli_errtxt, "WAV header") != NULL, "WAV piped raw: exit %d, %s", rc, cli_errtxt);
    rc = cli_run(NULL, "x.wav");
    CHECK(rc == 0 && !strstr(cli_errtxt, "warning"), "the same WAV by name warns: %s", cli_errtxt);
    cli_rmdir();
    return check_report();
}
