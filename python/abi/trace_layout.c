/* Struct layouts of the trace library's public headers (torsio/trace.h, torsio/recording.h) as
 * this compiler laid them out, for the Python reader (python/torsio/_lib.py), which mirrors them
 * with ctypes and compares field by field before it calls anything: see layout.c. Built into
 * libtorsio_trace.so only. */
#include <stddef.h>

#include "torsio/recording.h"
#include "torsio/trace.h"

typedef struct torsio_py_field {
    const char *name;
    size_t offset; /* [bytes] from the struct's start; for a struct row: its size */
    size_t size;   /* [bytes] */
} torsio_py_field;

#define FIELD(T, f) #T "." #f, offsetof(T, f), sizeof(((T *)0)->f)
#define STRUCT(T)   #T, sizeof(T), sizeof(T)

static const torsio_py_field layout[] = {
    {STRUCT(torsio_trace)},
    {FIELD(torsio_trace, fs)},
    {FIELD(torsio_trace, frames)},
    {FIELD(torsio_trace, n_channels)},
    {FIELD(torsio_trace, names)},
    {FIELD(torsio_trace, units)},
    {FIELD(torsio_trace, data)},
    {FIELD(torsio_trace, n_labels)},
    {FIELD(torsio_trace, labels)},
    {FIELD(torsio_trace, antislip_detect_time)},
    {FIELD(torsio_trace, level_after)},
    {FIELD(torsio_trace, peak_slip_velocity)},
    {FIELD(torsio_trace, mode_freq)},
    {FIELD(torsio_trace, peak_axle_amp)},
    {STRUCT(torsio_trace_label)},
    {FIELD(torsio_trace_label, kind)},
    {FIELD(torsio_trace_label, start)},
    {FIELD(torsio_trace_label, end)},
    {FIELD(torsio_trace_label, start_sample)},
    {FIELD(torsio_trace_label, end_sample)},
    {STRUCT(torsio_rec_opts)},
    {FIELD(torsio_rec_opts, rate)},
    {FIELD(torsio_rec_opts, scale)},
    {FIELD(torsio_rec_opts, raw_channels)},
    {FIELD(torsio_rec_opts, no_sidecar)},
    /* The element sizes of names[] and units[] (char[32], char[16]). */
    {"torsio_trace.names[0]", 0, sizeof(((torsio_trace *)0)->names[0])},
    {"torsio_trace.units[0]", 0, sizeof(((torsio_trace *)0)->units[0])},
};

/* The table above and its length; valid for the library's lifetime. */
const torsio_py_field *torsio_py_trace_layout(size_t *n);

const torsio_py_field *torsio_py_trace_layout(size_t *n)
{
    if (n)
        *n = sizeof layout / sizeof layout[0];
    return layout;
}
