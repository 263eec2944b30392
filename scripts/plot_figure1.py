#!/usr/bin/python3
"""Plots the paper's Figure 1 from the data files scripts/figure1.sh wrote.

Nothing here recomputes what the files hold: the friction fields, the
schedules and the regrets are read as they are. The only computation is the
figure's own display transform: log Tr zeta, and its Gaussian smoothing
(sigma in lambda units, 0.1 the paper's "smoothed" panel; of log Tr zeta, or
of Tr zeta before the log for the smoothed version), done here in numpy (a
separable kernel truncated at 4 sigma, reflected at the edges like
scipy.ndimage.gaussian_filter's default). The smoothed version's routes were
found by taskgeo on the same filter applied to g, log g or log Tr g
(geometry/field_smoothing.h); this panel only displays the scalar.

usage: /usr/bin/python3 scripts/plot_figure1.py DATADIR OUTDIR --size N [--smooth SIGMA]
"""
import argparse
import csv
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# version: (the directory of its field, its title)
VERSIONS = {
    "paper": ("paper", "paper, unsmoothed: T = 2000 truncated friction, power iteration, 4-neighbour lattice geodesic"),
    "smoothed": ("paper", "paper, smoothed: the T = 2000 field, routes after a Gaussian filter (sigma = {sigma} lambda) "
                 "on g, log g or log Tr g, 4-neighbour lattice"),
    "exact": ("exact", "exact: T = infinity friction, 4-neighbour lattice geodesic"),
}
STYLES = {
    "linear": ("straight line", "tab:red", "-"),
    "linear-metric-speed": ("straight, metric speed", "tab:orange", ":"),
    "geodesic": ("geodesic", "tab:blue", "-"),
    "geodesic-log": ("geodesic, smoothed log g", "tab:purple", "--"),
    "geodesic-trace": ("geodesic, smoothed log Tr g", "tab:cyan", "-."),
    "optimal": ("regret-optimal (lag)", "tab:green", "--"),
}


def gaussian_smooth(field, sigma_cells):
    radius = int(4 * sigma_cells + 0.5)  # scipy.ndimage: truncate = 4
    x = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (x / sigma_cells) ** 2)
    kernel /= kernel.sum()
    out = field
    for axis in (0, 1):
        padded = np.pad(out, [(radius, radius) if a == axis else (0, 0) for a in (0, 1)], mode="symmetric")
        out = np.apply_along_axis(lambda v: np.convolve(v, kernel, mode="valid"), axis, padded)
    return out


def read_run(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    lam = np.array([[float(r["lambda_1"]), float(r["lambda_2"])] for r in rows])
    cum = np.array([float(r["cumulative_regret"]) for r in rows])
    return lam, cum


def grid_inset(ax, n):
    ax.set_xlim(0, n)
    ax.set_ylim(n, 0)
    for i in range(n + 1):
        ax.plot([0, n], [i, i], color="0.6", lw=0.5)
        ax.plot([i, i], [0, n], color="0.6", lw=0.5)
    ax.add_patch(plt.Rectangle((n - 1, 0), 1, 1, color="tab:purple"))
    ax.add_patch(plt.Rectangle((0, n - 1), 1, 1, color="tab:cyan"))
    ax.text(n - 0.5, 0.5, r"$\phi_1$", ha="center", va="center", color="w", fontsize=7)
    ax.text(0.5, n - 0.5, r"$\phi_2$", ha="center", va="center", color="w", fontsize=7)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_aspect("equal")


def plot_version(data, out, version, size, sigma):
    field_dir, heading = VERSIONS[version]
    field = os.path.join(data, field_dir, "field")
    zeta = np.load(field + ".npy")  # (n1, n2, 2, 2)
    a1, a2 = np.load(field + ".axis0.npy"), np.load(field + ".axis1.npy")
    trace = zeta[..., 0, 0] + zeta[..., 1, 1]
    log_tr = np.log(np.maximum(trace, np.finfo(float).tiny))
    sigma_cells = sigma / (a1[1] - a1[0])
    # The smoothed version's main route was found on the Gaussian-smoothed g
    # itself: show log of the smoothed Tr zeta there; elsewhere the filter on
    # log Tr zeta.
    if version == "smoothed":
        smooth = np.log(np.maximum(gaussian_smooth(trace, sigma_cells), np.finfo(float).tiny))
        smooth_title = r"$\log (G_\sigma * \mathrm{Tr}\,\zeta)$, $\sigma = $" + f"{sigma:g}"
    else:
        smooth = gaussian_smooth(log_tr, sigma_cells)
        smooth_title = r"$G_\sigma * \log \mathrm{Tr}\,\zeta$, $\sigma = $" + f"{sigma:g}"
    with open(os.path.join(data, "summary.json")) as f:
        summary = json.load(f)

    fig, axes = plt.subplots(1, 3, figsize=(16, 5), gridspec_kw={"width_ratios": [1.0, 1.1, 1.1]})
    ax = axes[0]
    for kind, (label, color, ls) in STYLES.items():
        path = os.path.join(data, version, kind + ".lag.csv")
        if not os.path.exists(path):
            continue
        lam, cum = read_run(path)
        ax.plot(np.arange(len(cum)), cum, color=color, ls=ls, label=f"{label}: {cum[-1]:.4g}")
    ax.set_xlabel("stage k")
    ax.set_ylabel("cumulative regret (lag agent)")
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"regret, K = {summary['stages']} stages")
    inset = ax.inset_axes([0.05, 0.55, 0.35, 0.4])
    grid_inset(inset, size)

    for ax, img, title in ((axes[1], log_tr, r"$\log \mathrm{Tr}\,\zeta$ (raw)"),
                           (axes[2], smooth, smooth_title)):
        # Axis 0 is lambda_1 (x), axis 1 lambda_2 (y).
        m = ax.pcolormesh(a1, a2, img.T, shading="nearest", cmap="magma", rasterized=True)  # small, fast PDFs
        fig.colorbar(m, ax=ax)
        for kind, (label, color, ls) in STYLES.items():
            path = os.path.join(data, version, kind + ".lag.csv")
            if os.path.exists(path):
                lam, _ = read_run(path)
                ax.plot(lam[:, 0], lam[:, 1], color=color, ls=ls, lw=1.6, label=label)
        ax.set_xlabel(r"$\lambda_1$")
        ax.set_ylabel(r"$\lambda_2$")
        ax.set_aspect("equal")
        ax.set_title(title)
    axes[2].legend(loc="lower left", fontsize=8)
    fig.suptitle(f"{size}x{size} grid world, alpha = {summary['alpha']}: {heading.format(sigma=sigma)}", fontsize=10)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(out, f"figure1_{version}.{ext}"), dpi=150)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("data")
    p.add_argument("out")
    p.add_argument("--size", type=int, default=7)
    p.add_argument("--smooth", type=float, default=0.1)
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    for version in VERSIONS:
        if os.path.isdir(os.path.join(args.data, version)):
            plot_version(args.data, args.out, version, args.size, args.smooth)


if __name__ == "__main__":
    main()
