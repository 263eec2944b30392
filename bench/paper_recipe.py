#!/usr/bin/python3
"""The paper's recipe for one metric-field point, written the natural NumPy way:
relative value iteration for the MaxEnt average-reward problem, mu by power
iteration, and the friction as the T = 2000 truncated sum of C(t). Prints the
median time per lambda point over a sample of the 101 x 101 grid, the baseline
the C++ metric field is compared with (docs/performance.md).

Usage: /usr/bin/python3 bench/paper_recipe.py [points]
"""
import sys
import time

import numpy as np

N, ALPHA, T = 7, 0.2, 2000
S, A = N * N, 5
MOVES = [(0, 1), (0, -1), (1, 0), (-1, 0), (0, 0)]
NEXT = np.array([[min(max(s // N + dr, 0), N - 1) * N + min(max(s % N + dc, 0), N - 1)
                  for (dr, dc) in MOVES] for s in range(S)])
PHI = np.zeros((S, 2))
PHI[N - 1, 0] = 1.0
PHI[(N - 1) * N, 1] = 1.0


def point(lam):
    r = PHI @ lam
    h = np.zeros(S)
    for _ in range(100000):  # relative value iteration
        q = r[:, None] + h[NEXT]
        m = q.max(axis=1)
        v = m + ALPHA * np.log(np.exp((q - m[:, None]) / ALPHA).sum(axis=1))
        new = v - v[0]
        if np.abs(new - h).max() < 1e-12:
            h = new
            break
        h = new
    q = r[:, None] + h[NEXT]
    pi = np.exp((q - q.max(axis=1, keepdims=True)) / ALPHA)
    pi /= pi.sum(axis=1, keepdims=True)
    P = np.zeros((S, S))
    for a in range(A):
        P[np.arange(S), NEXT[:, a]] += pi[:, a]
    mu = np.full(S, 1.0 / S)
    for _ in range(100000):  # power iteration
        nxt = mu @ P
        if np.abs(nxt - mu).sum() < 1e-14:
            mu = nxt
            break
        mu = nxt
    f = PHI - mu @ PHI
    zeta = np.zeros((2, 2))
    v = f.copy()
    for _ in range(T + 1):  # C(t) = E_mu[f(x_t) f(x_0)^T]
        zeta += v.T @ (mu[:, None] * f)
        v = P @ v
    return zeta / ALPHA


def main():
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 40
    axis = np.linspace(-1, 1, 101)
    rng = np.random.default_rng(0)
    times = []
    for _ in range(count):
        lam = np.array([rng.choice(axis), rng.choice(axis)])
        t0 = time.perf_counter()
        point(lam)
        times.append(time.perf_counter() - t0)
    median = float(np.median(times))
    print(f"paper recipe (NumPy: RVI, power-iteration mu, T = {T}): median {1e3 * median:.2f} ms per point "
          f"over {count} random grid points; 101 x 101 field would take {10201 * median:.0f} s")


if __name__ == "__main__":
    main()
