/* `torsio bench speed`: throughput and footprint, each the median of repeated runs, measured
 * side by side in one process, with the machine it ran on. Detector: samples per CPU-second of
 * the calling thread (one core) and ns per sample over a synthetic i1q with bursts, state bytes
 * (torsio_detect_state_bytes), and the heap growth during process (glibc's mallinfo2: bytes in
 * use before and after; the allocation-free contract itself is tested by interposing malloc in
 * tests/detector/noalloc.c). The baselines beside it. Simulator: the seed scenario's simulated
 * seconds per wall second. Dataset generation: scenario-seconds per wall second of a small spec
 * on one thread. */
#define _XOPEN_SOURCE 700 /* nftw */
#include "bench_internal.h"
#include "detector/synth.h"

#include <cjson/cJSON.h>
#include <malloc.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#ifdef TORSIO_BENCH_HAVE_DATASETS
#include "torsio/datasets.h"
#include <ftw.h>
#endif

void torsio_bench_speed_defaults(torsio_bench_speed_opts *o)
{
    memset(o, 0, sizeof *o);
    o->runs = 5;
    o->seconds = 60;
    o->sim = 1;
    o->dataset = 1;
    o->out = stdout;
    o->log = stderr;
}

static double now(clockid_t id)
{
    struct timespec t;
    clock_gettime(id, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void cpu_model(char *out, size_t len)
{
    snprintf(out, len, "unknown CPU");
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f)
        return;
    char line[512];
    while (fgets(line, sizeof line, f))
        if (strncmp(line, "model name", 10) == 0) {
            char *c = strchr(line, ':');
            if (c) {
                c++;
                while (*c == ' ' || *c == '\t')
                    c++;
                c[strcspn(c, "\n")] = 0;
                snprintf(out, len, "%s", c);
            }
            break;
        }
    fclose(f);
}

typedef struct meas {
    double v[64];
    int n;
} meas;

static double med(const meas *m) { return bench_pct(m->v, m->n, 50); }

static void add(meas *m, double x)
{
    if (m->n < 64)
        m->v[m->n++] = x;
}

#ifdef TORSIO_BENCH_HAVE_DATASETS
static int rm_one(const char *p, const struct stat *s, int flag, struct FTW *f)
{
    (void)s;
    (void)flag;
    (void)f;
    return remove(p);
}
#endif

int torsio_bench_speed(const torsio_bench_speed_opts *o, char *msg, size_t len)
{
    if (!o || !o->out || o->runs < 1 || !(o->seconds >= 1)) {
        bench_msg(msg, len, "bad speed options");
        return -1;
    }
    char cpu[256];
    cpu_model(cpu, sizeof cpu);
    struct utsname un;
    uname(&un);
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    size_t n = (size_t)(o->seconds * 5000.0);
    double *x = malloc(sizeof(double) * n);
    float *q = malloc(sizeof(float) * n), *q3 = malloc(sizeof(float) * n * 3),
          *st = malloc(sizeof(float) * n), *fq = malloc(sizeof(float) * n);
    torsio_event *ev = malloc(sizeof(torsio_event) * 1024);
    if (!x || !q || !q3 || !st || !fq || !ev) {
        free(x);
        free(q);
        free(q3);
        free(st);
        free(fq);
        free(ev);
        bench_msg(msg, len, "out of memory");
        return -1;
    }
    /* i1q: noise, a burst every 10 s, a sweeping line; i1d and i1q* beside it */
    rng r = {99};
    synth_base(x, n, 860, 0.5, &r);
    for (double t = 5; t + 2 < o->seconds; t += 10)
        synth_osc(x, n, 5000.0, 55.0 + (t / 10 - floor(t / 20) * 2), 0.6, 0.0, t, 1.0, 0.03, 0.0);
    synth_sweep(x, n, 5000.0, 0.5, 30, 100, 1.0, o->seconds - 2.0);
    synth_quantise(x, q, n);
    for (size_t i = 0; i < n; i++) {
        q3[3 * i] = q[i];
        q3[3 * i + 1] = (float)(-300.0 + 0.5 * rng_gauss(&r));
        q3[3 * i + 2] = 860.0f;
    }
    meas det_cpu[2] = {0}, det_wall[2] = {0}, heap[2] = {0}, base_cpu[2] = {0};
    size_t state[2] = {0, 0};
    int rc = 0;
    for (int run = 0; run < o->runs && rc == 0; run++) {
        for (int k = 0; k < 2 && rc == 0; k++) {
            torsio_detect_config c;
            torsio_detect_config_default(&c);
            if (k)
                c.inputs = TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF;
            int err;
            torsio_detector *d = torsio_detect_create(&c, &err);
            if (!d) {
                bench_msg(msg, len, "detector: %s", torsio_detect_strerror(err));
                rc = -1;
                break;
            }
            state[k] = torsio_detect_state_bytes(d);
            const float *in = k ? q3 : q;
            size_t nin = k ? 3 : 1, got;
            struct mallinfo2 m0 = mallinfo2();
            double c0 = now(CLOCK_THREAD_CPUTIME_ID), w0 = now(CLOCK_MONOTONIC);
            for (size_t i = 0; i < n; i += 4096) {
                size_t m = n - i < 4096 ? n - i : 4096;
                torsio_detect_process(d, in + i * nin, m, ev, 1024, &got);
            }
            double c1 = now(CLOCK_THREAD_CPUTIME_ID), w1 = now(CLOCK_MONOTONIC);
            struct mallinfo2 m1 = mallinfo2();
            add(&det_cpu[k], c1 - c0);
            add(&det_wall[k], w1 - w0);
            add(&heap[k], (double)(m1.uordblks + m1.hblkhd) - (double)(m0.uordblks + m0.hblkhd));
            torsio_detect_destroy(d);
        }
        /* the baselines over the same i1q */
        double c0 = now(CLOCK_THREAD_CPUTIME_ID);
        torsio_bench_bandpass_env(q, (int64_t)n, 5000.0, 45.0, 72.0, 0.05, st);
        double c1 = now(CLOCK_THREAD_CPUTIME_ID);
        torsio_bench_stft_peak(q, (int64_t)n, 5000.0, 40.0, 80.0, 0.4, 0.05, st, fq);
        double c2 = now(CLOCK_THREAD_CPUTIME_ID);
        add(&base_cpu[0], c1 - c0);
        add(&base_cpu[1], c2 - c1);
    }
    /* simulator: the seed scenario */
    meas sim_rt = {0}, sim_cpu = {0};
    double sim_dur = NAN;
    if (rc == 0 && o->sim) {
        torsio_scenario sc;
        torsio_scenario_default(&sc);
        sim_dur = sc.duration;
        for (int run = 0; run < o->runs; run++) {
            torsio_sim_result *res = NULL;
            double w0 = now(CLOCK_MONOTONIC), c0 = now(CLOCK_THREAD_CPUTIME_ID);
            if (torsio_sim_run(NULL, &sc, &res, msg, len) != 0) {
                rc = -1;
                break;
            }
            double w1 = now(CLOCK_MONOTONIC), c1 = now(CLOCK_THREAD_CPUTIME_ID);
            add(&sim_rt, sc.duration / (w1 - w0));
            add(&sim_cpu, sc.duration / (c1 - c0));
            torsio_sim_result_free(res);
        }
    }
    /* dataset generation: a small spec, one thread, fresh directory each run */
    meas ds_rt = {0};
    const char *ds_note = "datasets library not in this build";
    char ds_fail[600] = "";
#ifdef TORSIO_BENCH_HAVE_DATASETS
    if (rc == 0 && o->dataset) {
        static const char spec[] =
            "{\"format\": \"torsio-dataset-spec\", \"name\": \"bench-speed\","
            " \"base\": {\"duration\": 5, \"v0\": 5},"
            " \"drives\": {\"new\": {\"builtin\": \"default\"}},"
            " \"splits\": [{\"name\": \"test\", \"seed\": 17, \"drives\": [\"new\"], \"count\": "
            "2}],"
            " \"vary\": {\"drop_time\": {\"uniform\": [2, 3]}, \"drop_level\": {\"grid\": [0, "
            "1]}}}";
        int err = 0;
        torsio_ds_spec *s = torsio_ds_spec_parse(spec, sizeof spec - 1, NULL, &err, msg, len);
        if (!s)
            rc = -1;
        ds_note = "4 scenarios of 5 s (Level drop to 0 and none), one thread";
        for (int run = 0; rc == 0 && !ds_fail[0] && run < o->runs; run++) {
            char dir[] = "/tmp/torsio-bench-ds-XXXXXX";
            if (!mkdtemp(dir)) {
                bench_msg(msg, len, "cannot make a temporary directory");
                rc = -1;
                break;
            }
            torsio_ds_gen_opts go = {1, 1, 1, NULL, NULL};
            torsio_ds_progress fin;
            memset(&fin, 0, sizeof fin);
            double w0 = now(CLOCK_MONOTONIC);
            int g = torsio_ds_generate(s, dir, &go, &fin, msg, len);
            double w1 = now(CLOCK_MONOTONIC);
            nftw(dir, rm_one, 16, FTW_DEPTH | FTW_PHYS);
            if (g != 0) { /* reported, not fatal: the other figures stand */
                snprintf(ds_fail, sizeof ds_fail, "generation failed: %s", msg);
                ds_note = ds_fail;
                msg[0] = 0;
                break;
            }
            add(&ds_rt, fin.sim_seconds / (w1 - w0));
        }
        torsio_ds_spec_free(s);
    }
#else
    (void)ds_note;
#endif
    if (rc == 0) {
        double sps[2], nsps[2];
        for (int k = 0; k < 2; k++) {
            sps[k] = (double)n / med(&det_cpu[k]);
            nsps[k] = 1e9 * med(&det_cpu[k]) / (double)n;
        }
        if (o->json) {
            cJSON *root = cJSON_CreateObject();
            cJSON_AddStringToObject(root, "format", "torsio-bench-speed");
            cJSON *m = cJSON_AddObjectToObject(root, "machine");
            cJSON_AddStringToObject(m, "cpu", cpu);
            cJSON_AddNumberToObject(m, "online_cpus", (double)ncpu);
            cJSON_AddStringToObject(m, "kernel", un.release);
            cJSON_AddNumberToObject(root, "runs", o->runs);
            cJSON_AddNumberToObject(root, "signal_seconds", o->seconds);
            static const char *const nm[] = {"detector_i1q", "detector_i1q_i1d_i1qref"};
            for (int k = 0; k < 2; k++) {
                cJSON *d = cJSON_AddObjectToObject(root, nm[k]);
                cJSON_AddNumberToObject(d, "samples_per_cpu_s", sps[k]);
                cJSON_AddNumberToObject(d, "ns_per_sample", nsps[k]);
                cJSON_AddNumberToObject(d, "wall_samples_per_s", (double)n / med(&det_wall[k]));
                cJSON_AddNumberToObject(d, "state_bytes", (double)state[k]);
                cJSON_AddNumberToObject(d, "heap_growth_bytes_median", med(&heap[k]));
            }
            cJSON_AddNumberToObject(root, "bandpass_samples_per_cpu_s",
                                    (double)n / med(&base_cpu[0]));
            cJSON_AddNumberToObject(root, "stft_samples_per_cpu_s", (double)n / med(&base_cpu[1]));
            if (sim_rt.n) {
                cJSON_AddNumberToObject(root, "sim_seconds_per_wall_s", med(&sim_rt));
                cJSON_AddNumberToObject(root, "sim_seconds_per_cpu_s", med(&sim_cpu));
            }
            if (ds_rt.n)
                cJSON_AddNumberToObject(root, "dataset_scenario_seconds_per_wall_s", med(&ds_rt));
            char *s = cJSON_Print(root);
            cJSON_Delete(root);
            if (s) {
                fprintf(o->out, "%s\n", s);
                free(s);
            }
        } else {
            fprintf(o->out,
                    "# torsio bench speed\n\nMachine: %s, %ld online CPUs, Linux %s. Medians of %d "
                    "runs, side by side in one process; %.0f s of synthetic i1q at 5 kHz "
                    "(noise, bursts, a sweeping line).\n\n",
                    cpu, ncpu, un.release, o->runs, o->seconds);
            fprintf(o->out,
                    "| what | samples/s per core (CPU time) | ns/sample | state bytes | heap "
                    "growth in process [B] |\n|---|---|---|---|---|\n");
            static const char *const nm[] = {"detector, i1q", "detector, i1q + i1d + i1q*"};
            for (int k = 0; k < 2; k++)
                fprintf(o->out, "| %s | %.3g | %.2f | %zu | %.0f |\n", nm[k], sps[k], nsps[k],
                        state[k], med(&heap[k]));
            fprintf(o->out, "| baseline band-pass + RMS | %.3g | %.2f | - | - |\n",
                    (double)n / med(&base_cpu[0]), 1e9 * med(&base_cpu[0]) / (double)n);
            fprintf(o->out, "| baseline STFT peak | %.3g | %.2f | - | - |\n",
                    (double)n / med(&base_cpu[1]), 1e9 * med(&base_cpu[1]) / (double)n);
            if (sim_rt.n)
                fprintf(o->out,
                        "\nSimulator, seed scenario (%.0f s, 5 kHz, all channels): %.1f simulated "
                        "seconds per wall second (%.1f per CPU second).\n",
                        sim_dur, med(&sim_rt), med(&sim_cpu));
            if (ds_rt.n)
                fprintf(o->out,
                        "\nDataset generation (%s): %.1f scenario-seconds per wall second.\n",
                        ds_note, med(&ds_rt));
            else if (o->dataset)
                fprintf(o->out, "\nDataset generation: not measured (%s).\n", ds_note);
        }
    }
    free(x);
    free(q);
    free(q3);
    free(st);
    free(fq);
    free(ev);
    return rc;
}
