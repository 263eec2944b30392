#!/bin/bash
# The merge step of a sweep array (scripts/slurm/submit_sweep.sh submits it
# to run after every array task has ended): `taskgeo sweep CONFIG` for each
# config, which finds the finished runs and resumes any a failed task left,
# then scripts/sweep_report.py draws Figures 2-4 and writes the verdict table
# into the configs' out directory.
#   sbatch --dependency=afterany:ARRAY_JOB scripts/slurm/sweep_merge.sbatch CONFIG.json [CONFIG.json...]
# REPO is the source checkout holding scripts/ (default: the submit directory).
# SWEEP_ARRAY_JOB (submit_sweep.sh sets it) is the array's job id: the merge
# first waits, polling squeue every SWEEP_POLL_SECONDS (60), until none of its
# tasks is queued or running on 3 polls in a row. Slurm 22.05 can release an
# afterany dependency on an array whose requeued tasks are still to run (it
# counts a task ended when it is requeued), and the merge must not take the
# runs from them; one empty answer is not trusted alone, since a merge once
# started while a requeued task was about to run again (1 of 17 test runs).
#SBATCH --job-name=taskgeo-sweep-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=24:00:00
#SBATCH --requeue
#SBATCH --output=sweep-merge-%j.out
set -euo pipefail
TASKGEO=${TASKGEO:-taskgeo}
REPO=${REPO:-${SLURM_SUBMIT_DIR:-$PWD}}
PYTHON=${PYTHON:-/usr/bin/python3}
(($#)) || { echo "usage: sbatch scripts/slurm/sweep_merge.sbatch CONFIG.json [CONFIG.json...]" >&2; exit 2; }
if [ -n "${SWEEP_ARRAY_JOB:-}" ]; then
  empty=0
  while [ "$empty" -lt 3 ]; do
    tasks=$(squeue -h -r -j "$SWEEP_ARRAY_JOB" -o %i 2>&1) || tasks="unknown (squeue: $tasks)"
    if [ -n "$tasks" ]; then
      empty=0
      echo "sweep_merge.sbatch: array job $SWEEP_ARRAY_JOB has tasks queued or running: $(echo $tasks)"
    else
      empty=$((empty + 1))
    fi
    [ "$empty" -ge 3 ] || sleep "${SWEEP_POLL_SECONDS:-60}"
  done
fi
# A run that fails again here is reported (its train.out) and the figures are
# still drawn from what finished; the job then exits non-zero.
status=0
for config in "$@"; do
  "$TASKGEO" sweep "$config" || status=1
done
"$PYTHON" "$REPO/scripts/sweep_report.py" "$@" || status=1
exit $status
