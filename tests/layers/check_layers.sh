#!/usr/bin/env bash
# The library's include graph runs one way (ARCHITECTURE.md, "Layers"): a file of a layer
# includes only its own layer and the layers below it; ident and sim, side by side, do not
# include each other; runtime includes nothing but itself. Prints every include that breaks the
# rule and exits 1 if there is one.
set -uo pipefail
lib="${1:?usage: check_layers.sh LIB_DIR}"
declare -A rank=([base]=0 [lti]=1 [model]=2 [io]=3 [ident]=4 [sim]=4 [session]=5 [analysis]=6 [design]=7 [report]=8)
bad=0
layer_of_path() {  # lib/include/loopsmith/<layer>/x.hpp or lib/src/<layer>/x.cpp
  local rel=${1#"$lib"/}
  rel=${rel#include/loopsmith/}
  rel=${rel#src/}
  if [[ "$rel" != */* ]]; then echo base; else echo "${rel%%/*}"; fi
}
while IFS= read -r file; do
  from=$(layer_of_path "$file")
  [[ "$from" == detail ]] && from=base
  while IFS= read -r line; do
    inc=${line#*\"}; inc=${inc%%\"*}
    case "$inc" in
      loopsmith/*/*) to=${inc#loopsmith/}; to=${to%%/*}; private=0 ;;
      loopsmith/*) to=base; private=0 ;;
      detail/*) to=base; private=1 ;;
      */*) to=${inc%%/*}; private=1 ;;
      *) to=$from; private=1 ;;  # a header beside the file
    esac
    why=""
    if [[ "$from" == runtime ]]; then
      [[ "$to" == runtime ]] || why="runtime includes nothing of core"
    elif [[ "$to" == runtime ]]; then
      :  # core may use the runtime (test what you fly)
    elif [[ -z "${rank[$to]+x}" || -z "${rank[$from]+x}" ]]; then
      why="unknown layer"
    elif ((private)) && [[ "$to" != "$from" && "$to" != base ]]; then
      why="a private header of $to (lib/src/$to) is $to's alone"
    elif ((rank[$to] > rank[$from])); then
      why="$from is below $to"
    elif [[ "$to" != "$from" ]] && ((rank[$to] == rank[$from])); then
      why="$from and $to sit side by side and do not include each other"
    fi
    if [[ -n "$why" ]]; then
      echo "${file#"$lib"/}: includes \"$inc\": $why"
      bad=1
    fi
  done < <(grep -E '^[[:space:]]*#[[:space:]]*include[[:space:]]+"' "$file")
done < <(find "$lib/include" "$lib/src" -type f \( -name '*.hpp' -o -name '*.cpp' \) | sort)
if ((bad)); then
  echo "check_layers: the include graph breaks the layers (ARCHITECTURE.md)" >&2
  exit 1
fi
echo "check_layers: every include runs down the layers"
