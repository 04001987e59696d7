/* Strict JSON (json_strict.h): cJSON_ParseWithLengthOpts does the parsing; this adds the checks
 * around it. Nesting is measured by a scan of brackets outside strings up to where cJSON
 * stopped (cJSON gives up at CJSON_NESTING_LIMIT with the same error as for a syntax error), and
 * duplicate keys by a walk of the finished tree (cJSON keeps both members). */
#define _POSIX_C_SOURCE 200809L
#include "json_strict.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static void jmsg(char *msg, size_t len, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void jmsg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || !len)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

/* "line L, column C (byte B)" of offset off, into out. */
static void where(const char *text, size_t off, char *out, size_t len)
{
    long line = 1, col = 1;
    for (size_t k = 0; k < off; k++) {
        if (text[k] == '\n') {
            line++;
            col = 1;
        } else {
            col++;
        }
    }
    snprintf(out, len, "line %ld, column %ld (byte %zu)", line, col, off);
}

/* Up to 12 characters of text from off for a message, each control character (a newline
 * above all) as a space, so that the message stays on one line. */
static void near_text(const char *text, size_t len, size_t off, char *out)
{
    size_t n = 0;
    for (; n < 12 && off + n < len; n++) {
        unsigned char c = (unsigned char)text[off + n];
        out[n] = c < 0x20 || c == 0x7f ? ' ' : (char)c;
    }
    out[n] = '\0';
}

/* One pass over text[0, end) outside strings: the deepest bracket nesting (returned) and the
 * offset of the first trailing comma (a ',' followed, after white space, by '}' or ']'; *comma,
 * end if there is none). cJSON reports a trailing comma where it gave up, which can be the end
 * of the text, far from the comma. */
static int scan_upto(const char *text, size_t end, size_t *comma)
{
    int d = 0, dmax = 0, in_str = 0;
    *comma = end;
    for (size_t k = 0; k < end; k++) {
        char c = text[k];
        if (in_str) {
            if (c == '\\')
                k++;
            else if (c == '"')
                in_str = 0;
        } else if (c == '"') {
            in_str = 1;
        } else if (c == '[' || c == '{') {
            if (++d > dmax)
                dmax = d;
        } else if (c == ']' || c == '}') {
            d--;
        } else if (c == ',' && *comma == end) {
            size_t j = k + 1; /* text need not end in a NUL: no strspn */
            while (j < end &&
                   (text[j] == ' ' || text[j] == '\t' || text[j] == '\r' || text[j] == '\n'))
                j++;
            if (j < end && (text[j] == '}' || text[j] == ']'))
                *comma = k;
        }
    }
    return dmax;
}

/* First duplicate member name in the tree, with its path, into out; 1 if found. */
static int find_dup(const cJSON *node, char *path, size_t cap, size_t used)
{
    for (const cJSON *c = node ? node->child : NULL; c; c = c->next) {
        size_t u = used;
        if (cJSON_IsObject(node) && c->string) {
            for (const cJSON *p = node->child; p != c; p = p->next)
                if (p->string && strcmp(p->string, c->string) == 0) {
                    snprintf(path + used, cap - used, "%s%s", used ? "." : "", c->string);
                    return 1;
                }
            int n = snprintf(path + used, cap - used, "%s%s", used ? "." : "", c->string);
            u = n < 0 || used + (size_t)n >= cap ? cap - 1 : used + (size_t)n;
        }
        if ((cJSON_IsObject(c) || cJSON_IsArray(c)) && find_dup(c, path, cap, u))
            return 1;
        path[used] = '\0';
    }
    return 0;
}

cJSON *torsio_json_strict_parse(const char *text, size_t len, char *msg, size_t msg_len)
{
    char at[96];
    if (!text) {
        jmsg(msg, msg_len, "no JSON text");
        return NULL;
    }
    const char *nul = memchr(text, '\0', len);
    if (nul) {
        where(text, (size_t)(nul - text), at, sizeof at);
        jmsg(msg, msg_len, "NUL byte at %s: not JSON text", at);
        return NULL;
    }
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(text, len, &end, 0);
    if (!root) {
        const char *e = cJSON_GetErrorPtr();
        size_t off = e && e >= text && e <= text + len ? (size_t)(e - text) : 0;
        size_t comma;
        int depth = scan_upto(text, off < len ? off + 1 : len, &comma);
        char near[16];
        where(text, off, at, sizeof at);
        if (depth > TORSIO_JSON_MAX_DEPTH) {
            jmsg(msg, msg_len, "nested too deeply (more than %d levels) at %s",
                 TORSIO_JSON_MAX_DEPTH, at);
        } else if (comma < len && comma <= off) {
            where(text, comma, at, sizeof at);
            jmsg(msg, msg_len,
                 "malformed JSON: a comma before a closing bracket at %s (JSON has no trailing "
                 "commas)",
                 at);
        } else if (off + strspn(text + off, " \t\r\n") >= len) {
            jmsg(msg, msg_len, "malformed JSON: the text ends inside a value at %s", at);
        } else {
            near_text(text, len, off, near);
            jmsg(msg, msg_len, "malformed JSON at %s, near '%s'", at, near);
        }
        return NULL;
    }
    size_t off = end ? (size_t)(end - text) : len;
    while (off < len &&
           (text[off] == ' ' || text[off] == '\t' || text[off] == '\n' || text[off] == '\r'))
        off++;
    if (off < len) {
        where(text, off, at, sizeof at);
        char c = text[off], near[16];
        near_text(text, len, off, near);
        jmsg(msg, msg_len, "%s at %s, near '%s'",
             c == '{' || c == '[' || c == '"' || c == '-' || (c >= '0' && c <= '9')
                 ? "a second JSON value after the first"
                 : "text after the JSON value",
             at, near);
        cJSON_Delete(root);
        return NULL;
    }
    char path[512] = "";
    if (find_dup(root, path, sizeof path, 0)) {
        jmsg(msg, msg_len, "duplicate key \"%s\"", path);
        cJSON_Delete(root);
        return NULL;
    }
    return root;
}

char *torsio_json_strict_read_file(const char *path, size_t max_bytes, size_t *len, char *msg,
                                   size_t msg_len)
{
    if (!path || !len) {
        jmsg(msg, msg_len, "NULL argument");
        return NULL;
    }
    FILE *f = fopen(path, "rb");
    if (!f) {
        jmsg(msg, msg_len, "%s: %s", path, strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        jmsg(msg, msg_len, "%s is a directory, not a JSON file", path);
        return NULL;
    }
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    for (;;) {
        if (!buf) {
            fclose(f);
            jmsg(msg, msg_len, "%s: out of memory", path);
            return NULL;
        }
        if (n + 1 >= cap) {
            if (cap > max_bytes) {
                free(buf);
                fclose(f);
                jmsg(msg, msg_len, "%s: larger than %zu bytes, not a JSON file of ours", path,
                     max_bytes);
                return NULL;
            }
            char *nb = realloc(buf, cap * 2);
            if (!nb)
                free(buf);
            buf = nb;
            cap *= 2;
            continue;
        }
        size_t got = fread(buf + n, 1, cap - 1 - n, f);
        n += got;
        if (got == 0)
            break;
    }
    if (ferror(f)) {
        int e = errno;
        free(buf);
        fclose(f);
        jmsg(msg, msg_len, "%s: read error: %s", path, strerror(e));
        return NULL;
    }
    fclose(f);
    if (n > max_bytes) {
        free(buf);
        jmsg(msg, msg_len, "%s: larger than %zu bytes, not a JSON file of ours", path, max_bytes);
        return NULL;
    }
    buf[n] = '\0';
    *len = n;
    return buf;
}
