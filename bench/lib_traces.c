/* The traces of a benchmark set: a dataset directory's manifest.json (docs/datasets.md) or any
 * directory of traces, and, for each trace, the channels and sidecar fields the harness uses --
 * labels, the protection's detection times, the scenario's sensor noise (for the latency limit's
 * noise density) and the i1q-per-axle-torque transfer. */
#include "bench_internal.h"

#include <cjson/cJSON.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

void bench_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || !len)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

static char *slurp(const char *path, char *msg, size_t len)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        bench_msg(msg, len, "%s: %s", path, strerror(errno));
        return NULL;
    }
    fseek(f, 0, SEEK_END);
    long sz = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = sz >= 0 ? malloc((size_t)sz + 1) : NULL;
    if (!b || fread(b, 1, (size_t)sz, f) != (size_t)sz) {
        bench_msg(msg, len, "%s: cannot read", path);
        free(b);
        fclose(f);
        return NULL;
    }
    b[sz] = 0;
    fclose(f);
    return b;
}

static int has_suffix(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && strcasecmp(s + a - b, suf) == 0;
}

/* The sidecar of a trace: the trace library's name (<audio>.json), or the name of torsio 0.1.0
 * traces (the extension replaced by .json), whichever exists. 0, or -1 if neither does. */
static int sidecar_of(const char *path, char *out, size_t len)
{
    struct stat st;
    if (torsio_trace_sidecar_path(path, out, len) == 0 && stat(out, &st) == 0)
        return 0;
    const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash))
        return -1;
    int w = snprintf(out, len, "%.*s.json", (int)(dot - path), path);
    return w > 0 && (size_t)w < len && stat(out, &st) == 0 ? 0 : -1;
}

static int item_cmp(const void *a, const void *b)
{
    return strcmp(((const bench_item *)a)->path, ((const bench_item *)b)->path);
}

static const char *str_of(const cJSON *o, const char *const *keys)
{
    for (int k = 0; keys[k]; k++) {
        const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, keys[k]);
        if (cJSON_IsString(v) && v->valuestring[0])
            return v->valuestring;
    }
    return NULL;
}

static double num_of(const cJSON *o, const char *key, double def)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : def;
}

/* The wheels (J_Wl, J_Wr, r_w) of the set's drive NAME before the dataset's wear, from the
 * spec.json beside its manifest (docs/datasets.md "drives"): a builtin drive's, or a drive file's
 * when its copies ("NAME.k") perturb no wheel parameter; w[] stays NaN otherwise. */
static void base_wheels_of(const cJSON *drives, const char *dir, const char *name, double w[4])
{
    w[0] = w[1] = w[2] = NAN;
    w[3] = 0.0;
    if (!drives || !name[0])
        return;
    char key[64];
    snprintf(key, sizeof key, "%s", name);
    const cJSON *e = cJSON_GetObjectItemCaseSensitive(drives, key);
    char *dot = strrchr(key, '.');
    if (!e && dot) { /* a copy of a perturbed entry */
        *dot = 0;
        e = cJSON_GetObjectItemCaseSensitive(drives, key);
    }
    if (!cJSON_IsObject(e))
        return;
    const cJSON *pe = cJSON_GetObjectItemCaseSensitive(e, "perturb");
    static const char *const wheel_keys[] = {"chain.J_Wl", "chain.J_Wr", "chain.r_w", "J_Wl",
                                             "J_Wr",       "r_w",        NULL};
    for (int k = 0; wheel_keys[k]; k++)
        if (cJSON_GetObjectItemCaseSensitive(pe, wheel_keys[k]))
            return;
    static const char *const b_keys[] = {"builtin", NULL}, *const f_keys[] = {"file", NULL};
    const char *b = str_of(e, b_keys), *f = str_of(e, f_keys);
    torsio_drive d;
    char path[4200], m2[300];
    if (b) {
        if (torsio_drive_builtin(b, &d) != 0)
            return;
    } else if (f) {
        if (f[0] == '/')
            snprintf(path, sizeof path, "%s", f);
        else
            snprintf(path, sizeof path, "%s/%s", dir, f);
        if (torsio_drive_load(path, &d, m2, sizeof m2) != 0)
            return;
    } else
        return;
    w[0] = d.J_Wl;
    w[1] = d.J_Wr;
    w[2] = d.r_w;
}

static int list_manifest(const char *dir, const char *mpath, bench_item **items, int *n, char *msg,
                         size_t len)
{
    char *text = slurp(mpath, msg, len);
    if (!text)
        return -1;
    cJSON *root = cJSON_Parse(text);
    free(text);
    if (!root) {
        bench_msg(msg, len, "%s: malformed JSON", mpath);
        return -1;
    }
    const cJSON *arr = cJSON_IsArray(root) ? root : NULL;
    static const char *const arr_keys[] = {"traces", "entries", "items", NULL};
    for (int k = 0; !arr && arr_keys[k]; k++) {
        const cJSON *a = cJSON_GetObjectItemCaseSensitive(root, arr_keys[k]);
        if (cJSON_IsArray(a))
            arr = a;
    }
    if (!arr) {
        bench_msg(msg, len, "%s: no list of traces (\"traces\")", mpath);
        cJSON_Delete(root);
        return -1;
    }
    /* the spec the set was generated from, for the drives' wheels before the wear (optional) */
    char spath[4200];
    snprintf(spath, sizeof spath, "%s/spec.json", dir);
    char *stext = slurp(spath, NULL, 0);
    cJSON *spec = stext ? cJSON_Parse(stext) : NULL;
    free(stext);
    const cJSON *drives = cJSON_GetObjectItemCaseSensitive(spec, "drives");
    int cap = cJSON_GetArraySize(arr), m = 0;
    bench_item *it = calloc((size_t)(cap > 0 ? cap : 1), sizeof *it);
    if (!it) {
        cJSON_Delete(spec);
        cJSON_Delete(root);
        bench_msg(msg, len, "out of memory");
        return -1;
    }
    static const char *const path_keys[] = {"path", "file", "trace", "audio", NULL};
    static const char *const split_keys[] = {"split", NULL};
    static const char *const status_keys[] = {"status", NULL};
    for (const cJSON *e = arr->child; e; e = e->next) {
        const char *p = str_of(e, path_keys), *sp = str_of(e, split_keys),
                   *st = str_of(e, status_keys);
        const cJSON *files = cJSON_GetObjectItemCaseSensitive(e, "files");
        if (!p && cJSON_IsArray(files) && files->child) /* docs/datasets.md: the main audio first */
            p = str_of(files->child, path_keys);
        if (!p)
            continue;
        if (st && strcmp(st, "ok") != 0 && strcmp(st, "done") != 0)
            continue;
        if (p[0] == '/')
            snprintf(it[m].path, sizeof it[m].path, "%s", p);
        else
            snprintf(it[m].path, sizeof it[m].path, "%s/%s", dir, p);
        snprintf(it[m].split, sizeof it[m].split, "%s", sp ? sp : "");
        static const char *const drive_keys[] = {"drive", NULL}, *const prot_keys[] = {"protection",
                                                                                       NULL};
        const char *dv = str_of(e, drive_keys);
        const cJSON *pa = cJSON_GetObjectItemCaseSensitive(e, "params");
        const char *pr = str_of(pa, prot_keys);
        snprintf(it[m].drive, sizeof it[m].drive, "%s", dv ? dv : "");
        snprintf(it[m].protection, sizeof it[m].protection, "%s", pr ? pr : "");
        it[m].drop_level = num_of(pa, "drop_level", NAN);
        it[m].wear = num_of(pa, "wear", NAN);
        base_wheels_of(drives, dir, it[m].drive, it[m].base_wheels);
        const cJSON *wn = cJSON_GetObjectItemCaseSensitive(e, "wheels_new");
        double wl = num_of(wn, "J_Wl", NAN), wr = num_of(wn, "J_Wr", NAN),
               rw = num_of(wn, "r_w", NAN);
        if (isfinite(wl) && isfinite(wr) && isfinite(rw) && wl > 0 && wr > 0 && rw > 0) {
            it[m].base_wheels[0] = wl;
            it[m].base_wheels[1] = wr;
            it[m].base_wheels[2] = rw;
            it[m].base_wheels[3] = 1.0;
        }
        m++;
    }
    cJSON_Delete(spec);
    cJSON_Delete(root);
    if (m == 0) {
        free(it);
        bench_msg(msg, len, "%s: no finished traces listed", mpath);
        return -1;
    }
    *items = it;
    *n = m;
    return 0;
}

/* A split directory of a dataset (DIR/tune, DIR/test) has no manifest of its own; the dataset's
 * manifest one level up says what each of its traces was made with. Its drive, protection, Level
 * drop, wear and base wheels are taken over for the traces found in dir (their split stays "":
 * the directory is the set), so that the wear is undone there as on the whole dataset. */
static void from_parent_manifest(const char *dir, bench_item *it, int m)
{
    char par[4096], mpath[4200];
    snprintf(par, sizeof par, "%s", dir);
    size_t l = strlen(par);
    while (l > 1 && par[l - 1] == '/')
        par[--l] = 0;
    char *sl = strrchr(par, '/');
    if (!sl || sl == par)
        return;
    *sl = 0;
    const char *leaf = sl + 1;
    snprintf(mpath, sizeof mpath, "%s/manifest.json", par);
    struct stat st;
    bench_item *pit = NULL;
    int pn = 0;
    if (stat(mpath, &st) != 0 || list_manifest(par, mpath, &pit, &pn, NULL, 0) != 0)
        return;
    /* by path, so that each of the m traces is found in log(pn) (a split of a large set) */
    qsort(pit, (size_t)pn, sizeof *pit, item_cmp);
    bench_item key = {0}; /* only its path is compared */
    for (int i = 0; i < m; i++) {
        const char *nm = strrchr(it[i].path, '/');
        snprintf(key.path, sizeof key.path, "%s/%s%s", par, leaf, nm ? nm : "");
        const bench_item *p = bsearch(&key, pit, (size_t)pn, sizeof *pit, item_cmp);
        if (p) {
            snprintf(it[i].drive, sizeof it[i].drive, "%s", p->drive);
            snprintf(it[i].protection, sizeof it[i].protection, "%s", p->protection);
            it[i].drop_level = p->drop_level;
            it[i].wear = p->wear;
            memcpy(it[i].base_wheels, p->base_wheels, sizeof it[i].base_wheels);
        }
    }
    free(pit);
}

int bench_list(const char *dir, bench_item **items, int *n, char *msg, size_t len)
{
    char mpath[4200];
    struct stat st;
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
        bench_msg(msg, len, "%s: not a directory", dir);
        return -1;
    }
    snprintf(mpath, sizeof mpath, "%s/manifest.json", dir);
    if (stat(mpath, &st) == 0)
        return list_manifest(dir, mpath, items, n, msg, len);
    DIR *d = opendir(dir);
    if (!d) {
        bench_msg(msg, len, "%s: %s", dir, strerror(errno));
        return -1;
    }
    int cap = 64, m = 0;
    bench_item *it = malloc(sizeof *it * (size_t)cap);
    struct dirent *e;
    while (it && (e = readdir(d))) {
        const char *nm = e->d_name;
        if (!(has_suffix(nm, ".flac") || has_suffix(nm, ".wav")) || strstr(nm, ".aux") ||
            strstr(nm, ".tmp"))
            continue;
        if (m == cap) {
            bench_item *g = realloc(it, sizeof *it * (size_t)(cap *= 2));
            if (!g) {
                free(it);
                it = NULL;
                break;
            }
            it = g;
        }
        snprintf(it[m].path, sizeof it[m].path, "%s/%s", dir, nm);
        char side[4300];
        if (sidecar_of(it[m].path, side, sizeof side) != 0)
            continue;
        it[m].split[0] = it[m].drive[0] = it[m].protection[0] = 0;
        it[m].drop_level = it[m].wear = NAN;
        it[m].base_wheels[0] = it[m].base_wheels[1] = it[m].base_wheels[2] = NAN;
        it[m].base_wheels[3] = 0.0;
        m++;
    }
    closedir(d);
    if (!it) {
        bench_msg(msg, len, "out of memory");
        return -1;
    }
    if (m == 0) {
        free(it);
        bench_msg(msg, len, "%s: no traces (.flac/.wav with a sidecar .json, or manifest.json)",
                  dir);
        return -1;
    }
    qsort(it, (size_t)m, sizeof *it, item_cmp);
    from_parent_manifest(dir, it, m);
    *items = it;
    *n = m;
    return 0;
}

int bench_trace_load(const char *path, int simulated_controller, bench_trace *bt, char *msg,
                     size_t len)
{
    memset(bt, 0, sizeof *bt);
    int rc = torsio_trace_read(path, &bt->t, msg, len);
    if (rc != 0)
        return -1;
    torsio_trace *t = bt->t;
    bt->fs = t->fs;
    bt->n = t->frames;
    bt->iq = torsio_trace_channel(t, "i1q");
    bt->id = torsio_trace_channel(t, "i1d");
    bt->iq_ref = torsio_trace_channel(t, "i1q_ref");
    bt->env = torsio_trace_channel(t, "torsion_env");
    bt->ifreq = torsio_trace_channel(t, "torsion_freq");
    bt->v = torsio_trace_channel(t, "v");
    bt->f1 = torsio_trace_channel(t, "f1");
    bt->iq_true = torsio_trace_channel(t, "i1q_true");
    bt->ia = torsio_trace_channel(t, "i1a");
    bt->ib = torsio_trace_channel(t, "i1b");
    bt->ic = torsio_trace_channel(t, "i1c");
    bt->iq_mode_env = torsio_trace_channel(t, "i1q_mode_env");
    if (!bt->iq) {
        bench_msg(msg, len, "%s: no i1q channel", path);
        bench_trace_free(bt);
        return -1;
    }
    bt->n_labels = t->n_labels;
    bt->labels = calloc((size_t)(t->n_labels > 0 ? t->n_labels : 1), sizeof *bt->labels);
    if (!bt->labels) {
        bench_msg(msg, len, "out of memory");
        bench_trace_free(bt);
        return -1;
    }
    for (int i = 0; i < t->n_labels; i++) {
        bt->labels[i].kind = t->labels[i].kind;
        bt->labels[i].start = t->labels[i].start_sample;
        bt->labels[i].end = t->labels[i].end_sample;
    }
    /* the sidecar's scenario, drive, protection and truth */
    bt->iq_per_axle = bt->iq_per_axle_pred = bt->iq_per_axle_mech = bt->t_drop = NAN;
    double s_noise = NAN, s_asd = NAN, s_quant = NAN;
    bt->n_lines = -1;
    bt->as_delay = NAN;
    char side[4300];
    char *text = NULL;
    if (sidecar_of(path, side, sizeof side) == 0)
        text = slurp(side, NULL, 0);
    cJSON *root = text ? cJSON_Parse(text) : NULL;
    int had_text = text != NULL;
    char perr[300] = "";
    free(text);
    text = NULL;
    if (root) {
        const cJSON *sc = cJSON_GetObjectItemCaseSensitive(root, "scenario");
        const cJSON *dr = cJSON_GetObjectItemCaseSensitive(root, "drive");
        char *s;
        if (cJSON_IsObject(sc) && (s = cJSON_PrintUnformatted(sc))) {
            char m[256] = "";
            torsio_scenario_default(&bt->sc); /* the parser starts from what *sc holds */
            bt->have_sc = torsio_scenario_from_json(s, &bt->sc, m, sizeof m) == 0;
            if (!bt->have_sc)
                snprintf(perr, sizeof perr, "scenario: %s", m);
            free(s);
        }
        if (cJSON_IsObject(dr) && (s = cJSON_PrintUnformatted(dr))) {
            char m[256] = "";
            torsio_drive_default(&bt->drive);
            bt->have_drive = torsio_drive_from_json(s, &bt->drive, m, sizeof m) == 0;
            if (!bt->have_drive)
                snprintf(perr, sizeof perr, "drive: %s", m);
            free(s);
        }
        const cJSON *as = cJSON_GetObjectItemCaseSensitive(root, "antislip");
        const cJSON *dt = cJSON_GetObjectItemCaseSensitive(as, "detect_times");
        if (cJSON_IsArray(dt))
            for (const cJSON *e = dt->child; e && bt->n_as < TORSIO_SIM_MAX_DETECT; e = e->next)
                if (cJSON_IsNumber(e))
                    bt->as_time[bt->n_as++] = e->valuedouble;
        bt->as_delay = num_of(as, "delay", NAN);
        const cJSON *tr = cJSON_GetObjectItemCaseSensitive(root, "truth");
        bt->iq_per_axle = num_of(tr, "iq_per_axle", NAN);
        bt->iq_per_axle_pred = num_of(tr, "iq_per_axle_pred", NAN);
        bt->iq_per_axle_mech = num_of(tr, "iq_per_axle_mech", NAN);
        bt->t_drop = num_of(tr, "t_drop", NAN);
        /* what the sensor model added, when the simulator records it */
        const cJSON *sn = cJSON_GetObjectItemCaseSensitive(root, "sensors");
        s_noise = num_of(sn, "noise_rms", NAN);
        s_asd = num_of(sn, "noise_asd", NAN);
        s_quant = num_of(sn, "quant_rms", NAN);
        const cJSON *ls = cJSON_GetObjectItemCaseSensitive(sn, "lines");
        if (cJSON_IsArray(ls)) {
            bt->n_lines = 0;
            for (const cJSON *e = ls->child; e && bt->n_lines < 8; e = e->next) {
                bt->line_harm[bt->n_lines] = (int)num_of(e, "harmonic", 0);
                bt->line_amp[bt->n_lines] = num_of(e, "amp", 0);
                bt->n_lines++;
            }
        }
        cJSON_Delete(root);
    }
    /* no silent fallback: the noise, the drive and the protection all come from here */
    if (!bt->have_sc || !bt->have_drive) {
        bench_msg(msg, len, "%s: %s", path,
                  !had_text ? "no readable sidecar (.json) with the simulator's scenario"
                            : "the sidecar's scenario or drive does not parse");
        bench_trace_free(bt);
        return -1;
    }
    bt->det_drive = bt->drive;
    if (simulated_controller)
        torsio_scenario_control_drive(&bt->sc, &bt->det_drive);
    if (!isfinite(bt->iq_per_axle_pred))
        bt->iq_per_axle_pred = 0.043e-3; /* docs/model.md §4, measured with the default FOC */
    if (!isfinite(bt->iq_per_axle))
        bt->iq_per_axle = bt->iq_per_axle_pred;
    /* noise density at the mode: white sensor noise plus the ADC's quantisation noise, both
     * white over [0, fs/2], one-sided N0 = 2 sigma^2 / fs. From the simulator's record of what
     * it added (sidecar "sensors") when present, else from the scenario's sensor settings. */
    if (isfinite(s_asd) && s_asd >= 0) {
        double q2 = isfinite(s_quant) ? s_quant * s_quant : 0.0;
        bt->noise_density = s_asd * s_asd + 2.0 * q2 / bt->fs;
        bt->noise_rms = sqrt((isfinite(s_noise) ? s_noise * s_noise : 0.0) + q2);
        bt->noise_how = "sidecar sensors.noise_asd and quant_rms";
    } else {
        double sig2 = bt->sc.noise_A * bt->sc.noise_A;
        if (bt->sc.adc_bits > 0) {
            double lsb = 2.0 * bt->sc.adc_range / ldexp(1.0, bt->sc.adc_bits);
            sig2 += lsb * lsb / 12.0;
        }
        bt->noise_rms = sqrt(sig2);
        bt->noise_density = 2.0 * sig2 / bt->fs;
        bt->noise_how = bt->have_sc ? "sidecar scenario: sensors.noise_A and the ADC's LSB^2/12"
                                    : "default scenario (no sidecar scenario)";
    }
    if (bt->n_lines < 0) { /* no record: the scenario's inverter lines at k 6 f1 */
        bt->n_lines = 0;
        for (int k = 0; k < bt->sc.n_lines && k < 8; k++) {
            bt->line_harm[bt->n_lines] = 6 * (k + 1);
            bt->line_amp[bt->n_lines++] = bt->sc.line_A[k];
        }
    }
    return 0;
}

void bench_trace_unwear(bench_trace *bt, double w, const double *base_wheels)
{
    if (!isfinite(w) || w <= 0)
        return;
    torsio_drive worn;
    torsio_drive_default_worn(&worn);
    torsio_drive *d = &bt->det_drive;
    if (base_wheels && base_wheels[3] == 1.0 && isfinite(base_wheels[0]) &&
        isfinite(base_wheels[1]) && isfinite(base_wheels[2])) {
        d->J_Wl = base_wheels[0];
        d->J_Wr = base_wheels[1];
        d->r_w = base_wheels[2];
        return;
    }
    /* 1 - w under 1e-3 would multiply the sidecar's rounding a thousandfold, and at w = 1 the
     * wheels are the embedded worn ones whatever the base was: the base is taken from the set
     * (a worn base drive stays worn; the embedded new wheels were handed to every drive until
     * round 16), else the simulated wheels are kept */
    if (w > 0.999) {
        if (base_wheels && isfinite(base_wheels[0]) && isfinite(base_wheels[1]) &&
            isfinite(base_wheels[2])) {
            d->J_Wl = base_wheels[0];
            d->J_Wr = base_wheels[1];
            d->r_w = base_wheels[2];
        }
        return;
    }
    /* J = J0 + w (J_worn - J0)  =>  J0 = (J - w J_worn) / (1 - w) */
    d->J_Wl = (bt->drive.J_Wl - w * worn.J_Wl) / (1 - w);
    d->J_Wr = (bt->drive.J_Wr - w * worn.J_Wr) / (1 - w);
    d->r_w = (bt->drive.r_w - w * worn.r_w) / (1 - w);
}

void bench_trace_free(bench_trace *bt)
{
    if (!bt)
        return;
    torsio_trace_free(bt->t);
    free(bt->labels);
    memset(bt, 0, sizeof *bt);
}

static int dcmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double bench_pct(const double *v, int n, double p)
{
    if (n <= 0)
        return NAN;
    double *s = malloc(sizeof(double) * (size_t)n);
    if (!s)
        return NAN;
    memcpy(s, v, sizeof(double) * (size_t)n);
    qsort(s, (size_t)n, sizeof(double), dcmp);
    double pos = p / 100.0 * (n - 1);
    int i = (int)floor(pos);
    double r = i + 1 < n ? s[i] + (pos - i) * (s[i + 1] - s[i]) : s[n - 1];
    free(s);
    return r;
}
