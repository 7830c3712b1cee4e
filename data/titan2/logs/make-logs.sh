#!/usr/bin/env bash
# Makes the bundled sweep logs of the elbow joint with `sweep`: the swept-sine tests
# of [HDTS], section 3, rehearsed on the Table 1 plants as the 120 Hz slave rig would record
# them: 12-bit DAC counts (quantized, clipped), a 12-count valve null bias, resolver quantization
# (4096 counts a turn) and 0.3 mrad of position noise, each log with its own seed. Every log
# carries the command that made it in its `# made by:` line. Run from anywhere:
#   data/titan2/logs/make-logs.sh [BIN_DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bin="${1:-$here/../../../build/bin}"
bin="$(cd "$bin" && pwd)"
cd "$here"
plants=../elbow_plants.toml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The excitation: 30 steps, 2..150 rad/s, amplitude scheduled for 0.02 rad on plant 1 (the
# model an engineer has before the test), at most 1000 counts.
"$bin/sweep" plan --target-amplitude 20mrad --plant "$plants" -o plan_stepped.csv
"$bin/sweep" plan --kind chirp --amplitude 400 --duration 120s -o plan_chirp.csv
"$bin/sweep" plan --reference --amplitude 50mrad -o plan_reference.csv
for i in 1 2 3 4; do
  "$bin/sweep" sim plan_stepped.csv --plant "$plants" --plant-name "plant $i" --bias 12 --noise 0.3mrad --seed "$i" \
    -o "posture${i}_stepped.csv"
done
"$bin/sweep" sim plan_chirp.csv --plant "$plants" --plant-name "plant 1" --bias 12 --noise 0.3mrad --seed 11 \
  -o posture1_chirp.csv
"$bin/sweep" sim plan_reference.csv --plant "$plants" --plant-name "plant 2" --bias 12 --noise 0.3mrad --seed 12 \
  --kp 8000 -o posture2_closed_loop.csv
# The elbow as a hydraulic joint (sweep sim --rig hydraulic: plant 1 built as a valve, oil and an
# inertia with Karnopp friction at its defaults, 10 % and 15 % of the torque capacity), the
# stepped sine above, for fit-plant --hydraulic.
"$bin/sweep" sim plan_stepped.csv --plant "$plants" --plant-name "plant 1" --rig hydraulic --bias 12 --noise 0.3mrad \
  --seed 14 -o posture1_hydraulic.csv
# A sticky elbow (plant 1 with stick-slip friction through the compliance, d = 3 mrad, r = 4): a
# stepped sine at two levels, 250 and 750 counts, 11 frequencies each (two minutes), for
# fit-plant --friction; and the joint hunting at rest under the elbow's gain file from Eq. 1
# after a 5 deg step (servo-run on the simulated joint, its 12-bit resolver), for
# df-limitcycle --against.
"$bin/sweep" plan --levels 250,750 --steps 11 -o "$tmp/plan_levels.csv"
"$bin/sweep" sim "$tmp/plan_levels.csv" --plant "$plants" --plant-name "plant 1" --bias 12 --noise 0.3mrad --seed 13 \
  --coulomb-deflection 3mrad --stiction-ratio 4 -o posture1_friction_levels.csv
"$bin/design-comp" "$plants" --from ../eq1_compensator.toml --sample-rate 120 --joint elbow -o "$tmp/gains.toml" > /dev/null
"$bin/servo-run" "$tmp/gains.toml" --io sim --plant "$plants" --plant-name "plant 1" --trajectory step:5deg --duration 80s \
  --as-fast-as-possible --coulomb-deflection 3mrad --stiction-ratio 4 --log "$tmp/hunting.csv" -q
{
  echo "# the elbow hunting at rest, its columns t, r, y, u kept; the gain file: design-comp ../elbow_plants.toml"
  echo "# --from ../eq1_compensator.toml --sample-rate 120 --joint elbow -o gains.toml"
  echo "# made by: servo-run gains.toml --io sim --plant ../elbow_plants.toml --plant-name 'plant 1' --trajectory step:5deg --duration 80s --as-fast-as-possible --coulomb-deflection 3mrad --stiction-ratio 4 --log hunting.csv -q"
  cut -d, -f1-4 "$tmp/hunting.csv"
} > posture1_hunting.csv
