"""The C libraries through ctypes: the detector (libtorsio_detect.so) and the trace format
(libtorsio_trace.so): finding them, their struct layouts, function prototypes and errors.

The ctypes structures below mirror detect/include/torsio/detect.h and modes.h, and
trace/include/torsio/trace.h and recording.h. Each shared library carries a table of the layouts
its compiler used (python/abi/layout.c ``torsio_py_layout``, python/abi/trace_layout.c
``torsio_py_trace_layout``); ``load()`` and ``load_trace()`` compare every mirrored field's offset
and size with it before anything else is called, so a header change this module has not followed
raises ``LayoutError`` instead of misreading memory. ``torsio_drive`` is not mirrored: it is
handled as an opaque block of the size the table gives, filled and read by the library's own
functions.
"""

import ctypes
import os
import pathlib
import threading

__all__ = ["TorsioError", "LayoutError", "load", "load_trace", "find_library", "planner_lock"]

LIBNAME = "libtorsio_detect.so"
TRACE_LIBNAME = "libtorsio_trace.so"


class TorsioError(Exception):
    """An error reported by the torsio library or program; ``str()`` is its message.

    ``code`` is the library's error code (``torsio_detect_err`` or ``torsio_drive_err``) when
    there is one, else None.
    """

    def __init__(self, message, code=None):
        super().__init__(message)
        self.code = code


class LayoutError(TorsioError):
    """The binding's idea of a C struct differs from the library's: rebuild or update both."""


# ---- struct mirrors (field order and types as in the headers) -------------------------------

NDOF = 5  # enum torsio_dof: R, G, HS, Wl, Wr
NELEM = 4  # enum torsio_elem: gear, clutch_r, clutch_l, axle
MODES_MAX = 8  # TORSIO_MODES_MAX
MAX_LINES = 8  # TORSIO_DETECT_MAX_LINES


class DetectConfig(ctypes.Structure):
    _fields_ = [
        ("sample_rate", ctypes.c_double),
        ("inputs", ctypes.c_uint),
        ("drive", ctypes.c_void_p),
        ("band_lo", ctypes.c_double),
        ("band_hi", ctypes.c_double),
        ("false_alarm_per_h", ctypes.c_double),
        ("min_amp_A", ctypes.c_double),
        ("min_axle_kNm", ctypes.c_double),
        ("min_duration", ctypes.c_double),
        ("range_A", ctypes.c_double),
        ("n_lines", ctypes.c_int),
        ("lines_hz", ctypes.c_double * MAX_LINES),
    ]


class Event(ctypes.Structure):
    _fields_ = [
        ("id", ctypes.c_uint64),
        ("kind", ctypes.c_int),
        ("phase", ctypes.c_int),
        ("start", ctypes.c_int64),
        ("end", ctypes.c_int64),
        ("onset", ctypes.c_int64),
        ("freq_hz", ctypes.c_double),
        ("amp_A", ctypes.c_double),
        ("axle_kNm", ctypes.c_double),
        ("zeta", ctypes.c_double),
        ("growth_per_s", ctypes.c_double),
        ("confidence", ctypes.c_double),
        ("detail", ctypes.c_uint),
    ]


class Track(ctypes.Structure):
    _fields_ = [
        ("freq_hz", ctypes.c_double),
        ("amp_A", ctypes.c_double),
        ("axle_kNm", ctypes.c_double),
        ("zeta", ctypes.c_double),
        ("noise_A", ctypes.c_double),
        ("slip_stat", ctypes.c_double),
        ("torsion_stat", ctypes.c_double),
        ("flags", ctypes.c_uint),
        ("growth_per_s", ctypes.c_double),
        ("contact_d", ctypes.c_double),
        ("fft_peak_hz", ctypes.c_double),
        ("line", ctypes.c_int),
        ("transient", ctypes.c_int),
    ]


class InputStats(ctypes.Structure):
    _fields_ = [
        ("frames", ctypes.c_uint64),
        ("nonfinite", ctypes.c_uint64),
        ("out_of_range", ctypes.c_uint64),
        ("gaps", ctypes.c_uint64),
        ("spikes", ctypes.c_uint64),
    ]


class Op(ctypes.Structure):
    _fields_ = [
        ("v0", ctypes.c_double),
        ("level", ctypes.c_double * 2),
        ("creep", ctypes.c_double * 2),
        ("damping_given", ctypes.c_int),
        ("d_w", ctypes.c_double * 2),
        ("electrical", ctypes.c_int),
    ]


class Mode(ctypes.Structure):
    _fields_ = [
        ("freq", ctypes.c_double),
        ("sigma", ctypes.c_double),
        ("zeta", ctypes.c_double),
        ("shape_abs", ctypes.c_double * NDOF),
        ("shape_arg", ctypes.c_double * NDOF),
        ("energy", ctypes.c_double * NELEM),
    ]


class Modes(ctypes.Structure):
    _fields_ = [
        ("n", ctypes.c_int),
        ("mode", Mode * MODES_MAX),
        ("wheelset", ctypes.c_int),
        ("d_w", ctypes.c_double * 2),
        ("rotor_per_axle", ctypes.c_double),
        ("iq_per_axle", ctypes.c_double),
    ]


MIRRORS = {
    "torsio_detect_config": DetectConfig,
    "torsio_event": Event,
    "torsio_detect_track": Track,
    "torsio_detect_input_stats": InputStats,
    "torsio_op": Op,
    "torsio_mode": Mode,
    "torsio_modes": Modes,
}



class TraceLabel(ctypes.Structure):
    _fields_ = [
        ("kind", ctypes.c_int),
        ("start", ctypes.c_double),
        ("end", ctypes.c_double),
        ("start_sample", ctypes.c_int64),
        ("end_sample", ctypes.c_int64),
    ]


NAME_LEN, UNIT_LEN = 32, 16  # char names[][32], units[][16]


class TraceStruct(ctypes.Structure):
    _fields_ = [
        ("fs", ctypes.c_double),
        ("frames", ctypes.c_int64),
        ("n_channels", ctypes.c_int),
        ("names", ctypes.POINTER(ctypes.c_char * NAME_LEN)),
        ("units", ctypes.POINTER(ctypes.c_char * UNIT_LEN)),
        ("data", ctypes.POINTER(ctypes.POINTER(ctypes.c_float))),
        ("n_labels", ctypes.c_int),
        ("labels", ctypes.POINTER(TraceLabel)),
        ("antislip_detect_time", ctypes.c_double),
        ("level_after", ctypes.c_double),
        ("peak_slip_velocity", ctypes.c_double),
        ("mode_freq", ctypes.c_double),
        ("peak_axle_amp", ctypes.c_double),
    ]
    # Rows of the table for pointed-to element sizes.
    _elements_ = {"names[0]": NAME_LEN, "units[0]": UNIT_LEN}


class RecOpts(ctypes.Structure):
    _fields_ = [
        ("rate", ctypes.c_double),
        ("scale", ctypes.c_double),
        ("raw_channels", ctypes.c_int),
        ("no_sidecar", ctypes.c_int),
    ]


TRACE_MIRRORS = {
    "torsio_trace": TraceStruct,
    "torsio_trace_label": TraceLabel,
    "torsio_rec_opts": RecOpts,
}


class _LayoutRow(ctypes.Structure):
    _fields_ = [("name", ctypes.c_char_p), ("offset", ctypes.c_size_t), ("size", ctypes.c_size_t)]


# ---- finding the library ---------------------------------------------------------------------

_here = pathlib.Path(__file__).resolve().parent


# name: (file, folder in a build tree, variable naming the file)
_LIBS = {
    "detect": (LIBNAME, "detect", "TORSIO_LIB"),
    "trace": (TRACE_LIBNAME, "python", "TORSIO_TRACE_LIB"),
}


def _candidates(which):
    """Where a library may be, in order: $TORSIO_LIB / $TORSIO_TRACE_LIB (a file),
    $TORSIO_BUILD_DIR, a copy bundled into the installed package, the build/ folder of the source
    tree this package sits in, then the system's search path."""
    fname, sub, var = _LIBS[which]
    env = os.environ.get(var)
    if env:
        yield pathlib.Path(env)
        return
    build = os.environ.get("TORSIO_BUILD_DIR")
    if build:
        yield pathlib.Path(build) / sub / fname
    yield _here / fname
    yield _here.parent.parent / "build" / sub / fname
    yield None  # the dynamic linker's own search (LD_LIBRARY_PATH, ldconfig)


def find_library(which="detect"):
    """Path of the library ("detect" or "trace") that ``load()``/``load_trace()`` would open,
    or None if only the dynamic linker's search is left."""
    for c in _candidates(which):
        if c is None or c.is_file():
            return c
    return None


# ---- loading ---------------------------------------------------------------------------------

_lib = None
_trace_lib = None
_lock = threading.Lock()
# FFTW's planner is not thread-safe and ctypes releases the GIL during calls: every call that
# plans or destroys plans (create, clone, destroy) holds this lock.
planner_lock = threading.Lock()


def read_layout(lib, fn_name="torsio_py_layout"):
    """The library's layout table as {name: (offset, size)}."""
    n = ctypes.c_size_t(0)
    fn = getattr(lib, fn_name)
    fn.argtypes = [ctypes.POINTER(ctypes.c_size_t)]
    fn.restype = ctypes.POINTER(_LayoutRow)
    rows = fn(ctypes.byref(n))
    return {rows[i].name.decode(): (rows[i].offset, rows[i].size) for i in range(n.value)}


def layout_mismatches(table, mirrors=None, opaque=("torsio_drive",)):
    """Differences between the ctypes mirrors (default: the detector's) and a library's table,
    as readable strings (empty when they agree)."""
    bad = []
    mirrors = MIRRORS if mirrors is None else mirrors
    for sname, cls in mirrors.items():
        if sname not in table:
            bad.append(f"{sname}: not in the library's layout table")
            continue
        if table[sname][0] != ctypes.sizeof(cls):
            bad.append(f"sizeof({sname}) is {table[sname][0]} in C, {ctypes.sizeof(cls)} here")
        for fname, _ in cls._fields_:
            key = f"{sname}.{fname}"
            desc = getattr(cls, fname)
            if key not in table:
                bad.append(f"{key}: not in the library's layout table")
            elif table[key] != (desc.offset, desc.size):
                bad.append(
                    f"{key}: offset/size {table[key][0]}/{table[key][1]} in C, "
                    f"{desc.offset}/{desc.size} here"
                )
        elements = getattr(cls, "_elements_", {})
        for el, size in elements.items():
            key = f"{sname}.{el}"
            if key not in table or table[key][1] != size:
                got = table[key][1] if key in table else "absent"
                bad.append(f"{key}: element size {got} in C, {size} here")
        # A field the C side has and the mirror lacks.
        known = {f"{sname}.{f}" for f, _ in cls._fields_}
        known |= {f"{sname}.{el}" for el in elements}
        for key in table:
            if key.startswith(sname + ".") and key not in known:
                bad.append(f"{key}: in C, missing here")
    for sname in opaque:
        if sname not in table:
            bad.append(f"{sname}: not in the library's layout table")
    return bad


def _prototypes(lib):
    c = ctypes
    P = c.POINTER
    protos = {
        "torsio_detect_strerror": (c.c_char_p, [c.c_int]),
        "torsio_detect_config_default": (None, [P(DetectConfig)]),
        "torsio_detect_create": (c.c_void_p, [P(DetectConfig), P(c.c_int)]),
        "torsio_detect_process": (
            c.c_int,
            [c.c_void_p, P(c.c_float), c.c_size_t, P(Event), c.c_size_t, P(c.c_size_t)],
        ),
        "torsio_detect_flush": (c.c_int, [c.c_void_p, P(Event), c.c_size_t, P(c.c_size_t)]),
        "torsio_detect_reset": (None, [c.c_void_p]),
        "torsio_detect_clone": (c.c_void_p, [c.c_void_p]),
        "torsio_detect_destroy": (None, [c.c_void_p]),
        "torsio_detect_overflow": (c.c_uint64, [c.c_void_p]),
        "torsio_detect_position": (c.c_int64, [c.c_void_p]),
        "torsio_detect_warmup": (c.c_int64, [c.c_void_p]),
        "torsio_detect_state_bytes": (c.c_size_t, [c.c_void_p]),
        "torsio_detect_get_track": (c.c_int, [c.c_void_p, P(Track)]),
        "torsio_detect_get_input_stats": (c.c_int, [c.c_void_p, P(InputStats)]),
        "torsio_detect_band": (
            c.c_int,
            [c.c_void_p, P(c.c_double), P(c.c_double), P(c.c_double)],
        ),
        "torsio_drive_strerror": (c.c_char_p, [c.c_int]),
        "torsio_drive_load": (c.c_int, [c.c_char_p, c.c_void_p, c.c_char_p, c.c_size_t]),
        "torsio_drive_from_json": (c.c_int, [c.c_char_p, c.c_void_p, c.c_char_p, c.c_size_t]),
        "torsio_drive_default": (None, [c.c_void_p]),
        "torsio_drive_to_json": (c.c_void_p, [c.c_void_p]),
        "torsio_op_free": (None, [P(Op)]),
        "torsio_modes_compute": (
            c.c_int,
            [c.c_void_p, P(Op), P(Modes), c.c_char_p, c.c_size_t],
        ),
        "torsio_modes_current_at": (
            c.c_double,
            [c.c_void_p, P(Modes), c.c_double, c.c_double, P(c.c_double)],
        ),
        "torsio_modes_current_at_f1": (
            c.c_double,
            [c.c_void_p, P(Modes), c.c_double, P(c.c_double)],
        ),
        "torsio_drive_id_rated": (c.c_double, [c.c_void_p]),
        "torsio_drive_voltage_limit_hz": (c.c_double, [c.c_void_p, c.c_double, c.c_double]),
        "torsio_modes_current_at_f1_iq": (
            c.c_double,
            [c.c_void_p, P(Modes), c.c_double, c.c_double, P(c.c_double)],
        ),
        "torsio_modes_least_current": (
            c.c_double,
            [c.c_void_p, P(Modes), c.c_double, c.c_double, P(c.c_double), P(c.c_double)],
        ),
        "torsio_drive_fw_refs": (
            c.c_int,
            [c.c_void_p, c.c_double, c.c_double, P(c.c_double), P(c.c_double), P(c.c_double)],
        ),
        "torsio_drive_fw_id_at_f1": (c.c_double, [c.c_void_p, c.c_double, c.c_double, P(c.c_double)]),
        "torsio_drive_fw_onset_hz": (c.c_double, [c.c_void_p, c.c_double]),
        "torsio_drive_torque_avail": (c.c_double, [c.c_void_p, c.c_double]),
        "torsio_drive_top_speed": (c.c_double, [c.c_void_p]),
    }
    for name, (res, args) in protos.items():
        fn = getattr(lib, name)
        fn.restype = res
        fn.argtypes = args


def _open(which, layout_fn, mirrors, opaque):
    path = find_library(which)
    fname = _LIBS[which][0]
    try:
        lib = ctypes.CDLL(str(path) if path else fname)
    except OSError as e:
        raise TorsioError(
            f"cannot load {fname} ({e}); build torsio first (./run build) or point "
            f"TORSIO_BUILD_DIR at a build folder or {_LIBS[which][2]} at the library"
        ) from None
    if not hasattr(lib, layout_fn):
        raise LayoutError(
            f"{path or fname} has no layout table ({layout_fn}): not the library this package "
            "was written for"
        )
    bad = layout_mismatches(read_layout(lib, layout_fn), mirrors, opaque)
    if bad:
        raise LayoutError(
            f"{path or fname}: the C structs differ from this binding's: " + "; ".join(bad)
        )
    lib.path = path
    return lib


def load():
    """Open the detector library once, check its struct layouts, set the prototypes; returns
    the CDLL. Raises TorsioError if it cannot be found or opened, LayoutError if the layouts
    differ."""
    global _lib
    with _lock:
        if _lib is None:
            lib = _open("detect", "torsio_py_layout", MIRRORS, ("torsio_drive",))
            _prototypes(lib)
            _lib = lib
        return _lib


def load_trace():
    """The same for the trace library (libtorsio_trace.so)."""
    global _trace_lib
    with _lock:
        if _trace_lib is None:
            lib = _open("trace", "torsio_py_trace_layout", TRACE_MIRRORS, ())
            _trace_prototypes(lib)
            _trace_lib = lib
        return _trace_lib


def _trace_prototypes(lib):
    c = ctypes
    P = c.POINTER
    protos = {
        "torsio_trace_strerror": (c.c_char_p, [c.c_int]),
        "torsio_trace_sidecar_path": (c.c_int, [c.c_char_p, c.c_char_p, c.c_size_t]),
        "torsio_trace_read": (c.c_int, [c.c_char_p, P(P(TraceStruct)), c.c_char_p, c.c_size_t]),
        "torsio_trace_free": (None, [P(TraceStruct)]),
        "torsio_rec_open": (c.c_void_p, [c.c_char_p, P(RecOpts), c.c_char_p, c.c_size_t]),
        "torsio_rec_close": (None, [c.c_void_p]),
        "torsio_rec_nchan": (c.c_int, [c.c_void_p]),
        "torsio_rec_chan_name": (c.c_char_p, [c.c_void_p, c.c_int]),
        "torsio_rec_rate": (c.c_double, [c.c_void_p]),
        "torsio_rec_frames": (c.c_int64, [c.c_void_p]),
        "torsio_rec_format": (c.c_char_p, [c.c_void_p]),
        "torsio_rec_t0": (c.c_double, [c.c_void_p]),
        "torsio_rec_read": (c.c_long, [c.c_void_p, P(c.c_float), c.c_size_t, c.c_char_p, c.c_size_t]),
    }
    for name, (res, args) in protos.items():
        fn = getattr(lib, name)
        fn.restype = res
        fn.argtypes = args


def drive_buffer(lib, drive):
    """A filled torsio_drive (opaque bytes) from None (the embedded default), "default" or
    "worn", a path to a drive JSON file, a dict or JSON text of a drive description, or a Trace
    (the drive its sidecar records). Raises TorsioError with the library's message."""
    import json

    if drive is not None and hasattr(drive, "meta") and isinstance(drive.meta, dict):
        if not isinstance(drive.meta.get("drive"), dict):
            raise TorsioError("the trace's sidecar records no drive")
        drive = drive.meta["drive"]
    buf = ctypes.create_string_buffer(read_layout(lib)["torsio_drive"][0])
    msg = ctypes.create_string_buffer(512)
    if drive is None:
        lib.torsio_drive_default(buf)
        return buf
    if isinstance(drive, dict):
        rc = lib.torsio_drive_from_json(json.dumps(drive).encode(), buf, msg, len(msg))
        where = "drive"
    elif isinstance(drive, str) and drive.lstrip().startswith("{"):
        rc = lib.torsio_drive_from_json(drive.encode(), buf, msg, len(msg))
        where = "drive"
    elif isinstance(drive, (str, os.PathLike)):
        rc = lib.torsio_drive_load(os.fsencode(drive), buf, msg, len(msg))
        where = f"drive {os.fspath(drive)}"
    else:
        raise TypeError(
            "drive must be None, 'default', 'worn', a path, a dict, JSON text or a Trace, "
            f"not {type(drive).__name__}"
        )
    if rc != 0:
        text = msg.value.decode(errors="replace") or lib.torsio_drive_strerror(rc).decode()
        raise TorsioError(f"{where}: {text}", code=rc)
    return buf


def detect_strerror(lib, code):
    return lib.torsio_detect_strerror(code).decode()
