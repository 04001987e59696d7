"""torsio.modes: the linearised wheelset's modes (detect/include/torsio/modes.h) through the
library's torsio_modes_compute, as the same dictionary `torsio modes --json` prints."""

import ctypes

from . import _lib
from ._lib import TorsioError

__all__ = ["modes"]

DOFS = ("R", "G", "HS", "Wl", "Wr")  # enum torsio_dof
ELEMS = ("gear", "clutch_r", "clutch_l", "axle")  # enum torsio_elem


def _pair(name, x, lo, hi):
    v = (float(x), float(x)) if isinstance(x, (int, float)) else tuple(float(y) for y in x)
    if len(v) != 2 or not all(lo <= y <= hi for y in v):
        raise ValueError(f"{name} {x!r}: one value or (left, right), each in [{lo:g}, {hi:g}]")
    return v


def modes(drive=None, speed=10.0, creep=None, damping=None, level=None, electrical=False,
          f1=None):
    """Modes of the drive chain linearised around an operating point.

    drive: as for Detector (None: the embedded default). speed: vehicle speed [m/s].
    creep: creep of both wheels, or (left, right) [-]: the contact damping follows from the
    adhesion slope; damping: contact damping per wheel [N m s/rad] (exclusive with creep; neither:
    free wheels); level: adhesion Level, 0 wet .. 1 dry; electrical: include the current loop and
    the lagging speed feed-forward. f1: a stator frequency [Hz] (its sign is ignored): the result
    also carries "iq_A_per_kNm_at_f1" and "id_A_per_kNm_at_f1" (the loop at that frequency, what a
    detector given f1 uses for its limit, torsio_modes_current_at_f1) and "voltage_limit_hz" (the
    stator frequency of the inverter's voltage limit at rated flux without torque) -- the keys of
    `torsio modes --f1 HZ --json`.

    Returns {"contact_damping": [l, r], "modes": [{"freq_hz", "zeta", "sigma", "energy": {...},
    "shape": {dof: {"abs", "arg"}}}, ...], "wheelset_index", and when there is a wheelset mode
    "wheelset_freq_hz", "wheelset_zeta", "rotor_speed_per_kNm", "iq_A_per_kNm" (the current
    loop at standstill: what the detector's limit uses), "iq_A_per_kNm_at_speed" and
    "id_A_per_kNm_at_speed" (the loop's two-axis response at `speed` without torque, docs/model.md
    §4.2); "drive": its name} -- the keys of `torsio modes --json`. Errors raise TorsioError with
    the library's message."""
    if creep is not None and damping is not None:
        raise ValueError("creep and damping exclude each other")
    lib = _lib.load()
    drv = _lib.drive_buffer(lib, drive)
    op = _lib.Op()
    lib.torsio_op_free(ctypes.byref(op))
    if not (0.0 < float(speed) <= 150.0):
        raise ValueError(f"speed {speed!r} out of range (0, 150] m/s")
    op.v0 = float(speed)
    if level is not None:
        op.level[:] = _pair("level", level, 0.0, 1.0)
    if creep is not None:
        op.creep[:] = _pair("creep", creep, 0.0, 1.0)
        op.damping_given = 0
    if damping is not None:
        op.d_w[:] = _pair("damping", damping, -1e8, 1e8)
        op.damping_given = 1
    op.electrical = 1 if electrical else 0
    if f1 is not None and not (abs(float(f1)) <= 1e4):
        raise ValueError(f"f1 {f1!r} out of range [-1e4, 1e4] Hz")
    out = _lib.Modes()
    msg = ctypes.create_string_buffer(512)
    if lib.torsio_modes_compute(drv, ctypes.byref(op), ctypes.byref(out), msg, len(msg)) != 0:
        raise TorsioError(msg.value.decode(errors="replace"))
    res = {"contact_damping": [out.d_w[0], out.d_w[1]], "modes": []}
    for k in range(out.n):
        m = out.mode[k]
        res["modes"].append(
            {
                "freq_hz": m.freq,
                "zeta": m.zeta,
                "sigma": m.sigma,
                "energy": {e: m.energy[j] for j, e in enumerate(ELEMS)},
                "shape": {d: {"abs": m.shape_abs[j], "arg": m.shape_arg[j]} for j, d in enumerate(DOFS)},
            }
        )
    res["wheelset_index"] = out.wheelset
    if out.wheelset >= 0:
        w = out.mode[out.wheelset]
        res["wheelset_freq_hz"] = w.freq
        res["wheelset_zeta"] = w.zeta
        res["rotor_speed_per_kNm"] = out.rotor_per_axle * 1e3
        res["iq_A_per_kNm"] = out.iq_per_axle * 1e3
        idv = ctypes.c_double()
        iq = lib.torsio_modes_current_at(drv, ctypes.byref(out), op.v0, 0.0, ctypes.byref(idv))
        res["iq_A_per_kNm_at_speed"] = iq * 1e3
        res["id_A_per_kNm_at_speed"] = idv.value * 1e3
        if f1 is not None:
            iq1 = lib.torsio_modes_current_at_f1(drv, ctypes.byref(out), abs(float(f1)),
                                                 ctypes.byref(idv))
            res["iq_A_per_kNm_at_f1"] = iq1 * 1e3
            res["id_A_per_kNm_at_f1"] = idv.value * 1e3
            res["voltage_limit_hz"] = lib.torsio_drive_voltage_limit_hz(
                drv, lib.torsio_drive_id_rated(drv), 0.0)
    off, size = _lib.read_layout(lib)["torsio_drive.name"]
    res["drive"] = ctypes.string_at(ctypes.addressof(drv) + off, size).split(b"\0", 1)[0].decode(
        errors="replace"
    )
    return res
