#!/usr/bin/env bash
# The taskgeo command line end to end: real numbers out, one-line errors and
# non-zero exits for bad input.
set -u
taskgeo="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/common.bash"

json=$("$taskgeo" solve --env gridworld --size 7 --alpha 0.2 --lambda 0.3,0.3 --json) || fail "solve exited $?"
/usr/bin/python3 -c 'import json,sys; d=json.loads(sys.argv[1]); assert abs(d["gain"]-0.530574390369217)<1e-12, d["gain"]' "$json" || fail "solve gain"

json=$("$taskgeo" friction --env gridworld --alpha 0.2 --lambda 0.3,0.3 --json) || fail "friction exited $?"
/usr/bin/python3 -c '
import json,sys
d=json.loads(sys.argv[1])
for k in ("gain","zeta","metric","method","accuracy"): assert k in d, k
assert abs(d["zeta"][0][0]/2.59547836626e9-1)<1e-8, d["zeta"]
' "$json" || fail "friction json"

json=$("$taskgeo" friction --lambda 0.3,0.3 --method truncated --T 2000 --json) || fail "truncated exited $?"
# 2209.9034798707617: the sum of lags 0..2000 in 60-digit arithmetic (tests/reference/make_reference.py);
# the CLI's power-iteration law gives it to 1.1e-11 (tests/geometry/friction_test.cpp), bound 1e-9.
/usr/bin/python3 -c 'import json,sys; d=json.loads(sys.argv[1]); assert d["method"]=="truncated" and abs(d["zeta"][0][0]/2209.9034798707617-1)<1e-9, d["zeta"]' "$json" || fail "truncated"

"$taskgeo" metric-field --size 5 --range -1:1 --resolution 7 --out "$tmp/f.npy" > /dev/null || fail "metric-field"
/usr/bin/python3 -c '
import numpy as np,sys
z=np.load(sys.argv[1]+"/f.npy"); a=np.load(sys.argv[1]+"/f.axis0.npy")
assert z.shape==(7,7,2,2) and a.shape==(7,) and np.isfinite(z).all()
' "$tmp" || fail "metric-field output"

# The MDP file path: save nothing by hand, write a JSON MDP.
cat > "$tmp/bad.json" <<'JSON'
{"num_states": 2, "num_actions": 1, "transitions": [[0,0,0,0.7],[0,0,1,0.2],[1,0,0,1.0]], "features": [[1],[0]]}
JSON
cat > "$tmp/good.json" <<'JSON'
{"num_states": 2, "num_actions": 1, "transitions": [[0,0,0,0.7],[0,0,1,0.3],[1,0,0,1.0]], "features": [[1],[0]]}
JSON
"$taskgeo" solve --env json --mdp "$tmp/good.json" --lambda 1 > /dev/null || fail "json MDP"

expect_error "alpha <= 0" solve --alpha 0
expect_error "malformed lambda" solve --lambda 0.3,x
expect_error "wrong lambda size" solve --lambda 0.3
expect_error "NaN lambda" friction --lambda nan,0
expect_error "unknown option" solve --bogus
expect_error "non-stochastic MDP" solve --env json --mdp "$tmp/bad.json" --lambda 1
expect_error "missing MDP file" solve --env json --mdp "$tmp/none.json" --lambda 1
expect_error "bad method" friction --method magic
echo "1 passed, 0 failed"
