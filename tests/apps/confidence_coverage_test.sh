#!/usr/bin/env bash
# Margins with error bars on logs with known truth: 50 seeded swept-sine tests of Table 1's
# plant 1 (sweep sim: 12-bit DAC and resolver, 12-count bias, 0.3 mrad noise), each fitted by
# fit-plant and checked by nichols and qft-drive --confidence 0.95: the intervals must contain
# the true plant's gain margin, phase margin and drive peak in as many seeds as a 95 % interval
# does (42 to 50 of 50: the binomial's 99.9 % region), and first order and Monte Carlo agree
# within 10 % of their width in every seed. Then the probabilistic checks' exit status.
set -uo pipefail
bin=$1 data=$2
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
plants="$data/titan2/elbow_plants.toml" comp="$data/titan2/eq1_compensator.toml"

"$bin/nichols" "$plants" -c "$comp" --json > "$work/truth_n.json"
"$bin/qft-drive" "$plants" -c "$comp" --json > "$work/truth_d.json"
for s in $(seq 1 50); do
  "$bin/sweep" sim "$data/titan2/logs/plan_stepped.csv" --plant "$plants" --plant-name "plant 1" --bias 12 --noise 0.3mrad \
    --seed "$s" -o "$work/log$s.csv" 2> /dev/null
  "$bin/fit-plant" "$work/log$s.csv" -o "$work/p$s.toml" 2> /dev/null
  "$bin/nichols" "$work/p$s.toml" -c "$comp" --confidence 0.95 --samples 1000 --seed "$s" --json > "$work/n$s.json"
  "$bin/qft-drive" "$work/p$s.toml" -c "$comp" --confidence 0.95 --samples 1000 --seed "$s" --json > "$work/d$s.json"
done
check "$py - \"$work\" <<'PY'
import json, sys
w = sys.argv[1]
tn = json.load(open(f'{w}/truth_n.json'))['plants'][0]; td = json.load(open(f'{w}/truth_d.json'))['plants'][0]
hits = {'GM': 0, 'PM': 0, 'drive': 0}; disagree = []
for s in range(1, 51):
    n = json.load(open(f'{w}/n{s}.json'))['plants'][0]['intervals']; d = json.load(open(f'{w}/d{s}.json'))['plants'][0]['interval']
    for key, iv, truth in (('GM', n['gain_margin_db'], tn['gain_margin_db']), ('PM', n['phase_margin_deg'], tn['phase_margin_deg']),
                           ('drive', d, td['peak_counts'])):
        hits[key] += iv['monte_carlo'][0] <= truth <= iv['monte_carlo'][1]
        if not (iv['compared'] and iv['agree']): disagree.append((s, key))
print('coverage of 50 seeds:', {k: f'{v / 50:.0%}' for k, v in hits.items()}, 'first order vs Monte Carlo disagree:', disagree)
sys.exit(0 if all(42 <= v <= 50 for v in hits.values()) and not disagree else 1)
PY" "the 95 % intervals cover the truth as often as 95 % intervals do, and the two methods agree"

# The checks: a requirement inside the interval fails, naming the probability; one below passes.
"$bin/nichols" "$work/p1.toml" -c "$comp" --confidence 0.95 --samples 2000 --json > "$work/one.json"
lo=$($py -c "import json; print(json.load(open('$work/one.json'))['plants'][0]['intervals']['gain_margin_db']['monte_carlo'][0])")
value=$($py -c "import json; print(json.load(open('$work/one.json'))['plants'][0]['gain_margin_db'])")
"$bin/nichols" "$work/p1.toml" -c "$comp" --confidence 0.95 --samples 2000 --require-gm "$value" > /dev/null 2> "$work/req.err"
status=$?
check '[[ $status == 1 ]] && grep -q "95 % lower bound .* (P(GM < .* dB) = 0\.[45]" "$work/req.err"' \
  "a required GM at the estimate fails with a probability near one half ($(cat "$work/req.err"))"
below=$($py -c "print($lo - 0.01)")
"$bin/nichols" "$work/p1.toml" -c "$comp" --confidence 0.95 --samples 2000 --require-gm "$below" > /dev/null
check '[[ $? == 0 ]]' "a required GM below the lower bound passes"
"$bin/nichols" "$work/p1.toml" -c "$comp" --require-gm "$value" > /dev/null 2>&1
check '[[ $? == 0 ]]' "without --confidence the estimate itself passes the same requirement"
"$bin/nichols" "$work/p1.toml" -c "$comp" --samples 100 > /dev/null 2> "$work/s.err"
check '[[ $? == 2 ]] && grep -q -- "--samples and --seed are for --confidence" "$work/s.err"' "--samples without --confidence: exit 2"
"$bin/nichols" "$work/p1.toml" -c "$comp" --confidence 1.5 > /dev/null 2> "$work/c.err"
status=$?
check '[[ $status == 2 ]] && grep -q -- "--confidence" "$work/c.err"' "--confidence 1.5: exit 2 naming the flag ($(cat "$work/c.err"))"
# df-limitcycle: the ratio-3 cycle's amplitude interval holds the check; lost or flipped cycles are events.
"$bin/df-limitcycle" "$work/p1.toml" -c "$comp" --ratios 3 --confidence 0.95 --samples 2000 --json > "$work/lc.json"
hi=$($py -c "import json; print(json.load(open('$work/lc.json'))['cases'][0]['limit_cycles'][0]['interval']['monte_carlo'][1])")
check "$py -c \"import json,sys; c=json.load(open('$work/lc.json'))['cases'][0]['limit_cycles'][0]; i=c['interval']; sys.exit(0 if i['compared'] and i['agree'] and i['monte_carlo'][0] < c['amplitude_rad'] < i['monte_carlo'][1] and c['events'] == [] else 1)\"" \
  "df-limitcycle --confidence: first order and Monte Carlo agree about the cycle's amplitude"
"$bin/df-limitcycle" "$work/p1.toml" -c "$comp" --ratios 3 --confidence 0.95 --samples 2000 \
  --require-max-amplitude "$($py -c "print($hi * 1e3 * 1.001)")mrad" > /dev/null
check '[[ $? == 0 ]]' "an amplitude limit above the upper bound passes"
"$bin/df-limitcycle" "$work/p1.toml" -c "$comp" --ratios 3 --confidence 0.95 --samples 2000 \
  --require-max-amplitude "$($py -c "print($hi * 1e3 * 0.99999)")mrad" > /dev/null 2> "$work/lc.err"
status=$?
check '[[ $status == 1 ]] && grep -q "95 % upper bound .* (P(A > " "$work/lc.err"' "an amplitude limit inside the interval fails, naming the probability"

# A plant without uncertainty (Table 1 as printed) is checked as it is and said to be exact.
"$bin/nichols" "$plants" -c "$comp" --confidence 0.95 > "$work/exact.txt"
check 'grep -q "plant 1 .*exact: the plant set gives no uncertainty" "$work/exact.txt"' "Table 1's plants are exact"
exit $fail
