#!/usr/bin/env bash
# Installs the Debian packages stockline builds and runs with. Idempotent: when everything is present it
# prints nothing and exits 0. Needs root (or sudo) only when something is missing.
set -euo pipefail
pkgs=(
  build-essential cmake ninja-build pkg-config clang-format
  libboost-dev libeigen3-dev libnlopt-cxx-dev libceres-dev libhdf5-dev hdf5-tools libcli11-dev libtomlplusplus-dev
  nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev
  libopenmpi-dev openmpi-bin
  python3 python3-matplotlib python3-h5py python3-numpy
  python3-dev pybind11-dev python3-pybind11 python3-pytest
)
missing=()
for p in "${pkgs[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "stockline: installing ${#missing[@]} missing Debian packages: ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq >/dev/null
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "stockline: dependencies installed" >&2
