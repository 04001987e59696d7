/* Struct layouts of the trace library's public headers (torsio/trace.h, torsio/recording.h), for
 * the Python reader (layout.h says how they are used). Built into libtorsio_trace.so only. */
#include "layout.h"

#include "torsio/recording.h"
#include "torsio/trace.h"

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

TORSIO_PY_LAYOUT_ACCESSOR(torsio_py_trace_layout, layout)
