#!/usr/bin/env python3
"""Benchmark: loopsmith.margins_batch over 100,000 plants against a loop of scipy-based margins in
the same run. The plants are Table 1's plant 1 with K, a, b each scaled by U(0.5, 1.5); the loop
is Eq. 1's, continuous. scipy's margins: the frequency response on a 2000-point log grid
(scipy.signal.freqs), then the crossings refined by brentq, per plant, on a sample of them; the
report gives the medians of 5 runs and the ratio per plant. Not a ctest (timing): run it by hand.
usage: PYTHONPATH=build/python python3 tests/bench/python_margins_bench.py [PLANTS] [SCIPY_SAMPLE]"""
import statistics
import sys
import time

import numpy as np
from scipy import optimize, signal

import loopsmith

n = int(sys.argv[1]) if len(sys.argv) > 1 else 100000
sample = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
rng = np.random.default_rng(1)
scale = rng.uniform(0.5, 1.5, size=(n, 3))
plants = [([0.0005311 * k], [0.0007501 * a, 0.01935 * b, 1.0, 0.0]) for k, a, b in scale]
eq1 = loopsmith.read_compensator(sys.path[0] + "/../../data/titan2/eq1_compensator.toml")
comp = (eq1.num, eq1.den)


def scipy_margins(num, den):
    w = np.logspace(-3, 3, 2000)
    _, h = signal.freqs(num, den, worN=w)
    mag, ph = np.abs(h), np.unwrap(np.angle(h))
    out = {}
    i = np.nonzero(np.diff(np.sign(mag - 1.0)))[0]
    if len(i):
        f = lambda x: abs(signal.freqs(num, den, worN=[x])[1][0]) - 1.0
        wc = optimize.brentq(f, w[i[0]], w[i[0] + 1], xtol=1e-14)
        out["pm"] = 180.0 + np.degrees(np.angle(signal.freqs(num, den, worN=[wc])[1][0]))
    j = np.nonzero(np.diff(np.sign(ph + np.pi)))[0]
    if len(j):
        g = lambda x: np.unwrap(np.angle(signal.freqs(num, den, worN=[w[j[0]], x])[1]))[-1] + np.pi
        wp = optimize.brentq(g, w[j[0]], w[j[0] + 1], xtol=1e-14)
        out["gm"] = -20 * np.log10(abs(signal.freqs(num, den, worN=[wp])[1][0]))
    return out


def loop_of(p):
    return np.polymul(comp[0], p[0]), np.polymul(comp[1], p[1])


ours, theirs = [], []
for _ in range(5):
    t0 = time.perf_counter()
    m = loopsmith.margins_batch(plants, comp)
    ours.append((time.perf_counter() - t0) / n)
    t0 = time.perf_counter()
    for p in plants[:sample]:
        scipy_margins(*loop_of(p))
    theirs.append((time.perf_counter() - t0) / sample)
# The two agree where both apply (a check that the comparison is of the same figures).
ref = scipy_margins(*loop_of(plants[0]))
assert abs(ref["pm"] - m["phase_margin_deg"][0]) < 1e-6 and abs(ref["gm"] - m["gain_margin_db"][0]) < 1e-6
a, b = statistics.median(ours), statistics.median(theirs)
print(f"margins_batch: {n} plants, {a * 1e6:.2f} us a plant (median of 5); scipy loop: {b * 1e6:.1f} us a plant "
      f"({sample} plants); ratio {b / a:.0f}x")
