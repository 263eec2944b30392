#!/usr/bin/env bash
# The paper's Figure 1, regenerated in two versions (docs/curricula.md):
#   paper: T = 2000 truncated friction, mu by power iteration, 4-neighbour
#          lattice geodesic on the 101 x 101 grid over (-1, 1)^2;
#   exact: T = infinity friction on the same grid, 4-neighbour lattice geodesic
#          (the paper's stencil; 8/16 neighbours and auto now take 11-65 ms
#          and 0.23 s on this field, docs/solvers.md, but the figure has not
#          been regenerated with them: docs/curricula.md).
# Both: the straight line, the straight line at constant metric speed, the
# geodesic and the regret-optimal lag schedule, K = 100, from (0.0, 0.8) to
# (0.8, 0.0), 7 x 7 grid world at alpha = 0.2, each under the lag, vi:M and
# q:ETA agents. The C++ side writes every number into OUTDIR/data; the
# plotting step only reads them.
#
# usage: scripts/figure1.sh OUTDIR     (env: TASKGEO=path/to/taskgeo, THREADS=0,
#                                       RESOLUTION=101, STAGES=100, AGENTS="lag vi:5 q:0.2")
set -euo pipefail
OUT=${1:?usage: scripts/figure1.sh OUTDIR}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
TASKGEO=${TASKGEO:-$ROOT/build/apps/taskgeo}
THREADS=${THREADS:-0}
RESOLUTION=${RESOLUTION:-101}
STAGES=${STAGES:-100}
AGENTS=${AGENTS:-"lag vi:5 q:0.2"}
SIZE=7
ALPHA=0.2
FROM=0.0,0.8
TO=0.8,0.0
[ -x "$TASKGEO" ] || { echo "figure1.sh: no taskgeo binary at $TASKGEO (set TASKGEO)" >&2; exit 1; }
DATA=$OUT/data
mkdir -p "$DATA/paper" "$DATA/exact"
COMMON=(--env gridworld --size $SIZE --alpha $ALPHA --from $FROM --to $TO --stages $STAGES)

field() {  # version, friction flags...
  local v=$1; shift
  if [ ! -f "$DATA/$v/field.npy" ]; then
    echo "== metric field ($v)" >&2
    "$TASKGEO" metric-field --size $SIZE --alpha $ALPHA --range=-1:1 --resolution "$RESOLUTION" \
      --threads "$THREADS" --out "$DATA/$v/field.npy" "$@" >&2
  fi
}
field paper --method truncated --T 2000 --stationary power
field exact --method exact

run() {  # version, metric, kind, schedule, agent, extra flags...
  local v=$1 metric=$2 kind=$3 schedule=$4 agent=$5; shift 5
  local tag=${agent//:/}
  [ "$agent" = lag ] && tag=lag
  echo "== $v $kind $agent" >&2
  "$TASKGEO" curriculum "${COMMON[@]}" --metric "$metric" --schedule "$schedule" --agent "$agent" \
    --out "$DATA/$v/$kind.$tag.csv" --json "$@" > "$DATA/$v/$kind.$tag.json"
}

# The lag runs make the schedules; the other agents re-read them from the CSV.
run paper truncated:2000 linear linear lag
run paper truncated:2000 linear-metric-speed linear-metric-speed lag --field "$DATA/paper/field.npy"
run paper truncated:2000 geodesic geodesic lag --field "$DATA/paper/field.npy"
run exact exact linear linear lag
run exact exact linear-metric-speed linear-metric-speed lag --field "$DATA/exact/field.npy"
run exact exact geodesic geodesic lag --field "$DATA/exact/field.npy" --geodesic-solver lattice --stencil 4
# The optimal lag schedule depends on theta* only (the same in both fields).
run exact exact optimal optimal lag --field "$DATA/exact/field.npy"
run paper truncated:2000 optimal "$DATA/exact/optimal.lag.csv" lag
for v in paper exact; do
  metric=exact
  [ $v = paper ] && metric=truncated:2000
  for kind in linear linear-metric-speed geodesic optimal; do
    for agent in $AGENTS; do
      [ "$agent" = lag ] && continue
      run $v $metric $kind "$DATA/$v/$kind.lag.csv" "$agent"
    done
  done
done

# One table of every run (the per-stage numbers stay in the CSVs).
/usr/bin/python3 - "$DATA" "$STAGES" "$ALPHA" <<'PY'
import glob, json, os, sys
data, stages, alpha = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
runs = []
for path in sorted(glob.glob(os.path.join(data, "*", "*.*.json"))):
    j = json.load(open(path))
    runs.append({"version": os.path.basename(os.path.dirname(path)),
                 "schedule": os.path.basename(path).split(".")[0], "agent": j["agent"], "metric": j["metric"],
                 "cumulative_regret": j["cumulative_regret"], "predicted_excess_work": j["predicted_excess_work"],
                 "ratio": j["ratio"], "schedule_info": j.get("schedule_info")})
json.dump({"stages": stages, "alpha": alpha, "runs": runs}, open(os.path.join(data, "summary.json"), "w"), indent=1)
for r in runs:
    print(f"{r['version']:6s} {r['schedule']:20s} {r['agent']:6s} regret {r['cumulative_regret']:.6g} "
          f"predicted {r['predicted_excess_work']:.6g} ratio {r['ratio']:.4g}")
PY

/usr/bin/python3 "$ROOT/scripts/plot_figure1.py" "$DATA" "$OUT" --size $SIZE
echo "wrote $OUT/figure1_paper.{png,pdf} and $OUT/figure1_exact.{png,pdf}" >&2
