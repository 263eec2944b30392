#!/usr/bin/env bash
# Regenerates every number of docs/findings.md (the paper's claims, audited)
# and checks each against docs/findings.json: it fails when a number leaves
# its stated tolerance. The long deep-RL runs are not redone: their committed
# logs (docs/results/asac/) are read, and a claim without them is "pending".
#
# Every configuration here was fixed before it was first run (docs/findings.md
# says which and why); nothing is tuned toward the paper's answer.
#
# usage: scripts/findings.sh [OUTDIR]   (default build/findings; env: TASKGEO,
#        THREADS=2 field threads (the T = 2000 field's rounding, and with it
#        where a geodesic's stage lands on the ridge, may depend on it),
#        JOBS=2 concurrent runs, UPDATE=1 rewrites the generated tables of
#        docs/findings.md, CHECK=0 skips the comparison, RECORD=1 writes
#        docs/findings.json from this run instead)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=${1:-$ROOT/build/findings}
TASKGEO=${TASKGEO:-$ROOT/build/apps/taskgeo}
THREADS=${THREADS:-2}
JOBS=${JOBS:-2}
UPDATE=${UPDATE:-0}
CHECK=${CHECK:-1}
RECORD=${RECORD:-0}
[ -x "$TASKGEO" ] || { echo "findings.sh: no taskgeo binary at $TASKGEO (set TASKGEO)" >&2; exit 1; }
mkdir -p "$OUT"/{fields,split,ridge,anneal,route}
T=$TASKGEO
GW="--env gridworld --size 7"
start=$(date +%s)
# Runs command lines (one per input line) JOBS at a time; fails if any fails.
# Each line writes FILE.tmp and renames it, so a rerun skips only what finished.
pool() { xargs -d '\n' -P "$JOBS" -n 1 bash -c 'eval "$1"' _; }
q() { printf '%q ' "$@"; }

# --- the two fields of Figure 1 (101 x 101 over [-1, 1]^2, alpha = 0.2) -----
echo "== fields" >&2
for v in paper exact; do
  [ -f "$OUT/fields/$v.npy" ] && continue
  flags="--method exact"
  [ $v = paper ] && flags="--method truncated --T 2000 --stationary power"
  # shellcheck disable=SC2086
  "$T" metric-field $GW --alpha 0.2 --range=-1:1 --resolution 101 --threads "$THREADS" $flags \
    --out "$OUT/fields/$v.npy" >&2
done

# --- the learner split: 3 endpoint pairs x K in {25, 100, 400} --------------
# Schedules (each made once, under the lag agent): the straight line; the
# geodesic on the paper's T = 2000 field unsmoothed, and Gaussian-smoothed
# (sigma = 0.1) in each of three readings: g itself, its matrix log, log Tr g
# (isotropic); the geodesic on the exact field (all 4-neighbour lattice); the
# regret-optimal lag schedule (lattice DP on the exact field + refinement).
# Agents re-read each schedule's CSV; W always with the exact metric.
PAIRS="0.0,0.8:0.8,0.0 0.2,0.9:0.9,0.2 -0.8,-0.2:-0.2,-0.8"
KS="25 100 400"
AGENTS="lag q:0.1 q:0.5 vi:1 vi:3 vi:10 vi:30"
SCHEDULES="linear paper smooth smoothlog smoothtrace exact optimal"
PF="--metric truncated:2000 --field $OUT/fields/paper.npy --schedule geodesic"
declare -A MAKE=(
  [linear]="--metric exact --schedule linear"
  [paper]="$PF"
  [smooth]="$PF --smooth 0.1 --smooth-of linear"
  [smoothlog]="$PF --smooth 0.1 --smooth-of log"
  [smoothtrace]="$PF --smooth 0.1 --smooth-of log-trace"
  [exact]="--metric exact --field $OUT/fields/exact.npy --schedule geodesic"
  [optimal]="--metric exact --field $OUT/fields/exact.npy --schedule optimal"
)
echo "== learner split: schedules" >&2
for pair in $PAIRS; do for K in $KS; do
  d="$OUT/split/${pair/:/_}_K$K"
  mkdir -p "$d"
  for s in $SCHEDULES; do
    [ -f "$d/$s.make.json" ] && continue
    echo "$(q "$T") curriculum $GW --alpha 0.2 --from ${pair%:*} --to ${pair#*:} --stages $K ${MAKE[$s]} --agent lag --out $(q "$d/$s.csv") --json > $(q "$d/$s.make.json.tmp") && mv $(q "$d/$s.make.json.tmp") $(q "$d/$s.make.json")"
  done
done; done | pool
echo "== learner split: agents" >&2
for pair in $PAIRS; do for K in $KS; do
  d="$OUT/split/${pair/:/_}_K$K"
  for s in $SCHEDULES; do for a in $AGENTS; do
    f="$d/$s.${a//:/}.json"
    [ -f "$f" ] && continue
    echo "$(q "$T") curriculum $GW --alpha 0.2 --schedule $(q "$d/$s.csv") --metric exact --agent $a --json > $(q "$f.tmp") && mv $(q "$f.tmp") $(q "$f")"
  done; done
done; done | pool

# --- the route: 8-neighbour lattice on the paper field (the paper: "allowing
# diagonal motion yielded a qualitatively similar path"), and the smoothed
# route on the 81 x 81 grid issue 16 quotes --------------------------------
echo "== routes" >&2
if [ ! -f "$OUT/fields/paper81.npy" ]; then
  "$T" metric-field $GW --alpha 0.2 --range=-1:1 --resolution 81 --threads "$THREADS" --method truncated \
    --T 2000 --stationary power --out "$OUT/fields/paper81.npy" >&2
fi
route() {  # name, flags
  [ -f "$OUT/route/$1.json" ] && return
  "$T" curriculum $GW --alpha 0.2 --agent lag --json "${@:2}" > "$OUT/route/$1.json.tmp"
  mv "$OUT/route/$1.json.tmp" "$OUT/route/$1.json"
}
# shellcheck disable=SC2086
route paper8 $PF --stencil 8
route smooth81 --metric truncated:2000 --field "$OUT/fields/paper81.npy" --schedule geodesic --smooth 0.1

# --- the ridge: width, Arrhenius law, T = 2000 saturation ------------------
echo "== ridge" >&2
{
  for d in 0 1e-12 1e-9 1e-6 1e-3 0.05; do
    l=$(/usr/bin/python3 -c "print(repr(0.3 + $d))")
    echo "$(q "$T") friction $GW --alpha 0.2 --lambda $l,0.3 --json > $OUT/ridge/width_$d.json"
  done
  for a in 0.1 0.125 0.15 0.175 0.2 0.25 0.3 0.4 0.5; do
    echo "$(q "$T") friction $GW --alpha $a --lambda 0.3,0.3 --json > $OUT/ridge/exact_$a.json"
    echo "$(q "$T") friction $GW --alpha $a --lambda 0.3,0.3 --method truncated --T 2000 --json > $OUT/ridge/trunc_$a.json"
  done
  echo "$(q "$T") friction $GW --alpha 0.2 --lambda -0.5,-0.5 --json > $OUT/ridge/negative.json"
  # The reference code's estimator (the full lag window) against Sokal's and the
  # exact value, at a point where the chain mixes (both weights negative).
  for w in full sokal; do
    echo "$(q "$T") friction $GW --alpha 0.2 --lambda -0.5,-0.5 --method sampled --window $w --samples 5000 --replicas 16 --seed 1 --json > $OUT/ridge/sampled_$w.json"
  done
} | pool

# --- the 1-D case: MEW's d-beta conventions against the exact optimum ------
echo "== annealing" >&2
AN="$GW --lambda 1.0,0.5 --alpha0 0.2 --alpha-final 0.02 --agent lag --json"
{
  for S in 25 100 400; do
    echo "$(q "$T") anneal $AN --steps $S --schedule optimal > $OUT/anneal/optimal_$S.json"
    echo "$(q "$T") anneal $AN --steps $S --schedule mew --convention text --out $OUT/anneal/text_$S.csv > $OUT/anneal/text_$S.json"
  done
  for c in algorithm1 reference-code bregman; do
    echo "$(q "$T") anneal $AN --steps 100 --schedule mew --convention $c > $OUT/anneal/${c}_100.json"
  done
  for w in reference-code sokal; do
    echo "$(q "$T") anneal $AN --steps 100 --schedule mew --convention text --friction sampled --window $w --samples 5000 > $OUT/anneal/sampled_${w}_100.json"
  done
} | pool

echo "== report" >&2
args=("$OUT" "$ROOT/docs/findings.json" --seconds $(( $(date +%s) - start )))
[ "$UPDATE" = 1 ] && args+=(--update "$ROOT/docs/findings.md")
[ "$CHECK" = 1 ] || args+=(--no-check)
[ "$RECORD" = 1 ] && args+=(--record)
/usr/bin/python3 "$ROOT/scripts/findings.py" "${args[@]}" --asac "$ROOT/docs/results/asac"
