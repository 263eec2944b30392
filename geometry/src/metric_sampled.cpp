#include "taskgeo/geometry/metric_sampled.h"

#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>

#include "taskgeo/core/error.h"

namespace taskgeo::geometry {

std::string ToString(SampledInterpolation interpolation) {
  switch (interpolation) {
    case SampledInterpolation::kMonotone: return "monotone";
    case SampledInterpolation::kSpline: return "spline";
  }
  return "unknown";
}

SampledInterpolation SampledInterpolationFromString(const std::string& name) {
  if (name == "monotone") return SampledInterpolation::kMonotone;
  if (name == "spline") return SampledInterpolation::kSpline;
  throw Error("unknown interpolation '" + name + "' (expected monotone or spline)");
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
  Require(grid.dimension() == 2, "sampled metric: only 2-D grids are supported, got dimension " +
                                     std::to_string(grid.dimension()));
  Domain d{Eigen::VectorXd(2), Eigen::VectorXd(2), false};
  for (int k = 0; k < 2; ++k) {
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

SampledMetric::SampledMetric(GridAxes grid, const std::vector<Eigen::MatrixXd>& node_metrics,
                             SampledMetricOptions options, std::string name)
    : Metric(GridDomain(grid)), grid_(std::move(grid)), name_(std::move(name)), interpolation_(options.interpolation) {
  std::string why;
  Require(options.IsValid(&why), "sampled metric options: " + why);
  const auto& ax = grid_.axes[0];
  const auto& ay = grid_.axes[1];
  const size_t nx = ax.size(), ny = ay.size();
  Require(node_metrics.size() == nx * ny, "sampled metric: " + std::to_string(node_metrics.size()) +
                                              " node metrics for a grid of " + std::to_string(nx * ny) + " points");
  uniform_[0] = IsUniform(ax);
  uniform_[1] = IsUniform(ay);
  nodes_.resize(nx * ny);
  for (size_t i = 0; i < nodes_.size(); ++i) {
    const Eigen::MatrixXd& m = node_metrics[i];
    Require(m.rows() == 2 && m.cols() == 2 && m.allFinite(),
            "sampled metric: the metric at node " + std::to_string(i) + " is not a finite 2 x 2 matrix");
    const Eigen::Matrix2d g = 0.5 * (m + m.transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(g);
    Eigen::Vector2d values = eig.eigenvalues();
    const double floor = std::max(options.relative_floor * std::max(0.0, values.maxCoeff()), options.absolute_floor);
    if (values.minCoeff() < floor) ++floored_nodes_;
    values = values.cwiseMax(floor);
    const Eigen::Matrix2d S = eig.eigenvectors() * values.array().log().matrix().asDiagonal() * eig.eigenvectors().transpose();
    nodes_[i].s[0] = S(0, 0);
    nodes_[i].s[1] = S(0, 1);
    nodes_[i].s[2] = S(1, 1);
  }
  auto at = [&](size_t i, size_t j) -> Node& { return nodes_[i * ny + j]; };
  if (interpolation_ == SampledInterpolation::kSpline) {
    // Columns: (component c, line) pairs, all splined at once per axis.
    const SplineSlopes along_x(ax), along_y(ay);
    Eigen::MatrixXd Y(nx, 3 * ny);
    for (size_t i = 0; i < nx; ++i)
      for (size_t j = 0; j < ny; ++j)
        for (int c = 0; c < 3; ++c) Y(i, c * ny + j) = at(i, j).s[c];
    const Eigen::MatrixXd DX = along_x.Slopes(Y);
    Eigen::MatrixXd Z(ny, 6 * nx);  // values then x-slopes, along y
    for (size_t i = 0; i < nx; ++i)
      for (size_t j = 0; j < ny; ++j)
        for (int c = 0; c < 3; ++c) {
          Z(j, c * nx + i) = at(i, j).s[c];
          Z(j, (3 + c) * nx + i) = DX(i, c * ny + j);
        }
    const Eigen::MatrixXd DY = along_y.Slopes(Z);
    for (size_t i = 0; i < nx; ++i)
      for (size_t j = 0; j < ny; ++j)
        for (int c = 0; c < 3; ++c) {
          at(i, j).sx[c] = DX(i, c * ny + j);
          at(i, j).sy[c] = DY(j, c * nx + i);
          at(i, j).sxy[c] = DY(j, (3 + c) * nx + i);
        }
    return;
  }
  std::vector<double> line;
  for (int c = 0; c < 3; ++c) {
    for (size_t j = 0; j < ny; ++j) {
      line.resize(nx);
      for (size_t i = 0; i < nx; ++i) line[i] = at(i, j).s[c];
      const auto d = SteffenSlopes(ax, line);
      for (size_t i = 0; i < nx; ++i) at(i, j).sx[c] = d[i];
    }
    for (size_t i = 0; i < nx; ++i) {
      line.resize(ny);
      for (size_t j = 0; j < ny; ++j) line[j] = at(i, j).s[c];
      const auto dy = SteffenSlopes(ay, line);
      for (size_t j = 0; j < ny; ++j) line[j] = at(i, j).sx[c];
      const auto dxy = SteffenSlopes(ay, line);
      for (size_t j = 0; j < ny; ++j) {
        at(i, j).sy[c] = dy[j];
        at(i, j).sxy[c] = dxy[j];
      }
    }
  }
}

std::shared_ptr<SampledMetric> SampledMetric::FromField(const MetricField& field, SampledMetricOptions options,
                                                        std::string name) {
  std::vector<Eigen::MatrixXd> metrics(static_cast<size_t>(field.num_points()));
  for (int64_t i = 0; i < field.num_points(); ++i) metrics[static_cast<size_t>(i)] = field.Metric(i);
  return std::make_shared<SampledMetric>(field.grid, metrics, options, std::move(name));
}

std::shared_ptr<SampledMetric> SampledMetric::Load(const std::string& npy_path, SampledMetricOptions options) {
  return FromField(LoadMetricField(npy_path), options, npy_path);
}

void SampledMetric::Interpolate(const Eigen::VectorXd& lambda, double S[3], double (*dS)[3], double (*d2S)[3]) const {
  const auto& ax = grid_.axes[0];
  const auto& ay = grid_.axes[1];
  const size_t ny = ay.size();
  const size_t i = Cell(ax, uniform_[0], lambda[0]), j = Cell(ay, uniform_[1], lambda[1]);
  const double hx = ax[i + 1] - ax[i], hy = ay[j + 1] - ay[j];
  const double u = (lambda[0] - ax[i]) / hx, v = (lambda[1] - ay[j]) / hy;
  // Hermite basis: H (values), K (slopes), and their first and second derivatives.
  const double Hu[2] = {1 - u * u * (3 - 2 * u), u * u * (3 - 2 * u)};
  const double Ku[2] = {u * (1 - u) * (1 - u), u * u * (u - 1)};
  const double dHu[2] = {6 * u * (u - 1), 6 * u * (1 - u)};
  const double dKu[2] = {(1 - u) * (1 - 3 * u), u * (3 * u - 2)};
  const double ddHu[2] = {12 * u - 6, 6 - 12 * u};
  const double ddKu[2] = {6 * u - 4, 6 * u - 2};
  const double Hv[2] = {1 - v * v * (3 - 2 * v), v * v * (3 - 2 * v)};
  const double Kv[2] = {v * (1 - v) * (1 - v), v * v * (v - 1)};
  const double dHv[2] = {6 * v * (v - 1), 6 * v * (1 - v)};
  const double dKv[2] = {(1 - v) * (1 - 3 * v), v * (3 * v - 2)};
  const double ddHv[2] = {12 * v - 6, 6 - 12 * v};
  const double ddKv[2] = {6 * v - 4, 6 * v - 2};
  for (int c = 0; c < 3; ++c) S[c] = 0;
  if (dS)
    for (int c = 0; c < 3; ++c) dS[0][c] = dS[1][c] = 0;
  if (d2S)
    for (int c = 0; c < 3; ++c) d2S[0][c] = d2S[1][c] = d2S[2][c] = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      const Node& n = nodes_[(i + static_cast<size_t>(a)) * ny + j + static_cast<size_t>(b)];
      for (int c = 0; c < 3; ++c) {
        const double f = n.s[c], fx = hx * n.sx[c], fy = hy * n.sy[c], fxy = hx * hy * n.sxy[c];
        S[c] += f * Hu[a] * Hv[b] + fx * Ku[a] * Hv[b] + fy * Hu[a] * Kv[b] + fxy * Ku[a] * Kv[b];
        if (!dS) continue;
        dS[0][c] += (f * dHu[a] * Hv[b] + fx * dKu[a] * Hv[b] + fy * dHu[a] * Kv[b] + fxy * dKu[a] * Kv[b]) / hx;
        dS[1][c] += (f * Hu[a] * dHv[b] + fx * Ku[a] * dHv[b] + fy * Hu[a] * dKv[b] + fxy * Ku[a] * dKv[b]) / hy;
        if (!d2S) continue;
        d2S[0][c] += (f * ddHu[a] * Hv[b] + fx * ddKu[a] * Hv[b] + fy * ddHu[a] * Kv[b] + fxy * ddKu[a] * Kv[b]) / (hx * hx);
        d2S[1][c] += (f * dHu[a] * dHv[b] + fx * dKu[a] * dHv[b] + fy * dHu[a] * dKv[b] + fxy * dKu[a] * dKv[b]) / (hx * hy);
        d2S[2][c] += (f * Hu[a] * ddHv[b] + fx * Ku[a] * ddHv[b] + fy * Hu[a] * ddKv[b] + fxy * Ku[a] * ddKv[b]) / (hy * hy);
      }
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

}  // namespace

void SampledMetric::DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g,
                               std::vector<Eigen::MatrixXd>* dg) const {
  double S[3], dS[2][3];
  Interpolate(lambda, S, dg ? dS : nullptr);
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

void SampledMetric::DoEvaluateSecond(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg,
                                     std::vector<std::vector<Eigen::MatrixXd>>* d2g) const {
  // g = e^a (C(rho) I + D(rho) B), B = [[p, q], [q, -p]], rho = p^2 + q^2, with
  // (a, p, q) linear in S: dg_k = sum_x g_x x_k and
  // d2g_kl = sum_{x,y} g_xy x_k y_l + sum_x g_x x_kl, x, y in {a, p, q}.
  // The monotone patches keep the base class's forward differences of dg
  // (see the header).
  if (interpolation_ == SampledInterpolation::kMonotone) {
    Metric::DoEvaluateSecond(lambda, g, dg, d2g);
    return;
  }
  double S[3], dS[2][3], d2S[3][3];
  Interpolate(lambda, S, dS, d2S);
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
      const Eigen::Matrix2d h =
          xa[k] * xa[l] * G + (xa[k] * xp[l] + xp[k] * xa[l]) * gp + (xa[k] * xq[l] + xq[k] * xa[l]) * gq +
          xp[k] * xp[l] * gpp + (xp[k] * xq[l] + xq[k] * xp[l]) * gpq + xq[k] * xq[l] * gqq + aa * G + pp * gp + qq * gq;
      (*d2g)[static_cast<size_t>(k)][static_cast<size_t>(l)] = h;
      (*d2g)[static_cast<size_t>(l)][static_cast<size_t>(k)] = h;
    }
}

double SampledMetric::DoSquaredSpeed(const Eigen::VectorXd& lambda, const Eigen::VectorXd& velocity) const {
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
