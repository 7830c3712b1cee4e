#!/usr/bin/env bash
# recipes/fleet-check.sh on localhost: a fleet of plant sets and sweep logs checked one process a
# file by GNU parallel (also through --sshloginfile, ":" being this machine), merged worst
# first with the figures each tool gives alone; a file that cannot be read is listed and makes
# exit 2, a failed check exit 1, none exit 0; the Slurm way (--one per file, then --merge) gives
# the same table.
set -uo pipefail
root=$1 bin=$2
data="$root/data"
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
recipe="$root/recipes/fleet-check.sh"
comp="$data/titan2/eq1_compensator.toml"

mkdir -p "$work/fleet/arm1" "$work/fleet/arm2/logs"
cp "$data/titan2/elbow_plants.toml" "$work/fleet/arm1/elbow.toml"
for k in 1 3; do cp "$data/titan2/logs/posture${k}_stepped.csv" "$work/fleet/arm2/logs/"; done

# Every file passes: exit 0.
"$recipe" -c "$comp" --bin "$bin" -j 2 "$work/fleet" "$work/out0" > /dev/null
check '[[ $? == 0 ]]' "a passing fleet: exit 0"
# A requirement that plant 2 misses: exit 1, that plant first, its figures nichols' own.
"$recipe" -c "$comp" --bin "$bin" -j 2 --require-gm 25 "$work/fleet" "$work/out1" > "$work/t1.txt"
check '[[ $? == 1 ]]' "a failed check: exit 1"
"$bin/nichols" "$work/fleet/arm1/elbow.toml" -c "$comp" --json > "$work/direct.json"
check "$py - \"$work/out1/fleet.json\" \"$work/direct.json\" <<'PY'
import json, sys
fleet = json.load(open(sys.argv[1])); direct = {p['name']: p for p in json.load(open(sys.argv[2]))['plants']}
rows = fleet['rows']
assert fleet['files'] == 3 and len(rows) == 6, (fleet['files'], len(rows))
assert rows[0]['plant'] == 'plant 2' and rows[0]['exit'] == 1 and 'gain margin' in rows[0]['failed'][0], rows[0]
assert all(r['exit'] == 0 for r in rows[1:])
ok = [min(r['gain_margin_db'], r['drive_margin_db']) for r in rows[1:]]
assert ok == sorted(ok), ok
for r in rows:
    if r['file'].endswith('elbow.toml'):
        assert r['gain_margin_db'] == direct[r['plant']]['gain_margin_db'] and r['phase_margin_deg'] == direct[r['plant']]['phase_margin_deg']
PY" "merged worst first, with nichols' own figures"
check 'grep -q "FAIL: gain margin 24.233 dB < required 25 dB" "$work/t1.txt"' "the table names the failed check"
# An unreadable file: listed with its error, exit 2.
printf 'not toml\n' > "$work/fleet/arm2/broken.toml"
"$recipe" -c "$comp" --bin "$bin" --sshloginfile <(echo ":") "$work/fleet" "$work/out2" > "$work/t2.txt"
check '[[ $? == 2 ]]' "an unreadable file: exit 2"
check 'head -2 "$work/t2.txt" | tail -1 | grep -q "broken.toml.*UNREAD: nichols: .*broken.toml:1"' "the unreadable file first, with its error"
# The Slurm way: each file by --one, then --merge: the same rows.
find "$work/fleet" -type f | sort > "$work/files.txt"
while read -r f; do "$recipe" -c "$comp" --bin "$bin" --one "$f" "$work/out3"; done < "$work/files.txt"
"$recipe" --merge "$work/out3" > /dev/null
check '[[ $? == 2 ]]' "--merge gives the fleet's exit status"
check "$py -c \"import json,sys; a=json.load(open('$work/out2/fleet.json')); b=json.load(open('$work/out3/fleet.json')); sys.exit(0 if a == b else 1)\"" \
  "--one per file and --merge give what the parallel run gives"
exit $fail
