#!/usr/bin/env bash
# Installs the dependencies (if missing), configures and builds loopsmith in build/.
# Incremental: a second run only rebuilds what changed.
#   LOOPSMITH_BUILD_DIR    build folder (build/)
#   LOOPSMITH_BUILD_TYPE   CMake build type (Release)
#   LOOPSMITH_SANITIZE=1   AddressSanitizer and UndefinedBehaviorSanitizer on every target, at -O1 with
#                          line tables and asserts on (a third of -O2 -g's build time: UBSan's checks
#                          in Eigen's and Ceres' templates are what costs at -O2), no benchmarks, no
#                          Python module (an instrumented extension needs libasan preloaded into
#                          python; the module is the library's calls, which the unit tests run here).
#                          UBSan's per-pointer checks (alignment, null, pointer-overflow) are off:
#                          on every access in Eigen's templates they were 37 % of the build (fit.cpp
#                          62 s -> 38 s), and ASan already stops a bad access; the arithmetic, shift,
#                          bounds, float-cast, enum, bool and return checks stay.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${LOOPSMITH_BUILD_DIR:-$root/build}"
build_type="${LOOPSMITH_BUILD_TYPE:-Release}"

"$root/scripts/install-deps.sh"
if [[ ! -f "$build_dir/CMakeCache.txt" ]]; then
  args=(-DCMAKE_BUILD_TYPE="$build_type")
  if [[ "${LOOPSMITH_SANITIZE:-0}" == 1 ]]; then
    san="-fsanitize=address,undefined -fno-sanitize=alignment,null,pointer-overflow -fno-omit-frame-pointer"
    san+=" -fno-sanitize-recover=undefined"
    args+=(-DCMAKE_CXX_FLAGS="$san" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DLOOPSMITH_BUILD_BENCH=OFF
           -DLOOPSMITH_PYTHON=OFF
           -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1")
    # Built by clang (Debian's clang-14, which the install script adds for the fuzzers): a second
    # compiler's sanitizers, and a build in 5.7 min instead of gcc's 7.2 (Eigen's decompositions in
    # src/detail/dense.cpp: 65 s against 136 s).
    if command -v clang++-14 >/dev/null; then args+=(-DCMAKE_CXX_COMPILER=clang++-14); fi
  fi
  # Ninja schedules every object file as soon as its headers exist (Make waits for each target's
  # dependencies to link first, and leaves a core idle at every library boundary).
  cmake -S "$root" -B "$build_dir" -G Ninja "${args[@]}" >/dev/null
fi
cmake --build "$build_dir" --parallel "$(nproc)" >&2
