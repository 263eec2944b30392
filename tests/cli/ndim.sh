#!/usr/bin/env bash
# Task spaces of 3 and 4 dimensions, end to end: the grid world with --features 3 and 4,
# a 3-D metric field and a 3-D geodesic on it, and the errors of bad input.
set -u
taskgeo="$1"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/common.bash"

# --features 2 is the paper's grid world: the same field, byte for byte.
"$taskgeo" metric-field --range -1:1 --resolution 5 --threads 2 --out "$dir/a.npy" > /dev/null || fail "2-D field"
"$taskgeo" metric-field --features 2 --range -1:1 --resolution 5 --threads 2 --out "$dir/b.npy" > /dev/null \
  || fail "2-D field with --features 2"
cmp -s "$dir/a.npy" "$dir/b.npy" || fail "--features 2 changed the paper's field"

# A 3-D field of the 4 x 4 grid world with three corner goals, and geodesics on it.
"$taskgeo" metric-field --env gridworld --size 4 --slip 0.1 --features 3 --range -1:1 --resolution 7 --threads 2 \
  --out "$dir/f3.npy" > /dev/null || fail "3-D metric field"
"$taskgeo" geodesic --metric "$dir/f3.npy" --from 0.8,-0.5,-0.3 --to 0.9,0.3,0.2 --solver lattice --json \
  > "$dir/lattice.json" || fail "3-D lattice geodesic"
# The coarse 3-D field needs the monotone patches for relax: on the limited (and the plain) spline it
# does not converge (residual 7.9e-3 after 100 Newton steps; docs/solvers.md).
"$taskgeo" geodesic --metric "$dir/f3.npy" --from 0.8,-0.5,-0.3 --to 0.9,0.3,0.2 --solver relax --interpolation monotone --out "$dir/p.csv" \
  --json > "$dir/relax.json" || fail "3-D relax geodesic"
/usr/bin/python3 - "$dir" <<'PY' || fail "3-D field and geodesics"
import json, sys
import numpy as np
d = sys.argv[1]
zeta = np.load(d + "/f3.npy")
assert zeta.shape == (7, 7, 7, 3, 3), zeta.shape
lattice, relax = json.load(open(d + "/lattice.json")), json.load(open(d + "/relax.json"))
assert lattice["converged"] and relax["converged"], (lattice, relax)
assert "7 x 7 x 7 nodes, 26-neighbour stencil" in lattice["message"], lattice["message"]
# The lattice route is an upper bound of the relaxed geodesic's length.
assert relax["length"] <= lattice["length"] * (1 + 1e-9), (relax["length"], lattice["length"])
rows = open(d + "/p.csv").read().split("\n")
assert rows[0] == "t,lambda_1,lambda_2,lambda_3,s", rows[0]
PY

# L = 4: the hazard column is -1 at the centre cell.
# E[phi_4] (-7.08e-7 here: the penalised centre is rarely visited) against the envelope identity
# d theta* / d lambda_4, a central difference of two more solves' gains: agreement measured
# 1.1e-6 relative (the O(h^2) truncation at h = 1e-4), bound 1e-5.
for l4 in 0.5 0.5001 0.4999; do
  "$taskgeo" solve --env gridworld --size 5 --features 4 --lambda 0.2,0.1,0.1,$l4 --json > "$dir/s$l4.json" \
    || fail "L = 4 solve at lambda_4 = $l4"
done
/usr/bin/python3 - "$dir" <<'PY' || fail "L = 4 feature mean"
import json, sys
c, up, down = (json.load(open(f"{sys.argv[1]}/s{x}.json")) for x in ("0.5", "0.5001", "0.4999"))
assert len(c["feature_mean"]) == 4, c
slope = (up["gain"] - down["gain"]) / 2e-4
assert abs(c["feature_mean"][3] / slope - 1) < 1e-5, (c["feature_mean"], slope)
PY

expect_error_naming "--features" solve --env gridworld --features 5 --lambda 0,0,0,0,0
expect_error_naming "--lambda" solve --env gridworld --features 3 --lambda 0.1,0.2
expect_error_naming "stencil" geodesic --metric "$dir/f3.npy" --from 0.8,-0.5,-0.3 --to 0.9,0.3,0.2 --solver lattice \
  --stencil 16 --json
echo "ndim: all passed"
