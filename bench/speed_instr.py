#!/usr/bin/env python3
"""Instructions per input sample of the detector, per rate (2 / 3 / 4 / 5 / 12 / 32 kHz), i1q alone.

Usage: speed_instr.py DETECT_SPEED [SECONDS [RATE ...]] [--ab OTHER_DETECT_SPEED] [--lines]

Runs `DETECT_SPEED SECONDS 8 RATE` (one pass, nothing timed; with --lines case 10: three lines
listed to the detector, their cancellers in every block) under valgrind --tool=callgrind
--collect-atstart=no: the bench toggles the count on for the detector's calls on the second half of
the stream (past the start-up), so the figure is the steady state's. An instruction count does
not move with the VM's clock, its share of the host or the other sessions' load: two builds can be
compared to the instruction from one run each. What it cannot show: time. Instructions differ in
cost (a division, a dependent chain, a cache miss, a vector instruction doing 8 lanes' work), so a
change in instructions is a change in work, not in seconds; for time use `detect_speed S 7`
(cycles per sample against a calibration loop) or alternating pairs. With --ab it runs both
binaries and prints B/A per rate and per stage.

Per rate it prints the total and the main stages (inclusive: a stage's callees counted in it):
the decimator (decimate_avx2; its own instructions, with the per-output bookkeeping of on_dec that is
inlined into it), the per-block work (on_block: banks, tracking, decisions), the 10 ms means
(det_decide_mean), the conditioning (det_condition), the f1 probes (det_probe_run), the frame FFT
(do_fft). The stages are per input sample and per second of signal: work that follows the output
rate (500 Hz at every input rate) costs the same per signal second at every rate and grows per
input sample as the rate falls.
"""
import os
import re
import subprocess
import sys
import tempfile

RATES = [2000.0, 3000.0, 4000.0, 5000.0, 12000.0, 32000.0]
# (label, function, inclusive?); a function matches with GCC's clone suffixes (.constprop.0 ...)
STAGES = [
    ("decimator", "decimate_avx2", False),
    ("on_block", "on_block", True),
    ("means", "det_decide_mean", True),
    ("condition", "det_condition", True),
    ("probes", "det_probe_run", True),
    ("frame fft", "do_fft", True),
]


CASE = "8"


def count(binary, secs, rate, tmp):
    out = os.path.join(tmp, f"cg_{os.getpid()}_{int(rate)}.out")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")  # detect_speed re-execs itself without it
    r = subprocess.run(["valgrind", "--tool=callgrind", "--collect-atstart=no",
                        f"--callgrind-out-file={out}", binary, str(secs), CASE, str(rate)],
                       capture_output=True, text=True, env=env)
    m = re.search(r"counted (\d+)", r.stdout)
    if r.returncode != 0 or not m:
        sys.exit(f"{binary} at {rate} Hz failed:\n{r.stdout}\n{r.stderr[-2000:]}")
    counted = int(m.group(1))
    res = {}
    for inc in (False, True):
        a = subprocess.run(["callgrind_annotate", f"--inclusive={'yes' if inc else 'no'}",
                            "--threshold=100", out], capture_output=True, text=True).stdout
        for line in a.splitlines():
            mm = re.match(r"\s*([\d,]+)\s+(?:\([^)]*\)\s+)?(\S+)", line)
            if not mm:
                continue
            ir = int(mm.group(1).replace(",", ""))
            name = mm.group(2)
            if name == "PROGRAM" and "TOTALS" in line:
                res["total"] = ir
                continue
            fn = name.split(":")[-1].split(".")[0]
            for lab, fname, want_inc in STAGES:
                if want_inc == inc and fn == fname:
                    res[lab] = res.get(lab, 0) + ir
    os.unlink(out)
    return counted, res


def table(binary, secs, rates, tmp):
    rows = {}
    for rate in rates:
        n, res = count(binary, secs, rate, tmp)
        rows[rate] = (n, res)
        per = res.get("total", 0) / n
        st = ", ".join(f"{lab} {res.get(lab, 0) / n:.1f}" for lab, _, _ in STAGES)
        print(f"{binary} {rate / 1000:g} kHz: {per:.2f} instructions per sample "
              f"({per * rate:.0f} per signal second; {n} samples counted); per sample: {st}",
              flush=True)
    return rows


def main():
    global CASE
    args = sys.argv[1:]
    if "--lines" in args:
        args.remove("--lines")
        CASE = "10"
    other = None
    if "--ab" in args:
        k = args.index("--ab")
        other = args[k + 1]
        del args[k:k + 2]
    if not args:
        sys.exit(__doc__)
    binary = args[0]
    secs = float(args[1]) if len(args) > 1 else 20.0
    rates = [float(x) for x in args[2:]] or RATES
    with tempfile.TemporaryDirectory() as tmp:
        a = table(binary, secs, rates, tmp)
        if other:
            b = table(other, secs, rates, tmp)
            for rate in rates:
                (na, ra), (nb, rb) = a[rate], b[rate]
                ratio = lambda k: (rb.get(k, 0) / nb) / (ra.get(k, 0) / na) if ra.get(k) else 0
                st = ", ".join(f"{lab} x{ratio(lab):.3f}" for lab, _, _ in STAGES)
                print(f"B/A {rate / 1000:g} kHz: total x{ratio('total'):.4f}; {st}")


if __name__ == "__main__":
    main()
