#!/usr/bin/python3
"""Figures 2-4 of the paper from `taskgeo train` / `taskgeo sweep` run directories.

    /usr/bin/python3 scripts/plot_asac.py RUNS_DIR [--out DIR]
    /usr/bin/python3 scripts/plot_asac.py --results docs/results/asac

Every RUNS_DIR/*/ holding run.json and log.csv is one run; runs that differ
only in their seed are one method, drawn as the mean over seeds with a band
of its 95% t-interval (at the steps all of them reached; no band for one
seed). alpha is drawn on a log axis ticked from 0.001 to 0.5. A run without summary.json is still in progress:
the figure's title then says "partial" and how many runs are complete.

With --results, every RESULTS/<task>/ is such a RUNS_DIR (the committed
logs); the PNGs go to RESULTS/<task>_fig*.png, and RESULTS/summary.md gets,
per task and method, the final evaluation return and the area under the
evaluation-return curve (the trapezoid over steps, divided by the steps:
the mean return over training), each as the mean and a 95% t-interval over
seeds.

  fig2_methods.png  eval return and alpha vs steps: MEW, SAC-auto, constant 0.05 and 0.2
  fig3_speed.png    MEW at each speed eta: alpha vs steps (log-log), and eval return
  fig4_recency.png  MEW at each recency N: alpha vs steps on log-log axes, and eval return

A figure whose runs are absent is skipped with a message, never drawn empty.
"""
import argparse
import collections
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load_runs(root):
    runs = []
    for name in sorted(os.listdir(root)):
        d = os.path.join(root, name)
        cfg, log = os.path.join(d, "run.json"), os.path.join(d, "log.csv")
        if not (os.path.isfile(cfg) and os.path.isfile(log)):
            continue
        with open(cfg) as f:
            options = json.load(f)
        data = np.genfromtxt(log, delimiter=",", names=True)
        if data.size < 1:
            continue
        data = np.atleast_1d(data)
        t = options["temperature"]
        runs.append({"dir": d, "mode": t["mode"], "alpha0": t["alpha0"], "eta": t["eta"],
                     "recency": t["recency"], "seed": options["seed"], "log": data,
                     "steps": options["steps"], "complete": os.path.isfile(os.path.join(d, "summary.json")),
                     "build": build_of(d, options)})
    return runs


def build_of(run_dir, options):
    """'commit / BLAS kernel' of the binary that made a run: from its provenance
    where it has one, else from the COMMIT file and summary.json's BLAS text."""
    if "provenance" in options:
        p = options["provenance"]
        return "%s / %s" % (p["commit"][:7], p["blas_kernel"])
    commit = "unknown"
    if os.path.isfile(os.path.join(run_dir, "COMMIT")):
        with open(os.path.join(run_dir, "COMMIT")) as f:
            commit = f.read().strip()[:7]
    kernel = "unknown"
    summary = os.path.join(run_dir, "summary.json")
    if os.path.isfile(summary):
        with open(summary) as f:
            blas = json.load(f).get("blas", "")
        config = blas[blas.find("(") + 1:blas.find(")")].split()
        kernel = next((w for w in config if w not in ("OpenBLAS", "NO_LAPACKE", "DYNAMIC_ARCH", "NO_AFFINITY")
                       and not w.startswith("MAX_THREADS") and not w[0].isdigit()), "unknown")
    return "%s / %s" % (commit, kernel)


def label(run):
    if run["mode"] == "const":
        return "constant %g" % run["alpha0"]
    if run["mode"] == "auto":
        return "SAC-auto"
    if run["mode"] == "mew":
        return "MEW eta=%g N=%d" % (run["eta"], run["recency"])
    return run["mode"]


def group(runs, key):
    groups = collections.OrderedDict()
    for r in runs:
        groups.setdefault(key(r), []).append(r)
    return groups


def mean_interval(runs, column):
    """Mean over seeds of one column at the steps every run logged, and the
    half-width of its 95% t-interval (0 for a single seed)."""
    n = min(len(r["log"]) for r in runs)
    steps = runs[0]["log"]["step"][:n]
    values = np.array([r["log"][column][:n] for r in runs])
    keep = ~np.isnan(values).any(axis=0)
    values = values[:, keep]
    half = np.zeros(values.shape[1])
    if len(runs) > 1:
        half = T95.get(len(runs) - 1, 1.96) * values.std(axis=0, ddof=1) / np.sqrt(len(runs))
    return steps[keep], values.mean(axis=0), half, len(runs)


def band(ax, runs, column, name, log_x=False):
    steps, mean, half, seeds = mean_interval(runs, column)
    if len(steps) == 0:
        return
    line, = ax.plot(steps, mean, label="%s (%d seed%s)" % (name, seeds, "" if seeds == 1 else "s"))
    if seeds > 1:
        ax.fill_between(steps, mean - half, mean + half, color=line.get_color(), alpha=0.2)
    if log_x:
        ax.set_xscale("log")


ALPHA_TICKS = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5]


def alpha_axis(ax):
    """alpha on a log axis ticked from 0.001 to 0.5, so that 0.0015 and 0.2 are both readable."""
    ax.set_yscale("log")
    ax.set_yticks(ALPHA_TICKS)
    ax.set_yticklabels(["%g" % t for t in ALPHA_TICKS])
    ax.minorticks_off()


def most_common(runs, key):
    return collections.Counter(key(r) for r in runs).most_common(1)[0][0]


def status(runs):
    """'' when every run is complete, else the partial-data label."""
    done = sum(r["complete"] for r in runs)
    return "" if done == len(runs) else " [partial: %d of %d runs complete]" % (done, len(runs))


def figure(path, title, groups, names, alpha_loglog):
    title += status([r for runs in groups.values() for r in runs])
    fig, (ax_r, ax_a) = plt.subplots(1, 2, figsize=(11, 4))
    for key, runs in groups.items():
        band(ax_r, runs, "eval_return", names(key))
        band(ax_a, runs, "alpha", names(key), log_x=alpha_loglog)
    ax_r.set_xlabel("environment steps")
    ax_r.set_ylabel("evaluation return (deterministic)")
    ax_a.set_xlabel("environment steps")
    ax_a.set_ylabel("temperature alpha")
    alpha_axis(ax_a)
    for ax in (ax_r, ax_a):
        ax.legend(fontsize=7, title="bands: 95% confidence interval of the mean over seeds", title_fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print("wrote", path)


def plot_runs(runs, out, prefix=""):
    mew = [r for r in runs if r["mode"] == "mew"]
    # Figure 2: one MEW setting (the one with the most seeds) against the baselines.
    fig2 = [r for r in runs if r["mode"] in ("auto", "const")]
    if mew:
        eta, n = most_common(mew, lambda r: (r["eta"], r["recency"]))
        fig2 += [r for r in mew if r["eta"] == eta and r["recency"] == n]
    if fig2:
        figure(os.path.join(out, prefix + "fig2_methods.png"), "Figure 2: MEW vs SAC-auto vs constant temperature",
               group(fig2, label), lambda k: k, alpha_loglog=False)
    else:
        print("plot_asac: no runs for figure 2")

    # Figures 3 and 4: MEW's speed at a fixed recency, MEW's recency at a
    # fixed speed; the fixed value is the one with the most distinct values
    # of the other.
    for path, title, fixed, varied, fmt in (
            ("fig3_speed.png", "Figure 3: MEW speed sweep", "recency", "eta", "eta = %g"),
            ("fig4_recency.png", "Figure 4: MEW recency sweep", "eta", "recency", "N = %d")):
        if not mew:
            print("plot_asac: no MEW runs for", path)
            continue
        spread = collections.defaultdict(set)
        for r in mew:
            spread[r[fixed]].add(r[varied])
        value = max(spread, key=lambda v: len(spread[v]))
        chosen = sorted([r for r in mew if r[fixed] == value], key=lambda r: r[varied])
        groups = group(chosen, lambda r: r[varied])
        if len(groups) < 2:
            print("plot_asac: %s needs MEW runs at two or more values of %s (%s = %g)" % (path, varied, fixed, value))
            continue
        figure(os.path.join(out, prefix + path), "%s (%s = %g)" % (title, fixed, value), groups,
               lambda k: fmt % k, alpha_loglog=True)


# Two-sided 95% Student t quantiles by degrees of freedom.
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228}


def interval(values):
    values = np.asarray(values, dtype=float)
    m = values.mean()
    if len(values) < 2:
        return "%.1f (1 seed)" % m
    half = T95.get(len(values) - 1, 1.96) * values.std(ddof=1) / np.sqrt(len(values))
    return "%.1f [%.1f, %.1f]" % (m, m - half, m + half)


def summary_rows(task, runs):
    rows = []
    for name, members in group(sorted(runs, key=label), label).items():
        final, area, reached = [], [], []
        for r in members:
            if np.isnan(r["log"]["eval_return"]).all():
                continue
            f, a = final_and_area(r)
            final.append(f)
            area.append(a)
            reached.append(int(r["log"]["step"][-1]))
        if not final:
            continue
        done = sum(r["complete"] for r in members)
        builds = ", ".join(sorted({r["build"] for r in members}))
        rows.append("| %s | %s | %d of %d | %s | %s | %s | %s |" % (
            task, name, done, len(members), ", ".join(str(s) for s in reached), interval(final), interval(area),
            builds))
    return rows


def final_and_area(run):
    """The last evaluation return and the area under the evaluation-return curve over steps / steps."""
    log = run["log"]
    ok = ~np.isnan(log["eval_return"])
    steps, ret = log["step"][ok], log["eval_return"][ok]
    return ret[-1], (np.trapz(ret, steps) / steps[-1] if len(steps) > 1 else ret[-1])


# The verdict rule of docs/results/asac/README.md, fixed before the seeds it
# decides on had finished: MEW (the default eta and N) against SAC-auto,
# paired by seed over the seeds both completed; d = MEW - SAC-auto for the
# final return and for the area; a 95% t-interval of the mean d. The plan
# runs 3 seeds on the half-cheetah and one on the Humanoid, where the
# difference is reported as an observation, not a verdict.
PLANNED_SEEDS = {"half-cheetah": 3, "humanoid": 1}


def verdict(runs, planned):
    """(verdict, markdown lines) for MEW against SAC-auto on one task's Figure 2 runs."""
    done = {}
    for r in runs:
        if not r["complete"]:
            continue
        if r["mode"] == "mew" and r["eta"] == 1e-5 and r["recency"] == 5000:
            done.setdefault(r["seed"], {})["mew"] = r
        elif r["mode"] == "auto":
            done.setdefault(r["seed"], {})["auto"] = r
    seeds = sorted(s for s, m in done.items() if len(m) == 2)
    lines = ["| seed | MEW final | SAC-auto final | d final | MEW area | SAC-auto area | d area |",
             "|---|---|---|---|---|---|---|"]
    d = {"final": [], "area": []}
    for s in seeds:
        (mf, ma), (af, aa) = final_and_area(done[s]["mew"]), final_and_area(done[s]["auto"])
        d["final"].append(mf - af)
        d["area"].append(ma - aa)
        lines.append("| %d | %.1f | %.1f | %+.1f | %.1f | %.1f | %+.1f |" % (s, mf, af, mf - af, ma, aa, ma - aa))
    if len(seeds) < planned:
        return "pending (%d of %d seed pairs complete)" % (len(seeds), planned), lines
    if planned == 1:
        sign = lambda v: "ahead" if v > 0 else "behind"  # noqa: E731
        return ("one seed, an observation and not a verdict: MEW %s on the final return, %s on the area" %
                (sign(d["final"][0]), sign(d["area"][0]))), lines
    bounds = {}
    for key, values in d.items():
        v = np.asarray(values)
        half = T95.get(len(v) - 1, 1.96) * v.std(ddof=1) / np.sqrt(len(v))
        bounds[key] = (v.mean() - half, v.mean(), v.mean() + half)
        lines.append("| mean d %s | | | %.1f [%.1f, %.1f] | | | |" % (key, bounds[key][1], bounds[key][0],
                                                                   bounds[key][2]))
    above = [k for k, (lo, _, _) in bounds.items() if lo > 0]
    below = [k for k, (_, _, hi) in bounds.items() if hi < 0]
    if above and all(bounds[k][1] >= 0 for k in bounds):
        return "supported (MEW ahead beyond seed noise on %s)" % " and ".join(above), lines
    if below and all(bounds[k][1] <= 0 for k in bounds):
        return "refuted (SAC-auto ahead beyond seed noise on %s)" % " and ".join(below), lines
    return ("unresolved: no difference beyond seed noise at %d seeds (both 95%% intervals of d contain 0, "
            "or they disagree)" % len(seeds)), lines


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="?", help="directory whose subdirectories are run directories")
    parser.add_argument("--out", default=None, help="where the PNGs go (default: RUNS_DIR)")
    parser.add_argument("--results", default=None, help="a results tree RESULTS/<task>/<run>/ (see above)")
    args = parser.parse_args()
    if args.results:
        lines = ["# ASAC validation runs: summary (generated by scripts/plot_asac.py --results)", "",
                 "Final = the last evaluation return logged; area = the trapezoid of the evaluation return over",
                 "steps divided by the last step. Mean and 95% t-interval over seeds; runs in progress count",
                 "at the step they reached (listed).", "",
                 "Build = the commit / OpenBLAS kernel of the binaries that made the runs: the runs of this",
                 "experiment come from two builds and two kernels, which the 3-seed comparison did not notice.", "",
                 "| task | method | complete | steps reached | final return | area / steps | build |",
                 "|---|---|---|---|---|---|---|"]
        verdicts = []
        # Protocol C's runs are analysed by scripts/asac_protocol_c.py alone,
        # and only when all are done (protocol-c.md: no interim looks).
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        import asac_protocol_c
        protected = asac_protocol_c.load_protocol(args.results)["runs_dir"]
        for task in sorted(os.listdir(args.results)):
            root = os.path.join(args.results, task)
            if not os.path.isdir(root) or task == protected:
                continue
            runs = load_runs(root)
            if not runs:
                continue
            plot_runs(runs, args.results, prefix=task + "_")
            lines += summary_rows(task, runs)
            if task in PLANNED_SEEDS:
                verdicts.append((task, verdict(runs, PLANNED_SEEDS[task])))
        for task, (decision, table) in verdicts:
            lines += ["", "## MEW against SAC-auto on %s: %s" % (task, decision), ""] + table
        path = os.path.join(args.results, "summary.md")
        with open(path + ".tmp", "w") as f:
            f.write("\n".join(lines) + "\n")
        os.replace(path + ".tmp", path)
        print("wrote", path)
        return
    if not args.runs:
        parser.error("give RUNS_DIR or --results DIR")
    runs = load_runs(args.runs)
    if not runs:
        sys.exit("plot_asac: no run directories (run.json + log.csv) under %s" % args.runs)
    out = args.out or args.runs
    os.makedirs(out, exist_ok=True)
    plot_runs(runs, out)


if __name__ == "__main__":
    main()
