#!/usr/bin/env bash
# servo-run as a process: replay reproduces a simulated run's commands; SIGINT stops the loop
# with the log whole; SIGHUP refuses a bad gain file (the running gains stay) and switches to a
# good one.
set -uo pipefail
bin=$1 data=$2 gains=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAILED: $2"; fail=1; fi; }

# 1. Replay: the recorded measurements give the recorded commands.
"$bin/servo-run" "$gains" --io sim --plant "$data/titan2/elbow_plants.toml" --trajectory step:5deg \
  --duration 5s --as-fast-as-possible --log "$work/sim.csv" -q
"$bin/servo-run" "$gains" --io replay --log-in "$work/sim.csv" --log "$work/replay.csv" -q
check '[[ $(wc -l < "$work/sim.csv") == 601 ]]' "sim log has 600 rows"
check 'diff <(cut -d, -f1-5 "$work/sim.csv") <(cut -d, -f1-5 "$work/replay.csv") > /dev/null' "replay reproduces t,r,y,u,integral"
# ... and reports where the replayed joint ended: the log's last y, not 0 or null.
"$bin/servo-run" "$gains" --io replay --log-in "$work/sim.csv" --json -q > "$work/replay.json"
last_y=$(tail -1 "$work/sim.csv" | cut -d, -f3)
final=$(sed -n 's/.*"final_position_rad": \([^,]*\),.*/\1/p' "$work/replay.json")
check 'python3 -c "import sys; sys.exit(abs(float(\"$final\") - float(\"$last_y\")) > 1e-15 * max(1, abs(float(\"$last_y\"))))"' \
  "replay final_position_rad $final is the log's last y $last_y"
# A --duration longer than the log is refused; a shorter one replays a part.
"$bin/servo-run" "$gains" --io replay --log-in "$work/sim.csv" --duration 6s -q 2> "$work/long.err"
status=$?
check '[[ $status == 2 ]] && grep -q "longer than the replayed log" "$work/long.err"' "--duration past the log's end: exit 2 (got $status)"
"$bin/servo-run" "$gains" --io replay --log-in "$work/sim.csv" --duration 2s --log "$work/part.csv" -q
check '[[ $(wc -l < "$work/part.csv") == 241 ]]' "--duration 2s replays 240 periods"
# A log of another rate (t at 200 Hz, the gain file at 120 Hz) is refused, as is one with no t.
awk -F, 'BEGIN{OFS=","} NR==1{print; next} {$1=(NR-2)/200; print}' "$work/sim.csv" > "$work/fast.csv"
"$bin/servo-run" "$gains" --io replay --log-in "$work/fast.csv" -q 2> "$work/fast.err"
status=$?
check '[[ $status == 2 ]] && grep -q "fast.csv:1: the log.s period is 0.005 s (200 Hz), the gain file.s 0.00833333 s (120 Hz)" "$work/fast.err"' \
  "a 200 Hz log under a 120 Hz gain file: exit 2 (got $status: $(cat "$work/fast.err"))"
cut -d, -f2- "$work/sim.csv" > "$work/no_t.csv"
"$bin/servo-run" "$gains" --io replay --log-in "$work/no_t.csv" -q 2> "$work/no_t.err"
status=$?
check '[[ $status == 2 ]] && grep -q "time column" "$work/no_t.err"' "a log without t: exit 2 (got $status)"

# 2. SIGINT in real time: the loop stops, the ring is drained, the log is whole.
"$bin/servo-run" "$gains" --io sim --plant "$data/titan2/elbow_plants.toml" --duration 60s \
  --log "$work/rt.csv" --json -q > "$work/rt.json" &
pid=$!
sleep 1
kill -INT $pid
wait $pid
status=$?
check '[[ $status == 0 ]]' "exit 0 after SIGINT (got $status)"
periods=$(sed -n 's/.*"periods": \([0-9]*\),.*/\1/p' "$work/rt.json")
check '[[ -n "$periods" && $periods -gt 50 && $periods -lt 7200 ]]' "stopped early (periods $periods)"
check '[[ $(( $(wc -l < "$work/rt.csv") - 1 )) == "$periods" ]]' "every period logged ($periods)"
check 'grep -q "\"stopped_by_signal\": true" "$work/rt.json"' "stopped_by_signal"
check '[[ ! -e "$work/.rt.csv.tmp" ]]' "no temporary log left"

# 3. SIGHUP: a bad gain file is refused, a good one switched to.
cp "$gains" "$work/g.toml"
"$bin/servo-run" "$work/g.toml" --io sim --plant "$data/titan2/elbow_plants.toml" --duration 3s --json \
  > "$work/hup.json" 2> "$work/hup.err" &
pid=$!
sleep 0.5
echo "garbage = [" > "$work/g.toml"
kill -HUP $pid
sleep 0.5
cp "$gains" "$work/g.toml"
kill -HUP $pid
wait $pid
check 'grep -q "reload refused, the running gains stay" "$work/hup.err"' "bad reload refused"
check 'grep -q "gains reloaded" "$work/hup.err"' "good reload taken"
check 'grep -q "\"reloads\": 1" "$work/hup.json"' "one reload switched to"
check 'grep -q "\"faults\": 0" "$work/hup.json"' "no fault from the reloads"
exit $fail
