#!/usr/bin/env bash
# An output that is one of the inputs, or two outputs naming one file, is refused (exit 2) before
# any work, and the files stay as they were: by name, through a symbolic link, and for a log that
# is its own replay. Devices (/dev/null) and standard output may be named twice.
# usage: output_paths_test.sh BIN_DIR DATA_DIR GAINS
set -uo pipefail
bin=$1 data=$2 gains_src=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$data/titan2/elbow_plants.toml" "$work/p.toml"
cp "$data/titan2/eq1_compensator.toml" "$work/c.toml"
cp "$gains_src" "$work/gains.toml"
ln -s p.toml "$work/link.toml"
"$bin/servo-run" "$work/gains.toml" --io sim --plant "$work/p.toml" --duration 1s --as-fast-as-possible \
  --log "$work/run.csv" -q
before=$(cd "$work" && sha256sum p.toml c.toml gains.toml run.csv)
fail=0
expect() {  # STATUS PATTERN TOOL ARGS...: the exit status, and stderr matching PATTERN
  local want=$1 pattern=$2
  shift 2
  "$bin/$@" > "$work/.out" 2> "$work/.err"
  local st=$?
  if [[ $st != "$want" ]] || { [[ -n "$pattern" ]] && ! grep -Eq -- "$pattern" "$work/.err"; }; then
    echo "FAILED: $* -> exit $st (expected $want): $(head -n 1 "$work/.err")"
    fail=1
  fi
}
expect 2 "^nichols: --output .*p.toml is also this run's input \(plants .*p.toml\)" \
  nichols "$work/p.toml" -c "$work/c.toml" -o "$work/p.toml"
expect 2 "^nichols: --output .*link.toml is also this run's input" nichols "$work/p.toml" -c "$work/c.toml" -o "$work/link.toml"
expect 2 "^nichols: --output .*c.toml is also this run's input \(--compensator" \
  nichols "$work/p.toml" -c "$work/c.toml" -o "$work/c.toml"
expect 2 "^nichols: --csv and --svg both name .*out.x: two outputs cannot share one file" \
  nichols "$work/p.toml" --csv "$work/out.x" --svg "$work/out.x"
expect 2 "^servo-run: --log .*gains.toml is also this run's input" \
  servo-run "$work/gains.toml" --io sim --plant "$work/p.toml" --duration 1s --as-fast-as-possible --log "$work/gains.toml"
expect 2 "^servo-run: --log .*run.csv is also this run's input \(--log-in" \
  servo-run "$work/gains.toml" --io replay --log-in "$work/run.csv" --log "$work/run.csv"
expect 2 "^servo-run: --log .*run.csv is also this run's input \(--trajectory" \
  servo-run "$work/gains.toml" --io sim --plant "$work/p.toml" --trajectory "csv:$work/run.csv" --duration 1s \
  --as-fast-as-possible --log "$work/run.csv"
expect 2 "^sweep: --output .*p.toml is also this run's input" sweep sim "$data/titan2/logs/plan_stepped.csv" --plant "$work/p.toml" -o "$work/p.toml"
expect 0 "" nichols "$work/p.toml" -c "$work/c.toml" --csv /dev/null --svg /dev/null -o -
[[ ! -e "$work/out.x" ]] || { echo "FAILED: a refused run left out.x"; fail=1; }
after=$(cd "$work" && sha256sum p.toml c.toml gains.toml run.csv)
[[ "$before" == "$after" ]] || { echo "FAILED: an input changed"; fail=1; }
exit $fail
