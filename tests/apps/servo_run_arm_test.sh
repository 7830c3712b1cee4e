#!/usr/bin/env bash
# servo-run on a whole arm: a six-joint gain file runs every joint in one loop as each runs
# alone (sim, lockstep, 1e-9) and over UDP (version-2 packets) against the example peer
# simulating all six; a fault stops the arm (or only its joint) in its period; the bundled
# base-sensor gain file on the simulated Titan II tracks the paper's tasks with the errors
# tune-basesensor --evaluate reports for them (1 %); replay of the arm's log reproduces it.
set -uo pipefail
bin=$1 data=$(cd "$2" && pwd) gains=$3
work=$(mktemp -d)
trap 'rm -rf "$work"; [[ -n "${peer:-}" ]] && kill $peer 2>/dev/null' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAILED: $2"; fail=1; fi; }
py=/usr/bin/python3
plants="$data/titan2/elbow_plants.toml"

# A six-joint gain file: Eq. 1's joint six times, j1..j6 (j3 with a narrow position range for the fault cases).
sed "s|@DATA@|$data|" "$gains" > "$work/one.toml"
$py - "$work/one.toml" "$work/six.toml" <<'PY'
import sys
text = open(sys.argv[1]).read()
head, joint = text.split("[[joint]]", 1)
out = head
for k in range(1, 7):
    out += "[[joint]]" + joint.replace('name = "elbow"', f'name = "j{k}"')
open(sys.argv[2], "w").write(out)
PY
plant_for=(--plant-for "j1=plant 1" --plant-for "j2=plant 2" --plant-for "j3=plant 3" --plant-for "j4=plant 4"
           --plant-for "j5=plant 1" --plant-for "j6=plant 2")
trajs=(--trajectory step:5deg --trajectory j2=sine:1deg,0.3Hz --trajectory j4=ramp:0.5deg/s --trajectory j6=step:-2deg)

# 1. sim: each joint of the arm as it runs alone.
"$bin/servo-run" "$work/six.toml" --io sim --plant "$plants" "${plant_for[@]}" "${trajs[@]}" --duration 10s \
  --as-fast-as-possible --log "$work/arm.csv" --json -q > "$work/arm.json"
check '[[ $? == 0 ]]' "the six-joint run exits 0"
check '[[ $(head -1 "$work/arm.csv" | cut -d, -f1-7) == "t,r_j1,y_j1,u_j1,integral_j1,status_j1,r_j2" ]]' "per-joint log columns"
declare -A plant_of=([j1]="plant 1" [j2]="plant 2" [j3]="plant 3" [j4]="plant 4" [j5]="plant 1" [j6]="plant 2")
declare -A traj_of=([j1]=step:5deg [j2]=sine:1deg,0.3Hz [j3]=step:5deg [j4]=ramp:0.5deg/s [j5]=step:5deg [j6]=step:-2deg)
for k in 1 2 3 4 5 6; do
  "$bin/servo-run" "$work/six.toml" --joints "j$k" --io sim --plant "$plants" --plant-name "${plant_of[j$k]}" \
    --trajectory "${traj_of[j$k]}" --duration 10s --as-fast-as-possible --log "$work/j$k.csv" -q
  check "$py - \"$work/arm.csv\" \"$work/j$k.csv\" j$k <<'PY'
import csv, sys
arm = list(csv.DictReader(open(sys.argv[1]))); one = list(csv.DictReader(open(sys.argv[2]))); j = sys.argv[3]
assert len(arm) == len(one) == 1200, (len(arm), len(one))
worst = max(max(abs(float(a['y_' + j]) - float(b['y'])), abs(float(a['u_' + j]) - float(b['u'])) * 1e-4) for a, b in zip(arm, one))
moved = max(abs(float(b['y'])) for b in one)
sys.exit(0 if worst <= 1e-9 * moved and moved > 1e-3 else 1)
PY" "j$k in the arm runs as alone"
done
check "grep -q '\"simulated_by\": \"plant 4\"' \"$work/arm.json\"" "the statistics say which plant each joint was simulated by"

# A CSV trajectory with one column a joint (r_<joint>): the arm's own log as its references.
"$bin/servo-run" "$work/six.toml" --io sim --plant "$plants" "${plant_for[@]}" --trajectory "csv:$work/arm.csv" \
  --duration 10s --as-fast-as-possible --log "$work/arm_csv.csv" -q
check "$py - \"$work/arm.csv\" \"$work/arm_csv.csv\" <<'PY'
import csv, sys
a = list(csv.DictReader(open(sys.argv[1]))); b = list(csv.DictReader(open(sys.argv[2])))
sys.exit(0 if all(x[f'r_j{k}'] == y[f'r_j{k}'] for x, y in zip(a, b) for k in range(1, 7)) and len(a) == len(b) else 1)
PY" "csv:FILE with r_<joint> columns gives each joint its own reference"

# 2. replay: the arm's log gives the arm's commands.
"$bin/servo-run" "$work/six.toml" --io replay --log-in "$work/arm.csv" --log "$work/replay.csv" -q
check 'diff <(cut -d, -f1-31 "$work/arm.csv") <(cut -d, -f1-31 "$work/replay.csv") > /dev/null' "replay reproduces every joint's t,r,y,u,integral,status"

# A joint reading its resolver in counts (resolver_bits = 12) through +-pi: sim and its replay.
$py - "$work/one.toml" "$work/rollover.toml" <<'PY'
import sys
t = open(sys.argv[1]).read(); k = t.index("output_limit_counts"); e = t.index("\n", k)
open(sys.argv[2], "w").write(t[:e] + "\nresolver_bits = 12\nposition_min_rad = -10.0\nposition_max_rad = 10.0" + t[e:])
PY
"$bin/servo-run" "$work/rollover.toml" --io sim --plant "$plants" --no-friction --trajectory ramp:60deg/s --duration 6s \
  --as-fast-as-possible --log "$work/roll.csv" --json -q > "$work/roll.json"
"$bin/servo-run" "$work/rollover.toml" --io replay --log-in "$work/roll.csv" --log "$work/roll_replay.csv" -q
check "$py - \"$work/roll.csv\" \"$work/roll_replay.csv\" \"$work/roll.json\" <<'PY'
import csv, json, math, sys
a = list(csv.DictReader(open(sys.argv[1]))); b = list(csv.DictReader(open(sys.argv[2]))); st = json.load(open(sys.argv[3]))
assert st['faults'] == 0
assert float(a[-1]['y']) > math.pi + 1.0  # through the wrap
assert all(float(x['y']) == float(y['y']) and float(x['u']) == float(y['u']) for x, y in zip(a, b)) and len(a) == len(b)
PY" "a resolver joint tracks through +-pi, and its replay reproduces it"

# 3. faults: j3 leaves its range (0.05 rad, under the 5 deg step's travel).
$py - "$work/six.toml" "$work/six_fault.toml" <<'PY'
import sys
t = open(sys.argv[1]).read()
i = t.index('name = "j3"'); k = t.index("output_limit_counts", i); e = t.index("\n", k)
open(sys.argv[2], "w").write(t[:e] + "\nposition_min_rad = -0.05\nposition_max_rad = 0.05" + t[e:])
PY
check '[[ $(grep -c "position_max_rad = 0.05" "$work/six_fault.toml") == 1 ]]' "the fault file has j3's range, and only j3's"
for policy in arm joint; do
  if [[ $policy == joint ]]; then printf '[arm]\nfault_policy = "joint"\n' > "$work/pol"; else : > "$work/pol"; fi
  $py - "$work/six_fault.toml" "$work/pol" "$work/f_$policy.toml" <<'PY'
import sys
t = open(sys.argv[1]).read(); p = open(sys.argv[2]).read()
i = t.index("[[joint]]"); open(sys.argv[3], "w").write(t[:i] + p + "\n" + t[i:])
PY
  "$bin/servo-run" "$work/f_$policy.toml" --io sim --plant "$plants" --no-friction --trajectory step:5deg --duration 3s \
    --as-fast-as-possible --log "$work/f_$policy.csv" --json -q > "$work/f_$policy.json"
  check "$py - \"$work/f_$policy.csv\" $policy \"$work/f_$policy.json\" <<'PY'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1]))); policy = sys.argv[2]; st = json.load(open(sys.argv[3]))
first = next(k for k, r in enumerate(rows) if r['status_j3'] == '3')
assert first > 0
for k, r in enumerate(rows):
    for j in range(1, 7):
        s = r[f'status_j{j}']; u = float(r[f'u_j{j}'])
        stopped = k >= first and (policy == 'arm' or j == 3)
        if stopped: assert s == '3' and u == 0.0, (k, j, s, u)
        else: assert s != '3', (k, j, s)
assert st['arm_fault_period'] == (first if policy == 'arm' else None), st['arm_fault_period']
PY" "fault policy $policy: the arm (or j3 alone) in its safe state from j3's fault on"
done

# 4. udp: the peer simulates the six joints (version-2 packets); every joint reaches its step.
port=$((40000 + RANDOM % 20000))
"$bin/servo-run" "$work/six.toml" --io udp --bind 127.0.0.1:$port --trajectory step:5deg --duration 4s --json -q \
  > "$work/udp.json" 2> "$work/udp.err" &
servo=$!
sleep 0.3
"$bin/loopsmith-udp-peer" "$plants" "plant 1" --joints 6 --to 127.0.0.1:$port --rate 120 --seconds 4.5 > "$work/peer.out"
wait $servo
check '[[ $? == 0 ]]' "udp six-joint run exits 0 ($(cat "$work/udp.err"))"
check "$py - \"$work/udp.json\" \"$work/peer.out\" <<'PY'
import json, math, sys
st = json.load(open(sys.argv[1])); udp = st['udp']
assert udp['valid'] > 300 and udp['malformed'] == 0 and udp['mismatched'] == 0, udp
assert udp['commands_sent'] > 300, udp
pos = [float(x) for x in open(sys.argv[2]).read().split('joints at')[1].split()[:-1]]
assert len(pos) == 6, pos
for p in pos: assert abs(p - math.radians(5)) < math.radians(0.5), pos
PY" "udp: six joints over version-2 packets each reach the 5 deg step ($(cat "$work/peer.out"))"
# A single-joint peer (version 1) against the six-joint arm: every packet mismatched, the arm starved.
port=$((port + 1))
"$bin/servo-run" "$work/six.toml" --io udp --bind 127.0.0.1:$port --duration 1s --json -q > "$work/mis.json" &
servo=$!
sleep 0.2
"$bin/loopsmith-udp-peer" "$plants" --v1 --to 127.0.0.1:$port --seconds 1 > /dev/null
wait $servo
check "$py -c \"import json,sys; u=json.load(open('$work/mis.json'))['udp']; sys.exit(0 if u['mismatched'] > 50 and u['valid'] == 0 else 1)\"" \
  "a version-1 single-joint peer's packets are refused by the six-joint arm"

# 5. The base-sensor gain file on the simulated Titan II: the paper's tasks as tune-basesensor evaluates them.
for seed in 1 7; do
  for task in triangle-0.5 sine sine-payload; do
    "$bin/servo-run" "$data/titan2/basesensor-gains.toml" --io sim --task $task --seed $seed --as-fast-as-possible --json -q \
      > "$work/bs.json"
    "$bin/tune-basesensor" --evaluate "$data/titan2/basesensor-gains.toml" --tasks $task --seed $seed --pi-evaluations 1 \
      --pi-grid 1 --json -q > "$work/ev.json"
    check "$py - \"$work/bs.json\" \"$work/ev.json\" <<'PY'
import json, math, sys
run = json.load(open(sys.argv[1])); ev = json.load(open(sys.argv[2]))['tasks'][0]
j3 = run['joints'][2]
rms, mx = math.degrees(j3['true_rms_error_rad']), math.degrees(j3['true_max_error_rad'])
assert abs(rms - ev['bs_rms']) <= 0.01 * ev['bs_rms'], (rms, ev['bs_rms'])
assert abs(mx - ev['bs_max']) <= 0.01 * ev['bs_max'], (mx, ev['bs_max'])
assert run['faults'] == 0
PY" "base-sensor $task seed $seed: servo-run's joint-3 error is tune-basesensor's"
  done
done
"$bin/servo-run" "$data/titan2/basesensor-gains.toml" --io sim -q 2> "$work/notask.err"
check '[[ $? == 2 ]] && grep -q -- "--task NAME" "$work/notask.err"' "a base-sensor file without references: exit 2"
"$bin/servo-run" "$data/titan2/basesensor-gains.toml" --io replay --log-in "$work/arm.csv" -q 2> "$work/bsre.err"
check '[[ $? == 2 ]] && grep -q "base wrench" "$work/bsre.err"' "base-sensor replay refused (the log has no wrench)"

# 6. Servo joints beside base-sensor joints in one loop ([arm] base_sensor_gains), at the base-sensor
# file's 7 ms: the servo joint runs as it runs alone, the Titan II's joints hold their posture.
"$bin/design-comp" "$plants" --from "$data/titan2/eq1_compensator.toml" --sample-rate 142.85714285714286 -o "$work/g143.toml" -q > /dev/null
$py - "$work/g143.toml" "$data/titan2/basesensor-gains.toml" "$work/mixed.toml" <<'PY'
import sys
t = open(sys.argv[1]).read(); i = t.index("[[joint]]")
open(sys.argv[3], "w").write(t[:i] + f'[arm]\nbase_sensor_gains = "{sys.argv[2]}"\n\n' + t[i:])
PY
posture=(--trajectory joint1=step:0deg --trajectory joint2=step:0.5rad --trajectory joint3=step:-1rad)
"$bin/servo-run" "$work/mixed.toml" --io sim --plant "$plants" --trajectory step:5deg "${posture[@]}" --duration 10s \
  --as-fast-as-possible --log "$work/mixed.csv" --json -q > "$work/mixed.json"
"$bin/servo-run" "$work/g143.toml" --io sim --plant "$plants" --trajectory step:5deg --duration 10s --as-fast-as-possible \
  --log "$work/alone.csv" -q
check "$py - \"$work/mixed.csv\" \"$work/alone.csv\" \"$work/mixed.json\" <<'PY'
import csv, json, math, sys
m = list(csv.DictReader(open(sys.argv[1]))); a = list(csv.DictReader(open(sys.argv[2]))); st = json.load(open(sys.argv[3]))
assert len(m) == len(a) == 1429
assert all(float(x['u_joint']) == float(y['u']) and float(x['y_joint']) == float(y['y']) for x, y in zip(m, a))
assert st['faults'] == 0
for j in st['joints'][1:]:
    assert j['simulated_by'] == 'Titan II' and math.degrees(j['true_rms_error_rad']) < 0.2, j
PY" "a servo joint beside the base-sensor joints runs as alone; the base-sensor joints hold"
"$bin/servo-run" "$work/mixed.toml" --io sim --plant "$plants" --task sine -q 2> "$work/mtask.err"
check '[[ $? == 2 ]] && grep -q "servo joints too" "$work/mtask.err"' "--task on a mixed arm: exit 2"
$py - "$work/one.toml" "$data/titan2/basesensor-gains.toml" "$work/mixed120.toml" <<'PY'
import sys
t = open(sys.argv[1]).read(); i = t.index("[[joint]]")
open(sys.argv[3], "w").write(t[:i] + f'[arm]\nbase_sensor_gains = "{sys.argv[2]}"\n\n' + t[i:])
PY
"$bin/servo-run" "$work/mixed120.toml" --io sim --plant "$plants" -q 2> "$work/m120.err"
check '[[ $? == 2 ]] && grep -q "one loop has one rate" "$work/m120.err"' "base-sensor joints at 7 ms beside a 120 Hz joint: exit 2"

# 7. Bad selections.
"$bin/servo-run" "$work/six.toml" --joints j1,j9 --io sim --plant "$plants" -q 2> "$work/sel.err"
check '[[ $? == 2 ]] && grep -q "j9" "$work/sel.err"' "an unknown joint in --joints: exit 2"
"$bin/servo-run" "$work/six.toml" --joints j1,j1 --io sim --plant "$plants" -q 2> "$work/sel2.err"
check '[[ $? == 2 ]] && grep -q "named twice" "$work/sel2.err"' "a joint named twice: exit 2"
"$bin/servo-run" "$work/six.toml" --io sim --plant "$plants" --trajectory j7=step:1deg -q 2> "$work/sel3.err"
check '[[ $? == 2 ]] && grep -q "no joint \"j7\"" "$work/sel3.err"' "a trajectory for an unknown joint: exit 2"
"$bin/servo-run" "$work/six.toml" --io sim --plant "$plants" --duration 1s --as-fast-as-possible --log "$work/a.csv" \
  --svg "$work/a.svg" -q
check 'grep -q "position y j6" "$work/a.svg"' "--svg charts every joint"
exit $fail
