/* Internal helpers of the trace library (not installed): messages, suffix tests, sidecar names
 * and strict JSON loading shared by the writer (write.c), the reader (trace.c) and the recording
 * readers (recording.c). */
#ifndef TORSIO_TRACE_INTERNAL_H
#define TORSIO_TRACE_INTERNAL_H

#include "json_strict.h"
#include "torsio/recording.h"
#include "torsio/trace.h"

#include <cjson/cJSON.h>
#include <stddef.h>

#ifndef TORSIO_TRACE_VERSION
#define TORSIO_TRACE_VERSION "unknown"
#endif
#ifndef TORSIO_TRACE_COMMIT
#define TORSIO_TRACE_COMMIT "unknown"
#endif

#define TRACE_SIDECAR_MAX ((size_t)64 << 20) /* larger is not a sidecar of ours [bytes] */

/* snprintf into msg (len bytes) if msg is not NULL. */
void trace_msg(char *msg, size_t len, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* 1 if name ends with suffix (case-insensitive). */
int trace_has_suffix(const char *name, const char *suffix);

/* The sidecar name of torsio 0.1.0 traces ("x.flac" -> "x.json"); 0, or -1 if it does not fit. */
int trace_legacy_sidecar_path(const char *path, char *out, size_t len);

/* Strict parse (json_strict.h) of len bytes; NULL with msg. */
cJSON *trace_parse_json(const char *text, size_t len, const char *what, char *msg, size_t msg_len);

/* Read and strictly parse a JSON file of at most TRACE_SIDECAR_MAX bytes; NULL with a message
 * naming the file (what: "sidecar", ...; may be NULL) and *err (may be NULL) set to
 * TORSIO_TRACE_ERR_IO or _JSON. */
cJSON *trace_load_json(const char *path, const char *what, int *err, char *msg, size_t msg_len);

/* Message for an audio file libsndfile cannot open: missing (errno), a directory, a WAV header
 * whose sample rate or channel count is invalid, else libsndfile's reason. */
void trace_snd_open_error(const char *path, char *msg, size_t len);

/* Tests only: the function the commit uses to put each temporary in place (NULL: rename). */
void trace_set_rename_hook(int (*fn)(const char *, const char *));

/* Tests only: the allocator of the CSV reader (its buffers and libcsv's; NULL: realloc). */
void trace_set_alloc_hook(void *(*fn)(void *, size_t));

#endif
