#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds, and runs every test through ctest;
# then the unit and tool tests again under AddressSanitizer and UndefinedBehaviorSanitizer in
# build-asan/ (LOOPSMITH_SANITIZERS=0 skips that second pass for a quick local run).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${LOOPSMITH_BUILD_DIR:-$root/build}"

"$root/scripts/build.sh"
ctest --test-dir "$build_dir" --output-on-failure --parallel "$(nproc)" "$@"

if [[ "${LOOPSMITH_SANITIZERS:-1}" == 1 ]]; then
  echo "== the same tests under AddressSanitizer and UndefinedBehaviorSanitizer (build-asan/)" >&2
  LOOPSMITH_BUILD_DIR="$root/build-asan" LOOPSMITH_BUILD_TYPE=RelWithDebInfo LOOPSMITH_SANITIZE=1 "$root/scripts/build.sh"
  # The install test links an uninstrumented consumer against the libraries, and the numerics
  # references (minutes of 80-digit Python per run) test figures, not memory: not here. Nor
  # what only runs the same code again at ASan's cost: the flag spellings (the unit parser's
  # unit tests run here), the signal test (process signals, no memory of its own), and the
  # tune-basesensor runs that repeat the base-sensor simulation the design and sim tests run; nor
  # the friction fit's twelve-log accuracy test (3 minutes here: the fit's code runs under the
  # sanitizers in its Jacobian, two-level and frictionless tests and in the tool's) and its
  # forty-fit bootstrap test (the bootstrap runs here in the tool's test), nor the
  # hydraulic fit's accuracy tests (its code runs here in the tool's test and the deadzone one).
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "$root/build-asan" --output-on-failure --parallel "$(nproc)" \
      -E "^(install|report|numerics|flags):|acceptance|a signal while writing|tune-basesensor (tune_writes_gains|plant_from_fit|require_improvement_fails)|friction recovers d and r within|the standard deviations are the estimates|the linearization of hydraulic joints within|hydraulic under heavy friction" "$@"
fi
