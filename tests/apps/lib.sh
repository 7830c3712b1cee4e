# Sourced by the tool tests written as scripts: a scratch folder removed at exit, check CMD WHAT
# (runs CMD, prints "FAILED: WHAT" and marks the test failed unless it succeeds), and Debian's
# python3 (numpy, tomllib) for the checks written in Python. The script ends with `exit $fail`.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAILED: $2"; fail=1; fi; }
py=/usr/bin/python3
