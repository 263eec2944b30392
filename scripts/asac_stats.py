"""Paired comparisons of two training methods over seeds: the t-interval of
the mean difference, the two one-sided tests of equivalence (TOST) within a
margin, and the power of both at a given number of pairs. Used by the
protocol's power table (docs/results/asac/protocol-c.md) and its analysis
(scripts/asac_protocol_c.py)."""
import math
import warnings

import numpy as np
from scipy import stats


def paired_interval(d, level=0.95):
    """Mean of the paired differences d, and its two-sided t-interval."""
    d = np.asarray(d, dtype=float)
    n = d.size
    mean = float(d.mean())
    se = float(d.std(ddof=1)) / math.sqrt(n)
    half = float(stats.t.ppf(0.5 + level / 2, n - 1)) * se
    return mean, (mean - half, mean + half), se


def tost(d, margin, alpha=0.05):
    """Two one-sided t-tests of |mean d| < margin: the larger of the two
    p-values (equivalence is concluded when it is below alpha, the same as
    the (1 - 2 alpha) t-interval lying inside (-margin, margin))."""
    d = np.asarray(d, dtype=float)
    n = d.size
    mean = float(d.mean())
    se = float(d.std(ddof=1)) / math.sqrt(n)
    p_lower = 1.0 - float(stats.t.cdf((mean + margin) / se, n - 1))  # H0: mean <= -margin
    p_upper = float(stats.t.cdf((mean - margin) / se, n - 1))  # H0: mean >= +margin
    return max(p_lower, p_upper)


def power_difference(n, delta, sd, alpha=0.05):
    """Power of the two-sided paired t-test at level alpha with n pairs when
    the true mean difference is delta and the differences' sd is sd
    (noncentral t)."""
    df = n - 1
    nc = delta * math.sqrt(n) / sd
    crit = float(stats.t.ppf(1 - alpha / 2, df))
    with warnings.catch_warnings():
        # SciPy 1.10's Boost noncentral t warns at few degrees of freedom
        # while returning the right value (checked by simulation).
        warnings.simplefilter("ignore", RuntimeWarning)
        power = float(stats.nct.sf(crit, df, nc) + stats.nct.cdf(-crit, df, nc))
    if not math.isfinite(power):
        raise ValueError("noncentral t power is not finite at n %d, noncentrality %g" % (n, nc))
    return power


def detectable_difference(n, sd, power=0.8, alpha=0.05):
    """The smallest true difference the paired t-test detects with the given
    power at n pairs."""
    lo, hi = 0.0, 12.0 * sd / math.sqrt(n)  # a noncentrality of 12: power 1 for every n >= 3
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if power_difference(n, mid, sd, alpha) < power:
            lo = mid
        else:
            hi = mid
    return hi


def power_equivalence(n, margin, sd, delta=0.0, alpha=0.05, draws=200000, seed=12345):
    """Power of TOST at level alpha with n pairs (the probability that the
    (1 - 2 alpha) t-interval lies inside (-margin, margin)) when the true
    difference is delta: by simulation of the sample mean and sd, which are
    independent for normal differences."""
    rng = np.random.default_rng(seed)
    df = n - 1
    mean = rng.normal(delta, sd / math.sqrt(n), draws)
    s = sd * np.sqrt(rng.chisquare(df, draws) / df)
    half = float(stats.t.ppf(1 - alpha, df)) * s / math.sqrt(n)
    return float(np.mean((mean - half > -margin) & (mean + half < margin)))
