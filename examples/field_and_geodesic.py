"""The grid world's exact metric field and a geodesic through it, plotted.

    PYTHONPATH=build/python /usr/bin/python3 examples/field_and_geodesic.py [OUT.png] [RESOLUTION]

The field is the exact friction (T = infinity) on RESOLUTION^2 points of
(-1, 1)^2 (default 61); the geodesic from (0.0, 0.8) to (0.8, 0.0) is the
4-neighbour lattice route on the field's own nodes, refined by relaxation
on the interpolated field (solver "auto" without its shooting polish).
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import taskgeo

out = sys.argv[1] if len(sys.argv) > 1 else "field_and_geodesic.png"
resolution = int(sys.argv[2]) if len(sys.argv) > 2 else 61

m = taskgeo.gridworld(size=7)
field = taskgeo.metric_field(m, alpha=0.2, range=(-1, 1), resolution=resolution)
print(field.summary)
metric = taskgeo.SampledMetric(field)
options = taskgeo.GeodesicOptions()
options.lattice.axes = [list(a) for a in field.axes]
options.lattice.stencil = 4
options.pipeline.polish = False
result = taskgeo.geodesic(metric, [0.0, 0.8], [0.8, 0.0], solver="auto", options=options)
print(result.summary)

x, y = field.axes
trace = field.metric[..., 0, 0] + field.metric[..., 1, 1]
fig, ax = plt.subplots(figsize=(5.5, 4.5))
image = ax.pcolormesh(x, y, np.log10(trace.T + 1e-16), shading="auto", cmap="viridis")
fig.colorbar(image, ax=ax, label="log10 tr g")
ax.plot(*result.points.T, color="white", label=f"geodesic, length {result.summary.length:.3f}")
ax.plot([0.0, 0.8], [0.8, 0.0], color="white", linestyle="--", label="straight line")
ax.set_xlabel("lambda_1")
ax.set_ylabel("lambda_2")
ax.legend(loc="lower left", fontsize=8)
fig.tight_layout()
fig.savefig(out, dpi=120)
print("wrote", out)
