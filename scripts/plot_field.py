#!/usr/bin/python3
"""Draws a 2-D metric field's log10 Tr zeta, with a path on it, to a PNG.

Reads the files `taskgeo metric-field --out F.npy` writes (F.npy: zeta of
shape (n_1, n_2, 2, 2); F.axis0.npy, F.axis1.npy: the axes) and, with
--path, a CSV of `taskgeo geodesic --out` (columns t, lambda_1, lambda_2, s;
its last s is the path's length). Nothing is recomputed: Tr zeta is the sum
of the stored diagonal (Tr zeta = Tr g). Points where Tr zeta is not
positive are left blank. The PNG is written under a temporary name and
renamed.

usage: /usr/bin/python3 scripts/plot_field.py F.npy OUT.png [--path PATH.csv] [--title TEXT]
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def fail(message):
    print("plot_field: " + message, file=sys.stderr)
    sys.exit(2)


def read_field(path):
    stem = path[: -len(".npy")] if path.endswith(".npy") else fail(f"field {path}: expected a .npy path")
    try:
        zeta = np.load(path)
        axes = [np.load(f"{stem}.axis{k}.npy") for k in range(2)]
    except (OSError, ValueError) as e:
        fail(f"field {path}: {e}")
    if zeta.ndim != 4 or zeta.shape[2:] != (2, 2) or zeta.shape[:2] != (axes[0].size, axes[1].size):
        fail(f"field {path}: expected zeta of shape (n_1, n_2, 2, 2) matching its axes, got {zeta.shape}")
    return zeta, axes


def read_path(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        points = np.array([[float(r["lambda_1"]), float(r["lambda_2"])] for r in rows])
        length = float(rows[-1]["s"])
    except (OSError, KeyError, ValueError, IndexError) as e:
        fail(f"--path {path}: expected the CSV of taskgeo geodesic --out (t, lambda_1, lambda_2, s): {e!r}")
    return points, length


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("field", help="F.npy written by taskgeo metric-field --out")
    parser.add_argument("out", help="the PNG to write")
    parser.add_argument("--path", help="a path CSV (taskgeo geodesic --out) to draw on the field")
    parser.add_argument("--title", default="", help="the figure's title")
    args = parser.parse_args()
    if not args.out.endswith(".png"):
        fail(f"out {args.out}: expected a .png path")

    zeta, (x, y) = read_field(args.field)
    trace = zeta[..., 0, 0] + zeta[..., 1, 1]
    log_trace = np.where(trace > 0, np.log10(np.where(trace > 0, trace, 1.0)), np.nan)

    fig, ax = plt.subplots(figsize=(5.8, 4.8))
    image = ax.pcolormesh(x, y, log_trace.T, shading="auto", cmap="viridis")
    fig.colorbar(image, ax=ax, label="log10 Tr zeta")
    if args.path:
        points, length = read_path(args.path)
        ax.plot(points[:, 0], points[:, 1], color="white", linewidth=1.6, label=f"geodesic, length {length:.4g}")
        ax.plot(*points[[0, -1]].T, color="white", linestyle="--", linewidth=1.0, label="straight line")
        ax.legend(loc="lower left", fontsize=8)
    ax.set_xlabel("lambda_1")
    ax.set_ylabel("lambda_2")
    ax.set_aspect("equal")
    if args.title:
        ax.set_title(args.title, fontsize=9)
    fig.tight_layout()
    partial = args.out + ".tmp.png"
    try:
        fig.savefig(partial, dpi=120)
        os.replace(partial, args.out)
    except OSError as e:
        if os.path.exists(partial):
            os.remove(partial)
        fail(f"out {args.out}: {e}")
    print("wrote", args.out)


if __name__ == "__main__":
    main()
