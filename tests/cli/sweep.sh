#!/usr/bin/env bash
# `taskgeo sweep` split across processes (docs/cluster.md): the runs each
# shard takes (run i goes to shard i mod N), two shards of a job array run
# together into one out directory and a whole sweep afterwards (the merge
# step) finds every run finished; `mpirun -np 2` splits the runs by rank
# (when an mpiexec is given); the locks: a whole sweep is refused while a
# shard runs, and so is the same shard twice. Real training runs of 400
# steps. Usage: sweep.sh TASKGEO [MPIEXEC].
set -u
taskgeo="$1" mpiexec="${2:-}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/common.bash"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_MCA_oob_tcp_if_include=lo

# config OUT STEPS [SEEDS]: 2 methods x 2 seeds (or SEEDS).
config() {
  cat <<JSON
{"out": "$1", "processes": 1, "methods": ["const:0.1", "auto"], "seeds": [${3:-1, 2}],
 "args": ["--env", "pendulum", "--steps", "$2", "--warmup", "200", "--hidden", "16,16", "--batch", "32",
          "--log-every", "100", "--eval-every", "200", "--eval-episodes", "1", "--checkpoint-every", "200", "--no-progress"]}
JSON
}
names() { "$taskgeo" sweep "$@" --list | cut -d: -f1 | tr '\n' ' '; }

# --- Which runs a shard takes -------------------------------------------------
config "$tmp/a" 400 > "$tmp/a.json"
all="const_0.1_seed1 const_0.1_seed2 auto_seed1 auto_seed2 "
[ "$(names "$tmp/a.json")" = "$all" ] || fail "runs: $(names "$tmp/a.json")"
[ "$(names "$tmp/a.json" --shard 0/2)" = "const_0.1_seed1 auto_seed1 " ] || fail "shard 0/2: $(names "$tmp/a.json" --shard 0/2)"
[ "$(names "$tmp/a.json" --shard 1/3)" = "const_0.1_seed2 " ] || fail "shard 1/3: $(names "$tmp/a.json" --shard 1/3)"
[ "$(SLURM_ARRAY_TASK_ID=4 SLURM_ARRAY_TASK_MIN=3 SLURM_ARRAY_TASK_COUNT=2 names "$tmp/a.json" --shard array)" = \
  "const_0.1_seed2 auto_seed2 " ] || fail "array task 4 of 3-4"
[ "$(SLURM_PROCID=3 SLURM_STEP_NUM_TASKS=4 names "$tmp/a.json")" = "auto_seed2 " ] || fail "srun task 3 of 4"
for n in 1 2 3 4 5; do
  got=$(for i in $(seq 0 $((n - 1))); do names "$tmp/a.json" --shard $i/$n; done | tr ' ' '\n' | grep . | sort | tr '\n' ' ')
  [ "$got" = "$(echo $all | tr ' ' '\n' | sort | tr '\n' ' ')" ] || fail "the $n shards do not take every run once: $got"
done
echo "ok: shards 0..N-1 of N = 1..5 take every run once (run i to shard i mod N), from --shard, 'array' and srun"
# "order": "by-seed" runs every method of a seed before the next seed.
sed 's/"processes": 1,/"processes": 1, "order": "by-seed",/' "$tmp/a.json" > "$tmp/by-seed.json"
[ "$(names "$tmp/by-seed.json")" = "const_0.1_seed1 auto_seed1 const_0.1_seed2 auto_seed2 " ] ||
  fail "by-seed order: $(names "$tmp/by-seed.json")"
sed 's/"processes": 1,/"processes": 1, "order": "seedwise",/' "$tmp/a.json" > "$tmp/bad-order.json"
expect_error_naming "'order' is \"seedwise\"" sweep "$tmp/bad-order.json" --list
echo "ok: by-seed order, and an unknown order refused"
# Seeds are train's --seed, 64-bit unsigned: the largest is a run of its own.
printf '{"out": "%s", "methods": ["auto"], "seeds": [0, 18446744073709551615]}' "$tmp/big" > "$tmp/big-seed.json"
[ "$(names "$tmp/big-seed.json")" = "auto_seed0 auto_seed18446744073709551615 " ] ||
  fail "seed 2^64 - 1: $(names "$tmp/big-seed.json")"
echo "ok: seed 2^64 - 1 taken as given"
expect_error_naming "expected I/N" sweep "$tmp/a.json" --shard 2/2 --list
last_error=$(OMPI_COMM_WORLD_RANK=0 OMPI_COMM_WORLD_SIZE=2 "$taskgeo" sweep "$tmp/a.json" --shard 0/2 --list 2>&1 >/dev/null) \
  && fail "--shard inside a 2-rank launch accepted"
printf '%s' "$last_error" | grep -q "use one or the other" || fail "--shard inside a launch: $last_error"

# --- A job array: two shards at once, then the merge step ------------------
config "$tmp/j" 400 1 > "$tmp/j.json"
"$taskgeo" sweep "$tmp/j.json" --shard 0/2 > "$tmp/s0.out" 2> /dev/null &
p0=$!
"$taskgeo" sweep "$tmp/j.json" --shard 1/2 > "$tmp/s1.out" 2> /dev/null || fail "shard 1/2: $(cat "$tmp/s1.out")"
wait $p0 || fail "shard 0/2: $(cat "$tmp/s0.out")"
grep -q "shard 0/2 takes 1: 0 already finished, 0 resumed, 1 started, 0 failed" "$tmp/s0.out" || fail "$(cat "$tmp/s0.out")"
grep -q "shard 1/2 takes 1: 0 already finished, 0 resumed, 1 started, 0 failed" "$tmp/s1.out" || fail "$(cat "$tmp/s1.out")"
for r in const_0.1_seed1 auto_seed1; do [ -f "$tmp/j/$r/summary.json" ] || fail "run $r did not finish"; done
"$taskgeo" sweep "$tmp/j.json" 2> /dev/null | grep -q "sweep of 2 runs: 2 already finished, 0 resumed, 0 started" \
  || fail "the merge step did not find the 2 runs finished"
echo "ok: shards 0/2 and 1/2 ran together, one run each; the whole sweep then found both finished"

# --- mpirun -np 2 ------------------------------------------------------------
if [ -n "$mpiexec" ]; then
  config "$tmp/m" 400 1 > "$tmp/m.json"
  timeout 300 "$mpiexec" -np 2 --oversubscribe "$taskgeo" sweep "$tmp/m.json" > "$tmp/m.out" 2> /dev/null \
    || fail "mpirun sweep: $(cat "$tmp/m.out")"
  [ "$(grep -c "takes 1: 0 already finished, 0 resumed, 1 started, 0 failed" "$tmp/m.out")" = 2 ] \
    || fail "mpirun -np 2: $(cat "$tmp/m.out")"
  grep -q "shard 0/2" "$tmp/m.out" && grep -q "shard 1/2" "$tmp/m.out" || fail "mpirun ranks: $(cat "$tmp/m.out")"
  for r in const_0.1_seed1 auto_seed1; do [ -f "$tmp/m/$r/summary.json" ] || fail "mpirun: run $r did not finish"; done
  echo "ok: mpirun -np 2 sweep: each rank ran its run"
else
  echo "note: no mpiexec given, the mpirun case is not run"
fi

# --- Locks ------------------------------------------------------------------
config "$tmp/l" 100000 > "$tmp/l.json"
"$taskgeo" sweep "$tmp/l.json" --shard 0/2 > /dev/null 2>&1 &
pid=$!
child=""
for _ in $(seq 1 600); do
  child=$(pgrep -P "$pid" || true)
  [ -n "$child" ] && break
  sleep 0.05
done
[ -n "$child" ] || fail "shard 0/2 started no run"
expect_error_naming "in use" sweep "$tmp/l.json"
expect_error_naming "sweep shard 0/2" sweep "$tmp/l.json" --shard 0/2
kill "$pid"
wait "$pid" 2> /dev/null
for _ in $(seq 1 100); do kill -0 "$child" 2> /dev/null || break; sleep 0.05; done
kill -0 "$child" 2> /dev/null && { kill -9 "$child"; fail "the shard's run outlived it"; }
echo "sweep.sh: all passed"
