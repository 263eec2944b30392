#!/usr/bin/python3
"""Half-plane geodesic: taskgeo's shooting against SciPy's solve_bvp, in one run.

usage: /usr/bin/python3 bench/shooting_vs_scipy.py build/bench/bench_solvers_compare [--repeats 15]

The problem is the closed-form test's: the Poincare half-plane, (-1, 0.5) ->
(1.2, 1.5), distance arccosh(1 + |p - q|^2 / (2 p_y q_y)). solve_bvp solves
lambda'' = -Gamma(lambda)(lambda', lambda') on t in [0, 1] from the straight
line (its default collocation, tol 1e-4 to 1e-10, analytic Jacobian of the
right-hand side); its length is |v(0)|_g, the speed being constant. The C++
times are the medians of as many warm solves in one process
(`bench_solvers_compare --halfplane-shooting N --method M`, for the default
ERK and for CVODES's Adams), as solve_bvp's are warm calls in this one.
Medians over the repeats, of wall time and of the thread's CPU time (on a
shared machine the wall time is inflated by the other jobs; the ratio is
taken on CPU time).
"""
import json
import math
import statistics
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_bvp

P, Q = np.array([-1.0, 0.5]), np.array([1.2, 1.5])
EXACT = math.acosh(1 + ((Q - P) ** 2).sum() / (2 * P[1] * Q[1]))


def rhs(t, y):
    # Half-plane Christoffels: x'' = 2 x' y' / y, y'' = (y'^2 - x'^2) / y.
    x, yy, u, v = y
    return np.vstack([u, v, 2 * u * v / yy, (v * v - u * u) / yy])


def jac(t, y):
    x, yy, u, v = y
    n = y.shape[1]
    J = np.zeros((4, 4, n))
    J[0, 2] = 1
    J[1, 3] = 1
    J[2, 1] = -2 * u * v / yy ** 2
    J[2, 2] = 2 * v / yy
    J[2, 3] = 2 * u / yy
    J[3, 1] = -(v * v - u * u) / yy ** 2
    J[3, 2] = -2 * u / yy
    J[3, 3] = 2 * v / yy
    return J


def bc(ya, yb):
    return np.array([ya[0] - P[0], ya[1] - P[1], yb[0] - Q[0], yb[1] - Q[1]])


def scipy_run(tol):
    t = np.linspace(0, 1, 11)
    y0 = np.vstack([P[0] + t * (Q[0] - P[0]), P[1] + t * (Q[1] - P[1]),
                    np.full_like(t, Q[0] - P[0]), np.full_like(t, Q[1] - P[1])])
    start, cpu = time.perf_counter(), time.thread_time()
    sol = solve_bvp(rhs, bc, t, y0, fun_jac=jac, tol=tol, max_nodes=100000)
    ms, cpu_ms = 1e3 * (time.perf_counter() - start), 1e3 * (time.thread_time() - cpu)
    x, yy, u, v = sol.y[:, 0]
    length = math.sqrt(u * u + v * v) / yy
    return ms, cpu_ms, abs(length / EXACT - 1), sol.status


def cpp_run(bench, repeats, method):
    out = subprocess.run([bench, "--halfplane-shooting", str(repeats), "--method", method], check=True,
                         capture_output=True, text=True).stdout
    j = json.loads(out)
    return j["median_ms"], j["median_cpu_ms"], j["relative_error"]


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    bench = sys.argv[1]
    repeats = int(sys.argv[sys.argv.index("--repeats") + 1]) if "--repeats" in sys.argv else 15
    rows = []
    for tol in (1e-4, 1e-6, 1e-8, 1e-10):
        runs = [scipy_run(tol) for _ in range(repeats)]
        rows.append((f"scipy solve_bvp tol {tol:g}", statistics.median(r[0] for r in runs),
                     statistics.median(r[1] for r in runs), runs[-1][2], runs[-1][3]))
    ms, cpu, err = cpp_run(bench, repeats, "adams")
    rows.append(("taskgeo shooting, CVODES adams (rtol 1e-10)", ms, cpu, err, 0))
    ms, cpu, err = cpp_run(bench, repeats, "erk")
    rows.append(("taskgeo shooting (defaults: ARKODE erk)", ms, cpu, err, 0))
    print("| solver | median wall ms | median CPU ms | relative length error | status |")
    print("|---|---|---|---|---|")
    for name, ms, cpu, err, status in rows:
        print(f"| {name} | {ms:.3f} | {cpu:.3f} | {err:.2e} | {status} |")
    # Equal accuracy: the fastest solve_bvp row at least as accurate as shooting (or 2e-10), on CPU time.
    cpp = rows[-1]
    peers = [r for r in rows[:-2] if r[3] <= max(cpp[3], 2e-10)]
    if peers:
        best = min(peers, key=lambda r: r[2])
        print(f"\nat equal accuracy: {best[0]} / shooting = {best[2] / cpp[2]:.1f}x CPU time "
              f"({best[1] / cpp[1]:.1f}x wall; {repeats} repeats)")


if __name__ == "__main__":
    main()
