#pragma once
// A metric sampled on a rectilinear 2-D grid (a MetricField, or any node
// values), interpolated smoothly with exact derivatives of the interpolant.
//
// Interpolation: log-Euclidean. At each node the metric's eigenvalues are
// floored (below), and S = log g (the matrix logarithm, symmetric) is stored;
// the three components of S are interpolated by piecewise bicubic Hermite
// patches and g(lambda) = exp(S(lambda)).
// Why this form:
//   - exp of a symmetric matrix is positive definite, so g is positive
//     definite everywhere by construction (no clipping, no sign flips);
//   - the grid-world metric spans > 12 orders of magnitude between
//     neighbouring nodes (SPEC 2); interpolating log g keeps each order of
//     magnitude its share of the cell instead of letting the largest node
//     dominate the whole cell, as interpolating g itself would;
//   - unlike log-Cholesky it does not depend on the ordering of the
//     coordinates, and unlike eigen-angle interpolation it has no branch cut
//     when eigenvalues cross. In 2-D, exp and its derivative are closed
//     forms (S = a I + B, B traceless: exp S = e^a (cosh r I + sinh(r)/r B)).
// The patches are C1 (the Christoffel symbols are continuous; the curvature
// jumps across cell edges). Nodal slopes are Steffen's (1990) monotone
// slopes, so along each axis S never overshoots its neighbouring nodes: the
// one-node-wide ridge of the grid world stays one cell wide and gets no
// spurious valley beside it. Cross derivatives are Steffen slopes of the
// axis-0 slopes along axis 1.
//
// Eigenvalue floor (the only change made to the data): each node's
// eigenvalues are raised to max(relative_floor * lambda_max, absolute_floor)
// before the logarithm. The default 1e-14 relative is ~64 ulps: eigenvalues
// below it are rounding noise of the field's own computation anyway.
#include <memory>
#include <string>
#include <vector>

#include "taskgeo/geometry/metric.h"
#include "taskgeo/geometry/metric_field.h"

namespace taskgeo::geometry {

struct SampledMetricOptions {
  double relative_floor = 1e-14;
  double absolute_floor = 1e-300;  // keeps log finite for an all-zero node
  bool IsValid(std::string* why) const;
};

class SampledMetric : public Metric {
 public:
  // node_metrics[i] is the metric at grid.Point(i) (C order).
  SampledMetric(GridAxes grid, const std::vector<Eigen::MatrixXd>& node_metrics, SampledMetricOptions options = {},
                std::string name = "sampled");
  // The symmetric part of a field's friction.
  static std::shared_ptr<SampledMetric> FromField(const MetricField& field, SampledMetricOptions options = {},
                                                  std::string name = "sampled");
  // LoadMetricField(npy_path), then FromField.
  static std::shared_ptr<SampledMetric> Load(const std::string& npy_path, SampledMetricOptions options = {});

  std::string name() const override { return name_; }
  const GridAxes& grid() const { return grid_; }
  // Nodes where at least one eigenvalue was raised to the floor.
  int64_t floored_nodes() const { return floored_nodes_; }

 protected:
  void DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg) const override;
  // From the interpolated S alone, without Evaluate's dynamic matrices: the
  // lattice's edge quadrature calls it millions of times.
  double DoSquaredSpeed(const Eigen::VectorXd& lambda, const Eigen::VectorXd& velocity) const override;

 private:
  struct Node {
    double s[3], sx[3], sy[3], sxy[3];  // S_00, S_01, S_11 and their derivatives
  };
  // S(lambda) (components S_00, S_01, S_11) and, when dS is not null,
  // dS[k] = d S / d lambda_k.
  void Interpolate(const Eigen::VectorXd& lambda, double S[3], double (*dS)[3]) const;
  GridAxes grid_;
  std::vector<Node> nodes_;
  std::string name_;
  int64_t floored_nodes_ = 0;
  bool uniform_[2] = {false, false};
};

// The metric at every node of a grid, in C order: what SampledMetric takes.
std::vector<Eigen::MatrixXd> SampleNodes(const Metric& metric, const GridAxes& grid);

}  // namespace taskgeo::geometry
