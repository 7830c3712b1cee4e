"""The Python module against the tools: the same figures as `nichols --json`, `qft-drive --json`,
`df-limitcycle --json`, `fit-plant` and the gain files on the bundled data, numpy round trips,
python-control-like objects, and the exceptions.

Run by ctest with LOOPSMITH_BIN (the tools) and LOOPSMITH_DATA (data/) in the environment and the
module on PYTHONPATH.
"""
import json
import math
import os
import subprocess
import tomllib

import numpy as np
import pytest

import loopsmith

BIN = os.environ["LOOPSMITH_BIN"]
DATA = os.environ["LOOPSMITH_DATA"]
PLANTS = os.path.join(DATA, "titan2", "elbow_plants.toml")
EQ1 = os.path.join(DATA, "titan2", "eq1_compensator.toml")


def tool_json(*args):
    out = subprocess.run([os.path.join(BIN, args[0]), *args[1:], "--json"], capture_output=True, text=True)
    assert out.returncode in (0, 1), out.stderr
    return json.loads(out.stdout)


def same(a, b, rel=1e-12):
    """a number of the module against the tool's JSON (null there is inf or nan here)."""
    if b is None:
        return not math.isfinite(a)
    return abs(a - b) <= rel * max(1.0, abs(b))


KEYS = ("gain_margin_db", "w_phase_crossover_rad_s", "phase_margin_deg", "w_gain_crossover_rad_s",
        "delay_margin_s", "ms_db", "w_ms_rad_s")


@pytest.mark.parametrize("rate", [None, 120.0, 1000.0])
def test_margins_are_nichols_json(rate):
    args = ["nichols", PLANTS, "-c", EQ1] + (["--sample-rate", str(rate)] if rate else [])
    ref = tool_json(*args)["plants"]
    comp = loopsmith.read_compensator(EQ1)
    plants = loopsmith.read_plant_set(PLANTS)
    for p, r in zip(plants, ref):
        m = loopsmith.margins(p, comp, rate)
        for k in KEYS:
            assert same(m[k], r[k]), (p.name, k, m[k], r[k])
        assert m["closed_loop_stable"] == r["closed_loop_stable"]
        assert len(m["crossings"]["phase"]) == len(r["crossings"]["phase"])
    batch = loopsmith.margins_batch(plants, comp, rate)
    for k in KEYS:
        assert batch[k].dtype == np.float64 and batch[k].shape == (len(plants),)
        for i, r in enumerate(ref):
            assert same(batch[k][i], r[k])
    assert batch["closed_loop_stable"].dtype == np.bool_
    # The same plants as two 2-D arrays of coefficients, one plant a row (numpy in).
    nums = np.array([p.num for p in plants])
    dens = np.array([p.den for p in plants])
    rows = loopsmith.margins_batch((nums, dens), comp, rate)
    for k in KEYS:
        assert np.array_equal(rows[k], batch[k], equal_nan=True), k


def test_plants_as_tuples_arrays_and_python_control_objects_are_one_plant():
    comp = loopsmith.read_compensator(EQ1)
    p = loopsmith.read_plant_set(PLANTS)[0]
    as_tuple = loopsmith.margins((list(p.num), list(p.den)), (comp.num, comp.den))
    as_arrays = loopsmith.margins((np.array(p.num), np.array(p.den)), comp)

    class TF:  # python-control's TransferFunction, as far as the module reads it
        def __init__(self, num, den, dt=0):
            self.num, self.den, self.dt = [[np.array(num)]], [[np.array(den)]], dt

    as_control = loopsmith.margins(TF(p.num, p.den), TF(comp.num, comp.den))
    ref = loopsmith.margins(p, comp)
    for m in (as_tuple, as_arrays, as_control):
        for k in KEYS:
            assert same(m[k], ref[k], 1e-9), k
    with pytest.raises(loopsmith.UsageError, match="discrete-time"):
        loopsmith.margins(TF(p.num, p.den, dt=0.01))


def test_a_plant_delay_is_in_the_margins():
    # K e^{-s tau} / s: PM = 90 deg - K tau, the closed form.
    K, tau = 2.0, 0.1
    m = loopsmith.margins(loopsmith.Plant([K], [1.0, 0.0], "delayed", tau))
    assert abs(m["phase_margin_deg"] - (90.0 - K * tau * 180.0 / math.pi)) < 1e-9
    assert abs(m["delay_margin_s"] - (math.pi / 2 - K * tau) / K) < 1e-9


def test_drive_peak_is_qft_drive_json():
    comp = loopsmith.read_compensator(EQ1)
    ref = tool_json("qft-drive", PLANTS, "-c", EQ1, "--sample-rate", "120")["plants"]
    for p, r in zip(loopsmith.read_plant_set(PLANTS), ref):
        d = loopsmith.drive_peak(p, comp, 120.0)
        assert same(d["peak_counts"], r["peak_counts"]) and same(d["w_peak_rad_s"], r["w_peak_rad_s"])
        assert d["pass"] == r["pass"]


def test_limit_cycles_are_df_limitcycle_json():
    comp = loopsmith.read_compensator(EQ1)
    p = loopsmith.read_plant_set(PLANTS)[0]
    ref = tool_json("df-limitcycle", PLANTS, "-c", EQ1, "--coulomb-deflection", "1mrad", "--ratios", "5")
    case = next(c for c in ref["cases"] if c["plant"] == p.name and c["ratio"] == 5)
    cycles = loopsmith.limit_cycles(p, comp, 0.001, 5.0)
    assert len(cycles) == len(case["limit_cycles"]) == 1
    for y, r in zip(cycles, case["limit_cycles"]):
        assert same(y["amplitude_rad"], r["amplitude_rad"]) and same(y["w_rad_s"], r["w_rad_s"])
        assert y["stable"] == r["stable"]


def test_discretize_is_the_gain_files_sections():
    g = tomllib.load(open(os.path.join(os.path.dirname(__file__), "..", "apps", "servo-run", "inputs", "eq1_gains.toml"), "rb"))
    d = loopsmith.discretize(loopsmith.read_compensator(EQ1), g["joint"][0]["sample_rate_hz"], "tustin")
    want = np.array(g["joint"][0]["discrete"]["sections"])
    assert d["sections"].shape == want.shape
    assert np.allclose(d["sections"], want, rtol=1e-12, atol=0)
    assert d["ki"] == g["joint"][0]["discrete"]["ki"]


def test_fit_plant_from_arrays_is_fit_plant_on_the_csv(tmp_path):
    log = os.path.join(DATA, "titan2", "logs", "posture1_stepped.csv")
    rows = [l for l in open(log) if not l.startswith("#")]
    names = rows[0].strip().split(",")
    cols = np.array([[float(x) for x in r.split(",")] for r in rows[1:]]).T
    t, u, y = (cols[names.index(c)] for c in ("t", "u", "y"))
    f = loopsmith.fit_plant(t, u, y)
    assert f["converged"]
    out = tmp_path / "p.toml"
    subprocess.run([os.path.join(BIN, "fit-plant"), log, "-o", str(out)], check=True)
    ref = tomllib.load(open(out, "rb"))["plant"][0]
    # The plant set holds 12 significant digits: equal to the last of them.
    assert np.allclose(f["num"], ref["num"], rtol=1e-11, atol=0)
    assert np.allclose(f["den"], ref["den"], rtol=1e-11, atol=0)


def test_write_and_read_a_gain_file_checked_as_it_runs(tmp_path):
    path = tmp_path / "gains.toml"
    r = loopsmith.write_gain_file(str(path), loopsmith.read_plant_set(PLANTS), loopsmith.read_compensator(EQ1), 120.0,
                                  joint="elbow", method="tustin", compute_delay_samples=1)
    assert r["pass"] and r["written"]
    j = loopsmith.read_gain_file(str(path))[0]
    assert j["name"] == "elbow" and j["compute_delay_samples"] == 1 and j["sample_rate_hz"] == 120.0
    # The tools read the module's file, and the delay it carries.
    ref = tool_json("nichols", PLANTS, "-c", str(path))["plants"][0]
    rec = tomllib.load(open(path, "rb"))["joint"][0]["design"]["plant"][0]
    assert same(ref["phase_margin_deg"], rec["phase_margin_deg"], 1e-9)


def test_errors_are_the_modules_exceptions_with_the_tools_messages():
    with pytest.raises(loopsmith.InputError, match="cannot open"):
        loopsmith.read_plant_set("/nonexistent/plants.toml")
    with pytest.raises(loopsmith.InputError, match="leading coefficient"):
        loopsmith.margins(([1.0], [0.0, 1.0]))
    with pytest.raises(loopsmith.UsageError):
        loopsmith.margins(([1.0], [1.0, 0.0]), None, -5.0)
    with pytest.raises(loopsmith.UsageError):
        loopsmith.margins("not a plant")
    assert issubclass(loopsmith.InputError, loopsmith.LoopsmithError)
    assert issubclass(loopsmith.NumericalError, loopsmith.LoopsmithError)
