#!/bin/bash
# A sweep of `taskgeo train` runs as a job array: task I of N runs the runs
# whose index (the order of `taskgeo sweep CONFIG --list`) is I mod N; each
# run resumes from its checkpoint when the task is requeued. Per-run seeds
# come from the config, so a run is the same whichever task takes it.
#   sbatch scripts/slurm/sweep.sbatch rl/asac/sweeps/humanoid_fig2.json
#SBATCH --job-name=taskgeo-sweep
#SBATCH --array=0-19
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --time=24:00:00
#SBATCH --requeue
#SBATCH --output=sweep-%A_%a.out
set -euo pipefail
TASKGEO=${TASKGEO:-taskgeo}
CONFIG=${1:?usage: sbatch sweep.sbatch CONFIG.json}
# The config's "processes" runs at a time within each task (1 suits --cpus-per-task=2).
"$TASKGEO" sweep "$CONFIG" --shard array
# After the array: `taskgeo sweep CONFIG` (no --shard) reports every run finished, or
# runs what a failed task left. Within one allocation, `srun taskgeo sweep CONFIG`
# (or `mpirun taskgeo sweep CONFIG`) splits the runs by rank instead.
