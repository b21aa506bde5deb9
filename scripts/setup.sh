#!/usr/bin/env bash
# Installs every Debian package refold needs to build, test and run. Idempotent, non-interactive.
#   scripts/setup.sh --fuzz   also clang and libFuzzer for scripts/fuzz.sh (not needed by CI)
set -euo pipefail
packages=(
  build-essential cmake pkg-config ccache git python3
  libtorch-dev libopenblas0-pthread
  libeigen3-dev libopencv-dev libhdf5-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib
)
if [ "${1:-}" = "--fuzz" ]; then
  packages+=(clang-14 libclang-rt-14-dev)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all packages present"
fi
