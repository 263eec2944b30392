// One field, one metric: with the limited spline (the default interpolant of
// `taskgeo geodesic` and of SampledMetric) every solver sees the same g, so
// their lengths agree wherever they converge, next to a wall as on a
// smooth field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/solvers/registry.h"

namespace {

using namespace taskgeo;

// 21 x 21 nodes on [-1, 1]^2: g = I, except 1e12 I on the nodes with lambda_1 >= 0.5.
geometry::SampledMetric WallField(geometry::SampledInterpolation interpolation) {
  const geometry::GridAxes grid = geometry::GridAxes::Uniform(2, -1.0, 1.0, 21);
  std::vector<Eigen::MatrixXd> nodes;
  for (int64_t i = 0; i < grid.num_points(); ++i)
    nodes.push_back(Eigen::MatrixXd::Identity(2, 2) * (grid.Point(i)[0] >= 0.5 - 1e-12 ? 1e12 : 1.0));
  geometry::SampledMetricOptions o;
  o.interpolation = interpolation;
  return geometry::SampledMetric(grid, nodes, o, "wall");
}

// The range of g's eigenvalues over the cells whose nodes are all I (lambda_1 <= 0.4).
std::pair<double, double> RangeBesideTheWall(const geometry::Metric& m) {
  double lo = 1e300, hi = 0;
  for (double x = -1; x <= 0.4; x += 0.0137)
    for (double y = -1; y <= 1; y += 0.0173) {
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> e(m.G(Eigen::Vector2d(x, y)));
      lo = std::min(lo, e.eigenvalues()[0]);
      hi = std::max(hi, e.eigenvalues()[1]);
    }
  return {lo, hi};
}

TEST(OneMetric, TheLimitedSplineDoesNotRingBesideAWall) {
  const auto spline = RangeBesideTheWall(WallField(geometry::SampledInterpolation::kSpline));
  const auto limited = RangeBesideTheWall(WallField(geometry::SampledInterpolation::kLimited));
  std::printf("beside the wall: spline g in [%.4f, %.4f], limited [%.17g, %.17g]\n", spline.first, spline.second,
              limited.first, limited.second);
  // The spline rings (g between 0.81 and 2.22 where every node is I); the
  // limiter sets the slopes next to the plateau to zero: g = I exactly.
  EXPECT_LT(spline.first, 0.9);
  EXPECT_GT(spline.second, 2.0);
  EXPECT_EQ(limited.first, 1.0);
  EXPECT_EQ(limited.second, 1.0);
  const auto field = WallField(geometry::SampledInterpolation::kLimited);
  EXPECT_GT(field.limited_slopes(), 0);
  EXPECT_EQ(field.smoothness(), 1);
  EXPECT_EQ(field.interpolant(), "limited");
}

TEST(OneMetric, EverySolverGivesTheTrueLengthBesideAWall) {
  // The straight segment from (-0.8, 0) to (0.2, 0.4) lies in cells whose
  // nodes are all I: its length sqrt(1.16) is the geodesic distance.
  const auto field = WallField(geometry::SampledInterpolation::kLimited);
  const Eigen::Vector2d from(-0.8, 0), to(0.2, 0.4);
  for (const std::string name : {"relax", "shooting", "spectral", "auto"}) {
    const auto r = solvers::MakeSolver(name)->Solve(field, from, to);
    std::printf("%-9s %.12f (%s interpolant)\n", name.c_str(), r.summary.length, r.summary.interpolant.c_str());
    EXPECT_NEAR(r.summary.length / std::sqrt(1.16), 1.0, 1e-9) << name;
    EXPECT_EQ(r.summary.interpolant, "limited");
  }
}

TEST(OneMetric, SolversAgreeOnASmoothRandomField) {
  // The field: random MDP seed 1 (12 states, 3 actions, 2 features,
  // alpha 0.3), 41 x 41 on [-1, 1]^2, (-0.6, 0.5) -> (0.7, -0.4).
  mdp::RandomMdpOptions mo;
  mo.num_states = 12;
  mo.num_actions = 3;
  mo.num_features = 2;
  mo.seed = 1;
  geometry::MetricFieldOptions fo;
  fo.maxent.alpha = 0.3;
  fo.progress = false;
  fo.threads = 2;
  const geometry::MetricField f =
      geometry::SampleMetricField(mdp::RandomErgodicMdp(mo), geometry::GridAxes::Uniform(2, -1.0, 1.0, 41), fo);
  const auto field = geometry::SampledMetric::FromField(f);  // the default: limited
  std::printf("limited slopes: %lld, smoothness %d\n", static_cast<long long>(field->limited_slopes()),
              field->smoothness());
  const Eigen::Vector2d from(-0.6, 0.5), to(0.7, -0.4);
  std::vector<double> lengths;
  for (const std::string name : {"shooting", "relax", "spectral", "auto"}) {
    const auto r = solvers::MakeSolver(name)->Solve(*field, from, to);
    std::printf("%-9s %.12f %.1f ms\n", name.c_str(), r.summary.length, r.summary.wall_ms);
    lengths.push_back(r.summary.length);
  }
  // Measured: relax and auto within 1e-9 of shooting; spectral 2.3e-8 (its
  // energy tolerance, as on the spline: docs/solvers.md).
  EXPECT_NEAR(lengths[1] / lengths[0], 1.0, 1e-8);
  EXPECT_NEAR(lengths[3] / lengths[0], 1.0, 1e-8);
  EXPECT_NEAR(lengths[2] / lengths[0], 1.0, 5e-8);
}

}  // namespace
