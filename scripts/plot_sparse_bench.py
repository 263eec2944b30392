#!/usr/bin/env python3
"""Plots bench_geometry_sparse_friction's CSV: CPU seconds per exact friction
point against the number of states, one line per chain factorisation, with
the fitted power law of each.

usage: /usr/bin/python3 scripts/plot_sparse_bench.py BENCH.csv OUT.png
"""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def main(argv):
    if len(argv) != 3:
        sys.exit("usage: plot_sparse_bench.py BENCH.csv OUT.png")
    with open(argv[1]) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot_sparse_bench.py: {argv[1]} has no rows")
    fig, ax = plt.subplots(figsize=(6, 4))
    for solver in sorted({r["solver"] for r in rows}):
        s = np.array([float(r["states"]) for r in rows if r["solver"] == solver])
        t = np.array([float(r["cpu_seconds"]) for r in rows if r["solver"] == solver])
        big = s >= 400
        label = solver
        if big.sum() >= 2:
            k = np.polyfit(np.log(s[big]), np.log(t[big]), 1)[0]
            label += f" (time ~ S^{k:.2f} for S >= 400)"
        ax.loglog(s, t, "o-", label=label)
    ax.axhline(1.0, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("states S (grid world of side sqrt(S))")
    ax.set_ylabel("CPU seconds per point (solve + exact friction)")
    ax.set_title("Exact friction, grid world, alpha 0.2, lambda (0.2, 0.6)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    tmp = argv[2] + ".tmp.png"
    fig.savefig(tmp, dpi=120)
    import os
    os.replace(tmp, argv[2])


if __name__ == "__main__":
    main(sys.argv)
