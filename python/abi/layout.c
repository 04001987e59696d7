/* Struct layouts of the public detector and modes headers as this compiler laid them out, for the
 * Python binding (python/torsio/_lib.py). The binding mirrors the structs with ctypes; before it
 * uses the library it compares every field's offset and size, and each struct's size, with the
 * table below. A header change that the binding does not follow then fails loudly (at import and
 * in tests/python) instead of silently misreading memory. Built into libtorsio_detect.so only;
 * the static library that a drive controller embeds does not carry it. */
#include <stddef.h>

#include "torsio/detect.h"
#include "torsio/drive.h"
#include "torsio/modes.h"

/* One row per field ("struct.field") and one per struct ("struct", size in both columns). */
typedef struct torsio_py_field {
    const char *name;
    size_t offset; /* [bytes] from the struct's start; for a struct row: its size */
    size_t size;   /* [bytes] */
} torsio_py_field;

#define FIELD(T, f) #T "." #f, offsetof(T, f), sizeof(((T *)0)->f)
#define STRUCT(T)   #T, sizeof(T), sizeof(T)

static const torsio_py_field layout[] = {
    {STRUCT(torsio_drive)},
    {FIELD(torsio_drive, name)},
    {STRUCT(torsio_detect_config)},
    {FIELD(torsio_detect_config, sample_rate)},
    {FIELD(torsio_detect_config, inputs)},
    {FIELD(torsio_detect_config, drive)},
    {FIELD(torsio_detect_config, band_lo)},
    {FIELD(torsio_detect_config, band_hi)},
    {FIELD(torsio_detect_config, false_alarm_per_h)},
    {FIELD(torsio_detect_config, min_amp_A)},
    {FIELD(torsio_detect_config, min_axle_kNm)},
    {FIELD(torsio_detect_config, min_duration)},
    {FIELD(torsio_detect_config, range_A)},
    {FIELD(torsio_detect_config, n_lines)},
    {FIELD(torsio_detect_config, lines_hz)},
    {STRUCT(torsio_event)},
    {FIELD(torsio_event, id)},
    {FIELD(torsio_event, kind)},
    {FIELD(torsio_event, phase)},
    {FIELD(torsio_event, start)},
    {FIELD(torsio_event, end)},
    {FIELD(torsio_event, onset)},
    {FIELD(torsio_event, freq_hz)},
    {FIELD(torsio_event, amp_A)},
    {FIELD(torsio_event, axle_kNm)},
    {FIELD(torsio_event, zeta)},
    {FIELD(torsio_event, growth_per_s)},
    {FIELD(torsio_event, confidence)},
    {FIELD(torsio_event, detail)},
    {STRUCT(torsio_detect_input_stats)},
    {FIELD(torsio_detect_input_stats, frames)},
    {FIELD(torsio_detect_input_stats, nonfinite)},
    {FIELD(torsio_detect_input_stats, out_of_range)},
    {FIELD(torsio_detect_input_stats, gaps)},
    {FIELD(torsio_detect_input_stats, spikes)},
    {STRUCT(torsio_detect_track)},
    {FIELD(torsio_detect_track, freq_hz)},
    {FIELD(torsio_detect_track, amp_A)},
    {FIELD(torsio_detect_track, axle_kNm)},
    {FIELD(torsio_detect_track, zeta)},
    {FIELD(torsio_detect_track, noise_A)},
    {FIELD(torsio_detect_track, slip_stat)},
    {FIELD(torsio_detect_track, torsion_stat)},
    {FIELD(torsio_detect_track, flags)},
    {FIELD(torsio_detect_track, growth_per_s)},
    {FIELD(torsio_detect_track, contact_d)},
    {FIELD(torsio_detect_track, fft_peak_hz)},
    {FIELD(torsio_detect_track, line)},
    {FIELD(torsio_detect_track, transient)},
    {STRUCT(torsio_op)},
    {FIELD(torsio_op, v0)},
    {FIELD(torsio_op, level)},
    {FIELD(torsio_op, creep)},
    {FIELD(torsio_op, damping_given)},
    {FIELD(torsio_op, d_w)},
    {FIELD(torsio_op, electrical)},
    {STRUCT(torsio_mode)},
    {FIELD(torsio_mode, freq)},
    {FIELD(torsio_mode, sigma)},
    {FIELD(torsio_mode, zeta)},
    {FIELD(torsio_mode, shape_abs)},
    {FIELD(torsio_mode, shape_arg)},
    {FIELD(torsio_mode, energy)},
    {STRUCT(torsio_modes)},
    {FIELD(torsio_modes, n)},
    {FIELD(torsio_modes, mode)},
    {FIELD(torsio_modes, wheelset)},
    {FIELD(torsio_modes, d_w)},
    {FIELD(torsio_modes, rotor_per_axle)},
    {FIELD(torsio_modes, iq_per_axle)},
};

/* The table above and its length; the pointer stays valid for the library's lifetime. */
const torsio_py_field *torsio_py_layout(size_t *n);

const torsio_py_field *torsio_py_layout(size_t *n)
{
    if (n)
        *n = sizeof layout / sizeof layout[0];
    return layout;
}
