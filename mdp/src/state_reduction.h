#pragma once
// The state-reduction engine behind ChainReduction, templated on the scalar
// so that the same elimination runs in double and long double (the sparse
// one, sparse_state_reduction.h, runs in MPFR for the extended MaxEnt solve).
#include <Eigen/Dense>
#include <cstdint>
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
  auto recurrent = [&](int s) {
    return classes.closed[static_cast<size_t>(classes.component[static_cast<size_t>(s)])] != 0;
  };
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
    // The pattern of a_ with its fill, as one bit set per row and per column:
    // a chain's rows hold a handful of successors, and rescanning dense rows
    // and columns at every step dominated the reduction. Entries that are
    // structurally non-zero but numerically zero (an underflowed product)
    // contribute exact zeros, so the arithmetic is the dense loop's.
    const int words = (n + 63) / 64;
    std::vector<uint64_t> row_bits(static_cast<size_t>(n) * words, 0), column_bits(row_bits.size(), 0);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        if (i != j && a_(i, j) != T(0)) {
          row_bits[static_cast<size_t>(i) * words + j / 64] |= uint64_t(1) << (j % 64);
          column_bits[static_cast<size_t>(j) * words + i / 64] |= uint64_t(1) << (i % 64);
        }
    upper_start_.assign(1, 0);
    lower_start_.assign(1, 0);
    for (int k = 0; k + 1 < n; ++k) {
      const size_t upper_begin = upper_.size(), lower_begin = lower_.size();
      AppendBeyond(row_bits, k, words, upper_);
      AppendBeyond(column_bits, k, words, lower_);
      // The pivot is the total rate out of k to states not yet eliminated:
      // a sum of non-negative numbers, never 1 - P_kk.
      T d = 0;
      for (size_t c = upper_begin; c < upper_.size(); ++c) d += a_(k, upper_[c]);
      if (!(d > T(0)))
        throw Error("Markov chain is not unichain: state " + std::to_string(order_[k]) + " cannot reach state " +
                    std::to_string(order_[n - 1]) + " (zero pivot in state reduction)");
      pivot_[k] = d;
      const T out0 = T(1) - P(order_[k], order_[k]);
      if (out0 > T(0)) min_relative_pivot_ = std::min(min_relative_pivot_, static_cast<double>(d / out0));
      // Row k normalised first: a_kj / d <= 1, so no product can overflow
      // even when d is tiny.
      for (size_t c = upper_begin; c < upper_.size(); ++c) a_(k, upper_[c]) /= d;
      for (size_t r = lower_begin; r < lower_.size(); ++r) {
        const int i = lower_[r];
        const T c = a_(i, k);
        for (size_t u = upper_begin; u < upper_.size(); ++u) {
          const int j = upper_[u];
          if (j != i) a_(i, j) += c * a_(k, j);
        }
      }
      // The fill: row i gains row k's columns, column j gains column k's
      // rows (members at or below the line are never read again).
      for (size_t r = lower_begin; r < lower_.size(); ++r) Merge(row_bits, lower_[r], k, words);
      for (size_t c = upper_begin; c < upper_.size(); ++c) Merge(column_bits, upper_[c], k, words);
      upper_start_.push_back(upper_.size());
      lower_start_.push_back(lower_.size());
    }
    pivot_[n - 1] = 0;
    // Stationary law: mu_ref = 1, back-substitution over columns (all terms >= 0).
    Vector mu(n);
    mu[n - 1] = 1;
    for (int k = n - 2; k >= 0; --k) {
      T s = 0;
      for (size_t r = lower_start_[k]; r < lower_start_[k + 1]; ++r) s += mu[lower_[r]] * a_(lower_[r], k);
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
      for (size_t r = lower_start_[k]; r < lower_start_[k + 1]; ++r)
        b.row(lower_[r]) += (a_(lower_[r], k) / pivot_[k]) * b.row(k);
    // Back: g_ref = 0, g_k = b_k / d_k + sum_{j>k} (a_kj / d_k) g_j (row k
    // holds a_kj / d_k).
    Matrix g(n, m);
    g.row(n - 1).setZero();
    for (int k = n - 2; k >= 0; --k) {
      g.row(k) = b.row(k) / pivot_[k];
      for (size_t c = upper_start_[k]; c < upper_start_[k + 1]; ++c) g.row(k) += a_(k, upper_[c]) * g.row(upper_[c]);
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
  // Appends, in increasing order, the members beyond `line` of its bit set.
  static void AppendBeyond(const std::vector<uint64_t>& bits, int line, int words, std::vector<int>& out) {
    const int first = line + 1;
    for (int w = first / 64; w < words; ++w) {
      uint64_t word = bits[static_cast<size_t>(line) * words + w];
      if (w == first / 64) word &= ~uint64_t(0) << (first % 64);
      for (; word; word &= word - 1) out.push_back(64 * w + __builtin_ctzll(word));
    }
  }

  // bits[line] |= bits[from], leaving out the diagonal.
  static void Merge(std::vector<uint64_t>& bits, int line, int from, int words) {
    uint64_t* to = &bits[static_cast<size_t>(line) * words];
    const uint64_t* add = &bits[static_cast<size_t>(from) * words];
    for (int w = 0; w < words; ++w) to[w] |= add[w];
    to[line / 64] &= ~(uint64_t(1) << (line % 64));
  }

  Eigen::VectorXi order_;
  Matrix a_;
  // Step k's pattern: the columns j > k of row k (upper_) and the rows
  // i > k of column k (lower_), both increasing, from [start[k], start[k+1]).
  std::vector<int> upper_, lower_;
  std::vector<size_t> upper_start_, lower_start_;
  Vector pivot_;
  Vector stationary_;
  double min_relative_pivot_ = 1.0;
};

}  // namespace taskgeo::mdp
