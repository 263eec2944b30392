#include "taskgeo/geometry/field_smoothing.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"

namespace taskgeo::geometry {

bool MetricSmoothingOptions::IsValid(std::string* why) const {
  if (!(sigma >= 0) || !std::isfinite(sigma) || !(truncate > 0) || !std::isfinite(truncate) ||
      !(relative_floor >= 0 && relative_floor < 1) || !(absolute_floor > 0)) {
    if (why)
      *why = "sigma must be finite and >= 0, truncate finite and > 0, relative_floor in [0, 1), absolute_floor > 0";
    return false;
  }
  return true;
}

namespace {

// The normalised kernel of s cells on an axis of m nodes. Its radius,
// floor(truncate s + 0.5), is kept in floating point (an int overflows for a
// sigma of 1e9 lambda units). A kernel wider than the mirror's period 2m is
// folded onto it: entry r sums the weights of every offset d = r (mod 2m),
// which the mirror sends to the same node, so a node's sum has at most 2m
// terms (returned as 2m entries, offsets -m .. m-1). Folding costs one
// exponential per offset; above kExactFoldOffsets offsets with s >= 1e4 m
// the folded weights are uniform, 1 / 2m, to better than 1e-7 relative (the
// Gaussian's Riemann sums over the residues agree to exp(-pi^2 s^2 / 2m^2);
// the truncation's step of exp(-truncate^2 / 2) changes them by at most
// 2 exp(-truncate^2 / 2) 2m / (s sqrt(2 pi)) of their mean).
constexpr double kExactFoldOffsets = 1e8;

std::vector<double> FoldedKernel(double s, double truncate, int64_t m) {
  const double radius = std::floor(truncate * s + 0.5);
  const int64_t period = 2 * m;
  std::vector<double> w;
  if (2 * radius + 1 <= double(period)) {
    const int64_t r = static_cast<int64_t>(radius);
    for (int64_t d = -r; d <= r; ++d) w.push_back(std::exp(-0.5 * double(d) * double(d) / (s * s)));
  } else if (2 * radius + 1 > kExactFoldOffsets && s >= 1e4 * double(m)) {
    w.assign(static_cast<size_t>(period), 1.0);
  } else {
    Require(2 * radius + 1 <= 1e9, "SmoothMetric: a kernel of " + FormatNumber(2 * radius + 1) + " offsets (sigma " +
                                       FormatNumber(s) + " cells on an axis of " + std::to_string(m) +
                                       " nodes) is too wide to fold");
    w.assign(static_cast<size_t>(period), 0.0);
    const int64_t r = static_cast<int64_t>(radius);
    // Entry k holds offset k - m (the centre at m, as above); offset d goes to ((d + m) mod 2m).
    for (int64_t d = -r; d <= r; ++d) {
      int64_t k = (d + m) % period;
      if (k < 0) k += period;
      w[static_cast<size_t>(k)] += std::exp(-0.5 * double(d) * double(d) / (s * s));
    }
  }
  double total = 0;
  for (double v : w) total += v;
  for (double& v : w) v /= total;
  return w;
}

}  // namespace

std::vector<Eigen::MatrixXd> SmoothMetric(const GridAxes& grid, const std::vector<Eigen::MatrixXd>& node_metrics,
                                          const MetricSmoothingOptions& o) {
  RequireValid(o, "metric smoothing options");
  const int64_t n = grid.num_points();
  Require(static_cast<int64_t>(node_metrics.size()) == n, "SmoothMetric: " + std::to_string(node_metrics.size()) +
                                                              " node metrics for a grid of " + std::to_string(n) +
                                                              " points");
  if (o.sigma == 0 || n == 0) return node_metrics;
  const int L = static_cast<int>(node_metrics.front().rows());

  const bool log = o.space == SmoothingSpace::kLog;
  // Step 1: S = log g (symmetric, eigenvalues floored) or g per node.
  std::vector<Eigen::MatrixXd> S(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    const Eigen::MatrixXd& g = node_metrics[static_cast<size_t>(i)];
    Require(g.rows() == L && g.cols() == L,
            "SmoothMetric: node metrics must all be " + std::to_string(L) + " x " + std::to_string(L));
    if (!log) {
      S[static_cast<size_t>(i)] = 0.5 * (g + g.transpose());
      continue;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (g + g.transpose()));
    Eigen::VectorXd ev = es.eigenvalues();
    const double floor = std::max(o.relative_floor * ev.maxCoeff(), o.absolute_floor);
    ev = ev.cwiseMax(floor).array().log().matrix();
    S[static_cast<size_t>(i)] = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
  }

  // Step 2: one separable pass per axis (stride of axis k in C order).
  const std::vector<int64_t> shape = grid.shape();
  int64_t stride = n;
  std::vector<Eigen::MatrixXd> pass(S.size());
  for (int k = 0; k < grid.dimension(); ++k) {
    const std::vector<double>& a = grid.axes[static_cast<size_t>(k)];
    const int64_t m = shape[static_cast<size_t>(k)];
    stride /= m;
    if (m < 2) continue;
    const double h = (a.back() - a.front()) / double(m - 1);
    for (int64_t j = 0; j < m; ++j)
      Require(std::abs(a[static_cast<size_t>(j)] - (a.front() + h * double(j))) <=
                  1e-9 * std::max(1.0, std::abs(a[static_cast<size_t>(j)])),
              "SmoothMetric: axis " + std::to_string(k) + " is not uniformly spaced");
    const double s = o.sigma / h;
    const std::vector<double> w = FoldedKernel(s, o.truncate, m);
    // Mirror index: ... 1 0 | 0 1 ... m-1 | m-1 m-2 ... (period 2m).
    auto mirror = [m](int64_t j) {
      const int64_t period = 2 * m;
      j %= period;
      if (j < 0) j += period;
      return j < m ? j : period - 1 - j;
    };
    // w[d + half] weighs the node d cells away (d in [-half, half]), or,
    // folded, the residue d mod 2m: either way a node's sum runs over w.
    const int64_t half = static_cast<int64_t>(w.size() / 2);
    for (int64_t i = 0; i < n; ++i) {
      const int64_t j = (i / stride) % m, base = i - j * stride;
      Eigen::MatrixXd acc = Eigen::MatrixXd::Zero(L, L);
      for (int64_t d = -half; d < static_cast<int64_t>(w.size()) - half; ++d)
        acc += w[static_cast<size_t>(d + half)] * S[static_cast<size_t>(base + mirror(j + d) * stride)];
      pass[static_cast<size_t>(i)] = acc;
    }
    S.swap(pass);
  }

  // Step 3: g = exp(S) per node.
  if (!log) return S;
  std::vector<Eigen::MatrixXd> out(S.size());
  for (size_t i = 0; i < S.size(); ++i) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (S[i] + S[i].transpose()));
    out[i] = es.eigenvectors() * es.eigenvalues().array().exp().matrix().asDiagonal() * es.eigenvectors().transpose();
  }
  return out;
}

std::shared_ptr<SampledMetric> SmoothedFieldMetric(const MetricField& field, const SampledMetricOptions& options,
                                                   double sigma, const std::string& of, const std::string& name) {
  Require(std::isfinite(sigma) && sigma >= 0, "smooth: sigma must be finite and >= 0, got " + std::to_string(sigma));
  Require(of == "linear" || of == "log" || of == "log-trace",
          "smooth_of must be linear, log or log-trace, got '" + of + "'");
  if (!(sigma > 0)) return SampledMetric::FromField(field, options, name);
  std::vector<Eigen::MatrixXd> nodes(static_cast<size_t>(field.num_points()));
  for (int64_t i = 0; i < field.num_points(); ++i) {
    const Eigen::MatrixXd g = field.Metric(i);
    nodes[static_cast<size_t>(i)] =
        of == "log-trace" ? Eigen::MatrixXd(g.trace() * Eigen::MatrixXd::Identity(g.rows(), g.cols())) : g;
  }
  MetricSmoothingOptions mo;
  mo.sigma = sigma;
  mo.space = of == "linear" ? SmoothingSpace::kLinear : SmoothingSpace::kLog;
  return std::make_shared<SampledMetric>(field.grid, SmoothMetric(field.grid, nodes, mo), options,
                                         name + "-smoothed-" + of);
}

}  // namespace taskgeo::geometry
