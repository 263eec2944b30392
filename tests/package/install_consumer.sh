#!/usr/bin/env bash
# The installed CMake package, as another project sees it: installs the
# build into a temporary prefix, checks the package files (a version file,
# no absolute paths into this machine's build or source tree, no libc10 by
# path, no internal warnings target), then builds and runs a small consumer
# with find_package(taskgeo 0.1) (and taskgeo::asac where the deep-RL part
# is installed), imports the installed Python module (where built) and
# checks that find_package(taskgeo 1.0) is refused.
#   install_consumer.sh BUILD_DIR SOURCE_DIR
set -u
build="$1"
source_dir="$2"
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log" 2>&1 || { cat "$tmp/install.log"; fail "install"; }
package="$tmp/prefix/lib/cmake/taskgeo"
[ -f "$package/taskgeoConfigVersion.cmake" ] || fail "no taskgeoConfigVersion.cmake"
if grep -n -e "$build" -e "$source_dir" -e "libc10" -e "taskgeo_warnings" -e "taskgeo::warnings" "$package"/*.cmake; then
  fail "the installed package names the lines above"
fi
echo "ok: package files"

launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$here/consumer" -B "$tmp/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$tmp/prefix" \
  "${launcher[@]}" > "$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; fail "configure with find_package(taskgeo 0.1)"; }
cmake --build "$tmp/consumer" > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; fail "consumer build"; }
"$tmp/consumer/consumer" | grep -q "^gain 0.821973907775" || fail "consumer output: $("$tmp/consumer/consumer")"
echo "ok: consumer: $("$tmp/consumer/consumer")"
if [ -f "$tmp/prefix/lib/libtaskgeo_asac.a" ]; then
  [ -x "$tmp/consumer/consumer_rl" ] || fail "taskgeo::asac installed but the consumer did not see it"
  "$tmp/consumer/consumer_rl" || fail "consumer_rl exited $?"
  [ -x "$tmp/prefix/bin/taskgeo-rl" ] || fail "taskgeo-rl not installed beside taskgeo"
  "$tmp/prefix/bin/taskgeo" train --help | grep -q -- "--temperature" || fail "installed taskgeo train does not hand over"
  echo "ok: consumer_rl and the installed taskgeo train"
fi
module=$(find "$tmp/prefix" -name "taskgeo.cpython-*.so" | head -1)
if [ -n "$module" ]; then
  case "$module" in
    "$tmp/prefix"/lib/python3*/dist-packages/*) ;;
    *) fail "Python module installed at $module, not in lib/python3.X/dist-packages" ;;
  esac
  gain=$(PYTHONPATH=$(dirname "$module") /usr/bin/python3 -c \
    "import taskgeo; print(repr(taskgeo.friction(taskgeo.gridworld(), [0.2, 0.6]).gain))") || fail "installed module"
  [ "$gain" = "$(awk '{print $2}' <<< "$("$tmp/consumer/consumer")")" ] || fail "installed module: gain $gain"
  echo "ok: installed Python module: gain $gain"
fi
cmake -S "$here/consumer" -B "$tmp/refused" -G Ninja -DCMAKE_PREFIX_PATH="$tmp/prefix" -DTASKGEO_WANTED=1.0 \
  > "$tmp/refused.log" 2>&1 && fail "find_package(taskgeo 1.0) accepted version 0.1"
grep -q "compatible with requested version" "$tmp/refused.log" || { cat "$tmp/refused.log"; fail "refusal not by version"; }
echo "ok: find_package(taskgeo 1.0) refused"
