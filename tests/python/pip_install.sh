#!/usr/bin/env bash
# `pip install .` as a Python user runs it (README, "Python"): a fresh
# virtual environment with the system site-packages (Debian's NumPy), the
# checkout installed through the in-tree PEP 517 backend with --no-index
# (so nothing may be fetched), the module imported from outside the source
# tree with the CMake project's version and `pip show` metadata, then
# `pip uninstall` leaving no file behind.
#   pip_install.sh PYTHON SOURCE_DIR BUILD_DIR VERSION RL MPI
# BUILD_DIR is the backend's CMake build directory: a configured one is built
# as it is (its module packaged); RL and MPI (1 or 0) are what its
# configuration built, which build_info() must report.
set -u
python="$1"
source_dir="$2"
build_dir="$3"
version="$4"
expect_rl="$5"
expect_mpi="$6"
fail() { echo "FAIL: $*"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
unset PYTHONPATH
export PIP_DISABLE_PIP_VERSION_CHECK=1 PYTHONDONTWRITEBYTECODE=1

"$python" -m venv --system-site-packages "$tmp/venv" || fail "python3 -m venv (python3-venv)"
pip=("$tmp/venv/bin/python" -m pip)
settings=(--config-settings "build-dir=$build_dir")
"${pip[@]}" install --no-index "${settings[@]}" "$source_dir" > "$tmp/install.log" 2>&1 \
  || { cat "$tmp/install.log"; fail "pip install $source_dir"; }
grep -q "Successfully installed taskgeo-$version" "$tmp/install.log" || { cat "$tmp/install.log"; fail "install log"; }
echo "ok: pip install (taskgeo-$version)"

cd "$tmp"
site=$("$tmp/venv/bin/python" -c "import sysconfig; print(sysconfig.get_path('platlib'))")
"$tmp/venv/bin/python" - "$site" "$version" "$expect_rl" "$expect_mpi" << 'PY' || fail "import from $tmp"
import os, sys
import numpy as np
import taskgeo
site, version, rl, mpi = sys.argv[1:]
assert os.path.dirname(taskgeo.__file__) == site, (taskgeo.__file__, site)
assert taskgeo.__version__ == version, (taskgeo.__version__, version)
info = taskgeo.build_info()
assert info["version"] == version and info["rl"] is (rl == "1") and info["mpi"] is (mpi == "1"), info
r = taskgeo.friction(taskgeo.gridworld(), [0.2, 0.6])
assert r.zeta.shape == (2, 2) and np.isfinite(r.zeta).all()
print("ok: import taskgeo", taskgeo.__version__, "from", taskgeo.__file__)
PY
show=$("${pip[@]}" show taskgeo) || fail "pip show taskgeo"
grep -qx "Version: $version" <<< "$show" || fail "pip show: $show"
grep -qx "Requires: numpy" <<< "$show" || fail "pip show: $show"
echo "ok: pip show: $(grep -e ^Name -e ^Version -e ^Location <<< "$show" | tr '\n' ' ')"

"${pip[@]}" uninstall -y taskgeo > "$tmp/uninstall.log" 2>&1 || { cat "$tmp/uninstall.log"; fail "pip uninstall"; }
left=$(find "$site" -maxdepth 1 -iname "taskgeo*")
[ -z "$left" ] || fail "left after uninstall: $left"
"$tmp/venv/bin/python" -c "
import importlib.util, sys
spec = importlib.util.find_spec('taskgeo')
sys.exit(spec is not None and spec.origin.startswith(sys.argv[1]))" "$site" || fail "taskgeo still imports from $site"
echo "ok: pip uninstall removed every file"
echo PASS
