#!/usr/bin/env bash
# Installs the dependencies (if missing), configures and builds loopsmith in build/.
# Incremental: a second run only rebuilds what changed.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${LOOPSMITH_BUILD_DIR:-$root/build}"
build_type="${LOOPSMITH_BUILD_TYPE:-Release}"

"$root/scripts/install-deps.sh"
if [[ ! -f "$build_dir/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE="$build_type" >/dev/null
fi
cmake --build "$build_dir" --parallel "$(nproc)" -- --no-print-directory >&2
