#!/usr/bin/env python3
"""`sweep sim` on a degree-20 plant against an independent simulation in mpmath.

The plant: ten lightly damped modes from 1 to 3000 rad/s (zeta 0.02 to 0.3) and an
integrator, degree 21 over a numerator of degree 4, played a 1..2000 rad/s chirp at 1 kHz
without quantization or noise. The reference starts from the plant's double coefficients as the
tool reads them, finds the roots in 60 digits and steps the exact zero-order-hold modes
x_i[k+1] = e^{p_i T} x_i[k] + (e^{p_i T} - 1)/p_i u[k] (the integrator: x[k+1] = x[k] + T u[k]),
y[k] = sum r_i x_i[k], in 60 digits. Every sample of the tool's log must agree to 1e-9 of the
output's peak (its CSV prints 17 significant digits).

usage: sim_reference.py SWEEP
"""
import csv
import math
import os
import subprocess
import sys
import tempfile

import mpmath as mp
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from margins_reference import residues_over_s  # noqa: E402

mp.mp.dps = 60


def plant():
    poles = [0.0]
    for i, w in enumerate(np.geomspace(1.0, 3000.0, 10)):
        z = 0.02 + 0.28 * i / 9
        poles += [complex(-z * w, w * math.sqrt(1 - z * z)), complex(-z * w, -w * math.sqrt(1 - z * z))]
    zeros = [-0.5, -40.0, -700.0, -5000.0]
    den = np.real(np.poly(poles))
    num = np.real(np.poly(zeros)) * 1e25
    return [float(x) for x in num], [float(x) for x in den]


def main():
    sweep = sys.argv[1]
    num, den = plant()
    rate = 1000.0
    with tempfile.TemporaryDirectory() as d:
        with open(os.path.join(d, "p.toml"), "w") as f:
            f.write("[[plant]]\nname = \"deg21\"\nnum = [%s]\nden = [%s]\n" %
                    (", ".join(repr(x) for x in num), ", ".join(repr(x) for x in den)))
        ex, log = os.path.join(d, "ex.csv"), os.path.join(d, "log.csv")
        subprocess.run([sweep, "plan", "--kind", "chirp", "--duration", "3s", "--taper", "0.5s", "--sample-rate",
                        repr(rate), "--w-min", "1", "--w-max", "2000", "-o", ex], check=True)
        subprocess.run([sweep, "sim", ex, "--plant", os.path.join(d, "p.toml"), "--resolver-counts", "0", "-o", log],
                       check=True)
        rows = [r for r in csv.reader(l for l in open(log) if not l.startswith("#"))][1:]
    t = [float(r[0]) for r in rows]
    u = [mp.mpf(r[1]) for r in rows]
    y_tool = [float(r[2]) for r in rows]
    # The reference: roots in 60 digits from the same doubles, then the exact modes.
    c = [mp.mpf(x) for x in den]
    c.pop()  # the integrator: the trailing zero coefficient, exactly
    poles = [mp.mpc(p) for p in mp.polyroots(c, maxsteps=500, extraprec=500)]
    zeros = [mp.mpc(z) for z in mp.polyroots([mp.mpf(x) for x in num], maxsteps=200, extraprec=300)]
    k = mp.mpf(num[0]) / mp.mpf(den[0])
    T = 1 / mp.mpf(rate)
    # P(s) = r0 / s + sum r_i / (s - p_i)
    r0 = k
    for z in zeros:
        r0 *= -z
    for p in poles:
        r0 /= -p
    res = residues_over_s(k, zeros, poles, 0)  # P's own residues (its 1/s is the integrator)
    E = [mp.exp(p * T) for p in poles]
    G = [(e - 1) / p for e, p in zip(E, poles)]
    x0 = mp.mpf(0)
    x = [mp.mpc(0)] * len(poles)
    y_ref = []
    for uk in u:
        y_ref.append(float(mp.re(r0 * x0 + sum(r * xi for r, xi in zip(res, x)))))
        x0 += T * uk
        x = [e * xi + g * uk for e, xi, g in zip(E, x, G)]
    peak = max(abs(v) for v in y_ref)
    worst = max(abs(a - b) for a, b in zip(y_tool, y_ref)) / peak
    print("%d samples over %.3g s, peak %.6g rad: worst difference %.3g of the peak" % (len(t), t[-1], peak, worst))
    return 0 if worst <= 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
