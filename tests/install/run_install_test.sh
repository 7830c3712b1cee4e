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
# The Python module, where it was built: installed under the prefix where that Python looks
# (site-packages or Debian's dist-packages below lib/), and importable from there alone.
if [[ -f "$build_dir/python/CMakeFiles/loopsmith_python.dir/flags.make" || -n "$(ls "$build_dir"/python/loopsmith*.so 2>/dev/null)" ]]; then
  site=$(grep -o 'LOOPSMITH_PYTHON_INSTALL_DIR:STRING=.*' "$build_dir/CMakeCache.txt" | cut -d= -f2)
  [[ -n "$site" && -n "$(ls "$work/prefix/$site"/loopsmith*.so 2>/dev/null)" ]] || { echo "not installed: the Python module ($site)"; exit 1; }
  (cd "$work" && PYTHONPATH="$work/prefix/$site" /usr/bin/python3 -c \
    "import loopsmith; m = loopsmith.margins(([1.0], [1.0, 1.0, 0.0]), None, None); assert abs(m['phase_margin_deg'] - 51.8272923729) < 1e-9, m; print('python module from the install:', loopsmith.__file__)")
fi
