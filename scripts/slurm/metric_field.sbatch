#!/bin/bash
# One metric field on several nodes: the MPI ranks split its chunks, rank 0
# writes the field set (docs/cluster.md). Resubmitting the same script after
# a time-out or a failed node resumes from the chunk files in CKPT.
#   sbatch scripts/slurm/metric_field.sbatch
#SBATCH --job-name=taskgeo-field
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=4
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=field-%j.out
set -euo pipefail
TASKGEO=${TASKGEO:-taskgeo}            # the installed binary (cmake --install), built with MPI
OUT=${OUT:-$PWD/field}                 # a directory on a file system every node sees
mkdir -p "$OUT"
# Field options: the same in every run that shares CKPT (its manifest refuses others).
FIELD=(metric-field --env random --states 50 --features 4 --mdp-seed 7 --range -1:1 --resolution 41
       --threads "$SLURM_CPUS_PER_TASK" --checkpoint "$OUT/ckpt" --out "$OUT/F.npy")
# srun starts the ranks through PMIx (Debian's OpenMPI); `mpirun -np "$SLURM_NTASKS"` works as well.
srun --mpi=pmix "$TASKGEO" "${FIELD[@]}"
