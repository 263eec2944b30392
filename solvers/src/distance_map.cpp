#include "taskgeo/solvers/distance_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <sstream>

#include "common.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"

namespace taskgeo::solvers {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// The smallest eigenvalue of H g H kept, relative to the largest.
constexpr double kConditionFloor = 1e-14;

// A superbase (D + 1 vectors summing to zero) is obtuse for D when every
// pair has b_i^T D b_j <= 0; a positive pair is flipped (Selling's step),
// which lowers sum_i b_i^T D b_i by 4 b_i^T D b_j. The tolerance keeps
// rounding from cycling; the iteration cap ends the (logarithmically many)
// steps of an extremely anisotropic D.
constexpr int kMaxSellingSteps = 10000;

// Selling's algorithm in fixed size: weights and offsets of D (see the header).
template <int N>
bool Selling(const Eigen::Matrix<double, N, N>& D, double* weights, Eigen::Matrix<int, N, 1>* offsets) {
  using IVec = Eigen::Matrix<int, N, 1>;
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(D);
  if (!D.allFinite() || llt.info() != Eigen::Success) return false;
  auto dot = [&](const IVec& a, const IVec& b) { return a.template cast<double>().dot(D * b.template cast<double>()); };
  IVec b[N + 1];
  b[N] = IVec::Zero();
  for (int k = 0; k < N; ++k) {
    b[k] = IVec::Unit(k);
    b[N][k] = -1;
  }
  for (int step = 0; step < kMaxSellingSteps; ++step) {
    int bi = -1, bj = -1;
    for (int i = 0; i <= N && bi < 0; ++i)
      for (int j = i + 1; j <= N; ++j)
        if (dot(b[i], b[j]) > 1e-13 * std::sqrt(dot(b[i], b[i]) * dot(b[j], b[j]))) {
          bi = i;
          bj = j;
          break;
        }
    if (bi < 0) break;
    // 2-D: (b_i, b_j, b_k) -> (-b_i, b_j, b_k + 2 b_i); 3-D: (b_i, b_j, b_k,
    // b_l) -> (-b_i, b_j, b_k + b_i, b_l + b_i). The sum stays zero.
    for (int k = 0; k <= N; ++k)
      if (k != bi && k != bj) b[k] += (N == 2 ? 2 : 1) * b[bi];
    b[bi] = -b[bi];
  }
  if constexpr (N == 2) {
    // D = -sum_i (b_{i+1}^T D b_{i+2}) b_i^perp b_i^perp^T.
    for (int i = 0; i < 3; ++i) {
      weights[i] = std::max(0.0, -dot(b[(i + 1) % 3], b[(i + 2) % 3]));
      offsets[i] = IVec(-b[i][1], b[i][0]);
    }
  } else {
    // D = -sum_{i < j} (b_i^T D b_j) e_ij e_ij^T, e_ij = b_k x b_l ({k, l} the other two).
    int t = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j, ++t) {
        int kl[2], m = 0;
        for (int k = 0; k < 4; ++k)
          if (k != i && k != j) kl[m++] = k;
        weights[t] = std::max(0.0, -dot(b[i], b[j]));
        offsets[t] = b[kl[0]].cross(b[kl[1]]);
      }
  }
  return true;
}

}  // namespace

void SellingDecomposition(const Eigen::MatrixXd& D, std::vector<double>* weights,
                          std::vector<Eigen::VectorXi>* offsets) {
  const int n = static_cast<int>(D.rows());
  Require((n == 2 || n == 3) && D.cols() == n, "Selling decomposition: a 2 x 2 or 3 x 3 matrix is needed");
  double w[6];
  Eigen::Vector2i e2[3];
  Eigen::Vector3i e3[6];
  Require(n == 2 ? Selling<2>(D, w, e2) : Selling<3>(D, w, e3),
          "Selling decomposition: the matrix is not positive definite");
  weights->assign(w, w + (n == 2 ? 3 : 6));
  offsets->clear();
  for (int j = 0; j < (n == 2 ? 3 : 6); ++j)
    offsets->push_back(n == 2 ? Eigen::VectorXi(e2[j]) : Eigen::VectorXi(e3[j]));
}

bool DistanceMapOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = "distance map: " + m;
    return false;
  };
  if (axes.empty() && resolution != 0 && resolution < 3) return fail("resolution must be 0 (the default) or >= 3");
  if (!axes.empty() && axes.size() != 2 && axes.size() != 3) return fail("axes must hold 2 or 3 axes");
  if (lower.size() != upper.size()) return fail("lower and upper must both be given or both empty");
  if (order != 1 && order != 2) return fail("order must be 1 or 2, got " + std::to_string(order));
  if (!(source_radius >= 1 && source_radius <= 10)) return fail("source_radius must lie in [1, 10] cells");
  if (!(step > 0 && step <= 1)) return fail("step must lie in (0, 1] cells");
  if (!(regularization >= 0) || !std::isfinite(regularization)) return fail("regularization must be >= 0");
  return true;
}

std::string DistanceMapSummary::BriefReport() const {
  std::ostringstream s;
  s.precision(4);
  s << "distance map: " << ToString(termination) << " (" << message << "); " << accepted << " of " << nodes
    << " nodes reached, order " << order << ", " << metric_evaluations << " metric evaluations, " << wall_ms
    << " ms, longest offset " << largest_offset << " cells, " << dropped_terms << " terms dropped at the edge";
  if (floored_nodes > 0) s << ", " << floored_nodes << " nodes with g's condition floored at 1e14";
  if (!interpolant.empty()) s << ", " << interpolant << " interpolant";
  return s.str();
}

namespace {

// Fast marching on the grid in D dimensions; J = Selling terms per node.
template <int D>
class FastMarching {
 public:
  static constexpr int J = D == 2 ? 3 : 6;
  using Vec = Eigen::Matrix<double, D, 1>;
  using IVec = Eigen::Matrix<int, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;

  FastMarching(const geometry::Metric& metric, const Eigen::VectorXd& source, const DistanceMapOptions& o,
               DistanceMap* map)
      : metric_(metric), o_(o), map_(*map) {
    N_ = 1;
    for (int k = D - 1; k >= 0; --k) {
      const auto& a = map_.axes[size_t(k)];
      n_[k] = static_cast<int>(a.size());
      stride_[k] = N_;
      N_ *= a.size();
      lower_[k] = a.front();
      h_[k] = (a.back() - a.front()) / double(a.size() - 1);
      for (size_t i = 0; i < a.size(); ++i)
        if (std::abs(a[i] - (a.front() + h_[k] * double(i))) > 1e-9 * h_[k])
          throw Error("distance map: axis " + std::to_string(k) + " is not equally spaced");
      Require(source[k] >= a.front() && source[k] <= a.back(),
              "distance map: the source lies outside the grid on axis " + std::to_string(k));
      source_[k] = (source[k] - lower_[k]) / h_[k];
    }
  }

  void Run() {
    // d0: the distance in the source's constant metric, index units.
    const Vec h = Eigen::Map<const Vec>(h_);
    const Eigen::VectorXd s = Eigen::Map<const Vec>(source_).cwiseProduct(h) + Eigen::Map<const Vec>(lower_);
    G0_ = h.asDiagonal() * Mat(geometry::Regularized(metric_.G(s), o_.regularization)) * h.asDiagonal();
    d0_.resize(N_);
    for (size_t v = 0; v < N_; ++v) {
      const Vec x = At(v).template cast<double>() - Eigen::Map<const Vec>(source_);
      d0_[v] = std::sqrt(std::max(0.0, x.dot(G0_ * x)));
    }
    Stencils();
    Dependents();
    map_.distance.assign(N_, kInf);
    map_.flow.assign(N_ * D, 0.0);
    map_.parent.assign(N_, -1);
    state_.assign(N_, kFar);
    Source();
    March();
  }

 private:
  enum State : char { kFar, kTrial, kFrozen, kAccepted };

  IVec At(size_t node) const {
    IVec i;
    for (int k = 0; k < D; ++k) i[k] = static_cast<int>(node / stride_[k] % size_t(n_[k]));
    return i;
  }
  bool Inside(const IVec& i) const {
    for (int k = 0; k < D; ++k)
      if (i[k] < 0 || i[k] >= n_[k]) return false;
    return true;
  }
  size_t Node(const IVec& i) const {
    size_t v = 0;
    for (int k = 0; k < D; ++k) v += size_t(i[k]) * stride_[k];
    return v;
  }
  Eigen::VectorXd Point(const IVec& i) const {
    Eigen::VectorXd p(D);
    for (int k = 0; k < D; ++k) p[k] = map_.axes[size_t(k)][size_t(i[k])];
    return p;
  }

  // Per node, the Selling decomposition of (H (g + eps I) H)^-1.
  void Stencils() {
    rho_.assign(N_ * J, 0.0);
    offset_.assign(N_ * J, IVec::Zero());
    double w[J];
    IVec e[J];
    const Vec h = Eigen::Map<const Vec>(h_);
    for (size_t v = 0; v < N_; ++v) {
      const IVec i = At(v);
      const Mat g = geometry::Regularized(metric_.G(Point(i)), o_.regularization);
      const Mat m = h.asDiagonal() * g * h.asDiagonal();
      // The inverse from m's eigenvalues, floored at kConditionFloor times
      // the largest: past a condition of ~1e14 the smallest eigenvalue of a
      // computed g is rounding (a rank-one metric's, or exp of an
      // interpolated log g's), possibly negative, and the inverse would be
      // noise.
      const Eigen::SelfAdjointEigenSolver<Mat> eigen(0.5 * (m + m.transpose()));
      Vec lambda = eigen.eigenvalues();
      const double floor = kConditionFloor * lambda.maxCoeff();
      if (lambda.minCoeff() < floor) ++map_.summary.floored_nodes;
      lambda = lambda.cwiseMax(floor);
      const Mat inv = eigen.eigenvectors() * lambda.cwiseInverse().asDiagonal() * eigen.eigenvectors().transpose();
      if (!(floor > 0) || !Selling<D>(0.5 * (inv + inv.transpose()), w, e))
        throw Error("distance map: g + eps I is not positive definite at (" + FormatVector(Point(i)) + ")");
      for (int j = 0; j < J; ++j) {
        const IVec off = e[j];
        if (w[j] <= 0) continue;
        // A term needs at least one of its two upwind nodes on the grid.
        if (!Inside(i + off) && !Inside(i - off)) {
          ++map_.summary.dropped_terms;
          continue;
        }
        rho_[v * J + size_t(j)] = w[j];
        offset_[v * J + size_t(j)] = off;
        map_.summary.largest_offset = std::max(map_.summary.largest_offset, off.cwiseAbs().maxCoeff());
      }
    }
  }

  // dependents of node z: the nodes whose update reads z (CSR).
  void Dependents() {
    const int reach = o_.order;
    std::vector<size_t> count(N_ + 1, 0);
    auto each = [&](auto&& visit) {
      for (size_t v = 0; v < N_; ++v) {
        const IVec i = At(v);
        for (int j = 0; j < J; ++j) {
          if (rho_[v * J + size_t(j)] == 0) continue;
          for (int side = -1; side <= 1; side += 2)
            for (int m = 1; m <= reach; ++m) {
              const IVec z = i + side * m * offset_[v * J + size_t(j)];
              if (Inside(z)) visit(Node(z), v);
            }
        }
      }
    };
    each([&](size_t z, size_t) { ++count[z + 1]; });
    for (size_t z = 0; z < N_; ++z) count[z + 1] += count[z];
    first_ = count;
    dependents_.resize(count[N_]);
    each([&](size_t z, size_t v) { dependents_[count[z]++] = v; });
  }

  // The nodes within source_radius cells of the source (and the corners of
  // its cell): the length of the straight segment to them.
  void Source() {
    IVec lo, hi;
    const int r = static_cast<int>(std::ceil(o_.source_radius));
    for (int k = 0; k < D; ++k) {
      lo[k] = std::max(0, static_cast<int>(std::floor(source_[k])) - r);
      hi[k] = std::min(n_[k] - 1, static_cast<int>(std::floor(source_[k])) + r + 1);
    }
    const Eigen::VectorXd s = Eigen::Map<const Eigen::VectorXd>(source_, D).cwiseProduct(Eigen::Map<const Vec>(h_)) +
                              Eigen::Map<const Vec>(lower_);
    IVec i = lo;
    while (true) {
      double index_distance = 0;
      bool corner = true;
      for (int k = 0; k < D; ++k) {
        index_distance += (i[k] - source_[k]) * (i[k] - source_[k]);
        corner = corner && std::abs(i[k] - source_[k]) < 1;
      }
      if (corner || std::sqrt(index_distance) <= o_.source_radius) {
        const size_t v = Node(i);
        const Eigen::VectorXd p = Point(i);
        const double d =
            (p - s).norm() == 0
                ? 0
                : geometry::Length(metric_, geometry::StraightPath(s, p, 2, geometry::PathInterpolation::kLinear),
                                   o_.regularization);
        map_.distance[v] = d;
        state_[v] = kFrozen;
        for (int k = 0; k < D; ++k) map_.flow[v * D + size_t(k)] = (i[k] - source_[k]) * h_[k];
        heap_.push({d, v});
      }
      int k = D - 1;
      while (k >= 0 && i[k] == hi[k]) {
        i[k] = lo[k];
        --k;
      }
      if (k < 0) break;
      ++i[k];
    }
  }

  struct Term {
    double value, coefficient, scale;  // d(x) - value times scale is the upwind difference
    int side, j;
  };

  // Solves the scheme at node v from its accepted neighbours; the active
  // terms stay in terms_[0, active).
  double Update(size_t v, int* active) {
    const IVec i = At(v);
    int m = 0;
    for (int j = 0; j < J; ++j) {
      const double rho = rho_[v * J + size_t(j)];
      if (rho == 0) continue;
      const IVec& e = offset_[v * J + size_t(j)];
      double best = kInf;
      int best_side = 0;
      for (int side = -1; side <= 1; side += 2) {
        const IVec z = i + side * e;
        if (!Inside(z)) continue;
        const size_t zv = Node(z);
        if (state_[zv] != kAccepted) continue;
        if (map_.distance[zv] < best) {
          best = map_.distance[zv];
          best_side = side;
        }
      }
      if (best == kInf) continue;
      Term t{best, rho, 1, best_side, j};
      const size_t z1v = Node(i + best_side * e);
      double factor_value = d0_[z1v];  // the same difference of d0
      if (o_.order == 2) {
        const IVec z2 = i + 2 * best_side * e;
        if (Inside(z2)) {
          const size_t z2v = Node(z2);
          if (state_[z2v] == kAccepted && map_.distance[z2v] <= best) {
            t.value = (4 * best - map_.distance[z2v]) / 3;
            t.coefficient = 2.25 * rho;
            t.scale = 1.5;
            factor_value = (4 * d0_[z1v] - d0_[z2v]) / 3;
          }
        }
      }
      if (o_.factoring) {
        // The difference of d = d0 + tau: tau's by the scheme, d0's exact
        // (its gradient along the upwind direction -side e).
        const Vec x = i.template cast<double>() - Eigen::Map<const Vec>(source_);
        const double slope = d0_[v] > 0 ? double(-best_side) * e.template cast<double>().dot(G0_ * x) / d0_[v] : 0;
        t.value += d0_[v] - factor_value - slope / t.scale;
      }
      terms_[m++] = t;
    }
    std::sort(terms_, terms_ + m, [](const Term& a, const Term& b) { return a.value < b.value; });
    double a = 0, b = 0, c = 0, u = kInf;
    int k = 0;
    for (; k < m; ++k) {
      if (u <= terms_[k].value) break;
      a += terms_[k].coefficient;
      b += terms_[k].coefficient * terms_[k].value;
      c += terms_[k].coefficient * terms_[k].value * terms_[k].value;
      u = (b + std::sqrt(std::max(0.0, b * b - a * (c - 1)))) / a;
    }
    *active = k;
    return u;
  }

  void March() {
    int active = 0;
    while (!heap_.empty()) {
      const auto [d, v] = heap_.top();
      heap_.pop();
      if (state_[v] == kAccepted || d != map_.distance[v]) continue;
      if (state_[v] != kFrozen) {
        // The geodesic flow D grad d from the scheme's active differences.
        Update(v, &active);
        Vec flow = Vec::Zero();
        double largest_share = -1;
        for (int t = 0; t < active; ++t) {
          const Term& term = terms_[t];
          const double difference = term.scale * (d - term.value);
          const double rho = rho_[v * J + size_t(term.j)];
          const IVec& e = offset_[v * J + size_t(term.j)];
          flow += rho * difference * double(-term.side) * e.template cast<double>();
          // The parent: the upwind node of the term with the largest share
          // rho (difference)^2 of the scheme's sum (which is 1).
          if (rho * difference * difference > largest_share) {
            largest_share = rho * difference * difference;
            map_.parent[v] = static_cast<int64_t>(Node(At(v) + term.side * e));
          }
        }
        for (int k = 0; k < D; ++k) map_.flow[v * D + size_t(k)] = flow[k] * h_[k];
      }
      state_[v] = kAccepted;
      ++map_.summary.accepted;
      for (size_t q = first_[v]; q < first_[v + 1]; ++q) {
        const size_t y = dependents_[q];
        if (state_[y] == kAccepted || state_[y] == kFrozen) continue;
        const double u = Update(y, &active);
        if (u < map_.distance[y]) {
          map_.distance[y] = u;
          state_[y] = kTrial;
          heap_.push({u, y});
        }
      }
    }
  }

  const geometry::Metric& metric_;
  const DistanceMapOptions& o_;
  DistanceMap& map_;
  size_t N_ = 0, stride_[D];
  int n_[D];
  double h_[D], lower_[D], source_[D];
  std::vector<double> rho_, d0_;
  Mat G0_;
  std::vector<IVec> offset_;
  std::vector<size_t> first_, dependents_;
  std::vector<char> state_;
  Term terms_[J];
  using Entry = std::pair<double, size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap_;
};

// The grid's cell coordinates of lambda: index i_k (the cell's lower node,
// clamped so that i_k + 1 exists) and the fraction u_k in [0, 1].
void Locate(const std::vector<std::vector<double>>& axes, const Eigen::VectorXd& lambda, std::vector<int>* cell,
            std::vector<double>* fraction) {
  const size_t D = axes.size();
  cell->resize(D);
  fraction->resize(D);
  for (size_t k = 0; k < D; ++k) {
    const auto& a = axes[k];
    const double h = (a.back() - a.front()) / double(a.size() - 1);
    const double t = (lambda[Eigen::Index(k)] - a.front()) / h;
    const int i = std::clamp(static_cast<int>(std::floor(t)), 0, static_cast<int>(a.size()) - 2);
    (*cell)[k] = i;
    (*fraction)[k] = t - i;
  }
}

size_t Strided(const std::vector<std::vector<double>>& axes, const std::vector<int>& i) {
  size_t v = 0;
  for (size_t k = 0; k < axes.size(); ++k) v = v * axes[k].size() + size_t(i[k]);
  return v;
}

void CheckInside(const std::vector<std::vector<double>>& axes, const Eigen::VectorXd& lambda, const std::string& what) {
  Require(lambda.size() == Eigen::Index(axes.size()), "distance map: " + what + " has the wrong dimension");
  for (size_t k = 0; k < axes.size(); ++k)
    Require(lambda[Eigen::Index(k)] >= axes[k].front() && lambda[Eigen::Index(k)] <= axes[k].back(),
            "distance map: " + what + " lies outside the grid on axis " + std::to_string(k));
}

}  // namespace

double DistanceMap::DistanceAt(const Eigen::VectorXd& lambda) const {
  CheckInside(axes, lambda, "the point");
  const int D = dimension();
  std::vector<int> cell, base(size_t(D), 0), width(size_t(D), 0);
  std::vector<double> u;
  Locate(axes, lambda, &cell, &u);
  // Per axis: the 4 nodes cell - 1 .. cell + 2 (fewer at an edge) and their Lagrange weights.
  std::vector<std::vector<double>> weight(static_cast<size_t>(D));
  for (int k = 0; k < D; ++k) {
    const int n = static_cast<int>(axes[size_t(k)].size());
    const int lo = std::max(0, cell[size_t(k)] - 1), hi = std::min(n - 1, cell[size_t(k)] + 2);
    base[size_t(k)] = lo;
    width[size_t(k)] = hi - lo + 1;
    const double x = cell[size_t(k)] + u[size_t(k)];
    for (int a = lo; a <= hi; ++a) {
      double w = 1;
      for (int b = lo; b <= hi; ++b)
        if (b != a) w *= (x - b) / double(a - b);
      weight[size_t(k)].push_back(w);
    }
  }
  double sum = 0;
  std::vector<int> at(static_cast<size_t>(D), 0), node(static_cast<size_t>(D));
  while (true) {
    double w = 1;
    for (int k = 0; k < D; ++k) {
      node[size_t(k)] = base[size_t(k)] + at[size_t(k)];
      w *= weight[size_t(k)][size_t(at[size_t(k)])];
    }
    const double d = distance[Strided(axes, node)];
    if (!std::isfinite(d)) throw Error("distance map: the point (" + FormatVector(lambda) + ") was not reached");
    sum += w * d;
    int k = D - 1;
    while (k >= 0 && at[size_t(k)] == width[size_t(k)] - 1) at[size_t(k--)] = 0;
    if (k < 0) break;
    ++at[size_t(k)];
  }
  return sum;
}

geometry::Path DistanceMap::Backtrack(const Eigen::VectorXd& target, double step) const {
  CheckInside(axes, target, "the target");
  const int D = dimension();
  Eigen::VectorXd h(D), lower(D), src(D);
  int cells = 0;
  for (int k = 0; k < D; ++k) {
    const auto& a = axes[size_t(k)];
    h[k] = (a.back() - a.front()) / double(a.size() - 1);
    lower[k] = a.front();
    cells += static_cast<int>(a.size());
  }
  src = (source - lower).cwiseQuotient(h);
  // The flow's direction in index units at x (multilinear over the cell).
  std::vector<int> cell;
  std::vector<double> u;
  auto direction = [&](const Eigen::VectorXd& x) {
    Locate(axes, x.cwiseProduct(h) + lower, &cell, &u);
    Eigen::VectorXd v = Eigen::VectorXd::Zero(D);
    std::vector<int> node(static_cast<size_t>(D));
    for (int corner = 0; corner < (1 << D); ++corner) {
      double w = 1;
      for (int k = 0; k < D; ++k) {
        const int bit = corner >> k & 1;
        node[size_t(k)] = cell[size_t(k)] + bit;
        w *= bit ? u[size_t(k)] : 1 - u[size_t(k)];
      }
      const size_t n = Strided(axes, node);
      Require(std::isfinite(distance[n]), "distance map: the backtracking reached a node the map did not reach");
      for (int k = 0; k < D; ++k) v[k] += w * flow[n * size_t(D) + size_t(k)] / h[k];
    }
    const double norm = v.norm();
    if (!(norm > 0))
      throw Error("distance map: the geodesic flow vanishes at (" + FormatVector(x.cwiseProduct(h) + lower) + ")");
    return Eigen::VectorXd(v / norm);
  };
  auto clamp = [&](Eigen::VectorXd x) {
    for (int k = 0; k < D; ++k) x[k] = std::clamp(x[k], 0.0, double(axes[size_t(k)].size() - 1));
    return x;
  };
  std::vector<Eigen::VectorXd> points{(target - lower).cwiseQuotient(h)};
  const int max_steps = static_cast<int>(20 * cells / step);
  bool reached = true;
  while ((points.back() - src).norm() > 1) {
    if (static_cast<int>(points.size()) >= max_steps) {
      reached = false;
      break;
    }
    const Eigen::VectorXd& x = points.back();
    const Eigen::VectorXd k1 = direction(x);
    const Eigen::VectorXd k2 = direction(clamp(x - step * k1));
    points.push_back(clamp(x - 0.5 * step * (k1 + k2)));
  }
  if (!reached) {
    // Where the metric is (nearly) degenerate the flow may slide along a
    // direction that costs nothing and never reach the source: follow the
    // scheme's own upwind parents instead, from the reached corner of the
    // target's cell with the least distance. Each parent was accepted
    // before its child, so the chain ends at the source's nodes.
    Locate(axes, target, &cell, &u);
    size_t start = 0;
    double least = kInf;
    std::vector<int> node(static_cast<size_t>(D));
    for (int corner = 0; corner < (1 << D); ++corner) {
      for (int k = 0; k < D; ++k) node[size_t(k)] = cell[size_t(k)] + (corner >> k & 1);
      const size_t n = Strided(axes, node);
      if (distance[n] < least) {
        least = distance[n];
        start = n;
      }
    }
    Require(std::isfinite(least), "distance map: the target (" + FormatVector(target) + ") was not reached");
    points.assign(1, (target - lower).cwiseQuotient(h));
    auto index_point = [&](size_t n) {
      Eigen::VectorXd x(D);
      for (int k = D - 1; k >= 0; --k) {
        const size_t size = axes[size_t(k)].size();
        x[k] = double(n % size);
        n /= size;
      }
      return x;
    };
    for (int64_t n = static_cast<int64_t>(start); n >= 0; n = parent[size_t(n)]) {
      points.push_back(index_point(size_t(n)));
      if (static_cast<int>(points.size()) > static_cast<int>(distance.size()) + 1)
        throw Error("distance map: the upwind parents from (" + FormatVector(target) + ") form a cycle");
    }
  }
  points.push_back(src);
  geometry::Path path;
  path.interpolation = geometry::PathInterpolation::kLinear;
  const int n = static_cast<int>(points.size());
  path.points.resize(n, D);
  for (int r = 0; r < n; ++r) path.points.row(r) = (points[size_t(n - 1 - r)].cwiseProduct(h) + lower).transpose();
  path.points.row(0) = source.transpose();
  path.points.row(n - 1) = target.transpose();
  path.times = Eigen::VectorXd::LinSpaced(n, 0, 1);
  return path;
}

DistanceMap ComputeDistanceMap(const geometry::Metric& metric, const Eigen::VectorXd& source,
                               const DistanceMapOptions& options) {
  std::string why;
  Require(options.IsValid(&why), why);
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  const int D = metric.dimension();
  Require(D == 2 || D == 3, "distance map: the metric must be 2-D or 3-D, got " + std::to_string(D) + "-D");
  Require(source.size() == D, "distance map: the source has " + std::to_string(source.size()) +
                                  " coordinates, the metric " + std::to_string(D));
  DistanceMap map;
  map.source = source;
  if (!options.axes.empty()) {
    map.axes = options.axes;
  } else {
    Eigen::VectorXd lower = options.lower, upper = options.upper;
    if (lower.size() == 0) {
      const geometry::Domain& d = metric.domain();
      Require(
          d.lower.allFinite() && d.upper.allFinite() && !d.open,
          "distance map: the metric's domain " + d.ToString() + " is not a finite closed box: give lower and upper");
      lower = d.lower;
      upper = d.upper;
    }
    Require(lower.size() == D, "distance map: lower and upper need " + std::to_string(D) + " coordinates");
    map.axes = internal::BoxAxes(metric, source, source, lower, upper, 0,
                                 options.resolution != 0 ? options.resolution : (D == 2 ? 121 : 41), "distance map");
  }
  Require(static_cast<int>(map.axes.size()) == D,
          "distance map: " + std::to_string(map.axes.size()) + " axes for a " + std::to_string(D) + "-D metric");
  if (D == 2) {
    FastMarching<2>(metric, source, options, &map).Run();
  } else {
    FastMarching<3>(metric, source, options, &map).Run();
  }
  DistanceMapSummary& s = map.summary;
  s.nodes = static_cast<int64_t>(map.distance.size());
  s.order = options.order;
  s.interpolant = metric.interpolant();
  s.termination = TerminationType::kConverged;
  std::ostringstream m;
  for (int k = 0; k < D; ++k) m << (k ? " x " : "") << map.axes[size_t(k)].size();
  m << " grid, fast marching on Selling stencils";
  s.message = m.str();
  s.metric_evaluations = metric.evaluations() - evaluations;
  s.wall_ms = clock.ms();
  return map;
}

bool EikonalOptions::IsValid(std::string* why) const {
  if (!map.IsValid(why)) return false;
  if (margin >= 0) return true;
  if (why) *why = "eikonal: margin must be >= 0";
  return false;
}

EikonalSolver::EikonalSolver(EikonalOptions options) : options_(std::move(options)) {
  std::string why;
  Require(options_.IsValid(&why), why);
}

GeodesicResult EikonalSolver::Solve(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                    const Eigen::VectorXd& to, const geometry::Path*) const {
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  internal::CheckProblem(metric, from, to, nullptr, name());
  DistanceMapOptions o = options_.map;
  const int D = metric.dimension();
  Require(D == 2 || D == 3, "eikonal: the metric must be 2-D or 3-D, got " + std::to_string(D) + "-D");
  if (o.axes.empty())
    o.axes = internal::BoxAxes(metric, from, to, o.lower, o.upper, options_.margin,
                               o.resolution != 0 ? o.resolution : (D == 2 ? 121 : 41), name());
  const DistanceMap map = ComputeDistanceMap(metric, from, o);
  SolverSummary s;
  s.solver = name();
  s.iterations = 1;
  s.regularization = o.regularization;
  geometry::Path path;
  try {
    s.length = map.DistanceAt(to);
    path = map.Backtrack(to, o.step);
    s.energy = s.length * s.length;
    s.termination = TerminationType::kConverged;
    s.tolerance_met = true;
    std::ostringstream m;
    m.precision(10);
    m << map.summary.message << ", order " << o.order << "; the map's length at the target, path backtracked ("
      << path.size() << " points, its own length " << geometry::Length(metric, path, o.regularization) << ")";
    s.message = m.str();
  } catch (const Error& e) {
    s.termination = TerminationType::kFailure;
    s.message = e.what();
  }
  return internal::Finish(metric, std::move(path), std::move(s), evaluations, clock, true);
}

}  // namespace taskgeo::solvers
