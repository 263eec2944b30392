#!/usr/bin/env bash
# `mpirun -np 2 taskgeo metric-field` against one process, on loopback
# (shared memory between the ranks, no network): the field set equal byte
# for byte with and without a checkpoint directory; after kill -9 of one
# rank in mid-run the rerun (with mpirun, and serially) resumes the chunks
# written and equals the uninterrupted run; and a rank count that does not
# divide the chunks. Usage: mpi.sh TASKGEO MPIEXEC.
set -u
taskgeo="$1" mpiexec="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/common.bash"

# CI may run as root, which OpenMPI refuses unless told; more ranks than
# cores are allowed; the ranks talk through shared memory only (single-copy
# off: containers often forbid the ptrace it needs).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_MCA_oob_tcp_if_include=lo
mpi() { local np="$1"; shift; timeout 120 "$mpiexec" -np "$np" --oversubscribe "$taskgeo" "$@"; }

# --- Equal to one process --------------------------------------------------
field=(metric-field --size 5 --resolution 21 --chunk 7 --threads 1)
"$taskgeo" "${field[@]}" --out "$tmp/ref.npy" > /dev/null || fail "serial reference"
mpi 2 "${field[@]}" --out "$tmp/m2.npy" > "$tmp/m2.out" || fail "mpirun -np 2"
grep -q "on 2 ranks" "$tmp/m2.out" || fail "mpirun -np 2 did not run 2 ranks: $(cat "$tmp/m2.out")"
same_set "$tmp/ref" "$tmp/m2" || fail "mpirun -np 2 differs from one process"
echo "ok: mpirun -np 2 (no checkpoint) equals one process, every file"
mpi 3 "${field[@]}" --checkpoint "$tmp/ck3" --out "$tmp/m3.npy" > /dev/null || fail "mpirun -np 3 --checkpoint"
same_set "$tmp/ref" "$tmp/m3" || fail "mpirun -np 3 with a checkpoint differs from one process"
echo "ok: mpirun -np 3 (63 chunks, checkpointed) equals one process"
resumed=$("$taskgeo" "${field[@]}" --checkpoint "$tmp/ck3" --out "$tmp/s3.npy" --json | json_field chunks_resumed)
[ "$resumed" = 63 ] || fail "a serial run on the ranks' checkpoint resumed $resumed of 63 chunks"
same_set "$tmp/ref" "$tmp/s3" || fail "serial assembly of the ranks' chunks differs"
echo "ok: one process resumes all 63 chunks the 3 ranks wrote"

# --- kill -9 of one rank mid-run, then rerun --------------------------------
long=(metric-field --size 7 --resolution 51 --threads 1)
"$taskgeo" "${long[@]}" --out "$tmp/long.npy" > /dev/null || fail "long reference"
# kill_rank DIR: starts mpirun -np 2 on DIR, kills rank 1 with SIGKILL once
# 4 chunks are on disk, and requires the job to end non-zero and incomplete.
kill_rank() {
  local dir="$1" pid rank1="" p i
  "$mpiexec" -np 2 --oversubscribe "$taskgeo" "${long[@]}" --checkpoint "$dir" --out "$tmp/never.npy" \
    > /dev/null 2>&1 &
  pid=$!
  for i in $(seq 1000); do
    for p in $(pgrep -P $pid); do
      tr '\0' '\n' < /proc/$p/environ 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1 && rank1=$p
    done
    [ -n "$rank1" ] && break
    sleep 0.01
  done
  [ -n "$rank1" ] || fail "no rank 1 among the children of mpirun ($pid)"
  for i in $(seq 1000); do
    [ "$(ls "$dir" 2>/dev/null | grep -c '^chunk-.*\.npy$')" -ge 4 ] && break
    sleep 0.01
  done
  kill -9 "$rank1"
  wait $pid && fail "mpirun exited 0 after rank 1 was killed"
  [ ! -e "$tmp/never.npy" ] || fail "a killed job wrote its field"
  written=$(ls "$dir" | grep -c '^chunk-.*\.npy$')
  [ "$written" -lt 51 ] || fail "rank 1 was killed after the job had finished"
  echo "ok: rank 1 killed (pid $rank1) with $written of 51 chunks on disk; mpirun exited non-zero"
}
kill_rank "$tmp/kill-mpi"
resumed=$(mpi 2 "${long[@]}" --checkpoint "$tmp/kill-mpi" --out "$tmp/kill-mpi.npy" --json | json_field chunks_resumed)
[ "$resumed" -ge 4 ] || fail "mpirun rerun resumed $resumed chunks, expected the >= 4 written"
same_set "$tmp/long" "$tmp/kill-mpi" || fail "mpirun rerun after kill -9 differs from the uninterrupted run"
echo "ok: mpirun -np 2 rerun resumed $resumed chunks and equals the uninterrupted run"
kill_rank "$tmp/kill-serial"
"$taskgeo" "${long[@]}" --checkpoint "$tmp/kill-serial" --out "$tmp/kill-serial.npy" > /dev/null \
  || fail "serial rerun after kill -9"
same_set "$tmp/long" "$tmp/kill-serial" || fail "serial rerun after kill -9 differs from the uninterrupted run"
echo "ok: a serial rerun of the killed 2-rank job equals the uninterrupted run"

# --- Refusals ----------------------------------------------------------------
err=$(mpi 2 "${field[@]}" --shard 0/2 --checkpoint "$tmp/x" --out "$tmp/x.npy" 2>&1 >/dev/null) \
  && fail "--shard under mpirun accepted"
printf '%s' "$err" | grep -q -- "--shard: the 2 MPI ranks split the chunks already" \
  || fail "--shard under mpirun: $err"
echo "ok: --shard under mpirun refused"
echo "PASS"
