"""torsio from Python: read traces, run the streaming detector of libtorsio_detect, compute the
linearised wheelset's modes, and simulate through the `torsio` program.

    import torsio
    tr = torsio.simulate(level=0.25)            # or torsio.read_trace("seed.flac")
    det = torsio.Detector(drive=tr, rate=tr.rate)
    events = det.run(tr["i1q"])                 # numpy structured array, one row per event

Errors of the library or program raise torsio.TorsioError with their message.
"""

from ._lib import LayoutError, TorsioError, find_library
from .detector import EVENT_DTYPE, INPUTS, Detector
from .modes import modes
from .program import find_program, simulate
from .trace import Trace, read_trace

__version__ = "0.1.0"

__all__ = [
    "Detector",
    "EVENT_DTYPE",
    "INPUTS",
    "LayoutError",
    "Trace",
    "TorsioError",
    "find_library",
    "find_program",
    "modes",
    "read_trace",
    "simulate",
]
