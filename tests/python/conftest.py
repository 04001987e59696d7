"""Shared fixtures of the Python tests: the package from the source tree (python/), the library
and program from the build folder ctest passes in TORSIO_BUILD_DIR, and traces made by the real
`torsio sim` once per session."""

import os
import pathlib
import subprocess
import sys

import pytest

SRC = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(SRC / "python"))

BUILD = pathlib.Path(os.environ.get("TORSIO_BUILD_DIR", SRC / "build"))
EXE = BUILD / "cli" / "torsio"


def run_torsio(*args, check=True, **kw):
    """Run the torsio program; returns the CompletedProcess (text)."""
    p = subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True, **kw)
    if check and p.returncode != 0:
        raise AssertionError(f"torsio {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
    return p


@pytest.fixture(scope="session", autouse=True)
def _built():
    # A missing build is a failure, never a skip: these tests must run in ./run test.
    assert EXE.is_file(), f"{EXE} missing: build torsio (TORSIO_BUILD_DIR={BUILD})"
    assert (BUILD / "detect" / "libtorsio_detect.so").is_file(), "libtorsio_detect.so missing"
    os.environ["TORSIO_BUILD_DIR"] = str(BUILD)


@pytest.fixture(scope="session")
def seed_trace(tmp_path_factory):
    """The seed scenario at Level 0.25 (20 s, every channel) as FLAC: (path, sim stdout)."""
    d = tmp_path_factory.mktemp("seed")
    p = run_torsio("sim", "--level", "0.25", "-o", d / "seed.flac")
    return d / "seed.flac", p.stdout
