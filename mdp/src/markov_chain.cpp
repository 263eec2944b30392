#include "taskgeo/mdp/markov_chain.h"

#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <variant>

#include "graph.h"
#include "state_reduction.h"
#include "taskgeo/core/error.h"

namespace taskgeo::mdp {

const SpellingTable<ChainSolver>& Spellings(ChainSolver) {
  static const SpellingTable<ChainSolver> table{"chain solver",
                                                {{ChainSolver::kAuto, "auto"},
                                                 {ChainSolver::kStateReduction, "state-reduction"},
                                                 {ChainSolver::kStateReduction, "gth"},
                                                 {ChainSolver::kSparseLU, "sparse-lu"},
                                                 {ChainSolver::kExtended, "extended-precision"}},
                                                [](ChainSolver s) { return s != ChainSolver::kExtended; }};
  return table;
}

bool ChainOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (dense_state_limit < 1) return fail("dense_state_limit must be >= 1, got " + std::to_string(dense_state_limit));
  if (dense_fallback_limit < 0) return fail("dense_fallback_limit must be >= 0");
  if (solver == ChainSolver::kExtended)
    return fail("the extended-precision chain is made by MaxEnt's extended solve (MaxEntOptions::precision)");
  if (!(sparse_tolerance > 0 && sparse_tolerance < 1)) return fail("sparse_tolerance must lie in (0, 1)");
  if (max_refinement_steps < 1) return fail("max_refinement_steps must be >= 1");
  return true;
}

// The sparse engine: LU of B = (I - P) without the reference row and column.
// With g_ref = 0 the Poisson equation's other rows read B g = f; with
// mu_ref = 1 the stationary equations read B^T mu = P(ref, .)^T.
struct SparseEngine {
  using LU = Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>>;
  std::unique_ptr<LU> lu = std::make_unique<LU>();  // SparseLU can be neither copied nor moved
  std::vector<int> kept;                            // state of each unknown (every state but the reference)
};

struct ChainReduction::Impl {
  std::variant<StateReduction<double>, StateReduction<long double>, SparseEngine,
               std::shared_ptr<const ExtendedPoisson>>
      engine;
};

namespace {

// Validates P in one pass over its non-zeros: finite, non-negative, rows summing to 1.
void ValidateStochastic(const SparseChain& P) {
  const int n = static_cast<int>(P.rows());
  Require(n > 0 && P.cols() == n, "Markov chain: transition matrix must be square and non-empty");
  for (int s = 0; s < n; ++s) {
    double sum = 0;
    for (SparseChain::InnerIterator it(P, s); it; ++it) {
      if (!(std::isfinite(it.value()) && it.value() >= 0.0))
        throw Error("Markov chain: transition matrix has a negative or non-finite entry");
      sum += it.value();
    }
    if (!(std::abs(sum - 1.0) <= 1e-10))
      throw Error("Markov chain: row " + std::to_string(s) + " sums to " + std::to_string(sum) + ", not 1");
  }
}

// A recurrent state of the chain's single closed class (throws unless unichain).
int RecurrentState(const SparseChain& P) {
  const int n = static_cast<int>(P.rows());
  std::vector<std::vector<int>> succ(static_cast<size_t>(n));
  for (int s = 0; s < n; ++s)
    for (SparseChain::InnerIterator it(P, s); it; ++it)
      if (it.value() > 0) succ[static_cast<size_t>(s)].push_back(static_cast<int>(it.col()));
  const ClassStructure classes = CommunicatingClasses(succ);
  Require(classes.num_closed() == 1, "Markov chain is not unichain: it has " + std::to_string(classes.num_closed()) +
                                         " closed communicating classes");
  auto recurrent = [&](int s) {
    return classes.closed[static_cast<size_t>(classes.component[static_cast<size_t>(s)])] != 0;
  };
  int s = n - 1;
  while (!recurrent(s)) --s;
  return s;
}

}  // namespace

ChainReduction::ChainReduction(const Eigen::MatrixXd& P, int preferred, bool extended_precision) {
  const int n = static_cast<int>(P.rows());
  Require(n > 0 && P.cols() == n, "Markov chain: transition matrix must be square and non-empty");
  Require(preferred < n, "Markov chain: reference state " + std::to_string(preferred) + " out of range");
  P_ = P.sparseView(0.0, 0.0);
  ValidateStochastic(P_);
  options_.extended_precision = extended_precision;
  ReduceDense(P, preferred, extended_precision);
}

ChainReduction::ChainReduction(std::shared_ptr<const ExtendedPoisson> engine, Eigen::VectorXd stationary, int reference,
                               double precision_error)
    : impl_(std::make_shared<Impl>(Impl{std::move(engine)})),
      solver_(ChainSolver::kExtended),
      reference_(reference),
      stationary_(std::move(stationary)),
      precision_error_(precision_error) {}

ChainReduction::ChainReduction(const SparseChain& P, const ChainOptions& options) : options_(options) {
  RequireValid(options, "chain options");
  const int n = static_cast<int>(P.rows());
  Require(options.preferred < n,
          "Markov chain: reference state " + std::to_string(options.preferred) + " out of range");
  ValidateStochastic(P);
  P_ = P;
  P_.makeCompressed();
  const bool dense = options.solver == ChainSolver::kStateReduction ||
                     (options.solver == ChainSolver::kAuto && n <= options.dense_state_limit);
  if (dense) {
    ReduceDense(Eigen::MatrixXd(P), options.preferred, options.extended_precision);
    return;
  }
  // Masses relative to a light reference carry its error many times over:
  // refactor with the heaviest state as the reference, then check the law.
  // A preferred reference (a previous solve's, recurrent under a policy of
  // the same support) is tried without the class analysis; the analysis
  // runs when it fails.
  if (options.preferred >= 0) {
    try {
      FactorSparse(options.preferred);
    } catch (const Error&) {
      FactorSparse(RecurrentState(P_));
    }
  } else {
    FactorSparse(RecurrentState(P_));
  }
  int best = 0;
  stationary_.cwiseAbs().maxCoeff(&best);
  if (best != reference_ && std::abs(stationary_[best]) > 2.0) FactorSparse(best);
  const double largest = stationary_.cwiseAbs().maxCoeff(), smallest = stationary_.minCoeff();
  if (!(stationary_.allFinite() && smallest >= -1e-12 * largest)) {
    if (options.solver == ChainSolver::kAuto && n <= options.dense_fallback_limit) {
      ReduceDense(Eigen::MatrixXd(P_), -1, options.extended_precision);
      return;
    }
    throw ChainTooMetastable(
        "Markov chain: the sparse LU's stationary law is not a distribution (smallest relative mass " +
        std::to_string(smallest / largest) + "): the chain is too metastable for it; use state reduction");
  }
  stationary_ = stationary_.cwiseMax(0.0) / stationary_.cwiseMax(0.0).sum();
  if (options.solver == ChainSolver::kAuto && n <= options.dense_fallback_limit && !SparseProbeSettles())
    ReduceDense(Eigen::MatrixXd(P_), reference_, options.extended_precision);
}

// One Poisson solve with a fixed, centred right-hand side: does refinement
// settle for this chain?
bool ChainReduction::SparseProbeSettles() const {
  Eigen::VectorXd f(stationary_.size());
  for (Eigen::Index s = 0; s < f.size(); ++s) f[s] = std::sin(1.0 + static_cast<double>(s));
  f.array() -= stationary_.dot(f);
  try {
    SolvePoisson(f);
    return true;
  } catch (const ChainTooMetastable&) {
    return false;
  }
}

void ChainReduction::ReduceDense(const Eigen::MatrixXd& P, int preferred, bool extended_precision) {
  solver_ = ChainSolver::kStateReduction;
  const int n = static_cast<int>(P.rows());
  auto run = [&](const Eigen::VectorXi& order) {
    reference_ = order[n - 1];
    if (extended_precision) {
      StateReduction<long double> e(P.cast<long double>(), order);
      stationary_ = e.stationary().cast<double>();
      impl_ = std::make_shared<Impl>(Impl{std::move(e)});
    } else {
      StateReduction<double> e(P, order);
      stationary_ = e.stationary();
      impl_ = std::make_shared<Impl>(Impl{std::move(e)});
    }
  };
  // A zero pivot appears exactly when the reference is transient or the
  // chain has several closed classes (the last eliminated state of a closed
  // class without the reference has nowhere to go), so the class structure
  // is analysed only when the first reduction fails.
  Eigen::VectorXi order(n);
  const int ref = preferred >= 0 ? preferred : n - 1;
  for (int k = 0, j = 0; j < n; ++j)
    if (j != ref) order[k++] = j;
  order[n - 1] = ref;
  try {
    run(order);
  } catch (const Error&) {
    run(RecurrentOrder(P, -1));
  }
  int best = 0;
  stationary_.maxCoeff(&best);
  if (best != reference_ && stationary_[reference_] < 0.5 * stationary_[best]) run(RecurrentOrder(P, best));
}

void ChainReduction::FactorSparse(int reference) {
  solver_ = ChainSolver::kSparseLU;
  reference_ = reference;
  const int n = static_cast<int>(P_.rows());
  SparseEngine e;
  std::vector<int> index(static_cast<size_t>(n), -1);
  for (int s = 0; s < n; ++s)
    if (s != reference) {
      index[static_cast<size_t>(s)] = static_cast<int>(e.kept.size());
      e.kept.push_back(s);
    }
  // B = I - P on the kept states. Its diagonal is the outflow 1 - P_ss,
  // computed as the sum of the row's other entries (no cancellation there).
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(static_cast<size_t>(P_.nonZeros()) + e.kept.size());
  Eigen::VectorXd stationary_rhs = Eigen::VectorXd::Zero(n - 1);
  for (int s = 0; s < n; ++s) {
    double outflow = 0;
    for (SparseChain::InnerIterator it(P_, s); it; ++it) {
      const int t = static_cast<int>(it.col());
      if (t == s) continue;
      outflow += it.value();
      if (s == reference) {
        stationary_rhs[index[static_cast<size_t>(t)]] = it.value();
      } else if (t != reference) {
        entries.emplace_back(index[static_cast<size_t>(s)], index[static_cast<size_t>(t)], -it.value());
      }
    }
    if (s != reference) entries.emplace_back(index[static_cast<size_t>(s)], index[static_cast<size_t>(s)], outflow);
  }
  Eigen::SparseMatrix<double> B(n - 1, n - 1);
  B.setFromTriplets(entries.begin(), entries.end());
  e.lu->compute(B);
  if (e.lu->info() != Eigen::Success)
    throw Error("Markov chain: sparse LU failed (" + e.lu->lastErrorMessage() + "): state " +
                std::to_string(reference) + " is not reached from every state, or the chain is not unichain");
  // Stationary law: B^T mu_kept = P(ref, kept)^T with mu_ref = 1.
  const Eigen::VectorXd mu_kept = e.lu->transpose().solve(stationary_rhs);
  Eigen::VectorXd mu(n);
  mu[reference] = 1.0;
  for (int k = 0; k < n - 1; ++k) mu[e.kept[static_cast<size_t>(k)]] = mu_kept[k];
  stationary_ = mu;
  impl_ = std::make_shared<Impl>(Impl{std::move(e)});
}

double ChainReduction::min_relative_pivot() const {
  return std::visit(
      [](const auto& e) -> double {
        using E = std::decay_t<decltype(e)>;
        if constexpr (std::is_same_v<E, SparseEngine> || std::is_same_v<E, std::shared_ptr<const ExtendedPoisson>>)
          return 1.0;
        else
          return e.min_relative_pivot();
      },
      impl_->engine);
}

// f - (I - P) g in long double, as sum_{s'} P(s,s') (g(s) - g(s')), projected
// onto mu^T r = 0 (only the consistent part is solvable).
Eigen::MatrixXd ChainReduction::RefinementResidual(const Eigen::MatrixXd& f, const Eigen::MatrixXd& g) const {
  const int n = static_cast<int>(f.rows());
  Eigen::MatrixXd residual(n, f.cols());
  for (int c = 0; c < f.cols(); ++c) {
    long double mean = 0;
    for (int s = 0; s < n; ++s) {
      long double r = f(s, c);
      for (SparseChain::InnerIterator it(P_, s); it; ++it) {
        const int t = static_cast<int>(it.col());
        if (t != s && it.value() != 0.0)
          r -= static_cast<long double>(it.value()) * (static_cast<long double>(g(s, c)) - g(t, c));
      }
      residual(s, c) = static_cast<double>(r);
      mean += stationary_[s] * r;
    }
    residual.col(c).array() -= static_cast<double>(mean);
  }
  return residual;
}

Eigen::MatrixXd ChainReduction::SolvePoisson(const Eigen::MatrixXd& f, int refinement_steps) const {
  Require(f.rows() == stationary_.size(), "Markov chain: Poisson right-hand side has the wrong number of rows");
  const int n = static_cast<int>(f.rows());
  auto solve = [&](const Eigen::MatrixXd& b) -> Eigen::MatrixXd {
    return std::visit(
        [&](const auto& e) -> Eigen::MatrixXd {
          if constexpr (std::is_same_v<std::decay_t<decltype(e)>, SparseEngine>) {
            Eigen::MatrixXd rhs(n - 1, b.cols());
            for (int k = 0; k < n - 1; ++k) rhs.row(k) = b.row(e.kept[static_cast<size_t>(k)]);
            const Eigen::MatrixXd x = e.lu->solve(rhs);
            Eigen::MatrixXd g(n, b.cols());
            g.row(reference_).setZero();
            for (int k = 0; k < n - 1; ++k) g.row(e.kept[static_cast<size_t>(k)]) = x.row(k);
            const Eigen::RowVectorXd mean = stationary_.transpose() * g;
            return g.rowwise() - mean;
          } else if constexpr (std::is_same_v<std::decay_t<decltype(e)>, std::shared_ptr<const ExtendedPoisson>>) {
            return e->SolvePoisson(b);
          } else {
            using T = typename std::decay_t<decltype(e)>::Matrix::Scalar;
            return e.SolvePoisson(b.cast<T>()).template cast<double>();
          }
        },
        impl_->engine);
  };
  Eigen::MatrixXd g = solve(f);
  if (solver_ == ChainSolver::kExtended) return g;  // solved in a precision that needs no refinement
  if (solver_ == ChainSolver::kSparseLU) {
    const int steps = refinement_steps >= 0 ? refinement_steps : options_.max_refinement_steps;
    double change = INFINITY;
    for (int step = 0; step < steps; ++step) {
      const Eigen::MatrixXd correction = solve(RefinementResidual(f, g));
      g += correction;
      change = correction.cwiseAbs().maxCoeff();
      if (change <= options_.sparse_tolerance * g.cwiseAbs().maxCoeff()) return g;
    }
    if (refinement_steps >= 0) return g;
    std::ostringstream m;
    m << "Markov chain: the sparse LU's Poisson solve did not settle (relative correction "
      << change / g.cwiseAbs().maxCoeff() << " > " << options_.sparse_tolerance << " after " << steps
      << " refinement steps): the chain (" << n << " states) is too metastable for double-precision LU; "
      << "state reduction resolves it but needs " << 16.0 * n * n / 1e9 << " GB";
    throw ChainTooMetastable(m.str());
  }
  if (refinement_steps < 0) refinement_steps = min_relative_pivot() < 1e-6 ? 1 : 0;
  for (int step = 0; step < refinement_steps; ++step) g += solve(RefinementResidual(f, g));
  return g;
}

}  // namespace taskgeo::mdp
