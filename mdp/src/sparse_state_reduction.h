#pragma once
// State reduction (Grassmann, Taksar and Heyman 1985) on a sparse chain,
// templated on the scalar so that it runs in double or in MPFR.
//
// The same elimination as state_reduction.h's dense one, with every pivot
// the sum of a row's non-negative rates to the states not yet eliminated
// (no 1 - P_kk, no subtraction anywhere in the factorisation), but stored
// sparse: states are eliminated in a fill-reducing order (approximate
// minimum degree of the symmetrised pattern, the reference state last), the
// pattern of the reduced chains is found first (symbolic elimination, as
// for a Cholesky factor), and only its entries are held and updated.
// Memory and work are those of a sparse Cholesky factor of the pattern:
// O(S log S) entries for a 2-D grid chain instead of the dense S^2.
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "taskgeo/core/error.h"

namespace taskgeo::mdp {

// The pattern of a chain and its elimination: what does not change when
// only the chain's numbers do (the next policy of a Newton iteration, the
// next point of a metric field). Built once per support.
struct SparseReductionPattern {
  int n = 0;
  std::vector<int> order;     // order[k]: the state eliminated k-th (the reference last)
  std::vector<int> position;  // position[s]: k with order[k] = s
  // Step k's pattern: the positions j > k that row k and column k hold
  // once states 0..k-1 are eliminated, increasing, in [start[k], start[k+1]).
  std::vector<int> later;
  std::vector<int64_t> start;
  // For each (k, index into later of k) the slot of the original rate
  // P(order[k], order[j]) and P(order[j], order[k]) (j = later[...]) in
  // the chain's row-major non-zeros, -1 where the pattern holds fill.
  std::vector<int64_t> upper_source, lower_source;

  int64_t fill() const { return static_cast<int64_t>(later.size()); }
  // Multiply-adds one elimination costs: sum_k |later(k)|^2.
  double work() const;
};

// The pattern of P (row-major, square) with `reference` eliminated last.
// The ordering is Eigen's approximate minimum degree of P + P^T.
inline SparseReductionPattern AnalyseSparseReduction(const Eigen::SparseMatrix<double, Eigen::RowMajor>& P,
                                                     int reference) {
  const int n = static_cast<int>(P.rows());
  Require(reference >= 0 && reference < n, "sparse state reduction: reference state out of range");
  SparseReductionPattern pat;
  pat.n = n;
  // Approximate minimum degree on the symmetrised pattern (column-major for Eigen's ordering).
  Eigen::SparseMatrix<double> pattern = Eigen::SparseMatrix<double>(P);
  pattern = (pattern + Eigen::SparseMatrix<double>(pattern.transpose())).eval();
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> amd;
  Eigen::AMDOrdering<int>()(pattern, amd);
  // amd.indices()[old] = new position.
  std::vector<int> order(static_cast<size_t>(n));
  for (int s = 0; s < n; ++s) order[static_cast<size_t>(amd.indices()[s])] = s;
  order.erase(std::find(order.begin(), order.end(), reference));
  order.push_back(reference);
  pat.order = order;
  pat.position.assign(static_cast<size_t>(n), 0);
  for (int k = 0; k < n; ++k) pat.position[static_cast<size_t>(order[static_cast<size_t>(k)])] = k;
  // Symmetric adjacency by position.
  std::vector<std::vector<int>> adjacent(static_cast<size_t>(n));
  for (int s = 0; s < n; ++s)
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(P, s); it; ++it) {
      const int t = static_cast<int>(it.col());
      if (t == s) continue;
      const int a = pat.position[static_cast<size_t>(s)], b = pat.position[static_cast<size_t>(t)];
      adjacent[static_cast<size_t>(std::min(a, b))].push_back(std::max(a, b));
    }
  // Symbolic elimination along the elimination tree: the later pattern of
  // k is its own later neighbours and its children's later patterns.
  std::vector<std::vector<int>> children(static_cast<size_t>(n));
  std::vector<int> mark(static_cast<size_t>(n), -1);
  pat.start.assign(1, 0);
  for (int k = 0; k < n; ++k) {
    std::vector<int> row;
    mark[static_cast<size_t>(k)] = k;
    auto add = [&](int j) {
      if (mark[static_cast<size_t>(j)] != k) {
        mark[static_cast<size_t>(j)] = k;
        row.push_back(j);
      }
    };
    for (const int j : adjacent[static_cast<size_t>(k)]) add(j);
    for (const int c : children[static_cast<size_t>(k)])
      for (int64_t x = pat.start[static_cast<size_t>(c)]; x < pat.start[static_cast<size_t>(c) + 1]; ++x)
        if (pat.later[static_cast<size_t>(x)] > k) add(pat.later[static_cast<size_t>(x)]);
    std::sort(row.begin(), row.end());
    if (!row.empty()) children[static_cast<size_t>(row.front())].push_back(k);
    pat.later.insert(pat.later.end(), row.begin(), row.end());
    pat.start.push_back(static_cast<int64_t>(pat.later.size()));
  }
  // Where each original rate lands.
  pat.upper_source.assign(pat.later.size(), -1);
  pat.lower_source.assign(pat.later.size(), -1);
  const int* outer = P.outerIndexPtr();
  const int* inner = P.innerIndexPtr();
  for (int s = 0; s < n; ++s)
    for (int64_t x = outer[s]; x < outer[s + 1]; ++x) {
      const int t = inner[x];
      if (t == s) continue;
      const int a = pat.position[static_cast<size_t>(s)], b = pat.position[static_cast<size_t>(t)];
      const int k = std::min(a, b), j = std::max(a, b);
      const auto first = pat.later.begin() + pat.start[static_cast<size_t>(k)],
                 last = pat.later.begin() + pat.start[static_cast<size_t>(k) + 1];
      const size_t slot = static_cast<size_t>(std::lower_bound(first, last, j) - pat.later.begin());
      (a < b ? pat.upper_source : pat.lower_source)[slot] = x;
    }
  return pat;
}

inline double SparseReductionPattern::work() const {
  double w = 0;
  for (int k = 0; k < n; ++k) {
    const double m = static_cast<double>(start[static_cast<size_t>(k) + 1] - start[static_cast<size_t>(k)]);
    w += m * m;
  }
  return w;
}

template <class T>
class SparseStateReduction {
 public:
  // rates[x]: the chain's x-th row-major non-zero (P's valuePtr order),
  // in T; the diagonal's entries are ignored.
  SparseStateReduction(std::shared_ptr<const SparseReductionPattern> pattern, const std::vector<T>& rates)
      : pat_(std::move(pattern)) {
    const SparseReductionPattern& p = *pat_;
    const int n = p.n;
    const size_t m = p.later.size();
    upper_.assign(m, T(0));
    lower_.assign(m, T(0));
    for (size_t x = 0; x < m; ++x) {
      if (p.upper_source[x] >= 0) upper_[x] = rates[static_cast<size_t>(p.upper_source[x])];
      if (p.lower_source[x] >= 0) lower_[x] = rates[static_cast<size_t>(p.lower_source[x])];
    }
    pivot_.assign(static_cast<size_t>(n), T(0));
    for (int k = 0; k + 1 < n; ++k) {
      const int64_t b = p.start[static_cast<size_t>(k)], e = p.start[static_cast<size_t>(k) + 1];
      // The pivot: the total rate out of k to states not yet eliminated.
      T d = 0;
      for (int64_t x = b; x < e; ++x) d += upper_[static_cast<size_t>(x)];
      if (!(d > T(0)))
        throw Error("Markov chain is not unichain: state " + std::to_string(p.order[static_cast<size_t>(k)]) +
                    " cannot reach state " + std::to_string(p.order.back()) + " (zero pivot in state reduction)");
      pivot_[static_cast<size_t>(k)] = d;
      for (int64_t x = b; x < e; ++x) upper_[static_cast<size_t>(x)] /= d;
      // a(i, j) += a(i, k) a(k, j) / d for i != j in later(k): for i < j it
      // is row i's entry at j, for i > j column j's entry at i, both in
      // later(min(i, j)), which holds later(k)'s members beyond min(i, j).
      for (int64_t xi = b; xi < e; ++xi) {
        const int i = p.later[static_cast<size_t>(xi)];
        const T a_ik = lower_[static_cast<size_t>(xi)], a_ki = upper_[static_cast<size_t>(xi)];
        int64_t y = p.start[static_cast<size_t>(i)];
        for (int64_t xj = xi + 1; xj < e; ++xj) {
          const int j = p.later[static_cast<size_t>(xj)];
          while (p.later[static_cast<size_t>(y)] != j) ++y;
          upper_[static_cast<size_t>(y)] += a_ik * upper_[static_cast<size_t>(xj)];  // a(i, j)
          lower_[static_cast<size_t>(y)] += lower_[static_cast<size_t>(xj)] * a_ki;  // a(j, i)
        }
      }
    }
    // Stationary law: mu_ref = 1, back-substitution (all terms >= 0).
    std::vector<T> mu(static_cast<size_t>(n));
    mu[static_cast<size_t>(n) - 1] = 1;
    for (int k = n - 2; k >= 0; --k) {
      T s = 0;
      for (int64_t x = p.start[static_cast<size_t>(k)]; x < p.start[static_cast<size_t>(k) + 1]; ++x)
        s += mu[static_cast<size_t>(p.later[static_cast<size_t>(x)])] * lower_[static_cast<size_t>(x)];
      mu[static_cast<size_t>(k)] = s / pivot_[static_cast<size_t>(k)];
    }
    T total = 0;
    for (const T& v : mu) total += v;
    stationary_.assign(static_cast<size_t>(n), T(0));
    for (int k = 0; k < n; ++k)
      stationary_[static_cast<size_t>(p.order[static_cast<size_t>(k)])] = mu[static_cast<size_t>(k)] / total;
  }

  // By state.
  const std::vector<T>& stationary() const { return stationary_; }
  int reference() const { return pat_->order.back(); }

  // (I - P) g = f with g_ref = 0, then shifted to mu^T g = 0; f by state.
  std::vector<T> SolvePoisson(const std::vector<T>& f) const {
    const SparseReductionPattern& p = *pat_;
    const int n = p.n;
    std::vector<T> b(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) b[static_cast<size_t>(k)] = f[static_cast<size_t>(p.order[static_cast<size_t>(k)])];
    for (int k = 0; k + 1 < n; ++k) {
      const T bk = b[static_cast<size_t>(k)] / pivot_[static_cast<size_t>(k)];
      for (int64_t x = p.start[static_cast<size_t>(k)]; x < p.start[static_cast<size_t>(k) + 1]; ++x)
        b[static_cast<size_t>(p.later[static_cast<size_t>(x)])] += lower_[static_cast<size_t>(x)] * bk;
    }
    std::vector<T> g(static_cast<size_t>(n), T(0));
    for (int k = n - 2; k >= 0; --k) {
      T v = b[static_cast<size_t>(k)] / pivot_[static_cast<size_t>(k)];
      for (int64_t x = p.start[static_cast<size_t>(k)]; x < p.start[static_cast<size_t>(k) + 1]; ++x)
        v += upper_[static_cast<size_t>(x)] * g[static_cast<size_t>(p.later[static_cast<size_t>(x)])];
      g[static_cast<size_t>(k)] = v;
    }
    T mean = 0;
    for (int k = 0; k < n; ++k)
      mean += stationary_[static_cast<size_t>(p.order[static_cast<size_t>(k)])] * g[static_cast<size_t>(k)];
    std::vector<T> out(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k)
      out[static_cast<size_t>(p.order[static_cast<size_t>(k)])] = g[static_cast<size_t>(k)] - mean;
    return out;
  }

 private:
  std::shared_ptr<const SparseReductionPattern> pat_;
  std::vector<T> upper_, lower_, pivot_, stationary_;
};

}  // namespace taskgeo::mdp
