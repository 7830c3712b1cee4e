#!/usr/bin/env bash
# servo-run on the UDP backend against the example peer (recipes/udp_peer.cpp), both on
# loopback: the peer simulates plant 1 of Table 1, servo-run runs Eq. 1's gain file on it and
# tracks a 5 deg step for 10 s in real time.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/build.sh"
bin="${LOOPSMITH_BUILD_DIR:-$root/build}/bin"
out="${1:-$root/out/udp-demo}"
mkdir -p "$out"
"$bin/design-comp" "$root/data/titan2/elbow_plants.toml" --from "$root/data/titan2/eq1_compensator.toml" \
  --sample-rate 120 -o "$out/gains.toml" -q > /dev/null
"$bin/servo-run" "$out/gains.toml" --io udp --bind 127.0.0.1:49152 --trajectory step:5deg --duration 10s \
  --log "$out/run.csv" --json &
servo=$!
sleep 0.2
"$bin/loopsmith-udp-peer" "$root/data/titan2/elbow_plants.toml" "plant 1" --to 127.0.0.1:49152 --rate 120 --seconds 10
wait $servo
