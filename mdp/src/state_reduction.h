#pragma once
// The state-reduction engine behind ChainReduction, templated on the scalar
// so that the same elimination runs in double, long double and float128
// (the extended-precision Newton polish of the MaxEnt solver).
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "graph.h"
#include "taskgeo/core/error.h"

namespace taskgeo::mdp {

// Elimination order with a recurrent reference state last; throws unless
// the chain (given by its support) has exactly one closed class.
inline Eigen::VectorXi RecurrentOrder(const Eigen::MatrixXd& P, int reference) {
  const int n = static_cast<int>(P.rows());
  std::vector<std::vector<int>> succ(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (P(i, j) > 0) succ[static_cast<size_t>(i)].push_back(j);
  const ClassStructure classes = CommunicatingClasses(succ);
  Require(classes.num_closed() == 1, "Markov chain is not unichain: it has " + std::to_string(classes.num_closed()) +
                                         " closed communicating classes");
  auto recurrent = [&](int s) { return classes.closed[static_cast<size_t>(classes.component[static_cast<size_t>(s)])] != 0; };
  if (reference < 0) {
    reference = n - 1;
    while (!recurrent(reference)) --reference;
  }
  // A transient reference would never be revisited: the reduction needs a recurrent one.
  Require(recurrent(reference), "Markov chain: reference state " + std::to_string(reference) + " is transient");
  Eigen::VectorXi order(n);
  for (int k = 0, j = 0; j < n; ++j)
    if (j != reference) order[k++] = j;
  order[n - 1] = reference;
  return order;
}

template <class T>
class StateReduction {
 public:
  using Matrix = Eigen::Matrix<T, -1, -1>;
  using Vector = Eigen::Matrix<T, -1, 1>;

  StateReduction(const Matrix& P, const Eigen::VectorXi& order) : order_(order) {
    const int n = static_cast<int>(P.rows());
    const Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> perm(order_);
    a_ = perm.transpose() * P * perm;  // a_(i, j) = P(order_[i], order_[j])
    a_.diagonal().setZero();
    pivot_.resize(n);
    std::vector<int> cols, rows;
    for (int k = 0; k + 1 < n; ++k) {
      // The pivot is the total rate out of k to states not yet eliminated:
      // a sum of non-negative numbers, never 1 - P_kk.
      T d = 0;
      cols.clear();
      rows.clear();
      for (int j = k + 1; j < n; ++j)
        if (a_(k, j) != T(0)) {
          d += a_(k, j);
          cols.push_back(j);
        }
      for (int i = k + 1; i < n; ++i)
        if (a_(i, k) != T(0)) rows.push_back(i);
      if (!(d > T(0)))
        throw Error("Markov chain is not unichain: state " + std::to_string(order_[k]) + " cannot reach state " +
                    std::to_string(order_[n - 1]) + " (zero pivot in state reduction)");
      pivot_[k] = d;
      const T out0 = T(1) - P(order_[k], order_[k]);
      if (out0 > T(0)) min_relative_pivot_ = std::min(min_relative_pivot_, static_cast<double>(d / out0));
      // Row k normalised first: a_kj / d <= 1, so no product can overflow
      // even when d is tiny.
      for (int j : cols) a_(k, j) /= d;
      for (int i : rows) {
        const T c = a_(i, k);
        for (int j : cols)
          if (j != i) a_(i, j) += c * a_(k, j);
      }
    }
    pivot_[n - 1] = 0;
    // Stationary law: mu_ref = 1, back-substitution over columns (all terms >= 0).
    Vector mu(n);
    mu[n - 1] = 1;
    for (int k = n - 2; k >= 0; --k) {
      T s = 0;
      for (int i = k + 1; i < n; ++i) s += mu[i] * a_(i, k);
      mu[k] = s / pivot_[k];
      // Masses relative to a light reference can exceed the exponent range
      // (a state entered at rate 1 and left at rate 1e-59): rescale as we go.
      if (mu[k] > T(1e150)) mu.tail(n - k) /= mu[k];
    }
    const T total = mu.sum();
    stationary_.resize(n);
    for (int k = 0; k < n; ++k) stationary_[order_[k]] = mu[k] / total;
  }

  const Vector& stationary() const { return stationary_; }
  double min_relative_pivot() const { return min_relative_pivot_; }
  int reference() const { return order_[order_.size() - 1]; }

  // (I - P) g = f with g_ref = 0, then shifted to mu^T g = 0.
  Matrix SolvePoisson(const Matrix& f) const {
    const int n = static_cast<int>(a_.rows()), m = static_cast<int>(f.cols());
    Matrix b(n, m);
    for (int k = 0; k < n; ++k) b.row(k) = f.row(order_[k]);
    // Forward: what passing through an eliminated state contributes to the
    // rows still present.
    for (int k = 0; k + 1 < n; ++k)
      for (int i = k + 1; i < n; ++i)
        if (a_(i, k) != T(0)) b.row(i) += (a_(i, k) / pivot_[k]) * b.row(k);
    // Back: g_ref = 0, g_k = b_k / d_k + sum_{j>k} (a_kj / d_k) g_j (row k
    // holds a_kj / d_k).
    Matrix g(n, m);
    g.row(n - 1).setZero();
    for (int k = n - 2; k >= 0; --k) {
      g.row(k) = b.row(k) / pivot_[k];
      for (int j = k + 1; j < n; ++j)
        if (a_(k, j) != T(0)) g.row(k) += a_(k, j) * g.row(j);
    }
    Matrix out(n, m);
    for (int c = 0; c < m; ++c) {
      T mean = 0;
      for (int k = 0; k < n; ++k) mean += stationary_[order_[k]] * g(k, c);
      for (int k = 0; k < n; ++k) out(order_[k], c) = g(k, c) - mean;
    }
    return out;
  }

 private:
  Eigen::VectorXi order_;
  Matrix a_;
  Vector pivot_;
  Vector stationary_;
  double min_relative_pivot_ = 1.0;
};

}  // namespace taskgeo::mdp
