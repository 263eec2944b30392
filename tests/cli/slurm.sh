#!/usr/bin/env bash
# scripts/slurm's batch scripts on a real one-node Slurm cluster (Debian's
# munge, slurmctld and slurmd, started here with a generated slurm.conf and
# every file under a temporary directory, stopped by pid at the end),
# submitted with sbatch as a user would (docs/cluster.md):
#   (a) a metric field as a job array of 3 shards whose first task submits
#       the merge step: the field equals the serial one byte for byte, and
#       the merge computed no chunk;
#   (b) a small Figure 2 sweep (4 methods, pendulum) and a Figure 3 of one
#       more speed through submit_sweep.sh, one array task per run (and
#       configs of equal run counts refused): task 1 cancelled with
#       scancel mid-run and requeued, task 2 requeued while running (what
#       preemption does); both resume from their checkpoints to the log an
#       uninterrupted run writes; the merge step draws the figures and the
#       verdict table;
#   (c) metric_field.sbatch under sbatch -N1 -n2, through srun --mpi=pmix
#       and through mpirun: 2 ranks, the serial field byte for byte.
# Skipped (exit 77, with the reason) when the packages are missing or the
# daemons cannot run (they need root). Usage: slurm.sh TASKGEO [MPIEXEC].
set -u
taskgeo=$(realpath "$1") mpiexec="${2:-}"  # jobs run in other directories
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
source "$here/common.bash"

skip() { echo "SKIP: $*"; exit 77; }
for cmd in munged slurmctld slurmd sbatch squeue scancel scontrol sinfo; do
  command -v "$cmd" > /dev/null \
    || skip "$cmd is not installed (scripts/setup.sh installs munge, slurmctld, slurmd and slurm-client)"
done
[ "$(id -u)" = 0 ] || skip "slurmd must run as root to start jobs, and this is uid $(id -u)"

tmp=$(mktemp -d)
chmod 755 "$tmp"  # munged wants every directory above its socket searchable
daemons=()        # pids, in start order
stop_cluster() {
  if ((${#daemons[@]} == 3)); then
    local jobs
    jobs=$(squeue -h -o %A 2> /dev/null | sort -u)
    [ -z "$jobs" ] || scancel $jobs 2> /dev/null
    for _ in $(seq 1 150); do
      [ -z "$(squeue -h -o %A 2> /dev/null)" ] && break
      sleep 0.2
    done
  fi
  local i pid
  for ((i = ${#daemons[@]} - 1; i >= 0; --i)); do
    pid=${daemons[$i]}
    kill "$pid" 2> /dev/null
    for _ in $(seq 1 100); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2> /dev/null
    wait "$pid" 2> /dev/null
  done
  # Whatever the cluster started and left (a job step's processes) carries its
  # slurm.conf in the environment: ended by pid too.
  for env in /proc/[0-9]*/environ; do
    pid=${env#/proc/}
    pid=${pid%/environ}
    [ "$pid" != $$ ] && { tr '\0' '\n' < "$env" | grep -qx "SLURM_CONF=$tmp/slurm.conf"; } 2> /dev/null \
      && kill -9 "$pid" 2> /dev/null
  done
  rm -rf "$tmp"
}
trap stop_cluster EXIT

# --- The cluster -------------------------------------------------------------
mkdir -m 700 "$tmp/munge"
head -c 1024 /dev/urandom > "$tmp/munge/munge.key"
chmod 400 "$tmp/munge/munge.key"
munged -F --socket="$tmp/munge.socket" --key-file="$tmp/munge/munge.key" --log-file="$tmp/munge/munged.log" \
  --pid-file="$tmp/munge/munged.pid" --seed-file="$tmp/munge/munged.seed" > "$tmp/munge/munged.out" 2>&1 &
daemons+=($!)
for _ in $(seq 1 50); do [ -S "$tmp/munge.socket" ] && break; sleep 0.1; done
[ -S "$tmp/munge.socket" ] || fail "munged did not start: $(tail -n 3 "$tmp/munge/munged.out")"

# Two free ports for slurmctld and slurmd, so that clusters of concurrent test runs do not meet.
read -r ctld_port slurmd_port < <(/usr/bin/python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
host=$(hostname -s)
mkdir -p "$tmp/ctld" "$tmp/spool" "$tmp/log"
# CPUs=4 on a 2-core machine (config_overrides): 4 one-CPU tasks at once. A
# requeued job waits the credential lifetime before it starts again
# (cred_expire, 120 s by default; 10 s here); KillWait is the grace between
# SIGTERM and SIGKILL on scancel.
cat > "$tmp/slurm.conf" <<CONF
ClusterName=taskgeo-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge.socket,cred_expire=10
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$tmp/ctld
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
ReturnToService=2
MinJobAge=600
KillWait=2
NodeName=node0 NodeHostname=$host NodeAddr=127.0.0.1 CPUs=4 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
# The cluster uses no cgroup (proctrack/linuxproc, task/none), but slurmd 22.05
# loads a cgroup plugin at start, by default the one that autodetect finds
# mounted at /sys/fs/cgroup; where none is (a chroot with /sys bind-mounted
# alone) slurmd exits with "No filesystem mounted on /sys/fs/cgroup".
# cgroup/v1 is named, read from the directory of slurm.conf: it loads without
# touching a cgroup hierarchy, so it loads on cgroup v1 and v2 machines alike.
echo "CgroupPlugin=cgroup/v1" > "$tmp/cgroup.conf"
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -D -i -f "$SLURM_CONF" > "$tmp/log/slurmctld.out" 2>&1 &
daemons+=($!)
slurmd -D -N node0 -f "$SLURM_CONF" > "$tmp/log/slurmd.out" 2>&1 &
daemons+=($!)
state=""
for _ in $(seq 1 150); do
  state=$(sinfo -h -o %T 2> /dev/null)
  [ "$state" = idle ] && break
  for pid in "${daemons[@]}"; do
    kill -0 "$pid" 2> /dev/null \
      || fail "a daemon exited: $(tail -n 3 "$tmp/log/slurmctld.out" "$tmp/log/slurmd.out" | tr '\n' ' ')"
  done
  sleep 0.2
done
[ "$state" = idle ] || fail "the node is '$state', not idle: $(tail -n 3 "$tmp/log/slurmd.out" | tr '\n' ' ')"
echo "ok: munged, slurmctld and slurmd (Slurm $(sinfo -V | cut -d' ' -f2)) up, node0 idle, ports $ctld_port/$slurmd_port [${SECONDS} s]"

# OpenMPI inside jobs: as root, over loopback and shared memory (mpi.sh).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_MCA_oob_tcp_if_include=lo
export TASKGEO="$taskgeo"

# wait_queue_empty SECONDS: every job of the cluster has ended.
wait_queue_empty() {
  local i
  for i in $(seq 1 $(($1 * 5))); do
    [ -z "$(squeue -h -o %A)" ] && return 0
    sleep 0.2
  done
  fail "jobs still queued after $1 s: $(squeue -h -o '%i %j %T %r' | tr '\n' ';')"
}
# The shards' JSON summary follows the line sbatch prints in the first task's output.
# job_field JOB KEY: KEY=VALUE from scontrol show job.
job_field() { scontrol show job "$1" | tr ' ' '\n' | grep "^$2=" | head -1 | cut -d= -f2; }

field=(--size 5 --resolution 21 --chunk 7)  # 63 chunks
mkdir -p "$tmp/serial"
"$taskgeo" metric-field "${field[@]}" --threads 1 --out "$tmp/serial/F.npy" > /dev/null || fail "serial field"

# --- (a) the field as a job array of shards, then the merge ----------------
mkdir -p "$tmp/a"
(cd "$tmp/a" && OUT="$tmp/a/field" sbatch --parsable --array=0-2 --cpus-per-task=1 \
  "$repo/scripts/slurm/metric_field_array.sbatch" "${field[@]}" --json > "$tmp/a/job") \
  || fail "sbatch metric_field_array.sbatch"
array=$(cut -d';' -f1 "$tmp/a/job")
wait_queue_empty 120
same_set "$tmp/serial/F" "$tmp/a/field/F" || fail "(a) the array's merged field differs from the serial one"
for i in 0 1 2; do
  out="$tmp/a/field-shard-${array}_$i.out"
  [ "$(sed -n '/^{/,$p' "$out" | json_field chunks_computed)" = 21 ] || fail "(a) shard $i did not compute its 21 chunks: $(cat "$out")"
done
merge_out=$(ls "$tmp"/a/field-merge-*.out)
[ "$(json_field chunks_computed < "$merge_out")" = 0 ] && [ "$(json_field chunks_resumed < "$merge_out")" = 63 ] \
  || fail "(a) the merge step computed chunks: $(cat "$merge_out")"
echo "ok: (a) 3 array tasks computed 21 chunks each, the merge job resumed all 63; equal to the serial field [${SECONDS} s]"

# --- (c) MPI inside an allocation: sbatch -N1 -n2 ----------------------------
if [ -n "$mpiexec" ]; then
  for launch in srun mpirun; do
    mkdir -p "$tmp/c-$launch"
    (cd "$tmp/c-$launch" && OUT="$tmp/c-$launch/field" LAUNCH=$launch sbatch --wait --parsable -N1 -n2 \
      --ntasks-per-node=2 --cpus-per-task=1 "$repo/scripts/slurm/metric_field.sbatch" "${field[@]}" > job) \
      || fail "(c) $launch: the job failed: $(cat "$tmp"/c-$launch/field-*.out)"
    grep -q "on 2 ranks" "$tmp"/c-$launch/field-*.out || fail "(c) $launch: not 2 ranks: $(cat "$tmp"/c-$launch/field-*.out)"
    same_set "$tmp/serial/F" "$tmp/c-$launch/field/F" || fail "(c) $launch: the field differs from the serial one"
  done
  echo "ok: (c) sbatch -N1 -n2: srun --mpi=pmix and mpirun each ran 2 ranks; both fields equal the serial one [${SECONDS} s]"
else
  echo "note: no mpiexec given (a build without MPI): (c) is not run"
fi

# --- (b) a small Figure 2 array, one task cancelled and one requeued --------
if ! "$taskgeo" train --help > /dev/null 2>&1; then
  echo "note: taskgeo has no train command (built without the deep-RL module): (b) is not run"
  echo "slurm.sh: all passed"
  exit 0
fi
mkdir -p "$tmp/b"
# Figure 2's 4 runs and a Figure 3 of one more speed, into one out directory
# (Figure 3's eta 1e-5 is Figure 2's MEW run): 5 array tasks.
train_args='"--env", "pendulum", "--steps", "1000", "--warmup", "100", "--hidden", "16,16", "--batch", "32",
          "--log-every", "100", "--eval-every", "500", "--eval-episodes", "1", "--checkpoint-every", "100",
          "--threads", "1", "--no-progress"'
cat > "$tmp/b/fig2.json" <<JSON
{"out": "runs", "processes": 1, "seeds": [1], "methods": ["mew", "auto", "const:0.05", "const:0.2"],
 "eta": [1e-5], "recency": [5000], "args": [$train_args]}
JSON
cat > "$tmp/b/fig3.json" <<JSON
{"out": "runs", "processes": 1, "seeds": [1], "methods": ["mew"], "eta": [1e-4], "recency": [5000],
 "args": [$train_args]}
JSON
(cd "$tmp/b" && "$repo/scripts/slurm/submit_sweep.sh" fig2.json fig2.json > refused.out 2>&1) \
  && fail "(b) submit_sweep.sh took two configs of 4 runs each"
grep -q "both list 4 runs" "$tmp/b/refused.out" || fail "(b) equal run counts: $(cat "$tmp/b/refused.out")"
[ -z "$(squeue -h -o %A)" ] || fail "(b) the refused submission queued jobs"
(cd "$tmp/b" && REPO="$repo" SWEEP_POLL_SECONDS=1 "$repo/scripts/slurm/submit_sweep.sh" fig2.json fig3.json \
  > submit.out) \
  || fail "(b) submit_sweep.sh: $(cat "$tmp/b/submit.out")"
grep -q "fig3.json: 1 runs (array tasks 4-4)" "$tmp/b/submit.out" || fail "(b) $(cat "$tmp/b/submit.out")"
read -r array merge < <(sed -n 's/.*array job \([0-9]*\) .*merge job \([0-9]*\) .*/\1 \2/p' "$tmp/b/submit.out")
[ -n "$merge" ] || fail "(b) submit_sweep.sh printed no job ids: $(cat "$tmp/b/submit.out")"
mapfile -t names < <(cd "$tmp/b" && "$taskgeo" sweep fig2.json --list | cut -d: -f1)
names+=("$(cd "$tmp/b" && "$taskgeo" sweep fig3.json --list | cut -d: -f1)")
# The uninterrupted references of the two runs that will be interrupted.
for i in 1 2; do
  (cd "$tmp/b" && "$taskgeo" sweep fig2.json --list | sed -n "$((i + 1))p" | cut -d: -f2- \
    | sed "s|--run-dir runs/|--run-dir ref/|" | xargs "$taskgeo" train > /dev/null 2>&1) &
  refs[$i]=$!
done
# Tasks 1 and 2 start together (4 CPUs): each is interrupted at its first
# checkpoint, whichever comes first (one polling loop, so that neither can
# finish while the test waits for the other): task 1 cancelled, task 2
# requeued while it runs (pending again for the 10 s a requeued job waits,
# then running). Task 1 is requeued once cancelled. The array never has
# every task ended, and the merge waits for both (Slurm may release its
# afterany dependency early; it then polls squeue).
interrupted=()
for _ in $(seq 1 1500); do
  for i in 1 2; do
    dir="$tmp/b/runs/${names[$i]}"
    [ -z "${interrupted[$i]:-}" ] && [ -f "$dir/checkpoint.bin" ] || continue
    if [ "$i" = 1 ]; then
      scancel "${array}_1" || fail "(b) scancel ${array}_1"
    else
      scontrol requeue "${array}_2" || fail "(b) scontrol requeue ${array}_2 (running)"
    fi
    [ ! -f "$dir/summary.json" ] || fail "(b) run $i finished before it could be interrupted"
    interrupted[$i]=1
  done
  [ -n "${interrupted[1]:-}" ] && [ -n "${interrupted[2]:-}" ] && break
  sleep 0.05
done
for i in 1 2; do
  [ -n "${interrupted[$i]:-}" ] || fail "(b) run $i wrote no checkpoint: $(cat "$tmp"/b/sweep-${array}_$i.out)"
done
for _ in $(seq 1 150); do
  [ "$(job_field "${array}_1" JobState)" = CANCELLED ] && break
  sleep 0.2
done
[ "$(job_field "${array}_1" JobState)" = CANCELLED ] || fail "(b) task 1 is $(job_field "${array}_1" JobState)"
[ ! -f "$tmp/b/runs/${names[1]}/summary.json" ] || fail "(b) the cancelled run finished anyway"
rows=$(($(wc -l < "$tmp/b/runs/${names[1]}/log.csv") - 1))
scontrol requeue "${array}_1" || fail "(b) scontrol requeue ${array}_1 (cancelled)"
echo "ok: (b) task 1 cancelled mid-run (${names[1]}, $rows of 10 log rows) and requeued; task 2 requeued while" \
  "running [${SECONDS} s]"
wait_queue_empty 240
for i in 1 2; do wait "${refs[$i]}" || fail "(b) the reference run of ${names[$i]} failed"; done
for i in 0 1 2 3 4; do
  [ -f "$tmp/b/runs/${names[$i]}/summary.json" ] || fail "(b) run ${names[$i]} did not finish"
done
grep -q "array task 4 is run 0 of 1 in fig3.json" "$tmp/b/sweep-${array}_4.out" \
  || fail "(b) task 4 did not take fig3.json's run: $(cat "$tmp/b/sweep-${array}_4.out")"
for i in 1 2; do
  [ "$(job_field "${array}_$i" Restarts)" = 1 ] || fail "(b) task $i restarted $(job_field "${array}_$i" Restarts) times"
  grep -q "1 resumed" "$tmp/b/sweep-${array}_$i.out" \
    || fail "(b) task $i did not resume: $(cat "$tmp/b/sweep-${array}_$i.out"); the merge job's output:" \
      "$(cat "$tmp/b/sweep-merge-$merge.out"); slurmctld:" \
      "$(grep -E 'Allocate|Requeuing|_job_complete.*done|REQUEST_KILL_JOB' "$tmp/log/slurmctld.log" | tail -n 24)"
  # Every column but steps_per_s (the wall clock).
  for d in runs ref; do
    /usr/bin/python3 -c 'import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
drop = rows[0].index("steps_per_s")
for r in rows: print(",".join(v for k, v in enumerate(r) if k != drop))' "$tmp/b/$d/${names[$i]}/log.csv" > "$tmp/b/$d.$i.csv"
  done
  diff -q "$tmp/b/runs.$i.csv" "$tmp/b/ref.$i.csv" > /dev/null \
    || fail "(b) the resumed log of ${names[$i]} differs from the uninterrupted run's: $(diff "$tmp/b/runs.$i.csv" \
      "$tmp/b/ref.$i.csv" | head -4)"
done
echo "ok: (b) both interrupted runs resumed from their checkpoints to the uninterrupted runs' logs" \
  "($(($(wc -l < "$tmp/b/ref.1.csv") - 1)) rows each) [${SECONDS} s]"
merge_out="$tmp/b/sweep-merge-$merge.out"
grep -q "sweep of 4 runs: 4 already finished, 0 resumed, 0 started, 0 failed" "$merge_out" \
  && grep -q "sweep of 1 runs: 1 already finished, 0 resumed, 0 started, 0 failed" "$merge_out" \
  || fail "(b) the merge step did not find the 5 runs finished: $(cat "$merge_out")"
[ -s "$tmp/b/runs/fig2_methods.png" ] && [ -s "$tmp/b/runs/fig3_speed.png" ] \
  || fail "(b) the merge drew no Figure 2 or 3: $(cat "$merge_out")"
grep -q "## MEW against SAC-auto: one seed, an observation and not a verdict" "$tmp/b/runs/verdict.md" \
  || fail "(b) verdict.md: $(cat "$tmp/b/runs/verdict.md")"
[ "$(grep -c '^| pendulum | ' "$tmp/b/runs/verdict.md")" = 5 ] || fail "(b) verdict.md lacks a method: $(cat "$tmp/b/runs/verdict.md")"
echo "ok: (b) the merge job found the 5 runs finished, drew Figures 2 and 3 and wrote the verdict table [${SECONDS} s]"
echo "slurm.sh: all passed"
