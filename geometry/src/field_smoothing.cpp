#include "taskgeo/geometry/field_smoothing.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "taskgeo/core/error.h"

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
    const int radius = static_cast<int>(o.truncate * s + 0.5);
    std::vector<double> w(static_cast<size_t>(2 * radius + 1));
    for (int d = -radius; d <= radius; ++d) w[static_cast<size_t>(d + radius)] = std::exp(-0.5 * d * d / (s * s));
    double total = 0;
    for (double v : w) total += v;
    for (double& v : w) v /= total;
    // Mirror index: ... 1 0 | 0 1 ... m-1 | m-1 m-2 ... (repeated for kernels wider than the axis).
    auto mirror = [m](int64_t j) {
      const int64_t period = 2 * m;
      j %= period;
      if (j < 0) j += period;
      return j < m ? j : period - 1 - j;
    };
    for (int64_t i = 0; i < n; ++i) {
      const int64_t j = (i / stride) % m, base = i - j * stride;
      Eigen::MatrixXd acc = Eigen::MatrixXd::Zero(L, L);
      for (int d = -radius; d <= radius; ++d)
        acc += w[static_cast<size_t>(d + radius)] * S[static_cast<size_t>(base + mirror(j + d) * stride)];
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
