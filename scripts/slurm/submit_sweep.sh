#!/bin/bash
# Submits the runs of sweep configs as one Slurm job array (one run per task,
# scripts/slurm/sweep.sbatch) and the merge step after it
# (scripts/slurm/sweep_merge.sbatch: finishes what a failed task left, draws
# Figures 2-4 and the verdict table). Run from the source checkout, on a
# file system the compute nodes see (the configs' "out" directories are
# relative to it); prints the two job ids.
#   scripts/slurm/submit_sweep.sh CONFIG.json [CONFIG.json...]
# TASKGEO names the binary (default: taskgeo on PATH); sbatch's own input
# variables (SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT, ...) apply
# to both jobs.
set -euo pipefail
TASKGEO=${TASKGEO:-taskgeo}
export TASKGEO
here=$(cd "$(dirname "$0")" && pwd)
(($#)) || { echo "usage: scripts/slurm/submit_sweep.sh CONFIG.json [CONFIG.json...]" >&2; exit 2; }
total=0
declare -A config_with
for config in "$@"; do
  runs=$("$TASKGEO" sweep "$config" --list | wc -l)
  ((runs > 0)) || { echo "submit_sweep.sh: $config lists no runs" >&2; exit 2; }
  # Tasks hold the lock of shard I/runs of the out directory: equal counts would collide.
  if [ -n "${config_with[$runs]:-}" ]; then
    echo "submit_sweep.sh: $config and ${config_with[$runs]} both list $runs runs; give them different counts or" \
      "submit them separately" >&2
    exit 2
  fi
  config_with[$runs]=$config
  echo "submit_sweep.sh: $config: $runs runs (array tasks $total-$((total + runs - 1)))"
  total=$((total + runs))
done
array=$(sbatch --parsable --array="0-$((total - 1))" "$here/sweep.sbatch" "$@")
array=${array%%;*}
merge=$(SWEEP_ARRAY_JOB=$array sbatch --parsable --dependency="afterany:$array" "$here/sweep_merge.sbatch" "$@")
merge=${merge%%;*}
echo "submit_sweep.sh: array job $array ($total tasks), merge job $merge (after the array)"
