#!/usr/bin/env bash
# Configures and builds taskgeo into build/ (Release, Ninja). Extra
# arguments go to cmake, e.g. -DTASKGEO_BUILD_RL=OFF.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" > build.log 2>&1 || { cat build.log; exit 1; }
ninja -C build -j"$(nproc)"
