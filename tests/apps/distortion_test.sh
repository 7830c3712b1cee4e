#!/usr/bin/env bash
# Nonlinear distortion seen in the logs: a stepped sine through a valve deadzone (sweep sim
# --deadzone, area-less) shows harmonics above its noise at the steps where the deadzone bites,
# and fit-plant says where; the same sweep without it shows none (the threshold is the 1e-4 tail
# of noise alone); so does friction through the compliance (sweep sim --coulomb-deflection,
# taken from the plant set's [plant.friction] when no flag is given). The FRF CSV carries the columns and fit-plant reads
# them back from it; one column without the others is refused at the header.
set -uo pipefail
bin=$1 data=$2
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
plants="$data/titan2/elbow_plants.toml"
"$bin/sweep" plan -o "$work/plan.csv"
"$bin/sweep" sim "$work/plan.csv" --plant "$plants" --deadzone 40 --noise 0.3mrad --seed 3 -o "$work/dz.csv"
"$bin/sweep" sim "$work/plan.csv" --plant "$plants" --noise 0.3mrad --seed 3 -o "$work/clean.csv"
"$bin/sweep" analyze "$work/dz.csv" -o "$work/dz_frf.csv"
"$bin/sweep" analyze "$work/clean.csv" -o "$work/clean_frf.csv"
check "$py - \"$work/dz_frf.csv\" \"$work/clean_frf.csv\" <<'PY'
import csv, sys
def rows(p):
    return list(csv.DictReader(l for l in open(p) if not l.startswith('#')))
dz, clean = rows(sys.argv[1]), rows(sys.argv[2])
above = lambda r: float(r['distortion_db']) > float(r['distortion_floor_db']) + 9.643
assert sum(map(above, dz)) >= 5, [(r['w_rad_s'], r['distortion_db'], r['distortion_floor_db']) for r in dz]
assert not any(map(above, clean)), [r['w_rad_s'] for r in clean if above(r)]
# at the low steps, where the command's harmonics pass the plant, far above the clean log's
for a, b in zip(dz[:5], clean[:5]):
    assert float(a['distortion_db']) > float(b['distortion_db']) + 10, (a['w_rad_s'], a['distortion_db'], b['distortion_db'])
PY" "the deadzone's harmonics stand above the noise, the clean sweep's never"
"$bin/fit-plant" "$work/dz.csv" -o "$work/dz.toml" 2> "$work/dz.err"
status=$?
check '[[ $status == 0 ]] && grep -q "dz.csv: the response is not linear at [0-9]* of 30 frequencies (2, " "$work/dz.err"' \
  "fit-plant warns where the deadzone log is not linear (exit $status: $(cat "$work/dz.err"))"
"$bin/fit-plant" "$work/clean.csv" -o "$work/clean.toml" 2> "$work/clean.err"
check '[[ ! -s "$work/clean.err" ]]' "no warning on the clean log ($(cat "$work/clean.err"))"
"$bin/fit-plant" "$work/dz_frf.csv" -o "$work/dz2.toml" 2> "$work/dz2.err"
check 'grep -q "dz_frf.csv: the response is not linear at" "$work/dz2.err"' "the FRF CSV carries the distortion to fit-plant"
# Friction through the compliance (sweep sim --coulomb-deflection, --stiction-ratio): the joint's
# response is not linear either, and fit-plant says so.
"$bin/sweep" sim "$work/plan.csv" --plant "$plants" --coulomb-deflection 0.5mrad --stiction-ratio 2 --noise 0.3mrad --seed 3 -o "$work/fr.csv"
"$bin/fit-plant" "$work/fr.csv" -o "$work/fr.toml" 2> "$work/fr.err"
status=$?
check '[[ $status == 0 ]] && grep -q "fr.csv: the response is not linear at" "$work/fr.err"' "fit-plant warns on the friction log ($(cat "$work/fr.err"))"
# A log at two levels has a point at each frequency for each level: the warning names each
# frequency once and counts frequencies, not points.
"$bin/fit-plant" --friction "$data/titan2/logs/posture1_friction_levels.csv" --name "plant 1" -o "$work/lv.toml" 2> "$work/lv.err"
check '$py -c "
import re, sys
m = re.search(r\"not linear at (\\d+) of (\\d+) frequencies \\(([^)]*) rad/s\", open(sys.argv[1]).read())
ws = m.group(3).split(\", \")
assert int(m.group(1)) == len(ws) == len(set(ws)), m.group(0)
assert \"rad/s, at one level or more)\" in open(sys.argv[1]).read()
" "$work/lv.err"' "a two-level log's warning names each frequency once ($(head -c 300 "$work/lv.err"))"
# The plant set's [plant.friction] when no flag is given; the flags override it; 0 removes it.
friction="$(dirname "${BASH_SOURCE[0]}")/df-limitcycle/inputs/friction_plants.toml"
"$bin/sweep" sim "$work/plan.csv" --plant "$friction" --plant-name "plant 1" -o "$work/set.csv"
"$bin/sweep" sim "$work/plan.csv" --plant "$plants" --plant-name "plant 1" --coulomb-deflection 2mrad --stiction-ratio 3 -o "$work/flags.csv"
"$bin/sweep" sim "$work/plan.csv" --plant "$friction" --plant-name "plant 1" --coulomb-deflection 0rad -o "$work/none.csv"
"$bin/sweep" sim "$work/plan.csv" --plant "$plants" --plant-name "plant 1" -o "$work/plain.csv"
check 'diff <(grep -v "^#" "$work/set.csv") <(grep -v "^#" "$work/flags.csv") > /dev/null' "the plant set's friction is the flags' friction"
check 'diff <(grep -v "^#" "$work/none.csv") <(grep -v "^#" "$work/plain.csv") > /dev/null' "--coulomb-deflection 0rad removes the plant's friction"
check '! diff <(grep -v "^#" "$work/set.csv") <(grep -v "^#" "$work/plain.csv") > /dev/null' "friction changes the log"
"$bin/sweep" sim "$work/plan.csv" --plant "$plants" --stiction-ratio 3 -o "$work/x.csv" 2> "$work/x.err"
status=$?
check '[[ $status == 2 ]] && grep -q "needs --coulomb-deflection" "$work/x.err"' "--stiction-ratio alone: exit 2 ($(cat "$work/x.err"))"
# The Bode chart draws the harmonics beside their noise floor.
"$bin/fit-plant" "$work/dz.csv" -o "$work/dz.toml" --svg "$work/dz.svg" 2> /dev/null
check 'grep -q ">dz harmonics<" "$work/dz.svg" && grep -q ">dz noise floor<" "$work/dz.svg"' \
  "fit-plant --svg draws the harmonics and their noise floor"
# One distortion column without the others.
awk -F, 'BEGIN{OFS=","} /^#/ {print; next} {NF=8; print}' "$work/dz_frf.csv" > "$work/partial.csv"
"$bin/fit-plant" "$work/partial.csv" -o "$work/p.toml" 2> "$work/partial.err"
status=$?
header=$(grep -n "^w_rad_s" "$work/partial.csv" | cut -d: -f1)
check '[[ $status == 2 ]] && grep -q "partial.csv:$header: noise_db, distortion_db and distortion_floor_db come together" "$work/partial.err"' \
  "one distortion column alone: exit 2 at the header ($(cat "$work/partial.err"))"
exit $fail
