"""The Python bindings against the C++ library's own numbers (through the
CLI), closed forms and independent identities; shapes, dtypes and errors."""
import os
import signal
import subprocess
import threading

import numpy as np
import pytest

import taskgeo


def test_minimal_script_of_the_issue():
    m = taskgeo.gridworld(size=7)
    r = taskgeo.friction(m, [0.2, 0.6], alpha=0.2)
    assert isinstance(r.gain, float)
    assert isinstance(r.zeta, np.ndarray) and r.zeta.shape == (2, 2) and r.zeta.dtype == np.float64
    f = taskgeo.metric_field(m, alpha=0.2, range=(-1, 1), resolution=21)
    assert f.zeta.shape == (21, 21, 2, 2) and f.zeta.dtype == np.float64
    assert len(f.axes) == 2 and all(a.shape == (21,) for a in f.axes)
    np.testing.assert_allclose(f.axes[0], np.linspace(-1, 1, 21), rtol=0, atol=1e-15)
    assert f.gain.shape == (21, 21) and f.grad.shape == (21, 21, 2) and f.metric.shape == (21, 21, 2, 2)
    np.testing.assert_array_equal(f.metric, (f.zeta + np.swapaxes(f.zeta, -1, -2)) / 2)


def test_three_features_field_and_geodesic_equal_the_cli(cli):
    m = taskgeo.gridworld(size=4, slip=0.1, features=3)
    assert m.features.shape[-1] == 3
    r = taskgeo.friction(m, [0.2, 0.6, 0.1], alpha=0.2)
    j = cli("friction", "--size", "4", "--slip", "0.1", "--features", "3", "--lambda", "0.2,0.6,0.1")
    np.testing.assert_allclose(r.zeta, j["zeta"], rtol=1e-14, atol=0)
    f = taskgeo.metric_field(m, alpha=0.2, range=(-1, 1), resolution=5)
    assert f.zeta.shape == (5, 5, 5, 3, 3)
    path = taskgeo.geodesic(taskgeo.SampledMetric(f), [0.8, -0.5, -0.3], [0.9, 0.3, 0.2], solver="lattice")
    assert path.points.shape[1] == 3 and path.summary.termination == "converged"


@pytest.mark.parametrize("method, extra, cli_extra", [
    ("exact", {}, []),
    ("truncated", {"horizon": 500}, ["--T", "500"]),
    ("sampled", {"trajectory_length": 20000, "replicas": 4, "seed": 3},
     ["--samples", "20000", "--replicas", "4", "--seed", "3"]),
])
def test_friction_equals_the_cli(cli, method, extra, cli_extra):
    m = taskgeo.gridworld(size=7)
    r = taskgeo.friction(m, [0.2, 0.6], alpha=0.2, method=method, **extra)
    j = cli("friction", "--lambda", "0.2,0.6", "--alpha", "0.2", "--method", method, *cli_extra)
    assert r.method == j["method"] == method
    assert r.gain == pytest.approx(j["gain"], rel=1e-15)
    np.testing.assert_allclose(r.zeta, j["zeta"], rtol=1e-14, atol=0)
    np.testing.assert_allclose(r.covariance, j["covariance"], rtol=1e-14, atol=0)
    if method == "sampled":
        assert r.standard_error.shape == (2, 2)
        np.testing.assert_allclose(r.standard_error, j["standard_error"], rtol=1e-14)
        exact = taskgeo.friction(m, [0.2, 0.6], alpha=0.2)
        # The estimate within 5 of its standard errors of the exact sum.
        assert abs(r.zeta[1, 1] - exact.zeta[1, 1]) <= 5 * r.standard_error[1, 1]
    else:
        assert r.standard_error is None


def test_bandit_friction_is_beta_times_the_covariance():
    arms = np.array([[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]])
    alpha, lam = 0.5, np.array([0.3, -0.2])
    r = taskgeo.friction(taskgeo.bandit(arms), lam, alpha=alpha)
    pi = np.exp(arms @ lam / alpha)
    pi /= pi.sum()
    centred = arms - pi @ arms
    np.testing.assert_allclose(r.zeta, (centred.T * pi) @ centred / alpha, rtol=1e-12, atol=1e-15)
    assert r.gain == pytest.approx(alpha * np.log(np.exp(arms @ lam / alpha).sum()), rel=1e-13)


def test_solve_shapes_and_identities():
    m = taskgeo.random_mdp(states=6, actions=3, features=2, seed=4)
    s = taskgeo.solve(m, [0.1, -0.3], alpha=0.3)
    assert s.policy.shape == (6, 3) and s.bias.shape == (6,) and s.stationary.shape == (6,)
    assert s.pair_distribution.shape == (18,) and s.feature_mean.shape == (2,)
    assert all(a.dtype == np.float64 for a in (s.policy, s.bias, s.stationary))
    np.testing.assert_allclose(s.policy.sum(axis=1), 1, rtol=1e-14)
    np.testing.assert_allclose(s.pair_distribution @ m.features, s.feature_mean, rtol=1e-12)
    assert s.residual <= 1e-12 and s.method == "policy-iteration"
    e = taskgeo.evaluate_policy(m, m.reward([0.1, -0.3]), s.policy, alpha=0.3)
    assert e["gain"] == pytest.approx(s.gain, rel=1e-12)


def test_mdp_from_dense_sparse_and_state_only_arrays():
    g = taskgeo.gridworld(size=5, slip=0.1)
    S, A, L = g.num_states, g.num_actions, g.num_features
    P = g.kernel()
    assert P.shape == (S, A, S)
    phi = g.features.reshape(S, A, L)
    expected = taskgeo.friction(g, [0.4, 0.1])
    dense = taskgeo.Mdp(P, phi, name="dense")
    state_only = taskgeo.Mdp(P, phi[:, 0, :])
    s, a, t = np.nonzero(P)
    sparse = taskgeo.Mdp((s, a, t, P[s, a, t]), phi)
    for m in (dense, state_only, sparse):
        r = taskgeo.friction(m, [0.4, 0.1])
        assert r.gain == pytest.approx(expected.gain, rel=1e-14)
        np.testing.assert_allclose(r.zeta, expected.zeta, rtol=1e-12, atol=1e-300)
    assert dense.name == "dense" and state_only.has_state_only_features
    again = taskgeo.Mdp.from_json(dense.to_json())
    np.testing.assert_array_equal(again.kernel(), dense.kernel())


def test_bad_arrays_are_rejected_clearly():
    P = taskgeo.gridworld(size=3).kernel()
    phi = np.zeros((9, 2))
    with pytest.raises(ValueError, match=r"phi \(S, A, L\): expected shape \(9, 5, n\), got \(9, 4, 2\)"):
        taskgeo.Mdp(P, np.zeros((9, 4, 2)))
    bad = phi.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        taskgeo.Mdp(P, bad)
    leaky = P.copy()
    leaky[0, 0, 0] += 0.5
    with pytest.raises(taskgeo.Error, match="sum"):
        taskgeo.Mdp(leaky, phi)
    with pytest.raises(ValueError, match=r"lambda: expected shape \(2,\), got \(3,\)"):
        taskgeo.friction(taskgeo.gridworld(), [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="expected an array of numbers"):
        taskgeo.friction(taskgeo.gridworld(), ["a", "b"])
    with pytest.raises(TypeError, match="unexpected keyword argument 'horizn'"):
        taskgeo.friction(taskgeo.gridworld(), [0.1, 0.2], horizn=3)


def test_errors_carry_the_cli_message(cli, tmp_path):
    missing = str(tmp_path / "none.json")
    with pytest.raises(RuntimeError) as from_cli:
        cli("solve", "--env", "json", "--mdp", missing)
    with pytest.raises(taskgeo.Error) as from_python:
        taskgeo.Mdp.load(missing)
    # The CLI names the flag the value came from; the library's message follows it unchanged.
    assert from_cli.value.args[0] == "taskgeo: --env json --mdp " + missing + ": " + str(from_python.value)


def test_field_equals_the_cli_files(cli, tmp_path):
    m = taskgeo.gridworld(size=7)
    out = tmp_path / "cli.npy"
    cli("metric-field", "--alpha", "0.2", "--range", "-1:1", "--resolution", "21", "--out", out)
    f = taskgeo.metric_field(m, alpha=0.2, range=(-1, 1), resolution=21, progress=False)
    for ours, theirs in ((f, taskgeo.MetricField.load(str(out))),):
        np.testing.assert_array_equal(ours.zeta, theirs.zeta)
        np.testing.assert_array_equal(ours.gain, theirs.gain)
        np.testing.assert_array_equal(ours.axes[1], theirs.axes[1])
    np.testing.assert_array_equal(np.load(out), f.zeta)
    np.testing.assert_array_equal(np.load(tmp_path / "cli.gain.npy"), f.gain)
    f.save(str(tmp_path / "py.npy"))
    np.testing.assert_array_equal(np.load(tmp_path / "py.npy"), f.zeta)
    np.testing.assert_array_equal(np.load(tmp_path / "py.axis0.npy"), f.axes[0])
    assert f.summary.points == 441 and f.summary.max_residual <= 1e-12
    assert taskgeo.MetricField.load(str(out)).summary is None


def test_field_releases_the_gil_and_stops_on_ctrl_c():
    m = taskgeo.gridworld(size=7)
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    taskgeo.metric_field(m, resolution=41, progress=False)
    stop.set()
    counter.join()
    assert len(ticks) > 10  # the counter ran while the field was computed

    timer = threading.Timer(0.1, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        taskgeo.metric_field(m, resolution=301, progress=False)
    timer.join()


def test_mdp_metric_is_the_friction_and_its_derivative_the_difference():
    m = taskgeo.gridworld(size=5, slip=0.1)
    g = taskgeo.MdpMetric(m, alpha=0.2)
    lam = np.array([0.3, -0.1])
    np.testing.assert_allclose(g.g(lam), taskgeo.friction(m, lam).metric, rtol=1e-12)
    zeta, dzeta = g.friction(lam)
    assert dzeta.shape == (2, 2, 2)
    h = 1e-5
    for k in range(2):
        e = np.eye(2)[k] * h
        central = (taskgeo.friction(m, lam + e).zeta - taskgeo.friction(m, lam - e).zeta) / (2 * h)
        np.testing.assert_allclose(dzeta[k], central, rtol=1e-6, atol=1e-9 * np.abs(zeta).max())


def poincare(lam):
    return np.eye(2) / lam[1] ** 2


def poincare_dg(lam):
    return np.array([np.zeros((2, 2)), -2 * np.eye(2) / lam[1] ** 3])


@pytest.mark.parametrize("solver", ["shooting", "relax", "spectral", "auto", "lattice"])
def test_every_solver_finds_the_half_plane_distance(solver):
    a, b = [-1.0, 1.0], [1.0, 1.0]
    exact = taskgeo.poincare_distance(a, b)
    options = taskgeo.GeodesicOptions()
    options.lattice.lower, options.lattice.upper = np.array([-1.5, 0.5]), np.array([1.5, 3.0])
    r = taskgeo.geodesic(taskgeo.poincare_half_plane(), a, b, solver=solver, options=options)
    assert r.summary.solver == solver and r.summary.termination == "converged" and r.summary.tolerance_met
    assert r.points.shape == (r.summary.path_points, 2) and r.times.shape == (r.summary.path_points,)
    np.testing.assert_allclose(r.points[[0, -1]], [a, b], atol=1e-12)
    # Measured: 1.3e-10 for the precise solvers (relax, spectral, auto; the shooting path's own
    # quadrature), 5.2e-3 for the 4-neighbour lattice's metrication error; bounds about 10x.
    tolerance = 0.03 if solver == "lattice" else 1.5e-9
    assert r.summary.length == pytest.approx(exact, rel=tolerance)
    assert taskgeo.length(taskgeo.poincare_half_plane(), r.path) == pytest.approx(exact, rel=tolerance)


def test_callback_metric_equals_the_built_in_half_plane():
    for dg in (poincare_dg, None):
        g = taskgeo.CallbackMetric(poincare, dimension=2, dg=dg, lower=[-10, 0], upper=[10, 10], open=True)
        lam = np.array([0.2, 0.7])
        np.testing.assert_allclose(g(lam), taskgeo.poincare_half_plane().g(lam), rtol=1e-15)
        assert g.gaussian_curvature(lam) == pytest.approx(-1, rel=1e-5)
        r = taskgeo.geodesic(g, [-1, 1], [1, 1], solver="relax", options=taskgeo.RelaxationOptions(points=65))
        built_in = taskgeo.geodesic(taskgeo.poincare_half_plane(), [-1, 1], [1, 1], solver="relax",
                                    options=taskgeo.RelaxationOptions(points=65))
        assert r.summary.length == pytest.approx(built_in.summary.length, rel=1e-7)
        assert g.evaluations > 0
    with pytest.raises(ValueError, match=r"metric callback result: expected shape \(2, 2\)"):
        taskgeo.CallbackMetric(lambda lam: np.eye(3), dimension=2).g([0, 1])


def test_closed_forms_and_paths():
    flat = taskgeo.warped_flat(0.5)
    p, q = np.array([-1.0, 0.0]), np.array([1.0, 0.5])
    r = taskgeo.geodesic(flat, p, q, solver="spectral", options=taskgeo.SpectralOptions(terms=16))
    assert r.summary.length == pytest.approx(taskgeo.warped_flat_distance(p, q, 0.5), rel=1e-10)
    line = taskgeo.straight_path(p, q, n=33, interpolation="linear")
    assert taskgeo.length(flat, line) >= r.summary.length
    assert taskgeo.energy(flat, r.path) == pytest.approx(r.summary.length ** 2, rel=1e-13)  # measured 1.3e-14
    s = taskgeo.cumulative_length(flat, r.path)
    assert s.shape == (len(r.path),) and s[-1] == pytest.approx(r.summary.length, rel=1e-9)
    sphere = taskgeo.unit_sphere()
    assert sphere.gaussian_curvature([1.0, 0.3]) == pytest.approx(1, rel=1e-6)
    gamma = sphere.christoffel([1.0, 0.3])
    assert gamma.shape == (2, 2, 2)
    assert gamma[0, 1, 1] == pytest.approx(-np.sin(1.0) * np.cos(1.0), rel=1e-12)


def test_options_objects():
    o = taskgeo.RelaxationOptions(points=65, stationarity_tolerance=1e-7)
    assert o.points == 65 and o.stationarity_tolerance == 1e-7 and o.max_iterations == 500
    s = taskgeo.ShootingOptions(segments=4, method="bdf")
    assert s.method == "bdf"
    g = taskgeo.GeodesicOptions()
    g.shooting.segments = 3
    assert g.shooting.segments == 3
    with pytest.raises(TypeError, match="no_such"):
        taskgeo.LatticeOptions(no_such=1)
    assert set(taskgeo.solver_names()) >= {"shooting", "relax", "lattice", "spectral", "auto"}


def test_curriculum_equals_the_cli(cli):
    m = taskgeo.gridworld(size=7)
    schedule = taskgeo.linear_schedule([0.0, 0.8], [0.8, 0.0], stages=10)
    ev = taskgeo.evaluate_curriculum(m, schedule, alpha=0.2, agent="vi:2")
    j = cli("curriculum", "--schedule", "linear", "--stages", "10", "--agent", "vi:2")
    assert ev.cumulative_regret == pytest.approx(j["cumulative_regret"], rel=1e-14)
    assert ev.predicted_excess_work == pytest.approx(j["predicted_excess_work"], rel=1e-14)
    np.testing.assert_allclose(ev.regret, j["regret"], rtol=1e-13, atol=1e-300)
    assert ev.lambdas.shape == (11, 2) and ev.regret.shape == (11,) and ev.agent == "vi:2"


def test_optimal_schedule_beats_the_straight_line():
    m = taskgeo.gridworld(size=7)
    f = taskgeo.metric_field(m, alpha=0.2, range=(-1, 1), resolution=11, progress=False)
    schedule, summary = taskgeo.optimal_schedule(m, f, [0.0, 0.8], [0.8, 0.0], stages=10, max_iterations=20)
    assert schedule.points.shape == (11, 2) and summary.refined_cost <= summary.initial_exact_cost
    optimal = taskgeo.evaluate_curriculum(m, schedule).cumulative_regret
    linear = taskgeo.evaluate_curriculum(m, taskgeo.linear_schedule([0.0, 0.8], [0.8, 0.0], 10)).cumulative_regret
    assert optimal == pytest.approx(summary.refined_cost, rel=1e-9)
    assert optimal < linear


def test_geodesic_schedule_on_a_field():
    m = taskgeo.gridworld(size=7)
    f = taskgeo.metric_field(m, alpha=0.2, range=(-1, 1), resolution=11, progress=False)
    metric = taskgeo.SampledMetric(f)
    options = taskgeo.GeodesicOptions()
    options.lattice.axes = [list(a) for a in f.axes]
    options.lattice.stencil = 4
    schedule, summary, path = taskgeo.geodesic_schedule(metric, [0.0, 0.8], [0.8, 0.0], 10, "lattice", options)
    assert schedule.kind == "geodesic" and schedule.points.shape == (11, 2)
    assert summary.length == pytest.approx(taskgeo.length(metric, path, summary.regularization), rel=1e-3)


def test_anneal_equals_the_cli(cli):
    m = taskgeo.gridworld(size=7)
    for schedule in ("exp", "mew"):
        r = taskgeo.anneal(m, [1.0, 0.5], steps=20, schedule=schedule)
        j = cli("anneal", "--steps", "20", "--schedule", schedule)
        assert r.cumulative_regret == pytest.approx(j["cumulative_regret"], rel=1e-13)
        np.testing.assert_allclose(r.alphas, j["alphas"], rtol=1e-14)
        assert r.alphas.shape == (21,) and r.alphas[-1] == pytest.approx(0.02, rel=1e-12)


def test_mew_scheduler_stepped_from_python():
    rng = np.random.default_rng(0)
    s = taskgeo.TemperatureScheduler(mode="mew", eta=1e-3, recency=500, alpha0=0.2)
    assert s.alpha == 0.2 and s.name.startswith("mew")
    rewards = np.empty(0)
    beta = 1 / 0.2
    for step in range(1, 30):
        rewards = np.concatenate([rewards, rng.normal(size=50)])[-500:]
        rep = s.update(rewards, step=step)
        if rep.updated:
            # The paper's text rule: d beta = eta / sqrt(zeta + eps).
            assert rep.delta_beta == pytest.approx(1e-3 / np.sqrt(max(rep.friction, 0) + 1e-8), rel=1e-12)
            beta += rep.delta_beta
        assert s.alpha == pytest.approx(1 / beta, rel=1e-12) and rep.alpha == s.alpha
    state = s.save_state()
    twin = taskgeo.TemperatureScheduler(mode="mew", eta=1e-3, recency=500, alpha0=0.2)
    twin.load_state(state)
    assert twin.update(rewards, step=30).alpha == s.update(rewards, step=30).alpha
    constant = taskgeo.TemperatureScheduler(mode="const", alpha0=0.05)
    assert constant.update(rewards, step=1).alpha == 0.05


def test_field_on_explicit_axes_and_resumed_from_its_checkpoint(tmp_path):
    m = taskgeo.gridworld(size=5)
    axes = [np.linspace(-1, 1, 5), np.array([0.0, 0.25, 1.0])]
    f = taskgeo.metric_field(m, axes=axes, checkpoint=str(tmp_path / "chunks"), progress=False)
    assert f.zeta.shape == (5, 3, 2, 2) and f.shape == (5, 3)
    np.testing.assert_allclose(f.zeta[3, 1], taskgeo.friction(m, [0.5, 0.25]).zeta, rtol=1e-12, atol=1e-300)
    again = taskgeo.metric_field(m, axes=axes, checkpoint=str(tmp_path / "chunks"), progress=False)
    assert again.summary.chunks_resumed == again.summary.chunks == 5
    np.testing.assert_array_equal(again.zeta, f.zeta)


def test_mdp_files_and_options_repr(tmp_path):
    m = taskgeo.random_mdp(states=4, actions=2, features=3, seed=9)
    m.save(str(tmp_path / "m.json"))
    back = taskgeo.Mdp.load(str(tmp_path / "m.json"))
    np.testing.assert_array_equal(back.kernel(), m.kernel())
    np.testing.assert_array_equal(back.features, m.features)
    assert m.features.shape == (8, 3) and m.base_reward.shape == (8,)
    assert repr(taskgeo.RelaxationOptions(points=65)).startswith("RelaxationOptions(points=65, ")
    assert "method='bdf'" in repr(taskgeo.ShootingOptions(method="bdf"))


# ---- Hostile input (docs/robustness.md): refused at once, naming the problem ----


def test_mdp_json_with_a_duplicate_key_is_refused_naming_it():
    text = ('{"num_states": 2, "num_actions": 1, "transitions": [[0,0,0,0.7],[0,0,1,0.3],[1,0,0,1.0]], '
            '"transitions": [[0,0,0,0.5],[0,0,1,0.5],[1,0,0,1.0]], "features": [[1],[0]]}')
    with pytest.raises(taskgeo.Error, match="key 'transitions' appears twice"):
        taskgeo.Mdp.from_json(text)
    with pytest.raises(taskgeo.Error, match="not a regular file"):
        taskgeo.Mdp.load("/dev/zero")


def test_a_complex_transition_law_is_refused_not_taken_by_its_real_part():
    P = np.array([[[0.7, 0.3]], [[1.0, 0.0]]])
    phi = np.array([[[1.0]], [[0.0]]])
    assert taskgeo.Mdp(P, phi).num_states == 2
    with pytest.raises(ValueError, match="complex"):
        taskgeo.Mdp(P.astype(complex), phi)


@pytest.mark.parametrize("solver", ["relax", "shooting", "spectral", "lattice"])
@pytest.mark.parametrize("g, problem", [
    (lambda lam: np.diag([1.0, -1.0]), "not positive semi-definite"),
    (lambda lam: -np.eye(2), "not positive semi-definite"),
    (lambda lam: np.array([[1.0, 0.5], [0.0, 1.0]]), "not symmetric"),
    (lambda lam: np.full((2, 2), np.nan), "not finite"),
])
def test_a_callback_that_is_not_a_metric_is_refused_by_every_solver(solver, g, problem):
    metric = taskgeo.CallbackMetric(g, dimension=2, lower=[-1, -1], upper=[1, 1])
    # A NaN is refused where the array is converted (ValueError), the others where g is checked.
    with pytest.raises((taskgeo.Error, ValueError), match=problem):
        taskgeo.geodesic(metric, [-0.5, -0.5], [0.5, 0.25], solver=solver)


def test_sizes_are_estimated_before_anything_is_allocated():
    m = taskgeo.gridworld(size=3)
    with pytest.raises(taskgeo.Error, match="100000 x 100000 grid"):
        taskgeo.metric_field(m, resolution=100000, progress=False)
    flat = taskgeo.CallbackMetric(lambda lam: np.eye(2), dimension=2, lower=[-1, -1], upper=[1, 1])
    big = [
        ("relax", taskgeo.RelaxationOptions(points=10**9), "points 1000000000"),
        ("shooting", taskgeo.ShootingOptions(segments=10**6), "ShootingOptions.segments 1000000"),
        ("spectral", taskgeo.SpectralOptions(terms=10**6), "SpectralOptions.terms 1000000"),
        ("lattice", taskgeo.LatticeOptions(resolution=100000), "LatticeOptions.resolution 100000"),
    ]
    for solver, options, name in big:
        with pytest.raises(taskgeo.Error, match=name):
            taskgeo.geodesic(flat, [-0.5, -0.5], [0.5, 0.25], solver=solver, options=options)
    # The same flat metric with the default sizes: the Euclidean length.
    r = taskgeo.geodesic(flat, [-0.5, -0.5], [0.5, 0.25], solver="relax")
    assert r.summary.length == pytest.approx(np.hypot(1.0, 0.75), rel=1e-10)
    # Schedules, paths, maps, curricula and annealing: refused naming the size, not MemoryError
    # (std::bad_alloc) or an allocation of tens of GB.
    f = taskgeo.metric_field(m, resolution=5, progress=False)
    line = taskgeo.straight_path([-0.5, -0.5], [0.5, 0.25])
    sized = [
        (lambda: taskgeo.linear_schedule([0, 0], [1, 1], stages=10**9), "stages 1000000000"),
        (lambda: taskgeo.linear_metric_speed_schedule(flat, [0, 0], [0.5, 0.5], dense_points=10**9),
         "dense_points 1000000000"),
        (lambda: taskgeo.linear_metric_speed_schedule(flat, [0, 0], [0.5, 0.5], stages=10**9), "stages 1000000000"),
        (lambda: taskgeo.constant_speed_schedule(flat, line, stages=10**9), "stages 1000000000"),
        (lambda: taskgeo.geodesic_schedule(flat, [0, 0], [0.5, 0.5], stages=10**9), "stages 1000000000"),
        (lambda: taskgeo.straight_path([0, 0], [1, 1], n=10**9), "n 1000000000"),
        (lambda: taskgeo.reparameterize_constant_speed(flat, line, points=10**9), "points 1000000000"),
        (lambda: taskgeo.distance_map(flat, [0.0, 0.0], taskgeo.DistanceMapOptions(resolution=100000)),
         "DistanceMapOptions.resolution 100000"),
        (lambda: taskgeo.anneal(m, [0.3, 0.3], steps=2**31 - 1), "steps 2147483647"),
        (lambda: taskgeo.anneal(m, [0.3, 0.3], steps=10, grid_points=10**9), "grid_points 1000000000"),
        (lambda: taskgeo.optimal_schedule(m, f, [0, 0], [0.5, 0.5], stages=10**9), "stages 1000000000"),
        (lambda: taskgeo.optimal_schedule(m, f, [0, 0], [0.5, 0.5], stages=10, radius=1e6), "radius 1e\\+06"),
    ]
    for call, name in sized:
        with pytest.raises(taskgeo.Error, match=name):
            call()


def test_a_field_of_another_mdp_is_refused_by_the_optimal_schedule():
    small = taskgeo.gridworld(size=3)
    other = taskgeo.gridworld(size=3, slip=0.3)
    f = taskgeo.metric_field(small, resolution=5, progress=False)
    with pytest.raises(taskgeo.Error, match="was computed for gridworld-3"):
        taskgeo.optimal_schedule(other, f, [0.0, 0.5], [0.5, 0.0], stages=10)


def test_ctrl_c_stops_a_solve_on_a_python_metric():
    def g(lam):
        return np.eye(2) * (1 + lam[0] ** 2)

    metric = taskgeo.CallbackMetric(g, dimension=2, lower=[-1, -1], upper=[1, 1])
    timer = threading.Timer(0.1, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        # 301^2 nodes with 16 edges each: minutes of Python calls unless the interrupt is honoured.
        taskgeo.geodesic(metric, [-0.5, -0.5], [0.5, 0.25], solver="lattice",
                         options=taskgeo.LatticeOptions(resolution=301))
    timer.join()


def test_sampled_metric_takes_the_cli_field_options_and_names_its_interpolant():
    m = taskgeo.gridworld(size=5)
    f = taskgeo.metric_field(m, alpha=0.3, range=(-1, 1), resolution=11, progress=False)
    assert taskgeo.SampledMetric(f).interpolation == "limited"
    for interpolation in ("limited", "spline", "monotone"):
        metric = taskgeo.SampledMetric(f, interpolation=interpolation)
        r = taskgeo.geodesic(metric, [0.0, 0.8], [0.5, -0.5], solver="lattice")
        assert r.summary.interpolant == interpolation
    smoothed = taskgeo.SampledMetric(f, smooth=0.2, smooth_of="log")
    assert smoothed.name.endswith("-smoothed-log")
    with pytest.raises(taskgeo.Error, match="interpolation"):
        taskgeo.SampledMetric(f, interpolation="cubic")


def test_distance_map_on_the_half_plane():
    # The closed form at the map's 121^2 grid over [0.25, 2.6]^2 from (0.5, 0.5).
    metric = taskgeo.poincare_half_plane()
    options = taskgeo.DistanceMapOptions(lower=[0.25, 0.25], upper=[2.6, 2.6], resolution=121)
    d = taskgeo.distance_map(metric, [0.5, 0.5], options)
    assert d.distance.shape == (121, 121) and d.flow.shape == (121, 121, 2)
    exact = np.arccosh(1 + (1.5 ** 2 + 1.5 ** 2) / (2 * 0.5 * 2))
    assert d.distance_at([2.0, 2.0]) == pytest.approx(exact, rel=1e-3)
    path = d.backtrack([2.0, 2.0])
    assert taskgeo.length(metric, path) == pytest.approx(exact, rel=1e-3)
    assert d.summary.termination == "converged" and d.summary.interpolant == ""


def test_an_exactly_periodic_chain_is_solved_or_named_periodic():
    # Two states swapped by their one action: period 2, gain the mean reward (0.5 + 0.1) / 2
    # whatever alpha (one action, no entropy), the bias +-(0.5 - 0.1) / 4 up to a constant.
    P = np.zeros((2, 1, 2))
    P[0, 0, 1] = P[1, 0, 0] = 1
    swap = taskgeo.Mdp(P, np.array([[[1.0, 0.0]], [[0.0, 1.0]]]))
    assert swap.period() == 2
    for method in ("policy-iteration", "rvi"):
        for alpha in (0.2, 1e-3):
            s = taskgeo.solve(swap, [0.5, 0.1], alpha=alpha, method=method)
            assert abs(s.gain - 0.3) < 1e-15
            assert abs((s.bias[0] - s.bias[1]) - 0.2) < 1e-15
    assert abs(taskgeo.solve(swap, [0.5, 0.1], alpha=0.2, method="perron").gain - 0.3) < 1e-15
    with pytest.raises(taskgeo.Error, match=r"is periodic \(period 2\), on which the Perron iteration can stall") as e:
        taskgeo.solve(swap, [0.5, 0.1], alpha=1e-3, method="perron")
    assert "underflow" not in str(e.value)
    with pytest.raises(taskgeo.Error, match="has period 2; sum_t C"):
        taskgeo.friction(swap, [0.5, 0.1])


# Each long entry point on a C++ metric (or an MDP), run in a child process:
# the child says "ready" just before the call, gets SIGINT 0.5 s into it and
# must raise KeyboardInterrupt. Uninterrupted, every call runs for minutes
# (measured: see docs/python.md), so a child that finishes, or is still
# running 10 s after the signal (the machine may be loaded), fails the test.
_SETUP = """
import numpy as np, taskgeo
grid = taskgeo.gridworld(size=7)
exact = taskgeo.MdpMetric(grid, alpha=0.2, lower=[-1, -1], upper=[1, 1])
sampled = taskgeo.SampledMetric(taskgeo.metric_field(grid, resolution=21, progress=False))
"""
_LONG_CALLS = {
    "lattice on an exact MdpMetric": "taskgeo.geodesic(exact, [-0.5, -0.5], [0.5, 0.25], solver='lattice', "
    "options=taskgeo.LatticeOptions(resolution=301))",
    "relax on an exact MdpMetric": "taskgeo.geodesic(exact, [-0.5, -0.5], [0.5, 0.25], solver='relax', "
    "options=taskgeo.RelaxationOptions(points=4001))",
    "shooting on an exact MdpMetric": "taskgeo.geodesic(exact, [-0.9, -0.9], [0.9, 0.9], solver='shooting', "
    "options=taskgeo.ShootingOptions(segments=400))",
    "lattice on a SampledMetric": "taskgeo.geodesic(sampled, [-0.9, -0.9], [0.9, 0.9], solver='lattice', "
    "options=taskgeo.LatticeOptions(resolution=3001))",
    "distance map on an exact MdpMetric": "taskgeo.distance_map(exact, [0.0, 0.0], "
    "taskgeo.DistanceMapOptions(resolution=401))",
    "linear metric-speed schedule on an exact MdpMetric": "taskgeo.linear_metric_speed_schedule(exact, "
    "[-0.9, -0.9], [0.9, 0.9], stages=100, dense_points=1000000)",
    "curriculum regret": "taskgeo.evaluate_curriculum(grid, taskgeo.linear_schedule([0, 0], [1, 1], stages=200000))",
    "annealing": "taskgeo.anneal(grid, [0.3, 0.3], alpha_final=0.1, steps=200000)",
}


@pytest.mark.parametrize("call", sorted(_LONG_CALLS))
def test_ctrl_c_stops_a_long_call_within_seconds(call):
    import sys
    import time

    script = _SETUP + (
        "import sys\nprint('ready', flush=True)\ntry:\n    " + _LONG_CALLS[call] +
        "\nexcept KeyboardInterrupt:\n    print('interrupted', flush=True)\n    sys.exit(0)\nprint('finished')\n")
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env=os.environ)
    try:
        assert child.stdout.readline().strip() == "ready", child.stderr.read()
        time.sleep(0.5)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=10)
        stopped = time.monotonic() - sent
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert out.strip() == "interrupted", (out, err)
    assert child.returncode == 0, err
    print(f"{call}: stopped {stopped:.2f} s after SIGINT")
