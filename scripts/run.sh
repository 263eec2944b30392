#!/usr/bin/env bash
# The main job on the built-in default: install, build, then compute the
# paper's metric field (7x7 grid world, alpha 0.2, lambda in [-1, 1]^2 on a
# 101 x 101 grid, exact friction) into out/gridworld-7.npy (+ companions),
# its 4-neighbour lattice geodesic from (0.0, 0.8) to (0.8, 0.0) into
# out/gridworld-7.geodesic.csv, and a picture of both (log10 Tr zeta with
# the geodesic on it) into out/gridworld-7.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
mkdir -p out
./build/apps/taskgeo metric-field --env gridworld --size 7 --alpha 0.2 --range -1:1 --resolution 101 \
  --method exact --out out/gridworld-7.npy
./build/apps/taskgeo geodesic --metric out/gridworld-7.npy --from 0.0,0.8 --to 0.8,0.0 --solver lattice --stencil 4 \
  --out out/gridworld-7.geodesic.csv
/usr/bin/python3 scripts/plot_field.py out/gridworld-7.npy out/gridworld-7.png --path out/gridworld-7.geodesic.csv \
  --title "7x7 grid world, alpha 0.2, exact friction: lattice geodesic"
