/* Internal helpers shared by the datasets/ sources (not installed). */
#ifndef TORSIO_DS_INTERNAL_H
#define TORSIO_DS_INTERNAL_H

#include "torsio/datasets.h"

#include <cjson/cJSON.h>
#include <stddef.h>

void ds_msg(char *msg, size_t len, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* SHA-256 of a buffer as 64 hex digits + NUL. */
void ds_sha256_mem(const void *data, size_t len, char hex[65]);
/* Read a whole file into a NUL-terminated malloc'd buffer; 0 or -1 with errno. */
int ds_read_text(const char *path, char **text, size_t *len);
/* Write text to path through "<path>.tmp.<pid>" + fsync + rename; 0 or -1 with errno. */
int ds_write_atomic(const char *path, const char *text, size_t len);
/* Parse a manifest file; NULL with msg on failure (checks format and version). */
cJSON *ds_manifest_load(const char *dir, char *msg, size_t len);
/* The manifest text for entries (sorted by index; referenced, not taken). shard_n 1: whole. */
char *ds_manifest_render(const char *name, const char *sha, int64_t count, int shard_k, int shard_n,
                         cJSON *const *entries, int64_t n);
/* 1 if a file name is a temporary left by an interrupted writer. */
int ds_is_temp_name(const char *name);

#endif
