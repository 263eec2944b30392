#pragma once
// Builders for the MDPs the paper and the tests use. Each returns a
// validated Mdp.
#include <cstdint>

#include "taskgeo/mdp/mdp.h"

namespace taskgeo::mdp {

struct GridWorldOptions {
  int size = 7;       // N: an N x N grid, state index = row * N + column.
  double slip = 0.0;  // with this probability the chosen move is replaced
                      // by a uniformly random one of the 5 actions.
  int features = 2;   // L = 2 (the paper's), 3 or 4: the features below.
};

// The paper's grid world (definitions §1): actions right, left, down, up, stay (in
// that order); moves into a wall leave the agent in place. phi_1 = one-hot
// of the top-right corner (row 0, column N-1), phi_2 = one-hot of the
// bottom-left corner (row N-1, column 0); state-only; no base reward.
// More features (docs/model.md): L >= 3 adds phi_3 = one-hot of the
// bottom-right corner (row N-1, column N-1), a third goal; L = 4 adds
// phi_4 = -1 at the hazard, the centre cell (row N/2, column N/2; N >= 3),
// so that lambda_4 > 0 costs lambda_4 per step spent there. L = 2 is the
// paper's MDP unchanged (name "gridworld-N"; otherwise "gridworld-N-L3", "-L4").
Mdp GridWorld(const GridWorldOptions& options = {});
// The index of a grid-world state.
inline int GridState(int size, int row, int column) { return row * size + column; }

// One state, K arms: features is K x L, the feature vector of each arm.
// Closed forms: theta = alpha log sum_a exp(r_a / alpha), zeta = beta Cov_pi(phi).
Mdp Bandit(const Eigen::MatrixXd& arm_features);

// Two states {0, 1}, actions {stay, switch}, deterministic; switching costs
// switch_cost (base reward -switch_cost); one feature phi = [s == 1]. The
// optimal chain is a two-state Markov chain with geometric autocorrelation
// (1 - q0 - q1)^t, q_s = pi(switch | s).
Mdp TwoStateChain(double switch_cost);

struct RandomMdpOptions {
  int num_states = 10;
  int num_actions = 3;
  int num_features = 2;
  int branching = 3;           // successors per pair (distinct, random weights)
  bool deterministic = false;  // then branching is ignored: one successor
  bool state_only_features = false;
  uint64_t seed = 1;
};

// A random MDP whose transition graph is strongly connected and aperiodic
// (every state has a self-loop action outcome), with features ~ N(0, 1) and
// base reward ~ N(0, 1/4). Reproducible for a seed.
Mdp RandomErgodicMdp(const RandomMdpOptions& options = {});

}  // namespace taskgeo::mdp
