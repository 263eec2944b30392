#!/usr/bin/python3
"""Reads what scripts/findings.sh computed, derives the numbers of
docs/findings.md, and compares them with docs/findings.json.

Every number is a name -> value pair. A tolerance rule (TOLERANCES below, the
first pattern that matches) says how far a value may move: `rtol` (relative),
`factor` (multiplicative, for regrets set by where one stage lands on the
first-order line, which moves with the field's rounding) or `atol`. Verdict
strings must match exactly. `--record` writes docs/findings.json from this
run; `--update FILE` rewrites the generated tables of the page (between
<!-- generated:NAME --> and <!-- /generated:NAME -->).

usage: findings.py OUTDIR EXPECTED.json [--update PAGE.md] [--record] [--no-check]
                   [--asac DIR] [--seconds N]
"""
import argparse
import csv
import json
import math
import os
import re
import sys

import numpy as np

PAIRS = {"P1": ("0.0,0.8", "0.8,0.0"), "P2": ("0.2,0.9", "0.9,0.2"), "P3": ("-0.8,-0.2", "-0.2,-0.8")}
KS = (25, 100, 400)
AGENTS = ("lag", "q:0.1", "q:0.5", "vi:1", "vi:3", "vi:10", "vi:30")
SCHEDULES = ("linear", "paper", "smooth", "smoothlog", "smoothtrace", "exact", "optimal")
LABEL = {"linear": "straight", "paper": "geodesic, T=2000", "smooth": "geodesic, T=2000 smoothed g",
         "smoothlog": "geodesic, T=2000 smoothed log g", "smoothtrace": "geodesic, T=2000 smoothed log Tr g",
         "exact": "geodesic, exact", "optimal": "regret-optimal (lag)"}
GEODESICS = ("paper", "smooth", "smoothlog", "smoothtrace", "exact", "optimal")
FAMILIES = {"lag": ("lag",), "q": ("q:0.1", "q:0.5"), "vi": ("vi:1", "vi:3", "vi:10", "vi:30")}

# (pattern, tolerance, why). First match wins.
TOLERANCES = [
    (r"^split/P[12]/K\d+/(paper|smooth\w*|exact|optimal)/",
     {"factor": 3.0}, "crosses lambda_1 = lambda_2 > 0: one stage's landing point sets the number"),
    (r"^split/", {"rtol": 1e-4}, "exact regret of a fixed schedule"),
    (r"^route/", {"atol": 0.03}, "a lattice route's crossing point: 1.5 cells"),
    (r"^ridge/sampled", {"rtol": 1e-6}, "fixed seed"),
    (r"^ridge/", {"rtol": 1e-6}, "exact or truncated sums"),
    (r"^anneal/sampled", {"rtol": 1e-3}, "fixed seed, calibrated speed"),
    (r"^anneal/", {"rtol": 1e-4}, "calibrated to 1e-12, Newton-refined optimum"),
    (r"^identity/", {"atol": 1e-9}, "an identity: zero up to rounding"),
    (r"", {"rtol": 1e-6}, "default"),
]


def tolerance(name):
    for pattern, tol, why in TOLERANCES:
        if re.search(pattern, name):
            return tol, why
    raise AssertionError(name)


def load(path):
    with open(path) as f:
        return json.load(f)


def tag(agent):
    return agent.replace(":", "")


def pair_dir(out, p, K):
    a, b = PAIRS[p]
    return os.path.join(out, "split", f"{a}_{b}_K{K}")


def crossing(points):
    """The first point where the route crosses lambda_1 = lambda_2 (linear interpolation)."""
    pts = np.asarray(points)
    d = pts[:, 0] - pts[:, 1]
    for i in range(len(d) - 1):
        if d[i] == 0:
            return pts[i]
        if d[i] * d[i + 1] < 0:
            t = d[i] / (d[i] - d[i + 1])
            return pts[i] + t * (pts[i + 1] - pts[i])
    return pts[-1] if d[-1] == 0 else None


def fmt(v):
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if v == 0:
        return "0"
    return f"{v:.4g}" if 1e-3 <= abs(v) < 1e4 else f"{v:.3e}"


def split(out, vals, tables, verdicts):
    for p in PAIRS:
        for K in KS:
            d = pair_dir(out, p, K)
            for s in SCHEDULES:
                for a in AGENTS:
                    j = load(os.path.join(d, f"{s}.{tag(a)}.json"))
                    base = f"split/{p}/K{K}/{s}/{a}"
                    vals[base + "/regret"] = j["cumulative_regret"]
                    if a == "lag":
                        vals[base + "/W"] = j["predicted_excess_work"]
                        vals[base + "/ratio"] = j["ratio"]
                        # The notebook's rescaling of the per-stage work: max(regret) / max(W).
                        if max(j["predicted"]) > 0:
                            vals[base + "/rescale"] = max(j["regret"]) / max(j["predicted"])
    # Tables: one per pair and K, rows schedules, columns agents.
    for p in PAIRS:
        a_, b_ = PAIRS[p]
        lines = []
        for K in KS:
            lines.append(f"\n({a_}) -> ({b_}), K = {K}\n")
            lines.append("| schedule | " + " | ".join(AGENTS) + " |")
            lines.append("|---" * (len(AGENTS) + 1) + "|")
            for s in SCHEDULES:
                row = [fmt(vals[f"split/{p}/K{K}/{s}/{a}/regret"]) for a in AGENTS]
                lines.append(f"| {LABEL[s]} | " + " | ".join(row) + " |")
        tables[f"split-{p}"] = "\n".join(lines).lstrip("\n")
    # Verdicts: for each family and geodesic, in how many of the 9 (pair, K) x
    # family-members cases it has lower regret than the straight line.
    lines = ["| family | geodesic | beats the straight line in | median regret / straight |", "|---|---|---|---|"]
    for fam, members in FAMILIES.items():
        for g in GEODESICS:
            wins, total, ratios = 0, 0, []
            for p in PAIRS:
                for K in KS:
                    for a in members:
                        r = vals[f"split/{p}/K{K}/{g}/{a}/regret"] / vals[f"split/{p}/K{K}/linear/{a}/regret"]
                        ratios.append(r)
                        wins += r < 1
                        total += 1
            verdicts[f"split/{fam}/{g}/wins"] = f"{wins}/{total}"
            lines.append(f"| {fam} | {LABEL[g]} | {wins} of {total} | {fmt(float(np.median(ratios)))} |")
    tables["split-verdicts"] = "\n".join(lines)
    # Per pair: which agents the paper's geodesics beat the straight line for.
    lines = ["| pair | K | " + " | ".join(AGENTS) + " |", "|---" * (len(AGENTS) + 2) + "|"]
    for p in PAIRS:
        for K in KS:
            cells = []
            for a in AGENTS:
                lin = vals[f"split/{p}/K{K}/linear/{a}/regret"]
                marks = "".join(
                    c if vals[f"split/{p}/K{K}/{g}/{a}/regret"] < lin else "."
                    for g, c in (("paper", "P"), ("smooth", "S"), ("smoothlog", "L"), ("smoothtrace", "T"),
                                 ("exact", "E"), ("optimal", "O")))
                cells.append(marks)
            lines.append(f"| {p} | {K} | " + " | ".join(cells) + " |")
    tables["split-signs"] = "\n".join(lines)


def linear_response(vals, tables):
    lines = ["| pair | schedule | K | regret (lag) | K x regret | W (exact metric) | regret / W | max(regret_k) / max(W_k) |",
             "|---|---|---|---|---|---|---|---|"]
    for p in PAIRS:
        for s in ("linear", "exact"):
            for K in KS:
                b = f"split/{p}/K{K}/{s}/lag"
                lines.append(f"| {p} | {LABEL[s]} | {K} | {fmt(vals[b + '/regret'])} | {fmt(K * vals[b + '/regret'])} | "
                             f"{fmt(vals[b + '/W'])} | {fmt(vals[b + '/ratio'])} | {fmt(vals.get(b + '/rescale'))} |")
    tables["linear-response"] = "\n".join(lines)


def routes(out, vals, tables):
    lines = ["| route (K = 100, (0, 0.8) -> (0.8, 0)) | crosses lambda_1 = lambda_2 at | lowest lambda_1 + lambda_2 | highest |",
             "|---|---|---|---|"]
    d = pair_dir(out, "P1", 100)
    items = [(LABEL[s], os.path.join(d, f"{s}.make.json"), s) for s in GEODESICS]
    items.append(("geodesic, T=2000, 8-neighbour", os.path.join(out, "route", "paper8.json"), "paper8"))
    items.append(("geodesic, T=2000 smoothed g, 81 x 81 field", os.path.join(out, "route", "smooth81.json"), "smooth81"))
    for label, path, key in items:
        pts = np.asarray(load(path)["points"])
        c = crossing(pts)
        sums = pts.sum(axis=1)
        vals[f"route/{key}/cross"] = float(c[0]) if c is not None else float("nan")
        vals[f"route/{key}/lowest_sum"] = float(sums.min())
        vals[f"route/{key}/highest_sum"] = float(sums.max())
        lines.append(f"| {label} | ({c[0]:.3f}, {c[1]:.3f}) | {sums.min():.3f} | {sums.max():.3f} |")
    tables["routes"] = "\n".join(lines)


def ridge(out, vals, tables):
    lines = ["| lambda_1 - 0.3 (lambda_2 = 0.3) | zeta_11 exact | accuracy |", "|---|---|---|"]
    for dl in ("0", "1e-12", "1e-9", "1e-6", "1e-3", "0.05"):
        j = load(os.path.join(out, "ridge", f"width_{dl}.json"))
        vals[f"ridge/width/{dl}"] = j["zeta"][0][0]
        lines.append(f"| {dl} | {fmt(j['zeta'][0][0])} | {fmt(j['accuracy'])} |")
    tables["ridge-width"] = "\n".join(lines)
    alphas = (0.1, 0.125, 0.15, 0.175, 0.2, 0.25, 0.3, 0.4, 0.5)
    ex, tr, sat = [], [], []
    for a in alphas:
        e = load(os.path.join(out, "ridge", f"exact_{a}.json"))
        t = load(os.path.join(out, "ridge", f"trunc_{a}.json"))
        ex.append(e["zeta"][0][0])
        tr.append(t["zeta"][0][0])
        # Saturation: a perfectly persistent fluctuation over T + 1 lags gives beta (T + 1) C_11(0).
        sat.append(t["zeta"][0][0] / (t["beta"] * 2001 * t["covariance"][0][0]))
        vals[f"ridge/exact/{a}"] = ex[-1]
        vals[f"ridge/trunc/{a}"] = tr[-1]
        vals[f"ridge/saturation/{a}"] = sat[-1]
    inv = 1 / np.array(alphas)
    A = np.column_stack([inv, np.log(alphas), np.ones(len(alphas))])
    coef, *_ = np.linalg.lstsq(A, np.log(ex), rcond=None)
    resid = np.abs(A @ coef - np.log(ex)).max()
    vals["ridge/fit/a"], vals["ridge/fit/b"], vals["ridge/fit/max_residual"] = coef[0], coef[1], resid
    vals["ridge/slope/low"] = (math.log(ex[0]) - math.log(ex[1])) / (inv[0] - inv[1])
    vals["ridge/slope/high"] = (math.log(ex[-2]) - math.log(ex[-1])) / (inv[-2] - inv[-1])
    vals["ridge/trunc_growth"] = tr[0] / tr[-1]
    lines = ["| alpha | " + " | ".join(f"{a:g}" for a in alphas) + " |", "|---" * (len(alphas) + 1) + "|",
             "| zeta_11 exact | " + " | ".join(fmt(v) for v in ex) + " |",
             "| zeta_11, T = 2000 | " + " | ".join(fmt(v) for v in tr) + " |",
             "| T = 2000 / (beta (T+1) C_11(0)) | " + " | ".join(f"{v:.3f}" for v in sat) + " |"]
    tables["ridge-alpha"] = "\n".join(lines)
    neg = load(os.path.join(out, "ridge", "negative.json"))
    vals["ridge/negative/zeta11"] = neg["zeta"][0][0]
    for w in ("full", "sokal"):
        j = load(os.path.join(out, "ridge", f"sampled_{w}.json"))
        vals[f"ridge/sampled/{w}/zeta11"] = j["zeta"][0][0]
        vals[f"ridge/sampled/{w}/accuracy"] = j["accuracy"]


def identity(vals):
    """The full-lag sum of a centred series, numerically: any data will do."""
    rng = np.random.default_rng(0)
    n = 5000
    x = np.empty(n)
    x[0] = 0
    for t in range(1, n):  # AR(1), rho = 0.9: integrated autocorrelation time 19
        x[t] = 0.9 * x[t - 1] + rng.standard_normal()
    x -= x.mean()
    f = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]  # sum_t x_t x_{t+k}, k = 0..n-1
    c_n = acf / n  # 1/n normalisation
    two_sided = c_n[0] + 2 * c_n[1:].sum()
    vals["identity/two_sided_over_c0"] = two_sided / c_n[0]
    vals["identity/one_sided_minus_half_c0"] = (c_n.sum() - c_n[0] / 2) / c_n[0]
    c_nk = acf / (n - np.arange(n))  # the reference code's 1/(n - k)
    # The true one-sided sum over c(0) is 1 / (1 - 0.9) = 10 for this process.
    vals["estimator/full_window_over_c0"] = c_nk.sum() / c_nk[0]


def anneal(out, vals, tables):
    A = os.path.join(out, "anneal")
    for S in KS:
        opt = load(os.path.join(A, f"optimal_{S}.json"))["cumulative_regret"]
        txt = load(os.path.join(A, f"text_{S}.json"))["cumulative_regret"]
        vals[f"anneal/optimal/{S}"] = opt
        vals[f"anneal/text/{S}/over_optimal"] = txt / opt
        # 1-D predicted work with the paper's friction (eq. C-temp, no beta
        # prefactor): W = sum_k zeta(beta_{k-1}) (beta_k - beta_{k-1})^2.
        with open(os.path.join(A, f"text_{S}.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
        beta = np.array([float(r["beta"]) for r in rows])
        zeta = np.array([float(r["friction"]) for r in rows[:-1]])
        W = float((zeta * np.diff(beta) ** 2).sum())
        vals[f"anneal/text/{S}/W"] = W
        vals[f"anneal/text/{S}/ratio"] = txt / W
    lines = ["| S = 100, lag agent | cumulative regret | / optimum |", "|---|---|---|"]
    opt = vals["anneal/optimal/100"]
    lines.append(f"| regret-optimal | {fmt(opt)} | 1 |")
    for c in ("text", "algorithm1", "reference-code", "bregman"):
        r = load(os.path.join(A, f"{c}_100.json"))["cumulative_regret"]
        vals[f"anneal/{c}/100/over_optimal"] = r / opt
        lines.append(f"| MEW, {c} | {fmt(r)} | {r / opt:.4f} |")
    for w in ("reference-code", "sokal"):
        r = load(os.path.join(A, f"sampled_{w}_100.json"))["cumulative_regret"]
        vals[f"anneal/sampled/{w}/over_optimal"] = r / opt
        lines.append(f"| MEW, text, friction sampled (N = 5000, {w} window) | {fmt(r)} | {r / opt:.3g} |")
    tables["conventions"] = "\n".join(lines)
    lines = ["| S | regret (lag, text rule) | W = sum zeta (d beta)^2 | regret / W |", "|---|---|---|---|"]
    for S in KS:
        lines.append(f"| {S} | {fmt(vals[f'anneal/text/{S}/over_optimal'] * vals[f'anneal/optimal/{S}'])} | "
                     f"{fmt(vals[f'anneal/text/{S}/W'])} | {fmt(vals[f'anneal/text/{S}/ratio'])} |")
    tables["ratio-1d"] = "\n".join(lines)


def asac(directory, verdicts, tables):
    """Claim (c) from the committed deep-RL logs: the verdict of the pre-registered
    experiment (docs/results/asac/protocol-c.md; a count of complete runs until
    all are done), and the earlier 3-seed experiment as history."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import asac_protocol_c  # the protocol's analysis
    import plot_asac  # the reader of the 3-seed experiment's run directories and its rule
    decision, analysis = asac_protocol_c.analyse(directory)
    verdicts["asac"] = decision
    lines = [f"**Protocol C (half-cheetah, {'complete' if analysis else 'in progress'})**: {decision}", ""]
    if analysis:
        lines += asac_protocol_c.markdown(analysis).split("\n")[4:] + [""]
    lines += ["**History: the 3-seed experiment (underpowered; docs/results/asac/README.md)**", ""]
    for task, planned in sorted(plot_asac.PLANNED_SEEDS.items()):
        root = os.path.join(directory, task)
        runs = plot_asac.load_runs(root) if os.path.isdir(root) else []
        old, table = plot_asac.verdict(runs, planned)
        verdicts[f"asac/3-seed/{task}"] = old
        lines += [f"*{task}*: {old}", ""] + table + [""]
    tables["asac"] = "\n".join(lines).rstrip("\n")


def update_page(page, tables):
    with open(page) as f:
        text = f.read()
    for name, body in tables.items():
        pat = re.compile(rf"(<!-- generated:{re.escape(name)} -->\n)(?:.*?\n)?(<!-- /generated:{re.escape(name)} -->)",
                         re.S)
        if not pat.search(text):
            print(f"findings.py: {page} has no generated block '{name}'", file=sys.stderr)
            continue
        text = pat.sub(lambda m: m.group(1) + body + "\n" + m.group(2), text)
    tmp = page + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, page)


def compare(vals, verdicts, expected):
    bad = []
    for name, e in expected.get("values", {}).items():
        if name not in vals:
            bad.append(f"{name}: missing")
            continue
        v, want = vals[name], e["value"]
        tol, _ = tolerance(name)
        if "rtol" in tol:
            ok = abs(v - want) <= tol["rtol"] * abs(want)
        elif "factor" in tol:
            ok = v > 0 and want > 0 and max(v / want, want / v) <= tol["factor"]
        else:
            ok = abs(v - want) <= tol["atol"]
        if not ok or math.isnan(v):
            bad.append(f"{name}: {v!r}, expected {want!r} ({tol})")
    for name, want in expected.get("verdicts", {}).items():
        if verdicts.get(name) != want:
            bad.append(f"{name}: '{verdicts.get(name)}', expected '{want}'")
    return bad


def main():
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("expected")
    p.add_argument("--update")
    p.add_argument("--record", action="store_true")
    p.add_argument("--no-check", action="store_true")
    p.add_argument("--asac", default="docs/results/asac")
    p.add_argument("--seconds", type=int, default=0)
    p.add_argument("--tables", help="also write every generated table to this file")
    args = p.parse_args()
    vals, tables, verdicts = {}, {}, {}
    split(args.out, vals, tables, verdicts)
    linear_response(vals, tables)
    routes(args.out, vals, tables)
    ridge(args.out, vals, tables)
    identity(vals)
    anneal(args.out, vals, tables)
    asac(args.asac, verdicts, tables)
    vals = {k: float(v) for k, v in vals.items()}
    with open(os.path.join(args.out, "findings_values.json"), "w") as f:
        json.dump({"values": vals, "verdicts": verdicts}, f, indent=1, sort_keys=True)
    if args.update:
        update_page(args.update, tables)
    if args.tables:
        with open(args.tables, "w") as f:
            for name, body in tables.items():
                f.write(f"<!-- generated:{name} -->\n{body}\n<!-- /generated:{name} -->\n\n")
    if args.record:
        rec = {"note": "expected values of scripts/findings.sh; tolerances: TOLERANCES in scripts/findings.py",
               "values": {k: {"value": v} for k, v in sorted(vals.items())},
               "verdicts": {k: v for k, v in sorted(verdicts.items())
                            if k != "asac" or not v.startswith("pending")}}
        tmp = args.expected + ".tmp"
        with open(tmp, "w") as f:
            json.dump(rec, f, indent=1)
        os.replace(tmp, args.expected)
    print(f"findings: {len(vals)} numbers, {len(verdicts)} verdicts, asac: {verdicts['asac']}, "
          f"{args.seconds} s", file=sys.stderr)
    if not args.no_check and not args.record:
        bad = compare(vals, verdicts, load(args.expected))
        if bad:
            print("findings: numbers moved beyond their tolerance:\n  " + "\n  ".join(bad), file=sys.stderr)
            sys.exit(1)
        print("findings: every number within its tolerance", file=sys.stderr)


if __name__ == "__main__":
    main()
