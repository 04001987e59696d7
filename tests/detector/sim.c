/* On simulator traces (torsio_sim, docs/model.md §9 seed scenario): the adhesion drop to Level 0.25
 * and 0 is flagged as slip before the speed-based protection detects it and within 0.2 s of the
 * slip label; torsional oscillation at Level 0.25 is flagged inside the torsion labels; a run
 * without adhesion drop, a drop that stays short of the adhesion peak (Level 0.5), and commanded
 * torque ramps without slip raise no slip (and, without drop, nothing at all). i1q alone, and
 * i1q + i1d + i1q*. */
#include "check.h"
#include "simrun.h"

static size_t detect(const torsio_sim_result *r, unsigned inputs, torsio_event *ev, size_t cap)
{
    int nin;
    float *f = sim_frames(r, inputs, &nin);
    torsio_detect_config c;
    torsio_detect_config_default(&c);
    c.inputs = inputs;
    c.sample_rate = r->fs;
    int err;
    torsio_detector *d = torsio_detect_create(&c, &err);
    size_t ne = d ? run_det(d, f, (size_t)r->frames, (size_t)nin, -4096, 1, ev, cap) : 0;
    torsio_detect_destroy(d);
    free(f);
    return ne;
}

static double first_time(const torsio_event *ev, size_t ne, int kind, double fs)
{
    for (size_t i = 0; i < ne; i++)
        if (ev[i].kind == kind && ev[i].phase == TORSIO_EV_RAISED)
            return (double)ev[i].start / fs;
    return NAN;
}

int main(void)
{
    static torsio_event ev[512];
    int torsion_hits = 0, torsion_runs = 0;
    printf("seed scenario, adhesion drop at 10 s (times in s)\n");
    printf("  level seed inputs  slip label  anti-slip  detected  lead   torsion label  "
           "detected\n");
    for (int li = 0; li < 2; li++) {
        double level = li == 0 ? 0.25 : 0.0;
        for (uint64_t seed = 1; seed <= 3; seed++) {
            torsio_sim_result *r = sim_seed(level, seed, 0, -1);
            CHECK(r != NULL, "simulation");
            if (!r)
                continue;
            const torsio_sim_label *sl = sim_label(r, TORSIO_LABEL_SLIP);
            const torsio_sim_label *tl = sim_label(r, TORSIO_LABEL_TORSION);
            CHECK(sl != NULL && r->antislip_detect_time == r->antislip_detect_time,
                  "the scenario slips and the protection acts");
            for (int v = 0; v < 2 && sl; v++) {
                unsigned in =
                    v == 0 ? TORSIO_IN_IQ : (TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF);
                size_t ne = detect(r, in, ev, 512);
                double ts = first_time(ev, ne, TORSIO_EV_SLIP, r->fs);
                double tt = first_time(ev, ne, TORSIO_EV_TORSION, r->fs);
                printf("  %5.2f %4llu %-7s %10.3f %10.3f %9.3f %5.3f  %6.3f..%6.3f %9.3f\n", level,
                       (unsigned long long)seed, v ? "q+d+q*" : "q", sl->start,
                       r->antislip_detect_time, ts, r->antislip_detect_time - ts,
                       tl ? tl->start : NAN, tl ? tl->end : NAN, tt);
                CHECK(ts == ts, "level %.2f seed %llu: slip flagged", level,
                      (unsigned long long)seed);
                CHECK(ts < r->antislip_detect_time, "slip %.3f before the protection %.3f", ts,
                      r->antislip_detect_time);
                CHECK(ts >= sl->start - 0.2 && ts <= sl->end, "slip %.3f within the label", ts);
                /* no flag before the drop */
                CHECK(count_raised(ev, ne, TORSIO_EV_SLIP, 0, (int64_t)(10.0 * r->fs)) == 0 &&
                          count_raised(ev, ne, TORSIO_EV_TORSION, 0, (int64_t)(10.0 * r->fs)) == 0,
                      "nothing before the drop");
                if (level == 0.25 && v == 0 && tl) {
                    torsion_runs++;
                    int inside = 0;
                    for (size_t i = 0; i < ne; i++)
                        if (ev[i].kind == TORSIO_EV_TORSION && ev[i].phase == TORSIO_EV_RAISED &&
                            in_label(r, TORSIO_LABEL_TORSION, (double)ev[i].start / r->fs, 0.0))
                            inside = 1;
                    torsion_hits += inside;
                }
            }
            torsio_sim_result_free(r);
        }
    }
    printf("torsion flagged inside a torsion label at Level 0.25 (i1q alone): %d of %d seeds\n",
           torsion_hits, torsion_runs);
    CHECK(torsion_hits >= 2, "torsion at Level 0.25 in %d/%d runs", torsion_hits, torsion_runs);

    /* no slip: no drop (Level 1), a drop short of the peak (0.5), commanded ramps (start at a low
     * torque, the demand ramp up to full torque at 20 kN m/s) */
    struct {
        const char *what;
        double level, M_start;
    } quiet[] = {{"no adhesion drop", 1.0, -1.0},
                 {"drop to Level 0.5 (no slip)", 0.5, -1.0},
                 {"demand ramp from 2 kN m, no drop", 1.0, 2000.0}};
    for (size_t k = 0; k < sizeof quiet / sizeof quiet[0]; k++) {
        torsio_scenario sc;
        torsio_scenario_default(&sc);
        torsio_scenario_set_drop_level(&sc, quiet[k].level);
        if (quiet[k].M_start >= 0)
            sc.M_start = quiet[k].M_start;
        torsio_sim_result *r = NULL;
        char msg[256];
        int rc = torsio_sim_run(NULL, &sc, &r, msg, sizeof msg);
        CHECK(rc == 0, "%s: %s", quiet[k].what, msg);
        if (rc)
            continue;
        for (int v = 0; v < 2; v++) {
            unsigned in = v == 0 ? TORSIO_IN_IQ : (TORSIO_IN_IQ | TORSIO_IN_ID | TORSIO_IN_IQ_REF);
            size_t ne = detect(r, in, ev, 512);
            int ns = count_raised(ev, ne, TORSIO_EV_SLIP, 0, r->frames),
                nt = count_raised(ev, ne, TORSIO_EV_TORSION, 0, r->frames),
                nw = count_raised(ev, ne, TORSIO_EV_WARNING, 0, r->frames);
            printf("  %-34s %-7s labels %d: slip %d torsion %d warning %d\n", quiet[k].what,
                   v ? "q+d+q*" : "q", r->n_labels, ns, nt, nw);
            CHECK(ns == 0, "%s (%s): %d slip flags", quiet[k].what, v ? "q+d+q*" : "q", ns);
            if (r->n_labels == 0)
                CHECK(nt == 0 && nw == 0, "%s: %d torsion, %d warning flags", quiet[k].what, nt,
                      nw);
        }
        torsio_sim_result_free(r);
    }
    return check_report();
}
