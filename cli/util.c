/* Shared command-line helpers (see util.h). */
#define _POSIX_C_SOURCE 200809L
#include "util.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

void torsio_err(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "torsio %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

int torsio_parse_double(const char *cmd, const char *opt, const char *s, double *out)
{
    if (!s || !*s) {
        torsio_err(cmd, "%s needs a number", opt);
        return -1;
    }
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (*end != '\0' || errno == ERANGE || !isfinite(v)) {
        torsio_err(cmd, "%s: '%s' is not a finite number", opt, s);
        return -1;
    }
    *out = v;
    return 0;
}

int torsio_parse_long(const char *cmd, const char *opt, const char *s, long lo, long hi, long *out)
{
    if (!s || !*s) {
        torsio_err(cmd, "%s needs a whole number", opt);
        return -1;
    }
    char *end = NULL;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (*end != '\0' || errno == ERANGE || v < lo || v > hi) {
        torsio_err(cmd, "%s: '%s' is not a whole number in [%ld, %ld]", opt, s, lo, hi);
        return -1;
    }
    *out = v;
    return 0;
}

void torsio_tmp_name(const char *path, char *tmp, size_t len)
{
    snprintf(tmp, len, "%s.tmp.%ld", path, (long)getpid());
}

int torsio_out_open(torsio_outfile *o, const char *path, const char *mode)
{
    memset(o, 0, sizeof *o);
    if (strlen(path) >= sizeof o->path) {
        errno = ENAMETOOLONG;
        return -1;
    }
    snprintf(o->path, sizeof o->path, "%s", path);
    torsio_tmp_name(path, o->tmp, sizeof o->tmp);
    o->f = fopen(o->tmp, mode);
    return o->f ? 0 : -1;
}

int torsio_out_commit(torsio_outfile *o)
{
    if (!o->f)
        return -1;
    int bad = ferror(o->f);
    if (fclose(o->f) != 0)
        bad = 1;
    o->f = NULL;
    if (bad || rename(o->tmp, o->path) != 0) {
        remove(o->tmp);
        return -1;
    }
    return 0;
}

void torsio_out_abort(torsio_outfile *o)
{
    if (o->f) {
        fclose(o->f);
        o->f = NULL;
    }
    if (o->tmp[0])
        remove(o->tmp);
}

int torsio_gnuplot(const char *cmd, const char *script)
{
    if (!torsio_have_gnuplot()) {
        torsio_err(cmd, "gnuplot is not installed (Debian: apt-get install gnuplot-nox; ./run "
                        "demo installs it): no figure written");
        return -1;
    }
    /* gnuplot's messages go to a temporary file, read back only to explain a failure. */
    char log[64];
    snprintf(log, sizeof log, "/tmp/torsio-gnuplot.%ld.XXXXXX", (long)getpid());
    int fd = mkstemp(log);
    if (fd < 0) {
        torsio_err(cmd, "cannot create a temporary file for gnuplot: %s", strerror(errno));
        return -1;
    }
    close(fd);
    char line[200];
    snprintf(line, sizeof line, "gnuplot >'%s' 2>&1", log);
    FILE *p = popen(line, "w");
    if (!p) {
        torsio_err(cmd, "cannot start gnuplot: %s", strerror(errno));
        remove(log);
        return -1;
    }
    fputs(script, p);
    int st = pclose(p);
    int rc = 0;
    if (st == -1 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        /* gnuplot echoes the failing command ("gnuplot> ..."), a caret line, then
         * "line N: reason"; keep the first reason that is not a warning. */
        char why[300] = "", warn[300] = "";
        FILE *f = fopen(log, "r");
        char buf[300];
        while (f && fgets(buf, sizeof buf, f)) {
            char *s = buf;
            s[strcspn(s, "\n")] = '\0';
            while (*s == ' ' || *s == '\t')
                s++;
            if (!*s || *s == '^' || strncmp(s, "gnuplot>", 8) == 0)
                continue;
            if (strncmp(s, "line ", 5) == 0 && strchr(s, ':'))
                s = strchr(s, ':') + 1;
            while (*s == ' ' || *s == '\t')
                s++;
            if (strncmp(s, "warning:", 8) == 0) {
                if (!warn[0])
                    snprintf(warn, sizeof warn, "%s", s);
            } else if (!why[0]) {
                snprintf(why, sizeof why, "%s", s);
            }
        }
        if (!why[0])
            snprintf(why, sizeof why, "%s", warn);
        if (f)
            fclose(f);
        if (why[0])
            torsio_err(cmd, "gnuplot could not draw the figure (gnuplot said: %s)", why);
        else
            torsio_err(cmd, "gnuplot could not draw the figure (exit status %d)",
                       WIFEXITED(st) ? WEXITSTATUS(st) : -1);
        rc = -1;
    }
    remove(log);
    return rc;
}

int torsio_has_suffix(const char *name, const char *suffix)
{
    size_t n = strlen(name), m = strlen(suffix);
    return n >= m && strcasecmp(name + n - m, suffix) == 0;
}

/* ------------------------------------------------------------ did you mean */

int torsio_edit_distance(const char *a, const char *b)
{
    size_t n = strlen(a), m = strlen(b);
    if (n > 63 || m > 63)
        return 1000;
    int d[64][64];
    for (size_t i = 0; i <= n; i++)
        d[i][0] = (int)i;
    for (size_t j = 0; j <= m; j++)
        d[0][j] = (int)j;
    for (size_t i = 1; i <= n; i++)
        for (size_t j = 1; j <= m; j++) {
            int cost = a[i - 1] == b[j - 1] ? 0 : 1;
            int v = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < v)
                v = d[i][j - 1] + 1;
            if (d[i - 1][j - 1] + cost < v)
                v = d[i - 1][j - 1] + cost;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] &&
                d[i - 2][j - 2] + 1 < v)
                v = d[i - 2][j - 2] + 1;
            d[i][j] = v;
        }
    return d[n][m];
}

const char *torsio_suggest(const char *word, const char *const *candidates, size_t n)
{
    size_t len = strlen(word);
    int limit = len <= 4 ? 1 : len <= 8 ? 2 : 3;
    if ((size_t)limit >= len)
        limit = (int)len - 1;
    const char *best = NULL;
    int best_d = limit + 1;
    for (size_t k = 0; k < n; k++) {
        if (!candidates[k])
            continue;
        int dist = torsio_edit_distance(word, candidates[k]);
        if (len >= 2 && strncmp(candidates[k], word, len) == 0 && dist > 0)
            dist = 1; /* a prefix of a real name */
        if (dist < best_d) {
            best_d = dist;
            best = candidates[k];
        }
    }
    return best;
}

/* ------------------------------------------------------------ options */

static void option_suggestion(const char *cmd, const char *arg, const struct option *longopts,
                              const char *shortopts)
{
    char word[128];
    size_t i = 0;
    while (arg[i] && arg[i] != '=' && i + 1 < sizeof word) {
        word[i] = arg[i];
        i++;
    }
    word[i] = '\0';
    const char *names[256];
    char buf[256][72];
    size_t n = 0;
    for (const struct option *o = longopts; o && o->name && n < 256; o++, n++) {
        snprintf(buf[n], sizeof buf[n], "--%s", o->name);
        names[n] = buf[n];
    }
    const char *best = word[0] == '-' ? torsio_suggest(word, names, n) : NULL;
    (void)shortopts;
    if (best)
        torsio_err(cmd, "unknown option '%s' (did you mean '%s'? usage: torsio %s --help)", word,
                   best, cmd);
    else
        torsio_err(cmd, "unknown option '%s' (usage: torsio %s --help)", word, cmd);
}

int torsio_getopt(const char *cmd, int *state, int argc, char **argv, const char *shortopts,
                  const struct option *longopts)
{
    char opts[128];
    snprintf(opts, sizeof opts, ":%s", shortopts ? shortopts : "");
    if (*state == 0) {
        optind = 0; /* glibc: full re-initialisation */
        *state = 1;
    }
    opterr = 0;
    int prev = optind ? optind : 1;
    int c = getopt_long(argc, argv, opts, longopts, NULL);
    if (c != '?' && c != ':')
        return c;
    /* The offending element: getopt has advanced past it (for short options within a cluster
     * it may still point at it). */
    const char *arg = optind > prev && optind - 1 < argc ? argv[optind - 1] : argv[prev];
    if (c == ':') {
        if (optopt && !(arg[0] == '-' && arg[1] == '-'))
            torsio_err(cmd, "option '-%c' needs a value (usage: torsio %s --help)", optopt, cmd);
        else
            torsio_err(cmd, "option '%s' needs a value (usage: torsio %s --help)", arg, cmd);
        return '?';
    }
    if (arg[0] == '-' && arg[1] == '-') {
        /* Unknown, ambiguous, or a value given to a flag. */
        const char *eq = strchr(arg, '=');
        size_t len = eq ? (size_t)(eq - arg - 2) : strlen(arg + 2);
        int matches = 0;
        const struct option *hit = NULL;
        for (const struct option *o = longopts; o && o->name; o++)
            if (strncmp(o->name, arg + 2, len) == 0) {
                if (strlen(o->name) == len) {
                    hit = o;
                    matches = 1;
                    break;
                }
                hit = o;
                matches++;
            }
        if (matches == 1 && eq && hit->has_arg == no_argument) {
            torsio_err(cmd, "option '--%s' takes no value (usage: torsio %s --help)", hit->name,
                       cmd);
            return '?';
        }
        if (matches > 1) {
            torsio_err(cmd, "option '%.*s' is ambiguous (usage: torsio %s --help)", (int)len + 2,
                       arg, cmd);
            return '?';
        }
        option_suggestion(cmd, arg, longopts, shortopts);
        return '?';
    }
    char word[3] = {'-', (char)(optopt ? optopt : '?'), '\0'};
    torsio_err(cmd, "unknown option '%s' (usage: torsio %s --help)", word, cmd);
    return '?';
}

int torsio_ncpu(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n >= 1 && n <= 1024 ? (int)n : 1;
}

int torsio_parse_jobs(const char *cmd, const char *s, int *jobs)
{
    long v;
    if (torsio_parse_long(cmd, "-j", s, 1, 1024, &v) != 0)
        return -1;
    *jobs = (int)v;
    return 0;
}

int torsio_common_option(const char *cmd, int c, const char *arg, torsio_common_opts *o)
{
    switch (c) {
    case 'o': o->out = arg; return 1;
    case TORSIO_OPT_DRIVE: o->drive = arg; return 1;
    case TORSIO_OPT_QUIET: o->quiet = 1; return 1;
    case TORSIO_OPT_SEED:
        return torsio_parse_long(cmd, "--seed", arg, 0, 2147483647L, &o->seed) ? -1 : 1;
    case 'j': return torsio_parse_jobs(cmd, arg, &o->jobs) ? -1 : 1;
    default: return 0;
    }
}

/* ------------------------------------------------------------ output paths */

int torsio_path_exists(const char *path)
{
    struct stat st;
    return path && stat(path, &st) == 0;
}

int torsio_check_not_dir(const char *cmd, const char *what, const char *path)
{
    struct stat st;
    if (path && stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
        torsio_err(cmd, "%s%s%s: is a folder, not a file", what ? what : "", what ? " " : "", path);
        return -1;
    }
    return 0;
}

int torsio_check_out_dir(const char *cmd, const char *dir, int create, const char *name,
                         const char *const *ins, size_t n_in)
{
    struct stat st;
    if (!create && stat(dir, &st) != 0) { /* made later: its parent must take it */
        const char *outs[1] = {dir};
        return torsio_check_outputs(cmd, outs, 1, ins, n_in);
    }
    if (create && mkdir(dir, 0777) != 0 && errno != EEXIST) {
        torsio_err(cmd, "%s: %s", dir, strerror(errno));
        return -1;
    }
    char probe[4200];
    snprintf(probe, sizeof probe, "%s/%s", dir, name);
    const char *outs[1] = {probe};
    return torsio_check_outputs(cmd, outs, 1, ins, n_in);
}

/* The folder of path ("." if none) and its last component. */
static void split_path(const char *path, char *dir, size_t dlen, const char **base)
{
    const char *slash = strrchr(path, '/');
    if (!slash) {
        snprintf(dir, dlen, ".");
        *base = path;
    } else if (slash == path) {
        snprintf(dir, dlen, "/");
        *base = slash + 1;
    } else {
        snprintf(dir, dlen, "%.*s", (int)(slash - path), path);
        *base = slash + 1;
    }
}

/* path with its folder resolved (the file itself need not exist); 0, or -1 if the folder does
 * not resolve. */
static int resolve(const char *path, char *out, size_t len)
{
    char dir[4096], real[PATH_MAX];
    const char *base;
    split_path(path, dir, sizeof dir, &base);
    if (!realpath(dir, real))
        return -1;
    snprintf(out, len, "%s/%s", strcmp(real, "/") == 0 ? "" : real, base);
    return 0;
}

int torsio_check_outputs(const char *cmd, const char *const *outs, size_t n_out,
                         const char *const *ins, size_t n_in)
{
    for (size_t k = 0; k < n_out; k++) {
        const char *o = outs[k];
        if (!o)
            continue;
        if (!*o) {
            torsio_err(cmd, "an output path is empty");
            return -1;
        }
        char dir[4096], ro[PATH_MAX + 256];
        const char *base;
        split_path(o, dir, sizeof dir, &base);
        struct stat st;
        if (!*base || strcmp(base, ".") == 0 || strcmp(base, "..") == 0) {
            torsio_err(cmd, "%s: is a folder, not a file name", o);
            return -1;
        }
        if (stat(dir, &st) != 0) {
            torsio_err(cmd, "%s: cannot write into folder %s: %s", o, dir, strerror(errno));
            return -1;
        }
        if (!S_ISDIR(st.st_mode)) {
            torsio_err(cmd, "%s: %s is not a folder", o, dir);
            return -1;
        }
        if (access(dir, W_OK | X_OK) != 0) {
            torsio_err(cmd, "%s: cannot write into folder %s: %s", o, dir, strerror(errno));
            return -1;
        }
        int o_exists = stat(o, &st) == 0;
        if (o_exists && S_ISDIR(st.st_mode)) {
            torsio_err(cmd, "%s: is a folder, not a file name", o);
            return -1;
        }
        if (resolve(o, ro, sizeof ro) != 0)
            ro[0] = '\0';
        for (size_t j = 0; j < n_in; j++) {
            const char *in = ins[j];
            if (!in || strcmp(in, "-") == 0)
                continue;
            struct stat si;
            int same = 0;
            if (o_exists && stat(in, &si) == 0 && si.st_dev == st.st_dev && si.st_ino == st.st_ino)
                same = 1;
            char ri[PATH_MAX + 256];
            if (!same && ro[0] && resolve(in, ri, sizeof ri) == 0 && strcmp(ri, ro) == 0)
                same = 1;
            if (same) {
                if (strcmp(in, o) == 0)
                    torsio_err(cmd,
                               "the input %s would be overwritten by this command's output: "
                               "choose another output name",
                               in);
                else
                    torsio_err(cmd,
                               "the input %s would be overwritten by this command's output %s "
                               "(the same file): choose another output name",
                               in, o);
                return -1;
            }
        }
    }
    return 0;
}

/* ------------------------------------------------------------ figures */

int torsio_plot_ext_ok(const char *path)
{
    return torsio_has_suffix(path, ".png") || torsio_has_suffix(path, ".svg") ||
           torsio_has_suffix(path, ".pdf");
}

int torsio_plot_terminal(const char *cmd, const char *path, int width, int height, char *buf,
                         size_t len)
{
    if (torsio_has_suffix(path, ".png"))
        snprintf(buf, len, "set terminal pngcairo size %d,%d font \"sans,10\"\n", width, height);
    else if (torsio_has_suffix(path, ".svg"))
        snprintf(buf, len, "set terminal svg size %d,%d font \"sans,10\" background \"white\"\n",
                 width, height);
    else if (torsio_has_suffix(path, ".pdf"))
        snprintf(buf, len, "set terminal pdfcairo size %.2fin,%.2fin font \"sans,7\"\n",
                 width / 100.0, height / 100.0);
    else {
        torsio_err(cmd, "%s: a figure must end in .png, .svg or .pdf", path);
        return -1;
    }
    return 0;
}

int torsio_have_gnuplot(void)
{
    const char *path = getenv("PATH");
    if (!path || !*path)
        return 0;
    char buf[8192];
    snprintf(buf, sizeof buf, "%s", path);
    char *save = NULL;
    for (char *d = strtok_r(buf, ":", &save); d; d = strtok_r(NULL, ":", &save)) {
        char exe[8300];
        snprintf(exe, sizeof exe, "%s/gnuplot", *d ? d : ".");
        if (access(exe, X_OK) == 0)
            return 1;
    }
    return 0;
}
