#!/usr/bin/env bash
# taskgeo anneal end to end: every schedule lands on alpha_final in S steps,
# the optimum is below the others, the CSV is complete; bad input gives one
# line on stderr and a non-zero exit.
set -u
taskgeo="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/common.bash"

run() {  # name schedule extra-args...
  local name="$1" s="$2"; shift 2
  "$taskgeo" anneal --env gridworld --size 5 --lambda 1.0,0.5 --alpha0 0.2 --alpha-final 0.02 --steps 20 \
    --schedule "$s" "$@" --out "$tmp/$name.csv" --json > "$tmp/$name.json" || fail "anneal --schedule $s exited $?"
}
run optimal optimal --grid-points 300
run mew mew --convention text
run linear-beta linear-beta
run exp exp
run entropy-target entropy-target --agent lag
run vi mew --convention bregman --agent vi:3
run lb-lag linear-beta --agent lag
run lb-vi linear-beta --agent vi:3
/usr/bin/python3 - "$tmp" "$(dirname "$0")/../reference/reference_values.h" <<'PY' || fail "anneal outputs"
import csv, json, sys
d = sys.argv[1]
res = {s: json.load(open(f"{d}/{s}.json")) for s in ("optimal", "linear-beta", "exp", "entropy-target", "mew")}
for s, j in res.items():
    assert j["final_alpha"] == 0.02 and len(j["alphas"]) == 21 and j["alphas"][0] == 0.2, s
    assert j["cumulative_regret"] > 0, s
    rows = list(csv.DictReader(open(f"{d}/{s}.csv")))
    assert len(rows) == 21 and abs(float(rows[-1]["cumulative_regret"]) - j["cumulative_regret"]) < 1e-12, s
for s in ("linear-beta", "exp", "entropy-target", "mew"):
    assert res["optimal"]["cumulative_regret"] < res[s]["cumulative_regret"], s
vi = json.load(open(f"{d}/vi.json"))
# Consistency only (the MEW schedule depends on the estimated friction): three warm-started
# soft VI sweeps per stage track this small grid world to rounding, never materially negative.
assert vi["agent"] == "vi:3" and vi["convention"] == "bregman" and vi["cumulative_regret"] > -1e-12
# Values: on the fixed linear-beta schedule the cumulative regret of lag and vi:3 against
# tests/reference (mpmath, 60 digits): lag agrees to 4e-12 relative (bound 3e-13 + 1.5e-12 relative,
# as reference_values_test.cpp); vi:3's exact regret is 2.4e-25, below double rounding.
ref = open(sys.argv[2]).read()
for name, key in (("lb-lag", "kLinearBetaLagRegret"), ("lb-vi", "kLinearBetaVi3Regret")):
    want = float(ref.split(key + " = ")[1].split(";")[0])
    got = json.load(open(f"{d}/{name}.json"))["cumulative_regret"]
    assert abs(got - want) <= 3e-13 + 1.5e-12 * want, (name, got, want)
PY

expect_error_naming "alpha_final" anneal --alpha0 0.1 --alpha-final 0.2
expect_error_naming "sqrt" anneal --convention sqrt
expect_error_naming "vi:0" anneal --agent vi:0
expect_error_naming "cosine" anneal --schedule cosine
expect_error_naming "steps" anneal --steps 0
echo "anneal CLI: ok"
