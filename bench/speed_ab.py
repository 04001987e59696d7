#!/usr/bin/env python3
"""Calibrated time of two detect_speed builds, per rate: speed_ab.py A B [N [SECONDS [ROUNDS]]]
[--lines].

Runs `A SECONDS 7 ROUNDS` and `B SECONDS 7 ROUNDS` alternately N times (default 6, 60, 15; with
--lines case 9: three lines listed to the detector, their cancellers in every block). Each
run reports, per rate (2 / 3 / 4 / 5 / 12 / 32 kHz), the detector's best cycles per sample over its
rounds, every detector run timed between two runs of a serial multiply-add chain of 4 core cycles a
step (detect_speed.c, cal_chain). Prints per rate the median of each build's figures, the median
of the N pairs' ratios B/A with their range, and the same for the uncalibrated samples per CPU
second, for contrast; last the best of all N runs of each build and their ratio (contention only
ever slows a run, so the fastest of many is the steadiest estimate of the undisturbed cost when
bursts of load last longer than one run). A = B measures the method's own spread (what a ratio must exceed to count).
"""
import re
import statistics as st
import subprocess
import sys

LINE = re.compile(r"rate ([0-9.]+) kHz: ([0-9.]+) cycles per sample best .*?uncalibrated median "
                  r"([0-9.e+]+) samples")


def run(binary, secs, rounds, case="7"):
    out = subprocess.run([binary, secs, case, rounds], capture_output=True, text=True).stdout
    res = {m.group(1): (float(m.group(2)), float(m.group(3))) for m in LINE.finditer(out)}
    clock = re.search(r"core clock seen ([0-9.]+) GHz median \(min ([0-9.]+), max ([0-9.]+)\)", out)
    if not res or not clock:
        sys.exit(f"{binary}: no calibrated table in its output:\n{out}")
    return res, clock.group(0)


def main():
    args = [x for x in sys.argv[1:] if x != "--lines"]
    case = "9" if len(args) < len(sys.argv) - 1 else "7"
    if len(args) < 2:
        sys.exit(__doc__)
    a, b = args[0], args[1]
    n = int(args[2]) if len(args) > 2 else 6
    secs = args[3] if len(args) > 3 else "60"
    rounds = args[4] if len(args) > 4 else "15"
    ra, rb = [], []
    for i in range(n):
        x, cx = run(a, secs, rounds, case)
        y, cy = run(b, secs, rounds, case)
        ra.append(x)
        rb.append(y)
        print(f"pair {i + 1}: A {cx}; B {cy}", flush=True)
    for rate in ra[0]:
        ca = [x[rate][0] for x in ra]
        cb = [y[rate][0] for y in rb]
        rat = [q / p for p, q in zip(ca, cb)]
        raw = [y[rate][1] / x[rate][1] for x, y in zip(ra, rb)]
        print(f"{rate} kHz: cycles per sample A {st.median(ca):.2f} B {st.median(cb):.2f}, "
              f"B/A x{st.median(rat):.3f} (range {min(rat):.3f}-{max(rat):.3f}); best of all "
              f"runs A {min(ca):.2f} B {min(cb):.2f}, B/A x{min(cb) / min(ca):.3f}; uncalibrated "
              f"samples per CPU s B/A x{st.median(raw):.3f} (range {min(raw):.3f}-{max(raw):.3f})")


if __name__ == "__main__":
    main()
