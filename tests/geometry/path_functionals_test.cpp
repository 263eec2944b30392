// Path functionals: length, energy, excess work, constant-speed reparameterisation.
#include <gtest/gtest.h>

#include <cmath>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/geometry/path.h"

namespace {

using namespace taskgeo;

// The half-plane geodesic from (-1, y) to (1, y) along the semicircle of
// radius R = sqrt(1 + y^2) centred at 0, sampled at equal angle steps (not
// constant metric speed).
geometry::Path Semicircle(double y, int n) {
  const double R = std::sqrt(1 + y * y), a0 = std::atan2(y, -1), a1 = std::atan2(y, 1);
  geometry::Path p;
  p.points.resize(n, 2);
  p.times.resize(n);
  for (int k = 0; k < n; ++k) {
    const double t = double(k) / (n - 1), a = a0 + t * (a1 - a0);
    p.times[k] = t;
    p.points.row(k) << R * std::cos(a), R * std::sin(a);
  }
  return p;
}

TEST(PathFunctionals, CubicLengthOfASampledGeodesicConvergesAtFourthOrder) {
  const auto m = geometry::PoincareHalfPlane();
  const double exact = geometry::PoincareDistance(Eigen::Vector2d(-1, 0.5), Eigen::Vector2d(1, 0.5));
  const double e1 = std::abs(geometry::Length(*m, Semicircle(0.5, 17)) / exact - 1);
  const double e2 = std::abs(geometry::Length(*m, Semicircle(0.5, 33)) / exact - 1);
  EXPECT_LT(e2, 1e-6);
  EXPECT_GT(e1 / e2, 10.0);  // ~16 for fourth order
  geometry::Path linear = Semicircle(0.5, 33);
  linear.interpolation = geometry::PathInterpolation::kLinear;
  EXPECT_GT(std::abs(geometry::Length(*m, linear) / exact - 1), 10 * e2);  // chords: second order
}

TEST(PathFunctionals, ConstantSpeedReparameterisationMakesEnergyTheSquaredLength) {
  const auto m = geometry::PoincareHalfPlane();
  const geometry::Path p = Semicircle(0.3, 65);
  const double L = geometry::Length(*m, p);
  EXPECT_GT(geometry::Energy(*m, p), L * L * 1.01);  // equal angles are far from constant speed near y = 0.3
  const geometry::Path q = geometry::ReparameterizeConstantSpeed(*m, p, 201);
  EXPECT_NEAR(geometry::Length(*m, q) / L, 1.0, 1e-7);
  EXPECT_NEAR(geometry::Energy(*m, q) / (L * L), 1.0, 1e-6);
  EXPECT_NEAR(geometry::ExcessWork(*m, q, 4.0), geometry::Energy(*m, q) / 4.0, 1e-15);
  const Eigen::VectorXd s = geometry::CumulativeLength(*m, q);
  for (int k = 1; k < q.size(); ++k) EXPECT_NEAR(s[k] - s[k - 1], L / 200, 1e-6 * L);
}

TEST(PathFunctionals, RegularisationAddsTheEuclideanTerm) {
  const auto m = geometry::WarpedFlat(0.0);  // the Euclidean plane
  const geometry::Path p = geometry::StraightPath(Eigen::Vector2d(0, 0), Eigen::Vector2d(3, 4), 5);
  EXPECT_NEAR(geometry::Length(*m, p), 5.0, 1e-14);
  EXPECT_NEAR(geometry::Length(*m, p, 3.0), 10.0, 1e-13);  // sqrt(1 + 3) * 5
  EXPECT_NEAR(geometry::Energy(*m, p), 25.0, 1e-13);
}

TEST(PathFunctionals, RejectInvalidPaths) {
  const auto m = geometry::WarpedFlat();
  geometry::Path p = geometry::StraightPath(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1), 4);
  p.times[2] = p.times[1];
  EXPECT_THROW(geometry::Length(*m, p), Error);
  EXPECT_EQ(FromString<geometry::PathInterpolation>(geometry::ToString(geometry::PathInterpolation::kLinear)),
            geometry::PathInterpolation::kLinear);
  EXPECT_THROW(FromString<geometry::PathInterpolation>("spline"), Error);
}

TEST(PathStaysInside, FindsTheCubicsOvershootBetweenSamples) {
  // Samples (0, 0), (0.5, 0.9), (2, 1) at t = 0, 0.5, 1: the end tangent's
  // y-component is the parabola's y'(1) = -0.6 < 0, so the last cubic
  // segment rises above y = 1 before it ends there, on the box's edge.
  geometry::Path p;
  p.points.resize(3, 2);
  p.points << 0, 0, 0.5, 0.9, 2, 1;
  p.times = Eigen::Vector3d(0, 0.5, 1);
  p.interpolation = geometry::PathInterpolation::kCubic;
  geometry::Domain box{Eigen::Vector2d(-10, -10), Eigen::Vector2d(10, 1)};
  double highest = 0;
  for (int k = 0; k <= 1000; ++k) highest = std::max(highest, geometry::PathPoint(p, k / 1000.0)[1]);
  ASSERT_GT(highest, 1.01);
  EXPECT_FALSE(geometry::PathStaysInside(p, box));
  box.upper[1] = highest + 1e-5;  // the 1001 samples miss the maximum by O(1e-7)
  EXPECT_TRUE(geometry::PathStaysInside(p, box));
  box.upper[1] = 1;
  p.interpolation = geometry::PathInterpolation::kLinear;
  EXPECT_TRUE(geometry::PathStaysInside(p, box));
  p.points(1, 0) = 11;  // a sample outside
  EXPECT_FALSE(geometry::PathStaysInside(p, box));
}

}  // namespace
