#!/usr/bin/env bash
# `taskgeo curriculum` end to end on a small grid world: every schedule kind,
# the JSON keys, the atomic CSV, and one-line errors for bad input.
set -u
taskgeo="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/common.bash"
common=(--env gridworld --size 5 --alpha 0.3 --from 0.0,0.8 --to 0.8,0.0 --stages 10)

check() {  # json, expected schedule kind
  /usr/bin/python3 -c '
import json, sys
d = json.loads(sys.argv[1])
for k in ("cumulative_regret", "predicted_excess_work", "ratio", "points", "regret", "predicted", "agent", "schedule"):
    assert k in d, k
assert d["schedule"] == sys.argv[2], d["schedule"]
assert len(d["points"]) == 11 and len(d["regret"]) == 11, len(d["points"])
assert d["cumulative_regret"] >= 0 and d["predicted_excess_work"] >= 0
assert abs(d["points"][0][0]) < 1e-12 and abs(d["points"][0][1] - 0.8) < 1e-12, d["points"][0]
assert abs(d["points"][-1][0] - 0.8) < 1e-12 and abs(d["points"][-1][1]) < 1e-12, d["points"][-1]
assert abs(sum(d["regret"]) - d["cumulative_regret"]) < 1e-12
' "$1" "$2" || fail "$2 json"
}

json=$("$taskgeo" curriculum "${common[@]}" --schedule linear --agent lag --out "$tmp/linear.csv" --json) || fail "linear exited"
check "$json" linear
[ -f "$tmp/linear.csv" ] && head -1 "$tmp/linear.csv" | grep -q '^stage,lambda_1,lambda_2,regret,cumulative_regret' || fail "csv header"
[ "$(wc -l < "$tmp/linear.csv")" -eq 12 ] || fail "csv rows"
ls "$tmp" | grep -q tmp && fail "temporary file left behind"

# Values, not only shapes: the cumulative regret and W of the 3 x 3 case of tests/reference (mpmath,
# 60 digits; docs/testing.md) through the command line, to the bounds of reference_values_test.cpp.
for agent in lag vi:1 vi:3 q:0.3; do
  "$taskgeo" curriculum --env gridworld --size 3 --alpha 0.3 --from 0.0,0.8 --to 0.8,-0.3 --stages 6 --schedule linear \
    --agent "$agent" --json > "$tmp/ref-$agent.json" || fail "reference case $agent exited"
done
/usr/bin/python3 - "$tmp" "$(dirname "$0")/../reference/reference_values.h" <<'PY' || fail "regret and W against tests/reference"
import json, re, sys
case = open(sys.argv[2]).read().split('{"grid3", ')[1].split("}}},")[0]
want_w = float(re.search(r"\}, ([-+0-9.e]+), 4, \{\{", case).group(1))
agents = re.findall(r'\{"([a-z:0-9.]+)", \{[^{}]*\}, ([-+0-9.e]+)\}', case)
assert [a for a, _ in agents] == ["lag", "vi:1", "vi:3", "q:0.3"], agents
for agent, cumulative in agents:
    j = json.load(open(f"{sys.argv[1]}/ref-{agent}.json"))
    assert abs(j["cumulative_regret"] - float(cumulative)) <= 3e-13 + 1.5e-12 * float(cumulative), (agent, j["cumulative_regret"], cumulative)
    assert abs(j["predicted_excess_work"] - want_w) <= 3e-13 + 1.5e-12 * want_w, (agent, j["predicted_excess_work"], want_w)
PY

"$taskgeo" metric-field --size 5 --alpha 0.3 --range=-1:1 --resolution 21 --threads 1 --out "$tmp/f.npy" > /dev/null || fail "field"
json=$("$taskgeo" curriculum "${common[@]}" --schedule geodesic --field "$tmp/f.npy" --geodesic-solver lattice --agent vi:3 --json) || fail "geodesic exited"
check "$json" geodesic
json=$("$taskgeo" curriculum "${common[@]}" --schedule linear-metric-speed --field "$tmp/f.npy" --agent q:0.5 --json) || fail "metric-speed exited"
check "$json" linear-metric-speed
# --smooth: the route on the Gaussian-smoothed log-metric; regret and W still
# on the field's own metric, so sigma = 0 is the unsmoothed run exactly.
json=$("$taskgeo" curriculum "${common[@]}" --schedule geodesic --field "$tmp/f.npy" --smooth 0.2 --json) || fail "smoothed geodesic exited"
check "$json" geodesic
json0=$("$taskgeo" curriculum "${common[@]}" --schedule geodesic --field "$tmp/f.npy" --smooth 0 --json) || fail "smooth 0 exited"
json_plain=$("$taskgeo" curriculum "${common[@]}" --schedule geodesic --field "$tmp/f.npy" --json) || fail "geodesic exited"
/usr/bin/python3 -c '
import json, sys
s, z, p = (json.loads(a) for a in sys.argv[1:4])
assert s["schedule_info"]["smooth"] == 0.2 and s["schedule_info"]["smooth_of"] == "linear"
assert z["schedule_info"]["smooth"] == 0
assert z["points"] == p["points"] and z["cumulative_regret"] == p["cumulative_regret"]
assert s["points"] != p["points"], "sigma = 0.2 (2 cells) left the route unchanged"
' "$json" "$json0" "$json_plain" || fail "--smooth"
json=$("$taskgeo" curriculum "${common[@]}" --schedule optimal --field "$tmp/f.npy" --refine-iterations 5 --json --out "$tmp/opt.csv") || fail "optimal exited"
check "$json" optimal
json_file=$("$taskgeo" curriculum "${common[@]}" --schedule "$tmp/opt.csv" --agent lag --json) || fail "file schedule exited"
check "$json_file" file
/usr/bin/python3 -c '
import json, sys
a, b = json.loads(sys.argv[1]), json.loads(sys.argv[2])
assert abs(a["cumulative_regret"] - b["cumulative_regret"]) < 1e-12, (a["cumulative_regret"], b["cumulative_regret"])
' "$json" "$json_file" || fail "a schedule read back from its CSV costs the same"
json=$("$taskgeo" curriculum "${common[@]}" --schedule linear --metric truncated:200 --json) || fail "truncated exited"
check "$json" linear

expect_error "unknown schedule" curriculum "${common[@]}" --schedule straight
expect_error "bad agent" curriculum "${common[@]}" --agent vi:0
expect_error "bad metric" curriculum "${common[@]}" --metric truncated:x
expect_error "zero stages" curriculum --stages 0
expect_error "bad from" curriculum --from 0.1
expect_error "metric mismatch" curriculum "${common[@]}" --schedule geodesic --field "$tmp/f.npy" --metric truncated:2000
expect_error "off-lattice end" curriculum --env gridworld --size 5 --alpha 0.3 --from 0.05,0.8 --to 0.8,0 --schedule optimal --field "$tmp/f.npy"
expect_error "smooth on a straight line" curriculum "${common[@]}" --schedule linear --smooth 0.1
expect_error "bad smooth-of" curriculum "${common[@]}" --schedule geodesic --field "$tmp/f.npy" --smooth 0.1 --smooth-of cubic
expect_error "negative smooth" curriculum "${common[@]}" --schedule geodesic --field "$tmp/f.npy" --smooth -0.1
printf 'lambda_1,lambda_2\n0,0.8\n0.4,oops\n' > "$tmp/bad.csv"
expect_error "bad csv" curriculum "${common[@]}" --schedule "$tmp/bad.csv"
echo "curriculum: passed"
