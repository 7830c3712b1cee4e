#!/usr/bin/env bash
# The main job's chain itself, on tools already built (recipes/main-job.sh builds them first):
#   recipes/run-main-job.sh BIN_DIR OUT_DIR
#   0. fit-plant: the elbow's plant set from its four stepped-sine logs (data/titan2/logs, one
#      a posture), printed beside the paper's Table 1; every step below works on these plants;
#   1. nichols: Eq. 1's margins on all four plants, continuous and as it runs at the slave
#      arms' 120 Hz, against the paper's specs (gain margin >= 20 dB, phase margin near 90 deg:
#      >= 60 deg here);
#   2. qft-drive: the drive bound of Eq. 2, |Gc/(1+Gc P)| 5 deg <= 1000 counts (Fig. 10);
#   3. df-limitcycle: the friction limit cycles of Fig. 8 (stick-slip through compliance,
#      d = 1 mrad, the paper's eight stiction ratios) at 120 Hz, with the simulated true cycles;
#   4. design-comp: Eq. 1 checked as it runs and a synthesized design beside it, and the gain
#      file of the elbow joint written from Eq. 1;
#   5. servo-run: that gain file run in simulation on each plant, a 5 deg step with friction;
#   6. a sticky elbow (plant 1 with friction d = 3 mrad, r = 4): sweep analyze --diagnose of its
#      two-level sweep (the paper's reading: hysteresis-type), fit-plant --friction (d and r with
#      the plant, their deviations from 8 refits: --bootstrap), and df-limitcycle --against: the cycle those predict for the gain file as it
#      runs, against a log of the joint hunting under it (within 10 %); then --hunt: the friction
#      read back from that log through its resolver (a region), which must hold the sweep's;
#   7. tune-basesensor: fine motion ([MFBS]): the bundled P + base-sensor gains evaluated on a
#      Titan II built from the fitted plant 1, against PI by the paper's 75 % rule and a searched
#      PI on the paper's tasks: at least 30 % lower RMS error on every task, at rest.
# Ends with one summary table (every check, passed or FAILED) and writes report.html, one static
# page with every table and chart. Exit status: non-zero when a check fails.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$1"
out="$2"
data="$root/data/titan2"
mkdir -p "$out"
plants="$out/fitted_plants.toml"
comp="$data/eq1_compensator.toml"

status=0
checks=()
# to FILE CMD...: CMD with its standard output in FILE.
to() {
  local f=$1
  shift
  "$@" > "$f"
}
# check STEP WHAT CMD...: runs CMD, records the outcome for the summary.
check() {
  local step=$1 what=$2
  shift 2
  local rc=0
  "$@" || rc=$?
  if ((rc == 0)); then checks+=("$step|$what|passed"); else checks+=("$step|$what|FAILED (exit $rc)"); status=1; fi
}

echo "== The elbow's plants from its sweep logs (fit-plant), beside Table 1"
logs=("$data"/logs/posture{1,2,3,4}_stepped.csv)
names=(--name "plant 1" --name "plant 2" --name "plant 3" --name "plant 4")
check fit-plant "4 plants fitted from the sweep logs" \
  "$bin/fit-plant" "${logs[@]}" "${names[@]}" -o "$plants" --svg "$out/fit.svg"
check fit-plant "table beside Table 1" \
  "$bin/fit-plant" "${logs[@]}" "${names[@]}" --table --reference "$data/elbow_plants.toml" -o "$out/fit_table.txt"
cat "$out/fit_table.txt"
echo
echo "== Eq. 1 on the fitted plants, continuous loop (nichols)"
check nichols "GM >= 20 dB, PM >= 60 deg, continuous" \
  "$bin/nichols" "$plants" -c "$comp" --svg "$out/nichols.svg" --csv "$out/nichols.csv" -o "$out/margins.txt" \
  --require-gm 20 --require-pm 60
cat "$out/margins.txt"
echo
echo "== Eq. 1 on the fitted plants, sampled at 120 Hz (Tustin compensator, ZOH plant)"
check nichols "GM >= 20 dB, PM >= 60 deg, at 120 Hz" \
  "$bin/nichols" "$plants" -c "$comp" --sample-rate 120 --svg "$out/nichols_120hz.svg" -o "$out/margins_120hz.txt" \
  --require-gm 20 --require-pm 60
cat "$out/margins_120hz.txt"
"$bin/nichols" "$plants" -c "$comp" --sample-rate 120 --json -o "$out/margins_120hz.json"
echo
echo "== Drive bound |Gc/(1+Gc P)| theta_max <= 1000 counts, theta_max = 5 deg (qft-drive)"
check qft-drive "drive peak <= 1000 counts for 5 deg, at 120 Hz" \
  "$bin/qft-drive" "$plants" -c "$comp" --theta-max 5deg --limit 1000 --sample-rate 120 --svg "$out/drive.svg" \
  -o "$out/drive.txt"
cat "$out/drive.txt"
check qft-drive "QFT bounds: mu 3 dB, delta 6 dB, effort" \
  "$bin/qft-drive" "$plants" -c "$comp" --theta-max 5deg --limit 1000 --mu 3 --delta 6 --effort-bound \
  --qft-svg "$out/qft.svg" -o "$out/qft.txt"
echo
echo "== Friction limit cycles, d = 1 mrad, at 120 Hz: prediction and simulation (df-limitcycle)"
check df-limitcycle "friction family predicted and simulated" \
  "$bin/df-limitcycle" "$plants" -c "$comp" --coulomb-deflection 1mrad --sample-rate 120 --simulate \
  --svg "$out/limit_cycles.svg" -o "$out/limit_cycles.txt"
head -n 9 "$out/limit_cycles.txt"
echo "   ... (all four plants in $out/limit_cycles.txt)"
echo
echo "== A synthesized design beside Eq. 1 (design-comp, widest worst-case crossover)"
check design-comp "synthesized design meets the specs" to "$out/design.json" \
  "$bin/design-comp" "$plants" --baseline "$comp" --sample-rate 120 --json -o "$out/synthesized_gains.toml" \
  --joint elbow
"$bin/design-comp" "$plants" --baseline "$comp" --sample-rate 120 -q > "$out/design.txt" 2>/dev/null
sed -n '4,15p' "$out/design.txt"
echo
echo "== The elbow's gain file from Eq. 1 (design-comp --from)"
check design-comp "Eq. 1 as it runs at 120 Hz, gain file written" to "$out/gains.txt" \
  "$bin/design-comp" "$plants" --from "$comp" --sample-rate 120 -o "$out/gains.toml" --joint elbow
tail -n 9 "$out/gains.txt"
echo
echo "== The gain file run on each plant: a 5 deg step, simulated with friction (servo-run)"
: > "$out/servo.txt"
i=0
while IFS= read -r name; do
  i=$((i + 1))
  check servo-run "$name: 5 deg step, 20 s, friction" \
    "$bin/servo-run" "$out/gains.toml" --io sim --plant "$plants" --plant-name "$name" --trajectory step:5deg \
    --duration 20s --as-fast-as-possible --log "$out/run_plant$i.csv" --svg "$out/run_plant$i.svg" -q
  awk -F, -v name="$name" 'NR > 1 { if ($3 > peak) peak = $3; last = $3; r = $2 }
    END { printf "%-10s peak %.4f rad (%.1f %% over), final %.4f rad, reference %.4f rad\n", name, peak,
          100 * (peak - r) / r, last, r }' "$out/run_plant$i.csv" | tee -a "$out/servo.txt"
done < <(sed -n 's/^name = "\(.*\)"/\1/p' "$plants")
echo

echo "== A sticky elbow: friction from its sweep at two levels (fit-plant --friction), its cycle against a hunting log"
flog="$data/logs/posture1_friction_levels.csv"
"$bin/sweep" analyze "$flog" --diagnose > "$out/friction_levels.txt"
"$bin/sweep" analyze "$flog" --svg "$out/friction_levels.svg" -o "$out/friction_levels_frf.csv"
cat "$out/friction_levels.txt"
# Its standard deviations from 8 refits of logs simulated from the fit (--bootstrap): the
# curvature's are a quarter to a tenth of the estimates' scatter on logs like this one.
check fit-plant "friction fitted with the plant from two levels" \
  "$bin/fit-plant" --friction --bootstrap 8 "$flog" --name "plant 1" -o "$out/sticky_plant.toml"
"$bin/fit-plant" --friction "$flog" --name "plant 1" --table --reference "$data/sticky_elbow.toml" -o "$out/friction_fit.txt" \
  2> /dev/null
cat "$out/friction_fit.txt"
check df-limitcycle "predicted cycle = the hunting log's, 10 %" \
  "$bin/df-limitcycle" "$out/sticky_plant.toml" -c "$out/gains.toml" --against "$data/logs/posture1_hunting.csv" \
  --resolver-bits 12 -o "$out/friction_cycle.txt"
cat "$out/friction_cycle.txt"
check df-limitcycle "the sweep's friction = the hunting log's" \
  "$bin/df-limitcycle" "$out/sticky_plant.toml" -c "$out/gains.toml" --hunt "$data/logs/posture1_hunting.csv" \
  --resolver-bits 12 -o "$out/friction_hunt.txt"
cat "$out/friction_hunt.txt"
echo

echo "== Fine motion: P + base sensor against PI on a Titan II built from the fitted plant 1 (tune-basesensor)"
check tune-basesensor "P + base sensor >= 30 % below the rule PI, every task" \
  "$bin/tune-basesensor" --plant "$plants" --plant-name "plant 1" --evaluate "$data/basesensor-gains.toml" \
  --require-improvement 0.30 -o "$out/basesensor.txt"
cat "$out/basesensor.txt"
echo

# ---- summary -------------------------------------------------------------------------------
{
  printf '%-16s  %-53s  %s\n' step check result
  for c in "${checks[@]}"; do IFS='|' read -r s w r <<<"$c"; printf '%-16s  %-53s  %s\n' "$s" "$w" "$r"; done
} > "$out/summary.txt"
echo "== Summary"
cat "$out/summary.txt"

# ---- report --------------------------------------------------------------------------------
esc() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' "$@"; }  # FILE, or standard input
pre() { [[ -f "$out/$1" ]] && { echo "<pre>"; esc "$out/$1"; echo "</pre>"; }; }
fig() { [[ -f "$out/$1" ]] && echo "<figure><img src=\"$1\" alt=\"$2\"><figcaption>$2</figcaption></figure>"; }
{
  cat <<'HTML'
<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>loopsmith: the elbow joint, from sweep logs to a running gain file</title>
<style>
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; margin: 0 auto; max-width: 1100px; padding: 0 16px 40px;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.5em; margin-top: 24px; } h2 { font-size: 1.2em; margin-top: 32px; border-bottom: 1px solid #ccc; }
pre { background: #f6f6f6; padding: 8px; overflow-x: auto; font-size: 12px; max-width: 100%; box-sizing: border-box; }
figure { margin: 12px 0; } img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #555; }
table { border-collapse: collapse; font-size: 0.9em; } td, th { border: 1px solid #ccc; padding: 3px 8px; text-align: left; }
.failed { color: #b00; font-weight: bold; } .passed { color: #070; }
</style></head><body>
<h1>The elbow joint of the Titan II, from sweep logs to a running gain file</h1>
<p>[HDTS] (joint servo design): the four plants of the elbow fitted from its swept-sine logs, the Eq. 1
compensator checked on all of them, continuous and as it runs at 120 Hz, its friction limit cycles and
drive bound, a synthesized design beside it, and the gain file run in simulation; then [MFBS]'s
base-sensor fine-motion control evaluated on an arm built from the fitted plant. Made by
<code>recipes/main-job.sh</code>.</p>
<h2>Summary</h2>
<table><tr><th>step</th><th>check</th><th>result</th></tr>
HTML
  for c in "${checks[@]}"; do
    IFS='|' read -r s w r <<<"$c"
    cls=passed; [[ "$r" == passed ]] || cls=failed
    printf '<tr><td>%s</td><td>%s</td><td class="%s">%s</td></tr>\n' "$s" "$(printf '%s' "$w" | esc)" "$cls" "$r"
  done
  echo "</table>"
  echo "<h2>1. Plants from the sweep logs (fit-plant), beside Table 1</h2>"
  pre fit_table.txt
  fig fit.svg "Bode: the logs' frequency responses (markers) and the fitted ZOH models (lines)"
  echo "<h2>2. Margins of Eq. 1 (nichols)</h2>"
  echo "<p>Continuous loop:</p>"; pre margins.txt
  echo "<p>As it runs at 120 Hz (Tustin compensator, ZOH plant):</p>"; pre margins_120hz.txt
  fig nichols.svg "Nichols chart, continuous loop, with the margins"
  fig nichols_120hz.svg "Nichols chart at 120 Hz"
  echo "<h2>3. Friction limit cycles (df-limitcycle)</h2>"
  pre limit_cycles.txt
  fig limit_cycles.svg "Nichols chart with the -1/N curves of stick-slip through compliance"
  echo "<h2>4. Drive bound (qft-drive)</h2>"
  pre drive.txt
  fig drive.svg "Drive signal |Gc/(1+Gc P)| theta_max against the 1000-count limit"
  pre qft.txt
  fig qft.svg "QFT bounds and templates"
  echo "<h2>5. Design (design-comp)</h2>"
  pre design.txt
  pre gains.txt
  echo "<h2>6. The gain file run on each plant (servo-run, simulation)</h2>"
  pre servo.txt
  for f in "$out"/run_plant*.svg; do [[ -f "$f" ]] && fig "$(basename "$f")" "Step response: $(basename "$f" .svg)"; done
  echo "<h2>7. A sticky elbow: friction from the logs, and the cycle it will have</h2>"
  echo "<p>Plant 1 with stick-slip friction (d = 3 mrad, r = 4), swept at 250 and 750 counts: the response"
  echo "changes with the level as [HDTS] read it (the phase lags more at the lower level: hysteresis-type),"
  echo "the harmonics stand above the noise (the distortion, in the frequency response's CSV), and"
  echo "fit-plant --friction fits d and r with the plant. The cycle predicted from them for the gain file as it"
  echo "runs, against a log of the same joint hunting at rest (servo-run); then the friction read back from that"
  echo "log (df-limitcycle --hunt: through its resolver, a region), which must hold the sweep's:</p>"
  pre friction_levels.txt
  fig friction_levels.svg "Bode: the frequency response at each level"
  pre friction_fit.txt
  pre friction_cycle.txt
  pre friction_hunt.txt
  echo "<h2>8. Fine motion: P + base sensor against PI (tune-basesensor, [MFBS])</h2>"
  echo "<p>The bundled base-sensor gains on a simulated Titan II whose joints are built from the fitted plant 1;"
  echo "the paper's Tables 1-3 give 77 %, 54 % and 74 % (recipes/basesensor-tables.sh prints them side by side).</p>"
  pre basesensor.txt
  echo "</body></html>"
} > "$out/report.html.tmp" && mv "$out/report.html.tmp" "$out/report.html"

echo
echo "main-job: results in $out; the report is $out/report.html"
if ((status != 0)); then echo "main-job: a check FAILED" >&2; fi
exit $status
