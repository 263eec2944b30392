#!/usr/bin/env python3
"""Draws a 2-D distance map written by `taskgeo distance-map --out MAP.npy`
(MAP.npy, MAP.axis0.npy, MAP.axis1.npy) as an image with its level sets, the
source marked, and optionally a path CSV (`--path-out`) on top, to a PNG.

    /usr/bin/python3 scripts/plot_distance_map.py MAP.npy OUT.png [--path PATH.csv] [--levels 20]
"""
import argparse
import os
import sys

import numpy as np


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("map", help="MAP.npy from taskgeo distance-map")
    p.add_argument("out", help="the PNG to write")
    p.add_argument("--path", help="a path CSV (t, lambda_1, lambda_2, s) to draw on the map")
    p.add_argument("--levels", type=int, default=20, help="level sets to draw (default 20)")
    a = p.parse_args()
    if not a.map.endswith(".npy"):
        sys.exit(f"map: expected MAP.npy, got '{a.map}'")
    stem = a.map[:-4]
    d = np.load(a.map)
    if d.ndim != 2:
        sys.exit(f"map: only 2-D maps can be drawn, '{a.map}' has {d.ndim} axes")
    x, y = np.load(stem + ".axis0.npy"), np.load(stem + ".axis1.npy")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    finite = np.where(np.isfinite(d), d, np.nan)
    fig, ax = plt.subplots(figsize=(6, 5))
    image = ax.pcolormesh(x, y, finite.T, shading="auto", cmap="viridis")
    fig.colorbar(image, ax=ax, label="Riemannian distance from the source")
    ax.contour(x, y, finite.T, levels=a.levels, colors="white", linewidths=0.6)
    source = np.unravel_index(np.nanargmin(finite), finite.shape)
    ax.plot(x[source[0]], y[source[1]], "r*", markersize=10, label="source")
    if a.path:
        path = np.loadtxt(a.path, delimiter=",", skiprows=1)
        ax.plot(path[:, 1], path[:, 2], "r-", linewidth=1.5, label="backtracked geodesic")
    ax.set_xlabel("lambda_1")
    ax.set_ylabel("lambda_2")
    ax.legend(loc="upper right")
    fig.tight_layout()
    tmp = a.out + ".tmp.png"
    fig.savefig(tmp, dpi=120)
    os.replace(tmp, a.out)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
