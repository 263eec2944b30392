#pragma once
// Gaussian smoothing of a metric sampled on a uniform rectilinear grid, in
// one of two spaces:
//   kLog:    S = log g at every node (eigenvalues floored as in SampledMetric),
//            each component of S convolved, g_smooth = exp(S_smooth). The
//            filter acts on orders of magnitude, as the paper's Figure 1 does
//            on log Tr zeta: a one-node wall of 1e3 among 1e-3 becomes a
//            geometric mean, i.e. mostly disappears.
//   kLinear: each component of g convolved: a one-node wall spreads into a
//            band sigma wide, of height ~ wall * h / (sigma sqrt(2 pi)).
// Both give a metric: exp of a symmetric matrix is positive definite, and a
// convex combination of positive semi-definite matrices is one.
//
// The kernel is scipy.ndimage.gaussian_filter1d's (the paper's "Gaussian
// filter", sigma converted to cells, s = sigma / h): weights exp(-k^2 / (2 s^2))
// for |k| <= floor(truncate * s + 0.5), normalised to sum 1, with mirror
// boundaries (d c b a | a b c d | d c b a). sigma = 0 returns the input.
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_sampled.h"

namespace taskgeo::geometry {

enum class SmoothingSpace { kLog, kLinear };

struct MetricSmoothingOptions {
  double sigma = 0.1;  // lambda units (the paper's sigma = 0.1)
  SmoothingSpace space = SmoothingSpace::kLog;
  double truncate = 4.0;          // kernel radius in standard deviations (scipy's default)
  double relative_floor = 1e-14;  // kLog: eigenvalue floor before the log, as SampledMetric's
  double absolute_floor = 1e-300;
  bool IsValid(std::string* why) const;
};

// node_metrics[i] is the metric at grid.Point(i) (C order, symmetric L x L).
// Throws taskgeo::Error for a non-uniform axis or sizes that do not match.
std::vector<Eigen::MatrixXd> SmoothMetric(const GridAxes& grid, const std::vector<Eigen::MatrixXd>& node_metrics,
                                          const MetricSmoothingOptions& options = {});

// A field's metric as a SampledMetric, Gaussian-smoothed first when
// sigma > 0 (then named name + "-smoothed-" + of): `of` is "linear" (g
// itself), "log" (the matrix log g, then exp) or "log-trace" (log Tr g: the
// isotropic metric (Tr g) I). What `--smooth SIGMA --smooth-of OF` makes.
// Throws taskgeo::Error naming a bad sigma or `of`.
std::shared_ptr<SampledMetric> SmoothedFieldMetric(const MetricField& field, const SampledMetricOptions& options,
                                                   double sigma, const std::string& of, const std::string& name);

}  // namespace taskgeo::geometry
