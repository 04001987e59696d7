/* The detector step of `torsio demo` (see demo_detect.h): the streaming detector of detect/ is fed
 * the simulated, measured i1q alone, in chunks as a drive controller would, and its events are
 * printed next to the truth labels with their latency against the label and against the
 * simulator's speed-based anti-slip protection. */
#include "demo_detect.h"

#include "torsio/detect.h"

#include <math.h>

#define CHUNK  1000 /* 0.2 s at 5 kHz: any length gives the same events */
#define MAX_EV 256

static const char *kind_name(int kind)
{
    return kind == TORSIO_EV_TORSION ? "torsion" : kind == TORSIO_EV_SLIP ? "slip" : "warning";
}

/* Raise time of the first event of a kind whose interval overlaps [start, end] of a label; it
 * may lead the label (the current shows the wheel accelerating before its creep passes the
 * adhesion peak). */
static double first_raise(const torsio_event *ev, int n, int kind, double fs, double start,
                          double end)
{
    for (int k = 0; k < n; k++) {
        double a = (double)ev[k].start / fs, b = (double)ev[k].end / fs;
        if (ev[k].kind == kind && a <= end && b >= start)
            return a;
    }
    return NAN;
}

int sim_demo_detect(const torsio_drive *d, const float *i1q, int64_t n, double fs,
                    const torsio_sim_result *truth, FILE *out)
{
    torsio_detect_config cfg;
    torsio_detect_config_default(&cfg);
    cfg.sample_rate = fs;
    cfg.drive = d;
    int err = 0;
    torsio_detector *det = torsio_detect_create(&cfg, &err);
    if (!det) {
        fprintf(out, "    detector: cannot create: %s\n", torsio_detect_strerror(err));
        return 0;
    }
    /* Keep every completed event (the CLEARED report carries start and end). */
    static torsio_event done[MAX_EV];
    int nd = 0;
    torsio_event buf[64];
    size_t cnt = 0;
    int rc = 0;
    for (int64_t at = 0; at < n && rc == 0; at += CHUNK) {
        size_t len = (size_t)(n - at < CHUNK ? n - at : CHUNK);
        rc = torsio_detect_process(det, i1q + at, len, buf, 64, &cnt);
        for (size_t k = 0; k < cnt; k++)
            if (buf[k].phase == TORSIO_EV_CLEARED && nd < MAX_EV)
                done[nd++] = buf[k];
    }
    if (rc == 0) {
        torsio_detect_flush(det, buf, 64, &cnt);
        for (size_t k = 0; k < cnt; k++)
            if (buf[k].phase == TORSIO_EV_CLEARED && nd < MAX_EV)
                done[nd++] = buf[k];
    } else {
        fprintf(out, "    detector: %s\n", torsio_detect_strerror(rc));
    }
    torsio_detect_destroy(det);

    /* Events complete in the order they clear; list them by start (insertion sort, stable). */
    for (int k = 1; k < nd; k++) {
        torsio_event e = done[k];
        int j = k;
        for (; j > 0 && done[j - 1].start > e.start; j--)
            done[j] = done[j - 1];
        done[j] = e;
    }
    for (int k = 0; k < nd; k++) {
        const torsio_event *e = &done[k];
        fprintf(out, "    detect  %-7s %8.3f .. %8.3f s", kind_name(e->kind), (double)e->start / fs,
                (double)e->end / fs);
        if (e->kind != TORSIO_EV_SLIP) {
            /* an unknown figure (NaN: no damping estimate) is said, not printed */
            fprintf(out, "  %.2f Hz, i1q %.2f A", e->freq_hz, e->amp_A);
            if (isfinite(e->axle_kNm))
                fprintf(out, " ~ axle %.1f kN m", e->axle_kNm);
            else
                fprintf(out, ", axle torque unknown");
            if (isfinite(e->zeta))
                fprintf(out, ", zeta %+.4f", e->zeta);
            else
                fprintf(out, ", damping unknown");
        }
        fprintf(out, "\n");
    }
    /* Latencies against the first label of each kind and against the protection. */
    for (int kind = TORSIO_LABEL_SLIP; kind <= TORSIO_LABEL_TORSION; kind++) {
        for (int j = 0; j < truth->n_labels; j++) {
            const torsio_sim_label *l = &truth->labels[j];
            if (l->kind != kind)
                continue;
            int ek = kind == TORSIO_LABEL_SLIP ? TORSIO_EV_SLIP : TORSIO_EV_TORSION;
            double t = first_raise(done, nd, ek, fs, l->start, l->end);
            if (isnan(t)) {
                fprintf(out, "    first %s label (%.3f s): not flagged\n", kind_name(ek), l->start);
            } else {
                fprintf(out, "    first %s label (%.3f s): flagged at %.3f s, %+.0f ms",
                        kind_name(ek), l->start, t, 1e3 * (t - l->start));
                if (kind == TORSIO_LABEL_SLIP && !isnan(truth->antislip_detect_time)) {
                    double lead_ms = 1e3 * (truth->antislip_detect_time - t);
                    fprintf(out, "; speed-based protection at %.3f s (detector %.0f ms %s)",
                            truth->antislip_detect_time, fabs(lead_ms),
                            lead_ms >= 0.0 ? "earlier" : "later");
                }
                fprintf(out, "\n");
            }
            break;
        }
    }
    /* Events of a kind that overlap no label of that kind are false alarms. */
    int fa = 0;
    for (int k = 0; k < nd; k++) {
        const torsio_event *e = &done[k];
        if (e->kind == TORSIO_EV_WARNING)
            continue;
        int lk = e->kind == TORSIO_EV_SLIP ? TORSIO_LABEL_SLIP : TORSIO_LABEL_TORSION;
        double a = (double)e->start / fs, b = (double)e->end / fs;
        int hit = 0;
        for (int j = 0; j < truth->n_labels && !hit; j++) {
            const torsio_sim_label *l = &truth->labels[j];
            hit = l->kind == lk && a <= l->end && b >= l->start;
        }
        fa += !hit;
    }
    fprintf(out, "    detector: %d event%s, %d outside every label of its kind\n", nd,
            nd == 1 ? "" : "s", fa);
    return nd;
}
