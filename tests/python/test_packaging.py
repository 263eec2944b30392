"""taskgeo.__version__ and build_info() against what CMake configured, and
the field arrays as read-only views of the C++ buffers (no copy)."""
import gc
import os
import platform

import numpy as np
import pytest

import taskgeo


def configured(name):
    """What CTest says CMake configured (tests/CMakeLists.txt); skip by hand."""
    value = os.environ.get(name)
    if value is None:
        pytest.skip(f"{name} not set (CTest sets it)")
    return value


def test_version_is_the_cmake_project_version():
    assert taskgeo.__version__ == configured("TASKGEO_VERSION")
    assert taskgeo.build_info()["version"] == taskgeo.__version__


def test_build_info_reports_the_compiler_the_dependencies_rl_and_mpi():
    info = taskgeo.build_info()
    assert set(info) == {"version", "compiler", "build_type", "rl", "mpi", "dependencies"}
    assert info["compiler"] == configured("TASKGEO_COMPILER")
    assert info["rl"] is (configured("TASKGEO_BUILD_RL") == "1")
    assert info["mpi"] is (configured("TASKGEO_WITH_MPI") == "1")
    deps = info["dependencies"]
    # The interpreter the module was built for is the one running it.
    assert deps["python"] == platform.python_version()
    for name in ("pybind11", "eigen", "ceres", "sundials", "nlopt", "boost", "fftw", "nlohmann_json"):
        assert deps[name][0].isdigit(), (name, deps[name])
    assert ("mpi" in deps) is info["mpi"] and ("torch" in deps) is info["rl"]


@pytest.fixture(scope="module")
def field():
    return taskgeo.metric_field(taskgeo.gridworld(size=4), alpha=0.3, range=(-1, 1), resolution=7, progress=False)


ARRAYS = ("zeta", "metric", "grad", "gain", "accuracy", "condition", "residual")


@pytest.mark.parametrize("name", ARRAYS)
def test_field_arrays_are_read_only_views_of_one_buffer(field, name):
    first, second = getattr(field, name), getattr(field, name)
    assert np.shares_memory(first, second)
    assert first.base is field and not first.flags.writeable and not first.flags.owndata
    corner = (0,) * first.ndim
    value = first[corner]
    with pytest.raises(ValueError, match="read-only"):
        first[corner] = value + 1
    copy = np.array(first)
    copy[corner] = value + 1  # a copy is the caller's to write
    assert getattr(field, name)[corner] == value


def test_axes_are_read_only_views(field):
    a, b = field.axes, field.axes
    assert all(np.shares_memory(x, y) and not x.flags.writeable for x, y in zip(a, b))
    np.testing.assert_allclose(a[1], np.linspace(-1, 1, 7), rtol=0, atol=1e-15)  # lo + k (hi - lo) / (n - 1)


def test_views_hold_the_values_the_library_computes(field, tmp_path):
    # zeta (strided over the point-major C++ layout) equals the C-ordered file of the same field
    # and each point's own friction; metric is its symmetric part; grad equals the CLI's grad file.
    field.save(str(tmp_path / "f.npy"))
    np.testing.assert_array_equal(np.load(tmp_path / "f.npy"), field.zeta)
    np.testing.assert_array_equal(np.load(tmp_path / "f.grad.npy"), field.grad)
    np.testing.assert_array_equal(np.load(tmp_path / "f.gain.npy"), field.gain)
    np.testing.assert_array_equal(field.metric, (field.zeta + np.swapaxes(field.zeta, -1, -2)) / 2)
    m = taskgeo.gridworld(size=4)
    x, y = field.axes
    for i, j in ((0, 6), (2, 5), (6, 1)):
        point = taskgeo.friction(m, [x[i], y[j]], alpha=0.3)
        # Warm starts along the field's chunk move the last digits only.
        np.testing.assert_allclose(field.zeta[i, j], point.zeta, rtol=1e-9, atol=1e-12 * np.abs(point.zeta).max())
        np.testing.assert_allclose(field.gain[i, j], point.gain, rtol=1e-12)


def test_a_view_keeps_its_field_alive():
    f = taskgeo.metric_field(taskgeo.gridworld(size=4), alpha=0.3, range=(-1, 1), resolution=5, progress=False)
    zeta, metric, copy = f.zeta, f.metric, np.array(f.zeta)
    del f
    gc.collect()
    clobber = [np.full(25 * 4, 7.0) for _ in range(200)]  # reuse any freed memory
    np.testing.assert_array_equal(zeta, copy)
    np.testing.assert_array_equal(metric, (copy + np.swapaxes(copy, -1, -2)) / 2)
    assert len(clobber) == 200
