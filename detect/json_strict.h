/* Strict JSON on top of cJSON (internal to the torsio libraries, not installed): exactly one JSON
 * value, with errors cJSON accepts or reports vaguely turned into messages that say what is wrong
 * and where: a NUL byte, text or a second value after the first, a duplicate key (named by its
 * path, e.g. "adhesion.left"), nesting beyond cJSON's limit ("nested too deeply"), and a file that
 * is a directory or too large. Used by the drive (detect/drive.c), the scenario (sim/scenario.c)
 * and the trace sidecar reader (trace/), which compiles its own copy under other names because
 * the trace library does not link detect/. */
#ifndef TORSIO_JSON_STRICT_H
#define TORSIO_JSON_STRICT_H

#include <cjson/cJSON.h>
#include <stddef.h>

#ifdef TORSIO_JSON_STRICT_TRACE
#define torsio_json_strict_parse     trace_json_strict_parse
#define torsio_json_strict_read_file trace_json_strict_read_file
#endif

#define TORSIO_JSON_MAX_DEPTH CJSON_NESTING_LIMIT /* deepest nesting accepted (cJSON's limit) */

/* Parse len bytes of text as one JSON value. Returns the tree (free with cJSON_Delete) or NULL
 * with a message in msg (msg_len bytes, may be NULL) that begins with what is wrong and gives the
 * line, column and byte offset (0-based) where it is. text need not be NUL-terminated. */
cJSON *torsio_json_strict_parse(const char *text, size_t len, char *msg, size_t msg_len);

/* Read a whole file of at most max_bytes bytes. Returns a NUL-terminated malloc'd buffer (its
 * length in *len, NUL bytes inside are left for the parser to report) or NULL with a message
 * naming the file: cannot open (errno text), a directory, larger than max_bytes, a read error
 * (errno text), out of memory. */
char *torsio_json_strict_read_file(const char *path, size_t max_bytes, size_t *len, char *msg,
                                   size_t msg_len);

#endif
