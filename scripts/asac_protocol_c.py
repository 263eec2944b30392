#!/usr/bin/python3
"""The pre-registered analysis of claim (c): MEW against SAC-auto (and
against a constant temperature 0.2) on the half-cheetah-like task, by the
rule of docs/results/asac/protocol-c.md, whose numbers (seeds, metric,
margin, kernels) this script reads from docs/results/asac/protocol-c.json.

    /usr/bin/python3 scripts/asac_protocol_c.py [--results docs/results/asac]

Until every planned run is complete (or marked diverged), it prints how many
are and nothing else: the protocol allows no interim look at the arms. It
refuses to analyse runs made by different binaries or kernels, naming them.
When the runs are complete it writes RESULTS/protocol-c-results.md (per-seed
differences, mean and 95% interval, TOST, the verdict), the forest plot
RESULTS/half-cheetah-c_forest.png and the curves
RESULTS/half-cheetah-c_curves.png, and returns the verdict to
scripts/findings.py."""
import argparse
import csv
import json
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import asac_stats  # noqa: E402

# The fields of a run's provenance that must agree across every analysed run
# (rl/asac/include/taskgeo/asac/provenance.h, RunProvenance::ComparableFields).
COMPARABLE = ("commit", "blas", "blas_kernel", "blas_threads", "torch_version", "torch_cpu_capability",
              "torch_threads")


class ProtocolError(Exception):
    """The committed runs cannot be analysed by the protocol (one line)."""


def load_protocol(results):
    with open(os.path.join(results, "protocol-c.json")) as f:
        protocol = json.load(f)
    protocol["results"] = results
    return protocol


def protocol_commit(results):
    """The commit that added protocol-c.md (the protocol's binary), or None outside a git checkout."""
    try:
        out = subprocess.run(["git", "log", "--diff-filter=A", "--format=%H", "--", "protocol-c.md"], cwd=results,
                             capture_output=True, text=True, check=True).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        return None
    return out[-1] if out else None


def read_log(run_dir):
    """The evaluation rows of a run's log.csv: [(step, eval_return, alpha)] and every row's (step, alpha)."""
    evals, alphas = [], []
    with open(os.path.join(run_dir, "log.csv")) as f:
        for row in csv.DictReader(f):
            step, alpha = int(float(row["step"])), float(row["alpha"])
            alphas.append((step, alpha))
            if row["eval_return"] != "nan":
                evals.append((step, float(row["eval_return"])))
    return {"evals": evals, "alphas": alphas}


def primary_metric(log, protocol):
    """The mean evaluation return over the last `last_evaluations` evaluations."""
    k = protocol["last_evaluations"]
    values = [v for _, v in log["evals"][-k:]]
    if len(values) < k:
        raise ProtocolError("a run has %d evaluations, fewer than the %d the primary metric averages" % (len(values), k))
    return sum(values) / k


def secondary_metric(log):
    """The area under the evaluation-return curve (trapezoid over steps) divided by the last step."""
    e = log["evals"]
    area = sum(0.5 * (e[i][1] + e[i + 1][1]) * (e[i + 1][0] - e[i][0]) for i in range(len(e) - 1))
    return area / e[-1][0]


def provenance_records(run_dir):
    """Every provenance record a run holds: run.json's, each provenance.jsonl line's and summary.json's."""
    records = []
    with open(os.path.join(run_dir, "run.json")) as f:
        start = json.load(f).get("provenance")
    if start is None:
        raise ProtocolError("%s has no provenance in run.json (made by a binary older than the protocol's)" % run_dir)
    records.append(start)
    path = os.path.join(run_dir, "provenance.jsonl")
    if os.path.isfile(path):
        with open(path) as f:
            records += [json.loads(line) for line in f if line.strip()]
    summary = os.path.join(run_dir, "summary.json")
    if os.path.isfile(summary):
        with open(summary) as f:
            records.append(json.load(f)["provenance"])
    return records


def check_one_setting(runs, protocol):
    """Refuses runs whose build or kernels differ from each other or from the protocol's."""
    seen = {}
    for name, run_dir in runs:
        for record in provenance_records(run_dir):
            key = tuple((field, record[field]) for field in COMPARABLE)
            seen.setdefault(key, []).append(name)
    if len(seen) > 1:
        keys = list(seen)
        differ = [f for i, f in enumerate(COMPARABLE) if len({k[i][1] for k in keys}) > 1]
        parts = ["%s (%s)" % (" / ".join(str(dict(k)[f]) for f in differ), ", ".join(sorted(set(seen[k]))[:3]))
                 for k in keys]
        raise ProtocolError("the runs were not made by one binary and one kernel setting: they differ in %s: %s" %
                            (", ".join(differ), "; ".join(parts)))
    if seen:
        setting = dict(next(iter(seen)))
        binary = protocol_commit(protocol["results"])
        if binary and setting["commit"] != binary:
            raise ProtocolError("the runs were made by commit %s; the protocol's binary is %s (the commit that adds "
                                "protocol-c.md)" % (setting["commit"], binary))
        for field, wanted in protocol["setting"].items():
            if setting[field] != wanted:
                raise ProtocolError("the runs' %s is %r; the protocol fixes %r" % (field, setting[field], wanted))
        return setting
    return None


def planned_runs(protocol, results):
    """{arm: {seed: run directory}} of every run the protocol plans."""
    root = os.path.join(results, protocol["runs_dir"])
    return {arm: {s: os.path.join(root, spec["run"].format(seed=s)) for s in spec["seeds"]}
            for arm, spec in protocol["arms"].items()}


def run_state(run_dir, protocol):
    """'complete', 'diverged' (a DIVERGED note beside the logs) or 'missing'."""
    if os.path.isfile(os.path.join(run_dir, "DIVERGED")):
        return "diverged"
    summary = os.path.join(run_dir, "summary.json")
    if os.path.isfile(summary):
        with open(summary) as f:
            if json.load(f)["steps"] == protocol["steps"]:
                return "complete"
    return "missing"


def compare(name, a, b, metrics, protocol):
    """The paired analysis of arm a against arm b over the seeds both have."""
    seeds = sorted(set(metrics[a]) & set(metrics[b]))
    d = [metrics[a][s][0] - metrics[b][s][0] for s in seeds]
    d_area = [metrics[a][s][1] - metrics[b][s][1] for s in seeds]
    mean, ci, se = asac_stats.paired_interval(d, 1 - protocol["alpha"])
    area_mean, area_ci, _ = asac_stats.paired_interval(d_area, 1 - protocol["alpha"])
    margin = protocol["margin"]
    p_tost = asac_stats.tost(d, margin, protocol["alpha"])
    sd = se * math.sqrt(len(d))
    power = asac_stats.power_difference(len(d), margin, sd, protocol["alpha"])
    names = protocol["arms"]
    if p_tost < protocol["alpha"]:
        decision = "equivalent within the margin of %g" % margin
        if ci[0] > 0 or ci[1] < 0:
            decision += " (the difference itself excludes 0 but is smaller than the margin)"
    elif ci[0] > 0:
        decision = "%s better" % names[a]["label"]
    elif ci[1] < 0:
        decision = "%s better" % names[b]["label"]
    else:
        decision = "inconclusive (power %.2f to detect a difference of the margin %g at the observed sd %.0f)" % (
            power, margin, sd)
    return {"name": name, "a": a, "b": b, "seeds": seeds, "d": d, "d_area": d_area, "mean": mean, "ci": ci,
            "area_mean": area_mean, "area_ci": area_ci, "p_tost": p_tost, "sd": sd, "power": power,
            "decision": decision}


def analyse(results):
    """(verdict of the primary comparison, markdown) or raises ProtocolError; a
    pending experiment is reported as its count of complete runs."""
    protocol = load_protocol(results)
    plan = planned_runs(protocol, results)
    states = {(arm, s): run_state(d, protocol) for arm, runs in plan.items() for s, d in runs.items()}
    total = len(states)
    complete = sum(v == "complete" for v in states.values())
    diverged = [k for k, v in states.items() if v == "diverged"]
    if complete + len(diverged) < total:
        return ("pending (%d of %d planned runs complete, %d diverged; no interim analysis)" %
                (complete, total, len(diverged)), None)
    analysed = [("%s seed %d" % k, plan[k[0]][k[1]]) for k, v in states.items() if v == "complete"]
    setting = check_one_setting(analysed, protocol)
    metrics = {arm: {} for arm in plan}
    logs = {}
    for (arm, s), state in states.items():
        if state == "complete":
            logs[(arm, s)] = read_log(plan[arm][s])
            metrics[arm][s] = (primary_metric(logs[(arm, s)], protocol), secondary_metric(logs[(arm, s)]))
    comparisons = [compare(c["name"], c["a"], c["b"], metrics, protocol) for c in protocol["comparisons"]]
    primary = comparisons[0]
    excluded = len(protocol["arms"][primary["a"]]["seeds"]) - len(primary["seeds"])
    if excluded > protocol["max_excluded_pairs"]:
        primary["decision"] = "inconclusive (protocol deviation: %d pairs excluded for diverged runs)" % excluded
    return primary["decision"], {"protocol": protocol, "setting": setting, "comparisons": comparisons,
                                 "diverged": diverged, "logs": logs, "metrics": metrics}


def markdown(analysis):
    protocol = analysis["protocol"]
    lines = ["# Claim (c): results by the pre-registered protocol", "",
             "Generated by scripts/asac_protocol_c.py from the committed logs of docs/results/asac/%s/ "
             "by the rule of protocol-c.md. Primary metric: %s; secondary: %s. Margin %g (return units)." % (
                 protocol["runs_dir"], protocol["primary_metric"], protocol["secondary_metric"], protocol["margin"]),
             "", "Every analysed run: " + ", ".join("%s %s" % (k, v) for k, v in analysis["setting"].items()
                                                    if k in ("commit", "blas_kernel", "torch_cpu_capability")), ""]
    if analysis["diverged"]:
        lines += ["Diverged runs (their pairs excluded): " +
                  ", ".join("%s seed %d" % k for k in sorted(analysis["diverged"])), ""]
    for c in analysis["comparisons"]:
        la, lb = protocol["arms"][c["a"]]["label"], protocol["arms"][c["b"]]["label"]
        lines += ["## %s: %s" % (c["name"], c["decision"]), "",
                  "| pairs | mean d (%s - %s) | 95%% interval | sd of d | TOST p (margin %g) | power at the margin |"
                  % (la, lb, protocol["margin"]), "|---|---|---|---|---|---|",
                  "| %d | %+.1f | [%.1f, %.1f] | %.1f | %.3g | %.2f |" % (
                      len(c["seeds"]), c["mean"], c["ci"][0], c["ci"][1], c["sd"], c["p_tost"], c["power"]),
                  "", "Secondary (area / steps): mean d %+.1f, 95%% interval [%.1f, %.1f]." % (
                      c["area_mean"], c["area_ci"][0], c["area_ci"][1]), "",
                  "| seed | %s | %s | d | d area |" % (la, lb), "|---|---|---|---|---|"]
        m = analysis["metrics"]
        for s, d, da in zip(c["seeds"], c["d"], c["d_area"]):
            lines.append("| %d | %.1f | %.1f | %+.1f | %+.1f |" % (s, m[c["a"]][s][0], m[c["b"]][s][0], d, da))
        lines.append("")
    return "\n".join(lines)


def plot(analysis, results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from scipy import stats

    protocol = analysis["protocol"]
    comparisons = analysis["comparisons"]
    fig, axes = plt.subplots(1, len(comparisons), figsize=(6 * len(comparisons), 0.22 * 32 + 1.5), squeeze=False)
    for ax, c in zip(axes[0], comparisons):
        y = np.arange(len(c["seeds"]))
        ax.plot(c["d"], y, "o", color="tab:blue", label="per-seed difference")
        ax.axvline(0, color="k", lw=0.8)
        for x in (-protocol["margin"], protocol["margin"]):
            ax.axvline(x, color="tab:red", ls="--", lw=1)
        ax.errorbar([c["mean"]], [-1.5], xerr=[[c["mean"] - c["ci"][0]], [c["ci"][1] - c["mean"]]], fmt="D",
                    color="k", capsize=4, label="mean, 95% interval")
        ax.set_yticks(list(y) + [-1.5])
        ax.set_yticklabels([str(s) for s in c["seeds"]] + ["mean"], fontsize=6)
        ax.set_xlabel("%s - %s: %s" % (protocol["arms"][c["a"]]["label"], protocol["arms"][c["b"]]["label"],
                                       protocol["primary_metric_short"]))
        ax.set_ylabel("seed")
        ax.set_title("%s\n%s" % (c["name"], c["decision"]), fontsize=8)
        ax.plot([], [], color="tab:red", ls="--", label="equivalence margin +-%g" % protocol["margin"])
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    path = os.path.join(results, "half-cheetah-c_forest.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print("wrote", path)

    fig, (ax_r, ax_a) = plt.subplots(1, 2, figsize=(12, 4.5))
    for arm, spec in protocol["arms"].items():
        keys = sorted(k for k in analysis["logs"] if k[0] == arm)
        evals = np.array([[v for _, v in analysis["logs"][k]["evals"]] for k in keys])
        steps = np.array([s for s, _ in analysis["logs"][keys[0]]["evals"]])
        alphas = np.array([[a for _, a in analysis["logs"][k]["alphas"]] for k in keys])
        alpha_steps = np.array([s for s, _ in analysis["logs"][keys[0]]["alphas"]])
        for ax, x, v in ((ax_r, steps, evals), (ax_a, alpha_steps, alphas)):
            mean = v.mean(axis=0)
            half = stats.t.ppf(0.975, len(keys) - 1) * v.std(axis=0, ddof=1) / math.sqrt(len(keys))
            line, = ax.plot(x, mean, label="%s (%d seeds)" % (spec["label"], len(keys)))
            ax.fill_between(x, mean - half, mean + half, color=line.get_color(), alpha=0.25)
    ax_r.set_ylabel("evaluation return (deterministic, 5 episodes)")
    ax_a.set_ylabel("temperature alpha")
    ax_a.set_yscale("log")
    ticks = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5]
    ax_a.set_yticks(ticks)
    ax_a.set_yticklabels(["%g" % t for t in ticks])
    for ax in (ax_r, ax_a):
        ax.set_xlabel("environment steps")
        ax.legend(fontsize=7, title="bands: 95% confidence interval of the mean", title_fontsize=7)
    fig.suptitle("Claim (c), half-cheetah-like task, protocol-c.md")
    fig.tight_layout()
    path = os.path.join(results, "half-cheetah-c_curves.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print("wrote", path)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--results", default="docs/results/asac")
    a = p.parse_args()
    try:
        verdict, analysis = analyse(a.results)
    except ProtocolError as e:
        sys.exit("asac_protocol_c: %s" % e)
    print("claim (c):", verdict)
    if analysis is None:
        return
    path = os.path.join(a.results, "protocol-c-results.md")
    with open(path + ".tmp", "w") as f:
        f.write(markdown(analysis) + "\n")
    os.replace(path + ".tmp", path)
    print("wrote", path)
    plot(analysis, a.results)


if __name__ == "__main__":
    main()
