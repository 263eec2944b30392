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
  Require(P.allFinite() && P.minCoeff() >= 0.0, "Markov chain: transition matrix has a negative or non-finite entry");
  const double worst_row = (P.rowwise().sum().array() - 1.0).abs().maxCoeff();
  Require(worst_row <= 1e-10, "Markov chain: a row sums to 1 +/- " + std::to_string(worst_row) + ", not 1");
  Require(preferred < n, "Markov chain: reference state " + std::to_string(preferred) + " out of range");
  row_start_.assign(1, 0);
  for (int s = 0; s < n; ++s) {
    for (int t = 0; t < n; ++t)
      if (t != s && P(s, t) != 0.0) {
        column_.push_back(t);
        value_.push_back(P(s, t));
      }
    row_start_.push_back(static_cast<int>(column_.size()));
  }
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
  Eigen::VectorXi order;
  try {
    order = RecurrentOrder(P, preferred);
  } catch (const Error&) {
    if (preferred < 0) throw;
    order = RecurrentOrder(P, -1);  // the preferred state is transient in this chain
  }
  run(order);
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
  for (int step = 0; step < refinement_steps; ++step) {
    Eigen::MatrixXd residual(n, f.cols());
    for (int c = 0; c < f.cols(); ++c) {
      long double mean = 0;
      for (int s = 0; s < n; ++s) {
        long double r = f(s, c);
        for (int k = row_start_[static_cast<size_t>(s)]; k < row_start_[static_cast<size_t>(s) + 1]; ++k)
          r -= static_cast<long double>(value_[static_cast<size_t>(k)]) *
               (static_cast<long double>(g(s, c)) - g(column_[static_cast<size_t>(k)], c));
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
