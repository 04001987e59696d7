"""`pip install --no-build-isolation --prefix TMP ./python` works offline with Debian's
setuptools, and the installed package (library and program bundled from the build folder) works
from there on its own: no source tree, no TORSIO_* variables."""

import os
import pathlib
import shutil
import subprocess
import sys

from conftest import BUILD, SRC

PROBE = r"""
import pathlib, sys, numpy as np, torsio
pkg = pathlib.Path(torsio.__file__).parent
assert str(pkg).startswith(sys.argv[1]), pkg
assert torsio.find_library() == pkg / "libtorsio_detect.so", torsio.find_library()
assert torsio.find_library("trace") == pkg / "libtorsio_trace.so", torsio.find_library("trace")
assert torsio.find_program() == pkg / "bin" / "torsio", torsio.find_program()
tr = torsio.simulate(level=0.25, duration=12, channels=["i1q"], out=sys.argv[2])
assert torsio.read_trace(sys.argv[2]).names == ["i1q"]
ev = torsio.Detector(drive=tr, rate=tr.rate).run(tr["i1q"])
assert "slip" in set(ev["kind"]), ev
print("ok", len(ev), "events")
"""


def test_pip_install_prefix(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(SRC / "python", src, ignore=shutil.ignore_patterns("build", "*.egg-info",
                                                                       "__pycache__"))
    env = dict(os.environ, TORSIO_BUILD_DIR=str(BUILD), PIP_NO_INDEX="1",
               PIP_DISABLE_PIP_VERSION_CHECK="1")
    prefix = tmp_path / "prefix"
    p = subprocess.run([sys.executable, "-m", "pip", "install", "--no-build-isolation",
                        "--prefix", str(prefix), str(src)], capture_output=True, text=True,
                       env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    inits = list(prefix.glob("**/site-packages/torsio/__init__.py")) + list(
        prefix.glob("**/dist-packages/torsio/__init__.py"))
    assert len(inits) == 1, inits
    site = inits[0].parent.parent
    env = {k: v for k, v in os.environ.items() if not k.startswith("TORSIO_")}
    env.update(PYTHONPATH=str(site), PATH="/usr/bin:/bin")
    q = subprocess.run([sys.executable, "-c", PROBE, str(prefix), str(tmp_path / "x.flac")],
                       capture_output=True,
                       text=True, env=env, cwd=tmp_path)
    assert q.returncode == 0, q.stdout + q.stderr
    assert q.stdout.startswith("ok")
