/* Fuzz target: from a drive description to a detector (torsio/drive.h, modes.h, detect.h). The
 * bytes are drive JSON (the seeds start from "base": "default", so that most inputs are drives
 * that validate); a drive that validates goes through the linear model, free and with the
 * current loop, and into torsio_detect_create with the predicted band. Checked: every mode the
 * model reports has a finite positive frequency, finite damping, shapes and strain-energy shares
 * that sum to 1; the wheelset index is -1 or a mode; the transfers are finite. A detector that
 * is created plans a band 5 Hz <= lo < hi below a quarter of the rate around a finite mode
 * frequency, and on two seconds past the warm-up of an oscillation at that frequency gives
 * events whose numbers are finite or NaN where detect.h says unknown (never infinite); a drive
 * it refuses gets a code with a message. */
#include <math.h>

#include "fuzz.h"
#include "torsio/detect.h"
#include "torsio/modes.h"

static void check_modes(const torsio_drive *d, int electrical)
{
    torsio_op op;
    torsio_op_free(&op);
    op.electrical = electrical;
    torsio_modes m;
    char msg[256] = "";
    if (torsio_modes_compute(d, &op, &m, msg, sizeof msg) != 0) {
        FUZZ_REQUIRE(msg[0] != '\0', "modes failed without a message");
        return;
    }
    FUZZ_REQUIRE(m.n >= 0 && m.n <= TORSIO_MODES_MAX, "%d modes", m.n);
    FUZZ_REQUIRE(m.wheelset >= -1 && m.wheelset < m.n, "wheelset %d of %d", m.wheelset, m.n);
    for (int k = 0; k < m.n; k++) {
        const torsio_mode *md = &m.mode[k];
        FUZZ_REQUIRE(isfinite(md->freq) && md->freq > 0.0 && isfinite(md->sigma) &&
                         isfinite(md->zeta),
                     "mode %d: f %g sigma %g zeta %g", k, md->freq, md->sigma, md->zeta);
        if (k > 0)
            FUZZ_REQUIRE(md->freq >= m.mode[k - 1].freq, "modes not ascending");
        double e = 0;
        for (int j = 0; j < TORSIO_NDOF; j++)
            FUZZ_REQUIRE(isfinite(md->shape_abs[j]) && isfinite(md->shape_arg[j]),
                         "mode %d shape %d: %g %g", k, j, md->shape_abs[j], md->shape_arg[j]);
        for (int j = 0; j < TORSIO_NELEM; j++) {
            FUZZ_REQUIRE(isfinite(md->energy[j]) && md->energy[j] >= -1e-9, "mode %d energy %g", k,
                         md->energy[j]);
            e += md->energy[j];
        }
        FUZZ_REQUIRE(fabs(e - 1.0) < 1e-6, "mode %d: energy shares sum to %g", k, e);
    }
    FUZZ_REQUIRE(isfinite(m.rotor_per_axle) && isfinite(m.iq_per_axle),
                 "transfers %g rad/s per N m, %g A per N m", m.rotor_per_axle, m.iq_per_axle);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = fuzz_text(data, size);
    torsio_drive d;
    char msg[256] = "";
    int rc = torsio_drive_from_json(text, &d, msg, sizeof msg);
    free(text);
    if (rc != 0)
        return 0;
    check_modes(&d, 0);
    check_modes(&d, 1);

    torsio_detect_config cfg;
    torsio_detect_config_default(&cfg);
    cfg.drive = &d;
    int err = -1;
    torsio_detector *det = torsio_detect_create(&cfg, &err);
    if (!det) {
        FUZZ_REQUIRE(err > 0 && torsio_detect_strerror(err) != NULL, "create: code %d", err);
        return 0;
    }
    double lo = NAN, hi = NAN, fm = NAN;
    FUZZ_REQUIRE(torsio_detect_band(det, &lo, &hi, &fm) == 0, "band");
    FUZZ_REQUIRE(lo > 0.0 && lo < hi && hi * 4.0 < cfg.sample_rate, "band %g..%g Hz at %g Hz", lo,
                 hi, cfg.sample_rate);
    FUZZ_REQUIRE(isfinite(fm) && fm > 0.0, "mode frequency %g", fm);
    FUZZ_REQUIRE(lo >= 5.0, "predicted band %g..%g Hz reaches below 5 Hz", lo, hi);

    /* DC, noise, and a growing oscillation at the mode after the warm-up. */
    int64_t warm = torsio_detect_warmup(det);
    FUZZ_REQUIRE(warm >= 0 && warm < (int64_t)(60 * cfg.sample_rate), "warm-up %lld",
                 (long long)warm);
    size_t n = (size_t)warm + (size_t)(2 * cfg.sample_rate);
    float *x = malloc(n * sizeof *x);
    FUZZ_REQUIRE(x != NULL, "out of memory");
    uint64_t s = 1;
    for (size_t i = 0; i < n; i++) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        double t = (double)i / cfg.sample_rate, noise = ((double)(s >> 11) * 0x1.0p-53 - 0.5);
        double osc = i > (size_t)warm ? 0.05 * exp(3.0 * (t - (double)warm / cfg.sample_rate)) *
                                            sin(2.0 * M_PI * fm * t)
                                      : 0.0;
        x[i] = (float)floor(600.0 + noise + osc + 0.5);
    }
    torsio_event ev[256];
    size_t got = 0, total = 0;
    FUZZ_REQUIRE(torsio_detect_process(det, x, n, ev, 200, &got) == 0, "process");
    total = got;
    FUZZ_REQUIRE(torsio_detect_flush(det, ev + total, 256 - total, &got) == 0, "flush");
    total += got;
    for (size_t i = 0; i < total; i++) {
        const torsio_event *e = &ev[i];
        /* finite, or NaN where detect.h documents the value as unknown */
        int ok = e->kind == TORSIO_EV_SLIP
                     ? isnan(e->freq_hz) && isnan(e->amp_A) && isnan(e->axle_kNm)
                     : isfinite(e->freq_hz) && isfinite(e->amp_A) && isfinite(e->axle_kNm) &&
                           !isinf(e->zeta) && !isinf(e->growth_per_s);
        FUZZ_REQUIRE(ok && isfinite(e->confidence),
                     "event %zu kind %d: f %g A %g kNm %g zeta %g growth %g conf %g", i, e->kind,
                     e->freq_hz, e->amp_A, e->axle_kNm, e->zeta, e->growth_per_s, e->confidence);
    }
    free(x);
    torsio_detect_destroy(det);
    return 0;
}
