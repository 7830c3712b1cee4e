#!/usr/bin/env bash
# design-comp --confidence: a design made on Table 1's plants known to 2 % a coefficient, as a
# user runs it: it passes its own probabilistic check, the gain file it writes passes nichols and
# qft-drive --confidence with the same specs (the tools that will judge it), while the plain
# design fails nichols' probabilistic check; the report and JSON carry the intervals; the QFT
# templates of qft-drive --confidence hold each region; the seed flag without --confidence is usage.
set -uo pipefail
bin=$1 data=$2
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

# Table 1 with [plant.stddev]: 2 % on the gain and the two leading denominator coefficients.
$py - "$data/titan2/elbow_plants.toml" > "$work/plants.toml" <<'PY'
import sys, tomllib
for p in tomllib.load(open(sys.argv[1], 'rb'))['plant']:
    num, den = p['num'], p['den']
    sd = lambda v, on: [0.02 * abs(x) if k in on else 0.0 for k, x in enumerate(v)]
    print(f'[[plant]]\nname = "{p["name"]}"\nnum = {num}\nden = {den}\n')
    print(f'[plant.stddev]\nnum = {sd(num, {0})}\nden = {sd(den, {0, 1})}\n')
PY
flags=(--sample-rate 120 --evaluations 2000 -q)
"$bin/design-comp" "$work/plants.toml" "${flags[@]}" --confidence 0.95 --samples 2000 --json -o "$work/gains.toml" > "$work/d.json"
status=$?
check '[[ $status == 0 ]] && [[ -s "$work/gains.toml" ]]' "design-comp --confidence 0.95 passes and writes the gain file (exit $status)"
check "$py - \"$work/d.json\" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
c = d['confidence']
assert d['pass'] and c['confidence'] == 0.95 and c['region_plants'] == 24 and c['failures'] == [], c
for p in c['plants']:
    assert p['gain_margin_db']['monte_carlo'][0] >= 20 and p['phase_margin_deg']['monte_carlo'][0] >= 60, p
    assert p['drive_peak_counts']['monte_carlo'][1] <= 1000, p
assert sum('region, axis' in p['name'] for p in d['design']['plants']) == 24
PY" "the JSON holds the intervals, the 24 region plants, no failure"
# The gain file as nichols and qft-drive judge it, with the same confidence.
"$bin/nichols" "$work/plants.toml" -c "$work/gains.toml" --confidence 0.95 --samples 2000 --require-gm 20 --require-pm 60 > "$work/n.txt" 2> "$work/n.err"
status=$?
check '[[ $status == 0 ]]' "nichols --confidence passes the gain file (exit $status: $(cat "$work/n.err"))"
"$bin/qft-drive" "$work/plants.toml" -c "$work/gains.toml" --confidence 0.95 --samples 2000 > /dev/null 2> "$work/q.err"
status=$?
check '[[ $status == 0 ]]' "qft-drive --confidence passes the gain file's drive (exit $status: $(cat "$work/q.err"))"
# The plain design: nichols' probabilistic check fails it, with the probability.
"$bin/design-comp" "$work/plants.toml" "${flags[@]}" -o "$work/plain.toml" > /dev/null
"$bin/nichols" "$work/plants.toml" -c "$work/plain.toml" --confidence 0.95 --samples 2000 --require-gm 20 --require-pm 60 > /dev/null 2> "$work/plain.err"
status=$?
check '[[ $status == 1 ]] && grep -q "95 % lower bound .* (P(.*) = 0\.[0-9]*)" "$work/plain.err"' \
  "the plain design fails nichols --confidence (exit $status: $(head -1 "$work/plain.err"))"
# The table.
"$bin/design-comp" "$work/plants.toml" "${flags[@]}" --confidence 0.95 --samples 2000 > "$work/d.txt"
check 'grep -q "designed on the plants and 24 plant(s) of their 95 % regions" "$work/d.txt" && grep -q "meets specs with 95 % confidence: yes" "$work/d.txt"' \
  "the table says what the design was made on and that it meets the specs with that confidence"
# QFT templates from the regions.
"$bin/qft-drive" "$work/plants.toml" -c "$data/titan2/eq1_compensator.toml" --delta 6 --confidence 0.9 --samples 1000 --json > "$work/qft.json"
check "$py - \"$work/qft.json\" <<'PY'
import json, sys
q = json.load(open(sys.argv[1]))['qft']
c = q['cloud']
assert c['confidence'] == 0.9 and c['region_plants'] == 4 * 900 and len(c['hull_plants']) == 6 and min(c['hull_plants']) >= 12, c
PY" "qft-drive --confidence: each plant's 90 % region (900 of 1000 draws) checked, its hull in the templates"
# Usage.
"$bin/design-comp" "$work/plants.toml" --confidence-seed 3 > /dev/null 2> "$work/u.err"
status=$?
check '[[ $status == 2 ]] && grep -q "are for --confidence" "$work/u.err"' "--confidence-seed without --confidence: exit 2 ($(cat "$work/u.err"))"
exit $fail
