#!/usr/bin/env bash
# metric-field --shard I/N, the job-array path (no MPI): N processes that
# never talk compute disjoint chunks into one checkpoint directory, a run
# without --shard assembles them (computing nothing) into the field one
# process writes, byte for byte; --shard array reads a Slurm array's
# variables; a task of an mpirun or srun launch without MPI is refused
# rather than computing the whole field N times.
set -u
taskgeo="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/common.bash"

field=(metric-field --size 5 --resolution 21 --chunk 10 --threads 2)   # 45 chunks, the last of 1 point
"$taskgeo" "${field[@]}" --out "$tmp/ref.npy" > /dev/null || fail "serial reference"

# Three shards, the second one twice (a requeued array task): 15 chunks each.
for i in 0 1 1 2; do
  "$taskgeo" "${field[@]}" --checkpoint "$tmp/ck" --shard $i/3 --out "$tmp/none.npy" --json > "$tmp/s$i.json" \
    || fail "shard $i/3"
done
[ ! -e "$tmp/none.npy" ] || fail "a shard wrote the field"
[ "$(json_field chunks_computed < "$tmp/s0.json")" = 15 ] || fail "shard 0/3 did not compute its 15 chunks"
[ "$(json_field chunks_missing < "$tmp/s0.json")" = 30 ] || fail "shard 0/3 does not count 30 chunks as others'"
[ "$(json_field chunks_resumed < "$tmp/s1.json")" = 15 ] || fail "shard 1/3 rerun did not resume its 15 chunks"
[ "$(json_field chunks_computed < "$tmp/s1.json")" = 0 ] || fail "shard 1/3 rerun recomputed chunks"
[ "$(ls "$tmp/ck" | grep -c '^chunk-')" = 45 ] || fail "the shards left $(ls "$tmp/ck" | grep -c '^chunk-') chunk files, not 45"
echo "ok: 3 shards wrote the 45 chunks once each (a rerun shard resumed its own)"
merge=$("$taskgeo" "${field[@]}" --checkpoint "$tmp/ck" --out "$tmp/merged.npy" --json) || fail "merge run"
[ "$(printf '%s' "$merge" | json_field chunks_resumed)" = 45 ] || fail "merge did not resume all 45 chunks: $merge"
[ "$(printf '%s' "$merge" | json_field chunks_computed)" = 0 ] || fail "merge computed chunks: $merge"
same_set "$tmp/ref" "$tmp/merged" || fail "merged shards differ from one process"
echo "ok: the merge run computed nothing and equals one process, every file"

# A merge before every shard has run computes the missing chunks itself.
"$taskgeo" "${field[@]}" --checkpoint "$tmp/part" --shard 2/3 --out "$tmp/none.npy" > /dev/null || fail "shard 2/3"
part=$("$taskgeo" "${field[@]}" --checkpoint "$tmp/part" --out "$tmp/part.npy" --json) || fail "early merge"
[ "$(printf '%s' "$part" | json_field chunks_computed)" = 30 ] || fail "early merge: $part"
same_set "$tmp/ref" "$tmp/part" || fail "early merge differs from one process"
echo "ok: a merge with one shard done computes the other 30 chunks and equals one process"

# --shard array: a Slurm job array numbered from 5 with 3 tasks.
for id in 5 6 7; do
  SLURM_ARRAY_TASK_ID=$id SLURM_ARRAY_TASK_MIN=5 SLURM_ARRAY_TASK_COUNT=3 \
    "$taskgeo" "${field[@]}" --checkpoint "$tmp/arr" --shard array --out "$tmp/none.npy" > "$tmp/a$id.out" \
    || fail "array task $id"
done
grep -q "^shard 1/3:" "$tmp/a6.out" || fail "array task 6 of 5-7 is not shard 1/3: $(cat "$tmp/a6.out")"
"$taskgeo" "${field[@]}" --checkpoint "$tmp/arr" --out "$tmp/arr.npy" > /dev/null || fail "array merge"
same_set "$tmp/ref" "$tmp/arr" || fail "array shards merged differ from one process"
echo "ok: --shard array (tasks 5-7) merged equals one process"

expect_error_naming "--shard needs --checkpoint" "${field[@]}" --shard 0/2 --out "$tmp/x.npy"
expect_error_naming "expected I/N" "${field[@]}" --shard 2/2 --checkpoint "$tmp/x" --out "$tmp/x.npy"
expect_error_naming "expected I/N" "${field[@]}" --shard 1 --checkpoint "$tmp/x" --out "$tmp/x.npy"
expect_error_naming "not a Slurm job array task" "${field[@]}" --shard array --checkpoint "$tmp/x" --out "$tmp/x.npy"
last_error=$(SLURM_ARRAY_TASK_ID=9 SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_COUNT=3 "$taskgeo" "${field[@]}" \
  --shard array --checkpoint "$tmp/x" --out "$tmp/x.npy" 2>&1 >/dev/null) && fail "array with gaps accepted"
printf '%s' "$last_error" | grep -q "without gaps" || fail "array with gaps: $last_error"
# Task 1 of 2 of a launch that did not go through MPI.
last_error=$(SLURM_PROCID=1 SLURM_STEP_NUM_TASKS=2 "$taskgeo" "${field[@]}" --out "$tmp/x.npy" 2>&1 >/dev/null) \
  && fail "a task of a 2-task srun step outside MPI computed the whole field"
printf '%s' "$last_error" | grep -q "every task would compute the whole field" || fail "srun without MPI: $last_error"
[ ! -e "$tmp/x.npy" ] || fail "a refused task wrote a field"
echo "ok: refusals"
echo "PASS"
