#!/bin/bash
# One metric field on several nodes: the MPI ranks split its chunks, rank 0
# writes the field set (docs/cluster.md). Resubmitting the same script after
# a time-out or a failed node resumes from the chunk files in OUT/ckpt.
#   sbatch scripts/slurm/metric_field.sbatch [FIELD OPTIONS...]
# FIELD OPTIONS as in metric_field_array.sbatch. LAUNCH picks the launcher:
# srun (default; through PMIx, Debian's OpenMPI) or mpirun (OpenMPI's own,
# which reads the allocation from Slurm).
#SBATCH --job-name=taskgeo-field
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=4
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=field-%j.out
set -euo pipefail
TASKGEO=${TASKGEO:-taskgeo}            # the installed binary (cmake --install), built with MPI
OUT=${OUT:-$PWD/field}                 # a directory on a file system every node sees
LAUNCH=${LAUNCH:-srun}
mkdir -p "$OUT"
options=("$@")
((${#options[@]})) || options=(--env random --states 50 --features 4 --mdp-seed 7 --range -1:1 --resolution 41)
# Field options: the same in every run that shares OUT/ckpt (its manifest refuses others).
FIELD=(metric-field "${options[@]}" --threads "${SLURM_CPUS_PER_TASK:-1}" --checkpoint "$OUT/ckpt" --out "$OUT/F.npy")
case "$LAUNCH" in
  srun) srun --mpi=pmix "$TASKGEO" "${FIELD[@]}" ;;
  mpirun) mpirun -np "$SLURM_NTASKS" "$TASKGEO" "${FIELD[@]}" ;;
  *) echo "metric_field.sbatch: LAUNCH '$LAUNCH' is neither srun nor mpirun" >&2; exit 2 ;;
esac
