#!/usr/bin/env bash
# The check users need ([HDTS] predicted the friction cycle; this checks the prediction against
# the rig): the friction fitted from a sweep log of a joint (sweep sim, fit-plant --friction),
# the cycle df-limitcycle --against predicts for the loop as it runs (the elbow's gain file from
# Eq. 1, 120 Hz, the rig's 12-bit resolver), against a log of the same rig hunting under that
# gain file (servo-run --io sim after a 5 deg step): within 10 % in amplitude and frequency on
# four joints and frictions, one of them hunting under two counts (where the loop's cycle
# depends on where it sits among the counts: the prediction holds the log's reference). It can
# fail: a plant set with twice the friction misses the log (exit 1), a log whose cycle is under
# one count says the quantizer dominates (exit 1), so does one under two counts that does not
# say where it was held (no column r), a reference moving in the measured half is refused, and
# a loop that reads the joint otherwise than the log does (or a log in no counts by a loop through a
# resolver) is refused (exit 2). --hunt reads the
# friction back from two of the logs through the resolver. servo-run's simulated joint runs a
# plant's fitted friction.
set -uo pipefail
bin=$1 data=$2
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
plants="$data/titan2/elbow_plants.toml"
"$bin/design-comp" "$plants" --from "$data/titan2/eq1_compensator.toml" --sample-rate 120 --joint elbow \
  -o "$work/gains.toml" > /dev/null 2>&1
"$bin/sweep" plan --target-amplitude 60mrad --plant "$plants" --steps 23 -o "$work/plan.csv"
hunt() {  # hunt PLANT D R LOG: the rig hunting at rest after a 5 deg step, 150 s
  "$bin/servo-run" "$work/gains.toml" --io sim --plant "$plants" --plant-name "$1" --trajectory step:5deg --duration 150s \
    --as-fast-as-possible --coulomb-deflection "$2" --stiction-ratio "$3" --log "$4" -q
}
for case in "plant 1|5mrad|3|3" "plant 2|3mrad|4|4" "plant 4|4mrad|3|5" "plant 4|3mrad|2.5|6"; do
  IFS='|' read -r plant d r seed <<<"$case"
  tag=${plant// /}_$d
  "$bin/sweep" sim "$work/plan.csv" --plant "$plants" --plant-name "$plant" --bias 12 --noise 0.2mrad --seed "$seed" \
    --coulomb-deflection "$d" --stiction-ratio "$r" -o "$work/sweep_$tag.csv"
  "$bin/fit-plant" --friction "$work/sweep_$tag.csv" --name "$plant" -o "$work/fit_$tag.toml" 2> /dev/null
  hunt "$plant" "$d" "$r" "$work/hunt_$tag.csv"
  "$bin/df-limitcycle" "$work/fit_$tag.toml" -c "$work/gains.toml" --against "$work/hunt_$tag.csv" --resolver-bits 12 \
    > "$work/check_$tag.txt" 2> "$work/check_$tag.err"
  status=$?
  check '[[ $status == 0 ]] && grep -q "^  passed: predicted .* within 10 %" "$work/check_$tag.txt"' \
    "$plant, d $d, r $r: $(tail -n 1 "$work/check_$tag.txt") $(cat "$work/check_$tag.err")"
done
# servo-run's simulated joint takes a plant's [plant.friction] where no friction flag is given:
# the same log as with the flags set to it; a flag overrides it.
"$bin/servo-run" "$work/gains.toml" --io sim --plant "$data/titan2/sticky_elbow.toml" --trajectory step:5deg --duration 30s \
  --as-fast-as-possible --log "$work/own.csv" -q
"$bin/servo-run" "$work/gains.toml" --io sim --plant "$data/titan2/sticky_elbow.toml" --trajectory step:5deg --duration 30s \
  --as-fast-as-possible --coulomb-deflection 3mrad --stiction-ratio 4 --log "$work/flags.csv" -q
"$bin/servo-run" "$work/gains.toml" --io sim --plant "$data/titan2/sticky_elbow.toml" --trajectory step:5deg --duration 30s \
  --as-fast-as-possible --coulomb-deflection 1mrad --log "$work/other.csv" -q
check 'cmp -s "$work/own.csv" "$work/flags.csv" && ! cmp -s "$work/own.csv" "$work/other.csv"' \
  "servo-run --io sim runs the plant set's friction unless a flag overrides it"
# Twice the fitted friction: the prediction misses the log, exit 1, and says by how much.
d1=$($py -c "import tomllib; print(2 * tomllib.load(open('$work/fit_plant1_5mrad.toml', 'rb'))['plant'][0]['friction']['coulomb_deflection_rad'])")
sed "s/^coulomb_deflection_rad = .*/coulomb_deflection_rad = $d1/" "$work/fit_plant1_5mrad.toml" > "$work/wrong.toml"
"$bin/df-limitcycle" "$work/wrong.toml" -c "$work/gains.toml" --against "$work/hunt_plant1_5mrad.csv" --resolver-bits 12 \
  > "$work/wrong.txt" 2> "$work/wrong.err"
status=$?
check '[[ $status == 1 ]] && grep -q "NOT within 10 %" "$work/wrong.txt" && grep -q "check failed: plant 1 against" "$work/wrong.err"' \
  "twice the friction fails the check: $(tail -n 1 "$work/wrong.txt")"
# JSON: the check's figures under "against".
"$bin/df-limitcycle" "$work/fit_plant1_5mrad.toml" -c "$work/gains.toml" --against "$work/hunt_plant1_5mrad.csv" --resolver-bits 12 \
  --json > "$work/check.json"
check "$py -c \"import json; a = json.load(open('$work/check.json'))['against']; assert a['passed'] and abs(a['amplitude_error']) <= 0.1 and a['log_quantum_rad'] > 0, a\"" \
  "the JSON carries the check"
# The fourth joint hunts under two counts (of 1.534 mrad): checked, at the log's reference.
a4=$(sed -n 's/^  log:        joint \([0-9.]*\) mrad.*/\1/p' "$work/check_plant4_3mrad.txt")
check 'awk -v a="$a4" "BEGIN { exit !(a > 1.534 && a < 3.068) }" && grep -q "holding the log.s reference" "$work/check_plant4_3mrad.txt"' \
  "the hunt under two counts ($a4 mrad) is checked at the log's reference"
# Without its column r, that log is not checked under two counts (exit 1); with r moving in
# the measured half, it is refused (exit 2).
cut -d, -f1,3- "$work/hunt_plant4_3mrad.csv" > "$work/no_r.csv"
"$bin/df-limitcycle" "$work/fit_plant4_3mrad.toml" -c "$work/gains.toml" --against "$work/no_r.csv" --resolver-bits 12 \
  > "$work/no_r.txt" 2> /dev/null
status=$?
check '[[ $status == 1 ]] && grep -q "is under 2 counts: the quantizer dominates it, and no prediction is checked (a log with its reference r is checked down to one)" "$work/no_r.txt"' \
  "a log without its reference under two counts is not checked: $(tail -n 1 "$work/no_r.txt")"
awk -F, -v OFS=, 'NR > 1 && $1 > 140 { $2 = $2 + 0.001 } { print }' "$work/hunt_plant4_3mrad.csv" > "$work/moving.csv"
refused "$bin/df-limitcycle" "the reference r moves over the log's second half" \
  "$work/fit_plant4_3mrad.toml" -c "$work/gains.toml" --against "$work/moving.csv" --resolver-bits 12
# A hunt under one count (d 1.5 mrad, r 1.5 on plant 1, 0.5 counts): the quantizer dominates, exit 1.
hunt "plant 1" 1.5mrad 1.5 "$work/small.csv"
"$bin/df-limitcycle" "$work/fit_plant1_5mrad.toml" -c "$work/gains.toml" --against "$work/small.csv" --resolver-bits 12 \
  > "$work/small.txt" 2> /dev/null
status=$?
check '[[ $status == 1 ]] && grep -q "is under 1 count: the quantizer dominates it, and no prediction is checked" "$work/small.txt"' \
  "a cycle under one count: the quantizer dominates ($(tail -n 1 "$work/small.txt"))"
# The simulated loop must read the joint as the log does: without --resolver-bits (the gain file
# has none), or with another resolver, exit 2.
for bits in "" "--resolver-bits 14"; do
  "$bin/df-limitcycle" "$work/fit_plant1_5mrad.toml" -c "$work/gains.toml" --against "$work/hunt_plant1_5mrad.csv" $bits \
    > /dev/null 2> "$work/bits.err"
  status=$?
  check '[[ $status == 2 ]] && grep -q "reads the joint in counts of 1.53.* mrad (a 12-bit resolver)" "$work/bits.err"' \
    "a loop reading the joint otherwise (${bits:-exactly}) is refused: $(cat "$work/bits.err")"
done
# --hunt reads the friction back from those logs, the loop reading the joint as the log does: a
# region (the log's counts tell no more) that holds the friction the rig ran, the estimate in it;
# without --resolver-bits it is refused (exit 2), and so is a cycle of one count.
for case in "plant 1|hunt_plant1_5mrad|0.005|3" "plant 4|hunt_plant4_3mrad|0.003|2.5"; do
  IFS='|' read -r plant log d r <<<"$case"
  "$bin/df-limitcycle" "$plants" -c "$work/gains.toml" --hunt "$work/$log.csv" --plant-name "$plant" --resolver-bits 12 \
    --json > "$work/$log.json" 2> "$work/$log.err"
  check "$py -c \"import json; j = json.load(open('$work/$log.json')); g = j['region']; f = j['friction']
assert g['coulomb_deflection_rad'][0] <= $d <= g['coulomb_deflection_rad'][1], g
assert g['stiction_ratio'][0] <= $r <= g['stiction_ratio'][1], g
assert g['coulomb_deflection_rad'][0] <= f['coulomb_deflection_rad'] <= g['coulomb_deflection_rad'][1], (f, g)
assert abs(j['cycle']['read_amplitude_rad'] - j['measured']['joint_amplitude_rad']) <= 0.25 * g['resolver_count_rad'], j\"" \
    "--hunt through the resolver on $plant: the region holds d $d, r $r ($(cat "$work/$log.err"))"
done
# On a plant set that carries the joint's friction (fit-plant --friction's, from the sweep), --hunt
# checks one estimate against the other: the fitted friction lies in the hunting log's region
# (exit 0); twice its d does not (exit 1, named on stderr).
"$bin/df-limitcycle" "$work/fit_plant1_5mrad.toml" -c "$work/gains.toml" --hunt "$work/hunt_plant1_5mrad.csv" --resolver-bits 12 \
  > "$work/agree.txt" 2> "$work/agree.err"
status=$?
check '[[ $status == 0 ]] && grep -q "^  agrees: the plant set.s friction .* is inside the region the hunting log tells" "$work/agree.txt"' \
  "--hunt on the sweep's fitted friction: $(grep agrees "$work/agree.txt") $(cat "$work/agree.err")"
"$bin/df-limitcycle" "$work/wrong.toml" -c "$work/gains.toml" --hunt "$work/hunt_plant1_5mrad.csv" --resolver-bits 12 --json \
  > "$work/disagree.json" 2> "$work/disagree.err"
status=$?
check '[[ $status == 1 ]] && grep -q "check failed: the plant set.s friction .* is NOT inside the region" "$work/disagree.err" && $py -c "import json, sys; a = json.load(open(sys.argv[1]))[\"plant_set_friction\"]; assert a[\"agrees\"] is False, a" "$work/disagree.json"' \
  "--hunt on twice the fitted d fails: $(cat "$work/disagree.err")"
# Without a resolver (the bundled log of plant 1 hunting with d 1 mrad, r 3, read exactly): d and
# r within 10 % of the log's agree, the plant set's 2 mrad does not.
inputs="$(dirname "${BASH_SOURCE[0]}")/df-limitcycle/inputs"
sed "s/^coulomb_deflection_rad = .*/coulomb_deflection_rad = 0.00105/" "$inputs/friction_plants.toml" > "$work/near.toml"
"$bin/df-limitcycle" "$work/near.toml" -c "$work/gains.toml" --hunt "$inputs/hunting_plant1.csv" > "$work/near.txt" 2>&1
status=$?
check '[[ $status == 0 ]] && grep -q "agrees: .* d +[0-9.]* %, r [-+][0-9.]* %, within 10 %" "$work/near.txt"' \
  "--hunt without a resolver, d 5 % off: $(grep agrees "$work/near.txt")"
"$bin/df-limitcycle" "$inputs/friction_plants.toml" -c "$work/gains.toml" --hunt "$inputs/hunting_plant1.csv" > /dev/null 2> "$work/far.err"
status=$?
check '[[ $status == 1 ]] && grep -q "NOT within 10 %" "$work/far.err"' "--hunt without a resolver, twice d: $(cat "$work/far.err")"
# A log of the joint itself (in no counts) is not what a loop reading through a resolver read.
for mode in --hunt --against; do
  refused "$bin/df-limitcycle" "reads the joint in no counts, the simulated loop through a 12-bit resolver" \
    "$inputs/friction_plants.toml" -c "$work/gains.toml" $mode "$inputs/hunting_plant1.csv" --resolver-bits 12
done
refused "$bin/df-limitcycle" "reads the joint in counts of 1.53.* mrad (a 12-bit resolver), the simulated loop exactly" \
  "$plants" -c "$work/gains.toml" --hunt "$work/hunt_plant1_5mrad.csv"
refused "$bin/df-limitcycle" "under 1.5 resolver counts" \
  "$plants" -c "$work/gains.toml" --hunt "$work/small.csv" --resolver-bits 12
# One friction: several ratios, or --confidence, are refused.
"$bin/df-limitcycle" "$plants" -c "$work/gains.toml" --against "$work/hunt_plant1_5mrad.csv" --resolver-bits 12 > /dev/null 2> "$work/one.err"
status=$?
check '[[ $status == 2 ]] && grep -q "checks one friction" "$work/one.err"' "the default family of ratios is refused"
"$bin/df-limitcycle" "$plants" -c "$work/gains.toml" --against "$work/hunt_plant1_5mrad.csv" --resolver-bits 12 --ratios 3 \
  > /dev/null 2> "$work/one.err"
status=$?
check '[[ $status == 2 ]] && grep -q "checks one friction" "$work/one.err"' "one ratio on the default deflection is refused"
exit $fail
