#!/usr/bin/env bash
# Installs loopsmith's build and test dependencies from Debian 12's packages.
# Idempotent: when every package is already installed it only checks, and returns in well
# under a second; otherwise it runs apt-get update once and installs what is missing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libceres-dev libnlopt-cxx-dev libcli11-dev libfmt-dev catch2
  libtomlplusplus-dev nlohmann-json3-dev libfast-float-dev libbenchmark-dev libmatio-dev
  clang-14 libclang-rt-14-dev chromium fonts-dejavu-core
  python3-numpy python3-mpmath python3-gmpy2 python3-dev pybind11-dev python3-pytest python3-scipy
  parallel
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
