"""torsio.simulate and torsio.find_program: the `torsio` command-line program from Python. The
simulator (CVODE, SUNDIALS) is not in the detector library, so simulate() runs `torsio sim` and
reads the trace it wrote."""

import json
import os
import pathlib
import shutil
import subprocess
import tempfile

from ._lib import TorsioError
from .trace import read_trace

__all__ = ["simulate", "find_program"]

_here = pathlib.Path(__file__).resolve().parent


def find_program():
    """Path of the torsio program: $TORSIO_EXE, $TORSIO_BUILD_DIR/cli/torsio, a copy bundled
    into the installed package, build/cli/torsio of the source tree this package sits in, then
    `torsio` on PATH. Raises TorsioError listing where it looked."""
    looked = []
    env = os.environ.get("TORSIO_EXE")
    if env:
        if os.access(env, os.X_OK):
            return pathlib.Path(env)
        raise TorsioError(f"TORSIO_EXE={env} is not an executable file")
    cands = []
    if os.environ.get("TORSIO_BUILD_DIR"):
        cands.append(pathlib.Path(os.environ["TORSIO_BUILD_DIR"]) / "cli" / "torsio")
    cands += [_here / "bin" / "torsio", _here.parent.parent / "build" / "cli" / "torsio"]
    for c in cands:
        looked.append(str(c))
        if c.is_file() and os.access(c, os.X_OK):
            return c
    w = shutil.which("torsio")
    if w:
        return pathlib.Path(w)
    raise TorsioError(
        "the torsio program was not found (looked in " + ", ".join(looked) + " and on PATH); "
        "build it (./run build), set TORSIO_EXE, or put it on PATH"
    )


def simulate(scenario=None, out=None, *, drive=None, seed=None, level=None, duration=None,
             channels=None, args=()):
    """Run `torsio sim` and read the trace it writes.

    scenario: None (the seed scenario), a scenario JSON file, or a dict (written to a temporary
    file). out: the trace to write (.flac or .wav); None: a temporary .flac, removed after
    reading. drive, seed, level, duration, channels: the options of the
    same names (channels a list of names); args: further command-line arguments.

    Returns the Trace (its ``log`` attribute holds the program's report). Raises TorsioError
    with the program's message if it fails, or if it cannot be found."""
    exe = find_program()
    with tempfile.TemporaryDirectory(prefix="torsio-sim-") as tmp:
        cmd = [str(exe), "sim"]
        if isinstance(scenario, dict):
            sp = pathlib.Path(tmp) / "scenario.json"
            sp.write_text(json.dumps(scenario))
            cmd.append(str(sp))
        elif scenario is not None:
            cmd.append(os.fspath(scenario))
        if drive is not None:
            if isinstance(drive, dict):
                dp = pathlib.Path(tmp) / "drive.json"
                dp.write_text(json.dumps(drive))
                drive = dp
            cmd += ["--drive", os.fspath(drive)]
        if seed is not None:
            cmd += ["--seed", str(int(seed))]
        if level is not None:
            cmd += ["--level", repr(float(level))]
        if duration is not None:
            cmd += ["--duration", repr(float(duration))]
        if channels is not None:
            cmd += ["--channels", ",".join(channels)]
        cmd += [str(a) for a in args]
        target = pathlib.Path(out) if out is not None else pathlib.Path(tmp) / "trace.flac"
        cmd += ["-o", str(target)]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            msg = p.stderr.strip() or f"exit status {p.returncode}"
            raise TorsioError(f"torsio sim failed: {msg}", code=p.returncode)
        tr = read_trace(target)
        tr.log = p.stdout + p.stderr
        return tr
