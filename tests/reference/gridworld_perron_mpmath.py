#!/usr/bin/env python3
"""Exact MaxEnt friction of the paper's N x N grid world in mpmath, by an
independent route: the Perron eigenproblem of its deterministic dynamics.

taskgeo solves the soft Bellman equation by Newton's method and sums the
autocorrelation by state reduction. Here nothing of that is used. With
deterministic moves and state-only rewards r(s) = lambda . phi(s), the
MaxEnt gain is theta = alpha log rho, rho the Perron root of
M = D N, D = diag(exp(r / alpha)), N(s, s') the number of actions taking s to
s' (symmetric: every move has its reverse; stays and wall bumps on the
diagonal). K = D^1/2 N D^1/2 is symmetric with Perron vector v (unit norm);
the optimal chain is P = V^-1 K V / rho (V = diag v), reversible with
stationary law mu = v^2. The one-sided integrated autocorrelation of the
centred features f is, per pair (i, j), beta sum_s mu f_j g_i with
(I - P) g_i = f_i, mu^T g_i = 0; with w = V g this is the symmetric system
(rho I - K) w = rho V f, solved with one state pinned and projected onto
v^T w = 0. Every solve is a banded LDL^T (bandwidth N) in mpmath at the
requested digits: the Perron pair by Noda's iteration from the all-ones
vector (which keeps the transpose symmetry of the ridge).

Usage: gridworld_perron_mpmath.py N lambda_1 lambda_2 alpha [digits]
Prints JSON: gain, zeta (2 x 2, as decimal strings), digits.
"""
import json
import sys

import mpmath as mp


def grid_counts(n):
    """N(s, s') as a dict of dicts: the grid world's actions right, left, down, up, stay."""
    counts = [dict() for _ in range(n * n)]
    for row in range(n):
        for col in range(n):
            s = row * n + col
            for dr, dc in ((0, 1), (0, -1), (1, 0), (-1, 0), (0, 0)):
                r, c = row + dr, col + dc
                t = r * n + c if 0 <= r < n and 0 <= c < n else s
                counts[s][t] = counts[s].get(t, 0) + 1
    return counts


def band_solve(a, b, rhs, keep):
    """Solves the symmetric banded system restricted to the indices in keep
    (increasing) by LDL^T without pivoting; a is a dict of dicts, b the band."""
    index = {s: k for k, s in enumerate(keep)}
    m = len(keep)
    # Dense band storage: band[k][d] = A(keep[k], keep[k + d]), 0 <= d <= b.
    band = [[mp.mpf(0)] * (b + 1) for _ in range(m)]
    for k, s in enumerate(keep):
        for t, v in a[s].items():
            j = index.get(t)
            if j is not None and 0 <= j - k <= b:
                band[k][j - k] = v
    x = [mp.mpf(rhs[s]) for s in keep]
    for k in range(m):
        pivot = band[k][0]
        row = band[k]
        for d in range(1, min(b, m - 1 - k) + 1):
            l = row[d] / pivot
            if l == 0:
                continue
            target = band[k + d]
            for e in range(d, min(b, m - 1 - k) + 1):
                target[e - d] -= l * row[e]
            x[k + d] -= l * x[k]
    for k in range(m - 1, -1, -1):
        row = band[k]
        acc = x[k]
        for d in range(1, min(b, m - 1 - k) + 1):
            acc -= row[d] * x[k + d]
        x[k] = acc / row[0]
    out = [mp.mpf(0)] * len(a)
    for k, s in enumerate(keep):
        out[s] = x[k]
    return out


def friction(n, lam1, lam2, alpha):
    S = n * n
    counts = grid_counts(n)
    tr, bl = n - 1, (n - 1) * n
    r = [mp.mpf(0)] * S
    r[tr] += lam1
    r[bl] += lam2
    d_half = [mp.exp(x / (2 * alpha)) for x in r]
    K = [{t: c * d_half[s] * d_half[t] for t, c in counts[s].items()} for s in range(S)]

    def times(vec):
        return [mp.fsum(v * vec[t] for t, v in K[s].items()) for s in range(S)]

    def dot(u, w):
        return mp.fsum(x * y for x, y in zip(u, w))

    # Noda's iteration: the shift is the Collatz-Wielandt upper bound
    # max_s (K v)_s / v_s >= rho, so sigma I - K stays positive definite (a
    # stable LDL^T) and v positive; it converges quadratically to the Perron pair.
    v = [mp.mpf(1) / mp.sqrt(S)] * S
    everyone = list(range(S))
    sigma = None
    for _ in range(200):
        kv = times(v)
        bound = max(kv[s] / v[s] for s in range(S))
        if sigma is not None and bound >= sigma:
            break
        sigma = bound
        shifted = [{t: (sigma - val if t == s else -val) for t, val in K[s].items()} for s in range(S)]
        y = band_solve(shifted, n, v, everyone)
        norm = mp.sqrt(dot(y, y))
        v = [x / norm for x in y]
        if min(v) <= 0:
            break
    if min(v) <= 0:
        raise SystemExit("Noda's iteration lost the Perron vector's positivity")
    sigma = dot(v, times(v))
    rho = sigma
    mu = [x * x for x in v]
    phi = [[mp.mpf(1 if s == tr else 0), mp.mpf(1 if s == bl else 0)] for s in range(S)]
    mean = [mp.fsum(mu[s] * phi[s][i] for s in range(S)) for i in range(2)]
    f = [[phi[s][i] - mean[i] for i in range(2)] for s in range(S)]
    ref = max(range(S), key=lambda s: v[s])
    keep = [s for s in range(S) if s != ref]
    system = [{t: (rho - val if t == s else -val) for t, val in K[s].items()} for s in range(S)]
    g = []
    for i in range(2):
        w = band_solve(system, n, [rho * v[s] * f[s][i] for s in range(S)], keep)
        shift = dot(v, w)
        w = [w[s] - shift * v[s] for s in range(S)]
        g.append([w[s] / v[s] for s in range(S)])
    beta = 1 / alpha
    zeta = [[beta * mp.fsum(mu[s] * f[s][j] * g[i][s] for s in range(S)) for j in range(2)] for i in range(2)]
    return alpha * mp.log(rho), zeta


def main():
    if len(sys.argv) not in (5, 6):
        raise SystemExit(__doc__)
    n = int(sys.argv[1])
    digits = int(sys.argv[5]) if len(sys.argv) == 6 else 100
    mp.mp.dps = digits
    # The double-precision inputs exactly, as taskgeo receives them.
    lam1, lam2, alpha = (mp.mpf(float(x)) for x in sys.argv[2:5])
    gain, zeta = friction(n, lam1, lam2, alpha)
    print(json.dumps({"size": n, "digits": digits, "gain": mp.nstr(gain, 40),
                      "zeta": [[mp.nstr(z, 40) for z in row] for row in zeta]}))


if __name__ == "__main__":
    main()
