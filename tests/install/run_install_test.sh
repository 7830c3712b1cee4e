#!/usr/bin/env bash
# cmake --install into a fresh prefix, then a consumer project finds it with find_package.
set -euo pipefail
build_dir=$1 source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" > /dev/null
for f in bin/nichols bin/qft-drive bin/design-comp bin/df-limitcycle bin/servo-run share/man/man1/nichols.1 \
         share/man/man5/loopsmith-files.5 share/man/man7/loopsmith.7 include/loopsmith/lti/margins.hpp \
         lib/cmake/loopsmith/loopsmithConfig.cmake; do
  [[ -e "$work/prefix/$f" ]] || { echo "not installed: $f"; exit 1; }
done
cmake -S "$source_dir/tests/install/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$work/consumer" > /dev/null
"$work/consumer/consumer"
