"""Build step of the torsio package (metadata in pyproject.toml): copy the C libraries the
binding wraps (libtorsio_detect.so, libtorsio_trace.so) and the torsio program from a torsio
build folder into the package, so the installed package does not depend on where the source tree was. The build folder
is $TORSIO_BUILD_DIR, else ../build beside this folder. Without one the package installs alone and
looks for the library and program at run time (TORSIO_LIB, TORSIO_EXE, the system's paths)."""

import os
import pathlib
import shutil
import sys

from setuptools import setup
from setuptools.command.build_py import build_py

here = pathlib.Path(__file__).resolve().parent


class BuildWithLibrary(build_py):
    def run(self):
        super().run()
        build = pathlib.Path(os.environ.get("TORSIO_BUILD_DIR") or here.parent / "build")
        exe = build / "cli" / "torsio"
        dest = pathlib.Path(self.build_lib) / "torsio"
        for lib in (build / "detect" / "libtorsio_detect.so", build / "python" / "libtorsio_trace.so"):
            if lib.is_file():
                shutil.copy2(lib, dest / lib.name)
            else:
                print(f"torsio: {lib} not found: the package will look for it at run time "
                      "(build torsio first, or set TORSIO_BUILD_DIR)", file=sys.stderr)
        if exe.is_file():
            (dest / "bin").mkdir(exist_ok=True)
            shutil.copy2(exe, dest / "bin" / "torsio")
        else:
            print(f"torsio: {exe} not found: simulate() will look for torsio on PATH",
                  file=sys.stderr)


setup(cmdclass={"build_py": BuildWithLibrary})
