#!/usr/bin/env bash
# The deep-RL validation runs of docs/results/asac/README.md, one sweep after
# another, one training process per driver. Restart it to resume: finished
# runs are skipped and interrupted ones continue from their checkpoints.
#
#   scripts/asac_validation.sh freeze [COMMIT]
#                                       build taskgeo{,-rl} of COMMIT (default
#                                       HEAD) in a clean worktree and copy them
#                                       and every sweep config to $ASAC_BIN
#                                       (with the commit)
#   scripts/asac_validation.sh run [SWEEP...]
#                                       run (or resume) the named sweeps, or
#                                       every sweep in priority order, from the
#                                       frozen copy; logs in $ASAC_RUNS
#   scripts/asac_validation.sh run --shard I/N [SWEEP...]
#                                       the same for shard I of N of each sweep
#                                       (lane driver-shard-I-of-N): two shard
#                                       lanes share a task directory, which two
#                                       whole sweeps cannot
#   scripts/asac_validation.sh restore  copy the finished runs of
#                                       docs/results/asac/ into $ASAC_RUNS, so
#                                       that a fresh machine skips them
#   scripts/asac_validation.sh collect  copy log.csv, run.json, provenance.jsonl,
#                                       summary.json of every finished run into
#                                       docs/results/asac/
#
# Started in the background as
#   setsid nohup scripts/asac_validation.sh run > "$ASAC_RUNS/driver.out" 2>&1 &
# it holds $ASAC_RUNS/driver.lock while it runs (a second copy refuses to
# start), and $ASAC_RUNS/driver.pgid names its process group: stop it with
#   kill -- -"$(cat "$ASAC_RUNS/driver.pgid")"
# (the group includes the sweep and its training child). A driver given
# sweep names is a second lane: its files are driver-<first sweep>.lock and
# .pgid, so two lanes can run side by side. Sweeps writing the same task
# directory never run at once (the sweep locks its output directory); a lane
# that meets a sweep held by the other lane reports it and goes on.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
bin="${ASAC_BIN:-/work/runs/bin}"
runs="${ASAC_RUNS:-/work/runs/asac}"
# In priority order: Figure 2 on the small task seed by seed, Humanoid, then
# the speed (Figure 3) and recency (Figure 4) sweeps.
sweeps=(half-cheetah_fig2_seed0 half-cheetah_fig2_seed1 half-cheetah_fig2_seed2 humanoid_200k
        half-cheetah_fig3 half-cheetah_fig4)

case "${1:-}" in
  freeze)
    commit=$(git -C "$repo" rev-parse --verify "${2:-HEAD}^{commit}")
    src="$bin/src"
    mkdir -p "$bin/sweeps"
    # A worktree of the commit itself: nothing uncommitted can reach the binary.
    git -C "$repo" worktree remove --force "$src" 2>/dev/null || rm -rf "$src"
    git -C "$repo" worktree add --detach "$src" "$commit" > /dev/null
    cmake -S "$src" -B "$src/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DTASKGEO_BUILD_TESTS=OFF \
      -DTASKGEO_BUILD_BENCH=OFF -DTASKGEO_BUILD_PYTHON=OFF > "$bin/build.log" 2>&1 || { cat "$bin/build.log"; exit 1; }
    ninja -C "$src/build" taskgeo taskgeo-rl >> "$bin/build.log" 2>&1 || { tail -30 "$bin/build.log"; exit 1; }
    # taskgeo hands train and sweep to taskgeo-rl beside it: both are frozen.
    for exe in taskgeo-rl taskgeo; do
      cp "$src/build/apps/$exe" "$bin/$exe.new" && mv "$bin/$exe.new" "$bin/$exe"
    done
    cp "$src"/rl/asac/sweeps/*.json "$bin/sweeps/"
    echo "$commit" > "$bin/COMMIT"
    echo "frozen $commit into $bin"
    ;;
  run)
    shift
    lane=driver
    shard=()
    if [ "${1:-}" = --shard ]; then
      shard=(--shard "$2")
      lane="driver-shard-${2/\//-of-}"
      shift 2
    fi
    if [ "$#" -gt 0 ]; then
      for s in "$@"; do
        [ -f "$bin/sweeps/$s.json" ] || { echo "asac_validation: no frozen sweep named '$s' in $bin/sweeps" >&2; exit 2; }
      done
      sweeps=("$@")
      [ "${#shard[@]}" -gt 0 ] || lane="driver-$1"
    fi
    # One kernel setting on every machine (docs/results/asac/protocol-c.md):
    # AVX2 kernels for OpenBLAS, libtorch and oneDNN. A machine that sets one
    # of these to something else runs no lane.
    for setting in OPENBLAS_CORETYPE=Haswell ATEN_CPU_CAPABILITY=avx2 ONEDNN_MAX_CPU_ISA=AVX2; do
      name=${setting%%=*}
      want=${setting#*=}
      have=${!name-}
      if [ -n "$have" ] && [ "$have" != "$want" ]; then
        echo "asac_validation: $name is '$have' on this machine; the runs use $want, so no lane runs here" >&2
        exit 2
      fi
      export "$name=$want"
    done
    mkdir -p "$runs"
    exec 9> "$runs/$lane.lock"
    flock -n 9 || { echo "asac_validation: already running (lock $runs/$lane.lock)" >&2; exit 1; }
    ps -o pgid= $$ | tr -d ' ' > "$runs/$lane.pgid"
    cd "$runs"
    for s in "${sweeps[@]}"; do
      out=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["out"])' "$bin/sweeps/$s.json")
      mkdir -p "$out"
      cp "$bin/COMMIT" "$out/COMMIT"
      echo "$(date -u +%FT%TZ) sweep $s (binary of commit $(cat "$bin/COMMIT"))"
      "$bin/taskgeo" sweep "${shard[@]}" "$bin/sweeps/$s.json" ||
        echo "$(date -u +%FT%TZ) sweep $s stopped with exit $? (held by the other lane, or a run failed: see above)"
    done
    echo "$(date -u +%FT%TZ) all sweeps done"
    ;;
  restore)
    for src in "$repo"/docs/results/asac/*/*/; do
      [ -f "$src/summary.json" ] || continue
      task=$(basename "$(dirname "$src")")
      name=$(basename "$src")
      dir="$runs/$task/$name"
      [ -e "$dir" ] && continue
      mkdir -p "$dir"
      for f in log.csv run.json provenance.jsonl summary.json COMMIT; do
        [ -f "$src/$f" ] && cp "$src/$f" "$dir/"
      done
      echo "restored $task/$name"
    done
    ;;
  collect)
    # Finished runs only: a partial run is never a result (protocol-c.md), and
    # an interrupted one resumes or restarts from its own directory.
    for dir in "$runs"/*/*/; do
      [ -f "$dir/summary.json" ] || continue
      task=$(basename "$(dirname "$dir")")
      name=$(basename "$dir")
      dest="$repo/docs/results/asac/$task/$name"
      mkdir -p "$dest"
      for f in log.csv run.json provenance.jsonl summary.json; do
        [ -f "$dir/$f" ] && cp "$dir/$f" "$dest/"
      done
      # A run's own COMMIT (a finished run restored from the committed logs
      # keeps the binary that made it) wins over its task directory's.
      if [ -f "$dir/COMMIT" ]; then cp "$dir/COMMIT" "$dest/COMMIT"
      elif [ -f "$runs/$task/COMMIT" ]; then cp "$runs/$task/COMMIT" "$dest/COMMIT"; fi
    done
    echo "collected into $repo/docs/results/asac/"
    ;;
  *)
    echo "usage: $0 freeze | run [--shard I/N] [SWEEP...] | restore | collect" >&2
    exit 2
    ;;
esac
