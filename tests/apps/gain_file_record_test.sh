#!/usr/bin/env bash
# The loop that is checked is the loop that runs, across two tools: design-comp records the
# figures of the sections it writes (each discretization: fit, matched, Tustin prewarped), and
# nichols and qft-drive given that gain file must find the same figures, to 1e-9, from the file's
# sections alone (a re-discretization of the continuous design by Tustin would be 0.03 dB and
# 0.2 deg off).
# usage: gain_file_record_test.sh BIN_DIR DATA_DIR PYTHON3
set -euo pipefail
bin=$1 data=$2 py=$3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
P="$data/titan2/elbow_plants.toml"
fail=0
for disc in fit matched "tustin --prewarp 15rad/s"; do
  g="$dir/gains.toml"
  # shellcheck disable=SC2086
  "$bin/design-comp" "$P" --from "$data/titan2/eq1_compensator.toml" --sample-rate 120 --discretization $disc \
    -o "$g" --force -q > /dev/null || true
  "$bin/nichols" "$P" -c "$g" --json > "$dir/n.json"
  "$bin/qft-drive" "$P" -c "$g" --json > "$dir/d.json" || true
  "$py" - "$g" "$dir/n.json" "$dir/d.json" "$disc" <<'PY' || fail=1
import json, sys, tomllib
g = tomllib.load(open(sys.argv[1], "rb"))["joint"][0]
n = json.load(open(sys.argv[2]))
d = json.load(open(sys.argv[3]))
bad = []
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
exit $fail
