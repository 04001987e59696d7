/* Dataset specs (docs/datasets.md): parsing with cJSON, strict checking of every key, and the
 * deterministic expansion into items. An item's values come from the grid cell its index falls
 * in and from SplitMix64 draws seeded by its scenario seed (Steele, Lea & Flood, "Fast splittable
 * pseudorandom number generators", OOPSLA 2014; constants of Vigna's splitmix64.c), so an item is
 * a pure function of the spec text and its index. Every item's scenario and drive are built and
 * validated at load, so a bad spec is rejected before anything is simulated. */
#define _POSIX_C_SOURCE 200809L
#include "ds_internal.h"

#include <cjson/cJSON.h>
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GOLDEN    0x9E3779B97F4A7C15ULL
#define DRAW_SALT 0xD1B54A32D192ED03ULL /* separates the draw stream from the seed stream */

uint64_t torsio_ds_splitmix64(uint64_t seed, uint64_t i)
{
    uint64_t z = seed + i * GOLDEN;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

uint64_t torsio_ds_item_seed(uint64_t split_seed, uint64_t j)
{
    return torsio_ds_splitmix64(split_seed, j + 1) >> 11;
}

/* A uniform double in [0, 1) from a SplitMix64 stream. */
typedef struct rng {
    uint64_t seed, n;
} rng;
static double rng_u(rng *r)
{
    return (double)(torsio_ds_splitmix64(r->seed, ++r->n) >> 11) * 0x1.0p-53;
}

void ds_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

const char *torsio_ds_strerror(int err)
{
    switch (err) {
    case TORSIO_DS_OK: return "success";
    case TORSIO_DS_ERR_IO: return "a file cannot be read or written";
    case TORSIO_DS_ERR_SPEC: return "invalid dataset spec";
    case TORSIO_DS_ERR_ARG: return "invalid argument";
    case TORSIO_DS_ERR_NOMEM: return "out of memory";
    case TORSIO_DS_ERR_MANIFEST: return "invalid or foreign manifest";
    case TORSIO_DS_ERR_FAILED: return "some scenarios failed";
    case TORSIO_DS_ERR_VERIFY: return "verification failed";
    case TORSIO_DS_ERR_MERGE: return "shards do not join";
    default: return "unknown error";
    }
}

/* ---- spec structures -------------------------------------------------------------------- */

typedef enum vkind { V_FIXED, V_GRID, V_UNIFORM, V_LOGUNIFORM, V_CHOICE } vkind;

typedef struct vary {
    char key[96];
    vkind kind;
    cJSON *values; /* V_FIXED: the value; V_GRID, V_CHOICE: an array (owned copies) */
    double lo, hi; /* V_UNIFORM, V_LOGUNIFORM */
    int n;         /* number of grid or choice values */
} vary;

typedef struct drive_ent {
    char name[64];
    torsio_drive d;
} drive_ent;

typedef struct split {
    char name[32];
    uint64_t seed;
    int n_drives;
    int *drive; /* indices into drives */
    int64_t count, first, n_items;
} split;

struct torsio_ds_spec {
    char *text;
    size_t len;
    char sha[65];
    char name[64];
    cJSON *base;
    vary *vary;
    int n_vary;
    drive_ent *drives;
    int n_drives;
    split *splits;
    int n_splits;
    int64_t n_cells; /* product of grid sizes */
    int64_t n_items;
    torsio_ds_item *items;
};

/* Keys handled by the spec itself (the rest are dotted scenario keys). */
static const char *const special_keys[] = {
    "start_level",   "drop_time", "drop_level", "drop_length", "drop_basis", "asymmetry", "demand",
    "trailing_mass", "wear",      "protection", "controller",  "length",     "offset",    NULL};

static int in_list(const char *s, const char *const *list)
{
    for (int k = 0; list[k]; k++)
        if (strcmp(s, list[k]) == 0)
            return 1;
    return 0;
}

static int unknown_keys(const cJSON *o, const char *where, const char *const *known, char *msg,
                        size_t len)
{
    for (const cJSON *it = o->child; it; it = it->next)
        if (!in_list(it->string, known)) {
            ds_msg(msg, len, "%s%s%s: unknown key", where, *where ? "." : "", it->string);
            return -1;
        }
    return 0;
}

static int whole(const cJSON *it, double lo, double hi, double *out)
{
    if (!cJSON_IsNumber(it) || !isfinite(it->valuedouble) ||
        it->valuedouble != floor(it->valuedouble) || it->valuedouble < lo || it->valuedouble > hi)
        return -1;
    *out = it->valuedouble;
    return 0;
}

static int name_ok(const char *s, size_t max)
{
    size_t n = strlen(s);
    if (n == 0 || n >= max)
        return 0;
    for (size_t k = 0; k < n; k++)
        if (!isalnum((unsigned char)s[k]) && s[k] != '_' && s[k] != '-')
            return 0;
    return 1;
}

/* ---- drives ----------------------------------------------------------------------------- */

/* The number at a dotted path of a JSON object, or NULL. */
static cJSON *dotted(cJSON *root, const char *path)
{
    char buf[128];
    snprintf(buf, sizeof buf, "%s", path);
    cJSON *o = root;
    char *save = NULL;
    for (char *tok = strtok_r(buf, ".", &save); tok; tok = strtok_r(NULL, ".", &save)) {
        if (!cJSON_IsObject(o))
            return NULL;
        o = cJSON_GetObjectItemCaseSensitive(o, tok);
        if (!o)
            return NULL;
    }
    return o;
}

static int read_text(const char *path, char **text, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    while (buf) {
        size_t got = fread(buf + n, 1, cap - n - 1, f);
        n += got;
        if (n + 1 < cap)
            break;
        char *nb = realloc(buf, cap * 2);
        if (!nb) {
            free(buf);
            buf = NULL;
            break;
        }
        buf = nb;
        cap *= 2;
    }
    int bad = ferror(f);
    fclose(f);
    if (!buf || bad) {
        free(buf);
        errno = bad ? EIO : ENOMEM;
        return -1;
    }
    buf[n] = '\0';
    *text = buf;
    if (len)
        *len = n;
    return 0;
}

int ds_read_text(const char *path, char **text, size_t *len) { return read_text(path, text, len); }

/* Multiply the drive parameters named in perturb by factors drawn from r. */
static int perturb_drive(torsio_drive *d, const cJSON *perturb, const char *where, rng *r,
                         char *msg, size_t len)
{
    char *txt = torsio_drive_to_json(d);
    cJSON *j = txt ? cJSON_Parse(txt) : NULL;
    free(txt);
    if (!j) {
        ds_msg(msg, len, "%s: out of memory", where);
        return TORSIO_DS_ERR_NOMEM;
    }
    int rc = 0;
    for (const cJSON *p = perturb->child; p && !rc; p = p->next) {
        cJSON *v = dotted(j, p->string);
        if (!v || !cJSON_IsNumber(v)) {
            ds_msg(msg, len,
                   "%s.perturb.%s: not a numeric drive parameter (see torsio modes "
                   "--print-drive)",
                   where, p->string);
            rc = TORSIO_DS_ERR_SPEC;
            break;
        }
        const cJSON *a = cJSON_IsArray(p) && cJSON_GetArraySize(p) == 2 ? p->child : NULL;
        if (!a || !cJSON_IsNumber(a) || !cJSON_IsNumber(a->next) || !isfinite(a->valuedouble) ||
            !isfinite(a->next->valuedouble) || a->valuedouble <= 0.0 ||
            a->next->valuedouble < a->valuedouble) {
            ds_msg(msg, len, "%s.perturb.%s: expected [lo, hi] factors with 0 < lo <= hi", where,
                   p->string);
            rc = TORSIO_DS_ERR_SPEC;
            break;
        }
        double f = a->valuedouble + rng_u(r) * (a->next->valuedouble - a->valuedouble);
        cJSON_SetNumberValue(v, v->valuedouble * f);
    }
    if (!rc) {
        char *t2 = cJSON_PrintUnformatted(j);
        char m2[256] = "";
        torsio_drive nd;
        if (!t2 || torsio_drive_from_json(t2, &nd, m2, sizeof m2) != 0) {
            ds_msg(msg, len, "%s: perturbed drive does not validate: %s", where, m2);
            rc = TORSIO_DS_ERR_SPEC;
        } else
            *d = nd;
        free(t2);
    }
    cJSON_Delete(j);
    return rc;
}

static int parse_drives(torsio_ds_spec *s, const cJSON *o, const char *base_dir, char *msg,
                        size_t len)
{
    torsio_drive dflt;
    if (!o) { /* one drive: the embedded default */
        s->drives = calloc(1, sizeof *s->drives);
        if (!s->drives)
            return TORSIO_DS_ERR_NOMEM;
        snprintf(s->drives[0].name, sizeof s->drives[0].name, "default");
        torsio_drive_default(&s->drives[0].d);
        s->n_drives = 1;
        return 0;
    }
    if (!cJSON_IsObject(o) || !o->child) {
        ds_msg(msg, len, "drives: expected a non-empty object of named drives");
        return TORSIO_DS_ERR_SPEC;
    }
    int cap = 0;
    for (const cJSON *e = o->child; e; e = e->next) {
        char where[128];
        snprintf(where, sizeof where, "drives.%s", e->string);
        static const char *const keys[] = {"builtin", "file", "perturb", "seed", "copies", NULL};
        if (!name_ok(e->string, 48)) {
            ds_msg(msg, len, "%s: a drive name is 1-47 letters, digits, '_' or '-'", where);
            return TORSIO_DS_ERR_SPEC;
        }
        if (!cJSON_IsObject(e)) {
            ds_msg(msg, len, "%s: expected an object", where);
            return TORSIO_DS_ERR_SPEC;
        }
        if (unknown_keys(e, where, keys, msg, len))
            return TORSIO_DS_ERR_SPEC;
        const cJSON *b = cJSON_GetObjectItemCaseSensitive(e, "builtin");
        const cJSON *f = cJSON_GetObjectItemCaseSensitive(e, "file");
        const cJSON *p = cJSON_GetObjectItemCaseSensitive(e, "perturb");
        const cJSON *sd = cJSON_GetObjectItemCaseSensitive(e, "seed");
        const cJSON *cp = cJSON_GetObjectItemCaseSensitive(e, "copies");
        if ((b != NULL) == (f != NULL)) {
            ds_msg(msg, len, "%s: give exactly one of \"builtin\" and \"file\"", where);
            return TORSIO_DS_ERR_SPEC;
        }
        torsio_drive d;
        if (b) {
            if (!cJSON_IsString(b) || torsio_drive_builtin(b->valuestring, &d) != 0) {
                ds_msg(msg, len, "%s.builtin: expected \"default\" or \"worn\"", where);
                return TORSIO_DS_ERR_SPEC;
            }
        } else {
            if (!cJSON_IsString(f) || !f->valuestring[0]) {
                ds_msg(msg, len, "%s.file: expected a file name", where);
                return TORSIO_DS_ERR_SPEC;
            }
            char path[4096], m2[300] = "";
            if (f->valuestring[0] == '/' || !base_dir)
                snprintf(path, sizeof path, "%s", f->valuestring);
            else
                snprintf(path, sizeof path, "%.2000s/%.2000s", base_dir, f->valuestring);
            if (torsio_drive_load(path, &d, m2, sizeof m2) != 0) {
                ds_msg(msg, len, "%s.file: %s: %s", where, path, m2);
                return TORSIO_DS_ERR_SPEC;
            }
        }
        char m3[300] = "";
        if (torsio_drive_validate(&d, m3, sizeof m3) != 0) {
            ds_msg(msg, len, "%s: the drive does not validate: %s", where, m3);
            return TORSIO_DS_ERR_SPEC;
        }
        double seed = 0.0, copies = 1.0;
        if (sd && whole(sd, 0, 9007199254740992.0, &seed)) {
            ds_msg(msg, len, "%s.seed: expected an integer in [0, 2^53]", where);
            return TORSIO_DS_ERR_SPEC;
        }
        if (cp && whole(cp, 1, 10000, &copies)) {
            ds_msg(msg, len, "%s.copies: expected a whole number in [1, 10000]", where);
            return TORSIO_DS_ERR_SPEC;
        }
        if (p && !cJSON_IsObject(p)) {
            ds_msg(msg, len, "%s.perturb: expected an object of [lo, hi] factors", where);
            return TORSIO_DS_ERR_SPEC;
        }
        if (cp && !p) {
            ds_msg(msg, len, "%s.copies: copies need \"perturb\" (else they are one drive)", where);
            return TORSIO_DS_ERR_SPEC;
        }
        int nc = (int)copies;
        if (s->n_drives + nc > cap) {
            cap = (s->n_drives + nc) * 2;
            drive_ent *nd = realloc(s->drives, (size_t)cap * sizeof *nd);
            if (!nd)
                return TORSIO_DS_ERR_NOMEM;
            s->drives = nd;
        }
        for (int k = 0; k < nc; k++) {
            drive_ent *de = &s->drives[s->n_drives];
            de->d = d;
            if (cp)
                snprintf(de->name, sizeof de->name, "%s.%d", e->string, k + 1);
            else
                snprintf(de->name, sizeof de->name, "%s", e->string);
            if (p) {
                rng r = {torsio_ds_splitmix64((uint64_t)seed, (uint64_t)k + 1), 0};
                int rc = perturb_drive(&de->d, p, where, &r, msg, len);
                if (rc)
                    return rc;
            }
            snprintf(de->d.name, sizeof de->d.name, "%s", de->name);
            s->n_drives++;
        }
    }
    (void)dflt;
    return 0;
}

/* Index of a spec drive entry name (a copies entry "NAME" stands for NAME.1 ... NAME.N): fills
 * idx with the matching drives and returns their number. */
static int find_drives(const torsio_ds_spec *s, const char *name, int *idx, int cap)
{
    int n = 0;
    size_t l = strlen(name);
    for (int k = 0; k < s->n_drives; k++) {
        const char *dn = s->drives[k].name;
        int match = strcmp(dn, name) == 0 || (strncmp(dn, name, l) == 0 && dn[l] == '.' &&
                                              isdigit((unsigned char)dn[l + 1]));
        if (match && n < cap)
            idx[n++] = k;
    }
    return n;
}

/* ---- vary ------------------------------------------------------------------------------- */

/* Every value a word-valued key can take is checked at load, drawn or not. */
static int check_words(const vary *v, char *msg, size_t len)
{
    static const char *const prot[] = {"slow", "fast", "none", NULL};
    static const char *const ctl[] = {"drive", "ideal", "observer", "observer_noff", NULL};
    static const char *const bases[] = {"time", "distance", NULL};
    const char *const *allowed = strcmp(v->key, "protection") == 0   ? prot
                                 : strcmp(v->key, "controller") == 0 ? ctl
                                 : strcmp(v->key, "drop_basis") == 0 ? bases
                                                                     : NULL;
    if (!allowed)
        return 0;
    const cJSON *one = v->kind == V_FIXED ? v->values : NULL;
    const cJSON *it = one ? one : v->values ? v->values->child : NULL;
    for (; it; it = one ? NULL : it->next) {
        if (cJSON_IsString(it) && in_list(it->valuestring, allowed))
            continue;
        char list[200] = "";
        for (int k = 0; allowed[k]; k++)
            snprintf(list + strlen(list), sizeof list - strlen(list), "%s\"%s\"", k ? ", " : "",
                     allowed[k]);
        ds_msg(msg, len, "vary.%s: expected one of %s", v->key, list);
        return -1;
    }
    if (v->kind == V_UNIFORM || v->kind == V_LOGUNIFORM) {
        ds_msg(msg, len, "vary.%s: takes words, not a number range", v->key);
        return -1;
    }
    return 0;
}

static int set_dotted(cJSON *root, const char *path, cJSON *val);

/* 0 if the scenario parser accepts j (each key's type and range), else -1 with its message. */
static int scenario_json_ok(const cJSON *j, char *m2, size_t len)
{
    char *text = cJSON_PrintUnformatted(j);
    torsio_scenario sc;
    torsio_scenario_default(&sc);
    if (!text)
        snprintf(m2, len, "out of memory");
    int rc = text && torsio_scenario_from_json(text, &sc, m2, len) == 0 ? 0 : -1;
    free(text);
    return rc;
}

/* Every value a dotted scenario key can take (each grid or choice value, a range's ends) is
 * checked by the scenario parser at load, drawn or not, with the base around it. */
static int check_scenario_values(const torsio_ds_spec *s, const vary *v, char *msg, size_t len)
{
    if (in_list(v->key, special_keys))
        return 0;
    int n = v->kind == V_FIXED ? 1 : v->kind == V_GRID || v->kind == V_CHOICE ? v->n : 2;
    for (int k = 0; k < n; k++) {
        cJSON *val = v->kind == V_FIXED ? cJSON_Duplicate(v->values, 1)
                     : v->kind == V_GRID || v->kind == V_CHOICE
                         ? cJSON_Duplicate(cJSON_GetArrayItem(v->values, k), 1)
                         : cJSON_CreateNumber(k ? v->hi : v->lo);
        cJSON *j = cJSON_Duplicate(s->base, 1);
        if (!val || !j) {
            cJSON_Delete(val);
            cJSON_Delete(j);
            ds_msg(msg, len, "out of memory");
            return -1;
        }
        char m2[300] = "";
        int bad = set_dotted(j, v->key, val) != 0;
        if (bad)
            snprintf(m2, sizeof m2, "not a scenario key (see torsio sim --print-scenario)");
        else
            bad = scenario_json_ok(j, m2, sizeof m2) != 0;
        cJSON_Delete(j);
        if (bad) {
            if (n == 1)
                ds_msg(msg, len, "vary.%s: %s", v->key, m2);
            else
                ds_msg(msg, len, "vary.%s: %s %d: %s", v->key,
                       v->kind == V_UNIFORM || v->kind == V_LOGUNIFORM ? "bound" : "value", k, m2);
            return -1;
        }
    }
    return 0;
}

static int parse_vary(torsio_ds_spec *s, const cJSON *o, char *msg, size_t len)
{
    if (!o)
        return 0;
    if (!cJSON_IsObject(o)) {
        ds_msg(msg, len, "vary: expected an object");
        return TORSIO_DS_ERR_SPEC;
    }
    int n = cJSON_GetArraySize(o);
    s->vary = calloc((size_t)(n > 0 ? n : 1), sizeof *s->vary);
    if (!s->vary)
        return TORSIO_DS_ERR_NOMEM;
    s->n_cells = 1;
    for (const cJSON *e = o->child; e; e = e->next) {
        vary *v = &s->vary[s->n_vary];
        if (strlen(e->string) >= sizeof v->key || !e->string[0]) {
            ds_msg(msg, len, "vary: key '%.40s' too long or empty", e->string);
            return TORSIO_DS_ERR_SPEC;
        }
        for (int k = 0; k < s->n_vary; k++)
            if (strcmp(s->vary[k].key, e->string) == 0) {
                ds_msg(msg, len, "vary.%s: given twice", e->string);
                return TORSIO_DS_ERR_SPEC;
            }
        snprintf(v->key, sizeof v->key, "%s", e->string);
        s->n_vary++;
        if (strcmp(e->string, "seed") == 0) {
            ds_msg(msg, len, "vary.seed: scenario seeds are derived from the split seeds");
            return TORSIO_DS_ERR_SPEC;
        }
        if (!cJSON_IsObject(e)) {
            v->kind = V_FIXED;
            v->values = cJSON_Duplicate(e, 1);
            if (!v->values)
                return TORSIO_DS_ERR_NOMEM;
            if (check_words(v, msg, len) != 0 || check_scenario_values(s, v, msg, len) != 0)
                return TORSIO_DS_ERR_SPEC;
            continue;
        }
        const cJSON *d = e->child;
        if (!d || d->next) {
            ds_msg(msg, len, "vary.%s: expected one of grid, linspace, uniform, loguniform, choice",
                   e->string);
            return TORSIO_DS_ERR_SPEC;
        }
        const char *dk = d->string;
        if (strcmp(dk, "grid") == 0 || strcmp(dk, "choice") == 0) {
            v->kind = dk[0] == 'g' ? V_GRID : V_CHOICE;
            if (!cJSON_IsArray(d) || cJSON_GetArraySize(d) == 0) {
                ds_msg(msg, len, "vary.%s.%s: expected a non-empty array (empty range)", e->string,
                       dk);
                return TORSIO_DS_ERR_SPEC;
            }
            v->values = cJSON_Duplicate(d, 1);
            if (!v->values)
                return TORSIO_DS_ERR_NOMEM;
            v->n = cJSON_GetArraySize(d);
        } else if (strcmp(dk, "linspace") == 0) {
            const cJSON *a = cJSON_IsArray(d) && cJSON_GetArraySize(d) == 3 ? d->child : NULL;
            double nn = 0;
            if (!a || !cJSON_IsNumber(a) || !cJSON_IsNumber(a->next) || !isfinite(a->valuedouble) ||
                !isfinite(a->next->valuedouble) || whole(a->next->next, 1, 1e6, &nn) ||
                a->next->valuedouble < a->valuedouble) {
                ds_msg(msg, len,
                       "vary.%s.linspace: expected [lo, hi, n] with lo <= hi and n >= 1 (empty "
                       "range)",
                       e->string);
                return TORSIO_DS_ERR_SPEC;
            }
            v->kind = V_GRID;
            v->n = (int)nn;
            v->values = cJSON_CreateArray();
            if (!v->values)
                return TORSIO_DS_ERR_NOMEM;
            for (int k = 0; k < v->n; k++) {
                double x = v->n == 1 ? a->valuedouble
                                     : a->valuedouble +
                                           (a->next->valuedouble - a->valuedouble) * k / (v->n - 1);
                cJSON_AddItemToArray(v->values, cJSON_CreateNumber(x));
            }
        } else if (strcmp(dk, "uniform") == 0 || strcmp(dk, "loguniform") == 0) {
            v->kind = dk[0] == 'u' ? V_UNIFORM : V_LOGUNIFORM;
            const cJSON *a = cJSON_IsArray(d) && cJSON_GetArraySize(d) == 2 ? d->child : NULL;
            if (!a || !cJSON_IsNumber(a) || !cJSON_IsNumber(a->next) || !isfinite(a->valuedouble) ||
                !isfinite(a->next->valuedouble) || a->next->valuedouble < a->valuedouble ||
                (v->kind == V_LOGUNIFORM && a->valuedouble <= 0.0)) {
                ds_msg(msg, len, "vary.%s.%s: expected [lo, hi] with %slo <= hi (empty range)",
                       e->string, dk, v->kind == V_LOGUNIFORM ? "0 < " : "");
                return TORSIO_DS_ERR_SPEC;
            }
            v->lo = a->valuedouble;
            v->hi = a->next->valuedouble;
        } else {
            ds_msg(msg, len,
                   "vary.%s.%s: unknown distribution (grid, linspace, uniform, "
                   "loguniform, choice)",
                   e->string, dk);
            return TORSIO_DS_ERR_SPEC;
        }
        if (check_words(v, msg, len) != 0 || check_scenario_values(s, v, msg, len) != 0)
            return TORSIO_DS_ERR_SPEC;
        if (v->kind == V_GRID) {
            if (s->n_cells > 100000000 / v->n) {
                ds_msg(msg, len, "vary.%s: the grid has more than 1e8 cells", e->string);
                return TORSIO_DS_ERR_SPEC;
            }
            s->n_cells *= v->n;
        }
    }
    return 0;
}

/* The vary values of item index as a JSON object (caller deletes). */
static cJSON *item_values(const torsio_ds_spec *s, const split *sp, int64_t j, uint64_t seed)
{
    int64_t per_drive = s->n_cells * sp->count;
    int64_t rem = j % per_drive;
    int64_t cell = rem / sp->count;
    rng r = {seed ^ DRAW_SALT, 0};
    cJSON *o = cJSON_CreateObject();
    if (!o)
        return NULL;
    /* grid coordinates: the first grid key varies slowest */
    int64_t stride = s->n_cells;
    for (int k = 0; k < s->n_vary; k++) {
        const vary *v = &s->vary[k];
        cJSON *val = NULL;
        switch (v->kind) {
        case V_FIXED: val = cJSON_Duplicate(v->values, 1); break;
        case V_GRID: {
            stride /= v->n;
            int at = (int)((cell / stride) % v->n);
            val = cJSON_Duplicate(cJSON_GetArrayItem(v->values, at), 1);
            break;
        }
        case V_CHOICE: {
            int at = (int)(rng_u(&r) * v->n);
            if (at >= v->n)
                at = v->n - 1;
            val = cJSON_Duplicate(cJSON_GetArrayItem(v->values, at), 1);
            break;
        }
        case V_UNIFORM: val = cJSON_CreateNumber(v->lo + rng_u(&r) * (v->hi - v->lo)); break;
        case V_LOGUNIFORM:
            val = cJSON_CreateNumber(exp(log(v->lo) + rng_u(&r) * (log(v->hi) - log(v->lo))));
            break;
        }
        if (!val) {
            cJSON_Delete(o);
            return NULL;
        }
        cJSON_AddItemToObject(o, v->key, val);
    }
    return o;
}

/* ---- building an item ------------------------------------------------------------------- */

static int num_of(const cJSON *p, const char *key, double lo, double hi, double *out, char *msg,
                  size_t len)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(p, key);
    if (!it)
        return 1;
    if (!cJSON_IsNumber(it) || !isfinite(it->valuedouble) || it->valuedouble < lo ||
        it->valuedouble > hi) {
        ds_msg(msg, len, "vary.%s: expected a number in [%g, %g]", key, lo, hi);
        return -1;
    }
    *out = it->valuedouble;
    return 0;
}

static int str_of(const cJSON *p, const char *key, const char *const *allowed, int *out, char *msg,
                  size_t len)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(p, key);
    if (!it)
        return 1;
    if (cJSON_IsString(it))
        for (int k = 0; allowed[k]; k++)
            if (strcmp(it->valuestring, allowed[k]) == 0) {
                *out = k;
                return 0;
            }
    char list[256] = "";
    for (int k = 0; allowed[k]; k++)
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s\"%s\"", k ? ", " : "",
                 allowed[k]);
    ds_msg(msg, len, "vary.%s: expected one of %s", key, list);
    return -1;
}

/* Set a value at a dotted path of a scenario object, creating intermediate objects. */
static int set_dotted(cJSON *root, const char *path, cJSON *val)
{
    char buf[128];
    snprintf(buf, sizeof buf, "%s", path);
    cJSON *o = root;
    char *save = NULL, *tok = strtok_r(buf, ".", &save);
    while (tok) {
        char *next = strtok_r(NULL, ".", &save);
        if (!next) {
            if (cJSON_GetObjectItemCaseSensitive(o, tok))
                cJSON_ReplaceItemInObjectCaseSensitive(o, tok, val);
            else
                cJSON_AddItemToObject(o, tok, val);
            return 0;
        }
        cJSON *c = cJSON_GetObjectItemCaseSensitive(o, tok);
        if (!c) {
            c = cJSON_AddObjectToObject(o, tok);
            if (!c)
                break;
        } else if (!cJSON_IsObject(c))
            break;
        o = c;
        tok = next;
    }
    cJSON_Delete(val);
    return -1;
}

static cJSON *schedule(double t0, double l0, double td, double ld, double tl)
{
    cJSON *a = cJSON_CreateArray();
    double pts[3][2] = {{t0, l0}, {td, ld}, {td + tl, l0}};
    int n = isnan(td) ? 1 : (isfinite(tl) ? 3 : 2);
    for (int k = 0; k < n && a; k++) {
        cJSON *p = cJSON_CreateDoubleArray(pts[k], 2);
        if (!p) {
            cJSON_Delete(a);
            return NULL;
        }
        cJSON_AddItemToArray(a, p);
    }
    return a;
}

static int build(const torsio_ds_spec *s, const torsio_ds_item *it, int drive_idx,
                 torsio_scenario *sc, torsio_drive *d, char *msg, size_t len)
{
    char m2[400] = "";
    int rc = TORSIO_DS_ERR_SPEC;
    cJSON *p = cJSON_Parse(it->params);
    cJSON *j = cJSON_Duplicate(s->base, 1);
    char *text = NULL;
    if (!p || !j) {
        rc = TORSIO_DS_ERR_NOMEM;
        goto cleanup;
    }
    *d = s->drives[drive_idx].d;
    /* drive modifications */
    double x = 0.0;
    int r;
    if ((r = num_of(p, "trailing_mass", 0.0, 1e8, &x, m2, sizeof m2)) < 0)
        goto fail;
    if (r == 0)
        d->m_coaches = x;
    if ((r = num_of(p, "wear", 0.0, 1.0, &x, m2, sizeof m2)) < 0)
        goto fail;
    /* Wheel wear by the one rule the detector's band is planned with (torsio_drive_at_wear,
     * docs/model.md §8): the wheels worn the fraction x of the way to the drive's wear limit.
     * Moving every drive's wheels toward the embedded worn drive's absolute 95 kg m^2 and
     * 0.585 m, as before, made a heavy drive's worn wheels lighter than its limit (a mode
     * above the band the detector plans for it) and a light drive's wheels heavier. */
    if (r == 0)
        torsio_drive_at_wear(d, x, d);
    if (torsio_drive_validate(d, m2, sizeof m2) != 0)
        goto fail;
    /* dotted scenario keys */
    for (const cJSON *e = p->child; e; e = e->next) {
        if (in_list(e->string, special_keys))
            continue;
        cJSON *dup = cJSON_Duplicate(e, 1);
        if (!dup || set_dotted(j, e->string, dup) != 0) {
            snprintf(m2, sizeof m2, "vary.%s: not a scenario key (see torsio sim --print-scenario)",
                     e->string);
            goto fail;
        }
    }
    /* adhesion schedule */
    int have_drop = 0;
    static const char *const drop_keys[] = {"start_level", "drop_time", "drop_level", "drop_length",
                                            "drop_basis",  "asymmetry", NULL};
    for (int k = 0; drop_keys[k]; k++)
        if (cJSON_GetObjectItemCaseSensitive(p, drop_keys[k]))
            have_drop = 1;
    if (have_drop) {
        double l0 = 1.0, td = NAN, ld = NAN, tl = INFINITY, asym = 0.0;
        static const char *const bases[] = {"time", "distance", NULL};
        int basis = 0;
        if (num_of(p, "start_level", 0.0, 1.0, &l0, m2, sizeof m2) < 0 ||
            num_of(p, "drop_time", 0.0, 1e7, &td, m2, sizeof m2) < 0 ||
            num_of(p, "drop_level", 0.0, 1.0, &ld, m2, sizeof m2) < 0 ||
            num_of(p, "asymmetry", -1.0, 1.0, &asym, m2, sizeof m2) < 0 ||
            str_of(p, "drop_basis", bases, &basis, m2, sizeof m2) < 0)
            goto fail;
        const cJSON *dl = cJSON_GetObjectItemCaseSensitive(p, "drop_length");
        if (dl && !(cJSON_IsString(dl) && strcmp(dl->valuestring, "inf") == 0) &&
            num_of(p, "drop_length", 0.0, 1e7, &tl, m2, sizeof m2) < 0)
            goto fail;
        if (isnan(ld) != isnan(td)) {
            snprintf(m2, sizeof m2, "vary.%s: needs vary.%s",
                     isnan(ld) ? "drop_time" : "drop_level",
                     isnan(ld) ? "drop_level" : "drop_time");
            goto fail;
        }
        if (isnan(td) && (cJSON_GetObjectItemCaseSensitive(p, "drop_length") ||
                          cJSON_GetObjectItemCaseSensitive(p, "asymmetry"))) {
            snprintf(m2, sizeof m2, "vary.%s: needs vary.drop_time and vary.drop_level",
                     cJSON_GetObjectItemCaseSensitive(p, "asymmetry") ? "asymmetry"
                                                                      : "drop_length");
            goto fail;
        }
        if (!isnan(td) && td <= 0.0) {
            snprintf(m2, sizeof m2, "vary.drop_time: must be > 0");
            goto fail;
        }
        double lr = isnan(ld) ? ld : fmin(1.0, fmax(0.0, ld + asym));
        cJSON *adh = cJSON_GetObjectItemCaseSensitive(j, "adhesion");
        if (!adh)
            adh = cJSON_AddObjectToObject(j, "adhesion");
        cJSON *left = schedule(0.0, l0, td, ld, tl), *right = schedule(0.0, l0, td, lr, tl);
        if (!adh || !left || !right || set_dotted(j, "adhesion.left", left) ||
            set_dotted(j, "adhesion.right", right) ||
            set_dotted(j, "adhesion.basis", cJSON_CreateString(bases[basis]))) {
            if (!adh) {
                cJSON_Delete(left);
                cJSON_Delete(right);
            }
            rc = TORSIO_DS_ERR_NOMEM;
            goto cleanup;
        }
    }
    /* demand, protection, controller */
    if ((r = num_of(p, "demand", 1e-6, 1.0, &x, m2, sizeof m2)) < 0)
        goto fail;
    if (r == 0)
        set_dotted(j, "demand", cJSON_CreateNumber(x * d->M_max));
    static const char *const prot[] = {"slow", "fast", "none", NULL};
    int pr = 0;
    if ((r = str_of(p, "protection", prot, &pr, m2, sizeof m2)) < 0)
        goto fail;
    if (r == 0) {
        set_dotted(j, "antislip.enabled", cJSON_CreateBool(pr != 2));
        if (pr != 2)
            set_dotted(j, "antislip.preset", cJSON_CreateString(prot[pr]));
    }
    static const char *const ctl[] = {"drive", "ideal", "observer", "observer_noff", NULL};
    int cr = 0;
    if ((r = str_of(p, "controller", ctl, &cr, m2, sizeof m2)) < 0)
        goto fail;
    if (r == 0) {
        if (cr == 0)
            set_dotted(j, "motor.ideal_orient", cJSON_CreateString("drive"));
        else
            set_dotted(j, "motor.ideal_orient", cJSON_CreateBool(cr == 1));
        set_dotted(j, "motor.speed_ff",
                   cr == 3 ? cJSON_CreateFalse() : cJSON_CreateString("drive"));
    }
    /* recording window */
    double length = NAN, offset = 0.0;
    if (num_of(p, "length", 1e-3, 36000.0, &length, m2, sizeof m2) < 0 ||
        num_of(p, "offset", 0.0, 36000.0, &offset, m2, sizeof m2) < 0)
        goto fail;
    if (isnan(length)) {
        const cJSON *du = cJSON_GetObjectItemCaseSensitive(j, "duration");
        torsio_scenario def;
        torsio_scenario_default(&def);
        length = du && cJSON_IsNumber(du) ? du->valuedouble : def.duration;
        length -= offset;
        if (length <= 0.0) {
            snprintf(m2, sizeof m2, "vary.offset: not below the scenario duration");
            goto fail;
        }
    }
    set_dotted(j, "duration", cJSON_CreateNumber(offset + length));
    set_dotted(j, "seed", cJSON_CreateNumber((double)it->seed));
    char nm[64];
    snprintf(nm, sizeof nm, "%.30s %.32s", s->name, it->stem);
    set_dotted(j, "name", cJSON_CreateString(nm));
    text = cJSON_PrintUnformatted(j);
    if (!text) {
        rc = TORSIO_DS_ERR_NOMEM;
        goto cleanup;
    }
    torsio_scenario_default(sc);
    if (torsio_scenario_from_json(text, sc, m2, sizeof m2) != 0 ||
        torsio_scenario_validate(sc, m2, sizeof m2) != 0)
        goto fail;
    rc = 0;
    goto cleanup;
fail:
    ds_msg(msg, len, "scenario %lld (%s, drive %s): %s", (long long)it->index, it->stem, it->drive,
           m2);
    rc = TORSIO_DS_ERR_SPEC;
cleanup:
    free(text);
    cJSON_Delete(p);
    cJSON_Delete(j);
    return rc;
}

/* ---- load ------------------------------------------------------------------------------- */

/* The channel groups of the spec's "channels" key (docs/datasets.md). "bench" is exactly what
 * torsio bench reads (bench/lib_traces.c): the detectors' inputs i1q, i1d, i1q_ref, the speed, the
 * stator frequency (line positions) and the torsion truth; 8 channels, so one FLAC file (the
 * simulator computes and encodes less, a trace takes about 4 % less CPU and 40 % less disk than
 * with the 11 channels of round 3). */
static const char *const measured_channels[] = {"i1q",     "i1d",          "i1q_ref",
                                                "i1d_ref", "omega_R_meas", NULL};
static const char *const bench_channels[] = {
    "i1q", "i1d", "i1q_ref", "v", "f1", "torsion_env", "torsion_freq", "i1q_mode_env", NULL};
/* "phases": the bench group plus the phase currents (docs/model.md §5), what the `torsio-phases`
 * row of torsio bench accuracy runs `--phases` on; 11 channels, two FLAC files. */
static const char *const phases_channels[] = {"i1q", "i1d",         "i1q_ref",      "v",
                                              "f1",  "torsion_env", "torsion_freq", "i1q_mode_env",
                                              "i1a", "i1b",         "i1c",          NULL};

/* "channels": a group name or a list of channel names; written into the base scenario, whose
 * parser checks the names. */
static int parse_channels(torsio_ds_spec *s, const cJSON *c, char *msg, size_t len)
{
    if (!c)
        return 0;
    if (cJSON_GetObjectItemCaseSensitive(s->base, "channels")) {
        ds_msg(msg, len, "channels: given both here and in base.channels; keep one");
        return -1;
    }
    cJSON *val = NULL;
    if (cJSON_IsString(c)) {
        const char *const *grp = strcmp(c->valuestring, "measured") == 0 ? measured_channels
                                 : strcmp(c->valuestring, "bench") == 0  ? bench_channels
                                 : strcmp(c->valuestring, "phases") == 0 ? phases_channels
                                                                         : NULL;
        if (grp) {
            val = cJSON_CreateArray();
            for (int k = 0; val && grp[k]; k++)
                cJSON_AddItemToArray(val, cJSON_CreateString(grp[k]));
        } else if (strcmp(c->valuestring, "all") == 0)
            val = cJSON_CreateString("all");
        else {
            ds_msg(msg, len,
                   "channels: expected \"all\", \"measured\", \"bench\", \"phases\" or a list of "
                   "channel names");
            return -1;
        }
    } else if (cJSON_IsArray(c))
        val = cJSON_Duplicate(c, 1);
    else {
        ds_msg(msg, len,
               "channels: expected \"all\", \"measured\", \"bench\", \"phases\" or a list of "
               "channel names");
        return -1;
    }
    if (!val) {
        ds_msg(msg, len, "out of memory");
        return -1;
    }
    cJSON_AddItemToObject(s->base, "channels", val);
    char m2[300] = "";
    if (scenario_json_ok(s->base, m2, sizeof m2) != 0) {
        ds_msg(msg, len, "channels: %s", m2);
        return -1;
    }
    return 0;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static int drive_of_item(const torsio_ds_spec *s, int64_t index, const split **spo, int64_t *jo)
{
    for (int k = 0; k < s->n_splits; k++) {
        const split *sp = &s->splits[k];
        if (index >= sp->first && index < sp->first + sp->n_items) {
            int64_t j = index - sp->first;
            *spo = sp;
            *jo = j;
            return sp->drive[j / (s->n_cells * sp->count)];
        }
    }
    return -1;
}

static int parse_splits(torsio_ds_spec *s, const cJSON *o, char *msg, size_t len)
{
    if (!cJSON_IsArray(o) || cJSON_GetArraySize(o) == 0) {
        ds_msg(msg, len, "splits: expected a non-empty array");
        return TORSIO_DS_ERR_SPEC;
    }
    int n = cJSON_GetArraySize(o);
    s->splits = calloc((size_t)n, sizeof *s->splits);
    if (!s->splits)
        return TORSIO_DS_ERR_NOMEM;
    int64_t total = 0;
    int *owner = calloc((size_t)s->n_drives, sizeof *owner); /* split + 1 using each drive */
    if (!owner)
        return TORSIO_DS_ERR_NOMEM;
    int rc = TORSIO_DS_ERR_SPEC;
    int k = 0;
    for (const cJSON *e = o->child; e; e = e->next, k++) {
        split *sp = &s->splits[k];
        s->n_splits = k + 1;
        char where[32];
        snprintf(where, sizeof where, "splits[%d]", k);
        static const char *const keys[] = {"name", "seed", "drives", "count", NULL};
        if (!cJSON_IsObject(e)) {
            ds_msg(msg, len, "%s: expected an object", where);
            goto out;
        }
        if (unknown_keys(e, where, keys, msg, len))
            goto out;
        const cJSON *nm = cJSON_GetObjectItemCaseSensitive(e, "name");
        const cJSON *sd = cJSON_GetObjectItemCaseSensitive(e, "seed");
        const cJSON *dr = cJSON_GetObjectItemCaseSensitive(e, "drives");
        const cJSON *ct = cJSON_GetObjectItemCaseSensitive(e, "count");
        if (!nm || !cJSON_IsString(nm) || !name_ok(nm->valuestring, sizeof sp->name)) {
            ds_msg(msg, len, "%s.name: expected 1-31 letters, digits, '_' or '-'", where);
            goto out;
        }
        snprintf(sp->name, sizeof sp->name, "%s", nm->valuestring);
        for (int q = 0; q < k; q++)
            if (strcmp(s->splits[q].name, sp->name) == 0) {
                ds_msg(msg, len, "%s.name: '%s' is used twice", where, sp->name);
                goto out;
            }
        double seed = 0, count = 0;
        if (!sd || whole(sd, 0, 9007199254740992.0, &seed)) {
            ds_msg(msg, len, "%s.seed: expected an integer in [0, 2^53]", where);
            goto out;
        }
        sp->seed = (uint64_t)seed;
        for (int q = 0; q < k; q++)
            if (s->splits[q].seed == sp->seed) {
                ds_msg(msg, len, "%s.seed: split '%s' has the same seed", where, s->splits[q].name);
                goto out;
            }
        if (!ct || whole(ct, 1, 1e9, &count)) {
            ds_msg(msg, len,
                   "%s.count: expected a whole number >= 1 (scenarios per drive and grid "
                   "cell)",
                   where);
            goto out;
        }
        sp->count = (int64_t)count;
        int nd_cap = s->n_drives;
        sp->drive = calloc((size_t)nd_cap, sizeof *sp->drive);
        if (!sp->drive) {
            rc = TORSIO_DS_ERR_NOMEM;
            goto out;
        }
        if (!dr) { /* every drive */
            if (s->n_splits > 1 || e->next) {
                ds_msg(msg, len,
                       "%s.drives: with several splits each names its drives (they may "
                       "share none)",
                       where);
                goto out;
            }
            for (int q = 0; q < s->n_drives; q++)
                sp->drive[sp->n_drives++] = q;
        } else {
            if (!cJSON_IsArray(dr) || cJSON_GetArraySize(dr) == 0) {
                ds_msg(msg, len, "%s.drives: expected a non-empty array of drive names", where);
                goto out;
            }
            for (const cJSON *dn = dr->child; dn; dn = dn->next) {
                int idx[10000];
                int m = cJSON_IsString(dn) ? find_drives(s, dn->valuestring, idx, 10000) : 0;
                if (m == 0) {
                    ds_msg(msg, len, "%s.drives: '%s' is not in \"drives\"", where,
                           cJSON_IsString(dn) ? dn->valuestring : "(not a string)");
                    goto out;
                }
                for (int q = 0; q < m; q++) {
                    if (owner[idx[q]]) {
                        ds_msg(msg, len, "%s.drives: drive '%s' is also in split '%s'%s", where,
                               s->drives[idx[q]].name, s->splits[owner[idx[q]] - 1].name,
                               owner[idx[q]] - 1 == k ? " (listed twice)" : "");
                        goto out;
                    }
                    owner[idx[q]] = k + 1;
                    if (sp->n_drives < nd_cap)
                        sp->drive[sp->n_drives++] = idx[q];
                }
            }
        }
        if (sp->count > INT64_C(100000000) / (s->n_cells * sp->n_drives)) {
            ds_msg(msg, len, "%s.count: more than 1e8 scenarios", where);
            goto out;
        }
        sp->n_items = sp->count * s->n_cells * sp->n_drives;
        sp->first = total;
        total += sp->n_items;
    }
    if (total > 100000000) {
        ds_msg(msg, len, "splits: more than 1e8 scenarios");
        goto out;
    }
    /* the same drive parameters under two names in two splits share a drive */
    for (int a = 0; a < s->n_drives; a++)
        for (int b = a + 1; b < s->n_drives; b++) {
            if (!owner[a] || !owner[b] || owner[a] == owner[b])
                continue;
            torsio_drive da = s->drives[a].d, db = s->drives[b].d;
            memset(da.name, 0, sizeof da.name);
            memset(db.name, 0, sizeof db.name);
            char *ta = torsio_drive_to_json(&da), *tb = torsio_drive_to_json(&db);
            int same = ta && tb && strcmp(ta, tb) == 0;
            free(ta);
            free(tb);
            if (same) {
                ds_msg(msg, len,
                       "drives.%s: same parameters as drives.%s, used by split '%s' "
                       "(splits share no drive)",
                       s->drives[b].name, s->drives[a].name, s->splits[owner[a] - 1].name);
                goto out;
            }
        }
    s->n_items = total;
    rc = 0;
out:
    free(owner);
    return rc;
}

torsio_ds_spec *torsio_ds_spec_parse(const char *text, size_t len, const char *base_dir, int *err,
                                     char *msg, size_t msg_len)
{
    int rc = TORSIO_DS_ERR_SPEC;
    torsio_ds_spec *s = NULL;
    cJSON *root = NULL;
    uint64_t *seeds = NULL;
    if (!text) {
        rc = TORSIO_DS_ERR_ARG;
        ds_msg(msg, msg_len, "no spec text");
        goto fail;
    }
    s = calloc(1, sizeof *s);
    if (!s || !(s->text = malloc(len + 1))) {
        rc = TORSIO_DS_ERR_NOMEM;
        goto fail;
    }
    memcpy(s->text, text, len);
    s->text[len] = '\0';
    s->len = len;
    ds_sha256_mem(text, len, s->sha);
    s->n_cells = 1;
    const char *end = NULL;
    root = strlen(s->text) == len ? cJSON_ParseWithOpts(s->text, &end, 1) : NULL;
    if (!root) {
        const char *at = cJSON_GetErrorPtr();
        ds_msg(msg, msg_len, "malformed JSON near byte %ld", at ? (long)(at - s->text) : -1L);
        goto fail;
    }
    if (!cJSON_IsObject(root)) {
        ds_msg(msg, msg_len, "a dataset spec is a JSON object");
        goto fail;
    }
    static const char *const top[] = {"format", "name", "description", "base", "drives",
                                      "splits", "vary", "channels",    NULL};
    if (unknown_keys(root, "", top, msg, msg_len))
        goto fail;
    const cJSON *fm = cJSON_GetObjectItemCaseSensitive(root, "format");
    if (fm && !(cJSON_IsString(fm) && strcmp(fm->valuestring, "torsio-dataset-spec") == 0)) {
        ds_msg(msg, msg_len, "format: expected \"torsio-dataset-spec\"");
        goto fail;
    }
    const cJSON *ds = cJSON_GetObjectItemCaseSensitive(root, "description");
    if (ds && !cJSON_IsString(ds)) {
        ds_msg(msg, msg_len, "description: expected a string");
        goto fail;
    }
    const cJSON *nm = cJSON_GetObjectItemCaseSensitive(root, "name");
    if (!nm || !cJSON_IsString(nm) || !name_ok(nm->valuestring, sizeof s->name)) {
        ds_msg(msg, msg_len, "name: expected 1-63 letters, digits, '_' or '-'");
        goto fail;
    }
    snprintf(s->name, sizeof s->name, "%s", nm->valuestring);
    const cJSON *base = cJSON_GetObjectItemCaseSensitive(root, "base");
    if (base && !cJSON_IsObject(base)) {
        ds_msg(msg, msg_len, "base: expected a scenario object");
        goto fail;
    }
    s->base = base ? cJSON_Duplicate(base, 1) : cJSON_CreateObject();
    if (!s->base) {
        rc = TORSIO_DS_ERR_NOMEM;
        goto fail;
    }
    {
        char m2[300] = "";
        if (scenario_json_ok(s->base, m2, sizeof m2) != 0) {
            ds_msg(msg, msg_len, "base: %s", m2);
            goto fail;
        }
        if (cJSON_GetObjectItemCaseSensitive(s->base, "seed")) {
            ds_msg(msg, msg_len, "base.seed: scenario seeds are derived from the split seeds");
            goto fail;
        }
    }
    if (parse_channels(s, cJSON_GetObjectItemCaseSensitive(root, "channels"), msg, msg_len) != 0)
        goto fail;
    if ((rc = parse_drives(s, cJSON_GetObjectItemCaseSensitive(root, "drives"), base_dir, msg,
                           msg_len)) != 0)
        goto fail;
    if ((rc = parse_vary(s, cJSON_GetObjectItemCaseSensitive(root, "vary"), msg, msg_len)) != 0)
        goto fail;
    const cJSON *spl = cJSON_GetObjectItemCaseSensitive(root, "splits");
    if (!spl) {
        ds_msg(msg, msg_len, "splits: required");
        rc = TORSIO_DS_ERR_SPEC;
        goto fail;
    }
    if ((rc = parse_splits(s, spl, msg, msg_len)) != 0)
        goto fail;
    rc = TORSIO_DS_ERR_NOMEM;
    s->items = calloc((size_t)s->n_items, sizeof *s->items);
    seeds = malloc((size_t)s->n_items * sizeof *seeds);
    if (!s->items || !seeds)
        goto fail;
    for (int k = 0; k < s->n_splits; k++) {
        const split *sp = &s->splits[k];
        for (int64_t j = 0; j < sp->n_items; j++) {
            torsio_ds_item *it = &s->items[sp->first + j];
            it->index = sp->first + j;
            it->seed = torsio_ds_item_seed(sp->seed, (uint64_t)j);
            seeds[it->index] = it->seed;
            snprintf(it->split, sizeof it->split, "%s", sp->name);
            int di = sp->drive[j / (s->n_cells * sp->count)];
            snprintf(it->drive, sizeof it->drive, "%s", s->drives[di].name);
            snprintf(it->stem, sizeof it->stem, "%s/%06lld", sp->name, (long long)it->index);
            cJSON *v = item_values(s, sp, j, it->seed);
            it->params = v ? cJSON_PrintUnformatted(v) : NULL;
            cJSON_Delete(v);
            if (!it->params)
                goto fail;
        }
    }
    qsort(seeds, (size_t)s->n_items, sizeof *seeds, cmp_u64);
    for (int64_t k = 1; k < s->n_items; k++)
        if (seeds[k] == seeds[k - 1]) {
            ds_msg(msg, msg_len,
                   "splits: two scenarios get the same seed %llu; change a split seed",
                   (unsigned long long)seeds[k]);
            rc = TORSIO_DS_ERR_SPEC;
            goto fail;
        }
    /* build and check every scenario now, so that nothing is simulated from a bad spec */
    for (int64_t k = 0; k < s->n_items; k++) {
        torsio_scenario sc;
        torsio_drive d;
        if ((rc = torsio_ds_item_build(s, k, &sc, &d, msg, msg_len)) != 0)
            goto fail;
        s->items[k].offset = 0.0;
        cJSON *p = cJSON_Parse(s->items[k].params);
        const cJSON *o = p ? cJSON_GetObjectItemCaseSensitive(p, "offset") : NULL;
        if (o && cJSON_IsNumber(o))
            s->items[k].offset = o->valuedouble;
        cJSON_Delete(p);
        s->items[k].length = sc.duration - s->items[k].offset;
    }
    free(seeds);
    cJSON_Delete(root);
    if (err)
        *err = 0;
    return s;
fail:
    free(seeds);
    cJSON_Delete(root);
    torsio_ds_spec_free(s);
    if (err)
        *err = rc;
    return NULL;
}

torsio_ds_spec *torsio_ds_spec_load(const char *path, int *err, char *msg, size_t msg_len)
{
    char *text = NULL;
    size_t len = 0;
    if (!path || read_text(path, &text, &len) != 0) {
        ds_msg(msg, msg_len, "%s: %s", path ? path : "(null)", path ? strerror(errno) : "no path");
        if (err)
            *err = path ? TORSIO_DS_ERR_IO : TORSIO_DS_ERR_ARG;
        return NULL;
    }
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash)
        *slash = '\0';
    else
        snprintf(dir, sizeof dir, ".");
    torsio_ds_spec *s = torsio_ds_spec_parse(text, len, dir, err, msg, msg_len);
    free(text);
    return s;
}

void torsio_ds_spec_free(torsio_ds_spec *s)
{
    if (!s)
        return;
    for (int k = 0; k < s->n_vary; k++)
        cJSON_Delete(s->vary[k].values);
    free(s->vary);
    for (int k = 0; k < s->n_splits; k++)
        free(s->splits[k].drive);
    free(s->splits);
    if (s->items)
        for (int64_t k = 0; k < s->n_items; k++)
            free(s->items[k].params);
    free(s->items);
    free(s->drives);
    cJSON_Delete(s->base);
    free(s->text);
    free(s);
}

const char *torsio_ds_spec_name(const torsio_ds_spec *s) { return s ? s->name : NULL; }
const char *torsio_ds_spec_text(const torsio_ds_spec *s, size_t *len)
{
    if (len)
        *len = s ? s->len : 0;
    return s ? s->text : NULL;
}
const char *torsio_ds_spec_sha256(const torsio_ds_spec *s) { return s ? s->sha : NULL; }
int64_t torsio_ds_spec_count(const torsio_ds_spec *s) { return s ? s->n_items : 0; }
int torsio_ds_spec_n_splits(const torsio_ds_spec *s) { return s ? s->n_splits : 0; }
const char *torsio_ds_spec_split_name(const torsio_ds_spec *s, int k)
{
    return s && k >= 0 && k < s->n_splits ? s->splits[k].name : NULL;
}
const torsio_ds_item *torsio_ds_spec_item(const torsio_ds_spec *s, int64_t index)
{
    return s && index >= 0 && index < s->n_items ? &s->items[index] : NULL;
}

int torsio_ds_item_build(const torsio_ds_spec *s, int64_t index, torsio_scenario *sc,
                         torsio_drive *d, char *msg, size_t msg_len)
{
    if (!s || !sc || !d || index < 0 || index >= s->n_items) {
        ds_msg(msg, msg_len, "no such item");
        return TORSIO_DS_ERR_ARG;
    }
    const split *sp = NULL;
    int64_t j = 0;
    int di = drive_of_item(s, index, &sp, &j);
    return build(s, &s->items[index], di, sc, d, msg, msg_len);
}

int torsio_ds_item_base_drive(const torsio_ds_spec *s, int64_t index, torsio_drive *d)
{
    if (!s || !d || index < 0 || index >= s->n_items)
        return TORSIO_DS_ERR_ARG;
    const split *sp = NULL;
    int64_t j = 0;
    *d = s->drives[drive_of_item(s, index, &sp, &j)].d;
    return 0;
}
