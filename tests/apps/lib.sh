# Sourced by the tool tests written as scripts: a scratch folder removed at exit, check CMD WHAT
# (runs CMD, prints "FAILED: WHAT" and marks the test failed unless it succeeds), and Debian's
# python3 (numpy, tomllib) for the checks written in Python, and refused TOOL WANT ARGS... (runs
# TOOL ARGS -o a scratch file: exit 2, WANT in its stderr, nothing written). The script ends with
# `exit $fail`.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAILED: $2"; fail=1; fi; }
py=/usr/bin/python3
refused() {
  local tool=$1 want=$2; shift 2
  "$tool" "$@" -o "$work/refused.out" > /dev/null 2> "$work/refused.err"
  local s=$?
  check "[[ $s == 2 ]] && grep -q -- \"$want\" \"$work/refused.err\" && [[ ! -e \"$work/refused.out\" ]]" \
    "$(basename "$tool") $* is refused: $(cat "$work/refused.err")"
}
