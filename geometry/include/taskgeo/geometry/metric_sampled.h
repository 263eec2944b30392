#pragma once
// A metric sampled on a rectilinear grid of dimension D = 1 to 4 (a
// MetricField, or any node values), interpolated smoothly with exact
// derivatives of the interpolant.
//
// Interpolation: log-Euclidean. At each node the metric's eigenvalues are
// floored (below), and S = log g (the matrix logarithm, symmetric) is stored;
// the D (D + 1) / 2 components of S are interpolated by tensor-product cubic
// Hermite patches (bicubic in 2-D, tricubic in 3-D; the nodal data of a
// patch are S and its mixed derivatives along every subset of the axes, 2^D
// per node) and g(lambda) = exp(S(lambda)).
// Why this form:
//   - exp of a symmetric matrix is positive definite, so g is positive
//     definite everywhere by construction (no clipping, no sign flips);
//   - the grid-world metric spans > 12 orders of magnitude between
//     neighbouring nodes (definitions §2); interpolating log g keeps each order of
//     magnitude its share of the cell instead of letting the largest node
//     dominate the whole cell, as interpolating g itself would;
//   - unlike log-Cholesky it does not depend on the ordering of the
//     coordinates, and unlike eigen-angle interpolation it has no branch cut
//     when eigenvalues cross. In 2-D, exp and its derivative are closed
//     forms (S = a I + B, B traceless: exp S = e^a (cosh r I + sinh(r)/r B));
//     in other dimensions exp comes from S's eigen-decomposition and its
//     derivative from the divided differences of exp (Daleckii-Krein).
// Three choices of nodal slopes (SampledInterpolation):
//   - kLimited (default): the spline's slopes (below) where the data are
//     smooth; where they are not (the second differences of the secants
//     about a node differ by more than a factor 4: a wall, a kink) or beside
//     a plateau, the slope is limited after Hyman (1983): clipped to
//     [0, 3 min |s|] with the secants' sign where the data are monotone
//     (both neighbouring cubics then are), |d| <= 3 min |s| at an extremum.
//     On a smooth field it is the spline (C2, smoothness() 2 when nothing
//     was limited); next to a wall it does not ring (a field that jumps from
//     I to 1e12 I is exactly I in the cells whose nodes are I). Where a
//     slope was limited the patches are C1 there (smoothness() 1).
//   - kMonotone: Steffen's (1990) monotone slopes, so along each
//     axis S never overshoots its neighbouring nodes: the one-node-wide
//     ridge of the grid world stays one cell wide and gets no spurious
//     valley beside it. Cross derivatives are Steffen slopes of the axis-0
//     slopes along axis 1 (in D dimensions: the derivative along a set of
//     axes is the Steffen slope, along the highest of them, of the
//     derivative along the rest). The patches are only C1: the Christoffel symbols
//     are continuous but have kinks at every cell edge, and the curvature
//     jumps there.
//   - kSpline: the tensor-product cubic spline of S (not-a-knot ends):
//     C2, so the Christoffel symbols are C1 and the geodesic equation has a
//     Lipschitz Jacobian, what an ODE integrator and Newton's method on the
//     shooting map need; error O(h^4) on a smooth metric. It may overshoot
//     next to a wall (a sampled ridge rings), so it suits smooth fields.
//     Slopes: the spline's along axis 0 and along axis 1, and the axis-1
//     spline slopes of the axis-0 slopes (the bicubic Hermite patch with
//     these nodal data is the tensor-product spline; the same per subset of
//     axes in D dimensions).
// d^2 g: in closed form for the 2-D C2 patches (the spline, and the limited
// spline where nothing was limited; EvaluateSecond costs one evaluation);
// the C1 patches, and every other dimension, keep Metric's forward differences of
// dg (D + 1 evaluations): with the closed form, whose d^2 g jumps at every cell
// edge, relaxation's Newton iteration on the 101 x 101 grid-world field
// took 50 steps instead of 23 (docs/solvers.md).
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

enum class SampledInterpolation { kMonotone, kSpline, kLimited };
// Spellings: "limited", "monotone", "spline".
const SpellingTable<SampledInterpolation>& Spellings(SampledInterpolation);

struct SampledMetricOptions {
  SampledInterpolation interpolation = SampledInterpolation::kLimited;
  double relative_floor = 1e-14;
  double absolute_floor = 1e-300;  // keeps log finite for an all-zero node
  bool IsValid(std::string* why) const;
};

class SampledMetric : public Metric {
 public:
  // node_metrics[i] is the metric at grid.Point(i) (C order).
  SampledMetric(GridAxes grid, const std::vector<Eigen::MatrixXd>& node_metrics, SampledMetricOptions options = {},
                std::string name = "sampled");
  // The symmetric part of a field's friction. A failed point of the field
  // (PointStatus::kFailed) is unknown, never a number: with the monotone
  // interpolation every cell whose patch depends on it (the cells within
  // one cell of the point, as each nodal slope reads the neighbouring
  // nodes) refuses evaluation with an Error naming the point and its
  // reason; the spline couples whole lines, so a field with a failed point
  // is refused for it.
  static std::shared_ptr<SampledMetric> FromField(const MetricField& field, SampledMetricOptions options = {},
                                                  std::string name = "sampled");
  // LoadMetricField(npy_path), then FromField.
  static std::shared_ptr<SampledMetric> Load(const std::string& npy_path, SampledMetricOptions options = {});

  std::string name() const override { return name_; }
  const GridAxes& grid() const { return grid_; }
  SampledInterpolation interpolation() const { return interpolation_; }
  // 2 for the spline, and for the limited spline where the limiter changed
  // no slope (then it is the spline); 1 otherwise.
  int smoothness() const override {
    return interpolation_ == SampledInterpolation::kMonotone || limited_slopes_ > 0 ? 1 : 2;
  }
  // The interpolant's name (ToString(interpolation())).
  std::string interpolant() const override { return ToString(interpolation_); }
  // kLimited: the nodal slopes (per component and subset of axes) the limiter changed.
  int64_t limited_slopes() const { return limited_slopes_; }
  // Nodes where at least one eigenvalue was raised to the floor.
  int64_t floored_nodes() const { return floored_nodes_; }
  // Cells refused for depending on a failed point of the field.
  int64_t unknown_cells() const;

 protected:
  void DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg) const override;
  // From the interpolated S alone, without Evaluate's dynamic matrices: the
  // lattice's edge quadrature calls it millions of times.
  double DoSquaredSpeed(const Eigen::VectorXd& lambda, const Eigen::VectorXd& velocity) const override;
  void DoEvaluateSecond(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg,
                        std::vector<std::vector<Eigen::MatrixXd>>* d2g) const override;

 public:
  static constexpr int kMaxDimension = 4;

 private:
  static constexpr int kMaxComponents = kMaxDimension * (kMaxDimension + 1) / 2;
  // S(lambda): its M = D (D + 1) / 2 components, the upper triangle row by
  // row (2-D: S_00, S_01, S_11); when dS is not null, dS[k M + c] = d S_c /
  // d lambda_k, and when d2S is not null too, d2S[p M + c] = d^2 S_c /
  // d lambda_k d lambda_l, p the pair (k <= l) in the same row-by-row order.
  void Interpolate(const Eigen::VectorXd& lambda, double* S, double* dS, double* d2S = nullptr) const;
  // Marks the cells whose patches depend on the given failed nodes.
  void MarkUnknown(const std::vector<int64_t>& failed_nodes, const std::vector<std::string>& reasons);
  // Throws Error when lambda lies in a cell marked unknown.
  void RequireKnownCell(const Eigen::VectorXd& lambda) const;
  template <int D>
  void InterpolateIn(const Eigen::VectorXd& lambda, double* S, double* dS, double* d2S) const;
  GridAxes grid_;
  int components_ = 0, subsets_ = 0;
  // Per node, per subset of axes (bit k: axis k), the mixed derivative of
  // every component of S along those axes: [node][subset][component].
  std::vector<double> data_;
  std::string name_;
  SampledInterpolation interpolation_;
  int64_t floored_nodes_ = 0, limited_slopes_ = 0;
  // Per cell (C order over the n_k - 1 cells of each axis): the failed node
  // it depends on, -1 for none; empty when the field had no failed point.
  std::vector<int64_t> unknown_cell_node_;
  std::vector<std::string> failure_reason_;  // per node, empty unless failed
  bool uniform_[kMaxDimension] = {false, false, false, false};
};

// The metric at every node of a grid, in C order: what SampledMetric takes.
std::vector<Eigen::MatrixXd> SampleNodes(const Metric& metric, const GridAxes& grid);

}  // namespace taskgeo::geometry
