#!/usr/bin/python3
"""The power table of docs/results/asac/protocol-c.md, from the committed
3-seed half-cheetah runs (docs/results/asac/half-cheetah/) and the protocol's
metric and margin (docs/results/asac/protocol-c.json).

    /usr/bin/python3 scripts/asac_power.py [--results docs/results/asac]

The differences' sd is taken as the larger of two estimates: the sd of the 3
paired MEW - SAC-auto differences (2 degrees of freedom), and sqrt(2) times
the sd pooled over the four 3-seed arms (8 degrees of freedom; what unpaired
seeds would give). Both rest on few seeds: the table is a plan, and the
achieved power is reported again from the experiment's own variance."""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import asac_stats  # noqa: E402
import asac_protocol_c  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--results", default="docs/results/asac")
    a = p.parse_args()
    protocol = asac_protocol_c.load_protocol(a.results)
    root = os.path.join(a.results, "half-cheetah")
    arms = {"MEW eta 1e-5": "mew_eta1e-05_N5000_seed%d", "SAC-auto": "auto_seed%d",
            "constant 0.2": "const_0.2_seed%d", "constant 0.05": "const_0.05_seed%d"}
    values = {arm: np.array([asac_protocol_c.primary_metric(asac_protocol_c.read_log(os.path.join(root, pattern % s)),
                                                            protocol)
                             for s in range(3)]) for arm, pattern in arms.items()}
    d = values["MEW eta 1e-5"] - values["SAC-auto"]
    sd_paired = float(d.std(ddof=1))
    sd_pooled = float(np.sqrt(np.mean([v.var(ddof=1) for v in values.values()])))
    sd = max(sd_paired, math.sqrt(2) * sd_pooled)
    margin = protocol["margin"]
    print("Primary metric (%s) of the committed 3-seed runs:\n" % protocol["primary_metric"])
    print("| arm | seeds 0, 1, 2 | sd |")
    print("|---|---|---|")
    for arm, v in values.items():
        print("| %s | %s | %.1f |" % (arm, ", ".join("%.1f" % x for x in v), v.std(ddof=1)))
    print("\nsd of the paired MEW - SAC-auto differences %.1f (2 df); pooled within-arm sd %.1f (8 df), "
          "x sqrt(2) = %.1f; planning sd = %.1f.\n" % (sd_paired, sd_pooled, math.sqrt(2) * sd_pooled, sd))
    print("| pairs | smallest difference detected at 80%% power (two-sided 5%%) | as %% of SAC-auto's mean | "
          "TOST power at a true difference 0 (margin %g) |" % margin)
    print("|---|---|---|---|")
    auto_mean = float(values["SAC-auto"].mean())
    for n in (3, 5, 10, 15, 20, 30, 40, 60):
        mdd = asac_stats.detectable_difference(n, sd)
        print("| %d | %.0f | %.1f %% | %.2f |" % (n, mdd, 100 * mdd / auto_mean,
                                                 asac_stats.power_equivalence(n, margin, sd)))


if __name__ == "__main__":
    main()
