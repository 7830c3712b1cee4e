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
# The excitation: 30 steps, 2..150 rad/s, amplitude scheduled for 0.02 rad on plant 1 (the
# model an engineer has before the test), at most 1000 counts.
"$bin/sweep" plan --target-amplitude 0.02 --plant "$plants" -o plan_stepped.csv
"$bin/sweep" plan --kind chirp --amplitude 400 --duration 120 -o plan_chirp.csv
"$bin/sweep" plan --reference --amplitude 0.05 -o plan_reference.csv
for i in 1 2 3 4; do
  "$bin/sweep" sim plan_stepped.csv --plant "$plants" --plant-name "plant $i" --bias 12 --noise 3e-4 --seed "$i" \
    -o "posture${i}_stepped.csv"
done
"$bin/sweep" sim plan_chirp.csv --plant "$plants" --plant-name "plant 1" --bias 12 --noise 3e-4 --seed 11 \
  -o posture1_chirp.csv
"$bin/sweep" sim plan_reference.csv --plant "$plants" --plant-name "plant 2" --bias 12 --noise 3e-4 --seed 12 \
  --kp 8000 -o posture2_closed_loop.csv
