#!/usr/bin/env bash
# taskgeo geodesic, end to end: a closed-form length and the exit codes of bad input.
set -u
taskgeo="$1"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/common.bash"

# Poincare half-plane: d((-1, 0.5), (1.2, 1.5)) = arccosh(1 + |p - q|^2 / (2 p_y q_y)).
"$taskgeo" geodesic --metric poincare --from -1,0.5 --to 1.2,1.5 --solver relax --out "$dir/p.csv" --json > "$dir/p.json" \
  || fail "relax on the half-plane exited non-zero"
python3 - "$dir/p.json" "$dir/p.csv" <<'PY' || fail "half-plane length"
import json, math, sys
j = json.load(open(sys.argv[1]))
exact = math.acosh(1 + ((1.2 + 1) ** 2 + (1.5 - 0.5) ** 2) / (2 * 0.5 * 1.5))
assert j["converged"] is True, j
assert j["solver"] == "relax", j
for key in ("length", "energy", "iterations", "wall_ms", "residual", "tolerance"):
    assert key in j, key
# relax reaches 3.5e-10 here (tests/solvers/closed_form_test.cpp); 4e-9 is 10x.
assert abs(j["length"] / exact - 1) < 4e-9, (j["length"], exact)
rows = open(sys.argv[2]).read().split("\n")
assert rows[0] == "t,lambda_1,lambda_2,s", rows[0]
assert len([r for r in rows[1:] if r]) == 129
PY

# Refined to a length tolerance: the estimate is reported and holds.
"$taskgeo" geodesic --metric poincare --from -1,0.5 --to 1.2,1.5 --solver relax --points 17 --length-tolerance 1e-8 \
  --out "$dir/r.csv" --json > "$dir/r.json" || fail "relax --length-tolerance exited non-zero"
python3 - "$dir/r.json" <<'PY' || fail "length tolerance"
import json, math, sys
j = json.load(open(sys.argv[1]))
exact = math.acosh(1 + ((1.2 + 1) ** 2 + (1.5 - 0.5) ** 2) / (2 * 0.5 * 1.5))
assert j["converged"] is True, j
assert j["length_error"] <= 1e-8, j["length_error"]
assert abs(j["length"] / exact - 1) <= j["length_error"] + 1e-14, (j["length"], exact, j["length_error"])
assert j["points"] > 17 and len(j["stages"]) >= 2, j
PY

# The lattice and the sphere through the same command.
"$taskgeo" geodesic --metric sphere --from 0.6,-0.4 --to 2.3,1.9 --solver lattice --stencil 32 --out "$dir/s.csv" \
  --json > "$dir/s.json" || fail "lattice on the sphere exited non-zero"
python3 - "$dir/s.json" <<'PY' || fail "lattice on the sphere: length"
import json, math, sys
j = json.load(open(sys.argv[1]))
# The great-circle distance; a lattice route is never shorter, and the
# 32-neighbour stencil's metrication error (measured 2.1e-3: a bias of the
# lattice, not noise) stays below 4e-3.
a, b = (0.6, -0.4), (2.3, 1.9)
c = math.cos(a[0]) * math.cos(b[0]) + math.sin(a[0]) * math.sin(b[0]) * math.cos(b[1] - a[1])
exact = math.acos(c)
assert j["converged"] is True, j
assert exact * (1 - 1e-12) <= j["length"] <= exact * (1 + 4e-3), (j["length"], exact)
PY

# The exact metric of any MDP on the fly, with the environment options of
# solve/friction/metric-field; --json alone (no --out) prints the answer.
"$taskgeo" geodesic --metric exact --env two-state --alpha 0.5 --range=-1:1 --from -0.5 --to 0.6 --solver relax \
  --points 33 --json > "$dir/e.json" || fail "relax on the two-state chain's exact metric exited non-zero"
python3 - "$dir/e.json" "$(dirname "$0")/../reference/reference_values.h" <<'PY' || fail "exact metric summary"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["converged"] is True and j["metric"] == "exact-two-state" and "out" not in j, j
# In one dimension the geodesic is the segment: L = int_{-0.5}^{0.6} sqrt(g) d lambda, computed
# in mpmath from the definitions (tests/reference/make_reference.py, kTwoStateLength); measured
# 9e-14, bound 1e-12.
ref = open(sys.argv[2]).read()
exact = float(ref.split("kTwoStateLength = ")[1].split(";")[0])
assert abs(j["length"] / exact - 1) < 1e-12, (j["length"], exact)
PY
# --points 2 is a lattice path's business only: no word of shooting.
"$taskgeo" geodesic --metric sphere --from 0.6,-0.4 --to 2.3,1.9 --solver lattice --points 2 --json > /dev/null \
  || fail "--points 2 with the lattice exited non-zero"

expect_error_naming "--out" geodesic --metric poincare --from 0,1 --to 1,1
expect_error_naming "--resolution" geodesic --metric poincare --from 0,1 --to 1,1 --solver lattice --resolution -3 --json
expect_error_naming "--interpolation" geodesic --metric poincare --from 0,1 --to 1,1 --interpolation cubic --json
expect_error_naming "--max-evaluations" geodesic --metric poincare --from -1,0.5 --to 1.2,1.5 --solver relax \
  --max-evaluations 100 --json
expect_error_naming "gridworld-exact" geodesic --metric gridworld-exact --env two-state --from 0 --to 1 --json
expect_error "endpoint outside the half-plane" geodesic --metric poincare --from 0,-1 --to 1,1 --out "$dir/x.csv"
expect_error "unknown solver" geodesic --metric poincare --from 0,1 --to 1,1 --solver magic --out "$dir/x.csv"
expect_error "unknown metric" geodesic --metric nosuchfield.npy --from 0,1 --to 1,1 --out "$dir/x.csv"
expect_error "wrong dimension" geodesic --metric sphere --from 0,1,2 --to 1,1 --out "$dir/x.csv"
expect_error_naming length_tolerance geodesic --metric poincare --from 0,1 --to 1,1 --solver relax --length-tolerance -1 --out "$dir/x.csv"
expect_error "bad stencil" geodesic --metric sphere --from 1,1 --to 2,2 --solver lattice --stencil 12 --out "$dir/x.csv"
# A failed solve reports no length or energy (it has no path).
expect_error "budget" geodesic --metric poincare --from -3,0.05 --to 3,0.05 --solver shooting --max-evaluations 2000 \
  --out "$dir/x.csv"
printf '%s' "$last_error" | grep -q "length" && fail "a failed solve reported a length: $last_error"
[ ! -e "$dir/x.csv" ] || fail "a failed solve wrote its output"
# --spectral-algorithm: SLSQP (dense quasi-Newton) meets the half-plane's distance too.
"$taskgeo" geodesic --metric poincare --from -1,0.5 --to 1.2,1.5 --solver spectral --spectral-algorithm LD_SLSQP \
  --json > "$dir/sq.json" || fail "spectral with LD_SLSQP exited non-zero"
python3 - "$dir/sq.json" <<'PY' || fail "spectral LD_SLSQP length"
import json, math, sys
j = json.load(open(sys.argv[1]))
exact = math.acosh(1 + ((1.2 + 1) ** 2 + (1.5 - 0.5) ** 2) / (2 * 0.5 * 1.5))
assert j["converged"] is True and "Sequential Quadratic Programming" in j["message"], j
assert abs(j["length"] / exact - 1) < 1e-9, (j["length"], exact)
PY
# Spectral's default (auto) on the exact grid-world metric, where L-BFGS alone stalls at a relative
# gradient of 9e-6: SLSQP takes over and meets the length relax and shooting agree on
# (0.03178942477 and 0.03178942476, docs/solvers.md).
"$taskgeo" geodesic --metric exact --size 7 --alpha 0.3 --from=-0.8,-0.2 --to=-0.2,-0.8 --solver spectral --json \
  > "$dir/spectral_gw.json" || fail "spectral (auto) on the exact grid-world metric exited non-zero"
python3 - "$dir/spectral_gw.json" <<'PY' || fail "spectral (auto) on the exact grid-world metric"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["converged"] and "L-BFGS" in j["message"] and "SQP" in j["message"], j["message"]
assert abs(j["length"] / 0.031789424765 - 1) < 1e-9, j["length"]
PY
expect_error_naming "--spectral-algorithm" geodesic --metric poincare --from 0,1 --to 1,1 --solver spectral \
  --spectral-algorithm magic --json
printf '%s' "$last_error" | grep -q "magic" || fail "the bad algorithm's name is not in the error: $last_error"

# --smooth on a sampled field: the same smoothed metric as `curriculum
# --smooth` (one code path: the lattice routes' lengths agree), a kernel
# narrower than a cell (radius floor(4 sigma / h + 1/2) = 0) is the identity,
# and two cells of sigma move the route.
"$taskgeo" metric-field --size 5 --alpha 0.3 --range=-1:1 --resolution 21 --threads 1 --out "$dir/f.npy" > /dev/null \
  || fail "metric-field for --smooth"
route=(--from 0.0,0.8 --to 0.8,0.0 --solver lattice --stencil 16)
"$taskgeo" geodesic --metric "$dir/f.npy" "${route[@]}" --smooth 0.2 --smooth-of log --json > "$dir/s2.json" \
  || fail "geodesic --smooth exited non-zero"
"$taskgeo" geodesic --metric "$dir/f.npy" "${route[@]}" --smooth 0.001 --json > "$dir/s0.json" || fail "--smooth 0.001 exited"
"$taskgeo" geodesic --metric "$dir/f.npy" "${route[@]}" --json > "$dir/plain.json" || fail "unsmoothed field route exited"
"$taskgeo" curriculum --env gridworld --size 5 --alpha 0.3 --from 0.0,0.8 --to 0.8,0.0 --stages 10 --schedule geodesic \
  --field "$dir/f.npy" --geodesic-solver lattice --stencil 16 --smooth 0.2 --smooth-of log --json > "$dir/c.json" \
  || fail "curriculum --smooth exited non-zero"
python3 - "$dir/s2.json" "$dir/s0.json" "$dir/plain.json" "$dir/c.json" <<'PY' || fail "geodesic --smooth"
import json, sys
s2, s0, plain, c = (json.load(open(a)) for a in sys.argv[1:5])
assert s2["converged"] and s2["smooth"] == {"sigma": 0.2, "of": "log"}, s2
assert s2["metric"].endswith("-smoothed-log"), s2["metric"]
assert "smooth" not in plain, plain
assert abs(s2["length"] / c["schedule_info"]["length"] - 1) < 1e-12, (s2["length"], c["schedule_info"]["length"])
assert s0["length"] == plain["length"], (s0["length"], plain["length"])
assert abs(s2["length"] / plain["length"] - 1) > 1e-3, (s2["length"], plain["length"])
PY
expect_error_naming "--smooth" geodesic --metric poincare --from 0,1 --to 1,1 --smooth 0.1 --json
expect_error_naming "--smooth" geodesic --metric "$dir/f.npy" --from 0,0.8 --to 0.8,0 --smooth -1 --json
expect_error_naming "--smooth-of" geodesic --metric "$dir/f.npy" --from 0,0.8 --to 0.8,0 --smooth 0.1 --smooth-of cubic --json

# The distance map: the half-plane from (0.5, 0.5), box [0.25, 2.6]^2, 121^2 nodes; the map's
# value at (2, 2) against the closed form, its files, the backtracked path; the same field
# file is one metric for every solver (the interpolant is named).
"$taskgeo" distance-map --metric poincare --from 0.5,0.5 --to 2,2 --box 0.25:2.6 --resolution 121 \
  --out "$dir/map.npy" --path-out "$dir/map_path.csv" --json > "$dir/map.json" || fail "distance-map exited non-zero"
python3 - "$dir/map.json" "$dir/map.npy" <<'PY' || fail "distance-map"
import json, math, sys
j = json.load(open(sys.argv[1]))
exact = math.acosh(1 + (1.5 ** 2 + 1.5 ** 2) / (2 * 0.5 * 2))
assert abs(j["distance"] / exact - 1) < 1e-3, (j["distance"], exact)
assert j["interpolant"] is None and j["order"] == 2 and j["reached"] == 121 * 121, j
def shape(path):  # from the .npy header
    header = open(path, "rb").read(128).decode("latin1")
    return header[header.index("(") : header.index(")") + 1]
stem = sys.argv[2][:-4]
assert shape(sys.argv[2]) == "(121, 121)", shape(sys.argv[2])
assert shape(stem + ".axis0.npy") in ("(121,)", "(121, )"), shape(stem + ".axis0.npy")
assert shape(stem + ".flow.npy") == "(121, 121, 2)", shape(stem + ".flow.npy")
assert abs(j["path_length"] / exact - 1) < 1e-3, (j["path_length"], exact)
PY
for solver in lattice eikonal; do
  "$taskgeo" geodesic --metric "$dir/f.npy" --from 0,0.8 --to 0.5,-0.5 --solver $solver --json > "$dir/s_$solver.json" \
    || fail "$solver on the field exited non-zero"
  grep -q '"interpolant": "limited"' "$dir/s_$solver.json" || fail "$solver: the interpolant is not named"
done
# auto from no start on that grid-world field: the eikonal map refuses the
# rank-one metric's anisotropy (its stencils would leave the grid), the
# lattice route on the field's nodes subdivided to 101 per axis replaces it,
# and relaxation converges below the route.
"$taskgeo" geodesic --metric "$dir/f.npy" --from 0,0.8 --to 0.5,-0.5 --solver auto --json > "$dir/auto.json" \
  || fail "auto on the grid-world field exited non-zero"
python3 - "$dir/auto.json" <<'PY' || fail "auto on the grid-world field"
import json, sys
j = json.load(open(sys.argv[1]))
route, relax = j["stages"][0], j["stages"][1]
assert j["converged"] and route["solver"] == "lattice" and relax["solver"] == "relax", j
assert "101 x 101 nodes" in route["message"], route["message"]
assert "the eikonal route failed" in j["message"] and "anisotropy" in j["message"], j["message"]
assert j["length"] < 0.8 * route["length"], (j["length"], route["length"])
PY
expect_error_naming "--order" distance-map --metric poincare --from 0.5,0.5 --box 0.25:2.6 --order 3 --out "$dir/m.npy"
expect_error_naming "--out" distance-map --metric poincare --from 0.5,0.5 --box 0.25:2.6 --out "$dir/m.txt"
expect_error_naming "--path-out" distance-map --metric poincare --from 0.5,0.5 --box 0.25:2.6 --path-out "$dir/p.csv" \
  --out "$dir/m.npy"
expect_error "a map of an unbounded metric without --box" distance-map --metric poincare --from 0.5,0.5 --out "$dir/m.npy"
echo "geodesic CLI: ok"
