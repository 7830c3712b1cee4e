#!/usr/bin/env bash
# Operating conditions as a plant set's named groups ([plant.conditions]): nichols and qft-drive
# give each group's worst case, which must be the worst over exactly the plants of that value
# (recomputed here from the per-plant figures); a condition that is not a name is refused at its line.
set -uo pipefail
bin=$1 data=$2 plants=$3
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
comp="$data/titan2/eq1_compensator.toml"

"$bin/nichols" "$plants" -c "$comp" --json > "$work/n.json"
"$bin/qft-drive" "$plants" -c "$comp" --json > "$work/d.json"
check "$py - \"$plants\" \"$work/n.json\" \"$work/d.json\" <<'PY'
import json, sys, tomllib
conds = {p['name']: p.get('conditions', {}) for p in tomllib.load(open(sys.argv[1], 'rb'))['plant']}
n = json.load(open(sys.argv[2])); d = json.load(open(sys.argv[3]))
fig = {p['name']: p for p in n['plants']}; peak = {p['name']: p['peak_counts'] for p in d['plants']}
want = sorted({(c, v) for cs in conds.values() for c, v in cs.items()})
assert sorted((g['condition'], g['value']) for g in n['conditions']) == want, n['conditions']
for g in n['conditions']:
    members = sorted(p for p, cs in conds.items() if cs.get(g['condition']) == g['value'])
    assert sorted(g['plants']) == members, (g, members)
    assert g['gain_margin_db']['worst'] == min(fig[p]['gain_margin_db'] for p in members)
    assert g['phase_margin_deg']['worst'] == min(fig[p]['phase_margin_deg'] for p in members)
    assert g['ms_db']['worst'] == max(fig[p]['ms_db'] for p in members)
    assert fig[g['gain_margin_db']['plant']]['gain_margin_db'] == g['gain_margin_db']['worst']
for g in d['conditions']:
    members = [p for p, cs in conds.items() if cs.get(g['condition']) == g['value']]
    assert g['peak_counts']['worst'] == max(peak[p] for p in members)
PY" "each group's worst case is the worst of its plants"
"$bin/nichols" "$plants" -c "$comp" > "$work/n.txt"
check 'grep -q "temperature = warm .* 24.233  stowed warm" "$work/n.txt"' "the table shows the warm plants' worst gain margin"
# Plants without conditions: no such section.
"$bin/nichols" "$data/titan2/elbow_plants.toml" -c "$comp" --json > "$work/plain.json"
check '! grep -q "\"conditions\"" "$work/plain.json"' "no conditions, no section"
# A condition that is not a name.
sed 's/posture = "reach"/posture = 2/' "$plants" > "$work/bad.toml"
"$bin/nichols" "$work/bad.toml" -c "$comp" > /dev/null 2> "$work/bad.err"
status=$?
check '[[ $status == 2 ]] && grep -q "bad.toml:[0-9]*: .*\`posture\` must be a name in quotes" "$work/bad.err"' \
  "a number as a condition: exit 2 at its line ($(cat "$work/bad.err"))"
exit $fail
