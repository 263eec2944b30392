#!/usr/bin/env bash
# The main job on the built-in default: install, build, then compute the
# paper's metric field (7x7 grid world, alpha 0.2, lambda in [-1, 1]^2 on a
# 101 x 101 grid, exact friction) into out/gridworld-7.npy (+ companions).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
mkdir -p out
./build/apps/taskgeo metric-field --env gridworld --size 7 --alpha 0.2 --range -1:1 --resolution 101 \
  --method exact --out out/gridworld-7.npy
