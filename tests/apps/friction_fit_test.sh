#!/usr/bin/env bash
# fit-plant --friction on logs made by sweep sim with known friction through the compliance: the
# plant set carries [plant.friction] (the four keys, read back by df-limitcycle, whose cycle is
# then the one its flags give for the same d and r), the JSON the same keys, the table the
# friction beside the reference's; none for a log without friction; two levels of one joint
# fitted --together; --bootstrap's deviations (the JSON says where they came from, stderr the
# summary); and the inputs it refuses: a frequency response, --deadzone,
# --frequency-domain, --together without --friction, a --bootstrap it cannot take.
set -uo pipefail
bin=$1 data=$2
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
plants="$data/titan2/elbow_plants.toml"
comp="$data/titan2/eq1_compensator.toml"

# Plant 2 of Table 1 with d = 2 mrad, r = 2.5, swept for 60 mrad at the joint.
"$bin/sweep" plan --target-amplitude 60mrad --plant "$plants" -o "$work/plan.csv"
"$bin/sweep" sim "$work/plan.csv" --plant "$plants" --plant-name "plant 2" --bias 12 --noise 0.2mrad --seed 21 \
  --coulomb-deflection 2mrad --stiction-ratio 2.5 -o "$work/sticky.csv"
"$bin/fit-plant" --friction "$work/sticky.csv" --name "plant 2" -o "$work/fit.toml" 2> "$work/fit.err"
status=$?
check '[[ $status == 0 ]]' "fit-plant --friction exits 0 ($(cat "$work/fit.err"))"
check "$py - \"$work/fit.toml\" <<'PY'
import sys, tomllib
p = tomllib.load(open(sys.argv[1], 'rb'))['plant'][0]
f = p['friction']
assert set(f) == {'coulomb_deflection_rad', 'stiction_ratio', 'coulomb_deflection_rad_stddev', 'stiction_ratio_stddev'}, f
assert abs(f['coulomb_deflection_rad'] / 2e-3 - 1) < 0.1, f
assert abs(f['stiction_ratio'] / 2.5 - 1) < 0.1, f
assert f['coulomb_deflection_rad_stddev'] > 0 and f['stiction_ratio_stddev'] > 0, f
# Plant 2 of Table 1: K 0.0006001, wn 1/sqrt(0.0007029) = 37.72 rad/s.
assert abs(p['velocity_gain'] / 0.0006001 - 1) < 0.01, p['velocity_gain']
assert abs(p['wn_rad_s'] / 37.72 - 1) < 0.01, p['wn_rad_s']
PY" "d, r within 10 % and K, wn within 1 % in [plant.friction]"
check 'grep -q "fits stick-slip friction to it" "$work/fit.err"' "the distortion warning says the friction is fitted"
# df-limitcycle reads the fitted friction: its cycles are those of the flags with the same d and r.
read -r d r < <($py -c "import tomllib; f = tomllib.load(open('$work/fit.toml', 'rb'))['plant'][0]['friction']; print(repr(f['coulomb_deflection_rad']), repr(f['stiction_ratio']))")
"$bin/df-limitcycle" "$work/fit.toml" -c "$comp" --json > "$work/set.json"
"$bin/df-limitcycle" "$work/fit.toml" -c "$comp" --coulomb-deflection "${d}rad" --ratios "$r" --json > "$work/flags.json" 2> /dev/null
check "$py -c \"import json; a = json.load(open('$work/set.json'))['cases']; b = json.load(open('$work/flags.json'))['cases']; assert len(a) == 1 and a[0]['limit_cycles'] == b[0]['limit_cycles'], (a, b)\"" \
  "df-limitcycle analyses the plant with the fitted friction"
# JSON: plants[i].friction with the same keys (and where the deviations came from); the table shows d and r beside the reference's.
"$bin/fit-plant" --friction "$work/sticky.csv" --json > "$work/fit.json" 2> /dev/null
check "$py -c \"import json, tomllib; j = json.load(open('$work/fit.json'))['plants'][0]['friction']; t = tomllib.load(open('$work/fit.toml', 'rb'))['plant'][0]['friction']; assert set(j) == set(t) | {'bootstrap'} and abs(j['coulomb_deflection_rad'] / t['coulomb_deflection_rad'] - 1) < 1e-9, (j, t)\"" \
  "the JSON's friction is the plant set's"
"$bin/fit-plant" "$work/sticky.csv" --json > "$work/linear.json" 2> /dev/null
check "$py -c \"import json; assert json.load(open('$work/linear.json'))['plants'][0]['friction'] is None\"" "a linear fit's friction is null"
printf '[[plant]]\nname = "plant 2"\nnum = [0.0006001]\nden = [0.0007029, 0.007587, 1.0, 0.0]\n[plant.friction]\ncoulomb_deflection_rad = 0.002\nstiction_ratio = 2.5\n' > "$work/truth.toml"
"$bin/fit-plant" --friction "$work/sticky.csv" --table --reference "$work/truth.toml" > "$work/table.txt" 2> /dev/null
check 'grep -Eq "^  friction +d = .* mrad, r = " "$work/table.txt" && grep -Eq "^  plant 2 +d = 2 mrad, r = 2.5: diff" "$work/table.txt"' \
  "the table shows the friction beside the reference's"

# A log without friction: none is claimed (a warning says why), the linear fit stands, exit 0.
"$bin/fit-plant" --friction "$data/titan2/logs/posture1_stepped.csv" -o "$work/none_fit.toml" 2> "$work/none.err"
status=$?
check '[[ $status == 0 ]] && ! grep -q "plant.friction" "$work/none_fit.toml" && grep -q "the log shows no friction" "$work/none.err"' \
  "a frictionless log: no [plant.friction] ($(cat "$work/none.err"))"

# A joint too sticky for its sweep (d 15 mrad, r 2.5 on plant 1, at most 1000 counts): it stops
# moving below its resonance (36.5 rad/s), whose fit the data do not determine: said.
"$bin/sweep" plan --target-amplitude 400mrad --plant "$plants" --steps 23 -o "$work/plan_hard.csv"
"$bin/sweep" sim "$work/plan_hard.csv" --plant "$plants" --plant-name "plant 1" --bias 12 --noise 0.2mrad --seed 5 \
  --coulomb-deflection 15mrad --stiction-ratio 2.5 -o "$work/stuck.csv"
"$bin/fit-plant" --friction "$work/stuck.csv" -o "$work/stuck.toml" 2> "$work/stuck.err"
check 'grep -q "the fitted resonance (wn .* rad/s) lies above every frequency the joint moved at" "$work/stuck.err"' \
  "a resonance beyond the data is said"
"$bin/fit-plant" "$data/titan2/logs/posture1_stepped.csv" -o "$work/fine.toml" 2> "$work/fine.err"
check '! grep -q "fitted resonance" "$work/fine.err"' "not for a sweep that covers it"

# Two levels of one joint (sweeps at 30 and 90 mrad), fitted together: one plant, one friction.
for level in 30 90; do
  "$bin/sweep" plan --target-amplitude ${level}mrad --plant "$plants" -o "$work/plan$level.csv"
  "$bin/sweep" sim "$work/plan$level.csv" --plant "$plants" --plant-name "plant 2" --bias 12 --noise 0.2mrad \
    --seed $level --coulomb-deflection 2mrad --stiction-ratio 2.5 -o "$work/level$level.csv"
done
"$bin/fit-plant" --friction --together "$work/level30.csv" "$work/level90.csv" --name joint -o "$work/together.toml" 2> /dev/null
status=$?
check "[[ $status == 0 ]] && $py -c \"import tomllib; p = tomllib.load(open('$work/together.toml', 'rb'))['plant']; assert len(p) == 1 and p[0]['name'] == 'joint', p; f = p[0]['friction']; assert abs(f['coulomb_deflection_rad'] / 2e-3 - 1) < 0.1 and abs(f['stiction_ratio'] / 2.5 - 1) < 0.1, f; assert 'level30.csv, ' in p[0]['fit']['source'], p[0]['fit']\"" \
  "--together: one plant, d and r within 10 %, from both logs"

# --bootstrap 8: the deviations from refits of logs simulated from the fit, the estimates the
# plain fit's; said in the JSON and on stderr (the plant set's comment: tests/io; that the
# deviations are the estimates' scatter: tests/ident).
"$bin/fit-plant" --friction --bootstrap 8 --bootstrap-seed 5 "$work/sticky.csv" --json > "$work/boot.json" 2> "$work/boot.err"
status=$?
check '[[ $status == 0 ]] && grep -q "standard deviations from 8 refits of logs simulated from the fit (noise .* mrad, counts of 1.534 mrad)" "$work/boot.err"' \
  "--bootstrap: exit 0, the summary on stderr ($(cat "$work/boot.err"))"
check "$py - \"$work/boot.json\" \"$work/fit.json\" <<'PY'
import json, sys
b, f = (json.load(open(p))['plants'][0] for p in sys.argv[1:])
bb = b['friction']['bootstrap']
assert bb['replicates'] == 8 and bb['seed'] == 5, bb
assert set(bb) == {'replicates', 'noise_rad', 'count_rad', 'seed', 'offsets', 'curvature_stddev'}, bb
assert f['friction']['bootstrap'] is None, f
assert b['friction']['coulomb_deflection_rad'] == f['friction']['coulomb_deflection_rad'], (b, f)
assert b['velocity_gain'] == f['velocity_gain'], (b, f)
assert b['friction']['coulomb_deflection_rad_stddev'] != f['friction']['coulomb_deflection_rad_stddev'], (b, f)
assert bb['curvature_stddev']['coulomb_deflection_rad'] == f['friction']['coulomb_deflection_rad_stddev'], (bb, f)
PY" "--bootstrap: friction.bootstrap in the JSON (null without), the same estimates, other deviations"
refused "$bin/fit-plant" "must be 8 to 1000 refits" --friction --bootstrap 4 "$work/sticky.csv"
refused "$bin/fit-plant" "with --friction" --bootstrap 12 "$work/sticky.csv"
refused "$bin/fit-plant" "with --bootstrap" --friction --bootstrap-seed 3 "$work/sticky.csv"

# Refused, exit 2, nothing written.
"$bin/sweep" analyze "$work/sticky.csv" -o "$work/frf.csv"
refused "$bin/fit-plant" "needs a log, not a frequency response" --friction "$work/frf.csv"
refused "$bin/fit-plant" "fit one nonlinearity at a time" --friction --deadzone "$work/sticky.csv"
refused "$bin/fit-plant" "not with --frequency-domain" --friction --frequency-domain "$work/sticky.csv"
refused "$bin/fit-plant" "--together goes with --friction" --together "$work/level30.csv" "$work/level90.csv"
refused "$bin/fit-plant" "fits logs, not frequency responses" --friction --together "$work/sticky.csv" "$work/frf.csv"
exit $fail
