#!/usr/bin/env bash
# Fault injection on everything the field side writes and reads back: kill -9
# of metric-field (serial and checkpointed) with the rerun compared byte for
# byte against an uninterrupted run; byte flips and truncations of chunks,
# the checkpoint manifest and every file of a field set; stale checkpoints
# under each option that changes the output; mixed field sets; malformed MDP
# JSON; oversize requests. Every case must end refused (non-zero exit, one
# line naming the problem) or recovered exactly (exit 0, identical bytes).
# The counts are printed at the end (docs/robustness.md quotes them).
set -u
taskgeo="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/common.bash"
source "$(dirname "$0")/faults.bash"

field=(metric-field --size 5 --resolution 9 --threads 2 --chunk 5)

# --- Reference runs -------------------------------------------------------
"$taskgeo" "${field[@]}" --out "$tmp/ref.npy" > /dev/null || fail "reference metric-field"
"$taskgeo" "${field[@]}" --checkpoint "$tmp/refck" --out "$tmp/refck.npy" > /dev/null || fail "checkpointed reference"
same_set "$tmp/ref" "$tmp/refck" || fail "checkpointed and plain runs differ"

# --- kill -9 at random points, then rerun ---------------------------------
section "kill -9 and rerun"
long=(metric-field --size 7 --resolution 25 --threads 2 --chunk 5)
"$taskgeo" "${long[@]}" --out "$tmp/long.npy" > /dev/null || fail "long reference"
RANDOM=18
killed=0
for mode in serial checkpointed; do
  for i in 1 2 3 4 5; do
    tried=$((tried + 1))
    extra=(); [ $mode = checkpointed ] && extra=(--checkpoint "$tmp/kill-$i")
    out="$tmp/k-$mode-$i.npy"
    # An old, complete set of another job first: a kill during the save must
    # never leave its F.npy beside the new companions.
    "$taskgeo" metric-field --size 5 --resolution 25 --chunk 5 --out "$out" > /dev/null || fail "old set"
    "$taskgeo" "${long[@]}" "${extra[@]}" --out "$out" > /dev/null 2>&1 &
    pid=$!
    sleep "$(printf '0.%03d' $((RANDOM % 500)))"
    kill -9 $pid 2>/dev/null && killed=$((killed + 1)); wait $pid 2>/dev/null
    # Whatever is on disk now is one whole set (F.json's checksums hold) or
    # has no F.npy.
    if [ -e "$out" ]; then
      /usr/bin/python3 - "$out" <<'PY' || fail "kill $mode $i: F.npy beside files of another run"
import json, sys, zlib, os
f = sys.argv[1]; stem = f[:-4]; meta = json.load(open(stem + ".json"))
for key, crc in meta["files"].items():
    assert "%08x" % zlib.crc32(open(stem + "." + key, "rb").read()) == crc, key
PY
    fi
    "$taskgeo" "${long[@]}" "${extra[@]}" --out "$out" > /dev/null || fail "rerun after kill ($mode $i)"
    same_set "$tmp/long" "${out%.npy}" || fail "kill $mode $i: resumed set differs from the uninterrupted run"
    recovered=$((recovered + 1))
    echo "recovered: kill -9 ($mode, run $i)"
  done
done
echo "kill -9 landed during the run in $killed of 10 cases"

# --- Checkpoint chunks: flips, truncations, copies ------------------------
section "checkpoint chunks"
resume=("$taskgeo" "${field[@]}" --checkpoint "$tmp/ck" --out "$tmp/ck.npy")
fresh_ck() { rm -rf "$tmp/ck"; cp -r "$tmp/refck" "$tmp/ck"; }
chunks=("$tmp"/refck/chunk-*.npy)
for trial in 1 2 3 4 5 6; do
  fresh_ck
  victim=$(ls "$tmp"/ck/chunk-*.npy | sed -n "$(( (trial * 7) % ${#chunks[@]} + 1 ))p")
  flip "$victim" $(( trial * 131 ))
  refused "flipped byte in chunk ($trial)" "checksum" "${resume[@]}"
  fresh_ck
  victim=$(ls "$tmp"/ck/chunk-*.npy | sed -n "$(( (trial * 5) % ${#chunks[@]} + 1 ))p")
  cut_to "$victim" $(( trial * 97 ))
  refused "truncated chunk ($trial)" "checksum" "${resume[@]}"
done
fresh_ck
a=$(ls "$tmp"/ck/chunk-*.npy | sed -n 1p); b=$(ls "$tmp"/ck/chunk-*.npy | sed -n 2p)
cp "$a" "$b"
refused "one chunk copied over another" "checksum" "${resume[@]}"
fresh_ck
rm "$b"; mv "$a" "$(dirname "$a")/chunk-00000001-$(basename "$a" | cut -c16-)"
refused "a chunk renamed to another index" "checksum" "${resume[@]}"
fresh_ck
/usr/bin/python3 - "$a" <<'PY'
import numpy as np, sys
p = sys.argv[1]; x = np.load(p); x[0, 0] = np.nan; np.save(p, x)
PY
refused "NaN written into a chunk, header kept" "checksum" "${resume[@]}"
fresh_ck
touch "$tmp/ck/chunk-00000002.npy"
refused "a chunk without a checksum in its name" "chunk-00000002.npy" "${resume[@]}"
# A missing chunk is recomputed: the set equals the reference.
fresh_ck
rm "$a"
tried=$((tried + 1))
"${resume[@]}" > /dev/null || fail "resume with a missing chunk"
same_set "$tmp/ref" "$tmp/ck" || fail "resume with a missing chunk differs"
recovered=$((recovered + 1)); echo "recovered: a deleted chunk is recomputed"

# --- The manifest ---------------------------------------------------------
section "checkpoint manifest"
for trial in 1 2 3 4 5; do
  fresh_ck
  m="$tmp/ck/manifest.json"
  flip "$m" $(( trial * 211 ))
  tried=$((tried + 1))
  if err=$("${resume[@]}" 2>&1 >/dev/null); then
    same_set "$tmp/ref" "$tmp/ck" || fail "manifest flip $trial accepted and the field differs"
    recovered=$((recovered + 1)); echo "recovered: manifest flip $trial did not change the job"
  else
    [ "$(printf '%s\n' "$err" | wc -l)" -eq 1 ] && printf '%s' "$err" | grep -q "manifest\|different job" \
      || fail "manifest flip $trial: unclear error: $err"
    refused=$((refused + 1)); echo "refused: flipped byte in the manifest ($trial) -> $err"
  fi
done
fresh_ck; cut_to "$tmp/ck/manifest.json" 40
refused "truncated manifest" "manifest" "${resume[@]}"
fresh_ck; : > "$tmp/ck/manifest.json"
refused "empty manifest" "manifest" "${resume[@]}"
fresh_ck; rm "$tmp/ck/manifest.json"
refused "manifest deleted, chunks kept" "no manifest.json" "${resume[@]}"

# --- A stale checkpoint under each option that changes the output ---------
section "stale checkpoints"
stale() {  # stale KEY BASE_OPTIONS... -- CHANGED_OPTIONS...
  local key="$1"; shift
  local base=() changed=()
  while [ "$1" != "--" ]; do base+=("$1"); shift; done; shift
  changed=("$@")
  rm -rf "$tmp/st"
  "$taskgeo" metric-field --resolution 5 "${base[@]}" --checkpoint "$tmp/st" --out "$tmp/st.npy" > /dev/null \
    || fail "stale base run: ${base[*]}"
  local r=(--resolution 5)
  [[ " ${changed[*]} " == *" --resolution "* ]] && r=()
  refused "stale checkpoint: ${changed[*]}" "$key" "$taskgeo" metric-field "${r[@]}" "${changed[@]}" \
    --checkpoint "$tmp/st" --out "$tmp/st2.npy"
}
stale content_crc32 --size 4 -- --size 4 --slip 0.2
stale num_states --size 4 -- --size 5
stale alpha --size 4 -- --size 4 --alpha 0.3
stale tolerance --size 4 -- --size 4 --tolerance 1e-11
stale maxent/method --size 4 -- --size 4 --maxent-method rvi
stale friction/method --size 4 -- --size 4 --method truncated
stale horizon --size 4 --method truncated -- --size 4 --method truncated --T 100
stale power_iteration_stationary --size 4 --method truncated -- --size 4 --method truncated --stationary exact
stale seed --size 4 --method sampled --samples 2000 --replicas 2 -- --size 4 --method sampled --samples 2000 --replicas 2 --seed 2
stale trajectory_length --size 4 --method sampled --samples 2000 --replicas 2 -- --size 4 --method sampled --samples 3000 --replicas 2
stale replicas --size 4 --method sampled --samples 2000 --replicas 2 -- --size 4 --method sampled --samples 2000 --replicas 3
stale lag_window --size 4 --method sampled --samples 2000 --replicas 2 -- --size 4 --method sampled --samples 2000 --replicas 2 --window full
stale axes --size 4 -- --size 4 --range -1:0.5
stale axes --size 4 -- --size 4 --resolution 6
stale chunk_size --size 4 -- --size 4 --chunk 3
stale content_crc32 --env random --states 6 -- --env random --states 6 --branching 2
stale content_crc32 --env random --states 6 -- --env random --states 6 --mdp-seed 2
stale content_crc32 --env random --states 6 -- --env random --states 6 --deterministic 1
cat > "$tmp/m1.json" <<'JSON'
{"num_states": 2, "num_actions": 1, "transitions": [[0,0,0,0.7],[0,0,1,0.3],[1,0,0,1.0]], "features": [[1],[0]]}
JSON
cat > "$tmp/m2.json" <<'JSON'
{"num_states": 2, "num_actions": 1, "transitions": [[0,0,0,0.6],[0,0,1,0.4],[1,0,0,1.0]], "features": [[1],[0]]}
JSON
cp "$tmp/m1.json" "$tmp/m.json"
rm -rf "$tmp/st"
"$taskgeo" metric-field --env json --mdp "$tmp/m.json" --resolution 5 --checkpoint "$tmp/st" --out "$tmp/st.npy" > /dev/null \
  || fail "json base run"
cp "$tmp/m2.json" "$tmp/m.json"
refused "stale checkpoint: same MDP file name, other probabilities" content_crc32 "$taskgeo" metric-field --env json \
  --mdp "$tmp/m.json" --resolution 5 --checkpoint "$tmp/st" --out "$tmp/st2.npy"

# --- Field sets: flips, truncations and mixes of every file read back ------
section "field sets"
read_field=("$taskgeo" geodesic --metric "$tmp/fs.npy" --from -0.5,-0.5 --to 0.5,0.25 --solver relax --out "$tmp/g.csv")
fresh_set() { for f in "$tmp"/ref.*; do cp "$f" "$tmp/fs.${f#"$tmp"/ref.}"; done; }
fresh_set
"${read_field[@]}" > /dev/null || fail "the reference field does not load"
"$taskgeo" "${field[@]}" --range -1:1.2 --out "$tmp/other.npy" > /dev/null || fail "other field"
for ext in npy axis0.npy axis1.npy gain.npy grad.npy accuracy.npy status.npy json; do
  for trial in 1 2 3; do
    fresh_set
    n=$(size_of "$tmp/fs.$ext")
    flip "$tmp/fs.$ext" $(( (trial * 2654435761) % n ))
    refused "flipped byte in F.$ext ($trial)" "fs" "${read_field[@]}"
  done
  fresh_set
  cut_to "$tmp/fs.$ext" $(( $(size_of "$tmp/fs.$ext") / 2 ))
  refused "F.$ext truncated to half" "fs" "${read_field[@]}"
  if [ "$ext" != json ]; then
    fresh_set
    cp "$tmp/other.$ext" "$tmp/fs.$ext"
    refused "F.$ext from another run (a mixed set)" "fs" "${read_field[@]}"
  fi
done
fresh_set
/usr/bin/python3 -c 'import numpy as np, sys; np.save(sys.argv[1], -np.load(sys.argv[1]))' "$tmp/fs.npy"
refused "every zeta negated" "checksum" "${read_field[@]}"
fresh_set
/usr/bin/python3 - "$tmp/fs" <<'PY'
# A negated field with its checksums rewritten: only the PSD check can tell.
import numpy as np, json, sys, zlib
stem = sys.argv[1]; np.save(stem + ".npy", -np.load(stem + ".npy"))
m = json.load(open(stem + ".json")); m["files"]["npy"] = "%08x" % zlib.crc32(open(stem + ".npy", "rb").read())
del m["checksum"]
m["checksum"] = "%08x" % zlib.crc32(json.dumps(m, separators=(",", ":"), sort_keys=True).encode())
json.dump(m, open(stem + ".json", "w"))
PY
refused "negated field with consistent checksums" "positive semi-definite" "${read_field[@]}"
fresh_set; rm "$tmp/fs.gain.npy"
refused "a companion missing" "fs.gain.npy" "${read_field[@]}"

# --- Outputs checked before computing -------------------------------------
section "outputs checked first"
mkdir "$tmp/dirout.csv"
refused "F.csv is a directory" "dirout.csv" "$taskgeo" "${field[@]}" --out "$tmp/dirout.npy"
[ ! -e "$tmp/dirout.npy" ] || fail "a set was written beside the directory"
refused "--out in a missing directory" "--out" "$taskgeo" "${field[@]}" --out "$tmp/none/f.npy"
refused "--out without .npy" ".npy" "$taskgeo" "${field[@]}" --out "$tmp/f.txt"

# --- Malformed MDP JSON ---------------------------------------------------
section "malformed MDP JSON"
bad_mdp() {  # bad_mdp WORD JSON
  printf '%s\n' "$2" > "$tmp/bad.json"
  refused "MDP JSON: $2" "$1" "$taskgeo" solve --env json --mdp "$tmp/bad.json" --lambda 1
}
T='"transitions": [[0,0,0,0.7],[0,0,1,0.3],[1,0,0,1.0]]'
F='"features": [[1],[0]]'
bad_mdp "integer" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0.5,0,0,0.7],[0,0,1,0.3],[1,0,0,1.0]], $F}"
bad_mdp "integer" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0,0,0.9,0.7],[0,0,1,0.3],[1,0,0,1.0]], $F}"
bad_mdp "integer" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0,0,true,0.7],[0,0,1,0.3],[1,0,0,1.0]], $F}"
bad_mdp "integer" "{\"num_states\": 2.7, \"num_actions\": 1, $T, $F}"
bad_mdp "integer" "{\"num_states\": \"2\", \"num_actions\": 1, $T, $F}"
bad_mdp "number" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0,0,0,\"0.7\"],[0,0,1,0.3],[1,0,0,1.0]], $F}"
bad_mdp "number" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0,0,0,true],[0,0,1,0.3],[1,0,0,1.0]], $F}"
bad_mdp "number" "{\"num_states\": 2, \"num_actions\": 1, $T, \"features\": [[1],[false]]}"
bad_mdp "lie in" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0,0,5,0.7],[0,0,1,0.3],[1,0,0,1.0]], $F}"
bad_mdp "lie in" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[-1,0,0,0.7],[0,0,1,0.3],[1,0,0,1.0]], $F}"
bad_mdp "lie in" "{\"num_states\": 0, \"num_actions\": 1, $T, $F}"
bad_mdp "lie in" "{\"num_states\": 3000000000, \"num_actions\": 1, $T, $F}"
bad_mdp "pairs" "{\"num_states\": 2000000000, \"num_actions\": 2, $T, $F}"
bad_mdp "memory" "{\"num_states\": 2000000000, \"num_actions\": 1, $T, $F}"
bad_mdp "rows" "{\"num_states\": 2, \"num_actions\": 1, $T, \"features\": [[1]]}"
bad_mdp "entries" "{\"num_states\": 2, \"num_actions\": 1, $T, \"features\": [[1],[0,1]]}"
bad_mdp "array" "{\"num_states\": 2, \"num_actions\": 1, $T, \"features\": [1, 0]}"
bad_mdp "array" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": 5, $F}"
bad_mdp "sums to" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0,0,0,0.7],[1,0,0,1.0]], $F}"
bad_mdp "base_reward" "{\"num_states\": 2, \"num_actions\": 1, $T, $F, \"base_reward\": [0]}"
bad_mdp "name" "{\"num_states\": 2, \"num_actions\": 1, $T, $F, \"name\": 7}"
bad_mdp "num_actions" "{\"num_states\": 2, $T, $F}"
bad_mdp "not valid JSON" "{\"num_states\": 2, \"num_actions\": 1, $T, $F"
bad_mdp "not valid JSON" ""
bad_mdp "expected a JSON object" "[1, 2]"
bad_mdp "unichain" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0,0,0,1.0],[1,0,1,1.0]], $F}"

# --- Oversize and out-of-range requests -----------------------------------
section "oversize and out-of-range requests"
refused "--size 30000" "30000" "$taskgeo" solve --size 30000
refused "--size 100000" "100000" "$taskgeo" solve --size 100000
refused "--size 1000 (dense chain)" "memory" "$taskgeo" solve --size 1000 --chain state-reduction
refused "--size 1500 (sparse LU)" "memory" "$taskgeo" solve --size 1500
refused "--states 100000" "memory" "$taskgeo" solve --env random --states 100000
refused "--states 3000000000" "--states" "$taskgeo" solve --env random --states 3000000000
refused "--resolution 100000" "100000 x 100000" "$taskgeo" metric-field --size 5 --resolution 100000 --out "$tmp/x.npy"
refused "--resolution 1" "resolution" "$taskgeo" metric-field --size 5 --resolution 1 --out "$tmp/x.npy"
refused "--threads 100000" "--threads" "$taskgeo" metric-field --size 5 --threads 100000 --out "$tmp/x.npy"
refused "--threads 5000" "--threads" "$taskgeo" metric-field --size 5 --threads 5000 --out "$tmp/x.npy"
refused "--threads -1" "--threads" "$taskgeo" metric-field --size 5 --threads -1 --out "$tmp/x.npy"
refused "--samples 1e10" "10000000000" "$taskgeo" friction --method sampled --samples 10000000000
refused "--samples 1e9 (memory)" "memory" "$taskgeo" friction --method sampled --samples 1000000000
refused "empty --alpha" "--alpha" "$taskgeo" solve --alpha ""
refused "empty --slip" "--slip" "$taskgeo" friction --slip ""
refused "empty --from (geodesic)" "--from" "$taskgeo" geodesic --metric poincare --from "" --to 1,1
refused "empty --from (curriculum)" "--from" "$taskgeo" curriculum --from ""
refused "empty --lambda (anneal)" "--lambda" "$taskgeo" anneal --lambda ""
refused "--alpha 1e-300" "1e-300" "$taskgeo" solve --alpha 1e-300
refused "--slip 1.5" "1.5" "$taskgeo" solve --slip 1.5
[ -z "$(ls "$tmp" | grep '\.tmp\.')" ] || fail "a temporary file was left behind: $(ls "$tmp" | grep '\.tmp\.')"

fault_totals
