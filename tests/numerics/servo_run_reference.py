#!/usr/bin/env python3
"""`servo-run --io sim` on a degree-20 plant against an independent closed-loop simulation.

The plant: Table 1's plant 1, K / (s (a s^2 + b s + 1)), times eight unit-gain modes from 150 to
3000 rad/s (zeta 0.1 to 0.3) and a pole at 5000 rad/s: degree 20. The loop: Eq. 1 at 1 kHz as
design-comp writes it into a gain file, a 0.1 deg step, no friction, --exact-io (no DAC rounding,
no resolver quantization), 5 s. The reference reads the gain file's sections, ki and integral
rule itself (tomllib), steps each section in transposed direct form II and the integral with the
paper's anti-windup rule (cleared on an error sign change, clamped; the command clipped), and the
plant by its exact zero-order-hold modes from its roots found in 60 digits from the doubles the
tool reads, all in 60 digits: y[k] read, u[k] computed from r - y[k], held over [k T, (k+1) T).
Every sample of the tool's log (y and u) must agree to 1e-9 of its peak.

usage: servo_run_reference.py BIN_DIR DATA_DIR
"""
import csv
import math
import os
import subprocess
import sys
import tempfile
import tomllib

import mpmath as mp
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from margins_reference import residues_over_s  # noqa: E402

mp.mp.dps = 60
K, A, B = 0.0005311, 0.0007501, 0.01935  # Table 1, plant 1


def plant():
    base = list(np.roots([A, B, 1.0]))
    modes = []
    gain = K
    for i, w in enumerate(np.geomspace(150.0, 3000.0, 8)):
        z = 0.1 + 0.2 * i / 7
        modes += [complex(-z * w, w * math.sqrt(1 - z * z)), complex(-z * w, -w * math.sqrt(1 - z * z))]
        gain *= w * w
    gain *= 5000.0
    poles = [0.0] + base + modes + [-5000.0]
    den = np.real(np.poly(poles)) * A
    num = [gain]
    return [float(x) for x in num], [float(x) for x in den]


def main():
    bin_dir, data = sys.argv[1], sys.argv[2]
    num, den = plant()
    rate = 1000.0
    step = mp.mpf(0.1) * mp.pi / 180
    with tempfile.TemporaryDirectory() as d:
        p_toml, g_toml, log = os.path.join(d, "p.toml"), os.path.join(d, "g.toml"), os.path.join(d, "log.csv")
        with open(p_toml, "w") as f:
            f.write("[[plant]]\nname = \"deg20\"\nnum = [%s]\nden = [%s]\n" %
                    (", ".join(repr(x) for x in num), ", ".join(repr(x) for x in den)))
        subprocess.run([os.path.join(bin_dir, "design-comp"), os.path.join(data, "titan2/elbow_plants.toml"), "--from",
                        os.path.join(data, "titan2/eq1_compensator.toml"), "--sample-rate", repr(rate), "-o", g_toml],
                       check=True, stdout=subprocess.DEVNULL)
        subprocess.run([os.path.join(bin_dir, "servo-run"), g_toml, "--io", "sim", "--plant", p_toml, "--no-friction",
                        "--exact-io", "--trajectory", "step:0.1deg", "--duration", "5s", "--as-fast-as-possible",
                        "--log", log, "-q"], check=True)
        with open(g_toml, "rb") as f:
            joint = tomllib.load(f)["joint"][0]
        rows = [r for r in csv.reader(open(log))][1:]
    disc, rt = joint["discrete"], joint["runtime"]
    assert joint["sample_rate_hz"] == rate
    sections = [[mp.mpf(c) for c in s] for s in disc["sections"]]
    ki = mp.mpf(disc.get("ki", 0.0))
    trapezoidal = disc.get("integral_rule", "trapezoidal") == "trapezoidal"
    ilim, olim = mp.mpf(rt["integral_limit_counts"]), mp.mpf(rt["output_limit_counts"])
    factor = mp.mpf(rt["integral_sign_change_factor"])
    T = 1 / mp.mpf(rate)
    # The plant's exact ZOH modes, from its roots in 60 digits (the integrator apart).
    c = [mp.mpf(x) for x in den]
    assert c[-1] == 0
    c.pop()
    poles = [mp.mpc(p) for p in mp.polyroots(c, maxsteps=800, extraprec=800)]
    k = mp.mpf(num[0]) / mp.mpf(den[0])
    r0 = k
    for p in poles:
        r0 /= -p
    res = residues_over_s(k, [], poles, 0)
    E = [mp.exp(p * T) for p in poles]
    G = [(e - 1) / p for e, p in zip(E, poles)]
    x0, x = mp.mpf(0), [mp.mpc(0)] * len(poles)
    s1 = [mp.mpf(0)] * len(sections)
    s2 = [mp.mpf(0)] * len(sections)
    integral, e_prev = mp.mpf(0), mp.mpf(0)
    y_ref, u_ref = [], []
    for _ in rows:
        y = mp.re(r0 * x0 + sum(r * xi for r, xi in zip(res, x)))
        e = step - y
        v = e
        for i, (b0, b1, b2, a1, a2) in enumerate(sections):
            out = b0 * v + s1[i]
            s1[i] = b1 * v - a1 * out + s2[i]
            s2[i] = b2 * v - a2 * out
            v = out
        if ki != 0:
            if (e > 0 > e_prev) or (e < 0 < e_prev):
                integral *= factor
            integral += ki * T * (e + e_prev) / 2 if trapezoidal else ki * T * e_prev
            integral = max(-ilim, min(ilim, integral))
        e_prev = e
        u = max(-olim, min(olim, v + integral))
        u_dac = max(mp.mpf(-2048), min(mp.mpf(2047), u))  # the DAC's range
        y_ref.append(float(y))
        u_ref.append(float(u))
        x0 += T * u_dac
        x = [ei * xi + g * u_dac for ei, xi, g in zip(E, x, G)]
    y_tool = [float(r[2]) for r in rows]
    u_tool = [float(r[3]) for r in rows]
    worst = 0.0
    for name, tool, ref in (("y", y_tool, y_ref), ("u", u_tool, u_ref)):
        peak = max(abs(v) for v in ref)
        diff = max(abs(a - b) for a, b in zip(tool, ref)) / peak
        worst = max(worst, diff)
        print("%s: %d samples, peak %.6g, worst difference %.3g of the peak" % (name, len(ref), peak, diff))
    return 0 if worst <= 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
