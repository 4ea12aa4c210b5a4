#!/bin/bash
# Installs the Debian 12 packages that flagella needs, when any is missing.
# Idempotent and quiet when everything is present. Run as root.
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  petsc-dev libhdf5-openmpi-dev openmpi-bin libfftw3-dev libfftw3-mpi-dev
  libeigen3-dev libvtk9-dev libgtest-dev clang-format
  python3-numpy python3-matplotlib python3-h5py python3-vtk9
  xvfb xauth
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
