#!/bin/bash
# The runs of one or more sweep configs as a job array, one run per array
# task: task T takes run T of the configs' runs listed one after the other
# (each config in the order of `taskgeo sweep CONFIG --list`). A requeued
# or preempted task (--requeue) resumes its run from the run's checkpoint.
# Per-run seeds come from the configs, so a run is the same whichever task
# takes it. scripts/slurm/submit_sweep.sh sizes the array and submits the
# merge step (docs/cluster.md); by hand, with R runs in all:
#   sbatch --array=0-$((R - 1)) scripts/slurm/sweep.sbatch CONFIG.json [CONFIG.json...]
# Configs that share an "out" directory must list different run counts (each
# task holds the lock of shard T/R_config of that directory).
#SBATCH --job-name=taskgeo-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=24:00:00
#SBATCH --requeue
#SBATCH --output=sweep-%A_%a.out
set -euo pipefail
TASKGEO=${TASKGEO:-taskgeo}
(($#)) || { echo "usage: sbatch --array=0-N scripts/slurm/sweep.sbatch CONFIG.json [CONFIG.json...]" >&2; exit 2; }
task=${SLURM_ARRAY_TASK_ID:?sweep.sbatch runs as a job array task (sbatch --array=...)}
index=$task
for config in "$@"; do
  runs=$("$TASKGEO" sweep "$config" --list | wc -l)
  if ((index < runs)); then
    echo "sweep.sbatch: array task $task is run $index of $runs in $config (restart ${SLURM_RESTART_COUNT:-0})"
    exec "$TASKGEO" sweep "$config" --shard "$index/$runs"
  fi
  index=$((index - runs))
done
echo "sweep.sbatch: array task $task is beyond the $((task - index)) runs of $*" >&2
exit 2
