#!/usr/bin/env bash
# [MFBS]'s Tables 1-3 beside ours: P + base sensor against PI on the simulated Titan II
# (tune-basesensor with no arguments: the bundled defaults, all five tasks, tuned). Prints the
# paper's RMS and maximum errors and improvement next to the simulation's, and the searched PI.
# The paper gives no table for the sines (its payload result is a figure: "substantially").
# Usage: recipes/basesensor-tables.sh [BIN_DIR] [OUT_DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${1:-${LOOPSMITH_BUILD_DIR:-$root/build}/bin}"
out="${2:-$root/out/basesensor}"
mkdir -p "$out"
"$bin/tune-basesensor" -q -g "$out/basesensor-gains.toml" -o "$out/report.txt"
grep '^#' "$out/report.txt"
echo
# The report's table has fixed columns: task (28), unit (4), then eight numbers.
awk '
  BEGIN {
    paper["triangle 1.5 deg"] = "Table 1  0.3671 0.7860  0.0861 0.3460   77%"
    paper["triangle 0.5 deg"] = "Table 2  0.1863 0.4480  0.0845 0.2520   54%"
    paper["circle 15 mm"]     = "Table 3  3.033  4.643   0.776  1.365    74%"
    paper["sine 1 deg, 210 N payload"] = "Fig. 7   (PI \"substantially degraded\")"
    paper["sine 1 deg"]       = "-"
    printf "%-27s %-4s | %-41s | %-15s %-15s %-15s %s\n", "task", "unit", "paper: PI rms max  BS rms max  impr", \
           "PI 75% rms max", "PI* rms max", "BS rms max", "impr"
  }
  /^#/ || /^task/ { next }
  {
    name = substr($0, 1, 28); sub(/ +$/, "", name)
    n = split(substr($0, 30), f, " ")
    printf "%-27s %-4s | %-41s | %6.4f %6.4f   %6.4f %6.4f   %6.4f %6.4f   %s\n", name, f[1], paper[name], \
           f[2], f[3], f[4], f[5], f[6], f[7], f[8]
  }' "$out/report.txt"
echo
echo "gains: $out/basesensor-gains.toml"
