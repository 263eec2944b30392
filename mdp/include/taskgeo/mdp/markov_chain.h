#pragma once
// Cancellation-free linear algebra on a unichain stochastic matrix P, by
// state reduction (Grassmann, Taksar and Heyman 1985; O'Cinneide 1993 proved
// it entrywise relatively accurate).
//
// Why: in the grid world's metastable region the chain mixes in ~1e10 steps
// and (I - P + 1 mu^T) is so ill-conditioned that a plain double-precision
// inverse is wrong in the 7th digit, and plain garbage at lambda = (0.9, 0.9)
// (definitions §2). Eliminating states one by one while computing every pivot as a
// sum of non-negative off-diagonal rates (never as 1 - P_kk) avoids the
// subtraction that destroys those digits.
//
// One elimination serves both the stationary distribution and any number of
// Poisson equations (I - P) g = f, mu^T f = 0, normalised to mu^T g = 0
// (g = Z f with Z the fundamental matrix (I - P + 1 mu^T)^{-1}).
//
// Large chains (10^4 states and more) cannot afford the dense elimination's
// O(S^2) memory and O(S^3) time. For them the same two problems are solved
// with a sparse LU factorisation (Eigen's SparseLU, COLAMD ordering) of the
// pinned system (I - P) restricted to the non-reference states. That
// factorisation computes pivots as differences, so it is accurate only while
// the chain mixes quickly enough; every sparse solve is therefore checked by
// iterative refinement, and a chain too metastable for it is an error, never
// a quiet number.
#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <memory>
#include <string>

#include "taskgeo/core/error.h"
#include "taskgeo/core/spellings.h"

namespace taskgeo::mdp {

// Which factorisation of the chain serves its stationary law and Poisson solves.
enum class ChainSolver {
  kAuto,            // state reduction up to ChainOptions::dense_state_limit states, sparse LU above
  kStateReduction,  // dense, cancellation-free: O(S^2) memory, O(S^3) time at worst
  kSparseLU,        // sparse LU of the pinned system, refinement-checked
  kExtended,        // sparse state reduction in MPFR, made by MaxEnt's extended-precision solve
                    // (MaxEntPrecision); not a choice for ChainOptions
};
// Spellings: "auto", "state-reduction" (alias "gth"), "sparse-lu"; kExtended is
// written "extended-precision" and not read.
const SpellingTable<ChainSolver>& Spellings(ChainSolver);
using taskgeo::ToString;

struct ChainOptions {
  ChainSolver solver = ChainSolver::kAuto;
  // kAuto uses state reduction for chains of at most this many states.
  int dense_state_limit = 400;
  // kAuto, above dense_state_limit: the sparse LU is probed with one Poisson
  // solve; a chain too metastable for it falls back to state reduction when
  // it has at most this many states (and is an error beyond).
  int dense_fallback_limit = 3000;
  // A state tried first as the reference (a previous solve's), -1 for none.
  int preferred = -1;
  // State reduction in long double (slower; for checks).
  bool extended_precision = false;
  // Sparse LU: a Poisson solve is accepted once iterative refinement (the
  // residual in long double, in the cancellation-free difference form) has
  // shrunk the correction to
  //   max |dg|  <=  sparse_tolerance * max |g|
  // within max_refinement_steps steps; otherwise the chain is too metastable
  // for the factorisation and the solve throws.
  double sparse_tolerance = 1e-10;
  int max_refinement_steps = 3;

  bool IsValid(std::string* why) const;
};

// The error a sparse LU solve throws when its refinement does not settle.
struct ChainTooMetastable : Error {
  using Error::Error;
};

// Poisson solves of a chain factorised elsewhere (in extended precision).
class ExtendedPoisson {
 public:
  virtual ~ExtendedPoisson() = default;
  // As ChainReduction::SolvePoisson, each column centred in the engine's own precision first.
  virtual Eigen::MatrixXd SolvePoisson(const Eigen::MatrixXd& f) const = 0;
};

// P_pi(s, s') = sum_a pi(a|s) P(s'|s,a) as a sparse matrix (row-major).
using SparseChain = Eigen::SparseMatrix<double, Eigen::RowMajor>;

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
  // A sparse chain: state reduction (on its dense copy) or sparse LU, as
  // options.solver says. The same validation and reference rule.
  ChainReduction(const SparseChain& P, const ChainOptions& options);
  // A chain factorised in extended precision: its stationary law rounded
  // to double, its reference state, and the relative error its solves
  // carry (precision_error; see below).
  ChainReduction(std::shared_ptr<const ExtendedPoisson> engine, Eigen::VectorXd stationary, int reference,
                 double precision_error);

  // The factorisation that ran: kStateReduction or kSparseLU.
  ChainSolver solver() const { return solver_; }
  int reference() const { return reference_; }
  const Eigen::VectorXd& stationary() const { return stationary_; }

  // Solves (I - P) g = f column by column; each column of f must have
  // mu^T f = 0 (up to rounding). Returns g with mu^T g = 0.
  // Each refinement step recomputes the residual f - (I - P) g in long
  // double in the cancellation-free form sum_{s'} P(s,s') (g(s) - g(s'))
  // and solves for a correction: in metastable chains, where g reaches
  // ~1e10, this is what brings the residual down to rounding of f.
  // refinement_steps < 0: for state reduction, one step when the chain is
  // metastable (min_relative_pivot() < 1e-6), none otherwise; for sparse LU,
  // as many as ChainOptions asks until its tolerance is met.
  Eigen::MatrixXd SolvePoisson(const Eigen::MatrixXd& f, int refinement_steps = -1) const;

  // The relative error of the stationary law (entrywise) and of Poisson
  // solutions (max-norm) that an extended-precision chain measured by
  // comparing two precisions; 0 for the double-precision engines, whose
  // error callers estimate from rounding.
  double precision_error() const { return precision_error_; }

  // The smallest elimination pivot relative to its row's original outflow:
  // tiny when the chain is nearly decomposable (metastable). Sparse LU has
  // no such pivots and reports 1.
  double min_relative_pivot() const;

 private:
  struct Impl;
  void ReduceDense(const Eigen::MatrixXd& P, int preferred, bool extended_precision);
  void FactorSparse(int reference);
  bool SparseProbeSettles() const;
  Eigen::MatrixXd RefinementResidual(const Eigen::MatrixXd& f, const Eigen::MatrixXd& g) const;
  std::shared_ptr<const Impl> impl_;
  ChainSolver solver_ = ChainSolver::kStateReduction;
  ChainOptions options_;
  int reference_ = -1;
  SparseChain P_;  // for the refinement residual
  Eigen::VectorXd stationary_;
  double precision_error_ = 0;
};

}  // namespace taskgeo::mdp
