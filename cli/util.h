/* Helpers shared by the torsio subcommands: error messages, option parsing (getopt_long with
 * "did you mean"), number parsing with range checks, the -j option, checks of output paths
 * before any work, running gnuplot, and output files that appear whole or not at all.
 *
 * Exit status of every subcommand: 0 the work was done, 1 the work failed (bad input file, solver
 * failure, unwritable output), 2 usage (unknown option, missing or malformed option value). */
#ifndef TORSIO_CLI_UTIL_H
#define TORSIO_CLI_UTIL_H

#include <getopt.h>
#include <stddef.h>
#include <stdio.h>

/* Print "torsio <cmd>: message" to stderr. */
void torsio_err(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Exit statuses (see above). */
#define TORSIO_EXIT_OK    0
#define TORSIO_EXIT_FAIL  1
#define TORSIO_EXIT_USAGE 2

/* Optimal-string-alignment edit distance between a and b (insertions, deletions, substitutions
 * and transpositions of neighbours each cost 1), for "did you mean". Strings longer than 63
 * characters count as far from everything (returns 1000). */
int torsio_edit_distance(const char *a, const char *b);

/* The candidate closest to word, or NULL when none is close: within 1 edit for words up to 4
 * characters, 2 up to 8, 3 beyond, and less than the word's length (a one-letter word matches
 * nothing). A candidate that starts with the word also counts as close. Ties: the first. */
const char *torsio_suggest(const char *word, const char *const *candidates, size_t n);

/* getopt_long over a subcommand's argv (argv[0] is the subcommand's name) with its options
 * permuted (positional arguments anywhere, "--" ends the options, --opt=value and --opt value,
 * unambiguous prefixes of long options). Call with *state = 0 the first time (it resets getopt);
 * returns the option's value as getopt_long does, -1 after the last option (optind then indexes
 * the first positional argument; getopt_long has moved them to the end), or '?' after printing
 * a message naming cmd: "unknown option '--levl' (did you mean '--level'?)", "option '--level'
 * needs a value", "option '--traces' takes no value"; the caller then exits with status 2.
 * shortopts as for getopt_long, without a leading ':' or '+'. */
int torsio_getopt(const char *cmd, int *state, int argc, char **argv, const char *shortopts,
                  const struct option *longopts);

/* Options several commands share, spelt, checked and meant alike: put the TORSIO_LONGOPT_*
 * entries a command has into its longopts table (with "j:" in shortopts for -j, "o:" for -o),
 * and hand every option its own switch does not handle to torsio_common_option(). */
enum { TORSIO_OPT_DRIVE = 0x1000, TORSIO_OPT_SEED, TORSIO_OPT_QUIET };
#define TORSIO_LONGOPT_HELP                                                                        \
    {                                                                                              \
        "help", no_argument, NULL, 'h'                                                             \
    }
#define TORSIO_LONGOPT_OUTPUT                                                                      \
    {                                                                                              \
        "output", required_argument, NULL, 'o'                                                     \
    }
#define TORSIO_LONGOPT_DRIVE                                                                       \
    {                                                                                              \
        "drive", required_argument, NULL, TORSIO_OPT_DRIVE                                         \
    }
#define TORSIO_LONGOPT_SEED                                                                        \
    {                                                                                              \
        "seed", required_argument, NULL, TORSIO_OPT_SEED                                           \
    }
#define TORSIO_LONGOPT_JOBS                                                                        \
    {                                                                                              \
        "jobs", required_argument, NULL, 'j'                                                       \
    }
#define TORSIO_LONGOPT_QUIET                                                                       \
    {                                                                                              \
        "quiet", no_argument, NULL, TORSIO_OPT_QUIET                                               \
    }

typedef struct torsio_common_opts {
    const char *out;   /* -o, --output */
    const char *drive; /* --drive FILE|default|worn */
    long seed;         /* --seed N, 0 .. 2^31 - 1 */
    int jobs;          /* -j, --jobs N (torsio_parse_jobs) */
    int quiet;         /* --quiet */
} torsio_common_opts;

/* Store option c (value arg) in *o if it is a shared one: 1. 0 if it is not one of them (the
 * caller's usage error, e.g. '?' after torsio_getopt's message); -1 after a message naming cmd
 * (a malformed value: exit status 2). -h/--help is the caller's (its own usage text). */
int torsio_common_option(const char *cmd, int c, const char *arg, torsio_common_opts *o);

/* The number of online processors (at least 1): the default of -j. */
int torsio_ncpu(void);
/* Parse the value of -j / --jobs: a whole number in [1, 1024]. 0 or -1 with a message. */
int torsio_parse_jobs(const char *cmd, const char *s, int *jobs);

/* Check, before any work, that each output can be written: its folder exists and is writable,
 * it is not a folder itself, and it is neither the same file as one of the inputs (same st_dev
 * and st_ino) nor the same path (after resolving the folders). Inputs that are NULL, "-" or do
 * not exist are skipped; so are NULL outputs. Returns 0, or -1 after printing one message that
 * names cmd, the path and the reason. */
int torsio_check_outputs(const char *cmd, const char *const *outs, size_t n_out,
                         const char *const *ins, size_t n_in);

/* Before any work, for a command that writes several files into folder dir: create it if it does
 * not exist (create != 0), then torsio_check_outputs() for dir/name (name: one of the files it
 * will write) against the inputs ins; with create == 0 a folder that does not exist yet is
 * checked as an output of its parent (the command makes it later). 0, or -1 after one message
 * naming cmd. */
int torsio_check_out_dir(const char *cmd, const char *dir, int create, const char *name,
                         const char *const *ins, size_t n_in);

/* An input given by the user is a file, not a folder: -1 after "torsio cmd: what PATH: is a folder,
 * not a file" if it is a folder, else 0 (a missing file is left to the reader, which names it). */
int torsio_check_not_dir(const char *cmd, const char *what, const char *path);

/* 1 if path names an existing regular file or folder (so "default" and "worn" drive names that
 * are not files are not inputs). */
int torsio_path_exists(const char *path);

/* Parse a finite double from the whole string; 0 on success, -1 (with a message naming opt)
 * on failure. */
int torsio_parse_double(const char *cmd, const char *opt, const char *s, double *out);
int torsio_parse_long(const char *cmd, const char *opt, const char *s, long lo, long hi, long *out);

/* An output file written to "<path>.tmp.<pid>" and renamed onto path on commit, so that a failure
 * leaves nothing behind. */
typedef struct torsio_outfile {
    FILE *f;
    char path[4096];
    char tmp[4200];
} torsio_outfile;

int torsio_out_open(torsio_outfile *o, const char *path, const char *mode);
int torsio_out_commit(torsio_outfile *o); /* 0 ok; on failure the temporary is removed */
void torsio_out_abort(torsio_outfile *o);

/* Temporary path next to path, for writers (libsndfile) that open files themselves. */
void torsio_tmp_name(const char *path, char *tmp, size_t len);

/* Figures. One colour scheme in every figure of the program: slip red, torsion blue (shaded
 * labels, flags, the wheelset mode), everything else in neutral greys/greens. */
#define TORSIO_COLOR_SLIP     "#d62728"
#define TORSIO_COLOR_TORSION  "#1f5fbf"
#define TORSIO_COLOR_ANTISLIP "#2ca02c"

/* The gnuplot terminal for a figure path, chosen by its extension: .png (pngcairo), .svg, .pdf
 * (pdfcairo; size in inches at 100 px per inch). width/height in pixels. Returns 0 and the
 * "set terminal ..." line in buf, or -1 after a message naming cmd if the extension is none of
 * those. */
int torsio_plot_terminal(const char *cmd, const char *path, int width, int height, char *buf,
                         size_t len);
/* 1 if path ends in .png, .svg or .pdf. */
int torsio_plot_ext_ok(const char *path);

/* 1 if an executable gnuplot is on PATH. */
int torsio_have_gnuplot(void);

/* Run gnuplot on a script (text); the script's "set output" names the figure. gnuplot's own
 * output is captured, not shown: on failure one message says why (gnuplot not installed, or
 * gnuplot's first error line, quoted, as the detail). Returns 0 if gnuplot ran and exited 0,
 * else -1 with a message. */
int torsio_gnuplot(const char *cmd, const char *script);

/* 1 if the name ends with the suffix (case-insensitive). */
int torsio_has_suffix(const char *name, const char *suffix);

#endif
