#pragma once
// The tabular MDP: the plain data type every layer works on.
//
//   states s = 0..S-1, actions a = 0..A-1 (the same set in every state),
//   kernel P(s'|s,a) stored sparse (CSR over state-action pairs),
//   features phi(s,a) in R^L and a base reward r0(s,a), so that
//   r_lambda(s,a) = r0(s,a) + lambda . phi(s,a)            (definitions §1).
//
// A pair (s,a) has the flat index s*A + a everywhere in taskgeo.
#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <cstdint>
#include <string>
#include <vector>

namespace taskgeo::mdp {

struct Transition {
  int next_state;
  double probability;
};

class Mdp {
 public:
  // kernel[s*A + a] lists the successors of (s,a); features is (S*A) x L;
  // base_reward has S*A entries or is empty (zero). Validates everything and
  // throws taskgeo::Error naming the first problem found: dimensions,
  // negative or non-finite numbers, rows not summing to 1 (|sum - 1| <= 1e-12).
  Mdp(int num_states, int num_actions, std::vector<std::vector<Transition>> kernel, Eigen::MatrixXd features,
      Eigen::VectorXd base_reward = {}, std::string name = "mdp");

  int num_states() const { return num_states_; }
  int num_actions() const { return num_actions_; }
  int num_pairs() const { return num_states_ * num_actions_; }
  int num_features() const { return static_cast<int>(features_.cols()); }
  int Pair(int s, int a) const { return s * num_actions_ + a; }
  const std::string& name() const { return name_; }

  // Successors of pair x = (s,a): a contiguous range of transitions.
  const Transition* begin(int pair) const { return transitions_.data() + row_start_[static_cast<size_t>(pair)]; }
  const Transition* end(int pair) const { return transitions_.data() + row_start_[static_cast<size_t>(pair) + 1]; }

  const Eigen::MatrixXd& features() const { return features_; }        // (S*A) x L
  const Eigen::VectorXd& base_reward() const { return base_reward_; }  // S*A

  // r_lambda = r0 + Phi lambda, one entry per pair; lambda must have L entries.
  Eigen::VectorXd Reward(const Eigen::VectorXd& lambda) const;

  // True when every pair has a single successor (probability 1).
  bool IsDeterministic() const { return deterministic_; }
  // True when phi(s,a) does not depend on a (then the friction reduces to
  // the state chain).
  bool HasStateOnlyFeatures() const { return state_only_features_; }

 private:
  int num_states_, num_actions_;
  std::vector<size_t> row_start_;
  std::vector<Transition> transitions_;
  Eigen::MatrixXd features_;
  Eigen::VectorXd base_reward_;
  std::string name_;
  bool deterministic_ = true;
  bool state_only_features_ = true;
  // The class structure is a property of the kernel alone: found once at
  // construction, reported by CheckUnichain on every solve.
  int period_ = 0;
  std::string unichain_error_;
  friend int CheckUnichain(const Mdp& mdp);
};

// Throws Error naming `what` unless an MDP of S states, A actions, L
// features and `successors` transitions per pair can be built: S * A must
// fit taskgeo's int pair index, and the MDP's memory (about
// S A (56 + 8 L + 32 successors) bytes while it is built) must fit the
// machine. Sizes are 64-bit so that the products cannot overflow.
void RequireTabularSize(int64_t num_states, int64_t num_actions, int64_t num_features, int64_t successors,
                        const std::string& what);

// Bytes the dense solvers hold for an S-state chain: the state chain, its
// reduction and one working copy, 3 S^2 doubles.
double DenseChainBytes(int64_t num_states);

// The MDP's content (sizes, P, phi, r0) as a CRC-32, in hex: what a
// checkpoint records to tell one MDP from another of the same name.
std::string ContentChecksum(const Mdp& mdp);

// Dense state chain P_pi(s, s') = sum_a pi(a|s) P(s'|s,a); policy is S x A.
Eigen::MatrixXd StateChain(const Mdp& mdp, const Eigen::MatrixXd& policy);
// The same chain stored sparse (row-major); its entries equal StateChain's
// bit for bit (the same sums in the same order).
Eigen::SparseMatrix<double, Eigen::RowMajor> SparseStateChain(const Mdp& mdp, const Eigen::MatrixXd& policy);

// (P v)(s,a) = sum_s' P(s'|s,a) v(s'), one entry per pair.
Eigen::VectorXd ExpectNext(const Mdp& mdp, const Eigen::VectorXd& state_values);
Eigen::MatrixXd ExpectNext(const Mdp& mdp, const Eigen::MatrixXd& state_values);  // column-wise

// Throws taskgeo::Error unless the MDP is unichain under a full-support
// policy (every MaxEnt policy has full support): its transition graph, the
// union over actions, must have exactly one closed communicating class.
// Returns that class's period (1 = aperiodic). Cheap: the answer is computed
// when the Mdp is built.
int CheckUnichain(const Mdp& mdp);

}  // namespace taskgeo::mdp
