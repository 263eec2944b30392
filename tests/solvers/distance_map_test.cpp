// The eikonal distance map (fast marching on Selling stencils) against the
// closed-form distances, and its backtracked geodesics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ctime>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/solvers/distance_map.h"
#include "taskgeo/solvers/registry.h"

namespace {

using namespace taskgeo;

TEST(SellingDecomposition, ReconstructsTheMatrixWithNonNegativeWeights) {
  // Anisotropic, rotated 2 x 2 and 3 x 3 matrices (condition up to 1e4).
  std::vector<Eigen::MatrixXd> cases;
  for (double angle : {0.0, 0.3, 1.1, 2.5}) {
    Eigen::Matrix2d R;
    R << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
    cases.push_back(R * Eigen::Vector2d(1.0, 1e-4).asDiagonal() * R.transpose());
  }
  Eigen::Matrix3d A;
  A << 4, 1.9, -0.7, 1.9, 1, -0.3, -0.7, -0.3, 0.2;
  cases.push_back(A * A.transpose() + 1e-3 * Eigen::Matrix3d::Identity());
  cases.push_back(Eigen::Matrix3d::Identity());
  for (const Eigen::MatrixXd& D : cases) {
    std::vector<double> w;
    std::vector<Eigen::VectorXi> e;
    solvers::SellingDecomposition(D, &w, &e);
    ASSERT_EQ(w.size(), D.rows() == 2 ? 3u : 6u);
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(D.rows(), D.cols());
    for (size_t j = 0; j < w.size(); ++j) {
      EXPECT_GE(w[j], 0);
      const Eigen::VectorXd v = e[j].cast<double>();
      sum += w[j] * v * v.transpose();
    }
    EXPECT_LT((sum - D).norm(), 1e-12 * D.norm()) << D;
  }
  EXPECT_THROW(solvers::SellingDecomposition(-Eigen::Matrix2d::Identity(), nullptr, nullptr), Error);
}

// The half-plane distance from (-1, 0.5) to (1.2, 1.5) by the eikonal
// solver (map on n^2 nodes over its default box, x in [-2.1, 2.3], y in
// [0.25, 2.6]): its relative error and the thread's CPU time.
double HalfPlaneError(int n, int order, double* cpu_ms) {
  const auto metric = geometry::PoincareHalfPlane();
  const Eigen::Vector2d p(-1.0, 0.5), q(1.2, 1.5);
  solvers::EikonalOptions o;
  o.map.resolution = n;
  o.map.order = order;
  const std::clock_t start = std::clock();
  const solvers::GeodesicResult r = solvers::EikonalSolver(o).Solve(*metric, p, q);
  *cpu_ms = 1e3 * double(std::clock() - start) / CLOCKS_PER_SEC;
  return r.summary.length / geometry::PoincareDistance(p, q) - 1;
}

TEST(DistanceMap, HalfPlaneConvergesUnderRefinement) {
  // Measured (second order): -5.4e-4, -5.6e-5, -2.1e-5; first order:
  // -2.95e-2, -1.53e-2, -7.9e-3 (ratio 1.9 per halving: first order).
  double e[2][3], ms;
  const int sizes[3] = {61, 121, 241};
  for (int order : {1, 2})
    for (int k = 0; k < 3; ++k) {
      e[order - 1][k] = HalfPlaneError(sizes[k], order, &ms);
      std::printf("order %d  %d^2  relative error %+.3e  %.1f ms CPU\n", order, sizes[k], e[order - 1][k], ms);
    }
  EXPECT_LT(std::abs(e[1][1]), 1e-4);
  EXPECT_LT(std::abs(e[1][0]), 1e-3);
  EXPECT_LT(std::abs(e[1][2]), std::abs(e[1][1]));
  for (int k = 0; k < 2; ++k) EXPECT_GT(std::abs(e[0][k] / e[0][k + 1]), 1.8);
  EXPECT_LT(std::abs(e[0][2]), 1e-2);
}

TEST(DistanceMap, BacktrackedPathFollowsTheHalfPlaneGeodesic) {
  // The geodesic is the circle about (c, 0) through both ends.
  const auto metric = geometry::PoincareHalfPlane();
  const Eigen::Vector2d p(-1.0, 0.5), q(1.2, 1.5);
  const double c = (q.squaredNorm() - p.squaredNorm()) / (2 * (q[0] - p[0])), R = std::hypot(p[0] - c, p[1]);
  const solvers::GeodesicResult r = solvers::MakeSolver("eikonal")->Solve(*metric, p, q);
  double worst = 0;
  for (int k = 0; k < r.path.size(); ++k)
    worst = std::max(worst, std::abs(std::hypot(r.path.points(k, 0) - c, r.path.points(k, 1)) - R));
  const double polyline = geometry::Length(*metric, r.path);
  std::printf("backtracked: %d points, off the circle by %.2e at most, polyline length %.8f (distance %.8f)\n",
              r.path.size(), worst, polyline, geometry::PoincareDistance(p, q));
  // Measured: 1.2e-3 off the circle, the polyline 2.2e-5 longer than the distance.
  EXPECT_LT(worst, 2.5e-3);
  EXPECT_NEAR(polyline / geometry::PoincareDistance(p, q), 1.0, 1e-4);
  EXPECT_EQ((r.path.points.row(0).transpose() - p).norm(), 0.0);
  EXPECT_EQ((r.path.points.row(r.path.size() - 1).transpose() - q).norm(), 0.0);
}

TEST(DistanceMap, HyperbolicSpaceIn3d) {
  const auto metric = geometry::HyperbolicHalfSpace(3);
  const Eigen::Vector3d p(-1, 0.3, 0.5), q(1.2, -0.4, 1.5);
  const double exact = geometry::PoincareDistance(p, q);
  for (int n : {21, 41}) {
    solvers::EikonalOptions o;
    o.map.resolution = n;
    const solvers::GeodesicResult r = solvers::EikonalSolver(o).Solve(*metric, p, q);
    std::printf("3-D %d^3: length %.8f exact %.8f relative %+.2e, %lld evaluations\n", n, r.summary.length, exact,
                r.summary.length / exact - 1, static_cast<long long>(r.summary.metric_evaluations));
    // Measured -1.04e-2 and -3.5e-3 (h = 0.22 and 0.11 on the default box).
    EXPECT_NEAR(r.summary.length / exact, 1.0, n == 21 ? 1.3e-2 : 4.5e-3);
  }
}

TEST(DistanceMap, RefusesBadInput) {
  const auto metric = geometry::PoincareHalfPlane();
  solvers::DistanceMapOptions o;
  EXPECT_THROW(solvers::ComputeDistanceMap(*metric, Eigen::Vector2d(0, 1), o), Error);  // open unbounded domain
  o.lower = Eigen::Vector2d(-1, 0.5);
  o.upper = Eigen::Vector2d(1, 2);
  EXPECT_THROW(solvers::ComputeDistanceMap(*metric, Eigen::Vector2d(0, 3), o), Error);  // source off the grid
  o.order = 3;
  EXPECT_THROW(solvers::ComputeDistanceMap(*metric, Eigen::Vector2d(0, 1), o), Error);
  o.order = 2;
  o.axes = {{-1, 0, 0.5, 1}, {0.5, 1, 1.5, 2}};
  EXPECT_THROW(solvers::ComputeDistanceMap(*metric, Eigen::Vector2d(0, 1), o), Error);  // unequal spacing
}

}  // namespace
