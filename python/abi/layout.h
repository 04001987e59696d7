/* The layout tables of python/abi/layout.c (detector and modes headers) and trace_layout.c (trace
 * and recording headers): one row per field ("struct.field", offset, size) and one per struct
 * ("struct", its size in both columns), as this compiler laid them out. The Python binding
 * (python/torsio/_lib.py) mirrors the structs with ctypes and compares every row before it calls
 * the library, so a header change it does not follow fails loudly instead of misreading memory. */
#ifndef TORSIO_PY_LAYOUT_H
#define TORSIO_PY_LAYOUT_H

#include <stddef.h>

typedef struct torsio_py_field {
    const char *name;
    size_t offset; /* [bytes] from the struct's start; for a struct row: its size */
    size_t size;   /* [bytes] */
} torsio_py_field;

#define FIELD(T, f) #T "." #f, offsetof(T, f), sizeof(((T *)0)->f)
#define STRUCT(T)   #T, sizeof(T), sizeof(T)

/* Defines the exported accessor FN of the static table TABLE: the table and its length, valid
 * for the library's lifetime. */
#define TORSIO_PY_LAYOUT_ACCESSOR(FN, TABLE)                                                       \
    const torsio_py_field *FN(size_t *n);                                                          \
    const torsio_py_field *FN(size_t *n)                                                           \
    {                                                                                              \
        if (n)                                                                                     \
            *n = sizeof TABLE / sizeof TABLE[0];                                                   \
        return TABLE;                                                                              \
    }

#endif
