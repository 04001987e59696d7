/* Internal helpers of the trace library (not installed): messages and suffix tests shared by the
 * trace writer/reader (trace.c) and the recording readers (recording.c). */
#ifndef TORSIO_TRACE_INTERNAL_H
#define TORSIO_TRACE_INTERNAL_H

#include "torsio/recording.h"
#include "torsio/trace.h"

#include <stddef.h>

#ifndef TORSIO_TRACE_VERSION
#define TORSIO_TRACE_VERSION "unknown"
#endif

/* snprintf into msg (len bytes) if msg is not NULL. */
void trace_msg(char *msg, size_t len, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* 1 if name ends with suffix (case-insensitive). */
int trace_has_suffix(const char *name, const char *suffix);

#endif
