/* The phase transform in field weakening (torsio_phase_config.drive): above the drive's onset
 * the controller weakens i1d below id0 = psi2_ref / Lh, and a load angle acos(id0 / |i|) puts the
 * frame off the flux (the default drive at 150 Hz and i1q 700 A: i1d 174.5 A, the frame 12 deg off,
 * i1q read 7.7 % low by a constant id0). Given the drive, the transform takes the i1d of its law
 * at the loop's f1 and its own i1q (torsio_drive_fw_id_at_f1), every 10 ms. Synthesised phase
 * currents of the default drive, 5 kHz, three phases, 0.5 A noise per phase, i1q 700 A with a 5 A
 * modulation at 53 Hz, i1d the law's. Stated tolerances over [0.5, 1.5) s:
 *   - at 150 Hz with the drive: slow i1q within 0.5 % of the truth, slow i1d within 1 %, the
 *     modulation within 3 %; without it (id0 throughout, the transform before this change) slow
 *     i1q is more than 3 % low, which this test states as well (the rule's reason);
 *   - at 40 Hz (below the onset) the output with the drive is bit-identical to the output
 *     without (the law gives id0 there);
 *   - chunks of 1..997 frames and a clone mid-stream give bit-identical output with the drive. */
#include "check.h"
#include "phase_synth.h"
#include "torsio/drive.h"
#include "torsio/phase.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FS    5000.0
#define IQ    700.0
#define AMOD  5.0
#define FMOD  53.0
#define SIGMA 0.5
#define DUR   1.6

static double mod_angle(const void *ctx, long k)
{
    (void)ctx;
    return 2.0 * M_PI * FMOD * (double)k / FS;
}

/* Phase currents at constant f1 with the law's i1d; returns frames, id_true receives i1d. */
static long synth(const torsio_drive *d, double f1, float **abc, double *id_true)
{
    long n = (long)(DUR * FS);
    double id = torsio_drive_fw_id_at_f1(d, f1, IQ, NULL);
    *id_true = id;
    *abc = malloc((size_t)n * 3 * sizeof **abc);
    psynth ps = {13501};
    for (long k = 0; k < n; k++) {
        double t = (double)k / FS, iq = IQ + AMOD * sin(2.0 * M_PI * FMOD * t);
        ps_frame(&ps, 2.0 * M_PI * f1 * t + 0.3, 1, id, iq, SIGMA, 3, *abc + 3 * k);
    }
    return n;
}

static torsio_phase *make(const torsio_drive *d, int with_drive)
{
    torsio_phase_config c;
    torsio_phase_config_default(&c);
    c.sample_rate = FS;
    c.id0_A = d->psi2_ref / d->Lh;
    c.drive = with_drive ? d : NULL;
    int err = 0;
    torsio_phase *p = torsio_phase_create(&c, &err);
    CHECK(p && err == 0, "create: %s", torsio_phase_strerror(err));
    return p;
}

static void means(const float *dq, long a, long b, double *id, double *iq)
{
    double s0 = 0.0, s1 = 0.0;
    for (long k = a; k < b; k++) {
        s0 += dq[2 * k];
        s1 += dq[2 * k + 1];
    }
    *id = s0 / (double)(b - a);
    *iq = s1 / (double)(b - a);
}

static void weakened(const torsio_drive *d)
{
    float *abc;
    double id_true;
    long n = synth(d, 150.0, &abc, &id_true);
    CHECK(id_true < 0.7 * d->psi2_ref / d->Lh, "150 Hz is field weakening: i1d %.1f A", id_true);
    float *dq = malloc((size_t)n * 2 * sizeof *dq), *iq = malloc((size_t)n * sizeof *iq);
    long a = (long)(0.5 * FS), b = (long)(1.5 * FS);
    for (int w = 0; w < 2; w++) {
        torsio_phase *p = make(d, w);
        CHECK(torsio_phase_process(p, abc, (size_t)n, dq, NULL) == 0, "process");
        torsio_phase_destroy(p);
        double mid, miq;
        means(dq, a, b, &mid, &miq);
        for (long k = 0; k < n; k++)
            iq[k] = dq[2 * k + 1];
        double amp = ps_angle_amp(iq, a, b, 1.0, mod_angle, NULL);
        printf("%s drive: i1d %.1f A (true %.1f), i1q %.1f A (true %.1f), 53 Hz %.3f A\n",
               w ? "with" : "without", mid, id_true, miq, IQ, amp);
        if (w) {
            CHECK(fabs(miq - IQ) <= 0.005 * IQ, "with the drive: slow i1q %.1f A, want %.1f", miq,
                  IQ);
            CHECK(fabs(mid - id_true) <= 0.01 * id_true,
                  "with the drive: slow i1d %.1f A, want %.1f", mid, id_true);
            CHECK(fabs(amp - AMOD) <= 0.03 * AMOD, "with the drive: modulation %.3f A", amp);
        } else {
            CHECK(miq < 0.97 * IQ, "without the drive (id0 throughout) slow i1q %.1f A", miq);
        }
    }
    free(abc);
    free(dq);
    free(iq);
}

static void below_onset(const torsio_drive *d)
{
    float *abc;
    double id_true;
    long n = synth(d, 40.0, &abc, &id_true);
    size_t bytes = (size_t)n * 2 * sizeof(float);
    CHECK(id_true == d->psi2_ref / d->Lh, "40 Hz is below the onset: i1d %.3f A", id_true);
    /* one buffer: dq without and with the drive, then f1 without and with */
    float *x = malloc(3 * bytes), *y = x + 2 * n, *fx = y + 2 * n, *fy = fx + n;
    torsio_phase *p = make(d, 0), *q = make(d, 1);
    torsio_phase_process(p, abc, (size_t)n, x, fx);
    torsio_phase_process(q, abc, (size_t)n, y, fy);
    CHECK(memcmp(x, y, bytes) == 0 && memcmp(fx, fy, bytes / 2) == 0,
          "below the onset the drive changes no output bit");
    torsio_phase_destroy(p);
    torsio_phase_destroy(q);
    free(abc);
    free(x);
}

static void contract(const torsio_drive *d)
{
    float *abc;
    double id_true;
    const long n = synth(d, 150.0, &abc, &id_true), half = n / 2;
    const size_t bytes = (size_t)n * 2 * sizeof(float);
    float *a = malloc(3 * bytes), *b = a + 2 * n, *c = b + 2 * n;
    torsio_phase *p = make(d, 1);
    torsio_phase_process(p, abc, (size_t)n, a, NULL);
    torsio_phase_reset(p);
    torsio_phase *cl = NULL;
    for (long k = 0, m = 1; k < n; k += m, m = m % 997 + 1) {
        long len = k + m > n ? n - k : m;
        if (!cl && k >= half) {
            cl = torsio_phase_clone(p);
            CHECK(cl != NULL, "clone");
            torsio_phase_process(cl, abc + 3 * k, (size_t)(n - k), c + 2 * k, NULL);
        }
        torsio_phase_process(p, abc + 3 * k, (size_t)len, b + 2 * k, NULL);
    }
    CHECK(memcmp(a, b, bytes) == 0, "chunks of 1..997 frames (after reset) give the same output");
    long from = 0;
    for (long k = 0, m = 1; k < n; k += m, m = m % 997 + 1)
        if (k >= half) {
            from = k;
            break;
        }
    CHECK(cl && memcmp(a + 2 * from, c + 2 * from, bytes - 2 * (size_t)from * sizeof(float)) == 0,
          "a clone mid-stream goes on as the original");
    torsio_phase_destroy(p);
    torsio_phase_destroy(cl);
    free(abc);
    free(a);
}

int main(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    weakened(&d);
    below_onset(&d);
    contract(&d);
    return check_report();
}
