#!/bin/bash
# One metric field as a job array of independent tasks, no MPI needed: task
# I of N computes the chunks c with c mod N = I into the shared checkpoint
# directory, then a dependent job (the merge step) assembles the field,
# computing only what a failed task left out (docs/cluster.md).
#   sbatch scripts/slurm/metric_field_array.sbatch [FIELD OPTIONS...]
# FIELD OPTIONS: `taskgeo metric-field` options other than --threads,
# --checkpoint and --out, which the script sets (the task's CPUs, OUT/ckpt,
# OUT/F.npy); without any, the example field below. sbatch options given
# before the script (--array=0-3, --cpus-per-task=1, ...) override the
# #SBATCH lines.
#SBATCH --job-name=taskgeo-field-shard
#SBATCH --array=0-15
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --output=field-shard-%A_%a.out
set -euo pipefail
TASKGEO=${TASKGEO:-taskgeo}
OUT=${OUT:-$PWD/field}
mkdir -p "$OUT"
options=("$@")
((${#options[@]})) || options=(--env random --states 50 --features 4 --mdp-seed 7 --range -1:1 --resolution 41)
FIELD=(metric-field "${options[@]}" --threads "${SLURM_CPUS_PER_TASK:-1}" --checkpoint "$OUT/ckpt" --out "$OUT/F.npy")
# The first task submits the merge step, to run once every task has ended (afterany:
# a failed task's chunks are then computed by the merge itself); a requeued first task
# does not submit a second one.
if [ "$SLURM_ARRAY_TASK_ID" = "$SLURM_ARRAY_TASK_MIN" ] && [ "${SLURM_RESTART_COUNT:-0}" = 0 ]; then
  sbatch --dependency="afterany:$SLURM_ARRAY_JOB_ID" --job-name=taskgeo-field-merge --ntasks=1 \
    --cpus-per-task="${SLURM_CPUS_PER_TASK:-1}" --time=02:00:00 --output="field-merge-%j.out" \
    --wrap="$(printf '%q ' "$TASKGEO" "${FIELD[@]}")"
fi
"$TASKGEO" "${FIELD[@]}" --shard array
