/* Band planning over wheel wear starts at the given drive's wheels (wear only goes one way): the
 * default (new) drive, the embedded worn drive and an intermediate one each get a band around
 * their own wheelset mode. On a simulated trace with the worn drive (adhesion drop at 10 s),
 * nothing is flagged before the drop, slip is flagged after it, and any torsion event's frequency
 * is the worn wheelset mode's (65.1 Hz, docs/model.md §6). */
#include "check.h"
#include "simrun.h"
#include "torsio/modes.h"

/* The wheelset mode of the drive with free wheels (electrical model, as the detector plans);
 * the free chain's rigid-body pair can come out as a ~0 Hz "mode": then a negligible damping. */
static double wheelset_mode(const torsio_drive *d)
{
    for (int a = 0; a < 2; a++) {
        torsio_op op;
        torsio_modes m;
        char msg[128];
        torsio_op_free(&op);
        op.electrical = 1;
        op.d_w[0] = op.d_w[1] = a ? 1.0 : 0.0;
        if (torsio_modes_compute(d, &op, &m, msg, sizeof msg) == 0 && m.wheelset >= 0 &&
            m.mode[m.wheelset].freq > 1.0)
            return m.mode[m.wheelset].freq;
    }
    return NAN;
}

static torsio_detector *make(const torsio_drive *drv, double fs, int *err)
{
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.drive = drv;
    c.sample_rate = fs;
    return torsio_detect_create(&c, err);
}

int main(void)
{
    torsio_drive drv[4];
    const char *name[4] = {"default", "worn", "J_W 120, r_w 0.605", "J_W 110 (r_w default)"};
    torsio_drive_default(&drv[0]);
    torsio_drive_default_worn(&drv[1]);
    torsio_drive_default(&drv[2]);
    drv[2].J_Wl = drv[2].J_Wr = 120.0;
    drv[2].r_w = 0.605;
    torsio_drive_default(&drv[3]);
    drv[3].J_Wl = drv[3].J_Wr = 110.0;
    printf("band planning over wear (from the given drive's wheels)\n");
    for (int k = 0; k < 4; k++) {
        int err = -1;
        torsio_detector *d = make(&drv[k], 5000.0, &err);
        CHECK(d != NULL, "%s: create: %s", name[k], torsio_detect_strerror(err));
        if (!d)
            continue;
        double lo = 0, hi = 0, fm = 0, f0 = wheelset_mode(&drv[k]);
        CHECK(torsio_detect_band(d, &lo, &hi, &fm) == 0, "%s: band", name[k]);
        printf("  %-22s band %6.2f-%6.2f Hz, mode %6.2f Hz (model %6.2f Hz)\n", name[k], lo, hi, fm,
               f0);
        CHECK(lo < hi && lo > 30.0 && hi < 100.0, "%s: band %.2f-%.2f", name[k], lo, hi);
        CHECK(f0 > lo && f0 < hi, "%s: mode %.2f in the band %.2f-%.2f", name[k], f0, lo, hi);
        CHECK_NEAR(fm, f0, 0.05, "planned mode = the model's at the given wheels");
        if (k == 0)
            CHECK(lo < 52.9 && hi > 65.1, "default sweeps new -> worn: %.2f-%.2f", lo, hi);
        if (k == 1)
            CHECK(lo > 55.0 && hi < 75.0, "worn: no sweep past the worn wheels: %.2f-%.2f", lo, hi);
        if (k >= 2)
            CHECK(lo > 50.0 && hi > 65.1, "%s: sweeps from the given wheels to the worn ones",
                  name[k]);
        /* the band's upper end is the mode at the wear limit torsio_drive_at_wear gives (the
         * rule `torsio modes --sweep wear` shares) */
        torsio_drive end;
        torsio_drive_at_wear(&drv[k], 1.0, &end);
        double f1 = wheelset_mode(&end);
        CHECK(f1 >= f0 - 1e-9 && f1 < hi && f1 > hi - 0.06 * f1 - 2.6,
              "%s: worn-limit mode %.2f Hz at the band's top %.2f", name[k], f1, hi);
        torsio_detect_destroy(d);
    }

    /* the wear rule itself: the default wears to the embedded worn wheels, worn wheels stay,
     * heavier wheels wear by the embedded ratios, in place or into a copy */
    torsio_drive wd, h;
    torsio_drive_at_wear(&drv[0], 1.0, &wd);
    CHECK(wd.J_Wl == 95.0 && wd.J_Wr == 95.0 && fabs(wd.r_w - 0.585) < 1e-12,
          "default at the wear limit = the worn drive (%.3f %.3f %.4f)", wd.J_Wl, wd.J_Wr, wd.r_w);
    torsio_drive_at_wear(&drv[0], 0.0, &wd);
    CHECK(wd.J_Wl == 150.0 && wd.r_w == 0.625, "wear 0 is the drive's wheels");
    torsio_drive_at_wear(&drv[1], 1.0, &wd);
    CHECK(wd.J_Wl == 95.0 && wd.r_w == 0.585, "worn wheels do not wear further");
    torsio_drive_default(&h);
    h.J_Wl = h.J_Wr = 180.0;
    torsio_drive_at_wear(&h, 0.5, &h);
    CHECK_NEAR(h.J_Wl, 180.0 * (1.0 - 0.5 * (1.0 - 95.0 / 150.0)), 1e-9,
               "heavier wheels by the embedded ratio, in place");

    /* the embedded worn drive on simulated traces; its mode */
    double f_worn = wheelset_mode(&drv[1]);
    CHECK_NEAR(f_worn, 65.1, 0.2, "worn wheelset mode (docs/model.md §6)");
    printf("worn drive, adhesion drop at 10 s (times in s)\n");
    static torsio_event ev[512];
    for (int li = 0; li < 2; li++) {
        double level = li == 0 ? 0.25 : 0.0;
        torsio_scenario sc;
        torsio_scenario_default(&sc);
        torsio_scenario_set_drop_level(&sc, level);
        sc.seed = 1;
        torsio_sim_result *r = NULL;
        char msg[256];
        int rc = torsio_sim_run(&drv[1], &sc, &r, msg, sizeof msg);
        CHECK(rc == 0, "worn sim: %s", msg);
        if (rc)
            continue;
        int err = -1;
        torsio_detector *d = make(&drv[1], r->fs, &err);
        CHECK(d != NULL, "worn detector: %s", torsio_detect_strerror(err));
        int nin;
        float *f = sim_frames(r, TORSIO_IN_IQ, &nin);
        size_t ne = d ? run_det(d, f, (size_t)r->frames, (size_t)nin, -4096, 3, ev, 512) : 0;
        int64_t t10 = (int64_t)(10.0 * r->fs);
        int before = count_raised(ev, ne, TORSIO_EV_SLIP, 0, t10) +
                     count_raised(ev, ne, TORSIO_EV_TORSION, 0, t10);
        int slip_after = count_raised(ev, ne, TORSIO_EV_SLIP, t10, r->frames);
        const torsio_sim_label *sl = sim_label(r, TORSIO_LABEL_SLIP);
        printf("  level %.2f: slip label %.3f, %d flags before 10 s, %d slip flags after\n", level,
               sl ? sl->start : NAN, before, slip_after);
        for (int i = 0; i < r->n_labels; i++)
            if (r->labels[i].kind == TORSIO_LABEL_TORSION)
                printf("    torsion label %.3f..%.3f\n", r->labels[i].start, r->labels[i].end);
        CHECK(before == 0, "level %.2f: %d flags before the drop", level, before);
        CHECK(sl == NULL || slip_after >= 1, "level %.2f: slip flagged after the drop", level);
        CHECK(sl != NULL, "level %.2f: the worn scenario slips", level);
        for (size_t i = 0; i < ne; i++)
            if (ev[i].kind == TORSIO_EV_TORSION && ev[i].phase == TORSIO_EV_CLEARED) {
                /* the truth: the axle torque's instantaneous frequency, envelope-weighted over
                 * the flag's life */
                double sw = 0.0, swf = 0.0;
                for (int64_t j = ev[i].start; j < ev[i].end && j < r->frames; j++) {
                    double w = r->data[TORSIO_CH_TORSION_ENV][j];
                    sw += w;
                    swf += w * r->data[TORSIO_CH_TORSION_FREQ][j];
                }
                double ft = sw > 0 ? swf / sw : NAN;
                printf(
                    "    torsion %.3f..%.3f s: %.2f Hz (axle torque %.2f Hz), %.2f A, %.1f kN m\n",
                    (double)ev[i].start / r->fs, (double)ev[i].end / r->fs, ev[i].freq_hz, ft,
                    ev[i].amp_A, ev[i].axle_kNm);
                CHECK(fabs(ev[i].freq_hz - 65.1) <= 3.0 || fabs(ev[i].freq_hz - ft) <= 1.0,
                      "torsion event at %.2f Hz (worn 65.1, axle torque %.2f)", ev[i].freq_hz, ft);
            }
        free(f);
        torsio_detect_destroy(d);
        torsio_sim_result_free(r);
    }
    return check_report();
}
