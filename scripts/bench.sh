#!/usr/bin/env bash
# Builds and runs the benchmarks (medians of repeated runs). Not part of the test suite.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/build.sh"
for b in "${LOOPSMITH_BUILD_DIR:-$root/build}"/bench/*_bench; do
  echo "== $(basename "$b")"
  "$b" --benchmark_report_aggregates_only=true "$@"
done
