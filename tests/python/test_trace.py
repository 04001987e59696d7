"""torsio.read_trace against traces written by the real `torsio sim`: names, units, frames and
labels as the simulator wrote and printed them, values in physical units (checked against the
truth figures the simulator computed from its own samples before writing), every FLAC part
joined, FLAC and WAV of the same run equal to the FLAC quantisation, bad files as TorsioError."""

import json
import re
import shutil

import numpy as np
import pytest

import torsio
from conftest import run_torsio

# Channels and units the simulator writes (docs/formats.md), a sample of them.
UNITS = {"i1q": "A", "i1d": "A", "i1q_ref": "A", "omega_R_meas": "rad/s", "v": "m/s",
         "w_l": "m/s", "M_S": "N m", "M_M": "N m", "torsion_env": "N m", "torsion_freq": "Hz"}


def quantum(tr, name):
    """Largest rounding error of a channel's stored sample: half a 24-bit step of its scale in
    FLAC; a float WAV stores float32 values (half an ulp of the largest)."""
    side = [c for c in tr.meta["channels"] + sum((e["channels"] for e in tr.meta.get("extra_files", [])), [])
            if c["name"] == name][0]
    return side.get("scale", 1.0) * 2.0 ** -23


def test_names_units_frames(seed_trace):
    path, _ = seed_trace
    tr = torsio.read_trace(path)
    side = json.loads(torsio.trace.sidecar_path(path).read_text())
    expect = [c["name"] for c in side["channels"]]
    for e in side.get("extra_files", []):
        expect += [c["name"] for c in e["channels"]]
    assert tr.names == expect
    assert len(tr.names) > 8  # more than one FLAC stream: the parts were joined
    assert len(tr.files) == 1 + len(side["extra_files"])
    assert tr.rate == 5000.0 and tr.frames == 100001 == side["frames"]
    for name in tr.names:
        assert tr[name].shape == (100001,) and tr[name].dtype == np.float32
    for name, unit in UNITS.items():
        assert tr.units[name] == unit, name
    assert tr.array(["i1q", "M_S"]).shape == (100001, 2)
    with pytest.raises(KeyError, match="no channel 'nope'"):
        tr["nope"]


def test_labels_as_printed(seed_trace):
    path, out = seed_trace
    tr = torsio.read_trace(path)
    printed = [(m.group(1), float(m.group(2)), float(m.group(3)))
               for m in re.finditer(r"^label (\w+)\s+([\d.]+) \.\.\s+([\d.]+) s$", out, re.M)]
    assert len(printed) >= 4
    assert [(l["kind"], round(l["start"], 3), round(l["end"], 3)) for l in tr.labels] == [
        (k, pytest.approx(a, abs=1e-3), pytest.approx(b, abs=1e-3)) for k, a, b in printed]
    for l in tr.labels:  # sample indices agree with the times at 5 kHz
        assert abs(l["start_sample"] / tr.rate - l["start"]) < 1.0 / tr.rate
        assert abs(l["end_sample"] / tr.rate - l["end"]) < 1.0 / tr.rate


def test_values_physical(seed_trace):
    """The simulator's truth figures are maxima of its own output samples; the reader's values
    must reproduce them to the storage quantisation, which only holds in physical units."""
    path, out = seed_trace
    tr = torsio.read_trace(path)
    truth = tr.meta["truth"]
    w = max(tr["w_l"].max(), tr["w_r"].max())
    assert abs(w - truth["peak_slip_velocity"]) <= quantum(tr, "w_l") + 1e-6 * w
    assert re.search(r"peak slip velocity %.3f m/s" % w, out)
    env = tr["torsion_env"]
    k = int(np.argmax(env))
    assert abs(env[k] - truth["peak_axle_amp"]) <= quantum(tr, "torsion_env") + 1e-6 * env[k]
    assert k / tr.rate == pytest.approx(truth["peak_axle_amp_t"], abs=1e-9)
    # The scenario's start speed, the static axle torque before the drop, a current in amperes.
    assert tr["v"][0] == pytest.approx(tr.meta["scenario"]["v0"], rel=1e-5)
    before = slice(int(8.0 * tr.rate), int(9.5 * tr.rate))
    assert np.mean(tr["M_S"][before]) == pytest.approx(truth["static_axle_torque"], rel=0.05)
    assert 100.0 < np.mean(tr["i1q"][before]) < 2000.0


def test_flac_and_wav_agree(tmp_path, seed_trace):
    """The same run written as WAV (float) and as FLAC (24-bit with a scale) reads back the same
    to FLAC's quantisation, channel for channel."""
    path, _ = seed_trace
    run_torsio("sim", "--level", "0.25", "-o", tmp_path / "seed.wav")
    fl, wv = torsio.read_trace(path), torsio.read_trace(tmp_path / "seed.wav")
    assert wv.names == fl.names and wv.units == fl.units and wv.labels == fl.labels
    assert len(wv.files) == 1
    for name in fl.names:
        d = np.max(np.abs(fl[name].astype(np.float64) - wv[name]))
        peak = np.max(np.abs(wv[name]))
        assert d <= quantum(fl, name) + 2.0 ** -23 * peak, (name, d)


def test_channel_selection_and_sidecar_path(tmp_path):
    run_torsio("sim", "--duration", "2", "--channels", "i1q,M_S,v", "-o", tmp_path / "s.flac")
    tr = torsio.read_trace(tmp_path / "s.flac")
    assert sorted(tr.names) == ["M_S", "i1q", "v"] and len(tr.files) == 1
    assert tr.frames == 10001
    # The sidecar itself names the trace too.
    tj = torsio.read_trace(torsio.trace.sidecar_path(tmp_path / "s.flac"))
    assert tj.names == tr.names and np.array_equal(tj["i1q"], tr["i1q"])


def test_recordings_without_sidecar(tmp_path):
    """A user's recording: 16-bit WAV (read as libsndfile's normalised float) and CSV with a
    header and a time column (the rate from it)."""
    import wave

    q = (np.arange(1000) * 37 % 65536 - 32768).astype("<i2")
    x = np.stack([q, -q], axis=1)
    with wave.open(str(tmp_path / "r.wav"), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(4000)
        w.writeframes(x.tobytes())
    tr = torsio.read_trace(tmp_path / "r.wav")
    assert tr.names == ["ch0", "ch1"] and tr.rate == 4000 and tr.labels == [] and tr.meta == {}
    assert np.array_equal(tr["ch0"], q / 32768.0) and np.array_equal(tr["ch1"], -q / 32768.0)
    rows = "\n".join(f"{k / 2000:.4f},{850 + k % 7},{k % 3}" for k in range(500))
    (tmp_path / "r.csv").write_text("t,iq,id\n" + rows + "\n")
    tc = torsio.read_trace(tmp_path / "r.csv")
    assert tc.names == ["iq", "id"] and tc.rate == pytest.approx(2000) and tc.frames == 500
    assert np.array_equal(tc["iq"], 850 + np.arange(500) % 7)


MALFORMED = r"seed\.flac\.json: malformed JSON"
TRUNCATED = r"t\.wav: (\d+) channels x \d+ frames, the sidecar says \1 x 5001"


def test_bad_files(tmp_path, seed_trace):
    """The trace library's messages, naming the file and the problem."""
    path, _ = seed_trace
    with pytest.raises(torsio.TorsioError, match="no such file"):
        torsio.read_trace(tmp_path / "missing.flac")
    # A copy with a missing auxiliary file, a malformed sidecar, a truncated audio file.
    for f in path.parent.glob("seed*"):
        shutil.copy(f, tmp_path / f.name)
    (tmp_path / "seed.aux2.flac").unlink()
    with pytest.raises(torsio.TorsioError, match=r"seed\.aux2\.flac: .*No such file"):
        torsio.read_trace(tmp_path / "seed.flac")
    side = torsio.trace.sidecar_path(tmp_path / "seed.flac")
    side.write_text(side.read_text()[:-20])
    with pytest.raises(torsio.TorsioError, match=MALFORMED):
        torsio.read_trace(tmp_path / "seed.flac")
    run_torsio("sim", "--duration", "1", "-o", tmp_path / "t.wav")
    data = (tmp_path / "t.wav").read_bytes()
    (tmp_path / "t.wav").write_bytes(data[: len(data) // 2])
    with pytest.raises(torsio.TorsioError, match=TRUNCATED):
        torsio.read_trace(tmp_path / "t.wav")
    (tmp_path / "junk.flac").write_bytes(b"not audio at all")
    with pytest.raises(torsio.TorsioError, match="junk.flac"):
        torsio.read_trace(tmp_path / "junk.flac")


def test_sidecar_records_version_and_commit(seed_trace):
    tr = torsio.read_trace(seed_trace[0])
    assert tr.meta["version"] == torsio.__version__
    assert run_torsio("--version").stdout.split()[-1] == torsio.__version__
    assert isinstance(tr.meta.get("commit"), str) and tr.meta["commit"]


def test_audio_describes_itself(tmp_path, seed_trace):
    """Without its sidecar a trace's audio still gives channel names and physical values
    (names and scales are embedded in the audio files): the main file's channels equal the
    trace's, for FLAC (scaled 24-bit) and float WAV (physical)."""
    path, _ = seed_trace
    full = torsio.read_trace(path)
    shutil.copy(path, tmp_path / "alone.flac")
    alone = torsio.read_trace(tmp_path / "alone.flac")
    assert alone.meta == {} and alone.names == full.names[:8]
    for n in alone.names:
        assert np.array_equal(alone[n], full[n]), n
    run_torsio("sim", "--duration", "1", "--channels", "i1q,M_S,v", "-o", tmp_path / "w.wav")
    w = torsio.read_trace(tmp_path / "w.wav")
    torsio.trace.sidecar_path(tmp_path / "w.wav").unlink()
    wa = torsio.read_trace(tmp_path / "w.wav")
    assert wa.meta == {} and wa.names == w.names
    for n in w.names:
        assert np.array_equal(wa[n], w[n]), n
    assert abs(np.mean(wa["i1q"])) > 100.0  # amperes, not a normalised sample
