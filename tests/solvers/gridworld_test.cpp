// The grid world's sampled metric (definitions §2): 7 x 7, alpha = 0.2, the exact
// field on a 41 x 41 grid over [-1, 1]^2, from (0.0, 0.8) to (0.8, 0.0).
// The nodes on lambda_1 = lambda_2 > 0 carry the ridge (up to ~1e16), so
// the interpolated field has a one-cell-wide wall across which g changes
// by ~e^40: see docs/solvers.md for what each solver does with it.
// Length numbers quoted in comments are on this field.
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

geometry::SampledMetricOptions Monotone() {
  geometry::SampledMetricOptions o;
  o.interpolation = geometry::SampledInterpolation::kMonotone;
  return o;
}

const geometry::SampledMetric& GridWorldField() {
  static const std::shared_ptr<geometry::SampledMetric> metric = [] {
    geometry::MetricFieldOptions o;
    o.progress = false;
    o.threads = 2;
    const geometry::MetricField field =
        geometry::SampleMetricField(mdp::GridWorld(), geometry::GridAxes::Uniform(2, -1.0, 1.0, 41), o);
    // The monotone patches: the numbers below (and docs/solvers.md's) are theirs.
    return geometry::SampledMetric::FromField(field, Monotone());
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
  std::printf("lattice 16: %.10f, 32: %.10f, crossing (%.4f, %.4f)\n", r16.summary.length, r32.summary.length, c[0],
              c[1]);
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

// The path's length by brute force: 4000 midpoints per segment of the
// returned curve, independent of every solver's quadrature.
double DenseLength(const geometry::Path& p, const geometry::Metric& metric = GridWorldField()) {
  const int per_segment = 4000;
  double length = 0;
  for (int k = 0; k + 1 < p.size(); ++k) {
    const double t0 = p.times[k], t1 = p.times[k + 1];
    for (int j = 0; j < per_segment; ++j) {
      const double t = t0 + (j + 0.5) / per_segment * (t1 - t0);
      const Eigen::VectorXd v = geometry::PathVelocity(p, t);
      length += std::sqrt(v.dot(metric.G(geometry::PathPoint(p, t)) * v)) * (t1 - t0) / per_segment;
    }
  }
  return length;
}

solvers::GeodesicResult Relax(const geometry::Path& start, int points = 129) {
  solvers::GeodesicOptions o;
  o.relaxation.points = points;
  return solvers::MakeSolver("relax", o)->Solve(GridWorldField(), kFrom, kTo, &start);
}

TEST(GridWorldField, RelaxationFromTheLatticeRouteConvergesBelowItAndIsHonest) {
  const auto route = Lattice(16);
  const auto r = Relax(route.path);
  std::printf("%s\n", r.summary.BriefReport().c_str());
  EXPECT_TRUE(r.summary.tolerance_met);
  EXPECT_LE(r.summary.residual, 1e-6);
  // A local refinement of the route: shorter, by less than the lattice's
  // metrication error can explain (a few per cent).
  EXPECT_LT(r.summary.length, route.summary.length);
  EXPECT_GT(r.summary.length, 0.95 * route.summary.length);
  // No segment jumps the wall: the length holds up under brute force.
  EXPECT_NEAR(DenseLength(r.path) / r.summary.length, 1.0, 1e-6);
  // Nearly constant speed: E >= L^2, and close to it.
  EXPECT_GE(r.summary.energy, r.summary.length * r.summary.length * (1 - 1e-9));
  EXPECT_LT(r.summary.energy, 1.01 * r.summary.length * r.summary.length);
  // It crosses at the pass, the centre of a diagonal cell.
  const Eigen::Vector2d c = Crossing(r.path);
  EXPECT_NEAR(c[0], 0.325, 1e-3);
}

TEST(GridWorldField, RelaxationLengthConvergesWithThePoints) {
  const auto route = Lattice(16);
  const double l129 = Relax(route.path, 129).summary.length, l257 = Relax(route.path, 257).summary.length,
               l513 = Relax(route.path, 513).summary.length;
  std::printf("relax N = 129: %.9f, 257: %.9f, 513: %.9f\n", l129, l257, l513);
  EXPECT_LT(l257, l129);
  EXPECT_LT(l513, l257);
  EXPECT_LT(l257 - l513, 0.5 * (l129 - l257));
}

TEST(GridWorldField, AWarmStartGoesStraightToNewton) {
  // A converged path resampled to twice the points is near stationary:
  // Levenberg-Marquardt only crawled there (its 500 iterations, 2.8 s);
  // Newton converges in a few steps, below the coarse path's energy.
  const auto coarse = Relax(Lattice(16).path, 129);
  const auto fine = Relax(coarse.path, 257);
  std::printf("%s\n", fine.summary.BriefReport().c_str());
  EXPECT_NE(fine.summary.message.find("Ceres skipped"), std::string::npos) << fine.summary.message;
  EXPECT_LE(fine.summary.iterations, 30);
  EXPECT_LE(fine.summary.residual, 1e-6);
  EXPECT_LT(fine.summary.length, coarse.summary.length);
  EXPECT_NEAR(DenseLength(fine.path) / fine.summary.length, 1.0, 1e-6);
}

TEST(GridWorldField, RefinementReportsWhatItCanAndRefusesWhatItCannot) {
  // Warm-started levels follow one local minimum, but here its length does
  // not settle at second order: it keeps falling by ~2e-5 per level up to
  // N = 8193 (the rank-one triangles leave it room to slide). A loose
  // tolerance is met with the change rate the levels show; 1e-5 is refused.
  const auto route = Lattice(16);
  solvers::GeodesicOptions o;
  o.relaxation.length_tolerance = 1e-3;
  const auto r = solvers::MakeSolver("relax", o)->Solve(GridWorldField(), kFrom, kTo, &route.path);
  std::printf("%s\n", r.summary.BriefReport().c_str());
  EXPECT_LE(r.summary.length_error, 1e-3);
  ASSERT_GE(r.summary.stages.size(), 3u);
  EXPECT_LT(r.summary.length, r.summary.stages.front().length);
  o.relaxation.length_tolerance = 1e-5;
  o.relaxation.max_points = 2049;
  try {
    solvers::MakeSolver("relax", o)->Solve(GridWorldField(), kFrom, kTo, &route.path);
    ADD_FAILURE() << "1e-5 is beyond what the levels show on this field";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not met within max_points"), std::string::npos) << e.what();
  }
}

TEST(GridWorldField, AFinerLatticeLeadsRelaxationToALowerLocalMinimum) {
  // Off the ridge the metric is rank one, so geodesics are not unique and
  // the energy has many local minima; relaxation finds the one next to its
  // start, and a finer lattice route starts it next to a lower one.
  solvers::GeodesicOptions o;
  o.lattice.resolution = 161;
  o.lattice.lower = Eigen::Vector2d(-1, -1);
  o.lattice.upper = Eigen::Vector2d(1, 1);
  const auto fine = solvers::MakeSolver("lattice", o)->Solve(GridWorldField(), kFrom, kTo);
  const auto from_fine = Relax(fine.path), from_coarse = Relax(Lattice(16).path);
  std::printf("relax from the 161^2 lattice %.9f, from the field's 41^2 grid %.9f\n", from_fine.summary.length,
              from_coarse.summary.length);
  EXPECT_TRUE(from_fine.summary.tolerance_met);
  EXPECT_LT(fine.summary.length, Lattice(16).summary.length);
  EXPECT_LT(from_fine.summary.length, from_coarse.summary.length);
}

TEST(GridWorldField, RelaxationConvergesOnTheTruncatedField) {
  // The paper's T = 2000 truncation caps the ridge near T Var (~2e3 all
  // along the diagonal): a gentle wall whose crossing point is nearly free
  // to slide. Newton used to drift there by unchecked steps that each
  // slipped the wall between the frozen quadrature nodes.
  geometry::MetricFieldOptions fo;
  fo.progress = false;
  fo.threads = 2;
  fo.friction.method = geometry::FrictionMethod::kTruncated;
  fo.friction.horizon = 2000;
  const auto field = geometry::SampledMetric::FromField(
      geometry::SampleMetricField(mdp::GridWorld(), geometry::GridAxes::Uniform(2, -1.0, 1.0, 41), fo), Monotone());
  solvers::GeodesicOptions o;
  o.lattice.axes = field->grid().axes;
  const auto route = solvers::MakeSolver("lattice", o)->Solve(*field, kFrom, kTo);
  const auto r = solvers::MakeSolver("relax", o)->Solve(*field, kFrom, kTo, &route.path);
  const Eigen::Vector2d c = Crossing(r.path);
  std::printf("truncated: lattice %.9f, relax %.9f crossing (%.4f, %.4f)\n%s\n", route.summary.length, r.summary.length,
              c[0], c[1], r.summary.BriefReport().c_str());
  EXPECT_TRUE(r.summary.tolerance_met);
  EXPECT_LT(r.summary.length, route.summary.length);
  EXPECT_GT(r.summary.length, 0.85 * route.summary.length);
  EXPECT_GE(r.summary.energy, r.summary.length * r.summary.length * (1 - 1e-9));
  EXPECT_NEAR(DenseLength(r.path, *field) / r.summary.length, 1.0, 1e-6);
}

TEST(GridWorldField, AutoSkipsTheShootingPolishWhereTheMetricIsDegenerate) {
  const auto r = solvers::MakeSolver("auto")->Solve(GridWorldField(), kFrom, kTo);
  EXPECT_TRUE(r.summary.tolerance_met);
  EXPECT_NE(r.summary.message.find("polish skipped"), std::string::npos) << r.summary.message;
  ASSERT_EQ(r.summary.stages.size(), 2u);
  // Consistency check: auto reports the length of its last stage.
  EXPECT_EQ(r.summary.length, r.summary.stages[1].length);
  // Independently: the returned path's length by a dense midpoint sum.
  const double dense = DenseLength(r.path);
  std::printf("auto on the grid-world field: length %.12f, dense sum %.12f, rel %.1e\n", r.summary.length, dense,
              dense / r.summary.length - 1);
  EXPECT_NEAR(dense / r.summary.length, 1.0, 4e-7);  // measured 3.6e-8
}

TEST(GridWorldField, UnconvergedSolvesAreReportedNotReturned) {
  // Gauss-Newton alone (no Newton stage) crawls across the wall and does
  // not reach its stationarity tolerance: the solve must throw.
  const auto route = Lattice(16);
  solvers::GeodesicOptions o;
  o.relaxation.max_iterations = 50;
  o.relaxation.newton_iterations = 0;
  EXPECT_THROW(solvers::MakeSolver("relax", o)->Solve(GridWorldField(), kFrom, kTo, &route.path), Error);
  EXPECT_THROW(GridWorldField().G(Eigen::Vector2d(1.2, 0.0)), Error);
  EXPECT_THROW(solvers::MakeSolver("lattice", o)->Solve(GridWorldField(), kFrom, Eigen::Vector2d(1.5, 0.0)), Error);
}

}  // namespace
