#!/usr/bin/python3
"""Error vs time of the geodesic solvers from bench_solvers_compare's CSV.

usage: /usr/bin/python3 scripts/plot_solver_bench.py solvers.csv [solvers.png]
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    source = sys.argv[1]
    target = sys.argv[2] if len(sys.argv) > 2 else source.rsplit(".", 1)[0] + ".png"
    # A reference row (reference 0: it is what the others are measured against) has no error.
    rows = [r for r in csv.DictReader(open(source)) if r["status"] == "converged" and float(r["reference"]) > 0]
    problems = sorted({r["problem"] for r in rows})
    fig, axes = plt.subplots(1, len(problems), figsize=(4.5 * len(problems), 4), squeeze=False)
    markers = {"relax": "o", "shooting": "s", "spectral": "^", "lattice": "x", "auto": "*"}
    for ax, problem in zip(axes[0], problems):
        for solver, marker in markers.items():
            pts = [(float(r["median_ms"]), max(float(r["relative_error"]), 1e-16)) for r in rows
                   if r["problem"] == problem and r["solver"] == solver]
            if pts:
                ax.loglog([p[0] for p in pts], [p[1] for p in pts], marker, label=solver)
        ax.set_title(problem)
        ax.set_xlabel("median wall time [ms]")
        ax.set_ylabel("relative length error")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(target, dpi=120)
    print("wrote", target)


if __name__ == "__main__":
    main()
