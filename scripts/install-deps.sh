#!/usr/bin/env bash
# Installs every Debian package amrcast needs to build, test and benchmark.
# Idempotent: prints nothing and touches nothing when all packages are present.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git
  libopenvdb-dev libboost-iostreams-dev libtbb-dev libblosc-dev
  libopenmpi-dev openmpi-bin
  libopenexr-dev libimath-dev
  libcli11-dev libhdf5-dev libpng-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libopenvdb-tools openexr openimageio-tools hdf5-tools
  libfreetype-dev fonts-dejavu-core libmuparser-dev
  python3-numpy python3-matplotlib python3-h5py python3-openvdb
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

if [[ $(id -u) -ne 0 ]]; then
  sudo=sudo
else
  sudo=
fi
echo "install-deps: installing ${#missing[@]} package(s): ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq >/dev/null
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done" >&2
