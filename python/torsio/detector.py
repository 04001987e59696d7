"""torsio.Detector: the streaming detector of libtorsio_detect (detect/include/torsio/detect.h)
through ctypes. Nothing is computed here: samples go to torsio_detect_process as float32 frames
and its events come back as a numpy structured array."""

import ctypes
import threading

import numpy as np

from . import _lib
from ._lib import TorsioError

__all__ = ["Detector", "EVENT_DTYPE", "INPUTS"]

# Input names, in the order of the TORSIO_IN_* bits (frames hold them in this order).
INPUTS = ("i1q", "i1d", "i1q_ref", "i1d_ref")
_BITS = {name: 1 << k for k, name in enumerate(INPUTS)}

ERR_NOMEM = 7  # TORSIO_DETECT_ERR_NOMEM: clone reports no code, only NULL
KINDS = {1: "torsion", 2: "slip", 3: "warning"}  # torsio_event_kind
PHASES = {1: "raised", 2: "cleared"}  # torsio_event_phase

EVENT_DTYPE = np.dtype(
    [
        ("id", "u8"),
        ("kind", "U8"),  # torsion | slip | warning
        ("phase", "U8"),  # raised | cleared
        ("start", "i8"),  # absolute sample index at which the flag was raised
        ("end", "i8"),  # ... at which it cleared, -1 while raised
        ("onset", "i8"),  # estimated change point, <= start
        ("freq_hz", "f8"),
        ("amp_A", "f8"),
        ("axle_kNm", "f8"),
        ("zeta", "f8"),
        ("growth_per_s", "f8"),
        ("confidence", "f8"),
        ("detail", "u4"),  # EVD_* bits
    ]
)

EVD_STATIONARY = 1 << 0  # torsion: one frequency and amplitude for > 2 s, no interference found
EVD_GAP = 1 << 1  # the flag was held over a gap (non-finite or out-of-range samples)
# torsion: a stationary in-band tone over the limit that nothing explains as interference, one
# event while it lasts (list its frequency in lines= to explain it)
EVD_UNEXPLAINED = 1 << 2
# torsion: the current loop was open (the drive at its voltage limit, a runaway slip) when the
# amplitude was taken: i1q's gain per kN m is not the model's, so axle_kNm is NaN
EVD_LOOP_OPEN = 1 << 3

# Frames per call to torsio_detect_process, and room for as many events: one event per frame is
# far above anything the detector reports (a few per second); overflow still raises.
CHUNK = 8192


# The C struct as a numpy dtype (offsets and size from the ctypes mirror, which _lib checks
# against the library), to read the event buffer without copying field by field in Python.
_RAW_DTYPE = np.dtype(
    {
        "names": [f for f, _ in _lib.Event._fields_],
        "formats": [np.dtype(t) for _, t in _lib.Event._fields_],
        "offsets": [getattr(_lib.Event, f).offset for f, _ in _lib.Event._fields_],
        "itemsize": ctypes.sizeof(_lib.Event),
    }
)


def _events(buf, n):
    raw = np.frombuffer(buf, _RAW_DTYPE, count=n)
    out = np.empty(n, EVENT_DTYPE)
    for name in EVENT_DTYPE.names:
        if name == "kind":
            out[name] = [KINDS.get(int(k), str(int(k))) for k in raw["kind"]]
        elif name == "phase":
            out[name] = [PHASES.get(int(k), str(int(k))) for k in raw["phase"]]
        else:
            out[name] = raw[name]
    return out


class Detector:
    """Streaming detector of wheel slip and wheelset torsional oscillation from i1q.

    drive: None (the embedded default drive), "default", "worn", a drive JSON file, a dict or
        JSON text of a drive description, or a Trace (the drive its sidecar records).
    rate: sample rate [Hz].
    inputs: the columns process() is given, by name, from "i1q" (required), "i1d", "i1q_ref",
        "i1d_ref"; any order.
    band: (lo, hi) wheelset band [Hz]; None: predicted from the drive.
    false_alarm_per_h, min_amp_A, min_axle_kNm, min_duration: as in torsio_detect_config; None
        keeps the library's default. Giving min_amp_A switches the axle-torque limit off and
        giving min_axle_kNm the amplitude limit, as `torsio detect --min-amp/--min-axle` do;
        give both to use the smaller.
    lines: frequencies [Hz] of known interference lines (supply harmonics and the like), which
        the detector explains and cancels; at most TORSIO_DETECT_MAX_LINES (8), each in
        (0, rate / 2) (as `torsio detect --lines`). A stationary tone over the limit in the band
        that is not listed and nothing else explains is flagged as one torsion event with the
        EVD_UNEXPLAINED (and EVD_STATIONARY) detail bits.
    Any other field of torsio_detect_config may be given by
        its name as a keyword, set as is (the library checks it).

    Errors (a bad drive, rate, band, ...) raise TorsioError carrying the library's message and
    code. The detector is not shared between threads without a lock of the caller's; process()
    on different detectors may run in parallel.
    """

    def __init__(
        self,
        drive=None,
        rate=5000.0,
        inputs=("i1q",),
        band=None,
        false_alarm_per_h=None,
        min_amp_A=None,
        min_axle_kNm=None,
        min_duration=None,
        lines=None,
        **config,
    ):
        self._h = None
        lib = _lib.load()
        self._lib = lib
        if isinstance(inputs, str):
            inputs = (inputs,)
        inputs = tuple(inputs)
        unknown = [x for x in inputs if x not in _BITS]
        if unknown or len(set(inputs)) != len(inputs):
            raise ValueError(f"inputs {inputs!r}: each one of {', '.join(INPUTS)}, once")
        if "i1q" not in inputs:
            raise ValueError("inputs must include i1q")
        self.inputs = inputs
        # Column permutation from the caller's order to the library's (bit) order.
        self._perm = sorted(range(len(inputs)), key=lambda k: _BITS[inputs[k]])
        cfg = _lib.DetectConfig()
        lib.torsio_detect_config_default(ctypes.byref(cfg))
        cfg.sample_rate = float(rate)
        cfg.inputs = sum(_BITS[x] for x in inputs)
        if band is not None:
            cfg.band_lo, cfg.band_hi = (float(b) for b in band)
        if false_alarm_per_h is not None:
            cfg.false_alarm_per_h = float(false_alarm_per_h)
        if min_amp_A is not None:
            cfg.min_amp_A = float(min_amp_A)
            if min_axle_kNm is None:
                cfg.min_axle_kNm = 0.0
        if min_axle_kNm is not None:
            cfg.min_axle_kNm = float(min_axle_kNm)
            if min_amp_A is None:
                cfg.min_amp_A = 0.0
        if min_duration is not None:
            cfg.min_duration = float(min_duration)
        if lines is not None:
            # Known interference lines [Hz]; more than the library holds reaches it as a count
            # it rejects with its own message.
            lines = [float(f) for f in lines]
            cfg.n_lines = len(lines)
            for k, f in enumerate(lines[: _lib.MAX_LINES]):
                cfg.lines_hz[k] = f
        own = ("sample_rate", "inputs", "drive", "band_lo", "band_hi", "n_lines", "lines_hz")
        fields = {f: t for f, t in _lib.DetectConfig._fields_ if f not in own}
        for key, value in config.items():
            if key not in fields:
                raise TypeError(
                    f"Detector() got an unknown option {key!r}; the config fields are "
                    + ", ".join(fields)
                )
            setattr(cfg, key, value)
        drv = None if drive is None else _lib.drive_buffer(lib, drive)
        cfg.drive = ctypes.cast(drv, ctypes.c_void_p) if drv is not None else None
        err = ctypes.c_int(0)
        with _lib.planner_lock:
            h = lib.torsio_detect_create(ctypes.byref(cfg), ctypes.byref(err))
        if not h:
            raise TorsioError(_lib.detect_strerror(lib, err.value), code=err.value)
        self._init_handle(h, cfg)

    def _init_handle(self, h, cfg):
        self._h = h
        self._cfg = cfg
        self.rate = cfg.sample_rate
        self._lock = threading.Lock()
        self._evbuf = (_lib.Event * CHUNK)()
        self._frames = np.empty((CHUNK, len(self.inputs)), np.float32)

    # -- life cycle --------------------------------------------------------------------------

    def close(self):
        """Free the C detector (also done when the object is collected)."""
        h, self._h = self._h, None
        if h:
            with _lib.planner_lock:
                self._lib.torsio_detect_destroy(h)

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _handle(self):
        if not self._h:
            raise ValueError("the detector is closed")
        return self._h

    def reset(self):
        """Back to the state just after creation (position 0, no flags)."""
        with self._lock:
            self._lib.torsio_detect_reset(self._handle())

    def clone(self):
        """An independent copy with the same state: it reports what this one would."""
        with self._lock:
            with _lib.planner_lock:
                h = self._lib.torsio_detect_clone(self._handle())
        if not h:
            raise TorsioError(_lib.detect_strerror(self._lib, ERR_NOMEM), code=ERR_NOMEM)
        other = Detector.__new__(Detector)
        other._lib = self._lib
        other.inputs = self.inputs
        other._perm = self._perm
        other._init_handle(h, self._cfg)
        return other

    # -- streaming ---------------------------------------------------------------------------

    def process(self, samples):
        """Feed samples: a 1-D array of i1q [A] when the only input is i1q, else an (n, k)
        array with one column per input in the order given at creation. Any length; the events
        do not depend on how the stream is cut. Returns the events reported (RAISED and
        CLEARED) as an EVENT_DTYPE array. A NaN, infinite or out-of-range sample is a gap the
        library counts and holds its decisions over (not an error); unknown event values are
        NaN. Should the library return an error, TorsioError carries its message, the events
        reported before it (``events``) and the position (``position``)."""
        x = np.asarray(samples)
        k = len(self.inputs)
        if x.ndim == 1 and k == 1:
            x = x[:, None]
        if x.ndim != 2 or x.shape[1] != k:
            raise ValueError(
                f"samples must be {'1-D or ' if k == 1 else ''}(n, {k}) for inputs "
                f"{', '.join(self.inputs)}; got shape {x.shape}"
            )
        if not (np.issubdtype(x.dtype, np.floating) or np.issubdtype(x.dtype, np.integer)):
            raise TypeError(f"samples must be numbers, not {x.dtype}")
        x = x[:, self._perm]
        out = []
        with self._lock:
            h = self._handle()
            for i in range(0, len(x), CHUNK):
                out.append(self._feed(h, x[i : i + CHUNK]))
        return np.concatenate(out) if out else np.empty(0, EVENT_DTYPE)

    def _feed(self, h, chunk):
        m = len(chunk)
        fr = self._frames[:m]
        fr[...] = chunk  # float32, C order, in the library's column order
        cnt = ctypes.c_size_t(0)
        before = self._lib.torsio_detect_overflow(h)
        rc = self._lib.torsio_detect_process(
            h,
            fr.ctypes.data_as(ctypes.POINTER(ctypes.c_float)),
            m,
            self._evbuf,
            CHUNK,
            ctypes.byref(cnt),
        )
        ev = _events(self._evbuf, cnt.value)
        if rc != 0:
            pos = self._lib.torsio_detect_position(h)
            e = TorsioError(
                f"sample {pos}: {_lib.detect_strerror(self._lib, rc)}",
                code=rc,
            )
            e.events = ev
            e.position = pos
            raise e
        if self._lib.torsio_detect_overflow(h) != before:
            raise TorsioError(f"more than {CHUNK} events in {m} frames: events were dropped")
        return ev

    def flush(self):
        """End of stream: clear every raised flag; returns the CLEARED events."""
        cnt = ctypes.c_size_t(0)
        with self._lock:
            rc = self._lib.torsio_detect_flush(self._handle(), self._evbuf, CHUNK, ctypes.byref(cnt))
        if rc != 0:
            raise TorsioError(_lib.detect_strerror(self._lib, rc), code=rc)
        return _events(self._evbuf, cnt.value)

    def run(self, samples):
        """process() then flush(): the completed events of a whole recording, one row per event
        (its CLEARED report), ordered by start as `torsio detect FILE` prints them."""
        ev = np.concatenate([self.process(samples), self.flush()])
        done = ev[ev["phase"] == "cleared"]
        return done[np.lexsort((done["id"], done["start"]))]

    # -- state -------------------------------------------------------------------------------

    @property
    def position(self):
        """Frames consumed since creation or reset."""
        return int(self._lib.torsio_detect_position(self._handle()))

    @property
    def warmup(self):
        """Frames after creation or reset before decisions start."""
        return int(self._lib.torsio_detect_warmup(self._handle()))

    @property
    def overflow(self):
        """Events dropped since creation or reset (always 0 here: process() raises instead)."""
        return int(self._lib.torsio_detect_overflow(self._handle()))

    @property
    def state_bytes(self):
        """Bytes of state the C detector holds."""
        return int(self._lib.torsio_detect_state_bytes(self._handle()))

    @property
    def band(self):
        """(lo_hz, hi_hz, f_mode_hz): the band and mode frequency planned from the linear model."""
        lo, hi, f = ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
        rc = self._lib.torsio_detect_band(
            self._handle(), ctypes.byref(lo), ctypes.byref(hi), ctypes.byref(f)
        )
        if rc != 0:
            raise TorsioError(_lib.detect_strerror(self._lib, rc), code=rc)
        return lo.value, hi.value, f.value

    def input_stats(self):
        """What the input conditioning saw since creation or reset (torsio_detect_input_stats):
        frames, nonfinite, out_of_range (beyond range_A), gaps (runs of those), spikes."""
        st = _lib.InputStats()
        with self._lock:
            rc = self._lib.torsio_detect_get_input_stats(self._handle(), ctypes.byref(st))
        if rc != 0:
            raise TorsioError(_lib.detect_strerror(self._lib, rc), code=rc)
        return {name: int(getattr(st, name)) for name, _ in _lib.InputStats._fields_}

    def track(self):
        """What the tracker sees now (torsio_detect_track) as a dict."""
        t = _lib.Track()
        with self._lock:
            rc = self._lib.torsio_detect_get_track(self._handle(), ctypes.byref(t))
        if rc != 0:
            raise TorsioError(_lib.detect_strerror(self._lib, rc), code=rc)
        return {name: getattr(t, name) for name, _ in _lib.Track._fields_}

    def __repr__(self):
        state = f"position {self.position}" if self._h else "closed"
        return f"<torsio.Detector {self.rate:g} Hz, inputs {'+'.join(self.inputs)}, {state}>"
