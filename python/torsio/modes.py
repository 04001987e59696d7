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


ENV_SHARE = 0.9  # TORSIO_ENV_SHARE (detect/include/torsio/modes.h)


def modes(drive=None, speed=10.0, creep=None, damping=None, level=None, electrical=False,
          f1=None, i1q=None):
    """Modes of the drive chain linearised around an operating point.

    drive: as for Detector (None: the embedded default). speed: vehicle speed [m/s].
    creep: creep of both wheels, or (left, right) [-]: the contact damping follows from the
    adhesion slope; damping: contact damping per wheel [N m s/rad] (exclusive with creep; neither:
    free wheels); level: adhesion Level, 0 wet .. 1 dry; electrical: include the current loop and
    the lagging speed feed-forward. f1: a stator frequency [Hz] (its sign is ignored): the result
    also carries "iq_A_per_kNm_at_f1" and "id_A_per_kNm_at_f1" (the loop at that frequency and the
    q current i1q [A] (None: 0) with the flux the field weakening sets there, what a detector
    given f1 uses for its limit, torsio_modes_current_at_f1_iq; docs/model.md §4.3), "i1q_A_at_f1",
    "i1d_A_at_f1" (the weakened magnetising current; the rotor flux is Lh times it),
    "full_i1q_A_at_f1", "full_iq_A_per_kNm_at_f1", "full_id_A_per_kNm_at_f1" (the same at the
    drive's full torque there), "fw_onset_hz" (where weakening starts at that i1q),
    "fw_onset_hz_no_torque", "voltage_limit_hz" (the stator frequency of the inverter's voltage
    limit at rated flux without torque), "top_speed_m_s" (the balance speed on level track) and
    "least_iq_A_per_kNm", "least_at_f1_hz", "least_at_i1q_A" (the least i1q per kN m over the
    drive's envelope, torsio_modes_least_current) -- the keys of `torsio modes --f1 HZ --i1q A
    --json`.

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
    if i1q is not None and f1 is None:
        raise ValueError("i1q needs f1 (the q current at that stator frequency)")
    if i1q is not None and not (abs(float(i1q)) <= 1e5):
        raise ValueError(f"i1q {i1q!r} out of range [-1e5, 1e5] A")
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
            res.update(_at_f1(lib, drv, out, abs(float(f1)), 0.0 if i1q is None else float(i1q)))
    off, size = _lib.read_layout(lib)["torsio_drive.name"]
    res["drive"] = ctypes.string_at(ctypes.addressof(drv) + off, size).split(b"\0", 1)[0].decode(
        errors="replace"
    )
    return res


def _at_f1(lib, drv, out, f1, i1q):
    """The loop at stator frequency f1 and q current i1q with the weakened flux, at the drive's
    full torque there, the weakening's onset and the least gain over the envelope (the keys of
    `torsio modes --f1 --i1q --json`, in the same order of computation as cli/cmd_modes.c)."""
    d = ctypes.c_double
    idv, wr, full, f1a, iqa = d(), d(), d(), d(), d()
    r = {}
    i1d = lib.torsio_drive_fw_id_at_f1(drv, f1, i1q, ctypes.byref(wr))
    iq1 = lib.torsio_modes_current_at_f1_iq(drv, ctypes.byref(out), f1, i1q, ctypes.byref(idv))
    r["iq_A_per_kNm_at_f1"] = iq1 * 1e3
    r["id_A_per_kNm_at_f1"] = idv.value * 1e3
    r["i1q_A_at_f1"] = i1q
    r["i1d_A_at_f1"] = i1d
    avail = lib.torsio_drive_torque_avail(drv, wr.value)
    lib.torsio_drive_fw_refs(drv, wr.value, avail, None, ctypes.byref(full), None)
    r["full_i1q_A_at_f1"] = full.value
    iqf = lib.torsio_modes_current_at_f1_iq(drv, ctypes.byref(out), f1, full.value, ctypes.byref(idv))
    r["full_iq_A_per_kNm_at_f1"] = iqf * 1e3
    r["full_id_A_per_kNm_at_f1"] = idv.value * 1e3
    r["fw_onset_hz"] = lib.torsio_drive_fw_onset_hz(drv, i1q)
    r["fw_onset_hz_no_torque"] = lib.torsio_drive_fw_onset_hz(drv, 0.0)
    r["voltage_limit_hz"] = lib.torsio_drive_voltage_limit_hz(drv, lib.torsio_drive_id_rated(drv), 0.0)
    r["top_speed_m_s"] = lib.torsio_drive_top_speed(drv)
    least = lib.torsio_modes_least_current(drv, ctypes.byref(out), 0.0, ENV_SHARE, ctypes.byref(f1a),
                                           ctypes.byref(iqa))
    r["least_iq_A_per_kNm"] = least * 1e3
    r["least_at_f1_hz"] = f1a.value
    r["least_at_i1q_A"] = iqa.value
    return r
