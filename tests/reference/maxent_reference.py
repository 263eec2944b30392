"""Independent high-precision MaxEnt average-reward quantities (docs/definitions.md §1-§4).

Written from the definitions alone, in mpmath, sharing no code with the C++ library: the
test MDPs are rebuilt from their descriptions, the optimum comes from soft policy iteration
on dense matrices, the gain of a policy from its stationary law, the friction from the
fundamental matrix of the state chain (exact) or from the explicit lag sum (truncated), and
the agent models of definitions §4 are run as the definitions state them. make_reference.py
turns these into tests/reference/reference_values.h.
"""

import mpmath as mp


class Mdp:
    """States 0..S-1, actions 0..A-1, successors[s][a] = [(s', p)], features[s][a] = [phi_i],
    base[s][a] = r0(s, a)."""

    def __init__(self, successors, features, base=None):
        self.successors = successors
        self.features = features
        self.S = len(successors)
        self.A = len(successors[0])
        self.L = len(features[0][0])
        self.base = base or [[0] * self.A for _ in range(self.S)]

    def reward(self, lam):
        return [[mp.mpf(self.base[s][a]) + mp.fsum(mp.mpf(l) * f for l, f in zip(lam, self.features[s][a]))
                 for a in range(self.A)] for s in range(self.S)]

    def expect_next(self, h):
        """(P h)(s, a) = sum_s' P(s'|s, a) h(s')."""
        return [[mp.fsum(p * h[t] for t, p in self.successors[s][a]) for a in range(self.A)]
                for s in range(self.S)]


def grid_world(n, slip=0):
    """definitions §1: n x n cells, state row * n + column, actions right, left, down, up, stay;
    a move off the grid stays; with probability slip the move is replaced by a uniformly random
    one of the five. phi_1 = [state is (0, n-1)], phi_2 = [state is (n-1, 0)], of the state only."""
    moves = [(0, 1), (0, -1), (1, 0), (-1, 0), (0, 0)]

    def move(s, a):
        r, c = s // n + moves[a][0], s % n + moves[a][1]
        return s if r < 0 or r >= n or c < 0 or c >= n else r * n + c

    slip = mp.mpf(slip)
    successors, features = [], []
    for s in range(n * n):
        row, frow = [], []
        for a in range(5):
            out = {}
            out[move(s, a)] = out.get(move(s, a), 0) + (1 - slip)
            if slip > 0:
                for b in range(5):
                    out[move(s, b)] = out.get(move(s, b), 0) + slip / 5
            row.append(sorted(out.items()))
            frow.append([1 if s == n - 1 else 0, 1 if s == (n - 1) * n else 0])
        successors.append(row)
        features.append(frow)
    return Mdp(successors, features)


def two_state_chain(switch_cost):
    """Two states, actions stay and switch (deterministic); switching costs switch_cost;
    one feature, [s == 1]."""
    successors = [[[(0, 1)], [(1, 1)]], [[(1, 1)], [(0, 1)]]]
    features = [[[0], [0]], [[1], [1]]]
    cost = mp.mpf(switch_cost)
    return Mdp(successors, features, base=[[0, -cost], [0, -cost]])


def state_chain(mdp, pi):
    """P_pi(s, s') = sum_a pi(a|s) P(s'|s, a), dense."""
    P = mp.zeros(mdp.S, mdp.S)
    for s in range(mdp.S):
        for a in range(mdp.A):
            for t, p in mdp.successors[s][a]:
                P[s, t] += pi[s][a] * p
    return P


def stationary(P):
    """mu^T P = mu^T, sum mu = 1 (the last balance equation replaced by the normalisation)."""
    S = P.rows
    M = mp.zeros(S, S)
    for i in range(S):
        for j in range(S):
            M[i, j] = (1 if i == j else 0) - P[j, i]
    for j in range(S):
        M[S - 1, j] = 1
    b = mp.zeros(S, 1)
    b[S - 1] = 1
    x = mp.lu_solve(M, b)
    return [x[i] for i in range(S)]


def softmax_policy(mdp, q, alpha):
    pi = []
    for s in range(mdp.S):
        top = max(q[s])
        w = [mp.exp((x - top) / alpha) for x in q[s]]
        z = mp.fsum(w)
        pi.append([x / z for x in w])
    return pi


def soft_value(mdp, q, alpha):
    """alpha log sum_a exp(q(s, a) / alpha)."""
    out = []
    for s in range(mdp.S):
        top = max(q[s])
        out.append(top + alpha * mp.log(mp.fsum(mp.exp((x - top) / alpha) for x in q[s])))
    return out


def entropy_reward(mdp, r, pi, alpha):
    """r_pi(s) = sum_a pi(a|s) (r(s, a) - alpha log pi(a|s))."""
    return [mp.fsum(pi[s][a] * (r[s][a] - alpha * mp.log(pi[s][a])) for a in range(mdp.A) if pi[s][a] > 0)
            for s in range(mdp.S)]


def policy_gain(mdp, r, pi, alpha):
    """definitions §1: theta^pi = sum_s mu(s) sum_a pi(a|s) (r(s, a) - alpha log pi(a|s))."""
    mu = stationary(state_chain(mdp, pi))
    return mp.fsum(m * x for m, x in zip(mu, entropy_reward(mdp, r, pi, alpha)))


def evaluate(mdp, r, pi, alpha):
    """Gain and bias of pi: h(s) + theta = r_pi(s) + (P_pi h)(s), h(S-1) = 0."""
    S = mdp.S
    P = state_chain(mdp, pi)
    rp = entropy_reward(mdp, r, pi, alpha)
    M = mp.zeros(S, S)
    for i in range(S):
        for j in range(S - 1):
            M[i, j] = (1 if i == j else 0) - P[i, j]
        M[i, S - 1] = 1  # the unknown theta takes h(S-1)'s column
    x = mp.lu_solve(M, mp.matrix(rp))
    h = [x[i] for i in range(S - 1)] + [mp.mpf(0)]
    return x[S - 1], h


class Solution:
    def __init__(self, gain, bias, policy, q, residual):
        self.gain, self.bias, self.policy, self.q, self.residual = gain, bias, policy, q, residual


def solve_maxent(mdp, r, alpha, tolerance=None, max_iterations=200, start=None):
    """Soft policy iteration: evaluate, then pi <- softmax((r + P h) / alpha), until the soft Bellman
    residual max_s |theta + h(s) - alpha log sum_a exp(Q / alpha)| is below tolerance (default
    10^-(dps - 10)). It starts from the uniform policy, or from softmax((r + P h) / alpha) with the
    bias h of a nearby Solution `start` (at low temperature the first improvement of the uniform
    policy can be a chain that leaves states unreachable to within the working precision)."""
    alpha = mp.mpf(alpha)
    tolerance = tolerance or mp.mpf(10) ** (-(mp.mp.dps - 10))
    if start is None:
        pi = [[mp.mpf(1) / mdp.A] * mdp.A for _ in range(mdp.S)]
    else:
        ph = mdp.expect_next(start.bias)
        pi = softmax_policy(mdp, [[r[s][a] + ph[s][a] for a in range(mdp.A)] for s in range(mdp.S)], alpha)
    for _ in range(max_iterations):
        theta, h = evaluate(mdp, r, pi, alpha)
        ph = mdp.expect_next(h)
        q = [[r[s][a] + ph[s][a] for a in range(mdp.A)] for s in range(mdp.S)]
        v = soft_value(mdp, q, alpha)
        residual = max(abs(theta + h[s] - v[s]) for s in range(mdp.S))
        if residual <= tolerance:
            return Solution(theta, h, pi, q, residual)
        pi = softmax_policy(mdp, q, alpha)
    raise RuntimeError("soft policy iteration did not converge: residual %s" % mp.nstr(residual, 5))


def feature_mean(mdp, pi):
    mu = stationary(state_chain(mdp, pi))
    return [mp.fsum(mu[s] * pi[s][a] * mdp.features[s][a][i] for s in range(mdp.S) for a in range(mdp.A))
            for i in range(mdp.L)]


def state_features(mdp):
    """phi(s) for features of the state alone (every test MDP here)."""
    for s in range(mdp.S):
        for a in range(1, mdp.A):
            assert mdp.features[s][a] == mdp.features[s][0], "features depend on the action"
    return [[mp.mpf(x) for x in mdp.features[s][0]] for s in range(mdp.S)]


def friction(mdp, pi, alpha, horizon=None):
    """definitions §2, reduced to the state chain (state-only features): phi~ = phi - E_mu[phi],
    zeta_ij = beta sum_{t=0}^{T} sum_s mu(s) phi~_j(s) (P^t phi~_i)(s). horizon None is T = infinity,
    from Z = (I - P + 1 mu^T)^{-1}; otherwise the explicit sum of T + 1 lags with the exact mu."""
    S, L = mdp.S, mdp.L
    beta = 1 / mp.mpf(alpha)
    P = state_chain(mdp, pi)
    mu = stationary(P)
    phi = state_features(mdp)
    mean = [mp.fsum(mu[s] * phi[s][i] for s in range(S)) for i in range(L)]
    f = [[phi[s][i] - mean[i] for s in range(S)] for i in range(L)]
    if horizon is None:
        M = mp.zeros(S, S)
        for i in range(S):
            for j in range(S):
                M[i, j] = (1 if i == j else 0) - P[i, j] + mu[j]
        g = []
        for i in range(L):
            x = mp.lu_solve(M, mp.matrix(f[i]))
            g.append([x[s] for s in range(S)])
    else:
        rows = [[(t, P[s, t]) for t in range(S) if P[s, t] != 0] for s in range(S)]
        g = []
        for i in range(L):
            w, total = list(f[i]), list(f[i])
            for _ in range(horizon):
                w = [mp.fsum(p * w[t] for t, p in rows[s]) for s in range(S)]
                total = [a + b for a, b in zip(total, w)]
            g.append(total)
    return [[beta * mp.fsum(mu[s] * f[j][s] * g[i][s] for s in range(S)) for j in range(L)] for i in range(L)]


def linear_schedule(start, end, stages):
    """lambda_k = from + (k / K) (to - from), k = 0..K."""
    return [[mp.mpf(a) + mp.mpf(k) / stages * (mp.mpf(b) - mp.mpf(a)) for a, b in zip(start, end)]
            for k in range(stages + 1)]


def agent_regrets(mdp, lambdas, alpha, agent, solutions):
    """definitions §4: regret_k = theta*(lambda_k) - theta^{pi_k}(lambda_k) for agent 'lag', 'vi:M' or
    'q:ETA'; stage 0 starts from the exact solution. solutions[k] = solve_maxent at lambda_k."""
    return stage_regrets(mdp, [mdp.reward(l) for l in lambdas], [mp.mpf(alpha)] * len(lambdas), agent, solutions)


def stage_regrets(mdp, rewards, alphas, agent, solutions):
    """The same for stages (reward r_k, temperature alpha_k): lambda curricula and temperature
    annealing alike. The vi sweep and the policies use the stage's own alpha."""
    kind, _, arg = agent.partition(":")
    h = list(solutions[0].bias)  # vi: the agent's kept bias
    q = [list(row) for row in solutions[0].q]  # q: the agent's Q
    out = [mp.mpf(0)]
    for k in range(1, len(rewards)):
        r, alpha = rewards[k], alphas[k]
        if kind == "lag":
            pi = solutions[k - 1].policy
        elif kind == "vi":
            for _ in range(int(arg)):
                h = soft_value(mdp, [[r[s][a] + x for a, x in enumerate(row)]
                                     for s, row in enumerate(mdp.expect_next(h))], alpha)
            ph = mdp.expect_next(h)
            pi = softmax_policy(mdp, [[r[s][a] + ph[s][a] for a in range(mdp.A)] for s in range(mdp.S)], alpha)
        elif kind == "q":
            eta = mp.mpf(arg)
            q = [[(1 - eta) * q[s][a] + eta * solutions[k].q[s][a] for a in range(mdp.A)] for s in range(mdp.S)]
            pi = softmax_policy(mdp, q, alpha)
        else:
            raise ValueError(agent)
        out.append(solutions[k].gain - policy_gain(mdp, r, pi, alpha))
    return out


def predicted_excess_work(mdp, lambdas, alpha, solutions):
    """docs/curricula.md: W_k = Delta lambda_k^T g(lambda_{k-1}) Delta lambda_k with g the symmetric
    part of the exact friction at the previous stage's optimum."""
    out = [mp.mpf(0)]
    for k in range(1, len(lambdas)):
        z = friction(mdp, solutions[k - 1].policy, alpha)
        d = [b - a for a, b in zip(lambdas[k - 1], lambdas[k])]
        out.append(mp.fsum(d[i] * (z[i][j] + z[j][i]) / 2 * d[j] for i in range(mdp.L) for j in range(mdp.L)))
    return out
