#!/usr/bin/env bash
# The loop that is checked is the loop that runs, across two tools: design-comp records the
# figures of the sections it writes (each discretization: fit, matched, Tustin prewarped), and
# nichols and qft-drive given that gain file must find the same figures, to 1e-9, from the file's
# sections alone (a re-discretization of the continuous design by Tustin would be 0.03 dB and
# 0.2 deg off). With --compute-delay-samples 1 the file carries it, and the tools' figures are
# those of the same loop with z^-1: the gain crossover unchanged, the phase margin w_c T lower.
# usage: gain_file_record_test.sh BIN_DIR DATA_DIR PYTHON3
set -euo pipefail
bin=$1 data=$2 py=$3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
P="$data/titan2/elbow_plants.toml"
fail=0
for disc in fit matched "tustin --prewarp 15rad/s" "fit --compute-delay-samples 1"; do
  g="$dir/gains.toml"
  # shellcheck disable=SC2086
  "$bin/design-comp" "$P" --from "$data/titan2/eq1_compensator.toml" --sample-rate 120 --discretization $disc \
    -o "$g" --force -q > /dev/null || true
  "$bin/nichols" "$P" -c "$g" --json > "$dir/n.json"
  [[ $disc == fit ]] && cp "$dir/n.json" "$dir/n_fit.json"
  "$bin/qft-drive" "$P" -c "$g" --json > "$dir/d.json" || true
  "$py" - "$g" "$dir/n.json" "$dir/d.json" "$disc" "$dir/n_fit.json" <<'PY' || fail=1
import json, math, sys, tomllib
g = tomllib.load(open(sys.argv[1], "rb"))["joint"][0]
n = json.load(open(sys.argv[2]))
d = json.load(open(sys.argv[3]))
bad = []
delayed = "--compute-delay-samples 1" in sys.argv[4]
if g["runtime"]["compute_delay_samples"] != (1 if delayed else 0):
    bad.append("compute_delay_samples %s in the gain file" % g["runtime"]["compute_delay_samples"])
if delayed:
    # The same sections with z^-1 in the loop: |L| unchanged, so the same gain crossover, and the
    # phase margin lower by exactly w_c T (in degrees) than the undelayed loop's.
    T = 1.0 / g["sample_rate_hz"]
    for m in n["plants"]:
        m0 = next(p for p in json.load(open(sys.argv[5]))["plants"] if p["name"] == m["name"])
        want = m0["phase_margin_deg"] - m0["w_gain_crossover_rad_s"] * T * 180.0 / math.pi
        if abs(m["w_gain_crossover_rad_s"] - m0["w_gain_crossover_rad_s"]) > 1e-9 * m0["w_gain_crossover_rad_s"] \
                or abs(m["phase_margin_deg"] - want) > 1e-7:
            bad.append("%s: PM %.12g at %.12g rad/s with z^-1, expected %.12g at %.12g"
                       % (m["name"], m["phase_margin_deg"], m["w_gain_crossover_rad_s"], want, m0["w_gain_crossover_rad_s"]))
assert n["sample_rate_hz"] == g["sample_rate_hz"], (n["sample_rate_hz"], g["sample_rate_hz"])
for rec in g["design"]["plant"]:
    m = next(p for p in n["plants"] if p["name"] == rec["name"])
    dp = next(p for p in d["plants"] if p["name"] == rec["name"])
    for key, got in (("gain_margin_db", m["gain_margin_db"]), ("phase_margin_deg", m["phase_margin_deg"]),
                     ("ms_db", m["ms_db"]), ("w_gain_crossover_rad_s", m["w_gain_crossover_rad_s"]),
                     ("drive_peak_counts", dp["peak_counts"])):
        if abs(got - rec[key]) > 1e-9 * max(1.0, abs(rec[key])):
            bad.append("%s %s: checked %.12g, recorded %.12g" % (rec["name"], key, got, rec[key]))
for b in bad:
    print("%s: %s" % (sys.argv[4], b))
print("%s: %d plants, the checked figures are the recorded ones" % (sys.argv[4], len(g["design"]["plant"])) if not bad else "")
sys.exit(1 if bad else 0)
PY
done

# servo-run runs the delay the file carries: the same gain file with and without
# compute_delay_samples = 1 (the last one written above), the same simulated joint. With the delay
# the first period writes 0 and the second the first period's command of the undelayed run (the
# periods before the joint has moved compute the same command), and the position lags from then on.
g="$dir/gains.toml"
grep -q '^compute_delay_samples = 1$' "$g" || { echo "the gain file does not carry compute_delay_samples = 1"; exit 1; }
sed 's/^compute_delay_samples = 1$/compute_delay_samples = 0/' "$g" > "$dir/gains0.toml"
for f in gains gains0; do
  "$bin/servo-run" "$dir/$f.toml" --io sim --plant "$P" --no-friction --exact-io --as-fast-as-possible \
    --trajectory step:1deg --duration 2s --log "$dir/$f.csv" -q
done
"$py" - "$dir/gains.csv" "$dir/gains0.csv" <<'PY' || fail=1
import csv, sys
def col(path, name):
    rows = [r for r in csv.reader(l for l in open(path) if not l.startswith("#"))]
    i = rows[0].index(name)
    return [float(r[i]) for r in rows[1:]]
u1, u0 = col(sys.argv[1], "u"), col(sys.argv[2], "u")
y1, y0 = col(sys.argv[1], "y"), col(sys.argv[2], "y")
ok = u1[0] == 0.0 and u0[0] != 0.0 and u1[1] == u0[0] and y1[1] == 0.0 and y0[1] != 0.0
print("servo-run: compute_delay_samples = 1 %s (u %g, %g against %g; y[1] %g against %g)"
      % ("runs" if ok else "NOT RUN", u1[0], u1[1], u0[0], y1[1], y0[1]))
sys.exit(0 if ok else 1)
PY
exit $fail
