#include "taskgeo/mdp/markov_chain.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <variant>

#include "state_reduction.h"
#include "taskgeo/core/error.h"

namespace taskgeo::mdp {

struct ChainReduction::Impl {
  std::variant<StateReduction<double>, StateReduction<long double>> engine;
};

ChainReduction::ChainReduction(const Eigen::MatrixXd& P, int preferred, bool extended_precision) {
  const int n = static_cast<int>(P.rows());
  Require(n > 0 && P.cols() == n, "Markov chain: transition matrix must be square and non-empty");
  Require(preferred < n, "Markov chain: reference state " + std::to_string(preferred) + " out of range");
  // One pass in storage order validates P: it runs for every policy
  // evaluation and cost as much as the reduction while it branched on every
  // entry and transposed P.
  Eigen::VectorXd row_sum = Eigen::VectorXd::Zero(n);
  bool valid = true;
  for (int t = 0; t < n; ++t)
    for (int s = 0; s < n; ++s) {
      const double p = P(s, t);
      valid &= std::isfinite(p) && p >= 0.0;
      row_sum[s] += p;
    }
  if (!valid) throw Error("Markov chain: transition matrix has a negative or non-finite entry");
  for (int s = 0; s < n; ++s)
    if (!(std::abs(row_sum[s] - 1.0) <= 1e-10))
      throw Error("Markov chain: row " + std::to_string(s) + " sums to " + std::to_string(row_sum[s]) + ", not 1");
  P_ = P;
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

double ChainReduction::min_relative_pivot() const {
  return std::visit([](const auto& e) { return e.min_relative_pivot(); }, impl_->engine);
}

Eigen::MatrixXd ChainReduction::SolvePoisson(const Eigen::MatrixXd& f, int refinement_steps) const {
  Require(f.rows() == stationary_.size(), "Markov chain: Poisson right-hand side has the wrong number of rows");
  auto solve = [&](const Eigen::MatrixXd& b) -> Eigen::MatrixXd {
    return std::visit(
        [&](const auto& e) -> Eigen::MatrixXd {
          using T = typename std::decay_t<decltype(e)>::Matrix::Scalar;
          return e.SolvePoisson(b.cast<T>()).template cast<double>();
        },
        impl_->engine);
  };
  Eigen::MatrixXd g = solve(f);
  const int n = static_cast<int>(f.rows());
  if (refinement_steps < 0) refinement_steps = min_relative_pivot() < 1e-6 ? 1 : 0;
  for (int step = 0; step < refinement_steps; ++step) {
    Eigen::MatrixXd residual(n, f.cols());
    for (int c = 0; c < f.cols(); ++c) {
      long double mean = 0;
      for (int s = 0; s < n; ++s) {
        long double r = f(s, c);
        for (int t = 0; t < n; ++t)
          if (t != s && P_(s, t) != 0.0)
            r -= static_cast<long double>(P_(s, t)) * (static_cast<long double>(g(s, c)) - g(t, c));
        residual(s, c) = static_cast<double>(r);
        mean += stationary_[s] * r;
      }
      // Only the consistent part (mu^T r = 0) is solvable.
      residual.col(c).array() -= static_cast<double>(mean);
    }
    g += solve(residual);
  }
  return g;
}

}  // namespace taskgeo::mdp
