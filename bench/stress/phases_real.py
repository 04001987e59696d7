"""Round-10 family: phase currents as recorded on real vehicles, through `torsio detect --phases`.

The other --phases families synthesise the phase currents from an i1q and a flux angle that
rotates at a given f1. Here the machine's own currents come from the simulator (`torsio sim`,
channels i1a i1b i1c with ideal sensors, cached per scenario and rate): a start from standstill
(v0 0, start torque 0: the magnetising current alone at first, f1 from 0 through the slip
frequency's range while the PLL acquires), running at 8 m/s, and field weakening at 42 m/s (f1
134 Hz, i1d 193 A: the transform's id0 = 320 A does not hold there). The controller's frame
angle gamma = angle(i) - atan2(i1q, i1d) is taken from the same trace (the sim's i1q / i1d
channels are the controller's, within its FLAC quantisation), so content can be added in the
controller's frame exactly: an oscillation of i1q at the mode (3x the limit through the linear
model, as every other family), a slip-like sag, or braking (i1q -> -i1q: the recording read with
--braking). Then what a recorder adds, drawn per run from a fixed seed (TUNE): sensor offsets
0.1-0.5 % and gains 0.1-1 % of a 2 kA range, the inverter's dead-time harmonics -5/+7/-11/+13
(0.2-0.06 % of |i|), PWM sidebands, white noise 0.5 A per phase; per configuration a rate of
4 / 6.4 / 12.8 / 25.6 kHz, two sensors only, the phase order a c b (reverse rotation: f1 < 0),
clipping at the converter's range (below the peak current), 16-bit WAV / FLAC with --scale, CSV
with a header and a time column, short dropouts (NaN runs, or the recorder repeating its last
sample), and a pre-roll with the inverter off (no current).

Round 22 (phases22, run_r22_vehicle): more runs (SCEN22: a freight train crawling at 0.5 m/s, the
locomotive alone starting at full torque, a recording from 4 s into a run) and recorder faults
(offsets drifting, one phase's gain off by 3-5 %, a dead or clipped phase, 10x harmonics) at
3-24 kHz; bench/stress/README.md.

Bounds: the usual ones of stress.py's check (nothing raised outside an oscillation or sag; an
oscillation flagged within the usual latency, held, cleared, frequency within 0.5 Hz; a sag
flagged within 0.15 s); with NaN dropouts a warning on stderr.
"""
import hashlib
import json
import os
import subprocess

import numpy as np

SIM_CH = ["i1q", "i1d", "f1", "i1a", "i1b", "i1c"]
RANGE_A = 2000.0  # the recorder's range per phase (a 2 kA LEM sensor)

# scenario name -> (scenario keys, pre-roll s with no current)
SCEN = {
    "stand": (dict(v0=0.0, start_torque=0, duration=12.0), 0.5),
    "v8": (dict(v0=8.0, duration=12.0), 0.0),
    "fw42": (dict(v0=42.0, duration=12.0), 0.0),
}
# round 22 (phases22): scenario name -> (scenario keys, pre-roll s, drive file under drives/ or
# None for the default, seconds of the run cut off before the recording starts)
SCEN22 = {
    # a 3000 t freight train crawling at 0.5 m/s at full demand: f1 about 3 Hz, the loop acquires
    # a rotation of a few revolutions per second
    "crawl": (dict(v0=0.5, duration=12.0), 0.0, "freight3000.json", 0.0),
    # the locomotive alone starting at full torque from standstill: f1 sweeping fast
    "sweep": (dict(v0=0.0, duration=12.0), 0.0, "loco_alone.json", 0.0),
    # a recording started 4 s into a run at 8 m/s (the machine at full current at its first sample)
    "mid8": (dict(v0=8.0, duration=16.0), 0.0, None, 4.0),
}


def scen_of(scen):
    """(scenario keys, pre-roll, drive file or None, seconds cut) of either table."""
    if scen in SCEN:
        return SCEN[scen] + (None, 0.0)
    return SCEN22[scen]


def sim_npz(torsio, out, scen, fs, seed):
    """Run the simulator once per (scenario, rate, seed); ideal sensors (the recorder's errors
    are added here); the arrays cached under out/simcache."""
    keys, _, dfile, _ = scen_of(scen)
    sc = {"seed": seed, "adhesion": {"left": [[0, 1]], "right": [[0, 1]]},
          "sensors": {"fs": int(fs), "noise_A": 0.0, "adc_bits": 0, "lines_A": [0, 0],
                      "offset_A": [0, 0, 0], "gain_err": [0, 0, 0]},
          "channels": SIM_CH}
    sc.update(keys)
    hk = dict(sc, _drive=dfile) if dfile else sc  # the default drive's hashes as before
    h = hashlib.sha1(json.dumps(hk, sort_keys=True).encode()).hexdigest()[:12]
    d = os.path.join(out, "simcache")
    os.makedirs(d, exist_ok=True)
    npz = os.path.join(d, "%s_%s.npz" % (scen, h))
    if not os.path.exists(npz):
        sj = os.path.join(d, h + ".json")
        fl = os.path.join(d, h + ".flac")
        with open(sj, "w") as f:
            json.dump(sc, f)
        da = ["--drive", os.path.join(os.path.dirname(os.path.abspath(__file__)), "drives", dfile)] if dfile else []
        subprocess.run([torsio, "sim", sj, "-o", fl] + da, check=True, capture_output=True)
        subprocess.run([torsio, "export", fl, "--npz", "-o", npz], check=True, capture_output=True)
        for p in (sj, fl, fl + ".json", os.path.join(d, h + ".aux1.flac")):
            if os.path.exists(p):
                os.unlink(p)
    z = np.load(npz)
    return {k: z[k].astype(np.float64) for k in SIM_CH}


class Real:
    """What one run adds to the simulated machine currents (see the module's docstring)."""

    def __init__(self, scen, fs, n=3, order="abc", braking=False, clip=None, fmt="f32",
                 drops=None, preroll=None, harm=True, pwm=True, gerr=1.0, inv=False, neg_arg=False,
                 rowdrops=False, aa=None, fsw=None, off_A=None, gain_rel=None, drift_A=None,
                 gain_one=None, dead=None, clip_one=None, harm_x=1.0):
        self.scen, self.fs, self.n, self.order, self.braking = scen, fs, n, order, braking
        self.clip, self.fmt, self.drops = clip, fmt, drops
        self.harm, self.pwm = harm, pwm  # the inverter's dead-time harmonics, PWM sidebands
        self.gerr = gerr  # a factor on the sensors' offsets and gain errors (diagnostics)
        self.preroll = scen_of(scen)[1] if preroll is None else preroll
        # round 12 (phases12): the second phase's sensor mounted the other way round (records
        # -i_b), said on the command line as -1 (neg_arg) or left to torsio detect to find;
        # rows a CSV logger dropped (the time column skips them); a recorder's anti-alias
        # filter (Butterworth, 4th order, corner aa x fs, causal); another carrier frequency fsw
        # (not locked to the sampling: its sidebands alias at fs 4 kHz); offsets off_A [A] and
        # gain errors gain_rel (relative) of a fixed size with drawn signs instead of drawn sizes
        self.inv, self.neg_arg, self.rowdrops, self.aa, self.fsw = inv, neg_arg, rowdrops, aa, fsw
        self.off_A, self.gain_rel = off_A, gain_rel
        # round 22 (phases22): offsets drifting by drift_A [A/s] each (the drawn offsets' signs,
        # a sensor warming up); phase a's gain off by gain_one (relative, 0.02-0.05: a sensor of
        # another batch) on top of the drawn errors; phase a dead (dead "zero": its channel reads
        # 0, a broken wire at a converter; "noise": its noise alone) or clipped at clip_one [A]
        # (its sensor's range reached, the others' not); the inverter's harmonics harm_x times
        # their drawn sizes
        self.drift_A, self.gain_one, self.dead, self.clip_one = drift_A, gain_one, dead, clip_one
        self.harm_x = harm_x


def build_phases(R, sig, real, content):
    """Fill sig (a stress.Sig of the right length) with the expectations and a writer."""
    fs = real.fs
    z = sim_npz(R.torsio, R.out, real.scen, fs, 1000 + R.rep)
    cut = int(round(scen_of(real.scen)[3] * fs))  # a recording that starts mid-run
    if cut:
        z = {k: v[cut:] for (k, v) in z.items()}
    ia, ib, ic = z["i1a"], z["i1b"], z["i1c"]
    i = (2 * ia - ib - ic) / 3 + 1j * (ib - ic) / np.sqrt(3)
    d, q = z["i1d"], z["i1q"]
    gam = np.angle(i) - np.arctan2(q, d)
    npre = int(round(real.preroll * fs))
    ns = len(q)
    n = min(sig.n, npre + ns)
    # the expectation lives on sig's grid (t = 0 at the first recorded sample, the pre-roll
    # included); content(sig) adds to sig.x, which here is the i1q change (start at zero)
    sig.x = np.zeros(sig.n)
    content(sig)
    dq = sig.x[:n]
    rng = np.random.default_rng(int(sig.rng.integers(1 << 30)))
    k = np.arange(n) - npre
    on = k >= 0
    kk = np.clip(k, 0, ns - 1)
    qq = np.where(on, q[kk] + dq, 0.0)
    dd = np.where(on, d[kk], 0.0)
    gg = np.where(on, gam[kk], 0.0)
    if real.braking:
        qq = np.where(on, -(q[kk] + dq), 0.0)
    cur = (dd + 1j * qq) * np.exp(1j * gg)
    th = np.angle(cur)
    mag = np.abs(cur)
    # dead-time harmonics locked to the fundamental's angle, PWM sidebands of the carrier
    # (drawn whether applied or not: a diagnostic variant without them keeps every other draw)
    hd = [(kh, rel * rng.uniform(0.5, 1.0), rng.uniform(0, 2 * np.pi))
          for (kh, rel) in ((-5, 0.002), (7, 0.0015), (-11, 0.0008), (13, 0.0006))]
    for (kh, rel, ph0) in hd if real.harm else ():
        cur = cur + real.harm_x * rel * mag * np.exp(1j * (kh * th + ph0))
    fsw = (1000.0 if fs < 6000 else 2000.0) if real.fsw is None else real.fsw
    t = np.arange(n) / fs
    for (fc, nn, amp) in ((fsw, -2, 8.0), (fsw, 2, 8.0), (2 * fsw, 1, 4.0), (2 * fsw, -1, 4.0)):
        ph0 = rng.uniform(0, 2 * np.pi)
        if (fc + 200 < fs / 2 or real.fsw is not None) and real.pwm:
            sq = 1.0 if nn % 3 == 1 else -1.0
            cur = cur + np.where(on, amp, 0.0) * np.exp(1j * sq * (2 * np.pi * fc * t + nn * th + ph0))
    a = np.real(cur)
    b = np.real(cur * np.exp(-2j * np.pi / 3))
    c = np.real(cur * np.exp(2j * np.pi / 3))
    ph = {"a": a, "b": b, "c": c}
    names = list(real.order)[:real.n]
    off = real.gerr * rng.uniform(0.001, 0.005, 3) * RANGE_A * rng.choice([-1, 1], 3)
    gain = 1.0 + real.gerr * rng.uniform(0.001, 0.01, 3) * rng.choice([-1, 1], 3)
    if real.off_A is not None:
        off = real.off_A * np.sign(off)
    if real.gain_rel is not None:
        gain = 1.0 + real.gain_rel * np.sign(gain - 1.0)
    if real.gain_one is not None:
        gain[0] += real.gain_one
    chans = []
    for (j, nm) in enumerate(names):
        o = off[j] if real.drift_A is None else off[j] + real.drift_A * np.sign(off[j]) * t
        v = gain[j] * ph[nm] + o + 0.5 * rng.standard_normal(n)
        if real.clip is not None:
            v = np.clip(v, -real.clip, real.clip)
        if j == 0 and real.clip_one is not None:
            v = np.clip(v, -real.clip_one, real.clip_one)
        if j == 0 and real.dead == "zero":
            v = np.zeros(n)
        elif j == 0 and real.dead == "noise":
            v = v - gain[j] * ph[nm]
        chans.append(v)
    x = np.stack(chans, axis=1)
    if real.aa is not None:
        import scipy.signal as ss
        sos = ss.butter(4, real.aa * 2.0, output="sos")  # corner aa fs; butter wants it / (fs / 2)
        x = ss.sosfilt(sos, x, axis=0)
    if real.inv:
        x[:, 1] = -x[:, 1]
    real.keep = None
    if real.rowdrops:
        # 1-3 rows at 30 places from 1 s on (a logger losing rows now and then)
        keep = np.ones(n, bool)
        for k0 in rng.integers(int(1.0 * fs), n - 10, 30):
            keep[k0:k0 + rng.integers(1, 4)] = False
        real.keep = keep
        k = np.flatnonzero(~keep)
        for k0 in k:
            sig.gaps.append((k0 / fs, (k0 + 1) / fs))
    if real.drops == "nan":
        for t0 in (2.3, 5.55, 8.1):
            k0 = int(t0 * fs)
            x[k0:k0 + int(0.004 * fs)] = np.nan
            sig.gaps.append((t0, t0 + 0.004))
    elif real.drops == "hold":
        for t0 in (2.3, 5.55, 8.1):
            k0 = int(t0 * fs)
            x[k0:k0 + int(0.004 * fs)] = x[k0 - 1]
    sig.n = n
    sig.t = sig.t[:n]

    def writer(sig, path):
        return write_rec(x, fs, path, real)
    sig.writer = writer


def write_rec(x, fs, path, real):
    n = x.shape[1]
    idx = ",".join(("-%d" if (k == 1 and real.inv and real.neg_arg) else "%d") % k for k in range(n))
    extra = []
    if real.braking:
        extra.append("--braking")
    if real.fmt == "f32":
        x.astype("<f4").tofile(path)
        return ["--rate", str(fs), "--channels", str(n), "--phases", idx] + extra
    if real.fmt == "csv":
        cols = ["i" + nm for nm in list(real.order)[:n]]
        with open(path, "w") as f:
            f.write("time," + ",".join(cols) + "\n")
            tt = np.char.mod("%.7f", np.arange(x.shape[0]) / fs)
            keep = getattr(real, "keep", None)
            xx = x if keep is None else x[keep]
            rows = tt if keep is None else tt[keep]
            for j in range(n):
                v = np.where(np.isnan(xx[:, j]), "nan", np.char.mod("%.3f", np.nan_to_num(xx[:, j])))
                rows = np.char.add(np.char.add(rows, ","), v)
            f.write("\n".join(rows))
            f.write("\n")
        if real.inv and real.neg_arg:
            cols_arg = [("-" + c if j == 1 else c) for (j, c) in enumerate(cols)]
        else:
            cols_arg = cols
        return ["--phases", ",".join(cols_arg)] + extra
    if real.fmt in ("wav16", "flac16"):
        import scipy.io.wavfile as wavfile
        scale = RANGE_A
        xx = np.nan_to_num(x) / scale
        qv = np.clip(np.round(xx * 32768.0), -32768, 32767).astype("<i2")
        if real.fmt == "wav16":
            wavfile.write(path, int(fs), qv)
        else:
            subprocess.run(["flac", "-s", "-f", "--force-raw-format", "--endian=little", "--sign=signed",
                            "--channels=%d" % n, "--bps=16", "--sample-rate=%d" % int(fs), "-o", path, "-"],
                           input=qv.tobytes(), check=True)
        return ["--scale", repr(scale), "--phases", idx] + extra
    raise ValueError(real.fmt)


def configs():
    """(config name, Real kwargs without the scenario); rates rotate through the variants."""
    return [
        ("fs4000", dict(fs=4000)),
        ("fs6400", dict(fs=6400)),
        ("fs12800", dict(fs=12800)),
        ("fs25600", dict(fs=25600)),
        ("2sens_fs6400", dict(fs=6400, n=2)),
        ("acb_fs12800", dict(fs=12800, order="acb")),
        ("brake_fs6400", dict(fs=6400, braking=True)),
        ("clip880_fs6400", dict(fs=6400, clip=880.0)),
        ("nan4ms_fs6400", dict(fs=6400, drops="nan")),
        ("hold4ms_fs6400", dict(fs=6400, drops="hold")),
        ("wav16_fs12800", dict(fs=12800, fmt="wav16")),
        ("flac16_fs25600", dict(fs=25600, fmt="flac16")),
        ("csv_fs4000", dict(fs=4000, fmt="csv")),
    ]


EXT = {"f32": "f32", "csv": "csv", "wav16": "wav16", "flac16": "flac16"}


def run_family(R, prefix, cfgs, seed):
    """Every configuration of cfgs on the three scenarios: quiet, oscillation 5-7 s (3x), slip-like
    sag at 6 s (5 A in 75 ms); run names prefix + the configuration's name."""
    for (cn, kw) in cfgs:
        if kw.get("fmt") == "flac16" and not R.have_flac:
            continue
        for scen in SCEN:
            seed = run_cases(R, prefix + cn, scen, kw, seed)


def run_cases(R, cname, scen, kw, seed):
    """The three cases of one configuration on one scenario: quiet, oscillation 5-7 s (3x),
    slip-like sag at 6 s (5 A in 75 ms), seeds seed + 1 on; returns the last seed used."""
    drive = R.drive("default")
    fm = drive.fmode
    L = drive.lim_A
    real = Real(scen, **kw)
    keys, _, _, cut = scen_of(scen)
    dur = keys["duration"] + real.preroll - cut
    cfg = dict(fs=kw["fs"], dc=0.0, sigma=0.5, drive="default")
    for (case, content) in (("quiet", lambda s: None),
                            ("osc3x", lambda s: s.add_osc(5.0, 7.0, fm, 3 * L(fm))),
                            ("slipsag5A", lambda s: s.dip(6.0, 5.0, 0.075))):
        seed += 1

        def b(s, real=real, content=content):
            build_phases(R, s, real, content)
        R.one(cname, cfg, "%s_%s" % (scen, case), dur, b, seed, kw.get("fmt", "f32"), 1.0)
    return seed


def run_r10_phases(R, a, seed):
    """The round-10 recorder family (configs())."""
    run_family(R, "x10_real_", configs(), seed)


def configs12():
    """Round 12 (phases12): what real recordings have that the round-10 family lacked."""
    return [
        ("inv3_fs6400", dict(fs=6400, inv=True)),  # phase b inverted, found by torsio detect
        ("inv2neg_fs6400", dict(fs=6400, n=2, inv=True, neg_arg=True)),  # two sensors, -1 given
        ("csvdrop_fs4000", dict(fs=4000, fmt="csv", rowdrops=True)),  # rows dropped from a CSV
        ("aa_fs4000", dict(fs=4000, aa=0.4)),  # the recorder's anti-alias filter at 1.6 kHz
        ("pwm1050_fs4000", dict(fs=4000, fsw=1050.0)),  # carrier 1.05 kHz, 2 fsw sidebands alias
        ("off1A_g03_fs4000", dict(fs=4000, off_A=1.0, gain_rel=0.003)),  # 1 A offsets, 0.3 % gains
    ]


def run_r12_rec(R, a, seed):
    """The round-12 logger family (configs12()), on the scenarios and cases of run_r10_phases."""
    run_family(R, "x12_rec_", configs12(), seed)


def configs22():
    """Round 22 (phases22): recordings from real vehicles, (name, scenarios, Real kwargs)."""
    sc3 = ("v8", "crawl", "sweep")
    return [
        ("fs3000", sc3 + ("mid8",), dict(fs=3000)),
        ("fs24000", sc3 + ("mid8",), dict(fs=24000)),
        ("drift_fs4000", ("v8", "crawl", "mid8"), dict(fs=4000, drift_A=0.1)),
        ("gain3pc_fs4000", sc3, dict(fs=4000, gain_one=0.03)),
        ("gain5pc_fs12800", sc3, dict(fs=12800, gain_one=0.05)),
        ("dead0_fs6400", sc3, dict(fs=6400, dead="zero")),
        ("deadnoise_fs6400", sc3, dict(fs=6400, dead="noise")),
        ("clipa600_fs6400", ("v8", "crawl", "fw42"), dict(fs=6400, clip_one=600.0)),
        ("2sens_fs3000", sc3, dict(fs=3000, n=2)),
        ("2sens_fs24000", sc3, dict(fs=24000, n=2)),
        ("wav16_fs3000", sc3, dict(fs=3000, fmt="wav16")),
        ("wav16_fs24000", sc3 + ("mid8",), dict(fs=24000, fmt="wav16")),
        ("brake_fs3000", ("v8", "crawl", "mid8"), dict(fs=3000, braking=True)),
        ("brake_fs24000", ("v8", "crawl"), dict(fs=24000, braking=True)),
        ("harm10x_fs4000", sc3 + ("fw42",), dict(fs=4000, harm_x=10.0)),
        ("harm10x_fs16000", sc3, dict(fs=16000, harm_x=10.0)),
    ]


def run_r22_vehicle(R, a, seed):
    """The round-22 family (configs22()): each configuration on its scenarios, the cases of
    run_family."""
    for (cn, scens, kw) in configs22():
        for scen in scens:
            seed = run_cases(R, "x22_veh_" + cn, scen, kw, seed)
