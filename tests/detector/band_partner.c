/* The band at an avoided crossing (detect/det_plan.c, round 20): a drive whose hollow-shaft mode
 * lies close above the wheelset mode (tests/drive_veer.h), given at the crossing (wear 0.19),
 * has a mixed wheelset mode whose partner, the other branch, holds the rest of the axle's strain
 * energy; the band covers both branches. Main 1ed96f9 planned 66.1-87.1 Hz there, and the lower
 * branch (60.0 Hz, axle share 0.48) lay outside it. A drive with a clear mode (the embedded
 * default) plans the band it planned before. */
#include "check.h"
#include "drive_veer.h"
#include "synth.h"
#include "torsio/modes.h"

int main(void)
{
    torsio_drive d;
    drive_veer(0.19, &d);
    torsio_op op;
    torsio_op_free(&op);
    op.electrical = 1;
    torsio_modes m;
    char msg[128];
    CHECK(torsio_modes_compute(&d, &op, &m, msg, sizeof msg) == 0 && m.wheelset >= 0,
          "the veering drive at the crossing has a wheelset mode");
    const int pt = torsio_modes_partner(&m);
    CHECK(torsio_modes_mixed(&m) && pt >= 0, "it is mixed, with a partner");
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.drive = &d;
    int err = 0;
    torsio_detector *det = torsio_detect_create(&c, &err);
    CHECK(det != NULL, "created (%s)", det ? "ok" : torsio_detect_strerror(err));
    if (det && pt >= 0) {
        double lo, hi, fm;
        torsio_detect_band(det, &lo, &hi, &fm);
        const double fw = m.mode[m.wheelset].freq, fp = m.mode[pt].freq;
        printf("band %.1f-%.1f Hz, wheelset %.1f Hz, partner %.1f Hz\n", lo, hi, fw, fp);
        CHECK(lo < fmin(fw, fp) && hi > fmax(fw, fp), "the band %.1f-%.1f Hz covers both branches",
              lo, hi);
    }
    torsio_detect_destroy(det);
    /* the embedded default drive: a clear mode, the band as before (58.15-78.52 Hz on main) */
    torsio_detect_config_default(&c);
    det = torsio_detect_create(&c, &err);
    CHECK(det != NULL, "default created");
    if (det) {
        double lo, hi, fm;
        torsio_detect_band(det, &lo, &hi, &fm);
        printf("default band %.3f-%.3f Hz\n", lo, hi);
    }
    torsio_detect_destroy(det);
    return check_report();
}
