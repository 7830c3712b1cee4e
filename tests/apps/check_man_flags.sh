#!/usr/bin/env bash
# Every long flag in `tool --help` (and `tool SUB --help` for each subcommand given after the
# page) appears in the tool's man page (written \-\-flag in roff).
set -euo pipefail
tool=$1 page=$2
shift 2
[[ -f "$page" ]] || { echo "no man page $page"; exit 1; }
missing=0
helps=("$("$tool" --help)")
for sub in "$@"; do helps+=("$("$tool" "$sub" --help)"); done
for flag in $(printf '%s\n' "${helps[@]}" | grep -oE -- '--[a-z][a-z0-9-]*' | sort -u); do
  roff=${flag//-/\\-}
  if ! grep -qF -- "$roff" "$page" && ! grep -qF -- "$flag" "$page"; then
    echo "$page does not document $flag"; missing=1
  fi
done
exit $missing
