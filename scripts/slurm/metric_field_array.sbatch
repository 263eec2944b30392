#!/bin/bash
# One metric field as a job array of independent tasks, no MPI needed: task
# I of N computes the chunks c with c mod N = I into the shared checkpoint
# directory, then a dependent job (the merge step) assembles the field,
# computing only what a failed task left out (docs/cluster.md).
#   sbatch scripts/slurm/metric_field_array.sbatch     (submits the merge itself)
#SBATCH --job-name=taskgeo-field-shard
#SBATCH --array=0-15
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=field-shard-%A_%a.out
set -euo pipefail
TASKGEO=${TASKGEO:-taskgeo}
OUT=${OUT:-$PWD/field}
mkdir -p "$OUT"
FIELD=(metric-field --env random --states 50 --features 4 --mdp-seed 7 --range -1:1 --resolution 41
       --threads "$SLURM_CPUS_PER_TASK" --checkpoint "$OUT/ckpt" --out "$OUT/F.npy")
# The first task submits the merge step, to run once every task has ended (afterany:
# a failed task's chunks are then computed by the merge itself).
if [ "$SLURM_ARRAY_TASK_ID" = "$SLURM_ARRAY_TASK_MIN" ]; then
  sbatch --dependency="afterany:$SLURM_ARRAY_JOB_ID" --job-name=taskgeo-field-merge --ntasks=1 \
    --cpus-per-task="$SLURM_CPUS_PER_TASK" --time=02:00:00 --output="field-merge-%j.out" \
    --wrap="$(printf '%q ' "$TASKGEO" "${FIELD[@]}")"
fi
"$TASKGEO" "${FIELD[@]}" --shard array
