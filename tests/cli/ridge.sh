#!/usr/bin/env bash
# A field never dies of one point, and the exact friction on the ridge of
# grid worlds where double precision underflows (docs/formats.md, point
# statuses; docs/definitions.md §2, the ridge of large grid worlds).
set -u
taskgeo="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/common.bash"
reference="$(dirname "$0")/../reference/gridworld_perron_mpmath.py"

# --precision double cannot hold the metastable ridge: its points fail, the
# field is written with them marked, and the command exits 0 unless --strict.
"$taskgeo" metric-field --size 7 --precision double --range -1:1 --resolution 9 --threads 2 --json \
  --out "$tmp/f.npy" > "$tmp/f.out" 2> "$tmp/f.err" || fail "field with failed points exited $?"
grep -q "points failed" "$tmp/f.err" || fail "no warning on stderr: $(cat "$tmp/f.err")"
/usr/bin/python3 - "$tmp" <<'PY' || fail "field with failed points: files"
import json, sys
import numpy as np
d = sys.argv[1]
out = json.load(open(d + "/f.out"))
status = np.load(d + "/f.status.npy"); zeta = np.load(d + "/f.npy")
meta = json.load(open(d + "/f.json"))
axis = np.load(d + "/f.axis0.npy")
failed = status == 0
assert failed.sum() >= 3 and out["points_failed"] == failed.sum(), (failed.sum(), out)
assert sum(v for k, v in out.items() if k.startswith("points_") and k != "points_per_second") == out["points"]
for i, j in zip(*np.nonzero(failed)):
    assert i == j and axis[i] > 0, (i, j)  # only the ridge lambda_1 = lambda_2 > 0
assert np.isnan(zeta[failed]).all() and np.isfinite(zeta[~failed]).all()
assert len(meta["failures"]) == failed.sum() and "stalled" in meta["failures"][0]["reason"]
PY
echo "ok: failed points marked"

# A path away from the ridge runs on that field; one across it is refused.
"$taskgeo" geodesic --metric "$tmp/f.npy" --from -0.9,-0.9 --to -0.9,-0.4 --solver relax --out "$tmp/g.csv" > /dev/null \
  || fail "geodesic away from the failed points"
expect_error_naming "failed point" geodesic --metric "$tmp/f.npy" --from -0.9,0.9 --to 0.9,0.9 --solver relax \
  --out "$tmp/h.csv"
[ -e "$tmp/h.csv" ] && fail "a refused geodesic left its output"

# --strict: the same field, and exit 1.
"$taskgeo" metric-field --size 7 --precision double --range -1:1 --resolution 9 --threads 2 --strict \
  --out "$tmp/s.npy" > /dev/null 2> "$tmp/s.err" && fail "--strict exited 0 with failed points"
[ -e "$tmp/s.npy" ] || fail "--strict wrote no field"
same_set "$tmp/f" "$tmp/s" || fail "--strict wrote another field"
echo "ok: --strict"

# Precision auto (the default) takes the ridge to extended precision: no point fails.
"$taskgeo" metric-field --size 7 --range -1:1 --resolution 9 --threads 2 --strict --json --out "$tmp/a.npy" \
  > "$tmp/a.out" || fail "auto-precision field"
/usr/bin/python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
assert d["points_failed"] == 0 and d["points_converged-extended"] >= 3, d
' "$tmp/a.out" || fail "auto-precision field counts"
echo "ok: auto precision"

# Against the independent 100-digit computation, when mpmath is there.
if /usr/bin/python3 -c "import mpmath" 2> /dev/null; then
  for case in "7 0.3" "8 0.2" "9 0.25"; do
    set -- $case
    ref=$(/usr/bin/python3 "$reference" "$1" "$2" "$2" 0.2 100) || fail "reference side $1"
    got=$("$taskgeo" friction --size "$1" --lambda "$2,$2" --json) || fail "friction side $1"
    /usr/bin/python3 - "$ref" "$got" <<'PY' || fail "ridge side $1 against mpmath"
import json, sys
from fractions import Fraction
ref, got = json.loads(sys.argv[1]), json.loads(sys.argv[2])
scale = max(abs(v) for row in got["zeta"] for v in row)
worst = 0.0
for i in range(2):
    for j in range(2):
        exact = Fraction(ref["zeta"][i][j])
        err = abs(Fraction(got["zeta"][i][j]) - exact)
        assert err <= Fraction(got["accuracy"]) * Fraction(scale), (i, j, float(err), got["accuracy"])
        worst = max(worst, float(err / abs(exact)))
assert worst < 1e-12, worst
print("side", ref["size"], "relative error", worst, "stated accuracy", got["accuracy"])
PY
  done
  echo "ok: ridge against mpmath"
else
  echo "mpmath absent: the comparison with the 100-digit reference is skipped"
fi
