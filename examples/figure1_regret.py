"""Figure 1's comparison from Python: the cumulative regret of the straight
line, the straight line at constant metric speed, the geodesic and the
regret-optimal schedule, on the 7 x 7 grid world at alpha = 0.2, from
(0.0, 0.8) to (0.8, 0.0), under the one-stage-lag agent.

    PYTHONPATH=build/python /usr/bin/python3 examples/figure1_regret.py [STAGES] [RESOLUTION]

scripts/figure1.sh makes the full figure through the CLI (both friction
conventions, three agents, K = 100 on the 101 x 101 field); this is the
exact-friction lag column at a smaller default size (K = 50, 41 x 41).
"""
import sys

import taskgeo

stages = int(sys.argv[1]) if len(sys.argv) > 1 else 50
resolution = int(sys.argv[2]) if len(sys.argv) > 2 else 41
start, end = [0.0, 0.8], [0.8, 0.0]

m = taskgeo.gridworld(size=7)
field = taskgeo.metric_field(m, alpha=0.2, range=(-1, 1), resolution=resolution)
metric = taskgeo.SampledMetric(field)
options = taskgeo.GeodesicOptions()
options.lattice.axes = [list(a) for a in field.axes]
options.lattice.stencil = 4

schedules = {
    "linear": taskgeo.linear_schedule(start, end, stages),
    "linear-metric-speed": taskgeo.linear_metric_speed_schedule(metric, start, end, stages),
    "geodesic": taskgeo.geodesic_schedule(metric, start, end, stages, "lattice", options)[0],
    "optimal": taskgeo.optimal_schedule(m, field, start, end, stages=stages)[0],
}
print(f"{'schedule':22s} {'regret':>12s} {'predicted W':>12s} {'ratio':>7s}")
for name, schedule in schedules.items():
    ev = taskgeo.evaluate_curriculum(m, schedule, alpha=0.2, agent="lag")
    print(f"{name:22s} {ev.cumulative_regret:12.6g} {ev.predicted_excess_work:12.6g} {ev.ratio:7.3f}")
