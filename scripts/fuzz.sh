#!/usr/bin/env bash
# Fuzzes every reader with libFuzzer (clang, with ASan and UBSan) for SECONDS each (default 60),
# starting from the seed corpora in tests/fuzz/corpus/<target>/. New interesting inputs go to
# build-fuzz/corpus/<target>/; a crash is written as build-fuzz/crash-* and ends the run with
# exit 1: copy it into tests/fuzz/corpus/<target>/ (the normal build replays every file there
# under ctest) and fix the reader.
#   scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install-deps.sh"
seconds=${1:-60}
shift || true
targets=("$@")
((${#targets[@]})) || targets=(log_csv plant_set compensator gain_file udp_packet basesensor_gains)
build="$root/build-fuzz"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
  -DLOOPSMITH_FUZZ=ON -DLOOPSMITH_WERROR=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target $(printf '%s_fuzz ' "${targets[@]}")
status=0
for t in "${targets[@]}"; do
  mkdir -p "$build/corpus/$t"
  echo "== $t: $seconds s"
  (cd "$build" && "./tests/fuzz/${t}_fuzz" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 \
     -print_final_stats=1 "corpus/$t" "$root/tests/fuzz/corpus/$t" 2>&1 | grep -E 'stat::number_of_executed_units|stat::new_units_added|ERROR|SUMMARY|Done') || status=1
  if compgen -G "$build/crash-*" >/dev/null || compgen -G "$build/timeout-*" >/dev/null; then status=1; fi
done
exit $status
