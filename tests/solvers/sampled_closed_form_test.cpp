// Geodesics on sampled fields whose length is known in closed form: the path
// a metric field takes from its friction samples (MetricField::Metric, then
// SampledMetric's interpolation) to the solvers, checked against a number that
// no solver computes, so that a factor in g changes the result (the solvers
// compared with one another share it).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taskgeo/geometry/metric.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/solvers/registry.h"

namespace {

using namespace taskgeo;

// A field over the grid whose friction at each node is zeta(lambda); only the
// friction matters to the sampled metric.
geometry::MetricField FieldOf(geometry::GridAxes grid, const std::function<Eigen::Matrix2d(double, double)>& zeta) {
  geometry::MetricField f;
  f.grid = std::move(grid);
  const int64_t n = f.grid.num_points();
  f.gain = Eigen::VectorXd::Zero(n);
  f.feature_mean = Eigen::MatrixXd::Zero(n, 2);
  f.zeta.resize(n, 4);
  f.accuracy = f.condition = f.residual = Eigen::VectorXd::Zero(n);
  for (int64_t i = 0; i < n; ++i) {
    const Eigen::Vector2d p = f.grid.Point(i);
    const Eigen::Matrix2d z = zeta(p[0], p[1]);
    f.zeta.row(i) << z(0, 0), z(0, 1), z(1, 0), z(1, 1);
  }
  return f;
}

TEST(SampledClosedForm, ConstantFieldLengthIsTheNormOfTheStep) {
  // zeta = [[4, 1], [0.2, 1]]: the metric is its symmetric part [[4, 0.6], [0.6, 1]],
  // constant, so the geodesic is the straight line and L = sqrt(d^T g d).
  Eigen::Matrix2d zeta;
  zeta << 4, 1, 0.2, 1;
  const auto field = geometry::SampledMetric::FromField(
      FieldOf(geometry::GridAxes::Uniform(2, -1.0, 1.0, 9), [&](double, double) { return zeta; }));
  const Eigen::Vector2d a(-0.7, 0.4), b(0.8, -0.5), d = b - a;
  Eigen::Matrix2d g;
  g << 4, 0.6, 0.6, 1;
  const double exact = std::sqrt(d.dot(g * d));
  for (const char* name : {"shooting", "relax", "spectral", "auto"}) {
    const solvers::GeodesicResult r = solvers::MakeSolver(name)->Solve(*field, a, b);
    std::printf("constant field, %-8s length %.15f exact %.15f rel %.1e\n", name, r.summary.length, exact,
                r.summary.length / exact - 1);
    EXPECT_TRUE(r.summary.tolerance_met) << name;
    // Measured worst 2e-15 (a constant metric interpolates exactly): 1e-13.
    EXPECT_NEAR(r.summary.length / exact, 1.0, 1e-13) << name;
  }
}

TEST(SampledClosedForm, SampledHalfPlaneLengthIsThePoincareDistance) {
  // zeta = I / y^2 sampled on a 61 x 81 grid over [-1.5, 1.5] x [0.4, 2.0]; the
  // geodesic from p to q is a half-circle centred on y = 0 that stays inside
  // (top y = 1.63). The length carries the interpolation error of the
  // sampled metric: measured -2.7e-9 (shooting), -2.3e-9 (relax, spectral);
  // the bound is 10x that.
  std::vector<double> x(61), y(81);
  for (int i = 0; i < 61; ++i) x[static_cast<size_t>(i)] = -1.5 + 3.0 * i / 60;
  for (int i = 0; i < 81; ++i) y[static_cast<size_t>(i)] = 0.4 + 1.6 * i / 80;
  geometry::SampledMetricOptions so;
  so.interpolation = geometry::SampledInterpolation::kSpline;
  const auto field = geometry::SampledMetric::FromField(
      FieldOf(geometry::GridAxes{{x, y}}, [](double, double v) { return Eigen::Matrix2d::Identity() / (v * v); }), so);
  const Eigen::Vector2d p(-1.0, 0.5), q(1.2, 1.5);
  const double exact = geometry::PoincareDistance(p, q);
  for (const char* name : {"shooting", "relax", "spectral"}) {
    const solvers::GeodesicResult r = solvers::MakeSolver(name)->Solve(*field, p, q);
    std::printf("sampled half-plane, %-8s length %.15f exact %.15f rel %.1e\n", name, r.summary.length, exact,
                r.summary.length / exact - 1);
    EXPECT_TRUE(r.summary.tolerance_met) << name;
    EXPECT_NEAR(r.summary.length / exact, 1.0, 3e-8) << name;
  }
}

}  // namespace
