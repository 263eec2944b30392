#!/usr/bin/env bash
# The build without MPI: configured with TASKGEO_WITH_MPI=OFF, and with MPI
# hidden from CMake (as on a machine without libopenmpi-dev, where the
# option defaults to OFF), taskgeo neither links MPI nor compiles its MPI
# code. Configure only (the build itself is the main one's minus that code).
# Usage: without_mpi.sh SOURCE_DIR.
set -eu
src="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
common=(-G Ninja -DTASKGEO_BUILD_RL=OFF -DTASKGEO_BUILD_TESTS=OFF -DTASKGEO_BUILD_BENCH=OFF -DTASKGEO_BUILD_PYTHON=OFF)
for mode in option-off mpi-absent; do
  if [ $mode = option-off ]; then flags=(-DTASKGEO_WITH_MPI=OFF); else flags=(-DCMAKE_DISABLE_FIND_PACKAGE_MPI=ON); fi
  cmake -S "$src" -B "$tmp/$mode" "${common[@]}" "${flags[@]}" > "$tmp/$mode.log" 2>&1 \
    || { cat "$tmp/$mode.log"; fail "configure ($mode)"; }
  grep -q "taskgeo: MPI OFF" "$tmp/$mode.log" || fail "$mode: MPI not reported OFF"
  ! grep -q "TASKGEO_HAVE_MPI\|libmpi" "$tmp/$mode/build.ninja" || fail "$mode: taskgeo still compiles or links MPI"
  echo "ok: configured without MPI ($mode)"
done
# Asking for MPI where there is none is an error naming the option.
if cmake -S "$src" -B "$tmp/forced" "${common[@]}" -DCMAKE_DISABLE_FIND_PACKAGE_MPI=ON -DTASKGEO_WITH_MPI=ON \
  > "$tmp/forced.log" 2>&1; then fail "TASKGEO_WITH_MPI=ON without MPI configured"; fi
grep -q "TASKGEO_WITH_MPI needs an MPI implementation" "$tmp/forced.log" || fail "forced: $(tail -5 "$tmp/forced.log")"
echo "ok: TASKGEO_WITH_MPI=ON without MPI refused"
echo PASS
