#!/usr/bin/env bash
# One golden-file case of a tool (samtools' test/ style). A case is a folder with
#   cmd     the command line: tool name and arguments; @DATA@ is data/, @IN@ the tool's
#           inputs/ folder, @OUT@ a fresh scratch folder
#   exit    the expected exit status
#   stdout  (optional) the expected standard output, compared by golden_diff
#   stderr  (optional) an extended regular expression that standard error must match
#   stderr_lines (optional) how many lines standard error must have (nothing else on it)
#   stdout_match (optional) an extended regular expression that standard output must match
#   files   (optional) lines "PATH GOLDEN" (a file in @OUT@ compared by golden_diff),
#           "PATH ~REGEX" (the file must exist and match), or "!PATH" (must not exist)
# LOOPSMITH_UPDATE_GOLDEN=1 rewrites stdout and file goldens from what the tool printed;
# review every such change by hand before committing it.
set -uo pipefail
bin_dir=$1 data_dir=$2 case_dir=$3 golden_diff=$4
inputs_dir="$(dirname "$case_dir")/inputs"
out_dir="$(mktemp -d)"
trap 'rm -rf "$out_dir"' EXIT

cmd=$(sed -e "s|@DATA@|$data_dir|g" -e "s|@IN@|$inputs_dir|g" -e "s|@OUT@|$out_dir|g" "$case_dir/cmd")
tool=${cmd%% *}
args=${cmd#"$tool"}
[[ "$cmd" == "$tool" ]] && args=""
eval "set -- $args"
"$bin_dir/$tool" "$@" >"$out_dir/.stdout" 2>"$out_dir/.stderr" </dev/null
status=$?
fail=0
# Paths differ between checkouts: outputs are compared with the folders written as placeholders.
placeholders() { sed -i -e "s|$inputs_dir|@IN@|g" -e "s|$data_dir|@DATA@|g" -e "s|$out_dir|@OUT@|g" "$1"; }
placeholders "$out_dir/.stdout"
placeholders "$out_dir/.stderr"
expected_exit=$(cat "$case_dir/exit")
if [[ "$status" != "$expected_exit" ]]; then
  echo "exit status $status, expected $expected_exit"; fail=1
fi
if [[ -f "$case_dir/stdout" ]]; then
  if [[ "${LOOPSMITH_UPDATE_GOLDEN:-}" == 1 ]]; then cp "$out_dir/.stdout" "$case_dir/stdout"; fi
  "$golden_diff" "$case_dir/stdout" "$out_dir/.stdout" || { echo "stdout differs from $case_dir/stdout"; fail=1; }
fi
if [[ -f "$case_dir/stderr" ]]; then
  if ! grep -Eq -- "$(cat "$case_dir/stderr")" "$out_dir/.stderr"; then
    echo "stderr does not match /$(cat "$case_dir/stderr")/"; fail=1
  fi
fi
if [[ -f "$case_dir/stderr_lines" ]]; then
  lines=$(wc -l < "$out_dir/.stderr")
  if [[ $lines != "$(cat "$case_dir/stderr_lines")" ]]; then
    echo "stderr has $lines lines, expected $(cat "$case_dir/stderr_lines"):"; cat "$out_dir/.stderr"; fail=1
  fi
fi
if [[ -f "$case_dir/stdout_match" ]]; then
  if ! grep -Eq -- "$(cat "$case_dir/stdout_match")" "$out_dir/.stdout"; then
    echo "stdout does not match /$(cat "$case_dir/stdout_match")/"; fail=1
  fi
fi
if [[ -f "$case_dir/files" ]]; then
  while read -r path golden; do
    [[ -z "$path" ]] && continue
    if [[ "$path" == !* ]]; then
      if compgen -G "$out_dir/${path#!}" >/dev/null; then echo "$out_dir/${path#!} exists but must not"; fail=1; fi
    elif [[ "$golden" == ~* ]]; then
      if [[ ! -f "$out_dir/$path" ]] || ! grep -Eq -- "${golden#\~}" "$out_dir/$path"; then
        echo "$path missing or not matching ${golden#\~}"; fail=1
      fi
    else
      [[ -f "$out_dir/$path" ]] && placeholders "$out_dir/$path"
      if [[ "${LOOPSMITH_UPDATE_GOLDEN:-}" == 1 && -f "$out_dir/$path" ]]; then cp "$out_dir/$path" "$case_dir/$golden"; fi
      "$golden_diff" "$case_dir/$golden" "$out_dir/$path" || { echo "$path differs from $golden"; fail=1; }
    fi
  done <"$case_dir/files"
fi
# No temporary file may survive a run.
if compgen -G "$out_dir/.*.tmp.*" >/dev/null; then echo "a temporary file was left behind"; fail=1; fi
if ((fail)); then
  echo "--- command: $cmd"; echo "--- stdout:"; head -c 3000 "$out_dir/.stdout"; echo "--- stderr:"; head -c 3000 "$out_dir/.stderr"
  exit 1
fi
exit 0
