/* `torsio modes`: modes of the linearised wheelset (docs/model.md §6) at an operating point, and
 * sweeps against contact damping, wheel wear and speed, as a table, JSON or a gnuplot figure. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "torsio/modes.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const CMD = "modes";

static void usage(FILE *f)
{
    fprintf(
        f,
        "usage: torsio modes [drive.json|default|worn] [--speed V] [--creep S | --damping D]\n"
        "                    [--level L] [--electrical] [--f1 HZ [--i1q A]]\n"
        "                    [--sweep damping|wear|speed|level]\n"
        "                    [--json] [--plot FIG.png|.svg|.pdf] [--print-drive]\n\n"
        "Modes of the drive chain linearised around an operating point (docs/model.md §6).\n"
        "  drive.json       drive description (default: the embedded Skoda 109E-class drive)\n"
        "  --speed V        vehicle speed [m/s] (default 10)\n"
        "  --creep S        creep of both wheels [-]; contact damping from the adhesion slope\n"
        "  --damping D      contact damping of each wheel [N m s/rad] (default 0: free wheels)\n"
        "  --level L        adhesion Level of both wheels, 0 wet .. 1 dry (default 1)\n"
        "  --electrical     include the current loop and lagging speed feed-forward\n"
        "  --f1 HZ          also the loop's i1q and i1d per kN m at this stator frequency\n"
        "                   (what a detector given f1 uses for its limit) with the flux\n"
        "                   the field weakening sets there (docs/model.md §4.3): at the\n"
        "                   --i1q level and at the drive's full torque; the weakening's\n"
        "                   onset, the inverter's voltage limit at rated flux, and the\n"
        "                   least i1q per kN m over the drive's speed envelope\n"
        "  --i1q A          q current at --f1 [A] (default 0: no torque)\n"
        "  --sweep X        damping: +1e5 .. -4e3 N m s/rad; wear: new (0) .. worn (1) wheels;\n"
        "                   speed: 1 .. 60 m/s, level: 0 .. 1, both at the given creep\n"
        "  --json           JSON instead of a table\n"
        "  --plot FIG       draw the sweep (frequency, damping ratio, root locus) with gnuplot;\n"
        "                   .png, .svg or .pdf by the extension; the damping sweep on an\n"
        "                   asinh axis with its zero crossing marked\n"
        "  --print-drive    print the complete drive description as JSON (a file to edit)\n\n"
        "Exit status: 0 done, 1 the drive file or the computation failed, 2 usage error.\n");
}

static const char *const dof_names[TORSIO_NDOF] = {"R", "G", "HS", "Wl", "Wr"};
static const char *const el_names[TORSIO_NELEM] = {"gear", "clutch_r", "clutch_l", "axle"};

static cJSON *mode_json(const torsio_mode *m)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "freq_hz", m->freq);
    cJSON_AddNumberToObject(o, "zeta", m->zeta);
    cJSON_AddNumberToObject(o, "sigma", m->sigma);
    cJSON *e = cJSON_AddObjectToObject(o, "energy");
    for (int k = 0; k < TORSIO_NELEM; k++)
        cJSON_AddNumberToObject(e, el_names[k], m->energy[k]);
    cJSON *s = cJSON_AddObjectToObject(o, "shape");
    for (int k = 0; k < TORSIO_NDOF; k++) {
        cJSON *c = cJSON_AddObjectToObject(s, dof_names[k]);
        cJSON_AddNumberToObject(c, "abs", m->shape_abs[k]);
        cJSON_AddNumberToObject(c, "arg", m->shape_arg[k]);
    }
    return o;
}

static cJSON *modes_json(const torsio_modes *m)
{
    cJSON *o = cJSON_CreateObject();
    cJSON *dw = cJSON_AddArrayToObject(o, "contact_damping");
    cJSON_AddItemToArray(dw, cJSON_CreateNumber(m->d_w[0]));
    cJSON_AddItemToArray(dw, cJSON_CreateNumber(m->d_w[1]));
    cJSON *arr = cJSON_AddArrayToObject(o, "modes");
    for (int k = 0; k < m->n; k++)
        cJSON_AddItemToArray(arr, mode_json(&m->mode[k]));
    cJSON_AddNumberToObject(o, "wheelset_index", m->wheelset);
    if (m->wheelset >= 0) {
        cJSON_AddNumberToObject(o, "wheelset_freq_hz", m->mode[m->wheelset].freq);
        cJSON_AddNumberToObject(o, "wheelset_zeta", m->mode[m->wheelset].zeta);
        cJSON_AddNumberToObject(o, "rotor_speed_per_kNm", m->rotor_per_axle * 1e3);
        cJSON_AddNumberToObject(o, "iq_A_per_kNm", m->iq_per_axle * 1e3);
        /* only near an avoided crossing (docs/model.md §6.1): the other branch, and whether the
         * wheelset mode holds <= 1/2 of its strain energy in the axle */
        const int pt = torsio_modes_partner(m);
        if (pt >= 0) {
            cJSON_AddNumberToObject(o, "partner_index", pt);
            cJSON_AddNumberToObject(o, "partner_freq_hz", m->mode[pt].freq);
            cJSON_AddBoolToObject(o, "wheelset_mixed", torsio_modes_mixed(m));
        }
    }
    return o;
}

/* The loop at a given stator frequency and q current with the field-weakened flux
 * (docs/model.md §4.3), at the drive's full torque there, and the least over the envelope. */
struct fw_view {
    double i1d, psi2, iq, id;            /* at f1 and the i1q given */
    const char *regime;                  /* "rated flux" or "field weakening" */
    double full_i1q, full_i1d, full_iq;  /* at the drive's full torque at f1 */
    double onset_hz, onset0_hz, vlim_hz; /* weakening's onset (at i1q, without torque) */
    double top_speed, least, least_f1, least_i1q;
};

static void fw_view_at(const torsio_drive *d, const torsio_modes *m, double f1, double i1q,
                       struct fw_view *w)
{
    double wr;
    w->i1d = torsio_drive_fw_id_at_f1(d, f1, i1q, &wr);
    w->psi2 = d->Lh * w->i1d;
    w->regime = w->i1d < torsio_drive_id_rated(d) ? "field weakening" : "rated flux";
    w->iq = torsio_modes_current_at_f1_iq(d, m, f1, i1q, &w->id);
    torsio_drive_fw_refs(d, wr, torsio_drive_torque_avail(d, wr), NULL, &w->full_i1q, NULL);
    w->full_iq = torsio_modes_current_at_f1_iq(d, m, f1, w->full_i1q, &w->full_i1d);
    w->onset_hz = torsio_drive_fw_onset_hz(d, i1q);
    w->onset0_hz = torsio_drive_fw_onset_hz(d, 0.0);
    w->vlim_hz = torsio_drive_voltage_limit_hz(d, torsio_drive_id_rated(d), 0.0);
    w->top_speed = torsio_drive_top_speed(d);
    w->least = torsio_modes_least_current(d, m, 0.0, TORSIO_ENV_SHARE, &w->least_f1, &w->least_i1q);
}

static void print_table(const torsio_drive *d, const torsio_op *op, const torsio_modes *m,
                        double f1, double i1q)
{
    printf("drive: %s\n", d->name);
    if (op->damping_given)
        printf(
            "operating point: v0 %.2f m/s, contact damping %.4g / %.4g N m s/rad (left/right)%s\n",
            op->v0, m->d_w[0], m->d_w[1],
            m->d_w[0] == 0.0 && m->d_w[1] == 0.0 ? " (free wheels)" : "");
    else
        printf("operating point: v0 %.2f m/s, Level %.3g / %.3g, creep %.4g / %.4g -> contact "
               "damping %.4g / %.4g N m s/rad\n",
               op->v0, op->level[0], op->level[1], op->creep[0], op->creep[1], m->d_w[0],
               m->d_w[1]);
    printf("motor: %s\n\n",
           op->electrical ? "current loop with lagging speed feed-forward" : "ideal torque source");
    printf(" mode   f [Hz]     zeta     | strain energy share: gear clutch_r clutch_l  axle | "
           "shape |R| |G| |HS| |Wl| |Wr|\n");
    const int partner = torsio_modes_partner(m);
    for (int k = 0; k < m->n; k++) {
        const torsio_mode *o = &m->mode[k];
        printf(" %c%-3d %8.2f %10.5f    |                   %6.3f %8.3f %8.3f %5.3f |      "
               "%5.3f %5.3f %5.3f %5.3f %5.3f\n",
               k == m->wheelset ? '*'
               : k == partner   ? '+'
                                : ' ',
               k + 1, o->freq, o->zeta, o->energy[0], o->energy[1], o->energy[2], o->energy[3],
               o->shape_abs[0], o->shape_abs[1], o->shape_abs[2], o->shape_abs[3], o->shape_abs[4]);
    }
    if (m->wheelset >= 0) {
        const torsio_mode *o = &m->mode[m->wheelset];
        double id, iq = torsio_modes_current_at(d, m, op->v0, 0.0, &id);
        printf("\n* wheelset torsional mode: %.2f Hz, zeta %.5f; per kN m of axle-torque "
               "amplitude: rotor speed %.4g rad/s, i1q %.4g A (current loop at standstill; at "
               "%.3g m/s i1q %.4g A, i1d %.4g A)\n",
               o->freq, o->zeta, m->rotor_per_axle * 1e3, m->iq_per_axle * 1e3, op->v0, iq * 1e3,
               id * 1e3);
        if (partner >= 0) {
            /* near an avoided crossing: the axle's energy split between two branches (§6.1) */
            const torsio_mode *p = &m->mode[partner];
            printf("  %s: axle share %.3f; + the other branch, mode %d at %.2f Hz, holds %.3f "
                   "(the wheelset mode is the branch holding more)\n",
                   torsio_modes_mixed(m) ? "mixed" : "veering", o->energy[TORSIO_EL_AXLE],
                   partner + 1, p->freq, p->energy[TORSIO_EL_AXLE]);
        }
        if (f1 >= 0.0) {
            struct fw_view w;
            fw_view_at(d, m, f1, i1q, &w);
            printf(
                "  at stator frequency %.4g Hz, i1q %.4g A: i1d %.4g A (rotor flux %.4g Wb, %s), "
                "i1q %.4g A, i1d %.4g A per kN m\n",
                f1, i1q, w.i1d, w.psi2, w.regime, w.iq * 1e3, w.id * 1e3);
            printf("  at full torque there (i1q %.4g A): i1q %.4g A, i1d %.4g A per kN m\n",
                   w.full_i1q, w.full_iq * 1e3, w.full_i1d * 1e3);
            if (fabs(i1q) > 1.001 * fabs(w.full_i1q))
                fprintf(stderr,
                        "torsio modes: note: --i1q %g A is beyond the drive's full torque at "
                        "%g Hz (i1q %.4g A); the gains above are extrapolated\n",
                        i1q, f1, w.full_i1q);
            printf("  field weakening from %.4g Hz at this i1q (%.4g Hz without torque); the "
                   "inverter's voltage limit at rated flux (no torque) at %.4g Hz\n",
                   w.onset_hz, w.onset0_hz, w.vlim_hz);
            printf(
                "  least i1q per kN m over the envelope (0 .. %.4g m/s + %.3g m/s slip, top speed "
                "on level track): %.4g A at f1 %.4g Hz, i1q %.4g A\n",
                w.top_speed, d->fw_slip_allow, w.least * 1e3, w.least_f1, w.least_i1q);
        }
    } else {
        printf("\nwheelset torsional mode: overdamped (wheels held by the rail: no mode whose "
               "largest strain-energy element is the axle)\n");
    }
}

enum sweep { SW_NONE, SW_DAMPING, SW_WEAR, SW_SPEED, SW_LEVEL };

#define NPTS 121

struct point {
    double x;
    torsio_modes m;
};

static int run_sweep(const torsio_drive *d, const torsio_op *op0, enum sweep sw, struct point *pts)
{
    for (int k = 0; k < NPTS; k++) {
        double u = (double)k / (NPTS - 1);
        torsio_drive dd = *d;
        torsio_op op = *op0;
        double x = 0.0;
        if (sw == SW_DAMPING) {
            /* asinh spacing, dense around zero where the mode turns unstable */
            double a = asinh(1e5 / 500.0), b = asinh(-4e3 / 500.0);
            x = 500.0 * sinh(a + (b - a) * u);
            op.damping_given = 1;
            op.d_w[0] = op.d_w[1] = x;
        } else if (sw == SW_WEAR) {
            x = u;
            torsio_drive_at_wear(d, x, &dd);
        } else if (sw == SW_SPEED) {
            x = 1.0 + 59.0 * u;
            op.v0 = x;
        } else {
            x = u;
            op.level[0] = op.level[1] = x;
        }
        pts[k].x = x;
        char msg[256];
        if (torsio_modes_compute(&dd, &op, &pts[k].m, msg, sizeof msg) != 0) {
            torsio_err(CMD, "at sweep point %g: %s", x, msg);
            return -1;
        }
    }
    return 0;
}

static const char *sweep_label(enum sweep sw)
{
    return sw == SW_DAMPING ? "contact damping per wheel [N m s/rad]"
           : sw == SW_WEAR  ? "wheel wear (0 as given, 1 at the wear limit)"
           : sw == SW_SPEED ? "vehicle speed [m/s]"
                            : "adhesion Level (0 wet, 1 dry)";
}

static const char *sweep_name(enum sweep sw)
{
    return sw == SW_DAMPING ? "damping"
           : sw == SW_WEAR  ? "wear"
           : sw == SW_SPEED ? "speed"
                            : "level";
}

/* The damping sweep spans +1e5 .. -4e3 N m s/rad and the mode turns unstable near -900: on a
 * linear axis the crossing is squeezed into 4 % of the width. Its x axis is asinh(x / X0) (linear
 * within +-X0, logarithmic beyond), the same spacing as the sweep points. */
#define DAMP_X0 500.0

static int plot_sweep(const char *png, enum sweep sw, const struct point *pts, double zero)
{
    char term[200];
    if (torsio_plot_terminal(CMD, png, 1400, 1000, term, sizeof term) != 0)
        return -1;
    if (!torsio_have_gnuplot()) {
        torsio_err(CMD, "gnuplot is not installed (Debian: apt-get install gnuplot-nox): no figure "
                        "written");
        return -1;
    }
    char dat[4200];
    torsio_tmp_name(png, dat, sizeof dat);
    strncat(dat, ".dat", sizeof dat - strlen(dat) - 1);
    FILE *f = fopen(dat, "w");
    if (!f) {
        torsio_err(CMD, "cannot write %s: %s", dat, strerror(errno));
        return -1;
    }
    /* Blocks per mode number: x f zeta sigma; wheelset column separately. */
    for (int j = 0; j < TORSIO_MODES_MAX; j++) {
        int any = 0;
        for (int k = 0; k < NPTS; k++)
            if (pts[k].m.n > j) {
                const torsio_mode *o = &pts[k].m.mode[j];
                fprintf(f, "%.9g %.9g %.9g %.9g\n", pts[k].x, o->freq, o->zeta, o->sigma);
                any = 1;
            }
        if (any)
            fprintf(f, "\n\n");
    }
    fprintf(f, "# wheelset\n");
    for (int k = 0; k < NPTS; k++) {
        const torsio_modes *m = &pts[k].m;
        if (m->wheelset >= 0)
            fprintf(f, "%.9g %.9g %.9g %.9g\n", pts[k].x, m->mode[m->wheelset].freq,
                    m->mode[m->wheelset].zeta, m->mode[m->wheelset].sigma);
        else
            fprintf(f, "\n");
    }
    int bad = ferror(f);
    if (fclose(f) != 0 || bad) {
        torsio_err(CMD, "cannot write %s", dat);
        remove(dat);
        return -1;
    }
    char tmp[4200];
    torsio_tmp_name(png, tmp, sizeof tmp);
    size_t cap = 16384, n = 0;
    char *s = malloc(cap);
    if (!s) {
        remove(dat);
        return -1;
    }
    int nblocks = 0;
    for (int j = 0; j < TORSIO_MODES_MAX; j++)
        for (int k = 0; k < NPTS; k++)
            if (pts[k].m.n > j) {
                nblocks = j + 1;
                break;
            }
    n += (size_t)snprintf(s + n, cap - n,
                          "%sset output '%s'\n"
                          "set multiplot layout 2,2 title 'torsio modes: linearised wheelset, "
                          "sweep of %s'\nset grid\nset key off\nset xlabel '%s'\n",
                          term, tmp, sw == SW_DAMPING ? "contact damping" : sweep_name(sw),
                          sweep_label(sw));
    if (sw == SW_DAMPING) {
        n += (size_t)snprintf(
            s + n, cap - n,
            "set nonlinear x via asinh(x/%g) inverse %g*sinh(x)\n"
            "set xrange [-4000:100000]\n"
            "set xtics ('-4000' -4000, '-2000' -2000, '-1000' -1000, '0' 0, '1000' 1000, "
            "'3000' 3000, '10^4' 10000, '3 10^4' 30000, '10^5' 100000)\n"
            "set xlabel '%s (asinh scale: linear within +-%g)'\n",
            DAMP_X0, DAMP_X0, sweep_label(sw), DAMP_X0);
        if (isfinite(zero))
            n += (size_t)snprintf(s + n, cap - n,
                                  "set arrow 1 from %.6g, graph 0 to %.6g, graph 1 nohead dt 2 lw "
                                  "1.5 lc rgb 'black' front\n"
                                  "set label 1 'zeta = 0 at d_w = %.0f' at %.6g, graph 0.92 left "
                                  "offset 0.5,0 front noenhanced\n",
                                  zero, zero, zero, zero);
    }
    n += (size_t)snprintf(
        s + n, cap - n,
        "set ylabel 'frequency [Hz]'\nset title 'all modes (wheelset mode in blue)'\n"
        "plot for [j=0:%d] '%s' index j using 1:2 with lines lw 1 lc rgb '#888888', "
        "'%s' index %d using 1:2 with lines lw 3 lc rgb '%s'\n"
        "set ylabel 'damping ratio zeta [-]'\nset title 'wheelset torsional mode: damping "
        "(below 0: self-excited)%s'\n%s"
        "plot '%s' index %d using 1:3 with lines lw 3 lc rgb '%s', 0 lw 1.5 lc rgb 'black'\n"
        "set yrange [*:*]\n"
        "set ylabel 'frequency [Hz]'\nset title 'wheelset mode frequency'\n"
        "plot '%s' index %d using 1:2 with lines lw 3 lc rgb '%s'\n",
        nblocks - 1, dat, dat, nblocks, TORSIO_COLOR_TORSION,
        sw == SW_DAMPING ? ", axis cut at 0.25" : "",
        sw == SW_DAMPING ? "set yrange [-0.05:0.25]\n" : "", dat, nblocks, TORSIO_COLOR_TORSION,
        dat, nblocks, TORSIO_COLOR_TORSION);
    n += (size_t)snprintf(s + n, cap - n,
                          "unset nonlinear x\nunset arrow 1\nunset label 1\nset xtics auto\n"
                          "set xrange [*:*]\n"
                          "set xlabel 'real part sigma [1/s]'\nset ylabel 'frequency [Hz]'\n"
                          "set title 'root locus (colour: swept quantity)'\nset xzeroaxis\n"
                          "set yzeroaxis\nset colorbox\n");
    if (sw == SW_DAMPING)
        n += (size_t)snprintf(s + n, cap - n,
                              "set cbtics ('-4000' asinh(-4000/%g), '0' 0, '1000' asinh(2), '10^4'"
                              " asinh(20), '10^5' asinh(200))\n"
                              "plot for [j=0:%d] '%s' index j using 4:2:(asinh($1/%g)) with points"
                              " pt 7 ps 0.6 palette\n",
                              DAMP_X0, nblocks - 1, dat, DAMP_X0);
    else
        n += (size_t)snprintf(s + n, cap - n,
                              "plot for [j=0:%d] '%s' index j using 4:2:1 with points pt 7 ps 0.6 "
                              "palette\n",
                              nblocks - 1, dat);
    n += (size_t)snprintf(s + n, cap - n, "unset multiplot\n");
    int rc = n < cap ? torsio_gnuplot(CMD, s) : -1;
    free(s);
    remove(dat);
    if (rc == 0 && rename(tmp, png) != 0) {
        torsio_err(CMD, "cannot write %s: %s", png, strerror(errno));
        rc = -1;
    }
    if (rc != 0)
        remove(tmp);
    return rc;
}

/* "x" (both wheels) or "left,right", each in [lo, hi]. */
static int parse_pair(const char *opt, const char *val, double lo, double hi, double out[2])
{
    char buf[128];
    if (!val) {
        torsio_err(CMD, "%s needs a value (one number, or left,right)", opt);
        return -1;
    }
    snprintf(buf, sizeof buf, "%s", val);
    char *comma = strchr(buf, ',');
    if (comma)
        *comma = '\0';
    double v[2];
    if (torsio_parse_double(CMD, opt, buf, &v[0]) != 0)
        return -1;
    v[1] = v[0];
    if (comma && torsio_parse_double(CMD, opt, comma + 1, &v[1]) != 0)
        return -1;
    for (int w = 0; w < 2; w++)
        if (!(v[w] >= lo && v[w] <= hi)) {
            torsio_err(CMD, "%s %g out of range [%g, %g]", opt, v[w], lo, hi);
            return -1;
        }
    out[0] = v[0];
    out[1] = v[1];
    return 0;
}

int torsio_cmd_modes(int argc, char **argv)
{
    const char *drive_path = NULL, *plot = NULL;
    int json = 0, have_creep = 0, have_damping = 0, print_drive = 0;
    double f1 = NAN, i1q = 0.0;
    int have_i1q = 0;
    enum sweep sw = SW_NONE;
    torsio_op op;
    torsio_op_free(&op);
    enum {
        O_JSON = 256,
        O_PRINT,
        O_ELEC,
        O_SPEED,
        O_CREEP,
        O_DAMP,
        O_LEVEL,
        O_SWEEP,
        O_PLOT,
        O_F1,
        O_I1Q
    };
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        {"json", no_argument, NULL, O_JSON},
        {"print-drive", no_argument, NULL, O_PRINT},
        {"electrical", no_argument, NULL, O_ELEC},
        {"speed", required_argument, NULL, O_SPEED},
        {"creep", required_argument, NULL, O_CREEP},
        {"damping", required_argument, NULL, O_DAMP},
        {"level", required_argument, NULL, O_LEVEL},
        {"sweep", required_argument, NULL, O_SWEEP},
        {"plot", required_argument, NULL, O_PLOT},
        {"f1", required_argument, NULL, O_F1},
        {"i1q", required_argument, NULL, O_I1Q},
        {NULL, 0, NULL, 0},
    };
    int c, st = 0;
    double x;
    while ((c = torsio_getopt(CMD, &st, argc, argv, "h", longopts)) != -1) {
        switch (c) {
        case 'h': usage(stdout); return TORSIO_EXIT_OK;
        case O_JSON: json = 1; break;
        case O_PRINT: print_drive = 1; break;
        case O_ELEC: op.electrical = 1; break;
        case O_PLOT: plot = optarg; break;
        case O_F1:
            if (torsio_parse_double(CMD, "--f1", optarg, &x) != 0)
                return TORSIO_EXIT_USAGE;
            if (!(fabs(x) <= 1e4)) {
                torsio_err(CMD, "--f1 %g out of range [-1e4, 1e4] Hz", x);
                return TORSIO_EXIT_USAGE;
            }
            if (x < 0.0)
                torsio_err(CMD,
                           "note: --f1 %g: the gains depend on |f1| only (the sign is the "
                           "field's direction); shown at %g Hz",
                           x, fabs(x));
            f1 = fabs(x);
            break;
        case O_I1Q:
            if (torsio_parse_double(CMD, "--i1q", optarg, &x) != 0)
                return TORSIO_EXIT_USAGE;
            if (!(fabs(x) <= 1e5)) {
                torsio_err(CMD, "--i1q %g out of range [-1e5, 1e5] A", x);
                return TORSIO_EXIT_USAGE;
            }
            i1q = x;
            have_i1q = 1;
            break;
        case O_SPEED:
            if (torsio_parse_double(CMD, "--speed", optarg, &x) != 0)
                return TORSIO_EXIT_USAGE;
            if (!(x > 0.0 && x <= 150.0)) {
                torsio_err(CMD, "--speed %g out of range (0, 150] m/s", x);
                return TORSIO_EXIT_USAGE;
            }
            op.v0 = x;
            break;
        case O_CREEP:
            if (parse_pair("--creep", optarg, 0.0, 1.0, op.creep) != 0)
                return TORSIO_EXIT_USAGE;
            have_creep = 1;
            break;
        case O_DAMP:
            if (parse_pair("--damping", optarg, -1e8, 1e8, op.d_w) != 0)
                return TORSIO_EXIT_USAGE;
            have_damping = 1;
            break;
        case O_LEVEL:
            if (parse_pair("--level", optarg, 0.0, 1.0, op.level) != 0)
                return TORSIO_EXIT_USAGE;
            break;
        case O_SWEEP:
            if (strcmp(optarg, "damping") == 0)
                sw = SW_DAMPING;
            else if (strcmp(optarg, "wear") == 0)
                sw = SW_WEAR;
            else if (strcmp(optarg, "speed") == 0)
                sw = SW_SPEED;
            else if (strcmp(optarg, "level") == 0)
                sw = SW_LEVEL;
            else {
                static const char *const names[] = {"damping", "wear", "speed", "level"};
                const char *best = torsio_suggest(optarg, names, 4);
                torsio_err(CMD, "--sweep '%s': must be damping, wear, speed or level%s%s%s", optarg,
                           best ? " (did you mean '" : "", best ? best : "", best ? "'?)" : "");
                return TORSIO_EXIT_USAGE;
            }
            break;
        default: return TORSIO_EXIT_USAGE;
        }
    }
    for (int k = optind; k < argc; k++) {
        if (drive_path) {
            torsio_err(CMD, "more than one drive file given ('%s' and '%s')", drive_path, argv[k]);
            return TORSIO_EXIT_USAGE;
        }
        drive_path = argv[k];
    }
    if (have_i1q && !(f1 >= 0.0)) {
        torsio_err(CMD, "--i1q needs --f1 (the q current at that stator frequency)");
        return TORSIO_EXIT_USAGE;
    }
    if (plot && !torsio_plot_ext_ok(plot)) {
        torsio_err(CMD, "--plot %s: the figure must end in .png, .svg or .pdf", plot);
        return TORSIO_EXIT_USAGE;
    }
    if (have_creep && have_damping) {
        torsio_err(CMD, "--creep and --damping exclude each other");
        return 2;
    }
    if ((sw == SW_SPEED || sw == SW_LEVEL) && !have_creep) {
        torsio_err(CMD, "--sweep %s needs --creep (the contact damping follows from the creep)",
                   sw == SW_SPEED ? "speed" : "level");
        return 2;
    }
    if (plot && sw == SW_NONE) {
        torsio_err(CMD, "--plot draws a sweep: give --sweep damping|wear|speed|level");
        return TORSIO_EXIT_USAGE;
    }
    if (plot && !torsio_have_gnuplot()) {
        torsio_err(CMD, "gnuplot is not installed (Debian: apt-get install gnuplot-nox): no figure "
                        "written");
        return TORSIO_EXIT_FAIL;
    }
    if (plot) {
        const char *outs[1] = {plot};
        const char *ins[1] = {torsio_path_exists(drive_path) ? drive_path : NULL};
        if (torsio_check_outputs(CMD, outs, 1, ins, 1) != 0)
            return TORSIO_EXIT_FAIL;
    }
    if (have_creep)
        op.damping_given = 0;
    if (torsio_check_not_dir(CMD, "drive", drive_path))
        return TORSIO_EXIT_FAIL;
    torsio_drive d;
    char msg[512];
    int rc = torsio_drive_load(drive_path ? drive_path : "default", &d, msg, sizeof msg);
    if (rc) {
        torsio_err(CMD, "%s", msg);
        return 1;
    }
    if (print_drive) {
        char *text = torsio_drive_to_json(&d);
        if (!text) {
            torsio_err(CMD, "out of memory");
            return 1;
        }
        puts(text);
        free(text);
        return 0;
    }
    if (sw == SW_NONE) {
        torsio_modes m;
        if (torsio_modes_compute(&d, &op, &m, msg, sizeof msg) != 0) {
            torsio_err(CMD, "%s", msg);
            return 1;
        }
        if (json) {
            cJSON *o = modes_json(&m);
            if (m.wheelset >= 0) {
                /* the current loop at the operating point's speed, without torque (what the
                 * table's last line prints); iq_A_per_kNm above is its standstill value */
                double id, iq = torsio_modes_current_at(&d, &m, op.v0, 0.0, &id);
                cJSON_AddNumberToObject(o, "iq_A_per_kNm_at_speed", iq * 1e3);
                cJSON_AddNumberToObject(o, "id_A_per_kNm_at_speed", id * 1e3);
                if (f1 >= 0.0) {
                    /* the loop at a given stator frequency (what a detector given f1 uses) */
                    struct fw_view w;
                    fw_view_at(&d, &m, f1, i1q, &w);
                    cJSON_AddNumberToObject(o, "iq_A_per_kNm_at_f1", w.iq * 1e3);
                    cJSON_AddNumberToObject(o, "id_A_per_kNm_at_f1", w.id * 1e3);
                    cJSON_AddNumberToObject(o, "i1q_A_at_f1", i1q);
                    cJSON_AddNumberToObject(o, "i1d_A_at_f1", w.i1d);
                    cJSON_AddNumberToObject(o, "full_i1q_A_at_f1", w.full_i1q);
                    cJSON_AddNumberToObject(o, "full_iq_A_per_kNm_at_f1", w.full_iq * 1e3);
                    cJSON_AddNumberToObject(o, "full_id_A_per_kNm_at_f1", w.full_i1d * 1e3);
                    cJSON_AddNumberToObject(o, "fw_onset_hz", w.onset_hz);
                    cJSON_AddNumberToObject(o, "fw_onset_hz_no_torque", w.onset0_hz);
                    cJSON_AddNumberToObject(o, "voltage_limit_hz", w.vlim_hz);
                    cJSON_AddNumberToObject(o, "top_speed_m_s", w.top_speed);
                    cJSON_AddNumberToObject(o, "least_iq_A_per_kNm", w.least * 1e3);
                    cJSON_AddNumberToObject(o, "least_at_f1_hz", w.least_f1);
                    cJSON_AddNumberToObject(o, "least_at_i1q_A", w.least_i1q);
                }
            }
            cJSON_AddStringToObject(o, "drive", d.name);
            char *s = cJSON_Print(o);
            if (s)
                puts(s);
            free(s);
            cJSON_Delete(o);
        } else {
            print_table(&d, &op, &m, f1, i1q);
        }
        return 0;
    }
    struct point *pts = calloc(NPTS, sizeof *pts);
    if (!pts) {
        torsio_err(CMD, "out of memory");
        return 1;
    }
    if (run_sweep(&d, &op, sw, pts) != 0) {
        free(pts);
        return 1;
    }
    if (json) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "drive", d.name);
        cJSON_AddStringToObject(o, "sweep", sweep_name(sw));
        cJSON *arr = cJSON_AddArrayToObject(o, "points");
        for (int k = 0; k < NPTS; k++) {
            cJSON *p = modes_json(&pts[k].m);
            cJSON_AddNumberToObject(p, "x", pts[k].x);
            cJSON_AddItemToArray(arr, p);
        }
        char *s = cJSON_Print(o);
        if (s)
            puts(s);
        free(s);
        cJSON_Delete(o);
    } else {
        printf("drive: %s; sweep of %s\n", d.name, sweep_label(sw));
        if (sw == SW_WEAR) {
            torsio_drive w;
            torsio_drive_at_wear(&d, 1.0, &w);
            printf("wheels: J_W %.1f / %.1f -> %.1f / %.1f kg m^2, r_w %.3f -> %.3f m\n", d.J_Wl,
                   d.J_Wr, w.J_Wl, w.J_Wr, d.r_w, w.r_w);
        }
        printf("%14s %12s %12s %12s   all modes [Hz]\n", "x", "f_ws [Hz]", "zeta_ws", "d_w");
        for (int k = 0; k < NPTS; k++) {
            const torsio_modes *m = &pts[k].m;
            if (m->wheelset >= 0)
                printf("%14.6g %12.3f %12.5f %12.5g  ", pts[k].x, m->mode[m->wheelset].freq,
                       m->mode[m->wheelset].zeta, m->d_w[0]);
            else
                printf("%14.6g %12s %12s %12.5g  ", pts[k].x, "overdamped", "-", m->d_w[0]);
            for (int j = 0; j < m->n; j++)
                printf(" %.2f", m->mode[j].freq);
            const int pt = torsio_modes_partner(m);
            if (torsio_modes_mixed(m))
                printf("  mixed %.3f / %.3f", m->mode[m->wheelset].energy[TORSIO_EL_AXLE],
                       pt >= 0 ? m->mode[pt].energy[TORSIO_EL_AXLE] : 0.0);
            printf("\n");
        }
    }
    double zero = NAN;
    if (sw == SW_DAMPING) {
        zero = torsio_modes_zero_damping(&d, op.electrical, -4e3, 0.0);
        if (!json)
            printf("wheelset mode damping crosses zero at d_w = %.4g N m s/rad per wheel\n", zero);
    }
    rc = 0;
    if (plot)
        rc = plot_sweep(plot, sw, pts, zero) == 0 ? 0 : 1;
    free(pts);
    return rc;
}
