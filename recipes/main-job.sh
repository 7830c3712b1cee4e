#!/usr/bin/env bash
# The main job on the bundled elbow-joint data ([HDTS]: Table 1 plants, Eq. 1 compensator):
# installs what is missing, builds, then runs the chain (recipes/run-main-job.sh): the plants
# fitted from the sweep logs, then nichols, qft-drive, df-limitcycle, design-comp and servo-run
# on them; one summary table at the end and a static HTML report with every table and chart.
# Everything lands in out/main-job/ (or $1). Exit status: non-zero when a check fails.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/out/main-job}"
"$root/scripts/build.sh"
exec "$root/recipes/run-main-job.sh" "${LOOPSMITH_BUILD_DIR:-$root/build}/bin" "$out"
