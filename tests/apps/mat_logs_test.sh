#!/usr/bin/env bash
# Logs from MATLAB files through the tools: a bundled log CSV written as a v5 and as a v7.3
# MAT-file (by tests/tools/csv_to_mat, through libmatio) gives the same fit-plant plant set, the
# same sweep analyze response and the same servo-run replay as the CSV itself; a column that is
# not in the MAT-file is exit 2 naming the file and listing its variables.
# usage: mat_logs_test.sh BIN_DIR CSV_TO_MAT DATA_DIR GAINS
set -uo pipefail
bin=$1 conv=$2 data=$3 gains=$4
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail=0
csv="$data/titan2/logs/posture1_stepped.csv"
cp "$csv" "$dir/log.csv"
# What names the source differs (the file's name); every figure must not.
strip() { grep -v '^source = \|^# \|made by' "$1"; }
"$bin/fit-plant" "$dir/log.csv" --name p -o "$dir/csv.toml" || fail=1
"$bin/sweep" analyze "$dir/log.csv" -o "$dir/csv_frf.csv" || fail=1
"$bin/servo-run" "$gains" --io replay --log-in "$dir/log.csv" --log "$dir/csv_run.csv" -q || fail=1
for v in v5 v73; do
  "$conv" "$dir/log.csv" "$dir/log_$v.mat" "$v" || { echo "FAILED: csv_to_mat $v"; fail=1; continue; }
  "$bin/fit-plant" "$dir/log_$v.mat" --name p -o "$dir/$v.toml" || { echo "FAILED: fit-plant on $v"; fail=1; }
  diff <(strip "$dir/csv.toml") <(strip "$dir/$v.toml") > /dev/null || { echo "FAILED: fit-plant $v differs from CSV"; diff <(strip "$dir/csv.toml") <(strip "$dir/$v.toml") | head; fail=1; }
  "$bin/sweep" analyze "$dir/log_$v.mat" -o "$dir/${v}_frf.csv" || { echo "FAILED: sweep analyze on $v"; fail=1; }
  diff <(strip "$dir/csv_frf.csv") <(strip "$dir/${v}_frf.csv") > /dev/null || { echo "FAILED: sweep analyze $v differs from CSV"; fail=1; }
  "$bin/servo-run" "$gains" --io replay --log-in "$dir/log_$v.mat" --log "$dir/${v}_run.csv" -q || { echo "FAILED: servo-run replay of $v"; fail=1; }
  cmp -s "$dir/csv_run.csv" "$dir/${v}_run.csv" || { echo "FAILED: servo-run replay of $v differs from CSV"; fail=1; }
  "$bin/fit-plant" "$dir/log_$v.mat" --input-col command -o "$dir/x.toml" 2> "$dir/err"
  st=$?
  if [[ $st != 2 ]] || ! grep -q "^fit-plant: .*log_$v.mat.*no column \`command\`.*the columns are: t, u, y" "$dir/err"; then
    echo "FAILED: a missing MAT variable: exit $st, $(head -n 1 "$dir/err")"; fail=1
  fi
  [[ ! -e "$dir/x.toml" ]] || { echo "FAILED: a refused run wrote its output"; fail=1; }
done
[[ $fail == 0 ]] && echo "MAT v5 and v7.3 logs: the same fit, response and replay as the CSV"
exit $fail
