"""The README's Python example runs as printed: extracted from README.md (the block after
<!-- python-example -->), run in a scratch folder, it writes its figure and prints what the
README shows (the trace, units and mode lines exactly; the event lines in the same form)."""

import os
import re
import subprocess
import sys

from conftest import BUILD, SRC


def blocks_after_marker():
    text = (SRC / "README.md").read_text()
    tail = text[text.index("<!-- python-example -->"):]
    code, shown = re.findall(r"```[a-z]*\n(.*?)```", tail, re.S)[:2]
    return code, shown


def test_readme_example_runs(tmp_path):
    code, shown = blocks_after_marker()
    assert "torsio.simulate" in code and "torsio.Detector" in code and "savefig" in code
    env = dict(os.environ, TORSIO_BUILD_DIR=str(BUILD), PYTHONPATH=str(SRC / "python"),
               MPLCONFIGDIR=str(tmp_path))
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert "Warning" not in p.stderr, p.stderr
    png = tmp_path / "python-example.png"
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    got, want = p.stdout.splitlines(), shown.splitlines()
    assert got[:3] == want[:3], "the README's Python example prints something else: update it"
    num = r"(?:[\d.]+|nan)"
    event = re.compile(rf"^(slip|torsion|warning) +[\d.]+ \.\. +[\d.]+ s +{num} Hz +{num} kN m$")
    assert len(got) > 3 and all(event.match(line) for line in got[3:]), got
    assert all(event.match(line) for line in want[3:]), want
