#pragma once
// The MaxEnt average-reward solution of a tabular MDP (definitions §1):
//
//   theta + h(s) = alpha log sum_a exp( (r(s,a) + sum_s' P(s'|s,a) h(s')) / alpha ),
//   pi*(a|s) = exp( (Q(s,a) - theta - h(s)) / alpha ),  Q = r + P h,
//
// with h pinned so that mu^T h = 0 for the returned bias. theta is the gain
// (free-energy rate), the long-run average of r - alpha log pi.
#include <Eigen/Dense>
#include <memory>
#include <string>

#include "taskgeo/mdp/markov_chain.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::mdp {

enum class MaxEntMethod {
  kPolicyIteration,         // soft policy iteration: Newton's method on the
                            // Bellman equation; a handful of iterations,
                            // even where value iteration crawls.
  kRelativeValueIteration,  // the paper's method; linear rate |lambda_2(P*)|.
  kPerron,                  // deterministic dynamics only: e^{theta/alpha} is
                            // the Perron root of M(s,s') = sum_{a->s'} e^{r(s,a)/alpha}.
};
// Spellings: "policy-iteration" (aliases "pi", "newton"), "rvi" (alias "value-iteration"), "perron".
const SpellingTable<MaxEntMethod>& Spellings(MaxEntMethod);

// The arithmetic of the solve.
enum class MaxEntPrecision {
  kAuto,      // double; where it stalls or fails (a policy probability
              // underflowing, a chain too metastable for the sparse LU), or
              // converges on a chain whose mixing time (max |Z fbar| / max |fbar|
              // of the centred features) exceeds 1e6, where a double answer
              // is off in its 12th digit (policy iteration only), the
              // extended-precision solve takes over
  kDouble,    // double only: such points are errors
  kExtended,  // policy iteration in MPFR from the start (maxent_extended.h)
};
// Spellings: "auto", "double", "extended" (alias "mpfr").
const SpellingTable<MaxEntPrecision>& Spellings(MaxEntPrecision);

struct MaxEntOptions {
  double alpha = 0.2;  // temperature, > 0
  MaxEntMethod method = MaxEntMethod::kPolicyIteration;
  // Stop when the Bellman residual
  //   max_s | theta + h(s) - alpha log sum_a exp(Q(s,a)/alpha) |  <=  tolerance.
  double tolerance = 1e-12;
  // 0 picks the method's default: 100 (policy iteration), 1,000,000 (RVI),
  // 200 (Perron).
  int max_iterations = 0;
  // Warm start: a bias h from a nearby solution (empty: none).
  Eigen::VectorXd initial_bias;
  // How each policy's chain is factorised (state reduction for small chains,
  // sparse LU for large ones; extended_precision: state reduction in long
  // double, for checks).
  ChainOptions chain;
  // Policy iteration (kPolicyIteration) only: the extended solve is
  // Newton's method. Its precision comes from a ladder of 40, 80, 160 and
  // 320 decimal digits: the first whose Bellman residual reaches 1e-25, its
  // answer checked against the next precision up (that difference is the
  // chain's precision_error).
  MaxEntPrecision precision = MaxEntPrecision::kAuto;

  bool IsValid(std::string* why) const;
};

struct MaxEntSolution {
  double gain = 0;                    // theta*
  Eigen::VectorXd bias;               // h, S entries, mu^T h = 0
  Eigen::MatrixXd policy;             // pi*(a|s), S x A
  Eigen::VectorXd stationary;         // mu(s) under pi*
  Eigen::VectorXd pair_distribution;  // rho(s,a) = mu(s) pi(a|s), pair index s*A + a
  Eigen::VectorXd feature_mean;       // E_rho[phi] = grad_lambda theta* (envelope identity)
  double residual = 0;                // Bellman residual reached
  // Newton iterations carried out in MPFR (every precision of the ladder,
  // the check included): policy iteration switches to it when double
  // precision stalls, as it does in metastable chains (the optimal policy
  // is conditioned like the mixing time there; definitions §2).
  int extended_iterations = 0;
  // The decimal digits of the precision whose answer was returned (0: double).
  int extended_digits = 0;
  int iterations = 0;
  MaxEntMethod method = MaxEntMethod::kPolicyIteration;
  // chain->solver(): which factorisation served the solve.
  double alpha = 0;
  // The reduced optimal chain P_pi*, reused by the friction tensor.
  std::shared_ptr<const ChainReduction> chain;

  std::string BriefReport() const;
};

// Bytes one solve holds for its chain factorisation: 3 S^2 doubles where
// state reduction may run (forced, or S <= dense_fallback_limit under auto),
// otherwise a sparse LU, bounded through the MDP's bandwidth (a random MDP's
// is ~S, so its bound is dense; a grid world's is its side).
double ChainFactorBytes(const Mdp& mdp, const ChainOptions& chain);

// Solves at reward r_lambda = r0 + Phi lambda. Throws taskgeo::Error on bad
// options, on a non-unichain MDP, or when the tolerance is not met within
// max_iterations (the message says how far it got).
MaxEntSolution SolveMaxEnt(const Mdp& mdp, const Eigen::VectorXd& lambda, const MaxEntOptions& options = {});
// The same for an explicit reward vector (S*A entries).
MaxEntSolution SolveMaxEntForReward(const Mdp& mdp, const Eigen::VectorXd& reward, const MaxEntOptions& options = {});

// Exact evaluation of any policy (S x A, rows summing to 1).
struct PolicyEvaluation {
  double gain = 0;          // sum_{s,a} rho(s,a) [r(s,a) - alpha log pi(a|s)]
  double reward_rate = 0;   // sum rho r
  double entropy_rate = 0;  // -sum rho log pi  (gain = reward_rate + alpha entropy_rate)
  Eigen::VectorXd stationary;
  Eigen::VectorXd bias;  // solves gain + h = r_pi + P_pi h, mu^T h = 0
  std::shared_ptr<const ChainReduction> chain;
};
// chain.preferred: a state likely to carry much stationary mass (a previous
// evaluation's reference), which saves a second chain reduction.
PolicyEvaluation EvaluatePolicy(const Mdp& mdp, const Eigen::VectorXd& reward, const Eigen::MatrixXd& policy,
                                double alpha, const ChainOptions& chain = {});

// pi(a|s) = softmax_a(Q(s,a)/alpha) for Q with one entry per pair.
Eigen::MatrixXd SoftmaxPolicy(const Mdp& mdp, const Eigen::VectorXd& q, double alpha);
// The soft Bellman operator's value: alpha log sum_a exp(Q(s,a)/alpha), per state.
Eigen::VectorXd SoftMaxValue(const Mdp& mdp, const Eigen::VectorXd& q, double alpha);

}  // namespace taskgeo::mdp
