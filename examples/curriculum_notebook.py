# %% [markdown]
# # From an MDP to a curriculum's regret, in one notebook
#
# A notebook in the percent format (`# %%` cells: Jupyter with jupytext, VS Code,
# Spyder open it as cells) that also runs as a plain script:
#
#     PYTHONPATH=build/python /usr/bin/python3 examples/curriculum_notebook.py [OUT.png] [RESOLUTION] [STAGES]
#
# (or with the module installed by `pip install .`). It goes MDP -> metric field
# -> geodesic -> the curriculum's exact regret -> a plot, on the paper's 7 x 7
# grid world at alpha = 0.2, from lambda = (0.0, 0.8) to (0.8, 0.0). Defaults:
# a 41 x 41 field and 50 stages (under a minute on one core); scripts/figure1.sh
# is the paper-sized version through the command line.

# %%
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import taskgeo  # noqa: E402

out = sys.argv[1] if len(sys.argv) > 1 else "curriculum_notebook.png"
resolution = int(sys.argv[2]) if len(sys.argv) > 2 else 41
stages = int(sys.argv[3]) if len(sys.argv) > 3 else 50
start, end = [0.0, 0.8], [0.8, 0.0]
print("taskgeo", taskgeo.__version__, taskgeo.build_info()["compiler"])

# %% [markdown]
# ## The MDP
# The 7 x 7 grid world with two goal features: the reward is lambda . phi(s, a).

# %%
m = taskgeo.gridworld(size=7)
solution = taskgeo.solve(m, start, alpha=0.2)
print(f"{m.num_states} states, {m.num_actions} actions; gain at the start {solution.gain:.6f}")

# %% [markdown]
# ## The metric field
# The exact friction tensor zeta(lambda) on a grid of (-1, 1)^2. Its arrays are
# read-only views of the C++ field: reading them twice copies nothing.

# %%
field = taskgeo.metric_field(m, alpha=0.2, range=(-1, 1), resolution=resolution, progress=False)
print(field.summary)
assert np.shares_memory(field.zeta, field.zeta)
trace = field.metric[..., 0, 0] + field.metric[..., 1, 1]
print(f"Tr g from {trace.min():.3g} to {trace.max():.3g}")

# %% [markdown]
# ## The geodesic
# On this field the geodesic is not unique (the ridge lambda_1 = lambda_2 splits
# the routes), and the local solvers (relax, shooting, spectral) raise
# taskgeo.Error for it; the lattice solver finds the shortest route on the
# field's own nodes (4-neighbour stencil, as in the paper).

# %%
metric = taskgeo.SampledMetric(field)
lattice = taskgeo.LatticeOptions(axes=[list(a) for a in field.axes], stencil=4)
geodesic = taskgeo.geodesic(metric, start, end, solver="lattice", options=lattice)
straight = taskgeo.straight_path(start, end)
print(f"geodesic length {geodesic.summary.length:.4f}, straight line {taskgeo.length(metric, straight):.4f}")

# %% [markdown]
# ## The curriculum's regret
# K stages along each route (the geodesic at constant metric speed), run by the
# one-stage-lag agent; the regret is exact, and W is the excess work the
# metric predicts for it.

# %%
options = taskgeo.GeodesicOptions()
options.lattice = lattice
schedules = {
    "straight line": taskgeo.linear_schedule(start, end, stages),
    "geodesic": taskgeo.geodesic_schedule(metric, start, end, stages, "lattice", options)[0],
}
evaluations = {name: taskgeo.evaluate_curriculum(m, s, alpha=0.2, agent="lag") for name, s in schedules.items()}
print(f"{'schedule':14s} {'regret':>12s} {'predicted W':>12s}")
for name, ev in evaluations.items():
    print(f"{name:14s} {ev.cumulative_regret:12.6g} {ev.predicted_excess_work:12.6g}")

# %% [markdown]
# ## The picture
# Left: log10 Tr g with both routes. Right: the cumulative regret per stage.

# %%
fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
x, y = field.axes
image = left.pcolormesh(x, y, np.log10(trace.T), shading="auto", cmap="viridis")
fig.colorbar(image, ax=left, label="log10 Tr g")
left.plot(*geodesic.points.T, color="white", label=f"geodesic, length {geodesic.summary.length:.3f}")
left.plot(*np.array([start, end]).T, color="white", linestyle="--", label="straight line")
left.set(xlabel="lambda_1", ylabel="lambda_2", aspect="equal")
left.legend(loc="lower left", fontsize=8)
for name, ev in evaluations.items():
    right.plot(np.cumsum(ev.regret), label=f"{name}: {ev.cumulative_regret:.4g}")
right.set(xlabel="stage", ylabel="cumulative regret", title=f"one-stage-lag agent, {stages} stages")
right.legend(fontsize=8)
fig.tight_layout()
fig.savefig(out, dpi=110)
print("wrote", out)
