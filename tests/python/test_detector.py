"""torsio.Detector over libtorsio_detect.so: the same events as `torsio detect` on the same
simulated trace (i1q alone and with i1d and i1q*), chunking invariance, reset = fresh, clone
mid-stream = original, and the library's errors as TorsioError with the message the program
prints for the same mistake."""

import csv
import math
import io
import json

import numpy as np
import pytest

import torsio
from conftest import run_torsio

FIELDS = ("id", "start", "end", "onset", "freq_hz", "amp_A", "axle_kNm", "zeta",
          "growth_per_s", "confidence")


def same_events(a, b):
    """Equal event arrays, NaN (unknown) equal to NaN."""
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    for f in a.dtype.names:
        if np.issubdtype(a.dtype[f], np.floating):
            if not np.array_equal(a[f], b[f], equal_nan=True):
                return False
        elif not np.array_equal(a[f], b[f]):
            return False
    return True


def cli_events(*args):
    rows = list(csv.DictReader(io.StringIO(run_torsio("detect", *args, "--quiet").stdout)))
    assert rows, "torsio detect reported nothing: the comparison would be empty"
    return rows


def assert_same(py, rows):
    assert len(py) == len(rows)
    for e, r in zip(py, rows):
        assert e["phase"] == r["phase"] == "cleared"
        assert e["kind"] == r["kind"]
        for f in ("id", "start", "end", "onset"):
            assert int(e[f]) == int(r[f]), (f, e, r)
        for f in FIELDS[4:]:  # the program prints %g: 6 significant digits, unknown (NaN) empty
            if r[f] == "":
                assert math.isnan(float(e[f])), (f, e, r)
                continue
            assert float(e[f]) == pytest.approx(float(r[f]), rel=1e-5, abs=1e-9), (f, e, r)


@pytest.fixture(scope="module")
def seed(seed_trace):
    return torsio.read_trace(seed_trace[0])


def test_same_events_as_torsio_detect(seed_trace, seed):
    det = torsio.Detector(drive=seed, rate=seed.rate)
    ev = det.run(seed["i1q"])
    assert_same(ev, cli_events(seed_trace[0]))
    assert {"slip", "torsion"} <= set(ev["kind"])
    # Labels the simulator wrote are what the detector found (a loose physical check).
    slip = [l for l in seed.labels if l["kind"] == "slip"][0]
    first = ev[ev["kind"] == "slip"][0]
    assert abs(first["start"] - slip["start_sample"]) < 0.3 * seed.rate


def test_same_events_with_i1d_and_reference(seed_trace, seed):
    det = torsio.Detector(drive=seed, rate=seed.rate, inputs=("i1q_ref", "i1q", "i1d"))
    ev = det.run(seed.array(["i1q_ref", "i1q", "i1d"]))
    assert_same(ev, cli_events(seed_trace[0], "--d-channel", "i1d", "--reference", "i1q_ref"))


def test_options_reach_the_library(seed_trace, seed):
    det = torsio.Detector(drive=seed, rate=seed.rate, min_amp_A=0.5, min_duration=0.2,
                          false_alarm_per_h=1.0)
    assert_same(det.run(seed["i1q"]),
                cli_events(seed_trace[0], "--min-amp", "0.5", "--min-duration", "0.2",
                           "--false-alarm", "1"))
    lo, hi, f = det.band
    assert lo < f < hi and 45 < f < 60


def test_raised_then_cleared_and_chunking(seed):
    x = seed["i1q"]
    whole = torsio.Detector(drive=seed, rate=seed.rate)
    ref = np.concatenate([whole.process(x), whole.flush()])
    assert set(ref["phase"]) == {"raised", "cleared"}
    for e in ref[ref["phase"] == "raised"]:
        assert e["end"] == -1
        c = ref[(ref["phase"] == "cleared") & (ref["id"] == e["id"])]
        assert len(c) == 1 and c[0]["start"] == e["start"] and c[0]["end"] > e["start"]
    rng = np.random.default_rng(11)
    det = torsio.Detector(drive=seed, rate=seed.rate)
    cuts = np.sort(rng.integers(0, len(x), 60))
    parts = [det.process(p) for p in np.split(x, cuts)] + [det.flush()]
    assert same_events(np.concatenate(parts), ref)
    assert det.position == whole.position == len(x)


def test_reset_is_fresh(seed):
    x = seed["i1q"]
    det = torsio.Detector(drive=seed, rate=seed.rate)
    first = det.run(x)
    assert det.position == len(x)
    det.reset()
    assert det.position == 0
    assert same_events(det.run(x), first)


def test_clone_mid_stream(seed):
    x = seed["i1q"]
    half = 52000  # inside the first slip and torsion episode: flags are raised
    det = torsio.Detector(drive=seed, rate=seed.rate)
    head = det.process(x[:half])
    assert (head["phase"] == "raised").any()
    twin = det.clone()
    assert twin.position == det.position == half
    a = np.concatenate([det.process(x[half:]), det.flush()])
    b = np.concatenate([twin.process(x[half:]), twin.flush()])
    assert len(a) > 0 and same_events(a, b)
    # Independent: the original going on did not move the clone, and closing one leaves the other.
    twin.reset()
    assert det.position == len(x)
    twin.close()
    assert det.position == len(x)
    with pytest.raises(ValueError, match="closed"):
        twin.process(x[:10])


def cli_error(*args):
    """The message `torsio detect` prints for a mistake, without its "torsio detect: ..." prefix."""
    p = run_torsio("detect", *args, check=False)
    assert p.returncode in (1, 2), p
    return p.stderr.strip().splitlines()[-1]


def test_errors_carry_the_c_message(seed_trace, tmp_path):
    path = seed_trace[0]
    with pytest.raises(torsio.TorsioError) as e:
        torsio.Detector(false_alarm_per_h=0)
    assert e.value.code == 5 and cli_error(path, "--false-alarm", "0").endswith(str(e.value))
    with pytest.raises(torsio.TorsioError) as e:
        torsio.Detector(min_duration=100)
    assert e.value.code == 11 and cli_error(path, "--min-duration", "100").endswith(str(e.value))
    with pytest.raises(torsio.TorsioError) as e:
        torsio.Detector(rate=100)
    assert e.value.code == 2 and str(e.value) in cli_error(path, "--rate", "100", "--no-sidecar")
    with pytest.raises(torsio.TorsioError) as e:
        torsio.Detector(band=(70, 50))
    assert e.value.code == 4 and "band" in str(e.value)
    # A drive that does not validate: the library's message names the key.
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"base": "default", "chain": {"i": -2}}))
    with pytest.raises(torsio.TorsioError, match=r"chain\.i") as e:
        torsio.Detector(drive=bad)
    assert str(e.value).split(": ", 1)[1] in cli_error(path, "--drive", bad)
    with pytest.raises(torsio.TorsioError, match=r"chain\.i"):
        torsio.Detector(drive={"base": "default", "chain": {"i": -2}})
    with pytest.raises(torsio.TorsioError, match="nothere.json"):
        torsio.Detector(drive=tmp_path / "nothere.json")


def test_nan_sample(seed):
    """A NaN sample is a gap the library holds its decisions over, not the end of the stream:
    everything is consumed and the events before and after it are reported."""
    x = seed["i1q"][:60000].copy()
    ref = torsio.Detector(drive=seed, rate=seed.rate).process(x)
    x[55555] = np.nan
    det = torsio.Detector(drive=seed, rate=seed.rate)
    ev = det.process(x)
    assert det.position == 60000
    assert (ev["phase"] == "raised").any()
    assert (ev[ev["start"] < 55555]["phase"] == "raised").any()  # what came before is kept
    assert len(ev) == len(ref)


def test_bad_arguments():
    det = torsio.Detector()
    with pytest.raises(ValueError, match=r"\(n, 1\)"):
        det.process(np.zeros((10, 2)))
    with pytest.raises(ValueError, match="include i1q"):
        torsio.Detector(inputs=("i1d",))
    with pytest.raises(ValueError, match="once"):
        torsio.Detector(inputs=("i1q", "i1q"))
    two = torsio.Detector(inputs=("i1q", "i1d"))
    with pytest.raises(ValueError, match=r"\(n, 2\)"):
        two.process(np.zeros(10))
    assert len(det.process(np.zeros(0))) == 0 and det.position == 0


def test_config_fields_by_name():
    """A keyword that is no torsio_detect_config field is a TypeError naming the fields; a bad
    value is the library's error."""
    with pytest.raises(TypeError, match="unknown option 'threshold'.*min_duration"):
        torsio.Detector(threshold=3)
    with pytest.raises(torsio.TorsioError) as e:
        torsio.Detector(min_amp_A=-1.0)
    assert e.value.code == 6


def test_input_conditioning_and_lines(seed):
    """range_A (a config field passed by name) and NaN samples reach the library's input
    conditioning, as its counters show; known lines reach it too (too many: its own error)."""
    x = seed["i1q"][:20000].copy()  # about 860 A before the drop
    x[1000:1010] = np.nan
    det = torsio.Detector(drive=seed, rate=seed.rate, range_A=2000.0)
    det.process(x)
    st = det.input_stats()
    assert st["frames"] == 20000 and st["nonfinite"] == 10 and st["gaps"] == 1
    assert st["out_of_range"] == 0
    low = torsio.Detector(drive=seed, rate=seed.rate, range_A=500.0)
    low.process(x)
    assert low.input_stats()["out_of_range"] == 20000 - 10
    low.reset()
    assert low.input_stats()["frames"] == 0
    with pytest.raises(torsio.TorsioError) as e:
        torsio.Detector(range_A=-1.0)
    assert e.value.code == 12
    with pytest.raises(torsio.TorsioError) as e:
        torsio.Detector(lines=[50.0 + k for k in range(9)])
    assert e.value.code == 13 and "MAX_LINES" in str(e.value)
    with pytest.raises(torsio.TorsioError) as e:
        torsio.Detector(lines=[3000.0])  # above Nyquist at 5 kHz
    assert e.value.code == 13
    # A known line changes what the detector does with a steady tone in the band.
    t = np.arange(int(30 * seed.rate)) / seed.rate
    noise = np.random.default_rng(1).normal(0.0, 0.5, len(t))
    tone = 860.0 + 2.0 * np.sin(2 * np.pi * 57.0 * t) + noise
    free = torsio.Detector(drive=seed, rate=seed.rate).run(tone)
    known = torsio.Detector(drive=seed, rate=seed.rate, lines=[57.0]).run(tone)
    assert (free["kind"] == "torsion").any()  # an unexplained steady tone is flagged ...
    stat = free[free["kind"] == "torsion"]["detail"] & torsio.detector.EVD_STATIONARY
    assert stat.all()  # ... as stationary
    tors = free[free["kind"] == "torsion"]
    assert len(tors) == 1  # ... as one event for as long as it lasts ...
    assert (tors["detail"] & torsio.detector.EVD_UNEXPLAINED).all()  # ... marked unexplained
    assert len(known) == 0  # a known line is explained
