#!/usr/bin/python3
"""Held-out-style stress harness for `torsio detect` (issue 7's required behaviours).

Synthesises i1q recordings the way a user would have them (raw float32, CSV with a time column,
int16 WAV near full scale, float WAV, FLAC), runs the `torsio detect --json` CLI on each and
checks the issue's stated requirements across a class of inputs: sample rates, DC levels
(negative = braking), noise levels, the embedded drives and drive JSONs of other wheelset modes
(bench/stress/drives/), and the input formats with --scale.

    /usr/bin/python3 bench/stress/stress.py --torsio build-rel/cli/torsio [--out DIR]
        [--only SUBSTR[,SUBSTR...]] [--quick] [--md FILE] [--json FILE] [-v]

Exit status 0 when every case passes, 1 when some fail, 2 on a harness error. Needs numpy
(and scipy for WAV, the `flac` program for FLAC; cases needing a missing tool are skipped).

Signals: i1q = DC + white Gaussian noise (rms sigma) + oscillations, lines, steps, outliers.
Oscillation amplitudes are multiples of the torsion limit (5 kN m axle torque) converted to i1q
with the linear model's i1q per axle torque at the oscillation's frequency
(`torsio modes DRIVE --electrical --sweep wear --json`, interpolated over the wear sweep, the
transfer the detector plans with). The band is the one `torsio detect` prints for the drive.

Requirements checked (issue 7, "Required behaviour"), with the harness's named bounds:
  L_USUAL   an oscillation over the limit is flagged within the usual latency whenever it starts:
            detect.h states min_duration (0.1 s) + 0.1-0.2 s after the crossing; the harness
            allows 0.4 s (that plus about one hop) for an abrupt onset at >= 1.5x the limit
  FIRST_BY  one present from the first sample is flagged within 1 s of the start
  BLOCK     the flag stays up while the oscillation does: no gap longer than one analysis block
            (about seven periods of the mode, detect.h)
  CLEAR_BY  it clears within 0.5 s after the oscillation ends
  FERR      reported frequency within 0.5 Hz on oscillations of >= 0.5 s
  SETTLE    a single outlier changes no decision more than 0.3 s after it
  Nothing else: no torsion, slip or warning event outside [t0 - 0.5 s, t1 + CLEAR_BY] of an
  expected oscillation (stationary unexplained lines over the limit may be flagged where the
  issue says so; those events are listed, not counted as false).
"""
import argparse
import json
import math
import os
import re
import resource
import shutil
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import phases_real  # noqa: E402  (round-10 family: simulated phase currents as recorded)

LIMIT_KNM = 5.0  # the detector's default torsion limit (--min-axle)
L_USUAL = 0.4  # s, usual latency bound for an abrupt onset (see above)
FIRST_BY = 1.0  # s
CLEAR_BY = 0.5  # s
FERR = 0.5  # Hz
SETTLE = 0.3  # s
EARLY = 0.5  # s, a flag raised this long before an onset still counts as its detection
IDENT = 1.5  # Hz, an event this close to an oscillation's frequency is its detection where a
# stationary line elsewhere in the band may be flagged at the same time
GRID = 0.005
AMP_TOL = 0.2  # relative: the format/--scale cases check the reported amplitude (a scale
# applied wrongly is a factor, not 20 %; the peak estimate over blocks reads a little high)
SLIP_BY = 0.15  # s: detect.h states slip flagged about 50-60 ms after the i1q dip begins; the
# issue's goal is a median of 50 ms after the adhesion loss; 0.15 s allows a slow 100 ms sag
SLIP_EARLY = 0.05  # s: a slip flag this long before the sag's start still counts as its detection
FA_PER_H = 0.1  # the detector's default false-alarm target (--false-alarm)  # s, timeline resolution for the outlier comparison

HERE = os.path.dirname(os.path.abspath(__file__))


# ----------------------------------------------------------------------------- drives
class Drive:
    def __init__(self, torsio, arg):
        self.arg = arg
        self.name = os.path.splitext(os.path.basename(arg))[0]
        out = subprocess.run([torsio, "modes", arg, "--electrical", "--sweep", "wear", "--json"],
                             capture_output=True, text=True, check=True).stdout
        # points where no mode is the wheelset's (it veers into another near the worn end)
        # carry no wheelset_freq_hz: left out
        pts = [p for p in json.loads(out)["points"] if "wheelset_freq_hz" in p]
        f = np.array([p["wheelset_freq_hz"] for p in pts])
        iq = np.array([p["iq_A_per_kNm"] for p in pts])
        o = np.argsort(f)
        self.sw_f, self.sw_iq = f[o], iq[o]
        # the band and mode the detector plans for: its summary line
        r = subprocess.run([torsio, "detect", "-", "--rate", "5000", "--drive", arg],
                           input=b"\0" * 40000, capture_output=True)
        err = r.stderr.decode()
        m = re.search(r"band ([0-9.]+)-([0-9.]+) Hz, mode ([0-9.]+) Hz", err)
        if not m:
            raise RuntimeError("no band in: " + err)
        self.lo, self.hi, self.fmode = (float(m.group(i)) for i in (1, 2, 3))
        self.block = 7.0 / self.fmode

    def iq_per_knm(self, f):
        return float(np.interp(f, self.sw_f, self.sw_iq))

    def lim_A(self, f):
        return LIMIT_KNM * self.iq_per_knm(f)


# ----------------------------------------------------------------------------- signals
class Sig:
    """One synthetic recording: samples plus what is expected of the detector."""

    def __init__(self, cfg, dur, seed):
        self.cfg = cfg
        self.fs = cfg["fs"]
        self.n = int(round(dur * self.fs))
        self.t = np.arange(self.n) / self.fs
        self.rng = np.random.default_rng(seed)
        self.x = cfg["dc"] + cfg["sigma"] * self.rng.standard_normal(self.n)
        self.osc = []  # (t0, t1, f, amp_A, hold)
        self.lines = []  # (f, amp, flag_ok): stationary lines; flag_ok = may be flagged
        self.gaps = []  # (t0, t1)
        self.outliers = []  # t
        self.slips = []  # (t0, t1): i1q sags like an adhesion loss
        self.phases = None  # dict: write phase currents instead of i1q (see write_phases)
        self.args = []  # further torsio detect options the case needs (e.g. --lines)

    def add_osc(self, t0, t1, f, amp, hold=True, ramp=0.0):
        m = (self.t >= t0) & (self.t < t1)
        ph = self.rng.uniform(0, 2 * np.pi)
        env = np.ones(m.sum())
        if ramp > 0:
            env = np.minimum(1.0, (self.t[m] - t0) / ramp)
        self.x[m] += amp * env * np.sin(2 * np.pi * f * self.t[m] + ph)
        self.osc.append((t0, t1, f, amp, hold))

    def add_line(self, f, amp, flag_ok=False, fdot=0.0):
        ph = self.rng.uniform(0, 2 * np.pi)
        self.x += amp * np.sin(2 * np.pi * (f * self.t + 0.5 * fdot * self.t ** 2) + ph)
        self.lines.append((f, amp, flag_ok))

    def noise_step(self, t0, t1, factor):
        m = (self.t >= t0) & (self.t < t1)
        self.x[m] += math.sqrt(factor ** 2 - 1) * self.cfg["sigma"] * self.rng.standard_normal(m.sum())

    def outlier(self, t, v):
        k = int(round(t * self.fs))
        self.x[k] = v
        self.outliers.append(t)

    def dip(self, t0, depth, dur):
        """A slip-like sag: |i1q| falls by depth [A] over dur [s] from t0 and levels off."""
        m = self.t >= t0
        # the sign from the i1q level at t0 (a variant may set its own level, e.g. the --phases
        # braking cases, whose configuration's dc is 0): |i1q| falls
        k0 = int(np.argmax(m))
        lvl = float(np.median(self.x[max(0, k0 - int(0.05 * self.fs)):k0 + 1]))
        sgn = -1.0 if lvl >= 0 else 1.0
        self.x[m] += sgn * depth * np.minimum(1.0, (self.t[m] - t0) / dur)
        self.slips.append((t0, t0 + dur))

    def commands(self, steps, fb=150.0):
        """Commanded changes (t, rise s, delta A; rise 0: a step) through a first-order current
        loop of bandwidth fb [Hz], as the controller's reference reaches i1q."""
        c = np.zeros(self.n)
        for (t0, rise, d) in steps:
            m = self.t >= t0
            c[m] += d * (np.minimum(1.0, (self.t[m] - t0) / rise) if rise > 0 else 1.0)
        a = 1.0 - math.exp(-2 * math.pi * fb / self.fs)
        y = np.empty(self.n)
        acc = 0.0
        for i in range(self.n):  # the loop's lag; fine at these lengths
            acc += a * (c[i] - acc)
            y[i] = acc
        self.x += y

    def gap(self, t0, t1):
        m = (self.t >= t0) & (self.t < t1)
        self.x[m] = np.nan
        self.gaps.append((t0, t1))


def write_phases(sig, path):
    """Phase currents of the field-oriented i1q (sig.x) and i1d, the flux frame at f1(t) =
    f1_0 + f1_dot t: i = (i1d + j i1q) e^{j theta}, a = Re i, b, c 120 degrees on; each phase with
    its sensor offset, gain and white noise of rms sigma; raw float32, 2 or 3 channels."""
    ph = sig.phases
    th = 2 * np.pi * (ph["f1_0"] * sig.t + 0.5 * ph["f1_dot"] * sig.t ** 2)
    i = (ph["i1d"] + 1j * sig.x) * np.exp(1j * th)
    rng = np.random.default_rng(ph["seed"])
    # inverter dead-time harmonics: space-vector components at order k of the fundamental's
    # angle (k = -5, +7, -11, +13: 6 n -+ 1, negative / positive sequence), rel = fraction of |i|
    mag = np.abs(i)
    for (k, rel) in ph.get("harm", ()):
        i = i + rel * mag * np.exp(1j * (k * th + rng.uniform(0, 2 * np.pi)))
    # PWM ripple: the carrier sideband m fsw + n f1 of the phase currents, amp [A] (entries
    # (m fsw, n, amp)); a positive-sequence space vector for n = 1 mod 3, negative for n = 2 mod 3
    for (fc, nn, amp) in ph.get("ripple", ()):
        sq = 1.0 if nn % 3 == 1 else -1.0
        i = i + amp * np.exp(1j * sq * (2 * np.pi * fc * sig.t + nn * th + rng.uniform(0, 2 * np.pi)))
    abc = [np.real(i), np.real(i * np.exp(-2j * np.pi / 3)), np.real(i * np.exp(2j * np.pi / 3))]
    if os.environ.get("STRESS_TRUE_PARK"):  # diagnostic: i1q of the same content, true angle
        q1 = np.imag(i * np.exp(-1j * th)) + ph["sigma"] * rng.standard_normal(sig.n)
        q1.astype("<f4").tofile(path)
        return ["--rate", str(sig.fs)]
    out = []
    for k in range(ph["n"]):
        v = ph["gain"][k] * abc[k] + ph["offset"][k] + ph["sigma"] * rng.standard_normal(sig.n)
        if "adc" in ph:  # (bits, full scale A): the recorder's converter, clipped
            bits, fsA = ph["adc"]
            lsb = 2.0 * fsA / (1 << bits)
            v = np.clip(np.round(v / lsb), -(1 << (bits - 1)), (1 << (bits - 1)) - 1) * lsb
        out.append(v)
    np.stack(out, axis=1).astype("<f4").tofile(path)
    args = ["--rate", str(sig.fs), "--channels", str(ph["n"]), "--phases", ",".join(str(k) for k in range(ph["n"]))]
    if "id0" in ph:
        args += ["--id0", repr(ph["id0"])]
    if float(np.median(sig.x)) < 0.0:  # a braking recording: the user says so (docs/phases.md)
        args += ["--braking"]
    return args


def write(sig, path, fmt, scale):
    """Write sig in a user's format; return the extra CLI arguments it needs."""
    if getattr(sig, "writer", None) is not None:  # a family that writes its own recording
        return sig.writer(sig, path)
    if sig.phases is not None:
        return write_phases(sig, path)
    x = sig.x / scale
    fs = sig.fs
    if fmt == "f32":
        x.astype("<f4").tofile(path)
        return ["--rate", str(fs)] + (["--scale", repr(scale)] if scale != 1 else [])
    if fmt == "csv":
        with open(path, "w") as f:
            f.write("t,i1q\n")
            t = np.arange(sig.n) / fs
            s = np.char.mod("%.9f", t)
            v = np.where(np.isnan(x), "nan", np.char.mod("%.6f", np.nan_to_num(x)))
            f.write("\n".join(np.char.add(np.char.add(s, ","), v)))
            f.write("\n")
        return ["--scale", repr(scale)] if scale != 1 else []
    import scipy.io.wavfile as wavfile
    if fmt == "wavf":
        wavfile.write(path, int(fs), x.astype(np.float32))
        return ["--scale", repr(scale)] if scale != 1 else []
    if fmt in ("wav24", "flac24"):
        # 24-bit PCM (recorders' usual depth): scale = amperes at full scale, 2^23 counts
        import wave
        q = np.clip(np.round(x * 8388608.0), -8388608, 8388607).astype("<i4")
        b24 = q.view(np.uint8).reshape(-1, 4)[:, :3].tobytes()
        if fmt == "wav24":
            with wave.open(path, "wb") as w:
                w.setnchannels(1)
                w.setsampwidth(3)
                w.setframerate(int(fs))
                w.writeframes(b24)
        else:
            subprocess.run(["flac", "-s", "-f", "--force-raw-format", "--endian=little", "--sign=signed",
                            "--channels=1", "--bps=24", "--sample-rate=%d" % int(fs), "-o", path, "-"],
                           input=b24, check=True)
        return ["--scale", repr(scale)]
    if fmt in ("wav16", "flac16"):
        # scale = amperes at full scale (libsndfile's normalised float x --scale)
        q = np.clip(np.round(x * 32768.0), -32768, 32767).astype("<i2")
        wp = path if fmt == "wav16" else path + ".wav"
        wavfile.write(wp, int(fs), q)
        if fmt == "flac16":
            subprocess.run(["flac", "-s", "-f", "-o", path, wp], check=True)
            os.unlink(wp)
        return ["--scale", repr(scale)]
    raise ValueError(fmt)


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_detect(torsio, path, extra, drive):
    t0 = child_cpu()
    r = subprocess.run([torsio, "detect", path, "--json", "--drive", drive.arg] + extra,
                       capture_output=True, text=True)
    ev = []
    for line in r.stdout.splitlines():
        line = line.strip()
        if line.startswith("{"):
            ev.append(json.loads(line))
    return r.returncode, ev, r.stderr, child_cpu() - t0


# ----------------------------------------------------------------------------- checks
def oracle_latency(amp, sigma, fs):
    """Sequential-test latency limit of bench/oracle.c for a step in amplitude amp [A] in white
    noise of rms sigma at rate fs: I = C/N0 with C = amp^2/2, N0 = 2 sigma^2/fs (one-sided);
    latency (ln(T_FA I) - 1)/I at the false-alarm target's mean time between false alarms."""
    if sigma <= 0:
        return 0.0
    i = (amp * amp / 2) / (2 * sigma * sigma / fs)
    tfa = 3600.0 / FA_PER_H
    return max(0.0, (math.log(tfa * i) - 1) / i)



def intervals(ev, kinds=("torsion",)):
    return sorted((e["t_start"], e["t_end"], e) for e in ev if e["kind"] in kinds)


def fmt_ev(e):
    return "%s %.3f-%.3f %.2fHz %.3gA" % (e["kind"][0], e["t_start"], e["t_end"],
                                         e["freq_hz"] if e["freq_hz"] is not None else float("nan"),
                                         e["amp_A"] if e["amp_A"] is not None else float("nan"))


def check(sig, drive, rc, ev, err, dur, amp_check=False):  # noqa: C901
    """Return a list of (name, ok, detail) for one run."""
    res = []
    if rc != 0:
        res.append(("exit", False, "rc %d: %s" % (rc, err.strip().splitlines()[-1:] if err else "")))
        return res
    tor = intervals(ev)
    ok_line = [l for l in sig.lines if l[2]]
    windows = []
    for (t0, t1, f, amp, hold) in sig.osc:
        windows.append((t0 - EARLY, t1 + CLEAR_BY))
        # the latency goal is <= 2x the oracle: where noise makes that longer than the
        # usual latency (a low-SNR case), the bound is 2x the oracle
        orc = oracle_latency(amp, sig.cfg["sigma"], sig.fs)
        bound = FIRST_BY if t0 < 1e-9 else L_USUAL
        bound = max(bound, 2 * orc + (FIRST_BY - L_USUAL if t0 < 1e-9 else 0.0))
        hits = [(a, b, e) for (a, b, e) in tor if t0 - EARLY <= a <= t1 + CLEAR_BY or a < t0 <= b]
        if ok_line:
            # a flagged line may hold the flag already: only events at this oscillation's
            # frequency (within IDENT) count as its detection
            hits = [h for h in hits if h[2]["freq_hz"] is not None and abs(h[2]["freq_hz"] - f) <= IDENT]
        first = [h for h in hits if h[0] >= t0 - EARLY]
        cover = [h for h in hits if h[0] < t0 - EARLY]
        tag = "osc %.1f-%.1fs %.2fHz %.2fA" % (t0, t1, f, amp)
        if 2 * orc > L_USUAL:
            tag += " (low SNR: oracle %.2f s)" % orc
        if cover:
            lat = 0.0
            e = cover[0][2]
        elif first:
            lat = first[0][0] - t0
            e = first[0][2]
        else:
            res.append(("detect", False, tag + ": not flagged"))
            continue
        res.append(("detect", lat <= bound, "%s: latency %.3f s (bound %.2f)" % (tag, lat, bound)))
        if t1 - t0 >= 0.5:
            fe = e["freq_hz"]
            ok = fe is not None and abs(fe - f) <= FERR
            res.append(("freq", ok, "%s: reported %s Hz" % (tag, "%.2f" % fe if fe is not None else "null")))
            if amp_check:
                ea = e["amp_A"]
                ok = ea is not None and abs(ea / amp - 1) <= AMP_TOL
                res.append(("amp", ok, "%s: reported %s A" % (tag, "%.3g" % ea if ea is not None else "null")))
        if hold:
            # union of torsion intervals from the first raise to t1: no gap > one block
            a0 = min(h[0] for h in hits)
            cur = a0
            worst = 0.0
            for (a, b, _) in hits:
                if a > cur:
                    worst = max(worst, a - cur)
                cur = max(cur, b)
            if cur < t1:
                worst = max(worst, t1 - cur)  # dropped before the oscillation ended
            res.append(("hold", worst <= drive.block + 1e-9,
                        "%s: longest gap %.3f s (block %.3f), %d events" % (tag, worst, drive.block, len(hits))))
            if t1 < sig.n / sig.fs - CLEAR_BY:
                last = max(h[1] for h in hits)
                res.append(("clear", last <= t1 + CLEAR_BY,
                            "%s: cleared %.3f s after the end" % (tag, last - t1)))
    for (t0, t1) in sig.slips:
        windows.append((t0 - SLIP_EARLY, t1 + CLEAR_BY))
        sl = [e for e in ev if e["kind"] == "slip" and t0 - SLIP_EARLY <= e["t_start"] <= t1 + CLEAR_BY]
        tag = "sag %.2f-%.2fs" % (t0, t1)
        if len(sig.slips) > 1 and any(e["kind"] == "slip" and e["t_start"] < t0 - SLIP_EARLY
                                      and e["t_end"] > t0 for e in ev):
            # a re-slip while the flag of the one before is still up: covered
            res.append(("slip", True, tag + ": covered by a slip flag already up"))
        elif not sl:
            res.append(("slip", False, tag + ": no slip flag"))
        else:
            lat = sl[0]["t_start"] - t0
            res.append(("slip", lat <= SLIP_BY, "%s: slip flag %.3f s after it began (bound %.2f)" % (tag, lat, SLIP_BY)))
        tw = [e for e in ev if e["kind"] == "torsion" and t0 - SLIP_EARLY <= e["t_start"] <= t1 + CLEAR_BY]
        if tw and not sig.osc:
            res.append(("slipnotor", False, "%s: torsion flag %s" % (tag, fmt_ev(tw[0]))))
    # an event at a flagged line's own frequency says that nothing explains it (issue 7)
    at_line = [e for e in ev if e["kind"] == "torsion" and e["freq_hz"] is not None and any(
        abs(e["freq_hz"] - l[0]) <= 1.0 for l in ok_line)]
    if at_line:
        marked = [e for e in at_line if e.get("unexplained") == 1]
        res.append(("unexpl", len(marked) == len(at_line),
                    "%d of %d events at the line marked unexplained" % (len(marked), len(at_line))))
    false = []
    for e in ev:
        a = e["t_start"]
        if any(w0 <= a <= w1 for (w0, w1) in windows):
            continue
        if e["kind"] in ("torsion", "warning") and ok_line and e["freq_hz"] is not None and any(
                abs(e["freq_hz"] - l[0]) <= 1.0 for l in ok_line):
            continue
        false.append(e)
    res.append(("false", not false, "%d unexpected: %s" % (len(false), "; ".join(fmt_ev(e) for e in false[:4]))))
    if sig.gaps:
        warned = "gap" in err and "warning" in err
        res.append(("gapwarn", warned, "stderr: " + " | ".join(l for l in err.splitlines() if "gap" in l)[:200]))
    return res


# ----------------------------------------------------------------------------- cases
def cases_core(cfg, drive):
    """(name, dur, builder) list: builder(sig) adds the content."""
    fm = drive.fmode
    L = drive.lim_A
    out = []
    out.append(("quiet", 12.0, lambda s: None))
    out.append(("start0_3x", 6.0, lambda s: s.add_osc(0.0, 4.0, fm, 3 * L(fm))))
    out.append(("start0_1.5x", 6.0, lambda s: s.add_osc(0.0, 4.0, fm, 1.5 * L(fm))))
    out.append(("ready0.5_3x", 6.0, lambda s: s.add_osc(0.5, 2.5, fm, 3 * L(fm))))
    for t0 in (0.2, 1.3, 2.5, 4.1):
        out.append(("onset%.1f_1.5x" % t0, 7.0, lambda s, t0=t0: s.add_osc(t0, t0 + 1.5, fm, 1.5 * L(fm))))
    for k in (1.5, 3, 10, 100):
        out.append(("sustain20s_%gx" % k, 25.0, lambda s, k=k: s.add_osc(2.0, 22.0, fm, k * L(fm))))
    out.append(("rec5s_osc2.5", 5.0, lambda s: s.add_osc(2.5, 5.0, fm, 3 * L(fm))))
    fr = [drive.lo, drive.lo + 0.3] + list(np.linspace(drive.lo + 1, drive.hi - 1, 5)) + [drive.hi - 0.3, drive.hi]
    for f in fr:
        out.append(("band%.2f_3x" % f, 6.0, lambda s, f=f: s.add_osc(3.0, 4.0, f, 3 * L(f))))
    for k in (2, 4, 8):
        out.append(("noisestep_x%d" % k, 14.0, lambda s, k=k: s.noise_step(4.0, 10.0, k)))
    for v in (2048.0, -2048.0, 1e6):
        out.append(("outlier_quiet_%g" % v, 10.0, lambda s, v=v: s.outlier(5.0, v)))
    return out


def cases_special(cfg, drive):
    fm = drive.fmode
    L = drive.lim_A
    out = []
    # a stationary in-band line of 1 A from the start + a real oscillation elsewhere
    if drive.name == "default":
        lf = [57.0, 60.0]
    else:
        # two frequencies in the band, at least 2.5 Hz (a few block resolutions) from the mode
        lf = [f for f in (fm + 4.0, fm + 7.0, fm - 4.0, fm - 7.0, fm + 2.5, fm - 2.5)
              if drive.lo + 0.5 <= f <= drive.hi - 0.5][:2]
    for f in lf:
        for knm in (13.0, 26.0):
            out.append(("line%.1f_1A+osc%gkNm" % (f, knm), 10.0,
                        lambda s, f=f, knm=knm: (s.add_line(f, 1.0, flag_ok=True),
                                                 s.add_osc(4.0, 6.0, fm, knm * drive.iq_per_knm(fm)))))
    # a line below the limit (half of it) never flags and hides nothing; a 1 A line alone may
    # be flagged (unexplained, over the limit) but only at its own frequency
    f = lf[0] if lf else fm + 4.0
    # the same 1 A line listed as known (--lines): nothing at it, the oscillation found
    for knm in (13.0, 26.0):
        out.append(("linelisted%.1f_1A+osc%gkNm" % (f, knm), 10.0,
                    lambda s, knm=knm: (s.add_line(f, 1.0), s.args.extend(["--lines", "%g" % f]),
                                        s.add_osc(4.0, 6.0, fm, knm * drive.iq_per_knm(fm)))))
    out.append(("linehalflim_%.1f+osc3x" % f, 10.0,
                lambda s: (s.add_line(f, 0.5 * L(f)), s.add_osc(4.0, 6.0, fm, 3 * L(fm)))))
    out.append(("linehalflim_%.1f_quiet" % f, 10.0, lambda s: s.add_line(f, 0.5 * L(f))))
    out.append(("line%.1f_1A_alone" % f, 10.0, lambda s: s.add_line(f, 1.0, flag_ok=True)))
    # f1 line 2 A with 1 A 2 f1 in band + an oscillation at the mode (26 kN m) / alone
    f2 = fm + 5.0 if fm + 5.0 < drive.hi - 1 else fm - 4.0
    f1 = f2 / 2
    out.append(("f1_2A+2f1_1A_quiet", 10.0, lambda s: (s.add_line(f1, 2.0), s.add_line(2 * f1, 1.0))))
    out.append(("f1_2A+2f1_1A+osc26kNm", 10.0,
                lambda s: (s.add_line(f1, 2.0), s.add_line(2 * f1, 1.0), s.add_osc(4.0, 6.0, fm, 26 * drive.iq_per_knm(fm)))))
    # inverter 6 f1 in band, 12 f1 above (about 3 m/s for the default drive)
    f6 = fm + 4.5 if fm + 4.5 < drive.hi - 1 else fm - 3.0
    g1 = f6 / 6
    out.append(("6f1_2A+12f1_1A_quiet", 10.0, lambda s: (s.add_line(6 * g1, 2.0), s.add_line(12 * g1, 1.0))))
    out.append(("6f1_2A+12f1_1A+osc3x", 10.0,
                lambda s: (s.add_line(6 * g1, 2.0), s.add_line(12 * g1, 1.0), s.add_osc(4.0, 6.0, fm, 3 * L(fm)))))
    # accelerating through: f1 rises 1 Hz/s (6 f1 sweeps 6 Hz/s through the band)
    g0 = (drive.lo - 6) / 6
    out.append(("6f1_12f1_sweep_quiet", 10.0,
                lambda s: (s.add_line(6 * g0, 2.0, fdot=6.0), s.add_line(12 * g0, 1.0, fdot=12.0))))
    # outlier during a sustained oscillation: compared with the same run without it
    # (handled in run_case via 'pair')
    # NaN gaps: 50 ms at 5 s between two oscillations; and inside a sustained one
    out.append(("nangap_between", 11.0,
                lambda s: (s.add_osc(2.0, 4.0, fm, 3 * L(fm)), s.add_osc(7.0, 9.0, fm, 3 * L(fm)), s.gap(5.0, 5.05))))
    out.append(("nangap_inside", 11.0, lambda s: (s.add_osc(2.0, 9.0, fm, 3 * L(fm)), s.gap(5.0, 5.05))))
    return out


def cases_slip(cfg, drive):
    """Slip-like sags and commanded changes in i1q alone."""
    out = []
    # a slip needs tractive (or braking) effort: at |i1q| ~ 0 there is no adhesion to lose
    sags = ((5.0, 0.05), (5.0, 0.1), (10.0, 0.075)) if abs(cfg["dc"]) >= 50.0 else ()
    for (depth, dur) in sags:
        out.append(("slipsag_%gA_%gms" % (depth, 1e3 * dur), 10.0, lambda s, d=depth, u=dur: s.dip(5.0, d, u)))
    # the drive's demand ramp (20 kN m/s), the protection's ramps (-50, +5 kN m/s) and steps,
    # in A of i1q through the torque constant 1.5 p Lh/L2 psi2
    kt = 1.5 * 3 * 0.00843 / (0.00843 + 0.000396) * 2.7
    sg = 1.0 if cfg["dc"] >= 0 else -1.0
    steps = [(3.0, 300 / (20e3 / kt), sg * 300.0), (5.0, 300 / (50e3 / kt), -sg * 300.0),
             (6.0, 200 / (5e3 / kt), sg * 200.0), (9.0, 0, -sg * 150.0), (11.0, 0, sg * 50.0),
             (13.0, 0, -sg * 5.0), (14.0, 0, sg * 20.0), (15.5, 0.05, -sg * 30.0)]
    out.append(("cmd_ramps_steps", 18.0, lambda s: s.commands(steps)))
    return out


def cases_phases(cfg, drive):
    """Three (or two) phase currents through --phases: f1 ramping 20 -> 40 Hz over 10 s (2 f1
    sweeps the band), sensor offsets 0.3 / -0.2 / 0.1 A and gain errors 1e-4 / -5e-5 / -5e-5 (the
    simulator's defaults: lines at f1, 0.29 A, and 2 f1 in dq); "ideal": none; "gain0.2pct":
    gain errors +-0.2 % (uncalibrated Hall sensors are specified to about 1 %: a 2 f1 line of
    ~0.7 A); "harsh": 2 / -1.5 / 0.5 A and 1 %."""
    fm = drive.fmode
    L = drive.lim_A
    base = dict(i1d=320.0, f1_0=20.0, f1_dot=2.0, offset=[0.3, -0.2, 0.1],
                gain=[1.0001, 0.99995, 0.99995], n=3, sigma=0.5)
    out = []

    def P(**kw):
        d = dict(base)
        d.update(kw)
        return d
    variants = [("3ph", P(), 600.0), ("3ph_ideal", P(offset=[0, 0, 0], gain=[1, 1, 1]), 600.0),
                ("3ph_gain0.2pct", P(gain=[1.002, 0.998, 1.0]), 600.0),
                ("3ph_harsh", P(offset=[2.0, -1.5, 0.5], gain=[1.01, 0.99, 1.0]), 600.0),
                ("2ph", P(n=2), 600.0), ("3ph_light_iq20", P(), 20.0),
                ("3ph_small_id40_iq15", P(i1d=40.0, id0=40.0), 15.0), ("3ph_braking", P(), -600.0),
                ("3ph_f1const31", P(f1_0=31.0, f1_dot=0.0), 600.0)]
    for (vn, ph, dc) in variants:
        def mk(content, ph=ph, dc=dc):
            def b(s):
                s.x += dc - s.cfg["dc"]  # i1q level of this variant
                s.phases = dict(ph, seed=int(s.rng.integers(1 << 30)))
                content(s)
            return b
        out.append(("ph_%s_quiet" % vn, 10.0, mk(lambda s: None)))
        out.append(("ph_%s_osc3x" % vn, 10.0, mk(lambda s: s.add_osc(4.0, 6.0, fm, 3 * L(fm)))))
        out.append(("ph_%s_start0_3x" % vn, 6.0, mk(lambda s: s.add_osc(0.0, 4.0, fm, 3 * L(fm)))))
        if abs(dc) > 100:
            out.append(("ph_%s_slipsag5A" % vn, 10.0, mk(lambda s: s.dip(5.0, 5.0, 0.075))))
    return out


# ----------------------------------------------------------------------------- runner
class Runner:
    def __init__(self, a):
        self.a = a
        self.torsio = a.torsio
        self.out = a.out
        os.makedirs(self.out, exist_ok=True)
        self.rows = []
        self.drives = {}
        self.cpu = 0.0
        self.rep = 0

    def drive(self, arg):
        if arg not in self.drives:
            self.drives[arg] = Drive(self.torsio, arg)
        return self.drives[arg]

    def want(self, name):
        if not self.a.only:
            return True
        return any(s in name for s in self.a.only.split(","))

    def one(self, cfgname, cfg, case, dur, build, seed, fmt="f32", scale=1.0, compare=None,
            record=True):
        name = "%s/%s" % (cfgname, case)
        if record and not self.want(name):
            return None
        if self.a.seeds > 1:
            name += "#%d" % self.rep
        drive = self.drive(cfg["drive"])
        sig = Sig(cfg, dur, seed)
        build(sig)
        ext = {"f32": ".f32", "csv": ".csv", "wavf": ".wav", "wav16": ".wav", "flac16": ".flac",
               "wav24": ".wav", "flac24": ".flac"}[fmt]
        path = os.path.join(self.out, name.replace("/", "__") + ext)
        extra = write(sig, path, fmt, scale) + sig.args
        rc, ev, err, cpu = run_detect(self.torsio, path, extra, drive)
        self.cpu += cpu
        res = check(sig, drive, rc, ev, err, dur, amp_check=fmt != "f32" or scale != 1.0)
        if not record:
            if not self.a.keep:
                os.unlink(path)
            return ev, sig
        if compare is not None:
            res += compare(sig, drive, rc, ev)
        cmd = "%s detect %s --json --drive %s %s" % (self.torsio, path, drive.arg, " ".join(extra))
        res = [(nm, bool(ok), d) for (nm, ok, d) in res]
        ok = all(r[1] for r in res)
        self.rows.append(dict(cfg=cfgname, case=case, rep=self.rep, seed=seed, ok=ok, res=res, cmd=cmd,
                              events=[fmt_ev(e) for e in ev]))
        if self.a.verbose or not ok:
            print("%-4s %-44s %s" % ("ok" if ok else "FAIL", name,
                                     "; ".join("%s: %s" % (r[0], r[2]) for r in res if not r[1] or self.a.verbose)))
            if not ok:
                print("     events: " + ", ".join(fmt_ev(e) for e in ev[:8]) + (" ..." if len(ev) > 8 else ""))
                print("     repro: " + cmd)
            sys.stdout.flush()
        if not self.a.keep:
            os.unlink(path)
        return ev, sig

    def outlier_pair(self, cfgname, cfg, seed, v, fmt="f32", scale=1.0):
        """A sustained oscillation with and without one outlier at 7 s: decisions more than
        SETTLE after it must be identical."""
        drive = self.drive(cfg["drive"])
        fm = drive.fmode
        tg = 7.0
        if not self.want("%s/outlier_in_osc_%g" % (cfgname, v)):
            return

        def b_clean(s):
            s.add_osc(2.0, 12.0, fm, 3 * drive.lim_A(fm))

        # the reference: the same samples without the outlier (same seed)
        ref = self.one(cfgname, cfg, "outlier_ref_%g" % v, 14.0, b_clean, seed, fmt, scale,
                       record=False)[0]

        def b_glitch(s):
            b_clean(s)
            s.outlier(tg, v)

        def cmp(sig, drive, rc, ev):
            T = sig.n / sig.fs
            g = np.arange(0, T, GRID)

            def tl(evs, kind):
                f = np.zeros(g.size, bool)
                for e in evs:
                    if e["kind"] == kind:
                        f |= (g >= e["t_start"]) & (g < e["t_end"])
                return f
            bad = []
            for kind in ("torsion", "warning", "slip"):
                d = (tl(ref, kind) != tl(ev, kind)) & (g > tg + SETTLE)
                if d.any():
                    bad.append("%s differs %.3f s after (%.3f s in all)" % (kind, g[d][0] - tg, d.sum() * GRID))
            return [("settle", not bad, "; ".join(bad) or "identical after %.1f s" % SETTLE)]
        self.one(cfgname, cfg, "outlier_in_osc_%g" % v, 14.0, b_glitch, seed, fmt, scale, compare=cmp)


def configs(quick):
    base = dict(fs=5000, dc=600.0, sigma=0.5, drive="default")
    c = []
    rates = (1000, 2000, 4000, 5000, 10000, 20000, 48000)
    if quick:
        rates = (1000, 5000, 48000)
    for fs in rates:
        c.append(("fs%d" % fs, dict(base, fs=fs)))
    for dc in ((0.0, 100.0, 1500.0, -600.0) if not quick else (0.0, -600.0)):
        c.append(("dc%g" % dc, dict(base, dc=dc)))
    for sg in ((0.1, 2.0) if not quick else (2.0,)):
        c.append(("sigma%g" % sg, dict(base, sigma=sg)))
    for d in ("worn", os.path.join(HERE, "drives", "soft40.json"), os.path.join(HERE, "drives", "stiff65.json")):
        nm = os.path.splitext(os.path.basename(d))[0]
        c.append(("drive_%s" % nm, dict(base, drive=d)))
        if not quick:
            c.append(("drive_%s_fs20000" % nm, dict(base, drive=d, fs=20000)))
    return c


def selftest():
    """Each check on made-up events: one that meets the bound and one that misses it."""
    class D:  # the default drive's figures, without running torsio
        fmode, block, lo, hi = 52.9, 7.0 / 52.9, 50.0, 68.5
    cfg = dict(fs=5000, dc=600.0, sigma=0.5, drive="default")

    def ev(kind, a, b, f=52.9, amp=0.57):
        return dict(kind=kind, t_start=a, t_end=b, freq_hz=f, amp_A=amp)

    def sig(build):
        s = Sig(cfg, 10.0, 1)
        build(s)
        return s
    osc = sig(lambda s: s.add_osc(2.0, 6.0, 52.9, 0.57))
    first = sig(lambda s: s.add_osc(0.0, 4.0, 52.9, 0.57))
    quiet = sig(lambda s: None)
    sag = sig(lambda s: s.dip(5.0, 5.0, 0.075))
    line = sig(lambda s: (s.add_line(57.0, 1.0, flag_ok=True), s.add_osc(4.0, 6.0, 52.9, 0.99)))
    cases = [  # (signal, events, check name, expected outcome)
        (osc, [ev("torsion", 2.2, 6.2)], None, True),
        (osc, [ev("torsion", 2.2, 4.0), ev("torsion", 4.3, 6.2)], "hold", False),
        (osc, [ev("torsion", 2.2, 5.7)], "hold", False),
        (osc, [ev("torsion", 2.6, 6.2)], "detect", False),
        (osc, [ev("torsion", 2.2, 7.0)], "clear", False),
        (osc, [ev("torsion", 2.2, 6.2, f=53.5)], "freq", False),
        (osc, [ev("torsion", 2.2, 6.2), ev("warning", 8.0, 9.0)], "false", False),
        (first, [ev("torsion", 0.9, 4.2)], None, True),
        (first, [ev("torsion", 1.1, 4.2)], "detect", False),
        (quiet, [], None, True),
        (quiet, [ev("slip", 3.0, 3.1)], "false", False),
        (sag, [ev("slip", 5.06, 5.3, f=None, amp=None)], None, True),
        (sag, [ev("slip", 5.2, 5.4, f=None, amp=None)], "slip", False),
        (sag, [], "slip", False),
        (line, [dict(ev("torsion", 0.5, 10.0, f=57.0, amp=1.0), unexplained=1), ev("torsion", 4.2, 6.2)],
         None, True),
        (line, [ev("torsion", 0.5, 10.0, f=57.0, amp=1.0), ev("torsion", 4.2, 6.2)], "unexpl", False),
        (line, [dict(ev("torsion", 0.5, 10.0, f=57.0, amp=1.0), unexplained=1)], "detect", False),
    ]
    bad = 0
    for i, (sg, evs, name, want) in enumerate(cases):
        res = check(sg, D, 0, evs, "", 10.0)
        if name is None:
            got = all(r[1] for r in res)
        else:
            got = all(r[1] for r in res if r[0] == name) and any(r[0] == name for r in res)
        if got != want:
            bad += 1
            print("selftest %d: check %s gave %s, expected %s: %s" % (i, name, got, want, res))
    print("stress selftest: %d of %d cases as expected" % (len(cases) - bad, len(cases)))
    return 1 if bad else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--torsio", default=os.path.join(HERE, "..", "..", "build-rel", "cli", "torsio"))
    ap.add_argument("--out", default="/tmp/torsio-stress")
    ap.add_argument("--only", default=None, help="run cases whose CONFIG/CASE name contains one of these")
    ap.add_argument("--quick", action="store_true", help="fewer configurations")
    ap.add_argument("--keep", action="store_true", help="keep the synthesised files")
    ap.add_argument("--md", default=None, help="write a markdown summary here")
    ap.add_argument("--json", default=None, help="write every row as JSON here")
    ap.add_argument("--seed", type=int, default=7001)
    ap.add_argument("--seeds", type=int, default=3, help="repetitions with other noise and phases")
    ap.add_argument("-v", "--verbose", action="store_true")
    ap.add_argument("--selftest", action="store_true", help="check the checks on made-up events")
    a = ap.parse_args()
    if a.selftest:
        return selftest()
    if not os.access(a.torsio, os.X_OK):
        print("stress: no torsio at %s (--torsio)" % a.torsio, file=sys.stderr)
        return 2
    R = Runner(a)
    for rep in range(a.seeds):
        R.rep = rep
        run_all(R, a, a.seed + 100000 * rep)
    return summary(R, a)


def run_all(R, a, seed):
    have_flac = shutil.which("flac") is not None
    for cfgname, cfg in configs(a.quick):
        drive = R.drive(cfg["drive"])
        for (case, dur, b) in cases_core(cfg, drive):
            seed += 1
            R.one(cfgname, cfg, case, dur, b, seed)
        if cfgname.startswith("fs") or cfgname.startswith("drive") or cfgname in ("dc-600", "sigma2"):
            for (case, dur, b) in cases_special(cfg, drive):
                seed += 1
                R.one(cfgname, cfg, case, dur, b, seed)
            for v in (2048.0, -2048.0, 1e6):
                seed += 1
                R.outlier_pair(cfgname, cfg, seed, v)
    # slip-like sags and commanded changes, on every rate, DC level and drive
    for cfgname, cfg in configs(a.quick):
        if cfgname.startswith("sigma"):
            continue
        drive = R.drive(cfg["drive"])
        for (case, dur, b) in cases_slip(cfg, drive):
            seed += 1
            R.one(cfgname, cfg, case, dur, b, seed)
    # phase currents through --phases (noise 0.5 A rms per phase)
    for fs in (5000, 10000, 20000):
        cfg = dict(fs=fs, dc=0.0, sigma=0.5, drive="default")
        for (case, dur, b) in cases_phases(cfg, R.drive("default")):
            seed += 1
            R.one("phases_fs%d" % fs, dict(cfg, sigma=0.0), case, dur, b, seed)
    # formats and --scale: int16 near full scale, float WAV, FLAC, CSV, raw, each with --scale
    for fmt in ("csv", "wavf", "wav16") + (("flac16",) if have_flac else ()):
        for dcname, dc in (("dc600", 600.0), ("dc1500", 1500.0), ("dc-1500", -1500.0)):
            cfg = dict(fs=5000, dc=dc, sigma=0.5, drive="default")
            drive = R.drive("default")
            fm = drive.fmode
            # full scale just above the largest sample: int16 "near full scale"
            amp = 10 * drive.lim_A(fm)
            scale = (abs(dc) + amp + 5 * 0.5) / 0.97 if fmt in ("wav16", "flac16") else 0.25
            cn = "fmt_%s_%s" % (fmt, dcname)
            for (case, dur, b) in [
                ("start0_3x", 6.0, lambda s: s.add_osc(0.0, 4.0, fm, 3 * drive.lim_A(fm))),
                ("sustain10s_10x", 14.0, lambda s: s.add_osc(2.0, 12.0, fm, amp)),
                ("rec5s_osc2.5", 5.0, lambda s: s.add_osc(2.5, 5.0, fm, 3 * drive.lim_A(fm))),
                ("quiet", 12.0, lambda s: None),
                ("noisestep_x8", 14.0, lambda s: s.noise_step(4.0, 10.0, 8)),
            ]:
                seed += 1
                R.one(cn, cfg, case, dur, b, seed, fmt, scale)
            if fmt in ("wav16", "flac16"):
                seed += 1
                # full-scale glitch: the largest value the format holds
                R.one(cn, cfg, "outlier_fullscale_quiet", 10.0,
                      lambda s: s.outlier(5.0, scale * 32767 / 32768), seed, fmt, scale)
                seed += 1
                R.outlier_pair(cn, cfg, seed, -scale, fmt, scale)
            if fmt in ("csv", "wavf"):
                for (case, dur, b) in cases_special(cfg, drive):
                    if case.startswith("nangap"):
                        seed += 1
                        R.one(cn, cfg, case, dur, b, seed, fmt, scale)
    for (case, dur, b) in cases_special(dict(fs=5000, dc=600.0, sigma=0.5, drive="default"), R.drive("default")):
        if case.startswith("nangap"):
            seed += 1
            R.one("fmt_f32_scale0.25", dict(fs=5000, dc=600.0, sigma=0.5, drive="default"), case, dur, b, seed, "f32", 0.25)
    # round-6 additions, after every case above so that their seeds stay what they were
    run_heldout(R, a, seed + 50000, have_flac)
    # round-8 additions, from seeds of their own (a.seed + 100000 rep + 70000 on), so that
    # neither these nor any other round's additions move another case's seed
    run_r8_lines(R, a, a.seed + 100000 * R.rep + 70000)
    # round-10 additions (phases10): simulated machine currents as real recorders give them
    R.have_flac = have_flac
    phases_real.run_r10_phases(R, a, a.seed + 100000 * R.rep + 80000)
    # round-12 additions (phases12): what real recordings have that those lacked
    phases_real.run_r12_rec(R, a, a.seed + 100000 * R.rep + 90000)
    # round-22 additions (phases22): recordings from real vehicles (crawl, fast start-up, a
    # recording from mid-run, drifting offsets, a phase off in gain, dead or clipped, 3 / 24 kHz)
    phases_real.run_r22_vehicle(R, a, a.seed + 100000 * R.rep + 95000)


def cases_h4(cfg, drive):
    """The inverter's dead-time lines sweeping through the band in i1q alone (stress6's H4,
    without the stator frequency): f1 rising 8 -> 12 Hz over 10 s (0.4 Hz/s, accelerating
    through about 2.5-3.7 m/s), its 6 f1 line (2 A: the issue's dead-time compensated drive)
    sweeping 48 -> 72 Hz at 2.4 Hz/s through the band and 12 f1 (1 A) above it. Bound (issue 7:
    "a line at one frequency never hides an oscillation at another"): nothing raised on the
    sweep alone; an oscillation at the mode 4-6 s (3x the limit; 6 f1 then 4.7-9.5 Hz above the
    default drive's 52.9 Hz mode) flagged within the usual latency, held, cleared, its frequency
    within 0.5 Hz; and one from the first sample (0-4 s; 6 f1 passes the default drive's mode at
    about 2 s) flagged within 1 s."""
    fm = drive.fmode
    L = drive.lim_A
    f0, fdot = 8.0, 0.4

    def lines(s):
        s.add_line(6 * f0, 2.0, fdot=6 * fdot)
        s.add_line(12 * f0, 1.0, fdot=12 * fdot)
    return [("h4_6f1sweep8-12_quiet", 10.0, lines),
            ("h4_6f1sweep8-12_osc3x", 10.0, lambda s: (lines(s), s.add_osc(4.0, 6.0, fm, 3 * L(fm)))),
            ("h4_6f1sweep8-12_start0_3x", 6.0, lambda s: (lines(s), s.add_osc(0.0, 4.0, fm, 3 * L(fm))))]


def run_r8_lines(R, a, seed):
    """Round-8 additions (lines8): H4 through i1q alone on the default drive at 5 and 20 kHz,
    with 2 A noise, and on the worn drive (mode 65.1 Hz: 6 f1 passes it at about 7 s)."""
    base = dict(fs=5000, dc=600.0, sigma=0.5, drive="default")
    for (cn, cfg) in (("x8_h4_fs5000", base), ("x8_h4_fs20000", dict(base, fs=20000)),
                      ("x8_h4_sigma2", dict(base, sigma=2.0)), ("x8_h4_worn", dict(base, drive="worn"))):
        drive = R.drive(cfg["drive"])
        for (case, dur, b) in cases_h4(cfg, drive):
            seed += 1
            R.one(cn, cfg, case, dur, b, seed)


def fd_of(fs, band_hi):
    """The detector's decimated rate (det_plan.c: fs / floor(fs / max(500, 4.5 band_hi)))."""
    return fs / max(1, int(math.floor(fs / max(500.0, 4.5 * band_hi))))


def cases_pwm(cfg, drive):
    """Switching ripple in i1q. Sine-triangle / space-vector PWM at fsw puts the carrier's
    sidebands at fsw -+ 2 f1 and 2 fsw -+ f1 into the phase currents (positive sequence for
    n = -2, +1, negative for n = +2, -1), which in the rotor-flux frame are lines at fsw -+ 3 f1
    and 2 fsw. With fsw = 2 f_d (the detector's decimated rate, ~1 kHz: a traction IGBT inverter's
    range) and 3 f1 = the mode + 2 Hz, fsw -+ 3 f1 alias onto the band's middle unless the
    decimation filter rejects them; 10 A per sideband and 5 A at 2 fsw (5-10 % ripple of a
    traction motor). Bound: the ripple lies outside the band, so nothing is raised (a 10 A alias
    needs > 34 dB of rejection to stay under the 0.19 A limit); an oscillation at the mode is
    flagged as usual."""
    fm = drive.fmode
    L = drive.lim_A
    fsw = 2 * fd_of(cfg["fs"], drive.hi)
    g = (fm + 2.0) / 3.0

    def rip(s):
        s.add_line(fsw - 3 * g, 10.0)
        s.add_line(fsw + 3 * g, 10.0)
        if 2 * fsw < 0.5 * s.fs:
            s.add_line(2 * fsw, 5.0)
    return [("pwm_fsw%.0f_quiet" % fsw, 10.0, rip),
            ("pwm_fsw%.0f+osc3x" % fsw, 10.0, lambda s: (rip(s), s.add_osc(4.0, 6.0, fm, 3 * L(fm))))]


def cases_phases_real(cfg, drive):
    """Phase currents as a real drive and recorder give them (--phases): inverter dead-time
    harmonics 5th / 7th (0.2 %, 0.15 % of |i| = 680 A: a 6 f1 line of up to 2.4 A in dq) and
    11th / 13th (0.08 %, 0.06 %: 12 f1 up to 1 A), the issue's own example of a dead-time
    compensated drive (2 A at 6 f1, 1 A at 12 f1; uncompensated dead time gives several times
    more), PWM ripple (fsw = 2 f_d, see cases_pwm), a 12-bit converter over +-1500 A per
    phase, the simulator's default sensor offsets and gains; f1 constant at 9.5 Hz (6 f1 = 57 Hz
    in the band, 12 f1 above it: about 3 m/s), sweeping 8 -> 12 Hz (6 f1 through the band at
    2.4 Hz/s) or 20 -> 40 Hz; and a two-sensor recorder (ic = -ia - ib) with 0.5 A offsets and
    +-0.5 % gains. Bound (issue 7: lines at k f1 of the stator frequency the phase currents give
    are explained): nothing raised on quiet runs; an oscillation at the mode flagged within the
    usual latency, held, cleared, frequency within 0.5 Hz; a slip-like sag flagged."""
    fm = drive.fmode
    L = drive.lim_A
    fsw = 2 * fd_of(cfg["fs"], drive.hi)
    harm = [(-5, 0.002), (7, 0.0015), (-11, 0.0008), (13, 0.0006)]
    base = dict(i1d=320.0, f1_0=9.5, f1_dot=0.0, offset=[0.3, -0.2, 0.1],
                gain=[1.0001, 0.99995, 0.99995], n=3, sigma=0.5, harm=harm, adc=(12, 1500.0))

    # the sidebands fsw -+ 2 f1 (10 A) and 2 fsw -+ f1 (5 A)
    rip = [(fsw, -2, 10.0), (fsw, 2, 10.0), (2 * fsw, 1, 5.0), (2 * fsw, -1, 5.0)]

    def P(**kw):
        d = dict(base)
        d.update(kw)
        return d
    variants = [("harm_f1const9.5", P()), ("harm_f1sweep8-12", P(f1_0=8.0, f1_dot=0.4)),
                ("harm_pwm_f1ramp20-40", P(f1_0=20.0, f1_dot=2.0, ripple=rip)),
                ("real2s", P(n=2, f1_0=20.0, f1_dot=2.0, offset=[0.5, -0.4], gain=[1.005, 0.995],
                             ripple=rip))]
    out = []
    for (vn, ph) in variants:
        def mk(content, ph=ph):
            def b(s):
                s.x += 600.0 - s.cfg["dc"]
                s.phases = dict(ph, seed=int(s.rng.integers(1 << 30)))
                content(s)
            return b
        out.append(("phr_%s_quiet" % vn, 10.0, mk(lambda s: None)))
        out.append(("phr_%s_osc3x" % vn, 10.0, mk(lambda s: s.add_osc(4.0, 6.0, fm, 3 * L(fm)))))
        out.append(("phr_%s_start0_3x" % vn, 6.0, mk(lambda s: s.add_osc(0.0, 4.0, fm, 3 * L(fm)))))
        out.append(("phr_%s_slipsag5A" % vn, 10.0, mk(lambda s: s.dip(5.0, 5.0, 0.075))))
    return out


def cases_long(cfg, drive):
    """Longer recordings. 60 s with four slips (|i1q| sags 5 A in 75 ms), each followed by the
    protection's ramps through the 150 Hz loop (300 A down at -50 kN m/s 0.15 s after the sag,
    up again at +5 kN m/s 1.15 s after) and, in two of them, a re-slip during the ramp up (issue
    7: "re-slips during the protection's ramps are flagged from i1q alone, not only the first
    slip of a run"): every sag flagged within 0.15 s, nothing else raised. 300 s quiet (at the
    0.1/h target a false flag in 5 min has probability ~1 %) and 300 s with an oscillation at
    250 s (flagged within the usual latency after a long run)."""
    fm = drive.fmode
    L = drive.lim_A
    kt = 1.5 * 3 * 0.00843 / (0.00843 + 0.000396) * 2.7  # N m per A (see cases_slip)
    sg = 1.0 if cfg["dc"] >= 0 else -1.0

    def slips(s):
        steps = []
        for (k, t) in enumerate((8.0, 20.0, 32.0, 45.0)):
            s.dip(t, 5.0, 0.075)
            steps += [(t + 0.15, 300 / (50e3 / kt), -sg * 300.0), (t + 1.15, 300 / (5e3 / kt), sg * 300.0)]
            if k in (1, 3):
                s.dip(t + 1.5, 5.0, 0.075)  # re-slip during the ramp up
        s.commands(steps)
    out = [("long60s_4slips_2reslips", 60.0, slips)]
    if cfg["dc"] >= 0:
        out.append(("long300s_quiet", 300.0, lambda s: None))
        out.append(("long300s_osc250_3x", 300.0, lambda s: s.add_osc(250.0, 252.0, fm, 3 * L(fm))))
    return out


def run_heldout(R, a, seed, have_flac):
    """Held-out-style additions of round 6: other drives (wheelset modes 47 and 70 Hz), sample
    rates that are not multiples of the decimated rate (12.8, 25.6 kHz: recorders' usual; 3333.3
    Hz: a 300 us controller log), PWM ripple at the decimator's alias frequencies, phase
    currents as real drives and recorders give them, long recordings with several slips, and
    24-bit WAV / FLAC. Their case families are prefixed "[r6]"."""
    base = dict(fs=5000, dc=600.0, sigma=0.5, drive="default")
    for d in ("mid47", "light70"):
        cfg = dict(base, drive=os.path.join(HERE, "drives", d + ".json"))
        cn = "x_drive_%s" % d
        drive = R.drive(cfg["drive"])
        for (case, dur, b) in cases_core(cfg, drive) + cases_special(cfg, drive):
            seed += 1
            R.one(cn, cfg, case, dur, b, seed)
        for v in (2048.0, 1e6):
            seed += 1
            R.outlier_pair(cn, cfg, seed, v)
    for fs in (12800.0, 25600.0, 10000.0 / 3.0):
        cfg = dict(base, fs=fs)
        drive = R.drive("default")
        for (case, dur, b) in cases_core(cfg, drive):
            seed += 1
            R.one("x_fs%g" % fs, cfg, case, dur, b, seed)
    for fs in (5000, 12800.0, 20000, 48000):
        cfg = dict(base, fs=fs)
        for (case, dur, b) in cases_pwm(cfg, R.drive("default")):
            seed += 1
            R.one("x_fs%g" % fs, cfg, case, dur, b, seed)
    for fs in (5000, 12800.0, 20000):
        cfg = dict(base, fs=fs, dc=0.0)
        for (case, dur, b) in cases_phases_real(cfg, R.drive("default")):
            seed += 1
            R.one("x_phases_fs%g" % fs, dict(cfg, sigma=0.0), case, dur, b, seed)
    for (cn, cfg) in (("x_long_fs5000", base), ("x_long_fs20000", dict(base, fs=20000)),
                      ("x_long_dc-600", dict(base, dc=-600.0))):
        for (case, dur, b) in cases_long(cfg, R.drive("default")):
            seed += 1
            R.one(cn, cfg, case, dur, b, seed)
    for fmt in ("wav24",) + (("flac24",) if have_flac else ()):
        for dcname, dc in (("dc600", 600.0), ("dc1500", 1500.0), ("dc-1500", -1500.0)):
            cfg = dict(base, dc=dc)
            drive = R.drive("default")
            fm = drive.fmode
            amp = 10 * drive.lim_A(fm)
            # a recorder's range set for the drive's peak current (2x the operating point, at
            # least 1000 A): the oscillation is a few hundred counts of 24 bits
            scale = max(1000.0, 2 * abs(dc))
            cn = "x_fmt_%s_%s" % (fmt, dcname)
            for (case, dur, b) in [
                ("start0_3x", 6.0, lambda s: s.add_osc(0.0, 4.0, fm, 3 * drive.lim_A(fm))),
                ("sustain10s_10x", 14.0, lambda s: s.add_osc(2.0, 12.0, fm, amp)),
                ("rec5s_osc2.5", 5.0, lambda s: s.add_osc(2.5, 5.0, fm, 3 * drive.lim_A(fm))),
                ("quiet", 12.0, lambda s: None),
                ("noisestep_x8", 14.0, lambda s: s.noise_step(4.0, 10.0, 8)),
                ("outlier_fullscale_quiet", 10.0, lambda s: s.outlier(5.0, scale * 8388607 / 8388608)),
            ]:
                seed += 1
                R.one(cn, cfg, case, dur, b, seed, fmt, scale)



FAMILIES = [  # (case-name pattern, family) in the order of the summary
    (r"^quiet$", "quiet recording"),
    (r"^start0_", "oscillation from the first sample (1.5x, 3x)"),
    (r"^ready", "oscillation from 0.5 s (3x)"),
    (r"^onset", "onset at 0.2-4.1 s (1.5x)"),
    (r"^rec5s", "5 s recording, oscillation from 2.5 s"),
    (r"^sustain", "sustained 10-20 s (1.5x-100x)"),
    (r"^band", "band sweep, edges included (3x)"),
    (r"^noisestep", "noise step x2, x4, x8"),
    (r"^outlier_(quiet|fullscale)", "single outlier, quiet"),
    (r"^outlier_in_osc", "single outlier during an oscillation"),
    (r"^nangap", "NaN gap (between / inside oscillations)"),
    (r"^line[0-9.]+_1A\+osc", "1 A line + oscillation at the mode"),
    (r"^linelisted", "1 A line listed with --lines + oscillation"),
    (r"_1A_alone$", "1 A line alone"),
    (r"^linehalflim_.*osc", "line at half the limit + oscillation"),
    (r"^linehalflim_.*quiet", "line at half the limit alone"),
    (r"^f1_.*osc", "f1 2 A + 2 f1 1 A + oscillation"),
    (r"^f1_.*quiet", "f1 2 A + 2 f1 1 A alone"),
    (r"^6f1_2A.*osc", "6 f1 2 A + 12 f1 1 A + oscillation"),
    (r"^6f1_2A.*quiet", "6 f1 2 A + 12 f1 1 A alone"),
    (r"^6f1_12f1_sweep", "6 f1 + 12 f1 sweeping through"),
    (r"^slipsag", "slip-like sag of i1q (5-10 A in 50-100 ms)"),
    (r"^cmd_ramps", "commanded ramps and steps"),
    (r"^ph_.*_quiet", "--phases: quiet"),
    (r"^ph_.*_osc3x", "--phases: oscillation 4-6 s (3x)"),
    (r"^ph_.*_start0", "--phases: oscillation from the first sample"),
    (r"^ph_.*_slipsag", "--phases: slip-like sag"),
]


R6_FAMILIES = [  # (config pattern, case pattern, family) of the round-6 additions
    (r"^x_drive", r"^(line|linelisted|linehalflim|f1_|6f1)", "[r6] drives mid47 / light70 (47, 70 Hz): lines"),
    (r"^x_drive", r"", "[r6] drives mid47 / light70 (47, 70 Hz): core cases, outliers, NaN gaps"),
    (r"^x_fs", r"^pwm", "[r6] PWM ripple at the decimator's alias (i1q, 5-48 kHz)"),
    (r"^x_fs", r"", "[r6] rates 12.8 / 25.6 / 3.33 kHz: core cases"),
    (r"^x_phases", r"_quiet$", "[r6] --phases real-like (harmonics, PWM, ADC, 2 sensors): quiet"),
    (r"^x_phases", r"_osc3x$", "[r6] --phases real-like: oscillation 4-6 s (3x)"),
    (r"^x_phases", r"_start0", "[r6] --phases real-like: oscillation from the first sample"),
    (r"^x_phases", r"_slipsag", "[r6] --phases real-like: slip-like sag"),
    (r"^x_long", r"slips", "[r6] 60 s: 4 slips + 2 re-slips with the protection's ramps"),
    (r"^x_long", r"^long300", "[r6] 300 s: quiet, oscillation at 250 s"),
    (r"^x_fmt", r"", "[r6] 24-bit WAV / FLAC with --scale"),
    (r"^x8_h4", r"_quiet$", "[r8] moving 6 f1 + 12 f1 (f1 8 -> 12 Hz), i1q alone: alone"),
    (r"^x8_h4", r"_osc3x$", "[r8] moving 6 f1 + 12 f1, i1q alone: oscillation 4-6 s (3x)"),
    (r"^x8_h4", r"_start0", "[r8] moving 6 f1 + 12 f1, i1q alone: oscillation from the first sample"),
    (r"^x10_real", r"^stand_", "[r10] --phases recorded-like, start from standstill (f1 0 -> 20 Hz)"),
    (r"^x10_real", r"^v8_", "[r10] --phases recorded-like, 8 m/s (f1 25 -> 37 Hz)"),
    (r"^x10_real", r"^fw42_", "[r10] --phases recorded-like, field weakening 42 m/s (f1 134 Hz)"),
    (r"^x12_rec_inv", r"", "[r12] --phases: a phase sensor inverted (3 phases found, 2 given as -IB)"),
    (r"^x12_rec_csvdrop", r"", "[r12] --phases: rows a CSV logger dropped"),
    (r"^x12_rec_(aa|pwm)", r"", "[r12] --phases at 4 kHz: anti-alias filter / carrier 1.05 kHz aliasing"),
    (r"^x12_rec_off", r"", "[r12] --phases at 4 kHz: 1 A offsets, 0.3 % gain mismatch"),
    (r"^x22_veh_(fs|2sens|wav16)", r"", "[r22] --phases at 3 / 24 kHz (3 phases, 2 sensors, int16 WAV)"),
    (r"^x22_veh_brake", r"", "[r22] --phases braking at 3 / 24 kHz"),
    (r"^x22_veh_drift", r"", "[r22] --phases: offsets drifting 0.1 A/s"),
    (r"^x22_veh_gain", r"", "[r22] --phases: one phase's gain 3 / 5 % off"),
    (r"^x22_veh_(dead|clip)", r"", "[r22] --phases: one phase dead (0 / noise) or clipped at 600 A"),
    (r"^x22_veh_harm", r"", "[r22] --phases: dead-time harmonics 10x (5th 1-2 %, 7th 0.75-1.5 % of |i|)"),
]


def family(case, cfg=""):
    for (cp, pat, name) in R6_FAMILIES:
        if re.search(cp, cfg) and re.search(pat, case):
            return name
    for (pat, name) in FAMILIES:
        if re.search(pat, case):
            return name
    return case


def family_table(rows):
    fam = {}
    for r in rows:
        k = fam.setdefault(family(r["case"], r["cfg"]), [0, 0, []])
        k[0] += 1
        k[1] += r["ok"]
        if not r["ok"] and r["cfg"] not in k[2]:
            k[2].append(r["cfg"])
    order = [f for (_, f) in FAMILIES] + [f for (_, _, f) in R6_FAMILIES]
    return dict(sorted(fam.items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else 99))


def config_table(rows):
    cfg = {}
    for r in rows:
        k = cfg.setdefault(r["cfg"], [0, 0])
        k[0] += 1
        k[1] += r["ok"]
    return cfg


def summary(R, a):
    n = len(R.rows)
    nf = sum(not r["ok"] for r in R.rows)
    by = {}
    for r in R.rows:
        for (nm, ok, _) in r["res"]:
            k = by.setdefault(nm, [0, 0])
            k[0] += 1
            k[1] += ok
    print("\nstress: %d runs, %d pass, %d fail (torsio detect CPU %.1f s)" % (n, n - nf, nf, R.cpu))
    for nm, (t, p) in by.items():
        print("  check %-8s %4d/%4d pass" % (nm, p, t))
    fam = family_table(R.rows)
    print("  by case family (configs with a failing run):")
    for c, (t, p, bad) in fam.items():
        print("    %-44s %4d/%4d pass  %s" % (c, p, t, " ".join(bad)))
    if a.md:
        agg = {}
        for r in R.rows:
            k = agg.setdefault((r["cfg"], r["case"]), [0, 0, ""])
            k[0] += 1
            k[1] += r["ok"]
            if not r["ok"] and not k[2]:
                k[2] = "seed %d: " % r["seed"] + "; ".join("%s: %s" % (x[0], x[2]) for x in r["res"] if not x[1])
        with open(a.md, "w") as f:
            f.write("| case family | runs passed | configurations with a failing run |\n|---|---|---|\n")
            for c, (t, p, bad) in fam.items():
                f.write("| %s | %d/%d | %s |\n" % (c, p, t, ", ".join(bad)))
            f.write("\n| configuration | runs passed |\n|---|---|\n")
            for c, (t, p) in config_table(R.rows).items():
                f.write("| %s | %d/%d |\n" % (c, p, t))
            f.write("\n| config | case | pass | first failure |\n|---|---|---|---|\n")
            for (c, cs), (t, p, d) in agg.items():
                f.write("| %s | %s | %d/%d | %s |\n" % (c, cs, p, t, d.replace("|", "/")))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(R.rows, f, indent=1)
    return 1 if nf else 0


if __name__ == "__main__":
    sys.exit(main())
