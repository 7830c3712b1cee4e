#!/usr/bin/env python3
"""Random loops through `nichols --json` against an independent reference in mpmath.

Each case is a random plant of degree 3 to 20 (real poles and resonances from 1 to 10^4 rad/s,
some unstable, some with an integrator, zeros on either side), its coefficients scaled by
10^k, k in [-12, 12], with a random lead-lag compensator, continuous or sampled at a random
rate from 10 Hz to 1 MHz. The tool reads the plant's double coefficients from a TOML file; the
reference starts from the same doubles and never uses the tool's methods:

- the plant's roots by mpmath.polyroots at 80 digits (no balancing, no state space);
- sampled: the zero-order hold by partial fractions in 80 digits, (1 - 1/z) Z{P(s)/s} =
  c1 + c2 T / (z - 1) + sum r_i (z - 1) / (z - e^{p_i T}), written in lambda = (2/T)(z-1)/(z+1)
  (where the roots stay apart at any rate), its numerator's roots by polyroots again; the
  compensator under Tustin is C(lambda) itself;
- the crossings located on a dense grid (log spaced, refined around every root's frequency)
  and solved by bisection in 80 digits; the peak sensitivity by golden section around the grid's
  minimum; stability from the roots of D + N of the closed loop, in 80 digits.

Compared: the number of gain and phase crossings, every crossing's frequency and margin, the
peak sensitivity and the stability verdict. Margins to 1e-7 relative (1e-7 absolute below 1 dB
or 1 deg), frequencies to 1e-7 relative. Cases the reference cannot call (a closed-loop pole
within 1e-9 of the stability boundary, crossings closer than 1e-6 relative, a tangency) are
drawn again, and counted.

usage: margins_reference.py NICHOLS [CASES] [SEED]
"""
import json
import math
import multiprocessing
import os
import random
import subprocess
import sys
import tempfile

import mpmath as mp
import numpy as np

mp.mp.dps = 80
TOL = 1e-7
# Phase crossings where |L| is below 1e-6 (a gain margin over 120 dB) are not compared: there
# the sampled loop's phase rests on its hold zeros far out on the w-plane axis, which double
# precision places to a few digits only, and no margin of interest is decided.
GM_RANGE_DB = 120.0
# A mode growing by more than e^12 per sample: the tool refuses the sampled loop (exit 3).
MAX_UNSTABLE_PT = 12.0


def draw_case(rng):
    n = rng.randint(3, 20)
    poles = []
    integrator = rng.random() < 0.5
    if integrator:
        poles.append(0.0)
    while len(poles) < n:
        w = 10 ** rng.uniform(0, 4)
        if n - len(poles) >= 2 and rng.random() < 0.6:
            z = 10 ** rng.uniform(-2, -0.15)
            sign = -1.0 if rng.random() < 0.95 else 1.0
            poles.append(complex(sign * z * w, w * math.sqrt(1 - z * z)))
            poles.append(complex(sign * z * w, -w * math.sqrt(1 - z * z)))
        else:
            sign = -1.0 if rng.random() < 0.9 else 1.0
            poles.append(sign * w)
    m = rng.randint(0, min(4, n - 1))
    zeros = [(-1.0 if rng.random() < 0.85 else 1.0) * 10 ** rng.uniform(0, 4) for _ in range(m)]
    den = np.real(np.poly(poles))
    num = np.real(np.poly(zeros)) if zeros else np.array([1.0])
    # The gain puts |P C| = 1 near a random frequency, so that the loop crosses somewhere.
    rate = 0.0 if rng.random() < 0.4 else 10 ** rng.uniform(1, 6)
    wmax = 3.0 * math.pi * rate / 10 if rate else 1e4
    wc = 10 ** rng.uniform(-1, math.log10(max(wmax, 1.0)))
    kz, kp = sorted([10 ** rng.uniform(-1, 4), 10 ** rng.uniform(-1, 4)])
    if rng.random() < 0.5:
        kz, kp = kp, kz  # lag instead of lead
    s = 1j * wc
    pc = abs(np.polyval(num, s) / np.polyval(den, s) * (s / kz + 1) / (s / kp + 1))
    gain = 10 ** rng.uniform(-0.5, 0.5) / pc
    k = rng.randint(-12, 12)
    num = num * gain * 10.0 ** k
    den = den * 10.0 ** k
    return {"num": [float(x) for x in num], "den": [float(x) for x in den], "kz": kz, "kp": kp, "rate": rate}


def write_case(d, case):
    with open(os.path.join(d, "p.toml"), "w") as f:
        f.write("[[plant]]\nname = \"p\"\nnum = [%s]\nden = [%s]\n" %
                (", ".join(repr(x) for x in case["num"]), ", ".join(repr(x) for x in case["den"])))
    with open(os.path.join(d, "c.toml"), "w") as f:
        f.write("[compensator]\ngain = 1.0\nzeros_rad_s = [%r]\npoles_rad_s = [%r]\n" % (case["kz"], case["kp"]))


def polyroots(c, maxsteps, extraprec):
    """The roots of c[0] x^n + ... + c[n] to the working precision: Durand-Kerner's iteration at
    80 + 20 digits from numpy's double roots (a few steps where mpmath.polyroots, from its generic
    start, takes hundreds at 80 digits + extraprec bits); where it does not converge in 60 steps
    (clustered roots, coefficients beyond double's range), mpmath.polyroots itself."""
    n = len(c) - 1
    if n < 1:
        return []
    try:
        seeds = np.roots([complex(x) for x in c])
    except (OverflowError, ValueError, np.linalg.LinAlgError):
        seeds = None
    tol = mp.mpf(10) ** -(mp.mp.dps - 20)
    if seeds is not None and len(seeds) == n and np.all(np.isfinite(seeds)):
        with mp.workdps(mp.mp.dps + 20):
            a = [mp.mpc(x) / c[0] for x in c]
            z = [mp.mpc(complex(x)) for x in seeds]
            for _ in range(60):
                worst = mp.mpf(0)
                for i in range(n):
                    num = a[0]
                    for x in a[1:]:
                        num = num * z[i] + x
                    den = mp.mpc(1)
                    for j in range(n):
                        if j != i:
                            den *= z[i] - z[j]
                    if den == 0:
                        break
                    dz = num / den
                    z[i] -= dz
                    worst = max(worst, abs(dz) / max(abs(z[i]), mp.mpf(10) ** -300))
                else:
                    if worst < tol:
                        # Real coefficients: a real root's imaginary part is rounding, made 0 (as
                        # polyroots gives it).
                        real = all(mp.im(x) == 0 for x in c)
                        return [mp.mpf(mp.re(x)) if real and abs(mp.im(x)) <= tol * abs(x) else +x for x in z]
                    continue
                break
    return mp.polyroots(c, maxsteps=maxsteps, extraprec=extraprec)


def mp_roots(coeffs):
    """Roots and leading coefficient; roots at the origin (trailing zero coefficients) exact."""
    c = [mp.mpf(x) for x in coeffs]
    at_origin = 0
    while len(c) > 1 and c[-1] == 0:
        c.pop()
        at_origin += 1
    r = polyroots(c, maxsteps=400, extraprec=600) if len(c) > 1 else []
    return [mp.mpc(x) for x in r] + [mp.mpc(0)] * at_origin, c[0]


def poly_from_roots(roots):
    p = [mp.mpc(1)]
    for r in roots:
        q = [mp.mpc(0)] * (len(p) + 1)
        for i, a in enumerate(p):
            q[i] += a
            q[i + 1] -= a * r
        p = q
    return p


def poly_mul(a, b):
    q = [mp.mpc(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            q[i + j] += x * y
    return q


def poly_add(a, b):
    n = max(len(a), len(b))
    a = [mp.mpc(0)] * (n - len(a)) + list(a)
    b = [mp.mpc(0)] * (n - len(b)) + list(b)
    return [x + y for x, y in zip(a, b)]


def residues_over_s(k, zeros, poles, at_origin):
    """Residues of k prod(s - z) / (s^(1 + at_origin) prod(s - p)) at the poles p (simple, nonzero)."""
    res = []
    for i, p in enumerate(poles):
        v = k / p ** (1 + at_origin)
        for z in zeros:
            v *= p - z
        for j, q in enumerate(poles):
            if j != i:
                v /= p - q
        res.append(v)
    return res


class Loop:
    """k prod(lam - z) / prod(lam - p) on lambda = s (continuous) or the w-plane (sampled)."""

    def __init__(self, k, zeros, poles):
        self.k, self.zeros, self.poles = mp.mpc(k), zeros, poles

    def __call__(self, lam):
        v = self.k
        for z in self.zeros:
            v *= lam - z
        for p in self.poles:
            v /= lam - p
        return v


def reference_loop(case):
    zp, kn = mp_roots(case["num"])
    pp, kd = mp_roots(case["den"])
    k = kn / kd
    kz, kp = mp.mpf(case["kz"]), mp.mpf(case["kp"])
    # C(lam) = (lam/kz + 1)/(lam/kp + 1) = (kp/kz) (lam + kz)/(lam + kp)
    if not case["rate"]:
        return Loop(k * kp / kz, zp + [-kz], pp + [-kp])
    T = 1 / mp.mpf(case["rate"])
    zero = [p for p in pp if p == 0]
    nonzero = [p for p in pp if p != 0]
    assert len(zero) <= 1

    def P(s):
        v = k
        for z in zp:
            v *= s - z
        for p in pp:
            v /= s - p
        return v

    # P(s)/s = sum r_i/(s - p_i) + c1/s + c2/s^2.
    res = residues_over_s(k, zp, nonzero, len(zero))
    if zero:
        q0 = k
        for z in zp:
            q0 *= -z
        for p in nonzero:
            q0 /= -p
        c2 = q0
        c1 = q0 * (sum(-1 / z for z in zp) + sum(1 / p for p in nonzero))
    else:
        c1, c2 = P(mp.mpf(0)), mp.mpf(0)
    # In lambda: z - 1 = lam T / (1 - lam T/2), z - E = ((1 - E) + lam T (1 + E)/2) / (1 - lam T/2).
    # H = c1 + c2 (1 - lam T/2) / lam + sum r_i lam T / ((1 - E_i) + lam T (1 + E_i) / 2).
    # Common denominator prod_i (lam - l_i) [times lam]; l_i = (2/T) tanh(p_i T / 2).
    lam_p = [2 / T * mp.tanh(p * T / 2) for p in nonzero]
    den_roots = lam_p + ([mp.mpc(0)] if zero else [])
    D = poly_from_roots(den_roots)
    N = [c1 * x for x in D]
    if zero:
        Dn = poly_from_roots(lam_p)  # D / lam
        N = poly_add(N, [c2 * x for x in poly_mul(Dn, [-T / 2, mp.mpc(1)])])
    for i, p in enumerate(nonzero):
        E = mp.exp(p * T)
        # r lam T / ((T (1 + E)/2) (lam - l_i)) = (2 r / (1 + E)) lam / (lam - l_i)
        others = [x for j, x in enumerate(den_roots) if j != i]
        term = poly_mul(poly_from_roots(others), [mp.mpc(1), mp.mpc(0)])
        N = poly_add(N, [2 * res[i] / (1 + E) * x for x in term])
    # A leading coefficient that vanishes (to 60 of the 80 digits, compared on the variable scaled
    # by the roots' geometric mean) is dropped: N's degree is then below D's.
    sc = mp.exp(sum(mp.log(abs(r)) for r in den_roots if r != 0) / max(1, sum(1 for r in den_roots if r != 0)))
    while len(N) > 1:
        n = len(N) - 1
        size = max(abs(x) * sc ** (n - i) for i, x in enumerate(N))
        if abs(N[0]) * sc ** n > mp.mpf(10) ** -60 * size:
            break
        N = N[1:]
    hz = polyroots(N, maxsteps=600, extraprec=800) if len(N) > 1 else []
    return Loop(N[0] * kp / kz, [mp.mpc(x) for x in hz] + [-kz], den_roots + [-kp])


def bisect(f, a, b, it=200):
    """A sign change of f in [a, b], to 1e-30 relative: regula falsi with the Illinois rule (the
    bracket is kept, and shrinks superlinearly from both ends), bisection where a step falls out."""
    fa, fb = f(a), f(b)
    side = 0
    for _ in range(it):
        m = (a * fb - b * fa) / (fb - fa) if fb != fa else (a + b) / 2
        if not a < m < b:
            m = (a + b) / 2
        fm = f(m)
        if fm == 0:
            return m
        if (fm < 0) == (fb < 0):
            b, fb = m, fm
            if side == -1:
                fa /= 2
            side = -1
        else:
            a, fa = m, fm
            if side == 1:
                fb /= 2
            side = 1
        if b - a <= mp.mpf(10) ** -30 * b:
            break
    return (a + b) / 2


def reference_figures(L, rate):
    roots = [r for r in L.zeros + L.poles if abs(r) > 0]
    ylo = min(abs(r) for r in roots) * 1e-5
    yhi = max(abs(r) for r in roots) * 1e5
    # Beyond the roots |L| follows its asymptotes: take the grid past where they cross 1.
    rel = len(L.poles) - len(L.zeros)
    if rel > 0:
        yhi = max(yhi, 1e3 * float(abs(L.k)) ** (1.0 / rel))
    nu = sum(1 for p in L.poles if abs(p) == 0) - sum(1 for z in L.zeros if abs(z) == 0)
    if nu > 0:
        k0 = abs(L.k)
        for z in L.zeros:
            if abs(z) > 0:
                k0 *= abs(z)
        for p in L.poles:
            if abs(p) > 0:
                k0 /= abs(p)
        ylo = min(ylo, 1e-3 * float(k0) ** (1.0 / nu))
    grid = set(np.geomspace(float(ylo), float(yhi), 6000))
    for r in roots:
        im, re = abs(float(r.imag)), abs(float(r.real))
        if im > 0:
            for f in np.linspace(-8, 8, 81):
                y = im + f * max(re, 1e-12 * im)
                if y > 0:
                    grid.add(y)
    ys = np.array(sorted(grid))
    zf = np.array([complex(z) for z in L.zeros])
    pf = np.array([complex(p) for p in L.poles])
    lam = 1j * ys
    val = complex(L.k) * np.prod(lam[:, None] - zf[None, :], axis=1) / np.prod(lam[:, None] - pf[None, :], axis=1)
    lm = np.log(np.abs(val))
    ph = np.unwrap(np.angle(val))
    T = 1 / mp.mpf(rate) if rate else None
    w_of = (lambda y: 2 / T * mp.atan(y * T / 2)) if rate else (lambda y: y)

    def logmag(y):
        return mp.log(abs(L(1j * y)))

    gains = []
    for i in range(len(ys) - 1):
        if (lm[i] < 0) != (lm[i + 1] < 0):
            y = bisect(logmag, mp.mpf(ys[i]), mp.mpf(ys[i + 1]))
            pm = 180 + mp.degrees(mp.arg(L(1j * y)))
            pm = (pm + 180) % 360 - 180
            gains.append((float(w_of(y)), float(pm)))
    phases = []
    for i in range(len(ys) - 1):
        a, b = ph[i], ph[i + 1]
        ka, kb = math.floor((a - math.pi) / (2 * math.pi)), math.floor((b - math.pi) / (2 * math.pi))
        if ka != kb:
            if abs(ka - kb) > 1:
                raise ValueError("two phase crossings in one grid step")
            # Im L changes sign at an odd multiple of pi.
            f = lambda y: mp.im(L(1j * y)) * (1 if mp.re(L(1j * y)) < 0 else 0) + (
                0 if mp.re(L(1j * y)) < 0 else mp.mpf(1))
            g = lambda y: mp.im(L(1j * y))
            ya, yb = mp.mpf(ys[i]), mp.mpf(ys[i + 1])
            if (g(ya) < 0) == (g(yb) < 0):
                raise ValueError("phase crossing not bracketed")
            y = bisect(g, ya, yb)
            if mp.re(L(1j * y)) < 0:
                phases.append((float(w_of(y)), float(-20 * mp.log10(abs(L(1j * y))))))
    # Sampled, a loop of relative degree 0 in lambda ends at w = pi/T (lambda -> infinity) with
    # L = k: a phase crossing there when k < 0.
    k_end = complex(L.k) if len(L.zeros) == len(L.poles) else 0.0
    if rate and len(L.zeros) == len(L.poles) and k_end.real < 0 and abs(k_end.imag) <= 1e-12 * abs(k_end):
        phases.append((float(mp.pi / T), float(-20 * mp.log10(abs(L.k)))))
    # Peak sensitivity: golden section around the grid's minimum of |1 + L|, and the limits.
    r = np.abs(1 + val)
    i = int(np.argmin(r))
    a, b = mp.mpf(ys[max(i - 1, 0)]), mp.mpf(ys[min(i + 1, len(ys) - 1)])
    h = lambda y: abs(1 + L(1j * y))
    g = (mp.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    for _ in range(100):
        if h(c) < h(d):
            b, d = d, c
            c = b - g * (b - a)
        else:
            a, c = c, d
            d = a + g * (b - a)
    ms = min(h((a + b) / 2), mp.mpf(r[0]), mp.mpf(r[-1]), mp.mpf(abs(1 + k_end)) if rel <= 0 else mp.mpf(1))
    # Stability: the closed loop's poles, D + N in lambda.
    D = poly_from_roots(L.poles)
    N = [L.k * x for x in poly_from_roots(L.zeros)]
    cl = polyroots(poly_add(D, N), maxsteps=600, extraprec=800)
    margin = min(abs(mp.re(p)) / max(abs(p), mp.mpf(10) ** -30) for p in cl)
    if margin < 1e-9:
        raise ValueError("a closed-loop pole on the boundary")
    stable = all(mp.re(p) < 0 for p in cl)
    return {"gain": gains, "phase": phases, "ms_db": float(-20 * mp.log10(ms)), "stable": stable}


def close(a, b, tol=TOL):
    return abs(a - b) <= tol * max(abs(b), 1.0)


def compare(tool, ref):
    bad = []
    if tool["closed_loop_stable"] != ref["stable"]:
        bad.append("stability: tool %s, reference %s" % (tool["closed_loop_stable"], ref["stable"]))
    tg = [(c["w_rad_s"], c["phase_margin_deg"]) for c in tool["crossings"]["gain"]]
    tp = [(c["w_rad_s"], c["gain_margin_db"]) for c in tool["crossings"]["phase"]
          if c["w_rad_s"] > 0 and abs(c["gain_margin_db"]) <= GM_RANGE_DB]
    rg, rp = ref["gain"], [c for c in ref["phase"] if c[0] > 0 and abs(c[1]) <= GM_RANGE_DB]
    for what, t, r in (("gain", tg, rg), ("phase", tp, rp)):
        if len(t) != len(r):
            bad.append("%s crossings: tool %s, reference %s" % (what, t, r))
            continue
        for (tw, tm), (rw, rm) in zip(t, r):
            if not close(tw, rw) or not close(tm, rm):
                bad.append("%s crossing: tool (%.12g, %.12g), reference (%.12g, %.12g)" % (what, tw, tm, rw, rm))
    if not close(tool["ms_db"], ref["ms_db"]):
        bad.append("Ms: tool %.12g dB, reference %.12g dB" % (tool["ms_db"], ref["ms_db"]))
    return bad


def run_case(args):
    """One case: the reference, then the tool. Returns (status, message, stable)."""
    nichols, case = args
    try:
        ref = reference_figures(reference_loop(case), case["rate"])
    except (ValueError, ZeroDivisionError, mp.libmp.libhyper.NoConvergence):
        return "redrawn", "", False
    ws = sorted(c[0] for c in ref["gain"] + ref["phase"])
    if any(b - a <= 1e-6 * b for a, b in zip(ws, ws[1:])):
        return "redrawn", "", False
    with tempfile.TemporaryDirectory() as d:
        write_case(d, case)
        cmd = [nichols, os.path.join(d, "p.toml"), "-c", os.path.join(d, "c.toml"), "--json"]
        if case["rate"]:
            cmd += ["--sample-rate", repr(case["rate"])]
        p = subprocess.run(cmd, capture_output=True, text=True)
    growth = max([r.real for r in np.roots(case["den"])] + [0.0]) / case["rate"] if case["rate"] else 0.0
    if growth > MAX_UNSTABLE_PT:
        if p.returncode != 3 or "unstable pole" not in p.stderr:
            return "failed", "e^%.3g per sample: expected a refusal (exit 3), got exit %d" % (growth, p.returncode), False
        return "refused", "", False
    if p.returncode != 0:
        return "failed", "exit %d: %s" % (p.returncode, p.stderr.strip()), ref["stable"]
    bad = compare(json.loads(p.stdout)["plants"][0], ref)
    if bad:
        return "failed", "degree %d, rate %g Hz: %s" % (len(case["den"]) - 1, case["rate"], "; ".join(bad)), ref["stable"]
    return "passed", "", ref["stable"]


def main():
    nichols = sys.argv[1]
    cases = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    seed = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    rng = random.Random(seed)
    counts = {"passed": 0, "failed": 0, "refused": 0, "redrawn": 0}
    stable = done = 0
    with multiprocessing.Pool(os.cpu_count()) as pool:
        while done < cases:
            batch = [draw_case(rng) for _ in range(cases - done)]
            for case, (status, message, st) in zip(batch, pool.map(run_case, [(nichols, c) for c in batch])):
                counts[status] += 1
                if status == "redrawn":
                    continue
                done += 1
                stable += st
                if status == "failed":
                    print("case %d: %s\n  %s" % (done, message, json.dumps(case)))
    print("%d cases (%d stable, %d unstable, %d refused as unresolvable), %d failed; %d drawn again "
          "(reference undecided)" % (done, stable, done - stable - counts["refused"], counts["refused"],
                                     counts["failed"], counts["redrawn"]))
    return 1 if counts["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
