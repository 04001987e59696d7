/* torsio datasets: labelled trace sets made from a spec (docs/datasets.md). A spec (JSON) names a
 * base scenario, drives, splits and what varies (grids and distributions); it expands into a
 * deterministic list of items, each a scenario, a drive and a seed derived from the split seed and
 * the index by SplitMix64. Generation runs the items in threads (the simulator is reentrant),
 * writes each trace under temporary names renamed on completion and keeps manifest.json (one entry
 * per trace: index, split, scenario, drive, seed, files with SHA-256, duration, label summary,
 * status) rewritten atomically; a rerun resumes. Shards (--shard K/N) merged are byte-identical
 * to a one-machine run because nothing in the manifest depends on time, host, thread count or
 * completion order.
 *
 * Threads: a loaded spec is read-only and may be shared; each call is reentrant. */
#ifndef TORSIO_DATASETS_H
#define TORSIO_DATASETS_H

#include "torsio/drive.h"
#include "torsio/sim.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define TORSIO_DS_MANIFEST_VERSION 1

/* Error codes; 0 is success; codes are only ever appended. */
typedef enum torsio_ds_err {
    TORSIO_DS_OK = 0,
    TORSIO_DS_ERR_IO = 1,       /* a file cannot be read or written */
    TORSIO_DS_ERR_SPEC = 2,     /* the spec is malformed or invalid (message names the key) */
    TORSIO_DS_ERR_ARG = 3,      /* NULL or inconsistent argument */
    TORSIO_DS_ERR_NOMEM = 4,    /* allocation failed */
    TORSIO_DS_ERR_MANIFEST = 5, /* a manifest is malformed or belongs to another spec */
    TORSIO_DS_ERR_FAILED = 6,   /* some scenarios failed (recorded in the manifest) */
    TORSIO_DS_ERR_VERIFY = 7,   /* verification found problems */
    TORSIO_DS_ERR_MERGE = 8     /* shards do not join (missing, duplicate or foreign entries) */
} torsio_ds_err;

/* Message for a code; never NULL. */
const char *torsio_ds_strerror(int err);

/* The i-th output (i >= 1) of SplitMix64 started from seed (Vigna's splitmix64.c). */
uint64_t torsio_ds_splitmix64(uint64_t seed, uint64_t i);
/* Scenario seed of the j-th (0-based) scenario of a split: splitmix64(split_seed, j + 1) >> 11,
 * exact in JSON. */
uint64_t torsio_ds_item_seed(uint64_t split_seed, uint64_t j);

/* SHA-256 of a file as 64 lowercase hex digits and NUL into hex[65], size into *bytes (may be
 * NULL). Returns 0, or -1 (errno set) if the file cannot be read. */
int torsio_ds_sha256_file(const char *path, char hex[65], int64_t *bytes);

/* ---- spec ------------------------------------------------------------------------------ */

typedef struct torsio_ds_spec torsio_ds_spec;

/* One scenario of the expanded spec. */
typedef struct torsio_ds_item {
    int64_t index;  /* global, 0-based */
    char split[32]; /* split name */
    char drive[64]; /* drive name ("NAME" or "NAME.k" for perturbed copies) */
    char stem[96];  /* "<split>/<index, 6 digits>": path without extension, relative to DIR */
    uint64_t seed;  /* scenario seed (< 2^53) */
    double offset;  /* recording start in simulated time [s] */
    double length;  /* recording length [s] */
    char *params;   /* the vary values of this item as a JSON object (owned by the spec) */
} torsio_ds_item;

/* Load and expand a spec file. Every key is checked, every drive and every expanded scenario is
 * validated; on failure NULL is returned with a code and msg (naming the key and, for a
 * scenario, its index). The spec's own bytes are kept (torsio_ds_spec_text). */
torsio_ds_spec *torsio_ds_spec_load(const char *path, int *err, char *msg, size_t msg_len);
/* Same from text; base_dir resolves drive files (NULL: the current directory). */
torsio_ds_spec *torsio_ds_spec_parse(const char *text, size_t len, const char *base_dir, int *err,
                                     char *msg, size_t msg_len);
void torsio_ds_spec_free(torsio_ds_spec *s); /* NULL is a no-op */

const char *torsio_ds_spec_name(const torsio_ds_spec *s);
const char *torsio_ds_spec_text(const torsio_ds_spec *s, size_t *len); /* the spec's bytes */
const char *torsio_ds_spec_sha256(const torsio_ds_spec *s);            /* of those bytes */
int64_t torsio_ds_spec_count(const torsio_ds_spec *s);
int torsio_ds_spec_n_splits(const torsio_ds_spec *s);
const char *torsio_ds_spec_split_name(const torsio_ds_spec *s, int k);
const torsio_ds_item *torsio_ds_spec_item(const torsio_ds_spec *s, int64_t index);
/* The scenario and drive of an item, built afresh (the simulation covers offset + length). */
int torsio_ds_item_build(const torsio_ds_spec *s, int64_t index, torsio_scenario *sc,
                         torsio_drive *d, char *msg, size_t msg_len);
/* The item's drive as the spec gives it (a perturbed copy's perturbed values), before the item's
 * own modifications (trailing mass, wheel wear): the wheels a wear of the item starts from. */
int torsio_ds_item_base_drive(const torsio_ds_spec *s, int64_t index, torsio_drive *d);

/* ---- generation ------------------------------------------------------------------------ */

typedef struct torsio_ds_progress {
    int64_t done, total; /* traces finished (ok or failed) of this run's share, and its size */
    int64_t skipped;     /* of done: kept from an earlier run */
    int64_t failed;      /* of done: failed */
    double sim_seconds;  /* simulated recording seconds made by this run */
    double elapsed;      /* wall time since the start [s] */
} torsio_ds_progress;

typedef struct torsio_ds_gen_opts {
    int jobs;             /* threads, >= 1 */
    int shard_k, shard_n; /* 1 <= k <= n; n = 1: everything */
    /* Called from the calling thread about 5 times a second and once at the end (may be NULL). */
    void (*progress)(const torsio_ds_progress *p, void *user);
    void *user;
} torsio_ds_gen_opts;

/* Generate (or resume) the dataset of spec s into dir (created if absent). Returns 0 when every
 * trace of the share is ok, TORSIO_DS_ERR_FAILED when some failed (they are in the manifest with
 * their reason), or another code with msg when the run itself could not proceed. */
int torsio_ds_generate(const torsio_ds_spec *s, const char *dir, const torsio_ds_gen_opts *o,
                       torsio_ds_progress *final, char *msg, size_t msg_len);

/* Check dir: sizes and SHA-256 of every file, sidecars against audio and manifest, labels, no
 * stray or temporary file. Problems are printed to report (one line each, may be NULL), up to
 * all of them; returns 0, TORSIO_DS_ERR_VERIFY (with a count in msg) or another code. */
int torsio_ds_verify(const char *dir, FILE *report, int64_t *n_checked, char *msg, size_t msg_len);

/* Join shard directories of one spec into out (created; must not hold a manifest). Every file
 * is checked against its SHA-256 as it is copied. The result is byte-identical to a one-machine
 * run. */
int torsio_ds_merge(const char *out, const char *const *dirs, int n_dirs, char *msg,
                    size_t msg_len);

#ifdef __cplusplus
}
#endif
#endif
