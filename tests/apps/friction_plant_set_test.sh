#!/usr/bin/env bash
# df-limitcycle reads each plant's friction from the plant set ([plant.friction]) when it is there:
# that plant's cycle is the one the flags give for the same d and r on it alone; the other plants
# get the flags' family; friction flags override the plant set for every plant, and say so; a
# friction that is not one is refused at its line. The simulated loop reads the joint through a
# resolver (--resolver-bits) and says when its cycle is under one count; so does the exact orbit,
# and with noise (--noise) whether the noisy loop keeps that orbit.
set -uo pipefail
bin=$1 data=$2 plants=$3
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
comp="$data/titan2/eq1_compensator.toml"

"$bin/df-limitcycle" "$plants" -c "$comp" --json > "$work/set.json"
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$comp" --coulomb-deflection 2mrad --ratios 3 --json > "$work/flags.json"
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$comp" --json > "$work/default.json"
check "$py - \"$work/set.json\" \"$work/flags.json\" \"$work/default.json\" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))['cases']; f = json.load(open(sys.argv[2]))['cases']; d = json.load(open(sys.argv[3]))['cases']
p1 = [c for c in s if c['plant'] == 'plant 1']; p2 = [c for c in s if c['plant'] == 'plant 2']
assert len(p1) == 1 and p1[0]['nonlinearity'] == 'stick-slip:0.002,3', p1
ref = [c for c in f if c['plant'] == 'plant 1'][0]
assert p1[0]['limit_cycles'] == ref['limit_cycles'], (p1[0], ref)
assert [c['nonlinearity'] for c in p2] == [c['nonlinearity'] for c in d if c['plant'] == 'plant 2']
assert [c['limit_cycles'] for c in p2] == [c['limit_cycles'] for c in d if c['plant'] == 'plant 2']
PY" "plant 1's friction from the set, plant 2 the default family"
"$bin/df-limitcycle" "$plants" -c "$comp" --ratios 2 --json > "$work/over.json" 2> "$work/over.err"
check "$py -c \"import json,sys; c=[x for x in json.load(open('$work/over.json'))['cases'] if x['plant']=='plant 1']; sys.exit(0 if [x['nonlinearity'] for x in c]==['stick-slip:0.001,2'] else 1)\"" \
  "--ratios overrides the set's friction"
check 'grep -q "override the plant set.s \[plant.friction\] of plant 1" "$work/over.err"' "the override is said"
sed 's/stiction_ratio = 3.0/stiction_ratio = 0.5/' "$plants" > "$work/bad.toml"
"$bin/df-limitcycle" "$work/bad.toml" -c "$comp" > /dev/null 2> "$work/bad.err"
status=$?
check '[[ $status == 2 ]] && grep -q "bad.toml:[0-9]*: .*stiction_ratio 0.5 must be at least 1" "$work/bad.err"' "a ratio below 1: exit 2 at its line"
sed 's/stiction_ratio_stddev/stiction_stddev/' "$plants" > "$work/key.toml"
"$bin/df-limitcycle" "$work/key.toml" -c "$comp" > /dev/null 2> "$work/key.err"
status=$?
check '[[ $status == 2 ]] && grep -q "stiction_stddev" "$work/key.err"' "an unknown friction key: exit 2"
# A 12-bit resolver in the simulated loop: a 10 mrad friction cycles over several counts, the
# 1 mrad family under it (the quantizer dominates); without --simulate the flags are usage.
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$comp" --sample-rate 120 --simulate --coulomb-deflection 1mrad \
  --ratios 3 --resolver-bits 12 --noise 0.05mrad > "$work/q.txt"
check 'grep -q "simulated: the cycle (.*) is under one resolver count (1.534 mrad): the quantizer dominates it" "$work/q.txt"' \
  "the quantizer's note under the table"
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$comp" --sample-rate 120 --simulate --coulomb-deflection 10mrad \
  --ratios 3 --resolver-bits 12 > "$work/big.txt"
check '! grep -q "quantizer dominates" "$work/big.txt"' "no note where the cycle spans counts"
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$comp" --sample-rate 120 --resolver-bits 12 > /dev/null 2> "$work/r.err"
status=$?
check '[[ $status == 2 ]] && grep -q "with --simulate or --exact" "$work/r.err"' "--resolver-bits without --simulate or --exact: exit 2 ($(cat "$work/r.err"))"
# --exact through the resolver, the loop as the gain file runs it (its integral cleared at each
# sign change of the error): the orbit the loop settles into, held at a count's centre (every
# Table 1 loop here repeats exactly), at 5 deg (quasi-periodic: the band, no orbit); without the
# gain file's rules the free integral creeps and no loop closes; --hold without a resolver is
# refused.
gains="$(dirname "${BASH_SOURCE[0]}")/nichols/inputs/eq1_matched_gains.toml"
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$gains" --exact --coulomb-deflection 3mrad --ratios 4 \
  --resolver-bits 12 > "$work/qe.txt"
check '[[ $(grep -c "exact: read through the resolver (counts of 1.534 mrad), the orbit the loop settles into: its reading repeats exactly every" "$work/qe.txt") == 4 ]] && [[ $(grep -c " yes .* yes *$" "$work/qe.txt") == 4 ]]' \
  "--exact through the resolver: each plant's orbit, kept ($(cat "$work/qe.txt"))"
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$gains" --exact --coulomb-deflection 3mrad --ratios 4 \
  --resolver-bits 12 --hold 5deg > "$work/qh.txt"
check 'grep -q "plant 1, ratio 4: exact: read through the resolver the loop never repeats within 4 of its periods" "$work/qh.txt"' \
  "held at 5 deg the plant 1 loop never repeats: its band ($(grep "plant 1, ratio 4" "$work/qh.txt"))"
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$comp" --sample-rate 120 --exact --coulomb-deflection 3mrad \
  --ratios 4 --resolver-bits 12 > "$work/qf.txt"
check '[[ $(grep -c "no orbit\|never repeats" "$work/qf.txt") == 4 ]]' "the free integral's loops close no orbit ($(cat "$work/qf.txt"))"
refused "$bin/df-limitcycle" "--hold places the cycle among the resolver's counts" "$data/titan2/elbow_plants.toml" -c "$comp" \
  --sample-rate 120 --exact --hold 5deg
# --exact with the rig's noise: the orbit is the noiseless loop's, and the noisy loop started on
# it keeps it or leaves it. Under Eq. 1's gain file through the 12-bit resolver, a tenth of a
# milliradian of noise leaves each 2-count cycle (r 3) where it is and slows each one-count
# cycle (r 1.5) by a fifth (the analysis test checks both against a loop written out there).
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$gains" --exact --coulomb-deflection 3mrad --ratios 1.5,3 \
  --resolver-bits 12 --noise 0.1mrad > "$work/qn.txt"
check '[[ $(grep -c "^plant [1-4] *3 .* yes *$" "$work/qn.txt") == 4 ]] && [[ $(grep -c "^plant [1-4] *1.5 .* no *$" "$work/qn.txt") == 4 ]] && head -n 1 "$work/qn.txt" | grep -q "noisy_keeps"' \
  "--exact --noise: the 2-count orbits kept, the one-count orbits left ($(cat "$work/qn.txt"))"
check '[[ $(grep -c "exact: with noise of 0.1 mrad (seed 1), the loop started on the orbit leaves it: .* not within 10 % of the orbit" "$work/qn.txt") == 4 ]]' \
  "each one-count orbit's note says how far the noisy loop is from it"
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$gains" --exact --coulomb-deflection 3mrad --ratios 3 \
  --resolver-bits 12 --noise 0.1mrad --json > "$work/qn.json"
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$gains" --exact --coulomb-deflection 3mrad --ratios 3 \
  --resolver-bits 12 --json > "$work/q0.json"
check "$py - \"$work/qn.json\" \"$work/q0.json\" <<'PY'
import json, sys
noisy, quiet = (json.load(open(f)) for f in sys.argv[1:])
for case in noisy['cases']:
    u = case['limit_cycles'][0]['exact']['under_noise']
    assert u['noise_rad'] == 1e-4 and u['seed'] == 1 and u['keeps'] is True, u
    assert set(u) == {'noise_rad', 'seed', 'keeps', 'amplitude_rad', 'joint_amplitude_rad', 'w_rad_s', 'band_rad', 'note'}, u
for case in quiet['cases']:
    assert case['limit_cycles'][0]['exact']['under_noise'] is None
PY" "JSON: exact.under_noise with the noise, null without"
# Held at 5 deg no orbit closes (a quasi-periodic band): nothing to start the noisy loop on, null.
"$bin/df-limitcycle" "$data/titan2/elbow_plants.toml" -c "$gains" --exact --coulomb-deflection 3mrad --ratios 4 \
  --resolver-bits 12 --hold 5deg --noise 0.1mrad --json > "$work/qhn.json"
check "$py -c \"import json; e = [c['limit_cycles'][0]['exact'] for c in json.load(open('$work/qhn.json'))['cases']]; assert any(not x['found'] for x in e) and all(x['under_noise'] is None for x in e if not x['found']), e\"" \
  "JSON: no orbit, under_noise null"
refused "$bin/df-limitcycle" "--noise is the rig's measurement in the simulated loop and about the exact orbit" \
  "$data/titan2/elbow_plants.toml" -c "$gains" --coulomb-deflection 3mrad --noise 0.1mrad
exit $fail
