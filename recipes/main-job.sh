#!/usr/bin/env bash
# The main job on the bundled elbow-joint data (seed 000: Table 1 plants, Eq. 1 compensator):
# installs what is missing, builds, then
#   0. fit-plant: the plant set of the elbow from its four stepped-sine logs
#      (data/titan2/logs, one a posture), printed beside the paper's Table 1; every step
#      below works on these fitted plants;
#   1. nichols: Eq. 1's margins on all four plants, continuous and as it runs at the slave
#      arms' 120 Hz, against the paper's specs (gain margin >= 20 dB, phase margin near 90 deg:
#      >= 60 deg here);
#   2. qft-drive: the drive bound of Eq. 2, |Gc/(1+Gc P)| 5 deg <= 1000 counts (Fig. 10);
#   3. df-limitcycle: the friction limit cycles of Fig. 8 (stick-slip through compliance,
#      d = 1 mrad, the paper's eight stiction ratios) at 120 Hz, with the simulated true cycles;
#   4. design-comp: Eq. 1 checked as it runs and a synthesized design beside it, and the gain
#      file of the elbow joint written from Eq. 1;
#   5. servo-run: that gain file run in simulation on each plant, a 5 deg step with friction.
# Everything lands in out/main-job/ (or $1). Exit status: non-zero when a check fails.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/out/main-job}"
"$root/scripts/build.sh"
bin="${LOOPSMITH_BUILD_DIR:-$root/build}/bin"
data="$root/data/titan2"
mkdir -p "$out"

status=0
echo "== The elbow's plants from its sweep logs (fit-plant), beside Table 1"
"$bin/fit-plant" "$data"/logs/posture{1,2,3,4}_stepped.csv --name "plant 1" --name "plant 2" --name "plant 3" \
  --name "plant 4" -o "$out/fitted_plants.toml" --svg "$out/fit.svg" || status=$?
"$bin/fit-plant" "$data"/logs/posture{1,2,3,4}_stepped.csv --name "plant 1" --name "plant 2" --name "plant 3" \
  --name "plant 4" --table --reference "$data/elbow_plants.toml" || status=$?
plants="$out/fitted_plants.toml"
echo
echo "== Eq. 1 on the fitted plants, continuous loop (nichols)"
"$bin/nichols" "$plants" -c "$data/eq1_compensator.toml" \
  --svg "$out/nichols.svg" --csv "$out/nichols.csv" -o "$out/margins.txt" \
  --require-gm 20 --require-pm 60 || status=$?
cat "$out/margins.txt"
echo
echo "== Eq. 1 on the fitted plants, sampled at 120 Hz (Tustin compensator, ZOH plant)"
"$bin/nichols" "$plants" -c "$data/eq1_compensator.toml" --sample-rate 120 \
  --svg "$out/nichols_120hz.svg" -o "$out/margins_120hz.txt" \
  --require-gm 20 --require-pm 60 || status=$?
cat "$out/margins_120hz.txt"
"$bin/nichols" "$plants" -c "$data/eq1_compensator.toml" --sample-rate 120 --json \
  -o "$out/margins_120hz.json"
echo
echo "== Drive bound |Gc/(1+Gc P)| theta_max <= 1000 counts, theta_max = 5 deg (qft-drive)"
"$bin/qft-drive" "$plants" -c "$data/eq1_compensator.toml" --theta-max 5deg --limit 1000 \
  --sample-rate 120 --svg "$out/drive.svg" -o "$out/drive.txt" || status=$?
cat "$out/drive.txt"
"$bin/qft-drive" "$plants" -c "$data/eq1_compensator.toml" --theta-max 5deg --limit 1000 \
  --mu 3 --delta 6 --effort-bound --qft-svg "$out/qft.svg" -o "$out/qft.txt" || status=$?
echo
echo "== Friction limit cycles, d = 1 mrad, at 120 Hz: prediction and simulation (df-limitcycle)"
"$bin/df-limitcycle" "$plants" -c "$data/eq1_compensator.toml" --coulomb-deflection 0.001 \
  --sample-rate 120 --simulate --svg "$out/limit_cycles.svg" -o "$out/limit_cycles.txt" || status=$?
head -n 9 "$out/limit_cycles.txt"
echo "   ... (all four plants in $out/limit_cycles.txt)"
echo
echo "== A synthesized design beside Eq. 1 (design-comp, widest worst-case crossover)"
"$bin/design-comp" "$plants" --baseline "$data/eq1_compensator.toml" --sample-rate 120 \
  --json -o "$out/synthesized_gains.toml" --joint elbow > "$out/design.json" || status=$?
"$bin/design-comp" "$plants" --baseline "$data/eq1_compensator.toml" --sample-rate 120 \
  -q | sed -n '4,15p'
echo
echo "== The elbow's gain file from Eq. 1 (design-comp --from)"
"$bin/design-comp" "$plants" --from "$data/eq1_compensator.toml" --sample-rate 120 \
  -o "$out/gains.toml" --joint elbow | tail -n 9 || status=$?
echo
echo "== The gain file run on each plant: a 5 deg step, simulated with friction (servo-run)"
i=0
while IFS= read -r name; do
  i=$((i + 1))
  "$bin/servo-run" "$out/gains.toml" --io sim --plant "$plants" --plant-name "$name" \
    --trajectory step:5deg --duration 20s --as-fast-as-possible --log "$out/run_plant$i.csv" -q || status=$?
  awk -F, -v name="$name" 'NR > 1 { if ($3 > peak) peak = $3; last = $3; r = $2 }
    END { printf "%-10s peak %.4f rad (%.1f %% over), final %.4f rad, reference %.4f rad\n", name, peak,
          100 * (peak - r) / r, last, r }' "$out/run_plant$i.csv"
done < <(sed -n 's/^name = "\(.*\)"/\1/p' "$plants")
echo
echo "main-job: results in $out: fitted_plants.toml, fit.svg, nichols.svg, nichols_120hz.svg, drive.svg, qft.svg, limit_cycles.svg,"
echo "          margins*.txt, drive.txt, qft.txt, limit_cycles.txt, design.json, gains.toml (Eq. 1),"
echo "          synthesized_gains.toml"
if ((status != 0)); then echo "main-job: a check FAILED" >&2; fi
exit $status
