#include "taskgeo/mdp/markov_chain.h"

#include <cmath>
#include <string>
#include <vector>

#include "taskgeo/core/error.h"
#include "graph.h"

namespace taskgeo::mdp {

ChainReduction::ChainReduction(const Eigen::MatrixXd& P, int reference, bool extended_precision)
    : extended_(extended_precision) {
  const int n = static_cast<int>(P.rows());
  Require(n > 0 && P.cols() == n, "Markov chain: transition matrix must be square and non-empty");
  Require(P.allFinite() && P.minCoeff() >= 0.0, "Markov chain: transition matrix has a negative or non-finite entry");
  const double worst_row = (P.rowwise().sum().array() - 1.0).abs().maxCoeff();
  Require(worst_row <= 1e-10, "Markov chain: a row sums to 1 " + std::string(worst_row > 0 ? "+/- " : "") +
                                  std::to_string(worst_row) + ", not 1");
  Require(reference < n, "Markov chain: reference state " + std::to_string(reference) + " out of range");
  auto run = [&](int ref) {
    reference_ = ref;
    order_.resize(n);
    for (int k = 0, j = 0; j < n; ++j)
      if (j != ref) order_[k++] = j;
    order_[n - 1] = ref;
    if (extended_) Eliminate(P, long_double_); else Eliminate(P, double_);
  };
  // The reference must be recurrent: a policy with exact zeros can leave
  // states transient, and a transient reference would be never revisited.
  std::vector<std::vector<int>> succ(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (P(i, j) > 0) succ[static_cast<size_t>(i)].push_back(j);
  const ClassStructure classes = CommunicatingClasses(succ);
  Require(classes.num_closed() == 1, "Markov chain is not unichain: it has " + std::to_string(classes.num_closed()) +
                                         " closed communicating classes");
  int recurrent = n - 1;
  while (!classes.closed[static_cast<size_t>(classes.component[static_cast<size_t>(recurrent)])]) --recurrent;
  if (reference >= 0) {
    Require(classes.closed[static_cast<size_t>(classes.component[static_cast<size_t>(reference)])],
            "Markov chain: reference state " + std::to_string(reference) + " is transient");
    run(reference);
    return;
  }
  run(recurrent);
  int best = 0;
  stationary_.maxCoeff(&best);
  if (best != recurrent && stationary_[recurrent] < 0.5 * stationary_[best]) run(best);
}

template <class T>
void ChainReduction::Eliminate(const Eigen::MatrixXd& P, Reduced<T>& r) {
  const int n = static_cast<int>(P.rows());
  r.a.resize(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) r.a(i, j) = i == j ? T(0) : T(P(order_[i], order_[j]));
  r.pivot.resize(n);
  min_relative_pivot_ = 1.0;
  std::vector<int> cols, rows;
  cols.reserve(static_cast<size_t>(n));
  rows.reserve(static_cast<size_t>(n));
  for (int k = 0; k + 1 < n; ++k) {
    // The pivot is the total rate out of k to states not yet eliminated: a
    // sum of non-negative numbers, never 1 - P_kk.
    T d = 0;
    cols.clear();
    rows.clear();
    for (int j = k + 1; j < n; ++j)
      if (r.a(k, j) != T(0)) {
        d += r.a(k, j);
        cols.push_back(j);
      }
    for (int i = k + 1; i < n; ++i)
      if (r.a(i, k) != T(0)) rows.push_back(i);
    if (!(d > T(0)))
      throw Error("Markov chain is not unichain: state " + std::to_string(order_[k]) +
                  " cannot reach state " + std::to_string(order_[n - 1]) + " (zero pivot in state reduction)");
    r.pivot[k] = d;
    const double out0 = 1.0 - P(order_[k], order_[k]);
    if (out0 > 0) min_relative_pivot_ = std::min(min_relative_pivot_, double(d) / out0);
    // Row k normalised first: a_kj / d <= 1, so no product can overflow
    // even when d is tiny.
    for (int j : cols) r.a(k, j) /= d;
    for (int i : rows) {
      const T c = r.a(i, k);
      for (int j : cols)
        if (j != i) r.a(i, j) += c * r.a(k, j);
    }
  }
  r.pivot[n - 1] = 0;
  // Stationary distribution: mu_ref = 1, then back-substitution over the
  // columns of the reduced chain (all terms non-negative).
  Eigen::Matrix<T, -1, 1> mu(n);
  mu[n - 1] = 1;
  for (int k = n - 2; k >= 0; --k) {
    T s = 0;
    for (int i = k + 1; i < n; ++i) s += mu[i] * r.a(i, k);
    mu[k] = s / r.pivot[k];
  }
  const T total = mu.sum();
  stationary_.resize(n);
  for (int k = 0; k < n; ++k) stationary_[order_[k]] = double(mu[k] / total);
}

template <class T>
Eigen::MatrixXd ChainReduction::Solve(const Reduced<T>& r, const Eigen::MatrixXd& f) const {
  const int n = static_cast<int>(r.a.rows());
  const int m = static_cast<int>(f.cols());
  Eigen::Matrix<T, -1, -1> b(n, m);
  for (int k = 0; k < n; ++k)
    for (int c = 0; c < m; ++c) b(k, c) = T(f(order_[k], c));
  // Forward: what passing through an eliminated state contributes to the
  // rows still present.
  for (int k = 0; k + 1 < n; ++k)
    for (int i = k + 1; i < n; ++i)
      if (r.a(i, k) != T(0)) {
        const T c = r.a(i, k) / r.pivot[k];
        for (int col = 0; col < m; ++col) b(i, col) += c * b(k, col);
      }
  // Back: g_ref = 0, g_k = b_k / d_k + sum_{j>k} (a_kj / d_k) g_j (row k
  // holds a_kj / d_k).
  Eigen::Matrix<T, -1, -1> g(n, m);
  g.row(n - 1).setZero();
  for (int k = n - 2; k >= 0; --k)
    for (int col = 0; col < m; ++col) {
      T s = b(k, col) / r.pivot[k];
      for (int j = k + 1; j < n; ++j)
        if (r.a(k, j) != T(0)) s += r.a(k, j) * g(j, col);
      g(k, col) = s;
    }
  Eigen::MatrixXd out(n, m);
  for (int col = 0; col < m; ++col) {
    T mean = 0;
    for (int k = 0; k < n; ++k) mean += T(stationary_[order_[k]]) * g(k, col);
    for (int k = 0; k < n; ++k) out(order_[k], col) = double(g(k, col) - mean);
  }
  return out;
}

Eigen::MatrixXd ChainReduction::SolvePoisson(const Eigen::MatrixXd& f) const {
  Require(f.rows() == stationary_.size(), "Markov chain: Poisson right-hand side has the wrong number of rows");
  return extended_ ? Solve(long_double_, f) : Solve(double_, f);
}

}  // namespace taskgeo::mdp
