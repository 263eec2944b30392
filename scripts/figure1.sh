#!/usr/bin/env bash
# The paper's Figure 1, regenerated in three versions (docs/curricula.md):
#   paper:    T = 2000 truncated friction, mu by power iteration, 4-neighbour
#             lattice geodesic on the 101 x 101 grid over (-1, 1)^2, the field
#             as computed (the reading in which "smoothed" is only the display);
#   smoothed: the same field, the route found after a Gaussian filter of
#             sigma = 0.1 lambda units (the reading in which the route was
#             drawn on the smoothed panel), three ways: on g itself
#             (`--smooth 0.1`, geodesic), on its matrix log (`--smooth-of
#             log`, geodesic-log) and on log Tr g as an isotropic metric
#             (`--smooth-of log-trace`, geodesic-trace: the panel's scalar);
#   exact:    T = infinity friction on the same grid, 4-neighbour lattice.
# Each: the straight line, the straight line at constant metric speed, the
# geodesic and the regret-optimal lag schedule, K = 100, from (0.0, 0.8) to
# (0.8, 0.0), 7 x 7 grid world at alpha = 0.2, under the lag, vi:M and q:ETA
# agents. Regret and predicted work always use the unsmoothed friction, so
# the smoothed version shares the paper's straight line and optimal runs; W is
# the version's own metric for the lag runs, the exact one for the others (W
# does not depend on the agent, and the exact sum costs 1/80 of T = 2000's).
# The C++ side writes every number into OUTDIR/data; the plot only reads them.
#
# usage: scripts/figure1.sh OUTDIR     (env: TASKGEO=path/to/taskgeo, THREADS=0,
#        JOBS=2 concurrent curriculum runs, RESOLUTION=101, STAGES=100,
#        AGENTS="lag vi:5 q:0.2", SMOOTH=0.1, PLOT=1)
set -euo pipefail
OUT=${1:?usage: scripts/figure1.sh OUTDIR}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
TASKGEO=${TASKGEO:-$ROOT/build/apps/taskgeo}
THREADS=${THREADS:-0}
JOBS=${JOBS:-2}
RESOLUTION=${RESOLUTION:-101}
STAGES=${STAGES:-100}
AGENTS=${AGENTS:-"lag vi:5 q:0.2"}
SMOOTH=${SMOOTH:-0.1}
PLOT=${PLOT:-1}
SIZE=7
ALPHA=0.2
FROM=0.0,0.8
TO=0.8,0.0
[ -x "$TASKGEO" ] || { echo "figure1.sh: no taskgeo binary at $TASKGEO (set TASKGEO)" >&2; exit 1; }
DATA=$OUT/data
mkdir -p "$DATA/paper" "$DATA/smoothed" "$DATA/exact"
COMMON="--env gridworld --size $SIZE --alpha $ALPHA --from $FROM --to $TO --stages $STAGES"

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

# One curriculum run as a command line: version, metric, kind, schedule, agent, extra flags.
cmd() {
  local v=$1 metric=$2 kind=$3 schedule=$4 agent=$5; shift 5
  local tag=${agent//:/}
  printf '%q curriculum %s --metric %s --schedule %q --agent %s --out %q --json %s > %q\n' \
    "$TASKGEO" "$COMMON" "$metric" "$schedule" "$agent" "$DATA/$v/$kind.$tag.csv" "$*" "$DATA/$v/$kind.$tag.json"
}
# Runs a list of command lines JOBS at a time; fails if any fails.
pool() { xargs -d '\n' -P "$JOBS" -n 1 bash -c 'eval "$1"' _; }

PF="--field $DATA/paper/field.npy"
EF="--field $DATA/exact/field.npy"
# The lag runs make the schedules (the optimal one depends on theta* only,
# the same in both fields); the other agents re-read them from the CSV.
echo "== schedules (lag agent)" >&2
{
  cmd exact exact optimal optimal lag "$EF"
  cmd paper truncated:2000 linear linear lag
  cmd paper truncated:2000 linear-metric-speed linear-metric-speed lag "$PF"
  cmd paper truncated:2000 geodesic geodesic lag "$PF"
  cmd smoothed truncated:2000 linear-metric-speed linear-metric-speed lag "$PF --smooth $SMOOTH"
  cmd smoothed truncated:2000 geodesic geodesic lag "$PF --smooth $SMOOTH"
  cmd smoothed truncated:2000 geodesic-log geodesic lag "$PF --smooth $SMOOTH --smooth-of log"
  cmd smoothed truncated:2000 geodesic-trace geodesic lag "$PF --smooth $SMOOTH --smooth-of log-trace"
  cmd exact exact linear linear lag
  cmd exact exact linear-metric-speed linear-metric-speed lag "$EF"
  cmd exact exact geodesic geodesic lag "$EF --geodesic-solver lattice --stencil 4"
} | pool
echo "== other agents" >&2
{
  cmd paper truncated:2000 optimal "$DATA/exact/optimal.lag.csv" lag
  for v in paper smoothed exact; do
    for kind in linear linear-metric-speed geodesic geodesic-log geodesic-trace optimal; do
      [ -f "$DATA/$v/$kind.lag.csv" ] || continue
      # With the exact W the straight line and optimal runs are the exact version's.
      [ $v != exact ] && { [ $kind = linear ] || [ $kind = optimal ]; } && continue
      for agent in $AGENTS; do
        [ "$agent" = lag ] && continue
        cmd $v exact $kind "$DATA/$v/$kind.lag.csv" "$agent"
      done
    done
  done
} | pool
for agent in $AGENTS; do
  tag=${agent//:/}
  for kind in linear optimal; do
    [ "$agent" = lag ] || cp "$DATA/exact/$kind.$tag.csv" "$DATA/exact/$kind.$tag.json" "$DATA/paper/"
    cp "$DATA/paper/$kind.$tag.csv" "$DATA/paper/$kind.$tag.json" "$DATA/smoothed/"
  done
done

# One table of every run (the per-stage numbers stay in the CSVs).
/usr/bin/python3 - "$DATA" "$STAGES" "$ALPHA" "$SMOOTH" <<'PY'
import glob, json, os, sys
data, stages, alpha, smooth = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
runs = []
for path in sorted(glob.glob(os.path.join(data, "*", "*.*.json"))):
    j = json.load(open(path))
    runs.append({"version": os.path.basename(os.path.dirname(path)),
                 "schedule": os.path.basename(path).split(".")[0], "agent": j["agent"], "metric": j["metric"],
                 "cumulative_regret": j["cumulative_regret"], "predicted_excess_work": j["predicted_excess_work"],
                 "ratio": j["ratio"], "schedule_info": j.get("schedule_info")})
json.dump({"stages": stages, "alpha": alpha, "smooth": smooth, "runs": runs},
          open(os.path.join(data, "summary.json"), "w"), indent=1)
for r in runs:
    print(f"{r['version']:8s} {r['schedule']:20s} {r['agent']:6s} regret {r['cumulative_regret']:.6g} "
          f"predicted {r['predicted_excess_work']:.6g} ratio {r['ratio']:.4g}")
PY

if [ "$PLOT" = 1 ]; then
  /usr/bin/python3 "$ROOT/scripts/plot_figure1.py" "$DATA" "$OUT" --size $SIZE --smooth "$SMOOTH"
  echo "wrote $OUT/figure1_{paper,smoothed,exact}.{png,pdf}" >&2
fi
