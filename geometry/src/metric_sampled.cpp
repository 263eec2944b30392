#include "taskgeo/geometry/metric_sampled.h"

#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <limits>

#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"

namespace taskgeo::geometry {

const SpellingTable<SampledInterpolation>& Spellings(SampledInterpolation) {
  static const SpellingTable<SampledInterpolation> table{"interpolation",
                                                         {{SampledInterpolation::kLimited, "limited"},
                                                          {SampledInterpolation::kMonotone, "monotone"},
                                                          {SampledInterpolation::kSpline, "spline"}}};
  return table;
}

bool SampledMetricOptions::IsValid(std::string* why) const {
  if (!(relative_floor >= 0 && relative_floor < 1) || !(absolute_floor > 0) || !std::isfinite(absolute_floor)) {
    if (why) *why = "relative_floor must lie in [0, 1) and absolute_floor be positive and finite";
    return false;
  }
  return true;
}

namespace {

Domain GridDomain(const GridAxes& grid) {
  const int D = grid.dimension();
  Require(D >= 1 && D <= SampledMetric::kMaxDimension, "sampled metric: grids of dimension 1 to " +
                                                           std::to_string(SampledMetric::kMaxDimension) +
                                                           " are supported, got dimension " + std::to_string(D));
  Domain d{Eigen::VectorXd(D), Eigen::VectorXd(D), false};
  for (int k = 0; k < D; ++k) {
    const auto& a = grid.axes[static_cast<size_t>(k)];
    Require(a.size() >= 2, "sampled metric: every axis needs at least 2 nodes");
    for (size_t i = 1; i < a.size(); ++i)
      Require(a[i] > a[i - 1] && std::isfinite(a[i]), "sampled metric: axes must be finite and strictly increasing");
    d.lower[k] = a.front();
    d.upper[k] = a.back();
  }
  return d;
}

// Steffen (1990) slopes of y(x) at the nodes: the interpolating cubic is
// monotone wherever the data are, and has no extremum between nodes.
std::vector<double> SteffenSlopes(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  std::vector<double> d(n);
  if (n == 2) {
    d[0] = d[1] = (y[1] - y[0]) / (x[1] - x[0]);
    return d;
  }
  auto sign = [](double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); };
  std::vector<double> h(n - 1), s(n - 1);
  for (size_t i = 0; i + 1 < n; ++i) {
    h[i] = x[i + 1] - x[i];
    s[i] = (y[i + 1] - y[i]) / h[i];
  }
  for (size_t i = 1; i + 1 < n; ++i) {
    const double p = (s[i - 1] * h[i] + s[i] * h[i - 1]) / (h[i - 1] + h[i]);
    d[i] = (sign(s[i - 1]) + sign(s[i])) * std::min({std::abs(s[i - 1]), std::abs(s[i]), 0.5 * std::abs(p)});
  }
  auto end = [&](double s0, double s1, double h0, double h1) {
    const double p = s0 * (1 + h0 / (h0 + h1)) - s1 * h0 / (h0 + h1);
    if (p * s0 <= 0) return 0.0;
    if (std::abs(p) > 2 * std::abs(s0)) return 2 * s0;
    return p;
  };
  d[0] = end(s[0], s[1], h[0], h[1]);
  d[n - 1] = end(s[n - 2], s[n - 3], h[n - 2], h[n - 3]);
  return d;
}

// The not-a-knot cubic spline's slopes at the nodes x for every column of
// Y (one data set per column), from the banded system (de Boor):
//   h_i d_{i-1} + 2 (h_{i-1} + h_i) d_i + h_{i-1} d_{i+1} = 3 (h_i s_{i-1} + h_{i-1} s_i)
// inside (C2 at node i), and continuity of the third derivative at the
// second and the second-to-last node. 2 nodes: the chord; 3: the parabola.
// One sparse LU per axis serves every column.
class SplineSlopes {
 public:
  explicit SplineSlopes(const std::vector<double>& x) : x_(x) {
    const int n = static_cast<int>(x.size());
    if (n < 4) return;
    std::vector<Eigen::Triplet<double>> t;
    auto h = [&](int i) { return x[static_cast<size_t>(i) + 1] - x[static_cast<size_t>(i)]; };
    t.emplace_back(0, 0, h(1));
    t.emplace_back(0, 1, h(0) + h(1));
    for (int i = 1; i + 1 < n; ++i) {
      t.emplace_back(i, i - 1, h(i));
      t.emplace_back(i, i, 2 * (h(i - 1) + h(i)));
      t.emplace_back(i, i + 1, h(i - 1));
    }
    t.emplace_back(n - 1, n - 2, h(n - 3) + h(n - 2));
    t.emplace_back(n - 1, n - 1, h(n - 3));
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(t.begin(), t.end());
    lu_.compute(A);
    Require(lu_.info() == Eigen::Success, "sampled metric: the spline system is singular");
  }
  // Y: n x m values; returns n x m slopes.
  Eigen::MatrixXd Slopes(const Eigen::MatrixXd& Y) const {
    const int n = static_cast<int>(x_.size());
    auto h = [&](int i) { return x_[static_cast<size_t>(i) + 1] - x_[static_cast<size_t>(i)]; };
    Eigen::MatrixXd s(n - 1, Y.cols());
    for (int i = 0; i + 1 < n; ++i) s.row(i) = (Y.row(i + 1) - Y.row(i)) / h(i);
    if (n == 2) return s.replicate(2, 1);
    if (n == 3) {
      // The parabola's slopes: ends one-sided, the middle the weighted mean.
      const double h0 = h(0), h1 = h(1);
      Eigen::MatrixXd d(3, Y.cols());
      d.row(1) = (h1 * s.row(0) + h0 * s.row(1)) / (h0 + h1);
      d.row(0) = 2 * s.row(0) - d.row(1);
      d.row(2) = 2 * s.row(1) - d.row(1);
      return d;
    }
    Eigen::MatrixXd r(n, Y.cols());
    const double h0 = h(0), h1 = h(1), a = h(n - 3), b = h(n - 2);
    r.row(0) = ((h0 + 2 * (h0 + h1)) * h1 * s.row(0) + h0 * h0 * s.row(1)) / (h0 + h1);
    for (int i = 1; i + 1 < n; ++i) r.row(i) = 3 * (h(i) * s.row(i - 1) + h(i - 1) * s.row(i));
    r.row(n - 1) = (b * b * s.row(n - 3) + (2 * (a + b) + b) * a * s.row(n - 2)) / (a + b);
    return lu_.solve(r);
  }

 private:
  std::vector<double> x_;
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu_;
};

// The limiter of the kLimited interpolant (after Hyman 1983; applied where
// the data are not smooth, or beside a plateau) on the slope d
// at a node whose secants to its neighbours are s0 and s1 (one of them at an
// end of the axis: pass it twice): where the data rise (fall) on both sides,
// d is clipped to [0, 3 min |s|] with their sign, the Fritsch-Carlson bound
// under which both neighbouring Hermite cubics are monotone; at an extremum
// of the data |d| is bounded by 3 min |s| (so a node next to a plateau gets
// slope 0). Returns true when d changed.
bool LimitSlope(double s0, double s1, double* d) {
  const double bound = 3 * std::min(std::abs(s0), std::abs(s1));
  double limited;
  if (s0 * s1 > 0) {
    const double sign = s0 > 0 ? 1.0 : -1.0;
    limited = sign * std::clamp(sign * *d, 0.0, bound);
  } else {
    limited = std::clamp(*d, -bound, bound);
  }
  if (limited == *d) return false;
  *d = limited;
  return true;
}

// The data about node i look smooth: the second differences of the secants
// at nodes i - 1, i, i + 1 (those inside) agree within a factor 4, as they
// do on a function resolved by the grid; a wall, a kink or a plateau's edge
// makes them differ by orders of magnitude (or vanish beside nonzero ones).
template <class Secant>
bool Smooth(const Secant& secant, size_t n, size_t i) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (size_t m = i == 0 ? 1 : i - 1; m <= i + 1 && m + 1 < n; ++m) {
    if (m == 0) continue;
    const double d2 = std::abs(secant(m) - secant(m - 1));
    lo = std::min(lo, d2);
    hi = std::max(hi, d2);
  }
  return !(hi > 4 * lo);
}

bool IsUniform(const std::vector<double>& a) {
  const double h = (a.back() - a.front()) / double(a.size() - 1);
  for (size_t i = 0; i < a.size(); ++i)
    if (std::abs(a[i] - (a.front() + h * double(i))) > 1e-12 * std::max(1.0, std::abs(a[i]))) return false;
  return true;
}

// The cell index i with a[i] <= x <= a[i+1].
size_t Cell(const std::vector<double>& a, bool uniform, double x) {
  const size_t last = a.size() - 2;
  size_t i;
  if (uniform) {
    const double t = (x - a.front()) / (a.back() - a.front()) * double(a.size() - 1);
    i = t <= 0 ? 0 : std::min(last, static_cast<size_t>(t));
    // Rounding may put x just outside the computed cell.
    if (x < a[i] && i > 0) --i;
    if (x > a[i + 1] && i < last) ++i;
  } else {
    i = static_cast<size_t>(std::upper_bound(a.begin(), a.end(), x) - a.begin());
    i = i == 0 ? 0 : std::min(last, i - 1);
  }
  return i;
}

}  // namespace

namespace {

// A node metric is positive semi-definite up to rounding,
//   lambda_min(g) >= -kNegativeTolerance max |lambda(g)|,
// loosely enough for any computed friction tensor (fields read from disk pass
// LoadMetricField's tighter, accuracy-based check first); a negated or
// corrupted metric built in memory is refused instead of floored.
constexpr double kNegativeTolerance = 1e-6;

// The log of one node's metric (eigenvalues floored), its upper triangle
// row by row into S; true when an eigenvalue was raised. Fixed-size in 2-D,
// the eigen solver the 2-D interpolant has always used. Throws Error (the
// eigenvalues) on a metric that is not positive semi-definite.
template <int D>
bool NodeLog(const Eigen::MatrixXd& m, const SampledMetricOptions& options, int n, double* S) {
  using Mat = Eigen::Matrix<double, D, D>;
  const Mat g = 0.5 * (m + m.transpose());
  const Eigen::SelfAdjointEigenSolver<Mat> eig(g);
  auto values = eig.eigenvalues().eval();
  const double scale = values.cwiseAbs().maxCoeff();
  Require(values.minCoeff() >= -kNegativeTolerance * scale,
          "eigenvalue " + FormatNumber(values.minCoeff()) + " against " + FormatNumber(scale));
  const double floor = std::max(options.relative_floor * std::max(0.0, values.maxCoeff()), options.absolute_floor);
  const bool floored = values.minCoeff() < floor;
  values = values.cwiseMax(floor);
  const Mat L = eig.eigenvectors() * values.array().log().matrix().asDiagonal() * eig.eigenvectors().transpose();
  for (int r = 0, c = 0; r < n; ++r)
    for (int q = r; q < n; ++q) S[c++] = L(r, q);
  return floored;
}

}  // namespace

SampledMetric::SampledMetric(GridAxes grid, const std::vector<Eigen::MatrixXd>& node_metrics,
                             SampledMetricOptions options, std::string name)
    : Metric(GridDomain(grid)), grid_(std::move(grid)), name_(std::move(name)), interpolation_(options.interpolation) {
  std::string why;
  Require(options.IsValid(&why), "sampled metric options: " + why);
  const int D = grid_.dimension();
  components_ = D * (D + 1) / 2;
  subsets_ = 1 << D;
  const size_t points = static_cast<size_t>(grid_.num_points()), M = static_cast<size_t>(components_);
  Require(node_metrics.size() == points, "sampled metric: " + std::to_string(node_metrics.size()) +
                                             " node metrics for a grid of " + std::to_string(points) + " points");
  for (int k = 0; k < D; ++k) uniform_[k] = IsUniform(grid_.axes[static_cast<size_t>(k)]);
  data_.assign(points * static_cast<size_t>(subsets_) * M, 0.0);
  auto at = [&](size_t node, int subset) { return &data_[(node * size_t(subsets_) + size_t(subset)) * M]; };
  for (size_t i = 0; i < points; ++i) {
    const Eigen::MatrixXd& m = node_metrics[i];
    Require(m.rows() == D && m.cols() == D && m.allFinite(), "sampled metric: the metric at node " + std::to_string(i) +
                                                                 " is not a finite " + std::to_string(D) + " x " +
                                                                 std::to_string(D) + " matrix");
    bool floored = false;
    try {
      floored = D == 2 ? NodeLog<2>(m, options, D, at(i, 0)) : NodeLog<Eigen::Dynamic>(m, options, D, at(i, 0));
    } catch (const Error& e) {
      throw Error("sampled metric '" + name_ + "': the metric at lambda = (" +
                  FormatVector(grid_.Point(static_cast<int64_t>(i))) + ") is not positive semi-definite (" + e.what() +
                  ")");
    }
    if (floored) ++floored_nodes_;
  }
  // The nodal derivative along the axes of a subset (bit k: axis k) is the
  // 1-D slope rule along its highest axis applied to the derivative along
  // the others (2-D: d/dx, d/dy of S, and d/dy of the d/dx slopes).
  const bool spline = interpolation_ != SampledInterpolation::kMonotone;
  const bool limited = interpolation_ == SampledInterpolation::kLimited;
  for (int subset = 1; subset < subsets_; ++subset) {
    int k = D - 1;
    while (!(subset >> k & 1)) --k;
    const int from = subset ^ (1 << k);
    const auto& axis = grid_.axes[static_cast<size_t>(k)];
    size_t stride = 1;
    for (int j = k + 1; j < D; ++j) stride *= grid_.axes[static_cast<size_t>(j)].size();
    const size_t n = axis.size(), lines = points / n;
    // The first node of line l: outer block l / stride, offset l % stride in it.
    auto node = [&](size_t l, size_t i) { return (l / stride) * n * stride + l % stride + i * stride; };
    if (spline) {
      // Columns: (component c, line) pairs, all splined at once.
      const SplineSlopes slopes(axis);
      Eigen::MatrixXd Y(n, static_cast<Eigen::Index>(M * lines));
      for (size_t c = 0; c < M; ++c)
        for (size_t l = 0; l < lines; ++l)
          for (size_t i = 0; i < n; ++i) Y(Eigen::Index(i), Eigen::Index(c * lines + l)) = at(node(l, i), from)[c];
      Eigen::MatrixXd dY = slopes.Slopes(Y);
      if (limited)
        for (Eigen::Index col = 0; col < dY.cols(); ++col) {
          // The secant from node i to node i + 1 of this column.
          auto secant = [&](size_t i) {
            return (Y(Eigen::Index(i + 1), col) - Y(Eigen::Index(i), col)) / (axis[i + 1] - axis[i]);
          };
          for (size_t i = 0; i < n; ++i) {
            const double left = secant(i > 0 ? i - 1 : 0), right = i + 1 < n ? secant(i) : left;
            if (std::min(std::abs(left), std::abs(right)) > 0 && Smooth(secant, n, i)) continue;
            limited_slopes_ += LimitSlope(left, right, &dY(Eigen::Index(i), col));
          }
        }
      for (size_t c = 0; c < M; ++c)
        for (size_t l = 0; l < lines; ++l)
          for (size_t i = 0; i < n; ++i) at(node(l, i), subset)[c] = dY(Eigen::Index(i), Eigen::Index(c * lines + l));
      continue;
    }
    std::vector<double> line(n);
    for (size_t c = 0; c < M; ++c)
      for (size_t l = 0; l < lines; ++l) {
        for (size_t i = 0; i < n; ++i) line[i] = at(node(l, i), from)[c];
        const auto d = SteffenSlopes(axis, line);
        for (size_t i = 0; i < n; ++i) at(node(l, i), subset)[c] = d[i];
      }
  }
}

std::shared_ptr<SampledMetric> SampledMetric::FromField(const MetricField& field, SampledMetricOptions options,
                                                        std::string name) {
  const int L = field.grid.dimension();
  std::vector<Eigen::MatrixXd> metrics(static_cast<size_t>(field.num_points()));
  std::vector<int64_t> failed;
  for (int64_t i = 0; i < field.num_points(); ++i) {
    if (!field.Failed(i)) {
      metrics[static_cast<size_t>(i)] = field.Metric(i);
      continue;
    }
    // A placeholder no evaluation reads: every cell that depends on it is refused.
    failed.push_back(i);
    metrics[static_cast<size_t>(i)] = Eigen::MatrixXd::Identity(L, L);
  }
  if (!failed.empty() && options.interpolation == SampledInterpolation::kSpline)
    RequireNoFailedPoints(field, "sampled metric '" + name +
                                     "' (spline interpolation, which couples every node of a "
                                     "line; the monotone one refuses only the cells next to a failed point)");
  auto metric = std::make_shared<SampledMetric>(field.grid, metrics, options, std::move(name));
  if (!failed.empty()) metric->MarkUnknown(failed, field.reason);
  return metric;
}

void SampledMetric::MarkUnknown(const std::vector<int64_t>& failed_nodes, const std::vector<std::string>& reasons) {
  const int D = grid_.dimension();
  int64_t cells = 1;
  std::vector<int64_t> n(static_cast<size_t>(D));
  for (int k = 0; k < D; ++k)
    cells *= (n[static_cast<size_t>(k)] = int64_t(grid_.axes[static_cast<size_t>(k)].size()) - 1);
  unknown_cell_node_.assign(static_cast<size_t>(cells), -1);
  failure_reason_ = reasons;
  for (const int64_t node : failed_nodes) {
    // The node's index per axis, then every cell c with c_k in [i_k - 2, i_k + 1]:
    // a patch reads the nodes of its cell and their neighbours.
    std::vector<int64_t> index(static_cast<size_t>(D)), lo(static_cast<size_t>(D)), hi(static_cast<size_t>(D));
    int64_t rest = node;
    for (int k = D - 1; k >= 0; --k) {
      const int64_t m = n[static_cast<size_t>(k)] + 1;
      index[static_cast<size_t>(k)] = rest % m;
      rest /= m;
      lo[static_cast<size_t>(k)] = std::max<int64_t>(0, index[static_cast<size_t>(k)] - 2);
      hi[static_cast<size_t>(k)] = std::min<int64_t>(n[static_cast<size_t>(k)] - 1, index[static_cast<size_t>(k)] + 1);
    }
    std::vector<int64_t> c = lo;
    while (true) {
      int64_t flat = 0;
      for (int k = 0; k < D; ++k) flat = flat * n[static_cast<size_t>(k)] + c[static_cast<size_t>(k)];
      if (unknown_cell_node_[static_cast<size_t>(flat)] < 0) unknown_cell_node_[static_cast<size_t>(flat)] = node;
      int k = D - 1;
      while (k >= 0 && c[static_cast<size_t>(k)] == hi[static_cast<size_t>(k)]) {
        c[static_cast<size_t>(k)] = lo[static_cast<size_t>(k)];
        --k;
      }
      if (k < 0) break;
      ++c[static_cast<size_t>(k)];
    }
  }
}

int64_t SampledMetric::unknown_cells() const {
  return std::count_if(unknown_cell_node_.begin(), unknown_cell_node_.end(), [](int64_t v) { return v >= 0; });
}

void SampledMetric::RequireKnownCell(const Eigen::VectorXd& lambda) const {
  int64_t flat = 0;
  for (int k = 0; k < grid_.dimension(); ++k) {
    const auto& a = grid_.axes[static_cast<size_t>(k)];
    flat = flat * int64_t(a.size() - 1) + int64_t(Cell(a, uniform_[k], lambda[k]));
  }
  const int64_t node = unknown_cell_node_[static_cast<size_t>(flat)];
  if (node < 0) return;
  throw Error(
      "sampled metric '" + name_ + "': lambda = (" + FormatVector(lambda) +
      ") lies in a cell that depends on the field's failed point lambda = (" + FormatVector(grid_.Point(node)) +
      "), where the metric is unknown (" +
      (size_t(node) < failure_reason_.size() ? failure_reason_[size_t(node)] : std::string("no reason recorded")) +
      "); choose a path that avoids it, or recompute the field there");
}

std::shared_ptr<SampledMetric> SampledMetric::Load(const std::string& npy_path, SampledMetricOptions options) {
  return FromField(LoadMetricField(npy_path), options, npy_path);
}

// The tensor-product Hermite patch of dimension D: at each of the 2^D
// corners of the cell, each nodal derivative (subset of axes) times the
// product over axes of the value basis H or, on the subset's axes, the
// slope basis K scaled by the cell width.
template <int D>
void SampledMetric::InterpolateIn(const Eigen::VectorXd& lambda, double* S, double* dS, double* d2S) const {
  constexpr int M = D * (D + 1) / 2, T = 1 << D, P = M;
  size_t cell[D], stride[D];
  double h[D], B[D][2][2][3];  // B[axis][corner][value or slope][order of derivative]
  for (int k = D - 1; k >= 0; --k) {
    const auto& a = grid_.axes[static_cast<size_t>(k)];
    stride[k] = k == D - 1 ? 1 : stride[k + 1] * grid_.axes[static_cast<size_t>(k) + 1].size();
    cell[k] = Cell(a, uniform_[k], lambda[k]);
    h[k] = a[cell[k] + 1] - a[cell[k]];
    const double u = (lambda[k] - a[cell[k]]) / h[k];
    // Hermite basis: H (values), K (slopes), and their first and second derivatives.
    B[k][0][0][0] = 1 - u * u * (3 - 2 * u);
    B[k][0][1][0] = u * (1 - u) * (1 - u);
    B[k][1][0][0] = u * u * (3 - 2 * u);
    B[k][1][1][0] = u * u * (u - 1);
    if (!dS) continue;
    const double v[2][2][2] = {{{6 * u * (u - 1), 12 * u - 6}, {(1 - u) * (1 - 3 * u), 6 * u - 4}},
                               {{6 * u * (1 - u), 6 - 12 * u}, {u * (3 * u - 2), 6 * u - 2}}};
    for (int side = 0; side < 2; ++side)
      for (int kind = 0; kind < 2; ++kind) {
        B[k][side][kind][1] = v[side][kind][0];
        B[k][side][kind][2] = v[side][kind][1];
      }
  }
  for (int c = 0; c < M; ++c) S[c] = 0;
  if (dS) std::fill(dS, dS + D * M, 0.0);
  if (d2S) std::fill(d2S, d2S + P * M, 0.0);
  size_t base = 0;
  for (int k = 0; k < D; ++k) base += cell[k] * stride[k];
  // Without derivatives (the lattice's edge quadrature, millions of calls):
  // the same sums as below, with nothing else in the loop.
  if (!dS) {
    for (int corner = 0; corner < T; ++corner) {
      size_t node = base;
      for (int k = 0; k < D; ++k) node += size_t(corner >> (D - 1 - k) & 1) * stride[k];
      const double* data = &data_[node * size_t(T) * size_t(M)];
      double sum[M] = {};
      for (int subset = 0; subset < T; ++subset) {
        double scale = 1, w[D];
        for (int k = 0; k < D; ++k) {
          const int kind = subset >> k & 1;
          if (kind) scale *= h[k];
          w[k] = B[k][corner >> (D - 1 - k) & 1][kind][0];
        }
        for (int c = 0; c < M; ++c) {
          double v = scale * data[subset * M + c];
          for (int k = 0; k < D; ++k) v *= w[k];
          sum[c] += v;
        }
      }
      for (int c = 0; c < M; ++c) S[c] += sum[c];
    }
    return;
  }
  for (int corner = 0; corner < T; ++corner) {
    size_t node = base;
    for (int k = 0; k < D; ++k) node += size_t(corner >> (D - 1 - k) & 1) * stride[k];
    const double* data = &data_[node * size_t(T) * size_t(M)];
    double sum[M] = {}, dsum[D][M] = {}, d2sum[P][M] = {};
    for (int subset = 0; subset < T; ++subset) {
      // w[k]: the basis on axis k (value or slope) and its two derivatives.
      double scale = 1, w[D][3];
      for (int k = 0; k < D; ++k) {
        const int kind = subset >> k & 1;
        if (kind) scale *= h[k];
        const double* b = B[k][corner >> (D - 1 - k) & 1][kind];
        w[k][0] = b[0];
        w[k][1] = b[1];
        w[k][2] = b[2];
      }
      for (int c = 0; c < M; ++c) {
        const double f = scale * data[subset * M + c];
        double v = f;
        for (int k = 0; k < D; ++k) v *= w[k][0];
        sum[c] += v;
        if (!dS) continue;
        for (int k = 0; k < D; ++k) {
          double dv = f;
          for (int j = 0; j < D; ++j) dv *= w[j][j == k];
          dsum[k][c] += dv;
        }
        if (!d2S) continue;
        for (int k = 0, p = 0; k < D; ++k)
          for (int l = k; l < D; ++l, ++p) {
            double d2v = f;
            for (int j = 0; j < D; ++j) d2v *= w[j][(j == k) + (j == l)];
            d2sum[p][c] += d2v;
          }
      }
    }
    for (int c = 0; c < M; ++c) {
      S[c] += sum[c];
      if (!dS) continue;
      for (int k = 0; k < D; ++k) dS[k * M + c] += dsum[k][c] / h[k];
      if (!d2S) continue;
      for (int k = 0, p = 0; k < D; ++k)
        for (int l = k; l < D; ++l, ++p) d2S[p * M + c] += d2sum[p][c] / (h[k] * h[l]);
    }
  }
}

void SampledMetric::Interpolate(const Eigen::VectorXd& lambda, double* S, double* dS, double* d2S) const {
  if (!unknown_cell_node_.empty()) RequireKnownCell(lambda);
  switch (dimension()) {
    case 1:
      return InterpolateIn<1>(lambda, S, dS, d2S);
    case 2:
      return InterpolateIn<2>(lambda, S, dS, d2S);
    case 3:
      return InterpolateIn<3>(lambda, S, dS, d2S);
    default:
      return InterpolateIn<4>(lambda, S, dS, d2S);
  }
}

namespace {

// S = a I + B, B = [[p, q], [q, -p]], r = |B|: exp S = e^a (cosh r I + sinhc(r) B).
// (S is a logarithm, its entries 1e3 at most: p^2 + q^2 cannot overflow, so
// r needs no std::hypot, which cost a tenth of a lattice solve.)
struct LogSplit {
  double a, p, q, r;
  explicit LogSplit(const double S[3])
      : a(0.5 * (S[0] + S[2])), p(0.5 * (S[0] - S[2])), q(S[1]), r(std::sqrt(p * p + q * q)) {}
};

// exp S in the eigen form e^{a+r} v v^T + e^{a-r} w w^T: each entry a sum of
// terms of one sign, so the small eigenvalue survives even when r is large.
Eigen::Matrix2d Exp(const LogSplit& s) {
  double cc, ss, cs;  // cos^2, sin^2, cos sin of the half angle of (p, q)
  if (s.r == 0) {
    cc = ss = 0.5;
    cs = 0;
  } else if (s.p >= 0) {
    cc = 0.5 * (1 + s.p / s.r);
    ss = s.q * s.q / (2 * s.r * (s.r + s.p));
    cs = s.q / (2 * s.r);
  } else {
    ss = 0.5 * (1 - s.p / s.r);
    cc = s.q * s.q / (2 * s.r * (s.r - s.p));
    cs = s.q / (2 * s.r);
  }
  const double big = std::exp(s.a + s.r), small = std::exp(s.a - s.r);
  Eigen::Matrix2d g;
  g(0, 0) = big * cc + small * ss;
  g(1, 1) = big * ss + small * cc;
  g(0, 1) = g(1, 0) = (big - small) * cs;
  return g;
}

// Beyond 2-D: S = V diag(mu) V^T, exp S = V diag(e^mu) V^T.
struct LogEigen {
  Eigen::MatrixXd V;
  Eigen::VectorXd mu;
  LogEigen(const double* S, int n) {
    Eigen::MatrixXd m(n, n);
    for (int r = 0, c = 0; r < n; ++r)
      for (int q = r; q < n; ++q, ++c) m(r, q) = m(q, r) = S[c];
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m);
    V = eig.eigenvectors();
    mu = eig.eigenvalues();
  }
  Eigen::MatrixXd Exp() const { return V * mu.array().exp().matrix().asDiagonal() * V.transpose(); }
  // d exp S along dS (Daleckii-Krein): V (F o (V^T dS V)) V^T with the
  // divided differences F_ij = (e^mu_i - e^mu_j) / (mu_i - mu_j)
  // = e^{(mu_i + mu_j) / 2} sinh(d) / d, d = (mu_i - mu_j) / 2 (no cancellation).
  Eigen::MatrixXd Derivative(const double* dS) const {
    const int n = static_cast<int>(mu.size());
    Eigen::MatrixXd m(n, n);
    for (int r = 0, c = 0; r < n; ++r)
      for (int q = r; q < n; ++q, ++c) m(r, q) = m(q, r) = dS[c];
    Eigen::MatrixXd w = V.transpose() * m * V;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double d = 0.5 * (mu[i] - mu[j]);
        w(i, j) *= std::exp(0.5 * (mu[i] + mu[j])) * (std::abs(d) < 1e-4 ? 1 + d * d / 6 : std::sinh(d) / d);
      }
    return V * w * V.transpose();
  }
};

}  // namespace

void SampledMetric::DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g,
                               std::vector<Eigen::MatrixXd>* dg) const {
  if (dimension() != 2) {
    double S[kMaxComponents], dS[kMaxDimension * kMaxComponents];
    Interpolate(lambda, S, dg ? dS : nullptr);
    const LogEigen e(S, dimension());
    *g = e.Exp();
    if (dg)
      for (int k = 0; k < dimension(); ++k) (*dg)[static_cast<size_t>(k)] = e.Derivative(dS + k * components_);
    return;
  }
  double S[3], dS[2][3];
  Interpolate(lambda, S, dg ? &dS[0][0] : nullptr);
  const LogSplit s(S);
  const Eigen::Matrix2d G = Exp(s);
  *g = G;
  if (!dg) return;
  const double ea = std::exp(s.a);
  const double sinhc = s.r < 1e-4 ? 1 + s.r * s.r / 6 : std::sinh(s.r) / s.r;
  // (cosh r - sinhc r) / r^2, -> 1/3 at r = 0.
  const double f2 = s.r < 1e-3 ? 1.0 / 3 + s.r * s.r / 30 : (std::cosh(s.r) - sinhc) / (s.r * s.r);
  Eigen::Matrix2d B;
  B << s.p, s.q, s.q, -s.p;
  for (int k = 0; k < 2; ++k) {
    const double da = 0.5 * (dS[k][0] + dS[k][2]), dp = 0.5 * (dS[k][0] - dS[k][2]), dq = dS[k][1];
    const double rdr = s.p * dp + s.q * dq;  // r dr
    Eigen::Matrix2d dB;
    dB << dp, dq, dq, -dp;
    (*dg)[static_cast<size_t>(k)] =
        da * G + ea * (sinhc * rdr * Eigen::Matrix2d::Identity() + f2 * rdr * B + sinhc * dB);
  }
}

namespace {

// D(rho) = sinh(r) / r, D1 = dD/drho, D2 = d^2 D / drho^2 at rho = r^2
// (cosh r = C(rho) has C' = D / 2, C'' = D1 / 2): series below rho = 1,
// where the closed forms D1 = (cosh r - D) / (2 rho), D2 = (D - 6 D1) / (4 rho)
// cancel; 12 terms leave < 1e-30.
void SinhcDerivatives(double rho, double* D, double* D1, double* D2) {
  if (rho >= 1) {
    const double r = std::sqrt(rho);
    *D = std::sinh(r) / r;
    *D1 = (std::cosh(r) - *D) / (2 * rho);
    *D2 = (*D - 6 * *D1) / (4 * rho);
    return;
  }
  // D = sum_n rho^n / (2n + 1)!, differentiated term by term.
  double c = 1;  // 1 / (2n + 1)!
  *D = *D1 = *D2 = 0;
  for (int n = 0; n < 12; ++n) {
    if (n > 0) c /= (2.0 * n) * (2.0 * n + 1);
    *D += c * std::pow(rho, n);
    if (n >= 1) *D1 += n * c * std::pow(rho, n - 1);
    if (n >= 2) *D2 += n * (n - 1) * c * std::pow(rho, n - 2);
  }
}

}  // namespace

void SampledMetric::DoEvaluateSecond(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g,
                                     std::vector<Eigen::MatrixXd>* dg,
                                     std::vector<std::vector<Eigen::MatrixXd>>* d2g) const {
  // g = e^a (C(rho) I + D(rho) B), B = [[p, q], [q, -p]], rho = p^2 + q^2, with
  // (a, p, q) linear in S: dg_k = sum_x g_x x_k and
  // d2g_kl = sum_{x,y} g_xy x_k y_l + sum_x g_x x_kl, x, y in {a, p, q}.
  // The monotone patches, and every dimension but 2, keep the base class's
  // forward differences of dg (see the header).
  if (smoothness() < 2 || dimension() != 2) {
    Metric::DoEvaluateSecond(lambda, g, dg, d2g);
    return;
  }
  double S[3], dS[2][3], d2S[3][3];
  Interpolate(lambda, S, &dS[0][0], &d2S[0][0]);
  *g = Exp(LogSplit(S));
  const double a = 0.5 * (S[0] + S[2]), p = 0.5 * (S[0] - S[2]), q = S[1];
  double D, D1, D2;
  SinhcDerivatives(p * p + q * q, &D, &D1, &D2);
  const double ea = std::exp(a);
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity(), G = *g;
  Eigen::Matrix2d B, Bp, Bq;
  B << p, q, q, -p;
  Bp << 1, 0, 0, -1;
  Bq << 0, 1, 1, 0;
  const Eigen::Matrix2d gp = ea * (p * D * I + 2 * p * D1 * B + D * Bp);
  const Eigen::Matrix2d gq = ea * (q * D * I + 2 * q * D1 * B + D * Bq);
  const Eigen::Matrix2d gpp = ea * ((D + 2 * p * p * D1) * I + (2 * D1 + 4 * p * p * D2) * B + 4 * p * D1 * Bp);
  const Eigen::Matrix2d gqq = ea * ((D + 2 * q * q * D1) * I + (2 * D1 + 4 * q * q * D2) * B + 4 * q * D1 * Bq);
  const Eigen::Matrix2d gpq = ea * (2 * p * q * D1 * I + 4 * p * q * D2 * B + 2 * p * D1 * Bq + 2 * q * D1 * Bp);
  // First and second derivatives of (a, p, q) along lambda; d2S index: 00, 01, 11.
  double xa[2], xp[2], xq[2];
  for (int k = 0; k < 2; ++k) {
    xa[k] = 0.5 * (dS[k][0] + dS[k][2]);
    xp[k] = 0.5 * (dS[k][0] - dS[k][2]);
    xq[k] = dS[k][1];
    (*dg)[static_cast<size_t>(k)] = xa[k] * G + xp[k] * gp + xq[k] * gq;
  }
  for (int k = 0; k < 2; ++k)
    for (int l = k; l < 2; ++l) {
      const double* s2 = d2S[k + l];
      const double aa = 0.5 * (s2[0] + s2[2]), pp = 0.5 * (s2[0] - s2[2]), qq = s2[1];
      const Eigen::Matrix2d h = xa[k] * xa[l] * G + (xa[k] * xp[l] + xp[k] * xa[l]) * gp +
                                (xa[k] * xq[l] + xq[k] * xa[l]) * gq + xp[k] * xp[l] * gpp +
                                (xp[k] * xq[l] + xq[k] * xp[l]) * gpq + xq[k] * xq[l] * gqq + aa * G + pp * gp +
                                qq * gq;
      (*d2g)[static_cast<size_t>(k)][static_cast<size_t>(l)] = h;
      (*d2g)[static_cast<size_t>(l)][static_cast<size_t>(k)] = h;
    }
}

double SampledMetric::DoSquaredSpeed(const Eigen::VectorXd& lambda, const Eigen::VectorXd& velocity) const {
  if (dimension() != 2) {
    // sum_i e^mu_i (V^T v)_i^2: terms of one sign.
    double S[kMaxComponents];
    Interpolate(lambda, S, nullptr);
    const LogEigen e(S, dimension());
    return (e.mu.array().exp() * (e.V.transpose() * velocity).array().square()).sum();
  }
  double S[3];
  Interpolate(lambda, S, nullptr);
  const Eigen::Matrix2d g = Exp(LogSplit(S));
  const Eigen::Vector2d v = velocity;
  return v.dot(g * v);
}

std::vector<Eigen::MatrixXd> SampleNodes(const Metric& metric, const GridAxes& grid) {
  std::vector<Eigen::MatrixXd> out(static_cast<size_t>(grid.num_points()));
  for (int64_t i = 0; i < grid.num_points(); ++i) out[static_cast<size_t>(i)] = metric.G(grid.Point(i));
  return out;
}

}  // namespace taskgeo::geometry
