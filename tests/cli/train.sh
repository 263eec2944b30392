#!/usr/bin/env bash
# `taskgeo train` and `taskgeo sweep` end to end: one-line errors for bad
# input, and a run killed with SIGKILL and resumed that logs exactly what
# the uninterrupted run logged (single thread, fixed seed; steps_per_s, the
# wall-clock column, excepted). Skipped when the CLI was built without the
# deep-RL module.
set -u
taskgeo="$1"
"$taskgeo" train --help > /dev/null 2>&1 || { echo "SKIP: taskgeo has no train command"; exit 0; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/common.bash"

expect_error_naming walker train --env walker --run-dir "$tmp/x"
expect_error_naming hot train --env pendulum --temperature hot --run-dir "$tmp/x"
expect_error_naming full train --env pendulum --window full --run-dir "$tmp/x"
expect_error_naming nowhere.xml train --env /nowhere.xml --steps 1000 --run-dir "$tmp/x"
expect_error_naming "eval_episodes 0" train --env pendulum --steps 100 --eval-episodes 0 --run-dir "$tmp/x"
expect_error_naming "smaller than the batch" train --env pendulum --steps 100 --buffer 10 --batch 64 --run-dir "$tmp/x"
expect_error_naming run.json train --resume "$tmp/none"

args=(--env pendulum --temperature mew --eta 1e-3 --recency 500 --steps 3050 --warmup 500 --hidden 32,32
      --batch 64 --log-every 100 --eval-every 500 --eval-episodes 1 --checkpoint-every 500 --threads 1
      --seed 7 --no-progress)
"$taskgeo" train "${args[@]}" --run-dir "$tmp/a" > /dev/null || fail "reference run exited $?"
# 30 rows of 100 steps and the last, partial one at step 3050.
[ "$(wc -l < "$tmp/a/log.csv")" -eq 32 ] || fail "reference log has $(wc -l < "$tmp/a/log.csv") lines, not 32"
[ "$(tail -1 "$tmp/a/log.csv" | cut -d, -f1)" = 3050 ] || fail "the last row is not step 3050"
expect_error_naming "holds a run" train "${args[@]}" --run-dir "$tmp/a"
# A resume cannot shorten a finished run, and a damaged run.json is named; neither touches the log.
expect_error_naming "below the 3050 steps" train --resume "$tmp/a" --steps 1000
mkdir -p "$tmp/damaged" && cp "$tmp/a/log.csv" "$tmp/damaged/" && echo '{bad' > "$tmp/damaged/run.json"
expect_error_naming "is damaged" train --resume "$tmp/damaged"
cmp -s "$tmp/a/log.csv" "$tmp/damaged/log.csv" || fail "a refused resume changed log.csv"

"$taskgeo" train "${args[@]}" --run-dir "$tmp/b" > /dev/null 2>&1 &
pid=$!
# Kill it between checkpoints, after the second one (step 1000) and before the run ends.
for _ in $(seq 1 600); do
  rows=0
  [ -f "$tmp/b/log.csv" ] && rows=$(($(wc -l < "$tmp/b/log.csv") - 1))
  [ "$rows" -ge 13 ] && break
  sleep 0.05
done
kill -9 "$pid" 2> /dev/null
wait "$pid" 2> /dev/null
[ -f "$tmp/b/summary.json" ] && fail "the run finished before it was killed; the test proves nothing"
rows=$(($(wc -l < "$tmp/b/log.csv") - 1))
[ "$rows" -ge 10 ] && [ "$rows" -lt 31 ] || fail "killed at $rows log rows, outside the window the test needs"
"$taskgeo" train --resume "$tmp/b" > /dev/null || fail "resume exited $?"
cut -d, -f1-13 "$tmp/a/log.csv" > "$tmp/a.cut"
cut -d, -f1-13 "$tmp/b/log.csv" > "$tmp/b.cut"
diff "$tmp/a.cut" "$tmp/b.cut" > "$tmp/diff" || fail "resumed log differs from the uninterrupted one (killed at $rows rows): $(head -5 "$tmp/diff")"
expect_error_naming "only --steps" train --resume "$tmp/b" --seed 3
# Extended past its end, a run continues from its last checkpoint (step 3050).
"$taskgeo" train --resume "$tmp/b" --steps 3120 > /dev/null || fail "extension exited $?"
[ "$(tail -2 "$tmp/b/log.csv" | cut -d, -f1 | tr '\n' ' ')" = "3100 3120 " ] || fail "extended rows: $(tail -2 "$tmp/b/log.csv" | cut -d, -f1 | tr '\n' ' ')"
head -32 "$tmp/b/log.csv" | cut -d, -f1-13 | diff - "$tmp/a.cut" > /dev/null || fail "the extension rewrote earlier rows"
grep -q '"held_updates"' "$tmp/b/summary.json" || fail "summary.json lacks held_updates"
# Provenance: run.json keeps the starting process's, provenance.jsonl has one
# line per process (start, the resume after the kill, the extension), and
# summary.json the finishing one's; the kernel is OpenBLAS's own answer.
/usr/bin/python3 - "$tmp/b" "$(git -C "$(dirname "$0")" rev-parse HEAD 2> /dev/null || echo unknown)" "$(dirname "$0")" <<'PY' || fail "provenance"
import json, re, subprocess, sys
run, head, repo = sys.argv[1], sys.argv[2], sys.argv[3]
start = json.load(open(run + "/run.json"))["provenance"]
lines = [json.loads(l) for l in open(run + "/provenance.jsonl")]
final = json.load(open(run + "/summary.json"))["provenance"]
assert [l["event"] for l in lines] == ["start", "resume", "resume"], [l["event"] for l in lines]
assert lines[0]["step"] == 0 and 0 < lines[1]["step"] < 3050 and lines[2]["step"] == 3050, [l["step"] for l in lines]
# The binary's commit: one git knows (the build may predate a later commit of the tree).
assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?|unknown", start["commit"]), start["commit"]
if head != "unknown" and start["commit"] != "unknown":
    assert subprocess.run(["git", "-C", repo, "cat-file", "-e", start["commit"].split("-")[0] + "^{commit}"]).returncode == 0, start["commit"]
assert start["blas_kernel"] and start["blas_kernel"] in start["blas"], start
assert start["torch_cpu_capability"] in ("DEFAULT", "AVX2", "AVX512"), start
assert start["torch_threads"] == 1 and start["blas_threads"] == 1, start
for key in ("commit", "blas", "blas_kernel", "torch_cpu_capability", "torch_threads"):
    assert all(l[key] == start[key] for l in lines) and final[key] == start[key], key
PY
echo "ok: provenance in run.json, provenance.jsonl (start, resume, extension) and summary.json"

# A sweep of two methods, two processes; started again it skips both.
cat > "$tmp/sweep.json" <<JSON
{"out": "$tmp/sweep", "processes": 2, "methods": ["const:0.1", "mew"], "seeds": [1], "eta": [1e-3], "recency": [500],
 "args": ["--env", "pendulum", "--steps", "400", "--warmup", "200", "--hidden", "16,16", "--batch", "32",
          "--log-every", "100", "--eval-every", "200", "--eval-episodes", "1", "--checkpoint-every", "200", "--no-progress"]}
JSON
"$taskgeo" sweep "$tmp/sweep.json" 2> /dev/null | grep -q "2 started, 0 failed" || fail "sweep did not run both"
[ -f "$tmp/sweep/const_0.1_seed1/summary.json" ] && [ -f "$tmp/sweep/mew_eta0.001_N500_seed1/summary.json" ] || fail "sweep run directories"
"$taskgeo" sweep "$tmp/sweep.json" 2> /dev/null | grep -q "2 already finished" || fail "sweep repeated finished runs"
# A sweep killed with SIGKILL takes its training child with it.
sed -e "s|$tmp/sweep|$tmp/sweep2|" -e 's/"400"/"100000"/' "$tmp/sweep.json" > "$tmp/sweep2.json"
"$taskgeo" sweep "$tmp/sweep2.json" > /dev/null 2>&1 &
pid=$!
child=""
for _ in $(seq 1 600); do
  child=$(pgrep -P "$pid" || true)
  [ -n "$child" ] && break
  sleep 0.05
done
[ -n "$child" ] || fail "the sweep started no child"
kill -9 "$pid"
wait "$pid" 2> /dev/null
for _ in $(seq 1 100); do kill -0 "$child" 2> /dev/null || break; sleep 0.05; done
kill -0 "$child" 2> /dev/null && { kill -9 "$child"; fail "the sweep's child outlived it"; }
echo '{"out": "x", "methods": ["mew"], "seeds": [1], "args": ["--seed", "3"]}' > "$tmp/bad.json"
expect_error_naming "seed" sweep "$tmp/bad.json"
echo '{"out": "x", "methods": ["mew"], "seeds": [1.5]}' > "$tmp/bad.json"
expect_error_naming "1.5" sweep "$tmp/bad.json"
echo '{"out": "x", "methods": ["auto", "auto"], "seeds": [1]}' > "$tmp/bad.json"
expect_error_naming "twice" sweep "$tmp/bad.json"
echo '{"out": "x", "methods": ["../auto"], "seeds": [1]}' > "$tmp/bad.json"
expect_error_naming "../auto" sweep "$tmp/bad.json"

# A corrupted checkpoint is refused on resume, naming the CRC.
cp -r "$tmp/a" "$tmp/c"
rm "$tmp/c/summary.json"
/usr/bin/python3 - "$tmp/c/checkpoint.bin" <<'PY'
import sys
with open(sys.argv[1], "r+b") as f:
    data = bytearray(f.read())
    data[len(data) // 2] ^= 0x01  # one flipped bit in the payload
    f.seek(0)
    f.write(data)
PY
expect_error_naming "CRC-32" train --resume "$tmp/c"

# A run directory in use by a training process is refused to a second one.
"$taskgeo" train "${args[@]}" --run-dir "$tmp/d" > /dev/null 2>&1 &
pid=$!
for _ in $(seq 1 600); do [ -f "$tmp/d/run.json" ] && break; sleep 0.05; done
expect_error_naming "in use" train --resume "$tmp/d"
kill -9 "$pid" 2> /dev/null
wait "$pid" 2> /dev/null
echo "train.sh: all passed"
