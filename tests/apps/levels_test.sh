#!/usr/bin/env bash
# The paper's diagnosis from sweeps at several command levels ([HDTS]: a phase that lags more at
# the lower level says a nonlinearity with area, hysteresis; a gain change with the phase kept,
# an area-less one): sweep plan --levels, sweep sim with friction through the compliance, with a
# valve deadzone, with neither, and the hydraulic rig's friction at the joint, sweep analyze --diagnose, across seeds. The FRF CSV carries
# each point's level (a frequency repeats only at another level) and fit-plant says the response
# changes with the level. Bad levels and a one-level --diagnose are usage and input errors.
set -uo pipefail
bin=$1 data=$2
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
plants="$data/titan2/elbow_plants.toml"
"$bin/sweep" plan --levels 100,400 -o "$work/plan.csv"
check 'grep -q "at levels 100, 400" "$work/plan.csv"' "the plan says its levels"
for seed in 5 6; do
  for case in friction deadzone linear; do
    case $case in
      friction) flags=(--coulomb-deflection 1mrad --stiction-ratio 2); want="hysteresis-type (phase lag, area) at";;
      deadzone) flags=(--deadzone 30); want="area-less (gain change: deadzone/saturation) at";;
      linear) flags=(); want="linear within the scatter at every frequency";;
    esac
    "$bin/sweep" sim "$work/plan.csv" --plant "$plants" "${flags[@]}" --noise 0.3mrad --seed $seed -o "$work/$case.csv"
    "$bin/sweep" analyze "$work/$case.csv" --diagnose > "$work/$case.txt"
    check 'grep -q "^verdict: $want" "$work/$case.txt" && [[ $(grep -c "^verdict:" "$work/$case.txt") == 1 ]] && ! grep -q "; " <(grep "^verdict" "$work/$case.txt")' \
      "seed $seed, $case: $(grep '^verdict' "$work/$case.txt")"
  done
done
# The hydraulic rig's Karnopp friction at the joint (sweep sim --rig hydraulic, 1 % and 1.5 % of its
# torque) reads the same: hysteresis-type, on the levels 150 and 600 up to 40 rad/s.
"$bin/sweep" plan --levels 150,600 --w-max 40 -o "$work/plan_h.csv"
for seed in 5 6; do
  "$bin/sweep" sim "$work/plan_h.csv" --plant "$plants" --rig hydraulic --coulomb-fraction 0.01 --stiction-fraction 0.015 \
    --noise 0.2mrad --seed $seed -o "$work/hydraulic.csv"
  "$bin/sweep" analyze "$work/hydraulic.csv" --diagnose > "$work/hydraulic.txt"
  check 'grep -q "^verdict: hysteresis-type (phase lag, area) at" "$work/hydraulic.txt"' \
    "seed $seed, hydraulic rig: $(grep '^verdict' "$work/hydraulic.txt")"
done
# The FRF CSV with its level column, read back by fit-plant, which says the response changes.
"$bin/sweep" analyze "$work/friction.csv" -o "$work/friction_frf.csv" 2> "$work/an.err"
check 'grep -q "the response changes with the level (100 to 400): hysteresis-type" "$work/an.err"' "sweep analyze warns ($(cat "$work/an.err"))"
check "$py - \"$work/friction_frf.csv\" <<'PY'
import csv, sys
rows = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith('#')))
levels = sorted({round(float(r['level'])) for r in rows})
assert levels == [100, 400], levels
assert len(rows) == 60, len(rows)
q = [l for l in open(sys.argv[1]) if l.startswith('# output_quantum')]
assert q and abs(float(q[0].split('=')[1]) / (2 * 3.141592653589793 / 4096) - 1) < 1e-7, q  # the log holds 10 digits
PY" "each point's level, both levels, the resolver's quantum"
"$bin/fit-plant" "$work/friction_frf.csv" -o "$work/f.toml" 2> "$work/fit.err"
status=$?
check '[[ $status == 0 ]] && grep -q "friction_frf.csv: the response changes with the command level (100 to 400): hysteresis-type" "$work/fit.err"' \
  "fit-plant reads the levels back and says so (exit $status)"
# Errors.
"$bin/sweep" analyze "$data/titan2/logs/posture1_stepped.csv" --diagnose > /dev/null 2> "$work/one.err"
status=$?
check '[[ $status == 2 ]] && grep -q "one level only" "$work/one.err"' "--diagnose on one level: exit 2 ($(cat "$work/one.err"))"
for bad in "--levels 100" "--levels 100,0" "--levels 100,200 --amplitude 50" "--levels 100,abc" "--levels 100,100"; do
  "$bin/sweep" plan $bad -o "$work/bad.csv" 2> "$work/bad.err"
  status=$?
  check '[[ $status == 2 ]]' "sweep plan $bad: exit 2 ($(cat "$work/bad.err"))"
done
exit $fail
