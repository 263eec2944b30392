"""The PEP 517 build backend of `pip install .` (pyproject.toml names it).

It needs nothing outside the standard library (pyproject.toml's
build-system requires is empty), so pip builds with no network and no
setuptools. The wheel holds the one extension module, built by the
project's own CMake:

- build_wheel configures the checkout into a build directory (default
  build-pip/ in the checkout; `--config-settings build-dir=DIR` for another)
  with only what the module needs (no tests, benchmarks, deep-RL part or MPI)
  for the interpreter running pip, builds the target taskgeo_python and
  writes taskgeo-VERSION-TAG.whl. A directory that is configured already is
  built as it is, so `build-dir=build` packages the module of an existing
  build. `--config-settings cmake-args="-DA=B ..."` adds arguments to a new
  configuration; `jobs=N` sets the build's parallelism.
- build_sdist archives the files git tracks, with PKG-INFO.

The version is the CMake project's: the wheel's is the one CMake wrote into
the build (python/CMakeLists.txt), the sdist's is read from project().
"""
import base64
import hashlib
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import zipfile

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODULE_TARGET = "taskgeo_python"


def _fail(message):
    raise RuntimeError("taskgeo build: " + message)


def _project_table():
    if tomllib is None:
        _fail("reading pyproject.toml needs Python 3.11 or later (tomllib)")
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        return tomllib.load(f)["project"]


def _metadata(version):
    """The core metadata (version 2.1) of pyproject.toml's [project] table."""
    project = _project_table()
    lines = [
        "Metadata-Version: 2.1",
        "Name: " + project["name"],
        "Version: " + version,
        "Summary: " + project.get("description", ""),
    ]
    if "requires-python" in project:
        lines.append("Requires-Python: " + project["requires-python"])
    if "text" in project.get("license", {}):
        lines.append("License: " + project["license"]["text"])
    lines += ["Requires-Dist: " + d for d in project.get("dependencies", [])]
    body = ""
    if "readme" in project:
        lines.append("Description-Content-Type: text/markdown")
        with open(os.path.join(ROOT, project["readme"]), encoding="utf-8") as f:
            body = "\n" + f.read()
    return "\n".join(lines) + "\n" + body


def _settings(config_settings):
    # pip gives a key given more than once as a list: cmake-args are joined, others refused.
    settings = {}
    for key, value in (config_settings or {}).items():
        if isinstance(value, list) and key != "cmake-args":
            _fail("--config-settings %s given %d times" % (key, len(value)))
        settings[key] = " ".join(value) if isinstance(value, list) else value
    known = {"build-dir", "cmake-args", "jobs"}
    unknown = sorted(set(settings) - known)
    if unknown:
        _fail("unknown --config-settings key '%s' (known: %s)" % (unknown[0], ", ".join(sorted(known))))
    return settings


def _run(command, cwd=None):
    print("taskgeo build: " + " ".join(shlex.quote(c) for c in command), file=sys.stderr, flush=True)
    done = subprocess.run(command, cwd=cwd)
    if done.returncode != 0:
        _fail("'%s' exited %d" % (" ".join(command), done.returncode))


def _configure(build_dir, extra_args):
    if shutil.which("cmake") is None:
        _fail("cmake not found (Debian: scripts/setup.sh installs it)")
    command = ["cmake", "-S", ROOT, "-B", build_dir, "-DCMAKE_BUILD_TYPE=Release",
               "-DPython_EXECUTABLE=" + os.path.realpath(sys.executable), "-DTASKGEO_BUILD_PYTHON=ON",
               "-DTASKGEO_BUILD_TESTS=OFF", "-DTASKGEO_BUILD_BENCH=OFF", "-DTASKGEO_BUILD_RL=OFF",
               "-DTASKGEO_WITH_MPI=OFF"]
    if shutil.which("ninja"):
        command += ["-G", "Ninja"]
    _run(command + shlex.split(extra_args))


def _build_module(settings):
    """Builds the extension; returns (path of the module file, version)."""
    build_dir = os.path.abspath(settings.get("build-dir") or os.path.join(ROOT, "build-pip"))
    if not os.path.isfile(os.path.join(build_dir, "CMakeCache.txt")):
        _configure(build_dir, settings.get("cmake-args", ""))
    elif settings.get("cmake-args"):
        _fail("cmake-args given, but %s is configured already (remove it, or give another build-dir)" % build_dir)
    jobs = settings.get("jobs") or str(os.cpu_count() or 1)
    if not jobs.isdigit() or int(jobs) < 1:
        _fail("--config-settings jobs=%s: expected a positive integer" % jobs)
    _run(["cmake", "--build", build_dir, "--target", MODULE_TARGET, "--parallel", jobs])
    module = os.path.join(build_dir, "python", "taskgeo" + sysconfig.get_config_var("EXT_SUFFIX"))
    if not os.path.isfile(module):
        _fail("%s was not built: is %s configured for another Python than %s?" % (module, build_dir, sys.executable))
    with open(os.path.join(build_dir, "python", "VERSION"), encoding="ascii") as f:
        version = f.read().strip()
    return module, version


def _wheel_tag():
    """cpXY-cpXY-PLATFORM of the running interpreter (the module's ABI)."""
    if sys.implementation.name != "cpython":
        _fail("the module is built for CPython, not " + sys.implementation.name)
    python = "cp%d%d" % sys.version_info[:2]
    platform = re.sub(r"[-.]", "_", sysconfig.get_platform())
    return "%s-%s-%s" % (python, python, platform)


def _record_line(name, data):
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode("ascii")
    return "%s,sha256=%s,%d" % (name, digest, len(data))


def get_requires_for_build_wheel(config_settings=None):
    return []


def get_requires_for_build_sdist(config_settings=None):
    return []


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    settings = _settings(config_settings)
    module, version = _build_module(settings)
    name = _project_table()["name"]
    tag = _wheel_tag()
    dist_info = "%s-%s.dist-info" % (name, version)
    with open(module, "rb") as f:
        files = [(os.path.basename(module), f.read())]
    files += [
        (dist_info + "/METADATA", _metadata(version).encode("utf-8")),
        (dist_info + "/WHEEL", ("Wheel-Version: 1.0\nGenerator: taskgeo python/pep517_backend.py\n"
                                "Root-Is-Purelib: false\nTag: %s\n" % tag).encode("ascii")),
        (dist_info + "/top_level.txt", b"taskgeo\n"),
    ]
    record = "".join(_record_line(n, d) + "\n" for n, d in files) + dist_info + "/RECORD,,\n"
    files.append((dist_info + "/RECORD", record.encode("ascii")))
    wheel_name = "%s-%s-%s.whl" % (name, version, tag)
    final = os.path.join(wheel_directory, wheel_name)
    partial = final + ".partial"
    with zipfile.ZipFile(partial, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for n, d in files:
            info = zipfile.ZipInfo(n, date_time=(1980, 1, 1, 0, 0, 0))
            info.external_attr = (0o755 if n.endswith(".so") else 0o644) << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, d)
    os.replace(partial, final)
    return wheel_name


def _cmake_project_version():
    with open(os.path.join(ROOT, "CMakeLists.txt"), encoding="utf-8") as f:
        match = re.search(r"project\(\s*taskgeo\s+VERSION\s+([0-9.]+)", f.read())
    if not match:
        _fail("CMakeLists.txt: no project(taskgeo VERSION x.y.z)")
    return match.group(1)


def build_sdist(sdist_directory, config_settings=None):
    _settings(config_settings)
    version = _cmake_project_version()
    name = _project_table()["name"]
    listed = subprocess.run(["git", "-C", ROOT, "ls-files", "-z"], capture_output=True)
    if listed.returncode != 0:
        _fail("build_sdist lists the files git tracks; %s is not a git checkout" % ROOT)
    base = "%s-%s" % (name, version)
    final = os.path.join(sdist_directory, base + ".tar.gz")
    partial = final + ".partial"
    with tarfile.open(partial, "w:gz", format=tarfile.PAX_FORMAT) as tar:
        for path in sorted(p for p in listed.stdout.decode("utf-8").split("\0") if p):
            if os.path.isfile(os.path.join(ROOT, path)):
                tar.add(os.path.join(ROOT, path), arcname=base + "/" + path, recursive=False)
        pkg_info = _metadata(version).encode("utf-8")
        info = tarfile.TarInfo(base + "/PKG-INFO")
        info.size = len(pkg_info)
        tar.addfile(info, io.BytesIO(pkg_info))
    os.replace(partial, final)
    return base + ".tar.gz"
