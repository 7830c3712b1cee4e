#!/usr/bin/env bash
# fit-plant --hydraulic on a log of sweep sim --rig hydraulic (plant 2 of Table 1 built as a
# hydraulic joint, torque friction at 2 % of its capacity, the square-root valve): the plant it
# writes is the joint's linearization within 3 % (the linearization the log's "# rig:" line
# states), where the linear fit of the same log is far off; the JSON carries the joint; the
# inputs it refuses: a frequency response, --friction, --deadzone, another structure.
set -uo pipefail
bin=$1 data=$2
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
plants="$data/titan2/elbow_plants.toml"

"$bin/sweep" plan --target-amplitude 20mrad --plant "$plants" -o "$work/plan.csv"
"$bin/sweep" sim "$work/plan.csv" --plant "$plants" --plant-name "plant 2" --rig hydraulic --coulomb-fraction 0.02 \
  --stiction-fraction 0.03 --bias 6 --noise 0.2mrad --seed 5 -o "$work/joint.csv"
"$bin/fit-plant" --hydraulic "$work/joint.csv" --json -o "$work/fit.json" 2> "$work/fit.err"
status=$?
check '[[ $status == 0 ]]' "fit-plant --hydraulic exits 0 ($(cat "$work/fit.err"))"
"$bin/fit-plant" "$work/joint.csv" --json -o "$work/linear.json" 2> /dev/null
check "$py - \"$work/joint.csv\" \"$work/fit.json\" \"$work/linear.json\" <<'PY'
import sys, json, re, math
rig = [l for l in open(sys.argv[1]) if l.startswith('# rig:')][0]
K, a, b = map(float, re.search(r'motion ([0-9.e+-]+) / \(([0-9.e+-]+) s\^3 \+ ([0-9.e+-]+) s\^2', rig).groups())
wn, zeta = 1 / math.sqrt(a), b / (2 * math.sqrt(a))
p = json.load(open(sys.argv[2]))['plants'][0]
for got, want, what in ((p['velocity_gain'], K, 'K'), (p['wn_rad_s'], wn, 'wn'), (p['zeta'], zeta, 'zeta')):
    assert abs(got / want - 1) < 0.03, (what, got, want)
h = p['hydraulic']
assert set(h) == {'leakage_share', 'supply_acceleration', 'coulomb_acceleration', 'stiction_acceleration',
                  'leakage_share_stddev', 'supply_acceleration_stddev', 'coulomb_acceleration_stddev',
                  'stiction_acceleration_stddev'}, h
assert h['coulomb_acceleration'] > 0 and h['stiction_acceleration'] >= h['coulomb_acceleration'], h
assert p['friction'] is None, p['friction']
# The Coulomb friction is 2 % of the capacity: as a share of the fitted supply acceleration.
assert abs(h['coulomb_acceleration'] / h['supply_acceleration'] / 0.02 - 1) < 0.1, h
# The linear fit of the same log: zeta far above the linearization's (the valve's damping, the friction).
l = json.load(open(sys.argv[3]))['plants'][0]
assert l['zeta'] / zeta - 1 > 0.2, (l['zeta'], zeta)
assert l['hydraulic'] is None
PY" "the linearization within 3 %, the joint in JSON, the linear fit far off"
"$bin/fit-plant" --hydraulic "$work/joint.csv" -o "$work/fit.toml" 2> /dev/null
check "grep -q '^# The hydraulic joint this plant linearizes' \"$work/fit.toml\" && ! grep -q 'plant.friction' \"$work/fit.toml\"" \
  "the plant set: the linearization, the joint in a comment, no [plant.friction]"
"$bin/fit-plant" --hydraulic "$work/joint.csv" --table > "$work/fit.txt" 2> /dev/null
check "grep -q '^  hydraulic .*leakage' \"$work/fit.txt\" && grep -q '% of the capacity' \"$work/fit.txt\"" "the table shows the joint"

# Refused, exit 2, nothing written.
"$bin/sweep" analyze "$work/joint.csv" -o "$work/frf.csv"
refused "$bin/fit-plant" "needs a log, not a frequency response" --hydraulic "$work/frf.csv"
refused "$bin/fit-plant" "carries its own friction and valve" --hydraulic --friction "$work/joint.csv"
refused "$bin/fit-plant" "carries its own friction and valve" --hydraulic --deadzone "$work/joint.csv"
refused "$bin/fit-plant" "not with --frequency-domain" --hydraulic --frequency-domain "$work/joint.csv"
refused "$bin/fit-plant" "not with another structure" --hydraulic --zeros 1 "$work/joint.csv"
exit $fail
