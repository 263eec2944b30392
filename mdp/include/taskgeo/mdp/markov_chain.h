#pragma once
// Cancellation-free linear algebra on a unichain stochastic matrix P, by
// state reduction (Grassmann, Taksar and Heyman 1985; O'Cinneide 1993 proved
// it entrywise relatively accurate).
//
// Why: in the grid world's metastable region the chain mixes in ~1e10 steps
// and (I - P + 1 mu^T) is so ill-conditioned that a plain double-precision
// inverse is wrong in the 7th digit, and plain garbage at lambda = (0.9, 0.9)
// (SPEC 2). Eliminating states one by one while computing every pivot as a
// sum of non-negative off-diagonal rates (never as 1 - P_kk) avoids the
// subtraction that destroys those digits.
//
// One elimination serves both the stationary distribution and any number of
// Poisson equations (I - P) g = f, mu^T f = 0, normalised to mu^T g = 0
// (g = Z f with Z the fundamental matrix (I - P + 1 mu^T)^{-1}).
#include <Eigen/Dense>
#include <memory>

namespace taskgeo::mdp {

class ChainReduction {
 public:
  // Eliminates every state but a reference state, which must be recurrent;
  // the Poisson residual of its row is ~ eps / mu_ref, so the state of
  // largest stationary mass is best. `preferred` >= 0 is tried first (a
  // previous solve's reference, say) and kept if it is recurrent and holds
  // at least half the largest mass; otherwise, and for -1, a second
  // reduction uses the largest-mass state. Throws taskgeo::Error if P is not
  // square, not stochastic, or not unichain.
  explicit ChainReduction(const Eigen::MatrixXd& P, int preferred = -1, bool extended_precision = false);

  int reference() const { return reference_; }
  const Eigen::VectorXd& stationary() const { return stationary_; }

  // Solves (I - P) g = f column by column; each column of f must have
  // mu^T f = 0 (up to rounding). Returns g with mu^T g = 0.
  // Each refinement step recomputes the residual f - (I - P) g in long
  // double in the cancellation-free form sum_{s'} P(s,s') (g(s) - g(s'))
  // and solves for a correction: in metastable chains, where g reaches
  // ~1e10, this is what brings the residual down to rounding of f.
  // refinement_steps < 0: one step when the chain is metastable
  // (min_relative_pivot() < 1e-6), none otherwise.
  Eigen::MatrixXd SolvePoisson(const Eigen::MatrixXd& f, int refinement_steps = -1) const;

  // The smallest elimination pivot relative to its row's original outflow:
  // tiny when the chain is nearly decomposable (metastable).
  double min_relative_pivot() const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
  int reference_ = -1;
  Eigen::MatrixXd P_;  // for the refinement residual
  Eigen::VectorXd stationary_;
};

}  // namespace taskgeo::mdp
