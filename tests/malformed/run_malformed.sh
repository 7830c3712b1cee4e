#!/usr/bin/env bash
# The corpus of malformed inputs, through every tool that reads them: each must exit 2
# with `tool: FILE...` on stderr (naming the file, and its line where one applies), not crash,
# not hang, and leave no output file behind.
set -uo pipefail
bin=$1 data=$2 gains_ok=$3 group=${4:-all}  # analysis, files, chain, logs, flags or all (ctest runs them apart)
[[ $group =~ ^(all|analysis|files|chain|logs|flags)$ ]] || { echo "unknown group $group"; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
in="$work/in"
mkdir -p "$in"
P="$data/titan2/elbow_plants.toml"
C="$data/titan2/eq1_compensator.toml"

# ---- plant sets ------------------------------------------------------------------------------
w() { printf '%b' "$2" > "$in/$1"; }
w p01_empty.toml ''
w p02_only_comment.toml '# nothing here\n'
w p03_truncated.toml '[[plant]]\nname = "a"\nnum = [0.0005'
w p04_num_string.toml '[[plant]]\nnum = "0.0005"\nden = [1.0, 1.0, 0.0]\n'
w p05_num_bool.toml '[[plant]]\nnum = [true]\nden = [1.0, 1.0, 0.0]\n'
w p06_nan.toml '[[plant]]\nnum = [nan]\nden = [1.0, 1.0, 0.0]\n'
w p07_inf.toml '[[plant]]\nnum = [1.0]\nden = [inf, 1.0, 0.0]\n'
w p08_huge.toml '[[plant]]\nnum = [1e999]\nden = [1.0, 1.0, 0.0]\n'
w p09_duplicate_key.toml '[[plant]]\nnum = [1.0]\nnum = [2.0]\nden = [1.0, 1.0, 0.0]\n'
w p10_garbage.toml '\x00\x01\x02\xff\xfe\x80\x81PK\x03\x04\x00\x00garbage\x7f\x00'
head -c 1000000 /dev/zero | tr '\0' 'x' > "$in/p11_long_line.toml"
w p12_non_utf8_name.toml '[[plant]]\nname = "\xff\xfe\xfd"\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\n'
w p13_no_den.toml '[[plant]]\nname = "a"\nnum = [1.0]\n'
w p14_no_num.toml '[[plant]]\nname = "a"\nden = [1.0, 1.0, 0.0]\n'
w p15_zero_leading.toml '[[plant]]\nnum = [1.0]\nden = [0.0, 1.0, 0.0]\n'
w p16_improper.toml '[[plant]]\nnum = [1.0, 2.0, 3.0]\nden = [1.0, 1.0]\n'
w p17_empty_array.toml '[[plant]]\nnum = []\nden = [1.0, 1.0, 0.0]\n'
w p18_plant_scalar.toml 'plant = 3\n'
w p19_plant_table.toml '[plant]\nnum = [1.0]\nden = [1.0, 0.0]\n'
w p20_den_zero.toml '[[plant]]\nnum = [1.0]\nden = [0.0]\n'
w p21_unclosed.toml '[[plant]\nnum = [1.0]\nden = [1.0, 0.0]\n'
w p22_crlf_error.toml '[[plant]]\r\nnum = [1.0]\r\nden = [1.0, "x"]\r\n'
w p23_wrong_units.toml '[[plant]]\nnum = [1.0]\nden = ["5deg", 1.0, 0.0]\n'
w s13_static_plant.toml '[[plant]]\nname = "static"\nnum = [1.0]\nden = [1.0]\n'
w p24_reference_poles_bad.toml '[[plant]]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\nreference_poles = [[1.0]]\n'
w p25_delay_negative.toml '[[plant]]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\ndelay_s = -0.01\n'
w p26_delay_with_unit.toml '[[plant]]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\ndelay_s = "10ms"\n'
w p27_delay_misspelled.toml '[[plant]]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\ndelay = 0.01\n'
# ---- compensators ----------------------------------------------------------------------------
w c01_empty.toml ''
w c02_mixed.toml '[compensator]\ngain = 1.0\nnum = [1.0]\nden = [1.0, 1.0]\n'
w c03_negative_corner.toml '[compensator]\ngain = 1e4\nzeros_rad_s = [-0.2]\npoles_rad_s = [0.06, 15.0]\n'
w c04_gain_string.toml '[compensator]\ngain = "big"\n'
w c05_improper.toml '[compensator]\ngain = 1.0\nzeros_rad_s = [1.0, 2.0]\npoles_rad_s = [3.0]\n'
w c06_nan_ki.toml '[compensator]\ngain = 1e4\nzeros_rad_s = [0.2]\npoles_rad_s = [0.06, 15.0]\nki = nan\n'
w c07_garbage.toml '\xde\xad\xbe\xef\x00\x00\x00\x01'
w c08_scalar.toml 'compensator = 3\n'
w c09_truncated.toml '[compensator]\ngain = 10000.0\nzeros_rad_s = [0.2'
w c10_delay_negative.toml '[compensator]\ngain = 1e4\nzeros_rad_s = [0.2]\npoles_rad_s = [0.06, 15.0]\ndelay_s = -1e-3\n'
w c11_delay_bool.toml '[compensator]\ngain = 1e4\nzeros_rad_s = [0.2]\npoles_rad_s = [0.06, 15.0]\ndelay_s = true\n'
# ---- gain files (servo-run) --------------------------------------------------------------------
G='format = "loopsmith-gains"\nversion = 1\n[[joint]]\nname = "x"\nsample_rate_hz = 120\n[joint.compensator]\ngain = 1.0\n[joint.discrete]\nmethod = "tustin"\n'
R='[joint.runtime]\noutput_limit_counts = 2047\nintegral_limit_counts = 0\n'
w g01_wrong_format.toml 'format = "gains"\nversion = 1\n'
w g02_version.toml 'format = "loopsmith-gains"\nversion = 2\n'
w g03_unstable.toml "${G}sections = [[1, 0, 0, -1.5, 1.2]]\n${R}"
w g04_short_section.toml "${G}sections = [[1, 0, 0, 0]]\n${R}"
w g05_no_runtime.toml "${G}sections = [[1, 0, 0, 0, 0]]\n"
w g06_negative_rate.toml 'format = "loopsmith-gains"\nversion = 1\n[[joint]]\nname = "x"\nsample_rate_hz = -120\n'
w g07_garbage.toml '\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR'
w g08_duplicate_joint.toml "${G}sections = [[1, 0, 0, 0, 0]]\n${R}[[joint]]\nname = \"x\"\nsample_rate_hz = 120\n[joint.compensator]\ngain = 1.0\n[joint.discrete]\nmethod = \"tustin\"\nsections = [[1, 0, 0, 0, 0]]\n${R}"
w g09_bad_method.toml "${G/tustin/bilinear}sections = [[1, 0, 0, 0, 0]]\n${R}"
w g10_nan_section.toml "${G}sections = [[nan, 0, 0, 0, 0]]\n${R}"
w g11_compute_delay_2.toml "${G}sections = [[1, 0, 0, 0, 0]]\n${R}compute_delay_samples = 2\n"
w g12_compute_delay_float.toml "${G}sections = [[1, 0, 0, 0, 0]]\n${R}compute_delay_samples = 1.0\n"
w g13_compensator_delay.toml "${G/gain = 1.0/gain = 1.0\\ndelay_s = 0.002}sections = [[1, 0, 0, 0, 0]]\n${R}"
# ---- base-sensor gain files (tune-basesensor --evaluate) ---------------------------------------
B='format = "loopsmith-basesensor-gains"\nversion = 1\nsample_time_s = 0.007\n'
J='[[joint]]\nK_p = 1.0\nK_ff = 1.0\nK_int = 0.0\n'
w b01_empty.toml ''
w b02_wrong_format.toml 'format = "loopsmith-gains"\nversion = 1\n'
w b03_no_tuning.toml "${B}${J}${J}${J}"
w b04_zero_kp.toml "${B}[tuning]\nK_p = 0\nK_ff = 1\nK_int = 1\n${J}${J}${J}"
w b05_two_joints.toml "${B}[tuning]\nK_p = 1\nK_ff = 1\nK_int = 1\n${J}${J}"
w b06_nan.toml "${B}[tuning]\nK_p = nan\nK_ff = 1\nK_int = 1\n${J}${J}${J}"
w b07_period.toml 'format = "loopsmith-basesensor-gains"\nversion = 1\nsample_time_s = 0.01\n[tuning]\nK_p = 1\nK_ff = 1\nK_int = 1\n'"${J}${J}${J}"
w b08_garbage.toml '\x00\xff\x10garbage'
w b09_string_gain.toml "${B}[tuning]\nK_p = \"1\"\nK_ff = 1\nK_int = 1\n${J}${J}${J}"
w b10_unknown_tuning_key.toml "${B}[tuning]\nK_p = 1\nK_ff = 1\nK_int = 1\nK_d = 1\n${J}${J}${J}"
w b11_unknown_root_key.toml "${B}integral_limit = 100\n[tuning]\nK_p = 1\nK_ff = 1\nK_int = 1\n${J}${J}${J}"
# ---- logs (servo-run --io replay) ------------------------------------------------------------
w l01_empty.csv ''
w l02_header_only.csv 't,r,y,u\n'
w l03_non_numeric.csv 't,r,y\n0,0,0\n0.01,0,abc\n'
w l04_missing_column.csv 't,r,pos\n0,0,0\n'
w l05_nan.csv 't,r,y\n0,0,nan\n'
w l06_ragged.csv 't,r,y\n0,0,0\n0.01,0\n'
w l07_garbage.csv '\x00\xff\x00\xffbinary'
head -c 500000 /dev/zero | tr '\0' '9' > "$in/l08_long_line.csv"
w l09_empty_field.csv 't,r,y\n0,,0\n'
# MAT-files by their content (the name does not matter): a v5 header over garbage, one cut in
# its first variable's tag, and a v7.3 header over a file that is no HDF5.
mathead() { printf '%-116s' "MATLAB $1 MAT-file, Platform: GLNXA64, Created on: Wed Dec 16 2026"; }
{ mathead 5.0; printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x01IM\x0e\x00\x00\x00\x30\x00\x00'; } > "$in/l10_mat_cut_tag.csv"
{ mathead 5.0; printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x01IM\x0e\x00\x00\x00\xff\xff\xff\x7f\x06\x00\x00\x00\x08\x00\x00\x00'; } > "$in/l11_mat_huge_size.csv"
{ mathead 5.0; printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x01IM'; } > "$in/l12_mat_no_variable.csv"
{ mathead 7.3; head -c 600 /dev/zero; } > "$in/l13_mat73_not_hdf5.csv"
{ mathead 5.0; printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x01IM'; LC_ALL=C awk 'BEGIN { srand(7); for (i = 0; i < 2000; i++) printf "%c", int(rand() * 256) }'; } > "$in/l14_mat_random_body.csv"
# ---- sweep logs (sweep analyze, fit-plant) ---------------------------------------------------
rows() {  # N [k_bad replacement-line]: a t,u,y log of N rows at 100 Hz
  local n=$1 bad=${2:--1} line=${3:-}
  echo "t,u,y"
  for ((k = 0; k < n; k++)); do
    if ((k == bad)); then echo "$line"; else printf '%d.%02d,%d,0.00%d\n' $((k / 100)) $((k % 100)) $(((k * 37) % 400 - 200)) "$k"; fi
  done
}
rows 100 50 "0.2,10,0.1" > "$in/s01_time_back.csv"
rows 100 50 "0.505,10,0.1" > "$in/s02_time_jump.csv"
w s03_single_row.csv 't,u,y\n0,1,0\n'
rows 10 > "$in/s04_short.csv"
{ echo "t,u,y"; for ((k = 0; k < 100; k++)); do echo "$k.0,7,0"; done; } > "$in/s05_constant.csv"
rows 100 30 "0.3,inf,0" > "$in/s06_inf.csv"
rows 100 30 "0.3,1e400,0" > "$in/s07_huge.csv"
w s08_empty_header_name.csv 't,,y\n0,1,0\n'
rows 100 | sed 's/^t,u,y$/t,u,pos/' > "$in/s09_no_y.csv"
w s10_garbage.csv '\x7fELF\x02\x01\x01\x00\x00\x00\x00\x00'
rows 100 40 "0.4,,0" > "$in/s11_empty_field.csv"
rows 100 40 "0.4,5,0,9" > "$in/s12_extra_field.csv"
rows 100 | sed 's/^t,u,y$/t,u,y,u/; s/^\([0-9.]*,[-0-9]*\),\(.*\)$/\1,\2,0/' > "$in/s14_repeated_column.csv"
# 64 rows (the fewest a log may have), too few for Welch's automatic segment: blamed on the log,
# not on a --segment the user never gave.
{ echo "t,u,y"; for k in $(seq 0 63); do echo "$k.0e-2,$(( (k * 37) % 200 - 100 )),$(( (k * 53) % 17 ))e-3"; done; } > "$in/s15_64_rows.csv"
# ---- frequency responses (fit-plant) ---------------------------------------------------------
F='# sample_rate_hz = 120\nw_rad_s,mag_db,phase_deg,coherence,re,im\n'
w f01_decreasing.csv "${F}2,0,0,1,1e-4,-1e-3\n1,0,0,1,1e-4,-1e-3\n3,0,0,1,1e-4,-1e-3\n"
w f02_coherence.csv "${F}1,0,0,2,1e-4,-1e-3\n2,0,0,1,1e-4,-1e-3\n3,0,0,1,1e-4,-1e-3\n"
w f03_negative_w.csv "${F}-1,0,0,1,1e-4,-1e-3\n2,0,0,1,1e-4,-1e-3\n3,0,0,1,1e-4,-1e-3\n"
w f04_zero.csv "${F}1,0,0,1,0,0\n2,0,0,1,1e-4,-1e-3\n3,0,0,1,1e-4,-1e-3\n"
w f05_rate.csv '# sample_rate_hz = fast\nw_rad_s,mag_db,phase_deg,coherence,re,im\n1,0,0,1,1e-4,-1e-3\n2,0,0,1,1e-4,-1e-3\n3,0,0,1,1e-4,-1e-3\n'
w f06_two_points.csv "${F}1,0,0,1,1e-4,-1e-3\n2,0,0,1,1e-4,-1e-3\n"
w f07_above_nyquist.csv "${F}1,0,0,1,1e-4,-1e-3\n2,0,0,1,1e-4,-1e-3\n400,0,0,1,1e-4,-1e-3\n"
# ---- excitations (sweep sim) ------------------------------------------------------------------
w e01_no_t.csv 'time,u\n0,1\n0.01,2\n'
w e02_time_back.csv 't,u\n0,1\n0.01,2\n0.005,3\n'
LOG="$data/titan2/logs/posture1_stepped.csv"

fail=0
n=0
run() {  # expected-file command...
  local file=$1
  shift
  local tool=$1
  n=$((n + 1))
  rm -rf "$work/out"
  mkdir -p "$work/out"
  timeout 20 "$bin/$@" > "$work/stdout" 2> "$work/stderr"
  local st=$?
  local first
  first=$(head -n 1 "$work/stderr")
  if [[ $st != 2 ]]; then
    echo "FAILED: $tool on $(basename "$file"): exit $st, expected 2 ($first)"; fail=1
  elif [[ "$first" != "$tool: "*"$(basename "$file")"* ]]; then
    echo "FAILED: $tool on $(basename "$file"): message does not name the file: $first"; fail=1
  elif [[ -n "$(ls -A "$work/out")" ]]; then
    echo "FAILED: $tool on $(basename "$file"): left $(ls -A "$work/out")"; fail=1
  fi
}
if [[ $group == all || $group == analysis ]]; then
  for f in "$in"/p*.toml; do
    run "$f" nichols "$f" -c "$C" --svg "$work/out/n.svg" -o "$work/out/t.txt"
    run "$f" qft-drive "$f" -c "$C" --svg "$work/out/d.svg"
    run "$f" df-limitcycle "$f" -c "$C" --svg "$work/out/l.svg"
    run "$f" design-comp "$f" --from "$C" --sample-rate 120 -o "$work/out/g.toml"
    run "$f" servo-run "$gains_ok" --io sim --plant "$f" --log "$work/out/r.csv"
  done
fi
if [[ $group == all || $group == files ]]; then
  for f in "$in"/c*.toml; do
    run "$f" nichols "$P" -c "$f" --svg "$work/out/n.svg"
    run "$f" qft-drive "$P" -c "$f"
    run "$f" df-limitcycle "$P" -c "$f"
    run "$f" design-comp "$P" --from "$f" --sample-rate 120 -o "$work/out/g.toml"
  done
  for f in "$in"/g*.toml "$in"/b*.toml; do
    run "$f" tune-basesensor --evaluate "$f" --tasks triangle-0.5 -g "$work/out/bs.toml" -o "$work/out/t.txt"
  done
  for f in "$in"/g*.toml; do
    run "$f" servo-run "$f" --io sim --plant "$P" --log "$work/out/r.csv"
  done
  for f in "$in"/l*.csv; do
    run "$f" servo-run "$gains_ok" --io replay --log-in "$f" --log "$work/out/r.csv"
  done
fi
if [[ $group == all || $group == flags ]]; then
  # Misspelled units and bare numbers on every flag that carries a quantity: exit 2 naming the
  # flag, nothing written (loopsmith(7), UNITS).
  flag_run() {  # flag command...
    local flag=$1
    shift
    n=$((n + 1))
    rm -rf "$work/out"
    mkdir -p "$work/out"
    timeout 20 "$bin/$@" > "$work/stdout" 2> "$work/stderr"
    local st=$? first
    first=$(head -n 1 "$work/stderr")
    if [[ $st != 2 ]]; then
      echo "FAILED: $* : exit $st, expected 2 ($first)"; fail=1
    elif [[ "$first" != "$1: "*"$flag"* ]]; then
      echo "FAILED: $* : message does not name $flag: $first"; fail=1
    elif [[ -n "$(ls -A "$work/out")" ]]; then
      echo "FAILED: $* : left $(ls -A "$work/out")"; fail=1
    fi
  }
  for v in 5 5grad 5DEG 5deg/s nan 1e999deg ''; do
    flag_run --theta-max qft-drive "$P" -c "$C" --theta-max "$v" -o "$work/out/t.txt"
    flag_run --theta-max design-comp "$P" --from "$C" --sample-rate 120 --theta-max "$v" -o "$work/out/g.toml"
  done
  for v in 0.001 1mrd 1e-3Rad; do
    flag_run --coulomb-deflection df-limitcycle "$P" -c "$C" --coulomb-deflection "$v" -o "$work/out/t.txt"
    flag_run --coulomb-deflection servo-run "$gains_ok" --io sim --plant "$P" --coulomb-deflection "$v" --log "$work/out/r.csv"
    flag_run --coulomb-deflection design-comp "$P" --objective limit-cycle --coulomb-deflection "$v" -o "$work/out/g.toml" --sample-rate 120
  done
  flag_run --require-max-amplitude df-limitcycle "$P" -c "$C" --require-max-amplitude 100 -o "$work/out/t.txt"
  for v in relay:1 backlash:2mm table:1:1 stick-slip:1,2; do
    flag_run --nonlinearity df-limitcycle "$P" -c "$C" --nonlinearity "$v" -o "$work/out/t.txt"
  done
  flag_run --prewarp design-comp "$P" --from "$C" --sample-rate 120 --discretization tustin --prewarp 15 -o "$work/out/g.toml"
  for v in 20 2h 20sec; do
    flag_run --duration servo-run "$gains_ok" --io sim --plant "$P" --duration "$v" --log "$work/out/r.csv"
    flag_run --duration sweep plan --kind chirp --duration "$v" -o "$work/out/plan.csv"
  done
  for v in step:5 sine:5deg,2 sine:5deg,2foo sine:5deg,2hz ramp:1deg ramp:1 triangle:1deg,-1Hz; do
    flag_run --trajectory servo-run "$gains_ok" --io sim --plant "$P" --trajectory "$v" --log "$work/out/r.csv"
  done
  flag_run --settle-min sweep plan --settle-min 0.6 -o "$work/out/plan.csv"
  flag_run --dwell-min sweep plan --dwell-min 1.5x -o "$work/out/plan.csv"
  flag_run --taper sweep plan --kind chirp --taper 1 -o "$work/out/plan.csv"
  flag_run --target-amplitude sweep plan --target-amplitude 0.02 --plant "$P" -o "$work/out/plan.csv"
  flag_run --amplitude sweep plan --reference --amplitude 0.05 -o "$work/out/plan.csv"
  flag_run --amplitude sweep plan --amplitude 5deg -o "$work/out/plan.csv"
  flag_run --noise sweep sim "$data/titan2/logs/plan_stepped.csv" --plant "$P" --noise 3e-4 -o "$work/out/log.csv"
fi
if [[ $group == all || $group == chain ]]; then
  # Not strictly proper: what can run no joint (the analyses take it, as a loop they can judge).
  run "$in/s13_static_plant.toml" servo-run "$gains_ok" --io sim --plant "$in/s13_static_plant.toml" --log "$work/out/r.csv"
  run "$in/s13_static_plant.toml" sweep sim "$data/titan2/logs/plan_stepped.csv" --plant "$in/s13_static_plant.toml" -o "$work/out/log.csv"
  for f in "$in"/p*.toml; do
    run "$f" tune-basesensor --plant "$f" --tasks triangle-0.5 -g "$work/out/bs.toml" -o "$work/out/t.txt"
    run "$f" sweep sim "$data/titan2/logs/plan_stepped.csv" --plant "$f" -o "$work/out/log.csv"
    run "$f" sweep plan --target-amplitude 20mrad --plant "$f" -o "$work/out/plan.csv"
    run "$f" fit-plant "$LOG" --table --reference "$f" -o "$work/out/t.txt"
  done
fi
if [[ $group == all || $group == logs ]]; then
  for f in "$in"/s*.csv "$in"/l*.csv; do
    run "$f" sweep analyze "$f" -o "$work/out/frf.csv" --svg "$work/out/b.svg"
    run "$f" fit-plant "$f" -o "$work/out/p.toml" --svg "$work/out/f.svg"
  done
  for f in "$in"/f*.csv; do
    run "$f" fit-plant "$f" -o "$work/out/p.toml"
  done
  for f in "$in"/e*.csv "$in"/s01_time_back.csv "$in"/s10_garbage.csv; do
    run "$f" sweep sim "$f" --plant "$P" -o "$work/out/log.csv"
  done
fi
inputs=$(ls "$in" | wc -l)
echo "$inputs malformed inputs, $n runs ($group)"
[[ $inputs -ge 40 ]] || { echo "FAILED: fewer than 40 inputs"; fail=1; }
exit $fail
