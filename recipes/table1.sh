#!/usr/bin/env bash
# Table 1 of [HDTS] from the bundled sweep logs: fit K / (a s^3 + b s^2 + s) to each
# posture's stepped-sine log (data/titan2/logs, made by sweep sim from the paper's plants) and
# print the fitted coefficients beside the paper's, with the differences in K, wn and zeta.
# Also fits the chirp and the closed-loop logs. Usage: recipes/table1.sh [BIN_DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${1:-${LOOPSMITH_BUILD_DIR:-$root/build}/bin}"
logs="$root/data/titan2/logs"
plants="$root/data/titan2/elbow_plants.toml"
echo "== Table 1 from the stepped-sine logs (fit: ZOH model, time domain)"
"$bin/fit-plant" "$logs"/posture{1,2,3,4}_stepped.csv --name "plant 1" --name "plant 2" --name "plant 3" \
  --name "plant 4" --table --reference "$plants"
echo
echo "== Plant 1 from a chirp, plant 2 from a closed-loop test (kp = 8000 counts/rad)"
"$bin/fit-plant" "$logs/posture1_chirp.csv" "$logs/posture2_closed_loop.csv" --name "chirp" --name "closed" --table
