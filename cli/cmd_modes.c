/* `torsio modes`: modes of the linearised wheelset (MODEL.md §6) at an operating point, and
 * sweeps against contact damping, wheel wear and speed, as a table, JSON or a gnuplot figure. */
#define _POSIX_C_SOURCE 200809L
#include "commands.h"
#include "torsio/modes.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const CMD = "modes";

static void usage(FILE *f)
{
    fprintf(
        f, "usage: torsio modes [drive.json|default|worn] [--speed V] [--creep S | --damping D]\n"
           "                    [--level L] [--electrical] [--sweep damping|wear|speed|level]\n"
           "                    [--json] [--plot FILE.png] [--print-drive]\n\n"
           "Modes of the drive chain linearised around an operating point (MODEL.md §6).\n"
           "  drive.json       drive description (default: the embedded Skoda 109E-class drive)\n"
           "  --speed V        vehicle speed [m/s] (default 10)\n"
           "  --creep S        creep of both wheels [-]; contact damping from the adhesion slope\n"
           "  --damping D      contact damping of each wheel [N m s/rad] (default 0: free wheels)\n"
           "  --level L        adhesion Level of both wheels, 0 wet .. 1 dry (default 1)\n"
           "  --electrical     include the current loop and lagging speed feed-forward\n"
           "  --sweep X        damping: +1e5 .. -4e3 N m s/rad; wear: new (0) .. worn (1) wheels;\n"
           "                   speed: 1 .. 60 m/s, level: 0 .. 1, both at the given creep\n"
           "  --json           JSON instead of a table\n"
           "  --plot FILE.png  draw the sweep (frequency, damping ratio, root locus) with gnuplot\n"
           "  --print-drive    print the complete drive description as JSON (a file to edit)\n");
}

static const char *const dof_names[TORSIO_NDOF] = {"R", "G", "HS", "Wl", "Wr"};
static const char *const el_names[TORSIO_NELEM] = {"gear", "clutch_r", "clutch_l", "axle"};

/* Drive at wear fraction w in [0, 1]: inertia and radius interpolated new -> worn. */
static void apply_wear(torsio_drive *d, const torsio_drive *base, double w)
{
    torsio_drive worn;
    torsio_drive_default_worn(&worn);
    torsio_drive ref;
    torsio_drive_default(&ref);
    *d = *base;
    /* Scale by the embedded drive's worn/new ratios, so a user drive wears the same way. */
    d->J_Wl = base->J_Wl * (1.0 + w * (worn.J_Wl / ref.J_Wl - 1.0));
    d->J_Wr = base->J_Wr * (1.0 + w * (worn.J_Wr / ref.J_Wr - 1.0));
    d->r_w = base->r_w * (1.0 + w * (worn.r_w / ref.r_w - 1.0));
}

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
    }
    return o;
}

static void print_table(const torsio_drive *d, const torsio_op *op, const torsio_modes *m)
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
    for (int k = 0; k < m->n; k++) {
        const torsio_mode *o = &m->mode[k];
        printf(" %c%-3d %8.2f %10.5f    |                   %6.3f %8.3f %8.3f %5.3f |      "
               "%5.3f %5.3f %5.3f %5.3f %5.3f\n",
               k == m->wheelset ? '*' : ' ', k + 1, o->freq, o->zeta, o->energy[0], o->energy[1],
               o->energy[2], o->energy[3], o->shape_abs[0], o->shape_abs[1], o->shape_abs[2],
               o->shape_abs[3], o->shape_abs[4]);
    }
    if (m->wheelset >= 0) {
        const torsio_mode *o = &m->mode[m->wheelset];
        printf("\n* wheelset torsional mode: %.2f Hz, zeta %.5f; per kN m of axle-torque "
               "amplitude: rotor speed %.4g rad/s, i1q %.4g A\n",
               o->freq, o->zeta, m->rotor_per_axle * 1e3, m->iq_per_axle * 1e3);
    } else {
        printf("\nwheelset torsional mode: overdamped (wheels held by the rail)\n");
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
            apply_wear(&dd, d, x);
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
           : sw == SW_WEAR  ? "wheel wear (0 new, 1 worn: J_W 150->95 kg m^2, r_w 0.625->0.585 m)"
           : sw == SW_SPEED ? "vehicle speed [m/s]"
                            : "adhesion Level (0 wet, 1 dry)";
}

static int plot_sweep(const char *png, enum sweep sw, const struct point *pts)
{
    char dat[4200];
    torsio_tmp_name(png, dat, sizeof dat);
    strncat(dat, ".dat", sizeof dat - strlen(dat) - 1);
    FILE *f = fopen(dat, "w");
    if (!f) {
        torsio_err(CMD, "cannot write %s", dat);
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
    fclose(f);
    char tmp[4200];
    torsio_tmp_name(png, tmp, sizeof tmp);
    strncat(tmp, ".png", sizeof tmp - strlen(tmp) - 1);
    size_t cap = 16384;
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
    snprintf(s, cap,
             "set terminal pngcairo size 1400,1000 font 'sans,11'\n"
             "set output '%s'\n"
             "set multiplot layout 2,2 title 'torsio modes: linearised wheelset, sweep of %s'\n"
             "set grid\nset key off\n"
             "set xlabel '%s'\nset ylabel 'frequency [Hz]'\nset title 'all modes'\n"
             "plot for [j=0:%d] '%s' index j using 1:2 with lines lw 1 lc rgb '#888888', "
             "'%s' index %d using 1:2 with lines lw 3 lc rgb '#c00000'\n"
             "set ylabel 'damping ratio zeta [-]'\nset title 'wheelset torsional mode'\n"
             "set yrange [*:*]\n"
             "plot '%s' index %d using 1:3 with lines lw 3 lc rgb '#c00000', 0 lc rgb 'black'\n"
             "set ylabel 'frequency [Hz]'\nset title 'wheelset mode frequency'\n"
             "plot '%s' index %d using 1:2 with lines lw 3 lc rgb '#c00000'\n"
             "set xlabel 'real part sigma [1/s]'\nset ylabel 'frequency [Hz]'\n"
             "set title 'root locus (colour: swept quantity)'\nset xzeroaxis\nset yzeroaxis\n"
             "set key off\nset colorbox\n"
             "plot for [j=0:%d] '%s' index j using 4:2:1 with points pt 7 ps 0.6 palette\n"
             "unset multiplot\n",
             tmp,
             sw == SW_DAMPING ? "contact damping"
             : sw == SW_WEAR  ? "wheel wear"
                              : "speed",
             sweep_label(sw), nblocks - 1, dat, dat, nblocks, dat, nblocks, dat, nblocks,
             nblocks - 1, dat);
    int rc = torsio_gnuplot(CMD, s);
    free(s);
    remove(dat);
    if (rc == 0 && rename(tmp, png) != 0) {
        torsio_err(CMD, "cannot write %s", png);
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
    enum sweep sw = SW_NONE;
    torsio_op op;
    torsio_op_free(&op);
    for (int k = 1; k < argc; k++) {
        const char *a = argv[k];
        const char *val = k + 1 < argc ? argv[k + 1] : NULL;
        double x;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--json") == 0) {
            json = 1;
        } else if (strcmp(a, "--print-drive") == 0) {
            print_drive = 1;
        } else if (strcmp(a, "--electrical") == 0) {
            op.electrical = 1;
        } else if (strcmp(a, "--speed") == 0) {
            if (torsio_parse_double(CMD, a, val, &x) != 0)
                return 2;
            k++;
            if (!(x > 0.0 && x <= 150.0)) {
                torsio_err(CMD, "--speed %g out of range (0, 150] m/s", x);
                return 2;
            }
            op.v0 = x;
        } else if (strcmp(a, "--creep") == 0) {
            if (parse_pair(a, val, 0.0, 1.0, op.creep) != 0)
                return 2;
            k++;
            have_creep = 1;
        } else if (strcmp(a, "--damping") == 0) {
            if (parse_pair(a, val, -1e8, 1e8, op.d_w) != 0)
                return 2;
            k++;
            have_damping = 1;
        } else if (strcmp(a, "--level") == 0) {
            if (parse_pair(a, val, 0.0, 1.0, op.level) != 0)
                return 2;
            k++;
        } else if (strcmp(a, "--sweep") == 0) {
            if (!val) {
                torsio_err(CMD, "--sweep needs damping, wear, speed or level");
                return 2;
            }
            k++;
            if (strcmp(val, "damping") == 0)
                sw = SW_DAMPING;
            else if (strcmp(val, "wear") == 0)
                sw = SW_WEAR;
            else if (strcmp(val, "speed") == 0)
                sw = SW_SPEED;
            else if (strcmp(val, "level") == 0)
                sw = SW_LEVEL;
            else {
                torsio_err(CMD, "--sweep '%s': must be damping, wear, speed or level", val);
                return 2;
            }
        } else if (strcmp(a, "--plot") == 0) {
            if (!val) {
                torsio_err(CMD, "--plot needs a file name");
                return 2;
            }
            plot = val;
            k++;
        } else if (a[0] == '-' && a[1] != '\0') {
            torsio_err(CMD, "unknown option '%s'", a);
            usage(stderr);
            return 2;
        } else if (!drive_path) {
            drive_path = a;
        } else {
            torsio_err(CMD, "more than one drive file given ('%s')", a);
            return 2;
        }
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
        torsio_err(CMD, "--plot draws a sweep: give --sweep damping|wear|speed");
        return 2;
    }
    if (have_creep)
        op.damping_given = 0;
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
            cJSON_AddStringToObject(o, "drive", d.name);
            char *s = cJSON_Print(o);
            if (s)
                puts(s);
            free(s);
            cJSON_Delete(o);
        } else {
            print_table(&d, &op, &m);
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
        cJSON_AddStringToObject(o, "sweep",
                                sw == SW_DAMPING ? "damping"
                                : sw == SW_WEAR  ? "wear"
                                                 : "speed");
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
            printf("\n");
        }
        if (sw == SW_DAMPING) {
            double z = torsio_modes_zero_damping(&d, op.electrical, -4e3, 0.0);
            printf("wheelset mode damping crosses zero at d_w = %.4g N m s/rad per wheel\n", z);
        }
    }
    rc = 0;
    if (plot)
        rc = plot_sweep(plot, sw, pts) == 0 ? 0 : 1;
    free(pts);
    return rc;
}
