#!/usr/bin/env bash
# A tool stopped by a signal while it writes an output leaves no temporary file behind and no
# output in place: nichols writing a large --csv, stopped by each signal a tool can catch.
# usage: signal_cleanup_test.sh NICHOLS DATA_DIR
set -euo pipefail
set -m  # job control: a background job keeps SIGINT (a script's jobs otherwise ignore it)
nichols=$1
data=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
for i in $(seq 1 25); do
  sed "s/name = \"plant \([0-9]\)\"/name = \"p$i-\1\"/" "$data/titan2/elbow_plants.toml" | grep -v '^#'
done > "$dir/plants.toml"
fail=0
for sig in INT TERM HUP QUIT USR1; do
  mkdir "$dir/out"
  "$nichols" "$dir/plants.toml" --csv "$dir/out/curves.csv" --points 20000 > /dev/null 2>&1 &
  pid=$!
  # Wait for the temporary file to appear: the signal must come while it is being written.
  for _ in $(seq 1 1500); do
    if [[ -n "$(ls -A "$dir/out")" ]]; then break; fi
    sleep 0.01
  done
  if [[ -z "$(ls -A "$dir/out")" ]]; then
    echo "SIG$sig: no temporary file appeared while nichols ran"
    fail=1
  fi
  kill -s "$sig" "$pid" 2>/dev/null || true
  status=0
  wait "$pid" || status=$?
  left=$(ls -A "$dir/out")
  if [[ -n "$left" ]]; then
    echo "SIG$sig: left behind: $left"
    fail=1
  fi
  if ((status == 0)); then
    echo "SIG$sig: nichols exited 0 (it finished before the signal: the test proves nothing)"
    fail=1
  fi
  rm -rf "$dir/out"
done
exit $fail
