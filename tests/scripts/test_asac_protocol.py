"""The statistics and the verdict rule of claim (c)'s protocol
(scripts/asac_stats.py, scripts/asac_protocol_c.py), on synthetic runs whose
answer is known."""
import json
import math
import os
import shutil
import sys

import numpy as np
import pytest
from scipy import stats

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
import asac_protocol_c  # noqa: E402
import asac_stats  # noqa: E402

RESULTS = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "results", "asac")


def test_paired_interval_matches_scipy_t_test():
    d = np.random.default_rng(3).normal(40.0, 100.0, 30)
    mean, (lo, hi), se = asac_stats.paired_interval(d)
    ci = stats.ttest_1samp(d, 0.0).confidence_interval(0.95)
    assert mean == pytest.approx(d.mean(), rel=1e-14)
    assert (lo, hi) == pytest.approx((ci.low, ci.high), rel=1e-12)
    assert se == pytest.approx(stats.sem(d), rel=1e-12)


def test_tost_agrees_with_the_90_percent_interval():
    rng = np.random.default_rng(4)
    for _ in range(200):
        d = rng.normal(rng.uniform(-300, 300), rng.uniform(50, 600), 30)
        _, (lo, hi), _ = asac_stats.paired_interval(d, 0.90)
        inside = -280 < lo and hi < 280
        assert (asac_stats.tost(d, 280) < 0.05) == inside


def test_power_matches_simulation():
    rng = np.random.default_rng(5)
    n, delta, sd = 30, 272.0, 514.7
    d = rng.normal(delta, sd, (40000, n))
    t = d.mean(axis=1) / (d.std(axis=1, ddof=1) / math.sqrt(n))
    simulated = np.mean(np.abs(t) > stats.t.ppf(0.975, n - 1))
    assert asac_stats.power_difference(n, delta, sd) == pytest.approx(simulated, abs=0.01)
    assert asac_stats.power_difference(n, asac_stats.detectable_difference(n, sd), sd) == pytest.approx(0.8, abs=1e-6)
    # TOST power by the closed-form simulation against applying tost() to whole samples.
    d0 = rng.normal(0.0, sd, (4000, n))
    applied = np.mean([asac_stats.tost(row, 280) < 0.05 for row in d0])
    assert asac_stats.power_equivalence(n, 280, sd) == pytest.approx(applied, abs=0.03)


SETTING = {"commit": "c0ffee", "blas": "OpenBLAS (Haswell)", "blas_kernel": "Haswell", "blas_threads": 1,
           "torch_version": "1.13.0", "torch_cpu_capability": "AVX2", "torch_threads": 1}


def write_run(root, name, returns, provenance=SETTING, steps=100000):
    d = os.path.join(root, name)
    os.makedirs(d)
    with open(os.path.join(d, "log.csv"), "w") as f:
        f.write("step,eval_return,alpha\n")
        for i, r in enumerate(returns):
            step = (i + 1) * 5000
            f.write("%d,nan,0.1\n" % (step - 1000))
            f.write("%d,%r,0.1\n" % (step, r))
    with open(os.path.join(d, "run.json"), "w") as f:
        json.dump({"provenance": provenance}, f)
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump({"steps": steps, "provenance": provenance}, f)


@pytest.fixture
def results(tmp_path):
    protocol = asac_protocol_c.load_protocol(RESULTS)
    del protocol["results"]
    protocol["setting"] = {k: SETTING[k] for k in ("blas_kernel", "torch_cpu_capability")}
    with open(tmp_path / "protocol-c.json", "w") as f:
        json.dump(protocol, f)
    return str(tmp_path), protocol


def fill(root, protocol, effect, noise, skip=()):
    rng = np.random.default_rng(6)
    base = os.path.join(root, protocol["runs_dir"])
    for arm, spec in protocol["arms"].items():
        for s in spec["seeds"]:
            if (arm, s) in skip:
                continue
            level = 5000 + (effect if arm == "mew" else 0) + rng.normal(0, noise)
            write_run(base, spec["run"].format(seed=s), [level] * 20)


def test_pending_until_every_run_is_done(results):
    root, protocol = results
    fill(root, protocol, 0, 100, skip={("auto", 1003)})
    verdict, analysis = asac_protocol_c.analyse(root)
    assert verdict.startswith("pending (74 of 75") and analysis is None


def test_verdicts_by_the_rule(results):
    root, protocol = results
    fill(root, protocol, 500, 100)
    assert asac_protocol_c.analyse(root)[0] == "MEW better"
    shutil.rmtree(os.path.join(root, protocol["runs_dir"]))
    fill(root, protocol, -500, 100)
    assert asac_protocol_c.analyse(root)[0] == "SAC-auto better"
    shutil.rmtree(os.path.join(root, protocol["runs_dir"]))
    fill(root, protocol, 0, 50)
    assert asac_protocol_c.analyse(root)[0].startswith("equivalent within the margin of 280")
    shutil.rmtree(os.path.join(root, protocol["runs_dir"]))
    fill(root, protocol, 0, 3000)
    assert asac_protocol_c.analyse(root)[0].startswith("inconclusive (power ")


def test_mixed_kernels_are_refused(results):
    root, protocol = results
    fill(root, protocol, 0, 100, skip={("auto", 1007)})
    other = dict(SETTING, blas_kernel="SkylakeX", blas="OpenBLAS (SkylakeX)")
    write_run(os.path.join(root, protocol["runs_dir"]), "auto_seed1007", [5000.0] * 20, provenance=other)
    with pytest.raises(asac_protocol_c.ProtocolError, match="differ in blas, blas_kernel"):
        asac_protocol_c.analyse(root)


def test_diverged_pairs_drop_out(results):
    root, protocol = results
    fill(root, protocol, 500, 100, skip={("mew", 1001)})
    d = os.path.join(root, protocol["runs_dir"], "mew_eta0.001_N5000_seed1001")
    os.makedirs(d)
    open(os.path.join(d, "DIVERGED"), "w").write("critic loss is not finite at step 40000\n")
    verdict, analysis = asac_protocol_c.analyse(root)
    assert verdict == "MEW better"
    assert len(analysis["comparisons"][0]["seeds"]) == 29
