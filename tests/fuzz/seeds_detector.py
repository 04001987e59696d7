#!/usr/bin/env python3
"""Writes the seed corpus of fuzz_detector (tests/fuzz/corpus/fuzz_detector/) in the byte layout
that fuzz_detector.c reads: configuration bytes (table indices; 0xff: a raw value follows), chunk
selector, noise seed, then 5-byte signal segments (kind, length - 1 as u16 LE, two parameters).
Run from the repository root: python3 tests/fuzz/seeds_detector.py"""
import os
import struct

OUT = os.path.join("tests", "fuzz", "corpus", "fuzz_detector")


def cfg(rate=0, inputs=0, drive=0, band=0, band_extra=b"", fa=0, amp=0, knm=0, dur=0, rng=0,
        lines=(), nl=None, chunk=1, seed=1):
    b = bytes([rate, inputs, drive, band]) + band_extra + bytes([fa, amp, knm, dur, rng])
    b += bytes([len(lines) if nl is None else nl]) + bytes(lines)
    return b + bytes([chunk, seed])


def seg(kind, n, p1=0, p2=0):
    return bytes([kind]) + struct.pack("<H", n - 1) + bytes([p1, p2])


GROW = (28 << 3) | 1   # oscillation growing at 3/s
DECAY = (8 << 3) | 1   # decaying at -2/s
QUIET = lambda n: seg(0, n, 75, 8)  # 600 A DC, 0.5 A noise

SEEDS = {
    # 5 kHz, i1q: a self-excited oscillation at 53 Hz after the warm-up
    "torsion_5k": cfg() + QUIET(30000) + seg(GROW, 7000, 132, 0) + QUIET(20000),
    # three inputs, a slip-like dip and a decaying ring, then a NaN in i1d
    "slip_3in": cfg(inputs=3, drive=1, chunk=2) + QUIET(30000) + seg(3, 400, 123, 80) +
    seg(DECAY, 5000, 164, 160) + QUIET(5000) + seg(4, 1, 0, 1) + QUIET(1000),
    # 2 kHz, worn drive, huge finite values after the warm-up
    "huge_2k": cfg(rate=1, drive=2, chunk=3) + seg(0, 12000, 75, 8) + seg(6, 3000, 38, 33) +
    seg(0, 4000, 75, 8),
    # the fuzzer's bytes as samples (a raw stream shifted by one byte), then Inf
    "raw_shifted": cfg(chunk=4) + QUIET(25000) + seg(5, 2999) +
    b"".join(struct.pack("<f", 600.0 + (k % 7)) for k in range(3000))[1:] + seg(4, 1, 1, 0),
    # a user band and a 1 A limit, denormal silence, specials, a known 50 Hz line and 100 A range
    "band_denormal": cfg(band=0xc0, band_extra=bytes([90, 40]), amp=1, rng=2, lines=[0],
                         chunk=0) + seg(7, 30000) + seg(4, 1, 3, 0) + seg(4, 1, 5, 0) +
    QUIET(3000),
    # a stationary line at 52.9 Hz given as known interference, 10 kHz
    "known_line": cfg(rate=3, lines=[5, 0], chunk=5) + QUIET(20000) + seg(1 | (16 << 3), 30000,
                                                                         132, 100),
    # invalid configurations: a raw rate of 1e308, unknown input bits, range 0, 9 lines at 1 MHz
    "bad_rate": bytes([0xff]) + struct.pack("<d", 1e308) + bytes(12),
    "bad_inputs": cfg(inputs=0xfe),
    "bad_range": cfg(rng=5),
    "bad_lines": cfg(nl=0xf9, lines=[7] * 9),
}

if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    for name, data in SEEDS.items():
        with open(os.path.join(OUT, name), "wb") as f:
            f.write(data)
