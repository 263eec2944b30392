// The grid world's sampled metric (SPEC 2): 7 x 7, alpha = 0.2, the exact
// field on a 41 x 41 grid over [-1, 1]^2, from (0.0, 0.8) to (0.8, 0.0).
// The nodes on lambda_1 = lambda_2 > 0 carry the ridge (up to ~1e16), so
// the interpolated field has a one-cell-wide wall across which g changes
// by ~e^40: see docs/solvers.md for what each solver does with it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/solvers/registry.h"

namespace {

using namespace taskgeo;

const geometry::SampledMetric& GridWorldField() {
  static const std::shared_ptr<geometry::SampledMetric> metric = [] {
    geometry::MetricFieldOptions o;
    o.progress = false;
    o.threads = 2;
    const geometry::MetricField field =
        geometry::SampleMetricField(mdp::GridWorld(), geometry::GridAxes::Uniform(2, -1.0, 1.0, 41), o);
    return geometry::SampledMetric::FromField(field);
  }();
  return *metric;
}

const Eigen::Vector2d kFrom(0.0, 0.8), kTo(0.8, 0.0);

solvers::GeodesicResult Lattice(int stencil) {
  solvers::GeodesicOptions o;
  o.lattice.axes = GridWorldField().grid().axes;
  o.lattice.stencil = stencil;
  return solvers::MakeSolver("lattice", o)->Solve(GridWorldField(), kFrom, kTo);
}

// Where the path crosses lambda_1 = lambda_2.
Eigen::Vector2d Crossing(const geometry::Path& p) {
  for (int k = 1; k < p.size(); ++k) {
    const double a = p.points(k - 1, 0) - p.points(k - 1, 1), b = p.points(k, 0) - p.points(k, 1);
    if (a * b <= 0 && a != b) {
      const double s = a / (a - b);
      return ((1 - s) * p.points.row(k - 1) + s * p.points.row(k)).transpose();
    }
  }
  return Eigen::Vector2d::Constant(NAN);
}

TEST(GridWorldField, LatticeStencilsAgreeAndCrossTheRidgeCellOnItsAntiDiagonal) {
  const auto r16 = Lattice(16), r32 = Lattice(32);
  const Eigen::Vector2d c = Crossing(r16.path);
  std::printf("lattice 16: %.10f, 32: %.10f, crossing (%.4f, %.4f)\n", r16.summary.length, r32.summary.length, c[0], c[1]);
  // In the triangles the metric is rank one (g depends on the coordinate
  // of the visited corner only), so any monotone route costs the same and
  // the stencil's angular error all but vanishes.
  EXPECT_NEAR(r32.summary.length / r16.summary.length, 1.0, 1e-3);
  // The route crosses the diagonal inside a diagonal cell, away from its
  // ridge nodes (0.05 apart): at a cell centre.
  const double node = std::round(c[0] / 0.05) * 0.05;
  EXPECT_GT(std::abs(c[0] - node), 0.01);
  EXPECT_NEAR(c[0], c[1], 1e-12);
}

TEST(GridWorldField, UnconvergedSolvesAreReportedNotReturned) {
  // Relaxation from the lattice route does not reach its stationarity
  // tolerance across the wall within 200 iterations: it must throw.
  const auto route = Lattice(16);
  solvers::GeodesicOptions o;
  o.relaxation.max_iterations = 200;
  EXPECT_THROW(solvers::MakeSolver("relax", o)->Solve(GridWorldField(), kFrom, kTo, &route.path), Error);
  EXPECT_THROW(GridWorldField().G(Eigen::Vector2d(1.2, 0.0)), Error);
  EXPECT_THROW(solvers::MakeSolver("lattice", o)->Solve(GridWorldField(), kFrom, Eigen::Vector2d(1.5, 0.0)), Error);
}

}  // namespace
