"""torsio.modes against `torsio modes --json` (the same library call, printed by the program),
and the layout check of the ctypes mirrors against the struct table compiled into the library."""

import ctypes
import json

import pytest

import torsio
from torsio import _lib
from conftest import run_torsio

CASES = [
    ((), {}),
    (("worn",), {"drive": "worn"}),
    (("--creep", "0.1"), {"creep": 0.1}),
    (("--damping", "-500", "--electrical", "--speed", "20"),
     {"damping": -500, "electrical": True, "speed": 20}),
    (("--creep", "0.004,0.002", "--level", "0.3"), {"creep": (0.004, 0.002), "level": 0.3}),
    (("--electrical", "--f1", "-80"), {"electrical": True, "f1": -80}),
    (("--f1", "150", "--i1q", "700"), {"f1": 150, "i1q": 700}),
]


@pytest.mark.parametrize("args,kw", CASES)
def test_modes_as_the_program_prints_them(args, kw):
    cli = json.loads(run_torsio("modes", *args, "--json").stdout)
    py = torsio.modes(**kw)
    assert py.keys() == cli.keys()
    assert py["drive"] == cli["drive"] and py["wheelset_index"] == cli["wheelset_index"]
    assert py["contact_damping"] == pytest.approx(cli["contact_damping"], rel=1e-12)
    assert len(py["modes"]) == len(cli["modes"]) >= 3
    for a, b in zip(py["modes"], cli["modes"]):
        for k in ("freq_hz", "zeta", "sigma"):
            assert a[k] == pytest.approx(b[k], rel=1e-12, abs=1e-15)
        assert a["energy"] == pytest.approx(b["energy"], rel=1e-12, abs=1e-15)
        for d in a["shape"]:
            assert a["shape"][d] == pytest.approx(b["shape"][d], rel=1e-12, abs=1e-15)
    for k in ("wheelset_freq_hz", "wheelset_zeta", "rotor_speed_per_kNm", "iq_A_per_kNm",
              "iq_A_per_kNm_at_speed", "id_A_per_kNm_at_speed", "iq_A_per_kNm_at_f1",
              "id_A_per_kNm_at_f1", "voltage_limit_hz", "i1q_A_at_f1", "i1d_A_at_f1",
              "full_i1q_A_at_f1", "full_iq_A_per_kNm_at_f1", "full_id_A_per_kNm_at_f1",
              "fw_onset_hz", "fw_onset_hz_no_torque", "top_speed_m_s", "least_iq_A_per_kNm",
              "least_at_f1_hz", "least_at_i1q_A"):
        if k in cli:
            assert py[k] == pytest.approx(cli[k], rel=1e-12)
    assert ("iq_A_per_kNm_at_f1" in py) == ("f1" in kw)


def test_modes_physics_and_errors(tmp_path):
    new, worn = torsio.modes(), torsio.modes("worn")
    # Lighter (worn) wheels stiffen the wheelset mode: 52.86 -> 65.11 Hz.
    assert 50 < new["wheelset_freq_hz"] < 56 and 62 < worn["wheelset_freq_hz"] < 68
    assert torsio.modes(creep=0.1)["wheelset_zeta"] < 0 < new["wheelset_zeta"]
    # The current loop at speed (docs/model.md 4.2): the cross-coupling that decoupling from the
    # references leaves moves part of the response into i1d, so i1q per kN m falls below its
    # standstill value (default drive: 0.0380 A at standstill, 0.0342 A and i1d 0.0454 A at
    # 25 m/s; within 2 %) and, at standstill speed, the two agree within 1 %.
    fast = torsio.modes(speed=25)
    assert fast["iq_A_per_kNm_at_speed"] == pytest.approx(0.0342, rel=0.02)
    assert fast["id_A_per_kNm_at_speed"] == pytest.approx(0.0454, rel=0.02)
    assert fast["iq_A_per_kNm_at_speed"] < 0.95 * fast["iq_A_per_kNm"]
    # At a given stator frequency (torsio_modes_current_at_f1, what a detector given f1 uses):
    # f1 0 is the standstill value; the default drive at 50 Hz (16 m/s) 0.0341 A per kN m; the
    # constant-flux range ends at the inverter's voltage limit, 96 Hz
    assert torsio.modes(f1=0)["iq_A_per_kNm_at_f1"] == pytest.approx(new["iq_A_per_kNm"], rel=1e-9)
    at50 = torsio.modes(f1=50)
    assert at50["iq_A_per_kNm_at_f1"] == pytest.approx(0.0341, rel=0.01)
    assert at50["voltage_limit_hz"] == pytest.approx(96.0, rel=0.01)
    with pytest.raises(ValueError, match="f1"):
        torsio.modes(f1=float("nan"))
    # Field weakening (docs/model.md 4.3): at 131 Hz with 820 A (40 m/s, 5.9 kN m) the flux is
    # weakened to i1d 198 A and the gain 0.0291 A per kN m (simulated 0.0288), the weakening
    # starting at 82.9 Hz; the least over the envelope lies below every value at f1
    fw = torsio.modes(f1=131, i1q=820)
    assert fw["i1d_A_at_f1"] == pytest.approx(198.0, rel=0.01)
    assert fw["iq_A_per_kNm_at_f1"] == pytest.approx(0.0291, rel=0.02)
    assert fw["fw_onset_hz"] == pytest.approx(82.9, rel=0.01)
    assert fw["least_iq_A_per_kNm"] < fw["iq_A_per_kNm_at_f1"] < torsio.modes(f1=131)["iq_A_per_kNm_at_f1"]
    with pytest.raises(ValueError, match="i1q"):
        torsio.modes(i1q=100)
    slow = torsio.modes(speed=0.01)
    assert slow["iq_A_per_kNm_at_speed"] == pytest.approx(slow["iq_A_per_kNm"], rel=0.01)
    with pytest.raises(ValueError, match="exclude"):
        torsio.modes(creep=0.1, damping=1.0)
    with pytest.raises(ValueError, match="level"):
        torsio.modes(level=2)
    bad = tmp_path / "bad.json"
    bad.write_text('{"base": "default", "chain": {"J_R": "heavy"}}')
    with pytest.raises(torsio.TorsioError, match=r"chain\.J_R") as e:
        torsio.modes(bad)
    cli = run_torsio("modes", bad, check=False)
    assert cli.returncode == 1 and str(e.value).split(": ", 1)[1] in cli.stderr


def test_layout_matches_the_library():
    lib = _lib.load()
    table = _lib.read_layout(lib)
    assert _lib.layout_mismatches(table) == []
    for name, cls in _lib.MIRRORS.items():
        assert table[name][0] == ctypes.sizeof(cls)
    assert table["torsio_drive.name"] == (0, 64)
    tlib = _lib.load_trace()
    ttable = _lib.read_layout(tlib, "torsio_py_trace_layout")
    assert _lib.layout_mismatches(ttable, _lib.TRACE_MIRRORS, ()) == []
    assert ttable["torsio_trace.names[0]"][1] == 32 and ttable["torsio_trace.units[0]"][1] == 16


def test_layout_check_catches_a_changed_struct():
    """A mirror that drifted from the header (a field moved, one missing, one too many) is
    reported, field by field."""
    table = _lib.read_layout(_lib.load())
    f = list(_lib.Event._fields_)

    def mirror(fields):
        return type("Event", (ctypes.Structure,), {"_fields_": fields})

    swapped = mirror([f[0], f[2], f[1]] + f[3:])
    missing = mirror(f[:-1])
    extra = mirror(f + [("flags", ctypes.c_uint)])
    old = _lib.MIRRORS["torsio_event"]
    try:
        for m, want in ((swapped, "torsio_event.kind: offset/size 8/4 in C, 12/4 here"),
                        (missing, "torsio_event.detail: in C, missing here"),
                        (extra, "torsio_event.flags: not in the library's layout table")):
            _lib.MIRRORS["torsio_event"] = m
            bad = _lib.layout_mismatches(table)
            assert want in bad, bad
    finally:
        _lib.MIRRORS["torsio_event"] = old
    assert ctypes.sizeof(old) == table["torsio_event"][0]
    # The trace struct's fixed-size name strings: a wrong length is caught too.
    ttable = dict(_lib.read_layout(_lib.load_trace(), "torsio_py_trace_layout"))
    ttable["torsio_trace.names[0]"] = (0, 64)
    assert "torsio_trace.names[0]: element size 64 in C, 32 here" in _lib.layout_mismatches(
        ttable, _lib.TRACE_MIRRORS, ())
