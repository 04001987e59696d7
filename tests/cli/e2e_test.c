/* End to end through the real program: a synthesised recording of i1q as docs/model.md §5 describes it
 * (860 A, 0.5 A rms white noise, 12-bit ADC over +-2048 A, 5 kHz, 16 s) with a 53 Hz oscillation
 * growing at 2/s from 0.02 A at 6 s to 2 A (about 47 kN m at 0.043 A per kN m) until 11 s must
 * give a torsion event inside the oscillation, at the mode's frequency; the same recording without
 * the oscillation must give no event at all. Also: the same signal piped live as raw float32 gives
 * a "raised" row before its "cleared" row; --json gives the same events; --plot writes a PNG with
 * the sidecar's labels; phase currents of the same drive through --phases give the torsion event
 * too. */
#define _POSIX_C_SOURCE 200809L
#include "check.h"
#include "cli_common.h"

#include <sys/stat.h>

#define FS 5000.0
#define N  80000L

/* Count the data rows of a kind (and optionally a phase) in CSV output; the first torsion row's
 * start time and frequency. */
static int count_rows(const char *out, const char *phase, const char *kind, double *t_start,
                      double *t_end, double *freq)
{
    int n = 0;
    const char *p = strchr(out, '\n'); /* skip the header */
    while (p && *++p) {
        char ph[16], kd[16];
        unsigned long long id;
        long long s, e;
        double ts, te = -1, f = 0;
        char rest[512];
        if (sscanf(p, "%15[^,],%llu,%15[^,],%lld,%lld,%lf,%511[^\n]", ph, &id, kd, &s, &e, &ts,
                   rest) == 7 &&
            (!phase || strcmp(ph, phase) == 0) && strcmp(kd, kind) == 0) {
            /* rest: t_end,onset,t_onset,freq_hz,... (t_end empty while raised) */
            char *c = rest;
            if (*c != ',')
                te = strtod(c, &c);
            c = strchr(c + 1, ',');            /* after onset */
            c = c ? strchr(c + 1, ',') : NULL; /* after t_onset */
            if (c)
                f = strtod(c + 1, NULL);
            if (n == 0) {
                if (t_start)
                    *t_start = ts;
                if (t_end)
                    *t_end = te;
                if (freq)
                    *freq = f;
            }
            n++;
        }
        p = strchr(p, '\n');
    }
    return n;
}

int main(void)
{
    if (cli_mkdir("e2e") != 0)
        return 1;
    float *osc = malloc((size_t)N * sizeof *osc), *flat = malloc((size_t)N * sizeof *flat);
    for (long k = 0; k < N; k++)
        osc[k] = (float)cli_i1q(k, FS, 1);
    for (long k = 0; k < N; k++)
        flat[k] = (float)cli_i1q(k, FS, 0);
    const char *names[] = {"i1q"};
    CHECK(cli_write_trace("osc.wav", osc, 1, N, 5000, names, 2048.0) == 0, "write osc.wav");
    CHECK(cli_write_trace("flat.wav", flat, 1, N, 5000, names, 2048.0) == 0, "write flat.wav");

    /* Oscillation: a torsion event within the oscillation, near 53 Hz. */
    int code = cli_run(NULL, "osc.wav");
    printf("osc.wav: exit %d\n%s%s", code, cli_out, cli_errtxt);
    CHECK(code == 0, "osc.wav: exit %d", code);
    double ts = -1, te = -1, f = 0;
    int nt = count_rows(cli_out, "cleared", "torsion", &ts, &te, &f);
    CHECK(nt >= 1, "osc.wav: a torsion event");
    CHECK(ts >= 6.0 && ts <= 11.0, "torsion raised at %.3f s, within the oscillation 6..11 s", ts);
    CHECK(te > ts && te <= 12.0, "torsion cleared at %.3f s, after it ends at 11 s", te);
    CHECK(fabs(f - 53.0) <= 1.5, "torsion frequency %.2f Hz, want 53 +- 1.5", f);
    char csv_out[sizeof cli_out];
    snprintf(csv_out, sizeof csv_out, "%s", cli_out);

    /* No oscillation: no events of any kind. */
    code = cli_run(NULL, "flat.wav");
    printf("flat.wav: exit %d\n%s%s", code, cli_out, cli_errtxt);
    CHECK(code == 0, "flat.wav: exit %d", code);
    const char *hdr_end = strchr(cli_out, '\n');
    CHECK(hdr_end && hdr_end[1] == '\0', "flat.wav: header only, no event rows: %s", cli_out);

    /* JSON Lines: one line per CSV row, the torsion event among them. */
    code = cli_run(NULL, "osc.wav --json --quiet");
    int lines = 0;
    for (const char *p = cli_out; *p; p++)
        lines += *p == '\n';
    int rows = 0;
    for (const char *p = csv_out; *p; p++)
        rows += *p == '\n';
    CHECK(code == 0 && cli_errtxt[0] == '\0', "--json --quiet: exit %d, stderr %s", code,
          cli_errtxt);
    CHECK(lines == rows - 1, "--json: %d lines for %d CSV rows", lines, rows - 1);
    CHECK(strstr(cli_out, "\"kind\":\"torsion\"") && cli_out[0] == '{', "--json torsion: %.200s",
          cli_out);

    /* Live: raw float32 through a pipe; raised before cleared, same id. */
    FILE *r = fopen(test_path("osc.f32"), "wb");
    for (long k = 0; k < N; k++)
        cli_put_f32(r, osc[k]);
    fclose(r);
    code = cli_run("cat osc.f32", "- --rate 5000");
    printf("live: exit %d\n%s", code, cli_out);
    CHECK(code == 0, "live: exit %d: %s", code, cli_errtxt);
    const char *raised = strstr(cli_out, "raised,"), *cleared = strstr(cli_out, "cleared,");
    CHECK(raised && cleared && raised < cleared, "live: a raised row before the cleared rows");
    double lts = -1;
    CHECK(count_rows(cli_out, "raised", "torsion", &lts, NULL, NULL) == nt &&
              count_rows(cli_out, "cleared", "torsion", NULL, NULL, NULL) == nt && lts == ts,
          "live: the same torsion events raised and cleared (raised at %.3f s)", lts);

    /* Live for real: the "raised" row must come out while the writer still holds the pipe open
     * (printed and flushed as it happens, not at the end of the stream). */
    char pcmd[8400];
    snprintf(pcmd, sizeof pcmd, "'%s' detect - --rate 5000 --quiet > '%s'", TORSIO_EXE,
             test_path("live.txt"));
    FILE *pipe = popen(pcmd, "w");
    CHECK(pipe != NULL, "popen");
    if (pipe) {
        for (long k = 0; k < 9 * 5000L; k++) /* up to 9 s: the oscillation is flagged by then */
            cli_put_f32(pipe, osc[k]);
        fflush(pipe);
        int seen = 0;
        for (int tries = 0; tries < 100 && !seen; tries++) {
            usleep(50000);
            cli_slurp("live.txt", cli_out, sizeof cli_out);
            seen = strstr(cli_out, "raised,") != NULL;
        }
        CHECK(seen, "live: a raised row before the stream ends: %s", cli_out);
        CHECK(count_rows(cli_out, "cleared", "torsion", NULL, NULL, NULL) == 0,
              "live: not yet cleared at 9 s");
        for (long k = 9 * 5000L; k < N; k++)
            cli_put_f32(pipe, osc[k]);
        int st = pclose(pipe);
        cli_slurp("live.txt", cli_out, sizeof cli_out);
        CHECK(st == 0 && count_rows(cli_out, "cleared", "torsion", NULL, NULL, NULL) >= 1,
              "live: cleared at the end (status %d)", st);
    }

    /* --plot, with the sidecar's label. */
    code = cli_run(NULL, "osc.wav --plot osc.png --quiet");
    struct stat st;
    CHECK(code == 0 && stat(test_path("osc.png"), &st) == 0 && st.st_size > 10000,
          "--plot: exit %d, PNG written: %s", code, cli_errtxt);
    CHECK(!cli_tmp_left(), "--plot: no temporary left");
    if (getenv("TORSIO_KEEP_PLOT")) {
        char cmd[8400];
        snprintf(cmd, sizeof cmd, "cp '%s' '%s'", test_path("osc.png"), getenv("TORSIO_KEEP_PLOT"));
        if (system(cmd) != 0)
            fprintf(stderr, "cannot copy the plot\n");
    }

    /* Phase currents of a field-oriented drive (id 320 A) with that i1q, stator frequency
     * sweeping 20 -> 60 Hz: --phases gives the torsion event too. */
    FILE *c = fopen(test_path("phases.csv"), "w");
    fprintf(c, "t,ia,ib,ic\n");
    double th = 0.0;
    for (long k = 0; k < N; k++) {
        double t = (double)k / FS, f1 = 20.0 + 2.5 * t;
        double iq = osc[k], id = 320.0;
        double al = id * cos(th) - iq * sin(th), be = id * sin(th) + iq * cos(th);
        fprintf(c, "%.4f,%.2f,%.2f,%.2f\n", t, al, -0.5 * al + 0.5 * sqrt(3.0) * be,
                -0.5 * al - 0.5 * sqrt(3.0) * be);
        th += 2.0 * M_PI * f1 / FS;
    }
    fclose(c);
    code = cli_run(NULL, "phases.csv --phases ia,ib,ic");
    printf("phases.csv: exit %d\n%s%s", code, cli_out, cli_errtxt);
    double pts = -1, pf = 0;
    CHECK(code == 0 && count_rows(cli_out, "cleared", "torsion", &pts, NULL, &pf) >= 1,
          "--phases: a torsion event");
    CHECK(pts >= 6.0 && pts <= 11.0 && fabs(pf - 53.0) <= 1.5,
          "--phases: torsion at %.3f s, %.2f Hz", pts, pf);
    code = cli_run(NULL, "phases.csv --phases ia,ib");
    CHECK(code == 0 && count_rows(cli_out, "cleared", "torsion", NULL, NULL, NULL) >= 1,
          "--phases with two phases: a torsion event");

    /* A trace of the simulator, as it writes it (FLAC + sidecar with channels, drive, labels):
     * read by name, drive from the sidecar, labels drawn. Skipped if the simulator fails. */
    if (cli_exec(NULL, "sim --duration 12 -o sim.flac") == 0) {
        code = cli_run(NULL, "sim.flac --channel i1q --d-channel i1d --plot sim.png");
        printf("sim.flac: exit %d\n%s%s", code, cli_out, cli_errtxt);
        CHECK(code == 0, "simulated trace: exit %d: %s", code, cli_errtxt);
        CHECK(strstr(cli_errtxt, "(drive: sidecar)") && strstr(cli_errtxt, "(FLAC)"),
              "simulated trace: FLAC with the sidecar's drive: %s", cli_errtxt);
        CHECK(stat(test_path("sim.png"), &st) == 0, "simulated trace: plot");
    } else {
        printf("SKIP simulated trace: torsio sim failed (see its own tests)\n");
    }

    free(osc);
    free(flat);
    cli_rmdir();
    return check_report();
}
