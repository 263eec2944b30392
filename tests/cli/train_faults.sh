#!/usr/bin/env bash
# Fault injection on the training side: kill -9 of `taskgeo train` at random
# points (also during a resume), with the resumed run compared byte for byte
# against an uninterrupted one; byte flips, truncations, edits and swaps of
# every file a resume reads back (checkpoint.bin, run.json, log.csv);
# malformed MJCF models and sweep configs. Every case must end refused
# (non-zero exit, one line naming the problem, the run directory unchanged)
# or recovered exactly. The counts are printed at the end (docs/robustness.md
# quotes them). Skipped when the CLI was built without the deep-RL module.
set -u
taskgeo="$1"
"$taskgeo" train --help > /dev/null 2>&1 || { echo "SKIP: taskgeo has no train command"; exit 0; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/common.bash"
source "$(dirname "$0")/faults.bash"

args=(--env pendulum --temperature mew --eta 1e-3 --recency 500 --steps 3050 --warmup 500 --hidden 32,32
      --batch 64 --log-every 100 --eval-every 500 --eval-episodes 1 --checkpoint-every 500 --threads 1
      --seed 7 --no-progress)
# same_run A B: identical logs (steps_per_s, the wall-clock column, left out),
# final checkpoints with identical state (all but the log's length and CRC,
# which cover that column), and summaries equal but for their timing.
same_run() {
  cmp -s <(cut -d, -f1-13 "$1/log.csv") <(cut -d, -f1-13 "$2/log.csv") || return 1
  /usr/bin/python3 - "$1" "$2" <<'PY' || return 1
import json, struct, sys
def sections(path):
    b = open(path, "rb").read()
    pos, out = b.index(b"\n") + 1 + 4, {}
    while pos < len(b):
        (n,) = struct.unpack_from("<Q", b, pos); name = b[pos + 8:pos + 8 + n].decode(); pos += 8 + n
        (n,) = struct.unpack_from("<Q", b, pos); out[name] = b[pos + 8:pos + 8 + n]; pos += 8 + n
    meta = json.loads(out["meta"]); meta.pop("log_bytes"); meta.pop("log_crc"); out["meta"] = meta
    return out
def summary(d):
    s = json.load(open(d + "/summary.json")); s.pop("seconds"); s.pop("resumed_from")
    return s
a, b = sys.argv[1:]
sys.exit(sections(a + "/checkpoint.bin") != sections(b + "/checkpoint.bin") or summary(a) != summary(b))
PY
}
# unchanged DIR: every file of DIR still equals its copy in DIR.before.
unchanged() { diff -r -x .lock "$1" "$1.before" > /dev/null; }
# refused_resume WHAT WORD DIR: `train --resume DIR` is refused naming WORD
# and leaves DIR as it was.
refused_resume() {
  cp -r "$3" "$3.before"
  refused "$1" "$2" "$taskgeo" train --resume "$3"
  unchanged "$3" || fail "$1: the refused resume changed $3"
  rm -rf "$3.before"
}

"$taskgeo" train "${args[@]}" --run-dir "$tmp/ref" > /dev/null || fail "reference run exited $?"
# The same job stopped at step 1500: what the file cases below resume from.
short=("${args[@]/3050/1500}")
"$taskgeo" train "${short[@]}" --run-dir "$tmp/mid" > /dev/null || fail "mid-run reference exited $?"

# --- kill -9 at random points, then resume ----------------------------------
section "kill -9 and resume"
RANDOM=29
killed=0
for i in 1 2 3 4; do
  dir="$tmp/kill-$i"
  # A random log row to reach, then a random fraction of a row; run 4 is
  # killed a second time during its resume.
  target=$((1 + RANDOM % 28)) first=$target
  rounds=1; [ $i -eq 4 ] && rounds=2
  for round in $(seq 1 $rounds); do
    if [ -f "$dir/run.json" ]; then
      "$taskgeo" train --resume "$dir" > /dev/null 2>&1 &
    else
      "$taskgeo" train "${args[@]}" --run-dir "$dir" > /dev/null 2>&1 &
    fi
    pid=$!
    for _ in $(seq 1 1200); do
      rows=0
      [ -f "$dir/log.csv" ] && rows=$(($(wc -l < "$dir/log.csv") - 1))
      [ "$rows" -ge "$target" ] && break
      sleep 0.02
    done
    sleep "$(printf '0.%03d' $((RANDOM % 200)))"
    kill -9 $pid 2> /dev/null && killed=$((killed + 1))
    wait $pid 2> /dev/null
    target=$((target + 5))
  done
  if [ -f "$dir/run.json" ]; then
    "$taskgeo" train --resume "$dir" > /dev/null || fail "resume after kill $i exited $?"
  else
    "$taskgeo" train "${args[@]}" --run-dir "$dir" > /dev/null || fail "restart after kill $i exited $?"
  fi
  same_run "$tmp/ref" "$dir" || fail "kill $i: the resumed run differs from the uninterrupted one"
  recovered "kill -9 at log row $first (run $i, $rounds kill(s))"
done
echo "kill -9 landed during the run in $killed of 5 kills"

# --- checkpoint.bin: flips and truncations ----------------------------------
section "checkpoint.bin"
size=$(size_of "$tmp/mid/checkpoint.bin")
for offset in 0 5 26 28 40 200 $((size / 3)) $((size / 2)) $((size - 1)); do
  cp -r "$tmp/mid" "$tmp/c"
  flip "$tmp/c/checkpoint.bin" "$offset"
  refused_resume "checkpoint flip at byte $offset" "checkpoint" "$tmp/c"
  rm -rf "$tmp/c"
done
for length in 0 10 26 29 $((size / 2)) $((size - 1)); do
  cp -r "$tmp/mid" "$tmp/c"
  cut_to "$tmp/c/checkpoint.bin" "$length"
  refused_resume "checkpoint truncated to $length bytes" "checkpoint" "$tmp/c"
  rm -rf "$tmp/c"
done
cp -r "$tmp/mid" "$tmp/c"
cp "$tmp/ref/checkpoint.bin" "$tmp/c/checkpoint.bin"
refused_resume "the checkpoint of a longer run of the job copied in" "log.csv" "$tmp/c"
rm -rf "$tmp/c"

# --- run.json: flips, truncations, edits, swaps -----------------------------
section "run.json"
size=$(size_of "$tmp/mid/run.json")
for offset in 0 3 40 $((size / 2)) $((size - 30)) $((size - 3)); do
  cp -r "$tmp/mid" "$tmp/c"
  flip "$tmp/c/run.json" "$offset"
  refused_resume "run.json flip at byte $offset" "run.json" "$tmp/c"
  rm -rf "$tmp/c"
done
for length in 0 1 $((size / 2)) $((size - 2)); do
  cp -r "$tmp/mid" "$tmp/c"
  cut_to "$tmp/c/run.json" "$length"
  refused_resume "run.json truncated to $length bytes" "run.json" "$tmp/c"
  rm -rf "$tmp/c"
done
# edit FILE KEY VALUE [rehash]: a valid JSON edit; with rehash the checksum
# is recomputed, as a deliberate edit would.
edit() {
  /usr/bin/python3 - "$@" <<'PY'
import json, sys, zlib
path, key, value = sys.argv[1:4]
j = json.load(open(path))
node = j
*parents, last = key.split(".")
for p in parents:
    node = node[p]
node[last] = json.loads(value)
if len(sys.argv) > 4:
    j.pop("checksum")
    j["checksum"] = "%08x" % zlib.crc32(json.dumps(j, sort_keys=True, separators=(",", ":")).encode())
open(path, "w").write(json.dumps(j, indent=2))
PY
}
cp -r "$tmp/mid" "$tmp/c"; edit "$tmp/c/run.json" seed 8
refused_resume "run.json seed edited" "checksum" "$tmp/c"; rm -rf "$tmp/c"
cp -r "$tmp/mid" "$tmp/c"; edit "$tmp/c/run.json" temperature.eta 0.002
refused_resume "run.json eta edited" "checksum" "$tmp/c"; rm -rf "$tmp/c"
cp -r "$tmp/mid" "$tmp/c"; edit "$tmp/c/run.json" seed 8 rehash
refused_resume "run.json seed edited, checksum recomputed" "seed is 8" "$tmp/c"; rm -rf "$tmp/c"
cp -r "$tmp/mid" "$tmp/c"; edit "$tmp/c/run.json" temperature.eta 0.002 rehash
refused_resume "run.json eta edited, checksum recomputed" "temperature/eta" "$tmp/c"; rm -rf "$tmp/c"
"$taskgeo" train "${short[@]/mew/auto}" --run-dir "$tmp/other" > /dev/null || fail "other run"
cp -r "$tmp/mid" "$tmp/c"; cp "$tmp/other/run.json" "$tmp/c/run.json"
refused_resume "run.json of another job copied in" "temperature/mode" "$tmp/c"; rm -rf "$tmp/c"
cp -r "$tmp/mid" "$tmp/c"; rm "$tmp/c/run.json"
refused_resume "run.json deleted" "run.json" "$tmp/c"; rm -rf "$tmp/c"
# A whitespace-only change keeps the content: the run resumes exactly.
cp -r "$tmp/mid" "$tmp/c"
/usr/bin/python3 -c 'import sys; p=sys.argv[1]; t=open(p).read(); open(p,"w").write(t.replace("\n  ", "\n    "))' "$tmp/c/run.json"
"$taskgeo" train --resume "$tmp/c" --steps 3050 > /dev/null || fail "resume after a whitespace change exited $?"
same_run "$tmp/ref" "$tmp/c" || fail "a whitespace change in run.json changed the run"
recovered "run.json re-indented (content unchanged)"; rm -rf "$tmp/c"

# --- log.csv: what the checkpoint recorded must still be there --------------
section "log.csv"
cp -r "$tmp/mid" "$tmp/c"; flip "$tmp/c/log.csv" 300
refused_resume "log.csv flip in a row before the checkpoint" "log.csv" "$tmp/c"; rm -rf "$tmp/c"
cp -r "$tmp/mid" "$tmp/c"; cut_to "$tmp/c/log.csv" 400
refused_resume "log.csv truncated before the checkpoint" "fewer" "$tmp/c"; rm -rf "$tmp/c"
cp -r "$tmp/mid" "$tmp/c"; rm "$tmp/c/log.csv"
refused_resume "log.csv deleted" "log.csv" "$tmp/c"; rm -rf "$tmp/c"
cp -r "$tmp/mid" "$tmp/c"; cp "$tmp/other/log.csv" "$tmp/c/log.csv"
refused_resume "log.csv of another run copied in" "log.csv" "$tmp/c"; rm -rf "$tmp/c"
# Rows after the checkpoint (a torn one included) are what a kill leaves: dropped.
cp -r "$tmp/mid" "$tmp/c"
printf '1600,nan,-1,200,0.2\n1700,na' >> "$tmp/c/log.csv"
"$taskgeo" train --resume "$tmp/c" --steps 3050 > /dev/null || fail "resume past extra rows exited $?"
same_run "$tmp/ref" "$tmp/c" || fail "rows after the checkpoint changed the resumed run"
recovered "log.csv with rows after the checkpoint, the last one torn"; rm -rf "$tmp/c"

# --- Malformed MJCF models ---------------------------------------------------
section "MJCF models"
bad_model() {
  local what="$1" word="$2" text="$3"
  printf '%s' "$text" > "$tmp/model.xml"
  refused "$what" "$word" "$taskgeo" train --env "$tmp/model.xml" --steps 100 --run-dir "$tmp/m"
  [ ! -e "$tmp/m" ] || fail "$what: a refused model left a run directory"
}
bad_model "an empty model file" "model.xml" ""
bad_model "XML that is not MJCF" "model.xml" "<html><body/></html>"
bad_model "a truncated model" "model.xml" "<mujoco><worldbody><body><geom type=\"sphere\" size=\"0.1\"/>"
bad_model "a model without actuators" "actuator" "<mujoco><worldbody><body><joint type=\"hinge\"/><geom type=\"sphere\" size=\"0.1\" mass=\"1\"/></body></worldbody></mujoco>"
bad_model "binary junk" "model.xml" "$(head -c 200 "$tmp/mid/checkpoint.bin" | tr -d '\0')"
bad_model "an unknown attribute" "model.xml" "<mujoco><worldbody><body><geom tipe=\"sphere\"/></body></worldbody></mujoco>"

# --- Malformed sweep configs -------------------------------------------------
# Each refused before anything is made: its 'out' is absent afterwards and the
# config file is unchanged (besides refused's scan of everything under $tmp).
section "sweep configs"
sweep_out="$tmp/sweep-out"
bad_sweep() {
  local what="$1" word="$2"
  printf '%s' "${3//OUT/$sweep_out}" > "$tmp/sweep.json"
  cp "$tmp/sweep.json" "$tmp/sweep.json.before"
  refused "$what" "$word" "$taskgeo" sweep "$tmp/sweep.json"
  [ ! -e "$sweep_out" ] || fail "$what: the refused sweep made $sweep_out"
  diff -r "$tmp/sweep.json" "$tmp/sweep.json.before" > /dev/null || fail "$what: the refused sweep changed its config"
  rm "$tmp/sweep.json.before"
}
ok='"out": "OUT", "methods": ["auto"]'
bad_sweep "an empty sweep file" "not valid JSON" ""
bad_sweep "a truncated sweep config" "not valid JSON" '{"out": "OUT", "methods": ["mew"'
bad_sweep "a sweep config that is a list" "the config is .* it must be a JSON object" '["mew"]'
bad_sweep "a sweep without out" "required key 'out' is missing" '{"methods": ["mew"], "seeds": [1]}'
bad_sweep "a sweep without seeds" "required key 'seeds' is missing" "{$ok}"
bad_sweep "a sweep seed that is a string" "'seeds'\[0\] is \"1\" (string); it must be an integer" "{$ok, \"seeds\": [\"1\"]}"
bad_sweep "a negative sweep seed" "'seeds'\[1\] is -1 (number); it must be an integer from 0 to 18446744073709551615" "{$ok, \"seeds\": [0, -1]}"
bad_sweep "a sweep seed of 2^64" "'seeds'\[0\] is 1.8446744073709552e+19" "{$ok, \"seeds\": [18446744073709551616]}"
bad_sweep "a sweep with no methods" "'methods' is empty" '{"out": "OUT", "methods": [], "seeds": [1]}'
bad_sweep "methods that are a string" "'methods' is \"mew\" (string); it must be a list" '{"out": "OUT", "methods": "mew", "seeds": [1]}'
bad_sweep "processes given as a string" "'processes' is \"2\"" "{$ok, \"seeds\": [1], \"processes\": \"2\"}"
bad_sweep "processes 0" "'processes' is 0 (number); it must be an integer from 1 to 1024" "{$ok, \"seeds\": [1], \"processes\": 0}"
bad_sweep "a number among the args" "'args'\[1\] is 5 (number); it must be a string" "{$ok, \"seeds\": [1], \"args\": [\"--steps\", 5]}"
bad_sweep "a negative eta" "'eta'\[0\] is -1.0 (number)" "{$ok, \"seeds\": [1], \"eta\": [-1.0]}"
bad_sweep "a recency of 1" "'recency'\[0\] is 1 (number); it must be an integer from 2" "{$ok, \"seeds\": [1], \"recency\": [1]}"
bad_sweep "seeds given twice" "key 'seeds' appears twice" "{$ok, \"seeds\": [1], \"seeds\": [2]}"
bad_sweep "an unknown key" "unknown key 'seed'" "{$ok, \"seeds\": [1], \"seed\": 3}"
mkdir "$tmp/sweep-dir.json"
refused "a directory as the sweep config" "is a directory, not a file" "$taskgeo" sweep "$tmp/sweep-dir.json"
[ ! -e "$sweep_out" ] || fail "a directory as the sweep config: $sweep_out was made"
rmdir "$tmp/sweep-dir.json"

[ -z "$(find "$tmp" -name '*.tmp.*')" ] || fail "a temporary file was left behind: $(find "$tmp" -name '*.tmp.*')"
fault_totals
