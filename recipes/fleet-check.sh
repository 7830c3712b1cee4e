#!/usr/bin/env bash
# The checks over a fleet: every plant set (*.toml) and every sweep log (*.csv, *.mat; fitted
# first with fit-plant) under a folder, several joints of several arms, checked against one
# compensator or gain file by nichols and qft-drive, one process a file, fanned out by GNU
# parallel on this machine or on many (--sshloginfile). The per-file JSON is merged into one
# table and one JSON document, worst cases first.
#
#   fleet-check.sh -c COMP [options] DIR OUT      list DIR, run every file (parallel), merge
#   fleet-check.sh -c COMP [options] --one FILE OUT   one file: what each job runs (a Slurm array task too)
#   fleet-check.sh --merge OUT                    the table and the merged JSON from OUT/results
#
# Options (passed to every file's checks):
#   -c FILE             compensator or gain file (nichols -c, qft-drive -c)
#   --joint NAME        the gain file's joint
#   --require-gm DB, --require-pm DEG, --require-ms DB     nichols' checks
#   --limit COUNTS, --theta-max ANGLE                      qft-drive's drive bound (1000, 5deg)
#   -j N                parallel jobs on each machine (default: one a core)
#   --sshloginfile FILE GNU parallel's list of machines (the tools and the paths must be the same
#                       on each: a shared file system, as a cluster's home)
#   --bin DIR           where the tools are (default: the build's bin/, else PATH)
#
# OUT gets results/<file>.{plants.toml,nichols.json,drive.json,status} per file, fleet.json and
# fleet.txt, ordered worst first: files that could not be read, then plants that failed a check,
# then by the smaller of the gain margin and the drive margin (dB). Exit status: 0 when every file was read and passed, 1 when a check failed, 2 when a
# file could not be read or fitted (it is listed with its error), as the tools' own.
#
# As a Slurm job array (one task a file), with the same script:
#   find DIR -name '*.toml' -o -name '*.csv' -o -name '*.mat' | sort > files.txt
#   sbatch --array=1-$(wc -l < files.txt) --wrap \
#     'recipes/fleet-check.sh -c gains.toml --one "$(sed -n ${SLURM_ARRAY_TASK_ID}p files.txt)" OUT'
#   sbatch --dependency=afterany:<that job id> --wrap 'recipes/fleet-check.sh --merge OUT'
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${LOOPSMITH_BUILD_DIR:-$root/build}/bin"

comp="" joint="" jobs="" sshlogin="" mode=all one="" out="" dir=""
nichols_flags=() drive_flags=()
while (($#)); do
  case "$1" in
    -c) comp="$2"; shift 2 ;;
    --joint) joint="$2"; shift 2 ;;
    --require-gm|--require-pm|--require-ms) nichols_flags+=("$1" "$2"); shift 2 ;;
    --limit|--theta-max) drive_flags+=("$1" "$2"); shift 2 ;;
    -j) jobs="$2"; shift 2 ;;
    --sshloginfile) sshlogin="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --one) mode=one; one="$2"; shift 2 ;;
    --merge) mode=merge; shift ;;
    -h|--help) sed -n '2,33p' "${BASH_SOURCE[0]}"; exit 0 ;;
    -*) echo "fleet-check: unknown option $1" >&2; exit 2 ;;
    *) if [[ $mode == all && -z $dir ]]; then dir="$1"; else out="$1"; fi; shift ;;
  esac
done
[[ -x "$bin/nichols" ]] || bin="$(dirname "$(command -v nichols || echo /nonexistent/nichols)")"
py=/usr/bin/python3
[[ -x $py ]] || py=python3

# One file: fit it if it is a log, then the checks; every tool's JSON and exit status kept.
check_one() {
  local file="$1" out="$2"
  local id
  id="$(printf '%s' "$file" | sed 's|^\./||; s|/|__|g')"
  local res="$out/results/$id"
  mkdir -p "$out/results"
  local plants="$file" fit=0 nic=0 drv=0 err=""
  local joint_flag=()
  [[ -n $joint ]] && joint_flag=(--joint "$joint")
  case "$file" in
    *.csv|*.mat)
      plants="$res.plants.toml"
      "$bin/fit-plant" "$file" -o "$plants" 2> "$res.fit.err" || fit=$?
      ;;
  esac
  if ((fit == 0)); then
    "$bin/nichols" "$plants" -c "$comp" "${joint_flag[@]}" "${nichols_flags[@]}" --json -o "$res.nichols.json" \
      2> "$res.nichols.err" || nic=$?
    "$bin/qft-drive" "$plants" -c "$comp" "${joint_flag[@]}" "${drive_flags[@]}" --json -o "$res.drive.json" \
      2> "$res.drive.err" || drv=$?
  fi
  printf '{"file": "%s", "fit_exit": %d, "nichols_exit": %d, "drive_exit": %d}\n' "$file" "$fit" "$nic" "$drv" > "$res.status"
}

merge() {
  local out="$1"
  "$py" - "$out" <<'PY'
import glob, json, math, os, sys
out = sys.argv[1]
rows, status = [], 0
for st_path in sorted(glob.glob(os.path.join(out, "results", "*.status"))):
    st = json.load(open(st_path))
    base = st_path[: -len(".status")]
    def err(kind):
        p = f"{base}.{kind}.err"
        return open(p).read().strip().splitlines()[-1] if os.path.exists(p) and os.path.getsize(p) else ""
    if st["fit_exit"] or st["nichols_exit"] not in (0, 1) or st["drive_exit"] not in (0, 1):
        why = err("fit") if st["fit_exit"] else (err("nichols") or err("drive"))
        rows.append({"file": st["file"], "plant": None, "error": why, "exit": 2})
        status = 2
        continue
    nic = json.load(open(f"{base}.nichols.json")); drv = json.load(open(f"{base}.drive.json"))
    peaks = {p["name"]: p for p in drv["plants"]}
    # nichols names each plant that failed a check: "nichols: check failed: PLANT: what".
    failed = {}
    for line in open(f"{base}.nichols.err").read().splitlines():
        if "check failed: " in line:
            name, _, what = line.split("check failed: ", 1)[1].partition(": ")
            failed.setdefault(name, []).append(what)
    for p in nic["plants"]:
        d = peaks.get(p["name"], {})
        ok = p["name"] not in failed and d.get("pass", False)
        rows.append({"file": st["file"], "plant": p["name"], "gain_margin_db": p["gain_margin_db"],
                     "phase_margin_deg": p["phase_margin_deg"], "ms_db": p["ms_db"],
                     "drive_peak_counts": d.get("peak_counts"), "drive_margin_db": d.get("margin_db"),
                     "closed_loop_stable": p["closed_loop_stable"], "failed": failed.get(p["name"], []) +
                     ([] if d.get("pass", False) else ["drive peak over the limit or loop unstable"]), "exit": 0 if ok else 1})
        if not ok: status = max(status, 1)
def key(r):  # worst first: unreadable, then failed, then by the smaller of the gain and drive margins (dB)
    if r["exit"] == 2: return (0, 0.0)
    gm = r["gain_margin_db"] if r["gain_margin_db"] is not None else math.inf
    dm = r["drive_margin_db"] if r["drive_margin_db"] is not None else math.inf
    return (1 if r["exit"] == 1 else 2, min(gm, dm))
rows.sort(key=key)
json.dump({"files": len(glob.glob(os.path.join(out, "results", "*.status"))), "exit": status, "rows": rows},
          open(os.path.join(out, "fleet.json"), "w"), indent=1)
def f(v, fmt):
    return "-" if v is None else (fmt.format(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf"))
lines = [f"{'file':40} {'plant':14} {'GM dB':>8} {'PM deg':>8} {'Ms dB':>7} {'drive':>8} {'drive dB':>8}  verdict"]
for r in rows:
    if r["exit"] == 2:
        lines.append(f"{r['file'][-40:]:40} {'':14} {'':>8} {'':>8} {'':>7} {'':>8} {'':>8}  UNREAD: {r['error']}")
        continue
    lines.append(f"{r['file'][-40:]:40} {r['plant'][:14]:14} {f(r['gain_margin_db'], '{:8.2f}')} {f(r['phase_margin_deg'], '{:8.2f}')} "
                 f"{f(r['ms_db'], '{:7.2f}')} {f(r['drive_peak_counts'], '{:8.1f}')} {f(r['drive_margin_db'], '{:8.2f}')}  "
                 f"{'FAIL: ' + '; '.join(r['failed']) if r['exit'] else 'ok'}")
open(os.path.join(out, "fleet.txt"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
sys.exit(status)
PY
}

case $mode in
  merge)
    [[ -n $out ]] || { echo "fleet-check: --merge OUT" >&2; exit 2; }
    merge "$out"
    ;;
  one)
    [[ -n $comp && -n $out ]] || { echo "fleet-check: -c COMP --one FILE OUT" >&2; exit 2; }
    check_one "$one" "$out"
    ;;
  all)
    [[ -n $comp && -n $dir && -n $out ]] || { echo "fleet-check: -c COMP DIR OUT (see --help)" >&2; exit 2; }
    [[ -d $dir ]] || { echo "fleet-check: $dir is not a folder" >&2; exit 2; }
    command -v parallel > /dev/null || { echo "fleet-check: GNU parallel is not installed (Debian: parallel)" >&2; exit 2; }
    mkdir -p "$out"
    rm -rf "$out/results"
    args=()
    [[ -n $jobs ]] && args+=(-j "$jobs")
    [[ -n $sshlogin ]] && args+=(--sshloginfile "$sshlogin")
    pass=(-c "$comp" --bin "$bin")
    [[ -n $joint ]] && pass+=(--joint "$joint")
    pass+=("${nichols_flags[@]}" "${drive_flags[@]}")
    # One process a file; each job is this script's --one, so a remote machine runs the same step.
    find "$dir" -type f \( -name '*.toml' -o -name '*.csv' -o -name '*.mat' \) | sort |
      parallel --will-cite -q "${args[@]}" "${BASH_SOURCE[0]}" "${pass[@]}" --one {} "$out" || true  # each job's status is in its file

    merge "$out"
    ;;
esac
