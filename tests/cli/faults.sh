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
    # The kill must land while the run is going (wait reports 128 + 9): a run
    # that finished first is repeated with half the delay until one does.
    delay=$((RANDOM % 500)) rc=0
    for attempt in 1 2 3 4 5 6 7 8; do
      "$taskgeo" "${long[@]}" "${extra[@]}" --out "$out" > /dev/null 2>&1 &
      pid=$!
      sleep "$(printf '0.%03d' $delay)"
      kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null; rc=$?
      [ $rc -eq 137 ] && break
      delay=$((delay / 2))
    done
    [ $rc -eq 137 ] || fail "kill $mode $i: no kill landed while the run was going (exit $rc)"
    killed=$((killed + 1))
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
echo "kill -9 landed during the run in $killed of 10 cases (asserted for each)"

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
refused "a chunk without a checksum in its name" "is not named chunk-<index>-<crc32>.npy" "${resume[@]}"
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
# Read by the lattice, which converges on any field: the section is about reading the set.
read_field=("$taskgeo" geodesic --metric "$tmp/fs.npy" --from -0.5,-0.5 --to 0.5,0.25 --solver lattice --out "$tmp/g.csv")
fresh_set() { for f in "$tmp"/ref.*; do cp "$f" "$tmp/fs.${f#"$tmp"/ref.}"; done; }
fresh_set
"${read_field[@]}" > /dev/null || fail "the reference field does not load"
"$taskgeo" "${field[@]}" --range -1:1.2 --out "$tmp/other.npy" > /dev/null || fail "other field"
# What a damaged member is refused for: its checksum, or F.json's own (its checksum, syntax or format).
damaged="checksum\|not valid JSON\|not a taskgeo.metric-field/2 description"
for ext in npy axis0.npy axis1.npy gain.npy grad.npy accuracy.npy status.npy csv json; do
  for trial in 1 2 3; do
    fresh_set
    n=$(size_of "$tmp/fs.$ext")
    flip "$tmp/fs.$ext" $(( (trial * 2654435761) % n ))
    refused "flipped byte in F.$ext ($trial)" "$damaged" "${read_field[@]}"
  done
  fresh_set
  cut_to "$tmp/fs.$ext" $(( $(size_of "$tmp/fs.$ext") / 2 ))
  refused "F.$ext truncated to half" "$damaged" "${read_field[@]}"
  if [ "$ext" != json ]; then
    fresh_set
    cp "$tmp/other.$ext" "$tmp/fs.$ext"
    refused "F.$ext from another run (a mixed set)" "does not match the checksum" "${read_field[@]}"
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
refused "a companion missing" "no such file" "${read_field[@]}"
fresh_set; rm "$tmp/fs.csv"
refused "F.csv missing" "no such file" "${read_field[@]}"

# --- Fields of another MDP ------------------------------------------------
section "fields of another MDP"
"$taskgeo" metric-field --size 3 --resolution 5 --out "$tmp/f3.npy" > /dev/null || fail "size-3 field"
for schedule in geodesic linear-metric-speed optimal; do
  refused "curriculum --size 5 --slip 0.3 --schedule $schedule on a --size 3 field" "was computed for gridworld-3" \
    "$taskgeo" curriculum --size 5 --slip 0.3 --schedule $schedule --field "$tmp/f3.npy" --stages 10
done
refused "curriculum --size 3 --slip 0.3 on a --size 3 --slip 0 field (same sizes, other P)" "content CRC-32" \
  "$taskgeo" curriculum --size 3 --slip 0.3 --schedule geodesic --field "$tmp/f3.npy" --stages 10
# A schedule that reads no field would leave --field unread, another MDP's field unnoticed.
for schedule in linear "$tmp/f3.csv"; do
  refused "curriculum --field with --schedule $schedule (a field it would not read)" \
    "is used by the geodesic, linear-metric-speed and optimal schedules only" \
    "$taskgeo" curriculum --size 5 --slip 0.3 --schedule "$schedule" --field "$tmp/f3.npy" --stages 10
done
/usr/bin/python3 - "$tmp/f3" "$tmp/f3old" <<'PY'
# The set as an older taskgeo wrote it: F.json without "mdp", its checksum consistent.
import json, shutil, sys, zlib
src, dst = sys.argv[1], sys.argv[2]
for ext in ["npy", "axis0.npy", "axis1.npy", "gain.npy", "grad.npy", "accuracy.npy", "status.npy", "csv"]:
    shutil.copy(src + "." + ext, dst + "." + ext)
m = json.load(open(src + ".json")); del m["mdp"]; del m["checksum"]
m["checksum"] = "%08x" % zlib.crc32(json.dumps(m, separators=(",", ":"), sort_keys=True).encode())
json.dump(m, open(dst + ".json", "w"))
PY
refused "a field that records no MDP" "records no MDP" "$taskgeo" curriculum --size 3 --schedule optimal \
  --field "$tmp/f3old.npy" --stages 10
tried=$((tried + 1))
"$taskgeo" curriculum --size 3 --schedule geodesic --field "$tmp/f3.npy" --stages 10 > /dev/null \
  || fail "the field's own MDP was refused"
recovered=$((recovered + 1)); echo "recovered: the field's own MDP is accepted"

# --- Sizes estimated before allocation, and the smoothing kernel -----------
section "sizes estimated first"
geo=("$taskgeo" geodesic --metric "$tmp/f3.npy" --from -0.5,-0.5 --to 0.5,0.25 --out "$tmp/g.csv")
refused "anneal --steps 2147483647" "--steps 2147483647" "$taskgeo" anneal --size 3 --steps 2147483647
refused "anneal --grid-points 1000000 (optimal)" "--grid-points 1000000" "$taskgeo" anneal --size 3 \
  --schedule optimal --grid-points 1000000
refused "curriculum --stages 300000000" "--stages 300000000" "$taskgeo" curriculum --size 3 --stages 300000000
refused "curriculum --stages 2000000000" "--stages 2000000000" "$taskgeo" curriculum --size 3 --stages 2000000000
refused "curriculum --radius 1e6 (optimal)" "--radius 1e+06" "$taskgeo" curriculum --size 3 --schedule optimal \
  --field "$tmp/f3.npy" --radius 1e6
refused "geodesic --points 1000000000 (relax)" "--points 1000000000" "${geo[@]}" --solver relax --points 1000000000
refused "distance-map --resolution 100000" "--resolution 100000 (1e+10 distance-map nodes) needs about" \
  "$taskgeo" distance-map --metric "$tmp/f3.npy" --from 0,0 --resolution 100000 --out "$tmp/dm.npy"
refused "geodesic --terms 1000000 (spectral)" "--terms 1000000" "${geo[@]}" --solver spectral --terms 1000000
refused "geodesic --segments 1000000 (shooting)" "--segments 1000000" "${geo[@]}" --solver shooting --segments 1000000
refused "geodesic --resolution 100000 (lattice)" "--resolution 100000" "${geo[@]}" --solver lattice --resolution 100000
refused "geodesic --resolution 100000 (auto)" "--resolution 100000" "${geo[@]}" --solver auto --resolution 100000
refused "geodesic --points 1000000000 (shooting's output)" "--points 1000000000" "${geo[@]}" --solver shooting \
  --points 1000000000
refused "geodesic --tolerance 1e-30 on the exact metric" "tolerance must be >= 1e-15" "$taskgeo" geodesic \
  --metric exact --size 3 --from 0,0 --to 0.5,0.5 --solver relax --out "$tmp/g.csv" --tolerance 1e-30
refused "geodesic --tolerance 0 on a field" "tolerance" "${geo[@]}" --solver relax --tolerance 0
refused "geodesic --tolerance -1 on a field" "tolerance" "${geo[@]}" --solver relax --tolerance -1
# A kernel far wider than the field averages it: every such sigma gives the same route and length.
smooth_length() {  # smooth_length SIGMA FLAGS...: the --json length
  local sigma="$1"; shift
  "$taskgeo" geodesic --metric "$tmp/f3.npy" --from -0.5,-0.5 --to 0.5,0.25 --smooth "$sigma" "$@" --json \
    | json_field length
}
for solver in relax lattice; do
  tried=$((tried + 1))
  a=$(smooth_length 1e9 --solver $solver) || fail "--smooth 1e9 ($solver) exited $?"
  b=$(smooth_length 1e300 --solver $solver) || fail "--smooth 1e300 ($solver) exited $?"
  c=$(smooth_length 1e6 --solver $solver) || fail "--smooth 1e6 ($solver) exited $?"
  /usr/bin/python3 -c "import sys; a, b, c = map(float, sys.argv[1:]); assert a == b and abs(a - c) <= 1e-6 * a, (a, b, c)" \
    "$a" "$b" "$c" || fail "--smooth 1e9 / 1e300 / 1e6 ($solver): $a $b $c"
  recovered=$((recovered + 1)); echo "recovered: --smooth 1e9 = 1e300 = 1e6 ($solver): length $a"
done
for extra in "--solver lattice --smooth-of log-trace" "--solver shooting --smooth-of log"; do
  tried=$((tried + 1))
  l=$(smooth_length 1e9 $extra) || fail "--smooth 1e9 $extra exited $?"
  recovered=$((recovered + 1)); echo "recovered: --smooth 1e9 $extra: length $l"
done
for case in "geodesic --smooth 1e9" "linear-metric-speed --smooth 1e12"; do
  set -- $case
  tried=$((tried + 1))
  "$taskgeo" curriculum --size 3 --schedule "$1" --field "$tmp/f3.npy" "$2" "$3" --stages 10 > /dev/null \
    || fail "curriculum --schedule $case exited $?"
  recovered=$((recovered + 1)); echo "recovered: curriculum --schedule $case"
done

# --- Messages name the flag and the value as typed --------------------------
section "messages"
refused "--from just outside the field" "--from -1.0000000001,0 lies outside" "$taskgeo" geodesic \
  --metric "$tmp/f3.npy" --from -1.0000000001,0 --to 0.5,0.5 --solver relax --out "$tmp/g.csv"
refused "--to just outside the field" "--to 0.5,1.0000000001 lies outside" "$taskgeo" geodesic \
  --metric "$tmp/f3.npy" --from 0,0 --to 0.5,1.0000000001 --solver lattice --out "$tmp/g.csv"
refused "--range 0:1e308 (nodes overflow)" "--range 0:1e308" "$taskgeo" metric-field --size 3 --range 0:1e308 \
  --out "$tmp/x.npy"
refused "--range -1e308:1e308 (curriculum)" "--range -1e308:1e308" "$taskgeo" curriculum --size 3 \
  --schedule geodesic --range -1e308:1e308 --resolution 5
refused "--T 2147483648" "--T = 2147483648 (not a number of the option.s type, or outside its range)" "$taskgeo" friction --method truncated --T 2147483648
refused "--max-evaluations 1 on a flat field" "--max-evaluations 1 is too small" "${geo[@]}" --solver relax \
  --max-evaluations 1

# --- Outputs checked before computing -------------------------------------
section "outputs checked first"
mkdir "$tmp/dirout.csv"
refused "F.csv is a directory" "exists and is not a regular file" "$taskgeo" "${field[@]}" --out "$tmp/dirout.npy"
[ ! -e "$tmp/dirout.npy" ] || fail "a set was written beside the directory"
refused "--out in a missing directory" "--out" "$taskgeo" "${field[@]}" --out "$tmp/none/f.npy"
refused "--out without .npy" "must end in .npy" "$taskgeo" "${field[@]}" --out "$tmp/f.txt"

# --- Outputs that name an input --------------------------------------------
section "outputs naming inputs"
fresh_set
cp "$tmp/m1.json" "$tmp/in.json"; cp "$tmp/m1.json" "$tmp/in.csv"
clash() {  # clash WHAT CMD...: refused naming the clash, before computing, every input left as it was
  local before; before=$(cat "$tmp"/fs.* "$tmp"/in.* | md5sum)
  refused "$1" "would be overwritten" "${@:2}"
  [ "$(cat "$tmp"/fs.* "$tmp"/in.* | md5sum)" = "$before" ] || fail "$1: an input changed"
}
geo=("$taskgeo" geodesic --metric "$tmp/fs.npy" --from -0.5,-0.5 --to 0.5,0.25 --solver relax)
clash "geodesic --out the field's F.npy" "${geo[@]}" --out "$tmp/fs.npy"
clash "geodesic --out the field's F.json" "${geo[@]}" --out "$tmp/fs.json"
clash "geodesic --out the field's F.csv, another spelling" "${geo[@]}" --out "$tmp/./fs.csv"
clash "geodesic --out the field's F.axis1.npy" "${geo[@]}" --out "$tmp/fs.axis1.npy"
ln -sf "$tmp/fs.gain.npy" "$tmp/link.csv"
clash "geodesic --out a link to F.gain.npy" "${geo[@]}" --out "$tmp/link.csv"
rm "$tmp/link.csv"
clash "geodesic --out the --mdp file" "$taskgeo" geodesic --metric exact --env json --mdp "$tmp/in.json" --from 0 \
  --to 0.5 --out "$tmp/in.json"
clash "curriculum --out the field's F.npy" "$taskgeo" curriculum --size 5 --schedule geodesic --field "$tmp/fs.npy" \
  --out "$tmp/fs.npy"
clash "curriculum --out the field's F.grad.npy" "$taskgeo" curriculum --size 5 --schedule optimal --field \
  "$tmp/fs.npy" --out "$tmp/fs.grad.npy"
clash "curriculum --out the --schedule CSV" "$taskgeo" curriculum --size 5 --schedule "$tmp/in.csv" --out "$tmp/in.csv"
clash "metric-field --out whose F.csv is the --mdp file" "$taskgeo" metric-field --env json --mdp "$tmp/in.csv" \
  --resolution 5 --out "$tmp/in.npy"
clash "anneal --out the --mdp file" "$taskgeo" anneal --env json --mdp "$tmp/in.json" --lambda 1 --out "$tmp/in.json"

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
bad_mdp "bytes of JSON" "{\"num_states\": 2000000000, \"num_actions\": 1, $T, $F}"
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
# Duplicate keys: nlohmann would keep the last one silently.
bad_mdp "'transitions' appears twice" "{\"num_states\": 2, \"num_actions\": 1, $T, \"transitions\": [[0,0,0,0.5],[0,0,1,0.5],[1,0,0,1.0]], $F}"
bad_mdp "'num_states' appears twice" "{\"num_states\": 3, \"num_states\": 2, \"num_actions\": 1, $T, $F}"
bad_mdp "'features' appears twice" "{\"num_states\": 2, \"num_actions\": 1, $T, $F, \"features\": [[0],[1]]}"
bad_mdp "'name' appears twice" "{\"num_states\": 2, \"num_actions\": 1, $T, $F, \"name\": \"a\", \"name\": \"b\"}"
# Sizes a short text cannot hold, refused before they are allocated (under a 2 GB address-space limit).
printf '{"num_states": 50000000, "num_actions": 1, %s, %s}\n' "$T" "$F" > "$tmp/big.json"
refused "a 100-byte MDP declaring 50 million states" "bytes of JSON" \
  bash -c 'ulimit -v 2000000; exec "$@"' _ "$taskgeo" solve --env json --mdp "$tmp/big.json" --lambda 1
refused "--mdp /dev/zero" "not a regular file" "$taskgeo" solve --env json --mdp /dev/zero --lambda 1
mkdir -p "$tmp/adir.json"
refused "--mdp a directory" "is a directory" "$taskgeo" solve --env json --mdp "$tmp/adir.json" --lambda 1
bad_mdp "unichain" "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0,0,0,1.0],[1,0,1,1.0]], $F}"
# An MDP file given without --env json would be ignored (the result another MDP's).
printf '{"num_states": 2, "num_actions": 1, "transitions": [[0,0,1,1.0],[1,0,0,1.0]], "features": [[1.0],[0.0]]}\n' \
  > "$tmp/swap.json"
refused "--mdp without --env json (solve)" "is read only with --env json (here --env gridworld)" \
  "$taskgeo" solve --mdp "$tmp/swap.json" --lambda 0.5,0.5
refused "--mdp with --env random (metric-field)" "is read only with --env json (here --env random)" \
  "$taskgeo" metric-field --env random --mdp "$tmp/swap.json" --resolution 3 --out "$tmp/swapf.npy"
# An exactly periodic chain (a deterministic swap, period 2): named periodic, never blamed on underflow.
refused "perron on a periodic chain at alpha 1e-3" "is periodic (period 2), on which the Perron iteration can stall" \
  "$taskgeo" solve --env json --mdp "$tmp/swap.json" --lambda 0.5 --alpha 1e-3 --maxent-method perron
refused "the friction of a periodic chain" "has period 2; sum_t C(t) does not converge" \
  "$taskgeo" friction --env json --mdp "$tmp/swap.json" --lambda 0.5

# --- Oversize and out-of-range requests -----------------------------------
section "oversize and out-of-range requests"
refused "--size 30000" "30000" "$taskgeo" solve --size 30000
refused "metric-field --chunk -1" "--chunk must be >= 0 (0: one row of the last axis), got -1" \
  "$taskgeo" metric-field --size 3 --resolution 3 --chunk -1 --out "$tmp/chunk.npy"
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
no_temporaries

fault_totals
