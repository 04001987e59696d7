"""torsio.read_trace: a torsio trace (audio through libsndfile, via python3-soundfile, plus the
sidecar JSON) as numpy arrays in physical units, with channel names, units, labels and the
sidecar's metadata. The format is described in docs/formats.md; FLAC traces of more than 8
channels are split over several files, which are joined here."""

import json
import pathlib

import numpy as np

from ._lib import TorsioError

__all__ = ["Trace", "read_trace", "sidecar_path"]


def _soundfile():
    try:
        import soundfile
    except (ImportError, OSError) as e:  # OSError: libsndfile itself missing
        raise TorsioError(
            f"reading audio needs python3-soundfile (libsndfile): {e}; apt-get install "
            "python3-soundfile"
        ) from None
    return soundfile


def sidecar_path(audio):
    """The sidecar JSON of an audio file: <audio>.json if it exists, else <stem>.json (the
    layout of traces written before the sidecar-per-audio-file rule), else None."""
    audio = pathlib.Path(audio)
    for cand in (audio.with_name(audio.name + ".json"), audio.with_suffix(".json")):
        if cand.is_file() and cand != audio:
            return cand
    return None


class Trace:
    """A trace read by read_trace().

    rate: sample rate [Hz]; frames: samples per channel; names: channel names in file order;
    units: {name: unit}; channels: {name: float32 array [unit]} (also trace[name]);
    labels: the sidecar's labelled intervals (dicts with kind, start, end [s], start_sample,
    end_sample); meta: the whole sidecar (scenario, drive, truth, ...), {} without one;
    files: the audio files read, in order; t: time axis [s].
    """

    def __init__(self, path, rate, names, units, data, meta, files):
        self.path = pathlib.Path(path)
        self.rate = float(rate)
        self.names = list(names)
        self.units = dict(zip(names, units))
        self.channels = dict(zip(names, data))
        self.frames = len(data[0]) if data else 0
        self.meta = meta
        self.labels = list(meta.get("labels", [])) if isinstance(meta, dict) else []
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


def _chan_list(where, chans):
    if not isinstance(chans, list) or not chans:
        raise TorsioError(f"{where}: \"channels\" must be a non-empty list")
    out = []
    for k, c in enumerate(chans):
        if not isinstance(c, dict) or not isinstance(c.get("name"), str):
            raise TorsioError(f"{where}: channels[{k}] has no name")
        scale = c.get("scale", 1.0)
        if not isinstance(scale, (int, float)) or isinstance(scale, bool) or not np.isfinite(scale):
            raise TorsioError(f"{where}: channels[{k}] ({c['name']}): scale {scale!r} is not a number")
        unit = c.get("unit", "")
        out.append((c["name"], unit if isinstance(unit, str) else "", float(scale)))
    return out


def _read_audio(sf, path, chans, frames, rate):
    """One audio file's channels as float32 physical values: the stored sample (libsndfile's
    float) times the channel's scale, computed in double and rounded to float as the C reader
    does."""
    try:
        with sf.SoundFile(str(path)) as f:
            if f.channels != len(chans):
                raise TorsioError(
                    f"{path}: {f.channels} channels, the sidecar lists {len(chans)}"
                )
            if frames is not None and f.frames != frames:
                raise TorsioError(f"{path}: {f.frames} frames, the sidecar says {frames}")
            if rate is not None and f.samplerate != rate:
                raise TorsioError(f"{path}: sample rate {f.samplerate} Hz, the sidecar says {rate:g}")
            x = f.read(dtype="float32", always_2d=True)
            if frames is not None and len(x) != frames:
                raise TorsioError(f"{path}: short read ({len(x)} of {frames} frames)")
    except sf.LibsndfileError as e:
        raise TorsioError(f"{path}: {e}") from None
    except RuntimeError as e:  # older soundfile raises RuntimeError
        raise TorsioError(f"{path}: {e}") from None
    out = []
    for j, (_, _, scale) in enumerate(chans):
        col = x[:, j]
        out.append(col.copy() if scale == 1.0 else (col.astype(np.float64) * scale).astype(np.float32))
    return out


def read_trace(path):
    """Read a trace: an audio file written by `torsio sim` (FLAC or WAV; its sidecar JSON beside
    it), the sidecar itself, or any audio file libsndfile reads (then without names beyond
    ch0, ch1, ..., units or labels, and the samples as stored).

    Returns a Trace. Raises TorsioError naming the file and the problem for a missing or
    malformed file, a sidecar that disagrees with the audio, or a missing auxiliary file."""
    sf = _soundfile()
    path = pathlib.Path(path)
    if not path.exists():
        raise TorsioError(f"{path}: no such file")
    if path.suffix.lower() == ".json":
        side = path
        audio = None
    else:
        side = sidecar_path(path)
        audio = path
    meta = {}
    if side is not None:
        try:
            meta = json.loads(side.read_text())
        except (OSError, UnicodeDecodeError) as e:
            raise TorsioError(f"{side}: cannot read the sidecar: {e}") from None
        except json.JSONDecodeError as e:
            raise TorsioError(f"{side}: malformed JSON: {e}") from None
        if not isinstance(meta, dict) or meta.get("format") != "torsio-trace":
            raise TorsioError(f"{side}: not a torsio trace sidecar (no \"format\": \"torsio-trace\")")
    if audio is None:
        name = meta.get("file")
        cands = [side.parent / name] if isinstance(name, str) else []
        stem = side.name[: -len(".json")]
        cands += [side.parent / stem] if pathlib.Path(stem).suffix else []
        cands += [side.with_suffix(s) for s in (".flac", ".wav")]
        audio = next((c for c in cands if c.is_file()), None)
        if audio is None:
            raise TorsioError(f"{side}: no audio file beside it ({', '.join(c.name for c in cands)})")

    if not meta:
        try:
            info = sf.info(str(audio))
        except (sf.LibsndfileError, RuntimeError) as e:
            raise TorsioError(f"{audio}: {e}") from None
        chans = [(f"ch{k}", "", 1.0) for k in range(info.channels)]
        data = _read_audio(sf, audio, chans, None, None)
        return Trace(audio, info.samplerate, [c[0] for c in chans], ["" for _ in chans], data, {}, [audio])

    rate = meta.get("sample_rate")
    frames = meta.get("frames")
    if not isinstance(rate, (int, float)) or not rate > 0:
        raise TorsioError(f"{side}: \"sample_rate\" {rate!r} is not a positive number")
    if not isinstance(frames, int) or frames < 0:
        raise TorsioError(f"{side}: \"frames\" {frames!r} is not a non-negative integer")
    parts = [(audio, _chan_list(str(side), meta.get("channels")))]
    extra = meta.get("extra_files", [])
    if not isinstance(extra, list):
        raise TorsioError(f"{side}: \"extra_files\" must be a list")
    for k, e in enumerate(extra):
        if not isinstance(e, dict) or not isinstance(e.get("file"), str):
            raise TorsioError(f"{side}: extra_files[{k}] has no file")
        f = side.parent / e["file"]
        if not f.is_file():
            raise TorsioError(f"{side}: extra_files[{k}]: {f} is missing")
        parts.append((f, _chan_list(f"{side}: extra_files[{k}]", e.get("channels"))))
    names, units, data = [], [], []
    for f, chans in parts:
        data += _read_audio(sf, f, chans, frames, rate)
        names += [c[0] for c in chans]
        units += [c[1] for c in chans]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise TorsioError(f"{side}: channel names repeated: {', '.join(sorted(dup))}")
    return Trace(audio, rate, names, units, data, meta, [p[0] for p in parts])
