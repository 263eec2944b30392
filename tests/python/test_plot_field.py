"""scripts/plot_field.py, the picture scripts/run.sh draws of the field it
computed: from the CLI's files, written atomically, bad input refused."""
import os
import subprocess
import sys

import taskgeo

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_plot_field_draws_what_run_sh_computed_and_refuses_bad_input(tmp_path):
    # scripts/run.sh's picture, from the CLI's files: a field and a geodesic's CSV.
    f = taskgeo.metric_field(taskgeo.gridworld(size=4), alpha=0.2, range=(-1, 1), resolution=9, progress=False)
    f.save(str(tmp_path / "f.npy"))
    metric = taskgeo.SampledMetric(f)
    route = taskgeo.geodesic(metric, [0.0, 0.8], [0.8, 0.0], solver="lattice")
    (tmp_path / "path.csv").write_text(taskgeo.path_to_csv(metric, route.path))
    script = os.path.join(ROOT, "scripts", "plot_field.py")
    out = tmp_path / "f.png"
    done = subprocess.run([sys.executable, script, str(tmp_path / "f.npy"), str(out), "--path", str(tmp_path / "path.csv")],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and not list(tmp_path.glob("*.tmp.*"))
    bad = subprocess.run([sys.executable, script, str(tmp_path / "missing.npy"), str(tmp_path / "g.png")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.startswith("plot_field: field ") and not (tmp_path / "g.png").exists()
    bad = subprocess.run([sys.executable, script, str(tmp_path / "f.npy"), str(tmp_path / "g.png"), "--path",
                          str(tmp_path / "f.csv")], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.startswith("plot_field: --path ") and not (tmp_path / "g.png").exists()
