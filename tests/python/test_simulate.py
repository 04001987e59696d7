"""torsio.simulate over the torsio program: the trace it returns is the one `torsio sim` writes
for the same arguments, scenarios may be dicts, and failures raise TorsioError with the program's
message (also when the program cannot be found)."""

import numpy as np
import pytest

import torsio
from conftest import EXE, run_torsio


def test_simulate_equals_the_program(tmp_path):
    tr = torsio.simulate(level=0.5, seed=3, duration=3, channels=["i1q", "M_S"])
    run_torsio("sim", "--level", "0.5", "--seed", "3", "--duration", "3", "--channels",
               "i1q,M_S", "-o", tmp_path / "x.flac")
    ref = torsio.read_trace(tmp_path / "x.flac")
    assert tr.names == ref.names and tr.frames == ref.frames == 15001
    for n in tr.names:
        assert np.array_equal(tr[n], ref[n])
    assert "frames at 5000 Hz" in tr.log


def test_simulate_scenario_dict_and_out(tmp_path):
    out = tmp_path / "d.wav"
    tr = torsio.simulate({"duration": 1.5, "v0": 8.0}, out=out, channels=["v", "i1q"])
    assert out.is_file() and tr.frames == 7501
    assert tr["v"][0] == pytest.approx(8.0, rel=1e-6)


def test_simulate_errors(monkeypatch):
    with pytest.raises(torsio.TorsioError, match="duration") as e:
        torsio.simulate({"duration": -1})
    assert e.value.code == 1 and "torsio sim failed" in str(e.value)
    monkeypatch.setenv("TORSIO_EXE", "/nonexistent/torsio")
    with pytest.raises(torsio.TorsioError, match="not an executable"):
        torsio.simulate()
    monkeypatch.delenv("TORSIO_EXE")
    monkeypatch.delenv("TORSIO_BUILD_DIR")
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.setattr(torsio.program, "_here", EXE.parent / "nowhere" / "torsio")
    with pytest.raises(torsio.TorsioError, match="torsio program was not found"):
        torsio.simulate()
