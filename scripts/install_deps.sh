#!/usr/bin/env bash
# Installs the Debian packages srmpc needs, skipping the ones already present.
# Used by scripts/demo.sh and scripts/test.sh; safe to run repeatedly.
set -euo pipefail

PACKAGES=(
  cmake ninja-build g++ pkg-config ccache clang libclang-rt-14-dev clang-format clang-tidy
  libeigen3-dev libceres-dev libtbb-dev libboost-program-options-dev nlohmann-json3-dev
  libsundials-dev coinor-libipopt-dev libopenmpi-dev openmpi-bin
  libgtest-dev googletest libbenchmark-dev
  python3-deap python3-matplotlib python3-sympy chromium
  pybind11-dev python3-dev python3-numpy python3-pytest python3-sklearn
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "[deps] all ${#PACKAGES[@]} Debian packages present"
  exit 0
fi

echo "[deps] installing: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
