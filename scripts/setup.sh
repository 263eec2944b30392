#!/usr/bin/env bash
# Installs every Debian package taskgeo needs, starting from a bare Debian 12.
# Idempotent and quick when everything is present: dpkg is asked first, and
# apt-get runs (update once, then install) only for what is missing.
set -euo pipefail

packages=(
  build-essential g++ cmake git pkg-config ninja-build
  libeigen3-dev libsundials-dev libnlopt-cxx-dev libceres-dev
  libboost-graph-dev libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev libmpfr-dev
  nlohmann-json3-dev libfftw3-dev
  libmujoco-dev libmujoco-samples libqhull-dev libtorch-dev
  libgl-dev libopengl-dev libglx-dev libegl-dev
  libopenblas0-pthread zlib1g-dev
  libopenmpi-dev openmpi-bin
  slurmctld slurmd slurm-client munge    # tests/cli/slurm.sh: a one-node cluster for scripts/slurm
  pybind11-dev python3-dev python3-pytest python3-venv python3-pip
  python3 python3-numpy python3-scipy python3-matplotlib python3-torch python3-mpmath
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""
  if [ "$(id -u)" -ne 0 ]; then sudo_cmd="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo_cmd apt-get update -q
  $sudo_cmd apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#packages[@]} packages present"
fi
