"""The README's Python example runs as written, what it says about the
geodesic solvers on the grid-world field holds, and the notebook example
(examples/curriculum_notebook.py) runs headless to its plot."""
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import taskgeo

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def readme_python_example():
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as f:
        text = f.read()
    section = text[text.index("\n## Python\n") :]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_python_example_runs_as_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(readme_python_example(), "README.md", "exec"), namespace)
    f, path = namespace["f"], namespace["path"]
    assert (tmp_path / "field.npy").exists() and f.zeta.shape == (21, 21, 2, 2)
    # The route joins the two ends and is no longer than the straight line.
    np.testing.assert_array_equal(path.points[[0, -1]], [[0.0, 0.8], [0.8, 0.0]])
    straight = taskgeo.length(namespace["g"], taskgeo.straight_path([0.0, 0.8], [0.8, 0.0]))
    assert 0 < path.summary.length < straight


@pytest.fixture(scope="module")
def gridworld_metric():
    f = taskgeo.metric_field(taskgeo.gridworld(size=7), alpha=0.2, range=(-1, 1), resolution=21, progress=False)
    return taskgeo.SampledMetric(f)


@pytest.mark.parametrize("solver", ["relax", "shooting", "spectral"])
def test_local_solvers_raise_on_the_gridworld_field_as_the_readme_says(gridworld_metric, solver):
    with pytest.raises(taskgeo.Error, match=f"geodesic {solver}"):
        taskgeo.geodesic(gridworld_metric, [0.0, 0.8], [0.8, 0.0], solver=solver)


def test_auto_starts_from_the_lattice_route_and_relaxes_below_it(gridworld_metric):
    lattice = taskgeo.geodesic(gridworld_metric, [0.0, 0.8], [0.8, 0.0], solver="lattice")
    auto = taskgeo.geodesic(gridworld_metric, [0.0, 0.8], [0.8, 0.0], solver="auto")
    assert auto.summary.length < lattice.summary.length


@pytest.mark.parametrize("solver", ["relax", "shooting", "spectral"])
def test_local_solvers_converge_on_the_half_plane(solver):
    p, q = [-1.0, 0.5], [1.2, 1.5]
    r = taskgeo.geodesic(taskgeo.poincare_half_plane(), p, q, solver=solver)
    assert abs(r.summary.length - taskgeo.poincare_distance(p, q)) < 1e-5


def test_the_notebook_example_runs_headless(tmp_path):
    out = tmp_path / "notebook.png"
    # The module this suite imports, wherever it came from (PYTHONPATH may be relative).
    module_dir = os.path.dirname(os.path.abspath(taskgeo.__file__))
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=os.pathsep.join([module_dir, os.environ.get("PYTHONPATH", "")]))
    done = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "curriculum_notebook.py"), str(out), "21",
                           "20"], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    with open(out, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    # The printed regrets are evaluate_curriculum's, recomputed here.
    m = taskgeo.gridworld(size=7)
    straight = taskgeo.evaluate_curriculum(m, taskgeo.linear_schedule([0.0, 0.8], [0.8, 0.0], 20), alpha=0.2)
    row = re.search(r"^straight line +(\S+) +(\S+)$", done.stdout, re.M)
    assert row, done.stdout
    assert float(row.group(1)) == pytest.approx(straight.cumulative_regret, rel=1e-5)
    assert float(row.group(2)) == pytest.approx(straight.predicted_excess_work, rel=1e-5)
    # The regret curve it plots sums to the total.
    assert straight.regret.sum() == pytest.approx(straight.cumulative_regret, rel=1e-12)

