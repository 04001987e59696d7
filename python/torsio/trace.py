"""torsio.read_trace: a torsio trace as numpy arrays in physical units, with channel names,
units, labels and the sidecar's metadata. The reading is the C trace library's
(libtorsio_trace.so: torsio_trace_read for a trace with its sidecar, every audio part joined;
torsio_rec_* for a recording without one, audio or CSV), so Python reads exactly what the torsio
program reads; the sidecar is also parsed here as JSON to hand over everything it records. The
format is described in docs/formats.md."""

import ctypes
import json
import os
import pathlib

import numpy as np

from . import _lib
from ._lib import TorsioError

__all__ = ["Trace", "read_trace", "sidecar_path"]

LABEL_KINDS = {0: "slip", 1: "torsion"}  # enum torsio_label_kind
READ_CHUNK = 65536  # frames per torsio_rec_read


def sidecar_path(audio):
    """The sidecar JSON the trace library pairs with an audio file (it may not exist)."""
    lib = _lib.load_trace()
    out = ctypes.create_string_buffer(8192)
    if lib.torsio_trace_sidecar_path(os.fsencode(audio), out, len(out)) != 0:
        raise TorsioError(f"{audio}: path too long")
    return pathlib.Path(os.fsdecode(out.value))


class Trace:
    """A trace read by read_trace().

    rate: sample rate [Hz]; frames: samples per channel; names: channel names in file order;
    units: {name: unit}; channels: {name: float32 array [unit]} (also trace[name]);
    labels: the labelled intervals (dicts with kind, start, end [s], start_sample, end_sample:
    first sample inside, one past the last); meta: the whole sidecar (scenario, drive, truth,
    ...), {} without one; files: the audio files, in order; t: time axis [s].
    """

    def __init__(self, path, rate, names, units, data, labels, meta, files):
        self.path = pathlib.Path(path)
        self.rate = float(rate)
        self.names = list(names)
        self.units = dict(zip(names, units))
        self.channels = dict(zip(names, data))
        self.frames = len(data[0]) if data else 0
        self.labels = labels
        self.meta = meta
        self.files = [pathlib.Path(f) for f in files]

    def __getitem__(self, name):
        try:
            return self.channels[name]
        except KeyError:
            raise KeyError(
                f"{self.path}: no channel {name!r}; channels: {', '.join(self.names)}"
            ) from None

    def __contains__(self, name):
        return name in self.channels

    def __len__(self):
        return self.frames

    @property
    def t(self):
        return np.arange(self.frames) / self.rate

    @property
    def duration(self):
        return self.frames / self.rate

    def array(self, names=None):
        """The channels (all, or those named) as one (frames, k) float32 array."""
        names = self.names if names is None else list(names)
        return np.stack([self[n] for n in names], axis=1)

    def __repr__(self):
        return (
            f"<torsio.Trace {self.path.name}: {len(self.names)} channels x {self.frames} frames "
            f"at {self.rate:g} Hz, {len(self.labels)} labels>"
        )


def _read_with_sidecar(lib, audio, side):
    msg = ctypes.create_string_buffer(1024)
    ptr = ctypes.POINTER(_lib.TraceStruct)()
    rc = lib.torsio_trace_read(os.fsencode(audio), ctypes.byref(ptr), msg, len(msg))
    if rc != 0:
        text = msg.value.decode(errors="replace") or lib.torsio_trace_strerror(rc).decode()
        raise TorsioError(text, code=rc)
    try:
        t = ptr.contents
        n, frames = t.n_channels, t.frames
        names = [t.names[k].value.decode(errors="replace") for k in range(n)]
        units = [t.units[k].value.decode(errors="replace") for k in range(n)]
        data = [
            np.ctypeslib.as_array(t.data[k], shape=(frames,)).copy()
            if frames
            else np.empty(0, np.float32)
            for k in range(n)
        ]
        labels = [
            {
                "kind": LABEL_KINDS.get(t.labels[k].kind, str(t.labels[k].kind)),
                "start": t.labels[k].start,
                "end": t.labels[k].end,
                "start_sample": int(t.labels[k].start_sample),
                "end_sample": int(t.labels[k].end_sample),
            }
            for k in range(t.n_labels)
        ]
        rate = t.fs
    finally:
        lib.torsio_trace_free(ptr)
    try:
        meta = json.loads(side.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:  # the C reader took it
        raise TorsioError(f"{side}: {e}") from None
    files = [audio] + [side.parent / e["file"] for e in meta.get("extra_files", [])]
    return Trace(audio, rate, names, units, data, labels, meta, files)


def _read_recording(lib, path):
    """A recording without sidecar (any libsndfile format, or CSV with a header): the samples as
    the file holds them (audio: libsndfile's normalised float), names where the file has them."""
    msg = ctypes.create_string_buffer(1024)
    opts = _lib.RecOpts()
    h = lib.torsio_rec_open(os.fsencode(path), ctypes.byref(opts), msg, len(msg))
    if not h:
        raise TorsioError(msg.value.decode(errors="replace"))
    try:
        nch = lib.torsio_rec_nchan(h)
        rate = lib.torsio_rec_rate(h)
        names = [lib.torsio_rec_chan_name(h, k).decode(errors="replace") or f"ch{k}" for k in range(nch)]
        buf = np.empty((READ_CHUNK, nch), np.float32)
        parts = []
        while True:
            m = lib.torsio_rec_read(
                h, buf.ctypes.data_as(ctypes.POINTER(ctypes.c_float)), READ_CHUNK, msg, len(msg)
            )
            if m < 0:
                raise TorsioError(msg.value.decode(errors="replace"))
            if m == 0:
                break
            parts.append(buf[:m].copy())
    finally:
        lib.torsio_rec_close(h)
    x = np.concatenate(parts) if parts else np.empty((0, nch), np.float32)
    data = [np.ascontiguousarray(x[:, k]) for k in range(nch)]
    return Trace(path, rate, names, ["" for _ in names], data, [], {}, [path])


def read_trace(path):
    """Read a trace: an audio file written by `torsio sim` (FLAC or WAV, with its sidecar JSON),
    the sidecar itself, or a recording without sidecar (any audio file libsndfile reads, or CSV
    with a header: names from the file where it has them, else ch0, ch1, ...; no units or
    labels; audio samples as stored).

    Returns a Trace. Raises TorsioError with the trace library's message (naming the file and
    the problem) for a missing or malformed file, a sidecar that disagrees with the audio, or a
    missing auxiliary file."""
    lib = _lib.load_trace()
    path = pathlib.Path(path)
    if not path.exists():
        raise TorsioError(f"{path}: no such file")
    if path.suffix.lower() == ".json":
        side = path
        try:
            meta = json.loads(side.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
            raise TorsioError(f"{side}: {e}") from None
        name = meta.get("file") if isinstance(meta, dict) else None
        cands = [side.parent / name] if isinstance(name, str) else []
        cands += [side.with_suffix("")] if side.with_suffix("").suffix else []  # x.flac.json
        cands += [side.with_suffix(s) for s in (".flac", ".wav")]
        audio = next((c for c in cands if c.is_file() and sidecar_path(c) == side), None)
        if audio is None:
            raise TorsioError(f"{side}: no audio file beside it ({', '.join(c.name for c in cands)})")
        return _read_with_sidecar(lib, audio, side)
    side = sidecar_path(path)
    if side.is_file():
        return _read_with_sidecar(lib, path, side)
    return _read_recording(lib, path)
