#!/usr/bin/env bash
# The main job on the bundled elbow-joint data (seed 000: Table 1 plants, Eq. 1 compensator):
# installs what is missing, builds, and checks Eq. 1 on all four plants, continuous and as it
# runs at the slave arms' 120 Hz, against the paper's specs (gain margin >= 20 dB, phase
# margin near 90 deg: >= 60 deg here). Everything lands in out/main-job/ (or $1).
# Exit status: non-zero when a check fails.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/out/main-job}"
"$root/scripts/build.sh"
bin="${LOOPSMITH_BUILD_DIR:-$root/build}/bin"
data="$root/data/titan2"
mkdir -p "$out"

status=0
echo "== Eq. 1 on Table 1, continuous loop (nichols)"
"$bin/nichols" "$data/elbow_plants.toml" -c "$data/eq1_compensator.toml" \
  --svg "$out/nichols.svg" --csv "$out/nichols.csv" -o "$out/margins.txt" \
  --require-gm 20 --require-pm 60 || status=$?
cat "$out/margins.txt"
echo
echo "== Eq. 1 on Table 1, sampled at 120 Hz (Tustin compensator, ZOH plant)"
"$bin/nichols" "$data/elbow_plants.toml" -c "$data/eq1_compensator.toml" --sample-rate 120 \
  --svg "$out/nichols_120hz.svg" -o "$out/margins_120hz.txt" \
  --require-gm 20 --require-pm 60 || status=$?
cat "$out/margins_120hz.txt"
"$bin/nichols" "$data/elbow_plants.toml" -c "$data/eq1_compensator.toml" --sample-rate 120 --json \
  -o "$out/margins_120hz.json"
echo
echo "main-job: charts and tables in $out (nichols.svg, nichols_120hz.svg, margins*.txt, margins_120hz.json)"
if ((status != 0)); then echo "main-job: a check FAILED" >&2; fi
exit $status
