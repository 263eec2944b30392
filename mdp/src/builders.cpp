#include "taskgeo/mdp/builders.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"

namespace taskgeo::mdp {

Mdp GridWorld(const GridWorldOptions& options) {
  const int N = options.size;
  Require(N >= 2, "grid world: size must be >= 2, got " + std::to_string(N));
  Require(std::isfinite(options.slip) && options.slip >= 0 && options.slip <= 1,
          "grid world: slip must lie in [0, 1], got " + FormatNumber(options.slip));
  const int L = options.features;
  Require(L >= 2 && L <= 4, "grid world: features must be 2, 3 or 4, got " + std::to_string(L));
  Require(L < 4 || N >= 3, "grid world: the hazard (features 4) needs size >= 3, got " + std::to_string(N));
  const int A = 5;
  const int64_t states = int64_t{N} * N;
  RequireTabularSize(states, A, L, options.slip > 0 ? 1 + A : 1, "grid world of size " + std::to_string(N));
  const int S = static_cast<int>(states);
  const int dr[A] = {0, 0, 1, -1, 0};  // right, left, down, up, stay
  const int dc[A] = {1, -1, 0, 0, 0};
  auto move = [&](int s, int a) {
    const int r = s / N + dr[a], c = s % N + dc[a];
    return (r < 0 || r >= N || c < 0 || c >= N) ? s : r * N + c;
  };
  std::vector<std::vector<Transition>> kernel(size_t(S) * A);
  for (int s = 0; s < S; ++s)
    for (int a = 0; a < A; ++a) {
      auto& row = kernel[size_t(s) * A + a];
      row.push_back({move(s, a), 1.0 - options.slip});
      if (options.slip > 0)
        for (int b = 0; b < A; ++b) row.push_back({move(s, b), options.slip / A});
    }
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(S * A, L);
  for (int a = 0; a < A; ++a) {
    phi(GridState(N, 0, N - 1) * A + a, 0) = 1.0;
    phi(GridState(N, N - 1, 0) * A + a, 1) = 1.0;
    if (L >= 3) phi(GridState(N, N - 1, N - 1) * A + a, 2) = 1.0;
    if (L >= 4) phi(GridState(N, N / 2, N / 2) * A + a, 3) = -1.0;
  }
  const std::string name = "gridworld-" + std::to_string(N) + (L == 2 ? "" : "-L" + std::to_string(L));
  return Mdp(S, A, std::move(kernel), std::move(phi), {}, name);
}

Mdp Bandit(const Eigen::MatrixXd& arm_features) {
  const int K = static_cast<int>(arm_features.rows());
  Require(K >= 1, "bandit: at least one arm is required");
  std::vector<std::vector<Transition>> kernel(size_t(K), std::vector<Transition>{{0, 1.0}});
  return Mdp(1, K, std::move(kernel), arm_features, {}, "bandit-" + std::to_string(K));
}

Mdp TwoStateChain(double switch_cost) {
  Require(std::isfinite(switch_cost), "two-state chain: switch_cost must be finite");
  std::vector<std::vector<Transition>> kernel = {{{0, 1.0}}, {{1, 1.0}}, {{1, 1.0}}, {{0, 1.0}}};
  Eigen::MatrixXd phi(4, 1);
  phi << 0, 0, 1, 1;
  Eigen::VectorXd r0(4);
  r0 << 0, -switch_cost, 0, -switch_cost;
  return Mdp(2, 2, std::move(kernel), std::move(phi), std::move(r0), "two-state-chain");
}

Mdp RandomErgodicMdp(const RandomMdpOptions& o) {
  Require(o.num_states >= 1 && o.num_actions >= 1 && o.num_features >= 1,
          "random MDP: states, actions and features must be positive");
  Require(o.deterministic || (o.branching >= 1 && o.branching <= o.num_states),
          "random MDP: branching must lie in 1..num_states");
  RequireTabularSize(o.num_states, o.num_actions, o.num_features, o.deterministic ? 1 : o.branching,
                     "random MDP of " + std::to_string(o.num_states) + " states x " + std::to_string(o.num_actions) +
                         " actions x " + std::to_string(o.num_features) + " features");
  const int S = o.num_states, A = o.num_actions;
  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<int> state(0, S - 1);
  std::uniform_real_distribution<double> unit(0.05, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<std::vector<Transition>> kernel(size_t(S) * A);
  for (int s = 0; s < S; ++s)
    for (int a = 0; a < A; ++a) {
      auto& row = kernel[size_t(s) * A + a];
      // Action 0 of state s leads on to s+1 (a ring: strongly connected);
      // action 1 may stay (aperiodic); the rest is random.
      std::vector<int> targets;
      if (a == 0) targets.push_back((s + 1) % S);
      if (a == 1 || A == 1) targets.push_back(s);
      const int want = o.deterministic ? 1 : o.branching;
      while (static_cast<int>(targets.size()) < want) {
        const int t = state(rng);
        if (std::find(targets.begin(), targets.end(), t) == targets.end()) targets.push_back(t);
      }
      if (o.deterministic) targets.resize(1);
      std::vector<double> w(targets.size());
      double total = 0;
      for (double& x : w) total += x = unit(rng);
      for (size_t i = 0; i < targets.size(); ++i) row.push_back({targets[i], w[i] / total});
      // Normalise exactly: the last probability absorbs the rounding.
      double rest = 1.0;
      for (size_t i = 0; i + 1 < row.size(); ++i) rest -= row[i].probability;
      row.back().probability = rest;
    }
  Eigen::MatrixXd phi(S * A, o.num_features);
  Eigen::VectorXd r0(S * A);
  for (int s = 0; s < S; ++s) {
    Eigen::RowVectorXd state_phi(o.num_features);
    for (int l = 0; l < o.num_features; ++l) state_phi[l] = normal(rng);
    for (int a = 0; a < A; ++a) {
      for (int l = 0; l < o.num_features; ++l) phi(s * A + a, l) = o.state_only_features ? state_phi[l] : normal(rng);
      r0[s * A + a] = 0.5 * normal(rng);
    }
  }
  return Mdp(S, A, std::move(kernel), std::move(phi), std::move(r0), "random-" + std::to_string(o.seed));
}

}  // namespace taskgeo::mdp
