#!/usr/bin/env bash
# recipes/python-margins.py on the bundled data: Eq. 1 at 120 Hz meets GM 20 dB and PM 60 deg
# on the four Table 1 plants (worst 24.3 dB, 75.4 deg: exit 0) and not GM 25 dB (exit 1, naming
# plants 1 and 2, whose sampled GMs are 24.8 and 24.3 dB).
# usage: run_recipe_test.sh PYTHON3 MODULE_DIR SOURCE_DIR
set -uo pipefail
py=$1 mod=$2 src=$3
r="$src/recipes/python-margins.py"
P="$src/data/titan2/elbow_plants.toml" C="$src/data/titan2/eq1_compensator.toml"
out=$(PYTHONPATH="$mod" "$py" "$r" "$P" "$C"); st=$?
[[ $st == 0 && $out == "short: none" ]] || { echo "FAILED: GM 20 / PM 60: exit $st, $out"; exit 1; }
out=$(PYTHONPATH="$mod" "$py" "$r" "$P" "$C" 25 60); st=$?
[[ $st == 1 && $out == "short: plant 1, plant 2" ]] || { echo "FAILED: GM 25: exit $st, $out"; exit 1; }
echo "recipe: passes at GM 20 dB, fails at 25 dB naming plants 1 and 2"
