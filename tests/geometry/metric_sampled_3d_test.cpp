// SampledMetric beyond 2-D (tensor-product tricubic Hermite patches of log g)
// and the hyperbolic 3-space: interpolation order against the closed form,
// agreement with the 2-D interpolant on a field that does not vary along
// the third axis, exact derivatives against differences.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric_sampled.h"

namespace {

using namespace taskgeo;

std::vector<double> Axis(double lo, double hi, int n) {
  std::vector<double> a(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) a[static_cast<size_t>(i)] = lo + (hi - lo) * i / (n - 1);
  return a;
}

geometry::SampledMetric SampledHyperbolic3(int n, geometry::SampledInterpolation interpolation) {
  const geometry::GridAxes grid{{Axis(-1.5, 1.5, n), Axis(-1.0, 1.0, n), Axis(0.3, 2.3, n)}};
  geometry::SampledMetricOptions o;
  o.interpolation = interpolation;
  return geometry::SampledMetric(grid, geometry::SampleNodes(*geometry::HyperbolicHalfSpace(3), grid), o);
}

double MaxRelativeError(const geometry::SampledMetric& s) {
  const auto exact = geometry::HyperbolicHalfSpace(3);
  double worst = 0;
  for (double x : {-1.23, 0.017, 0.91})
    for (double y : {-0.71, 0.33})
      for (double z : {0.361, 0.75, 1.3, 2.07}) {
        const Eigen::Vector3d p(x, y, z);
        const Eigen::MatrixXd g = exact->G(p);
        worst = std::max(worst, (s.G(p) - g).cwiseAbs().maxCoeff() / g.cwiseAbs().maxCoeff());
      }
  return worst;
}

TEST(HyperbolicHalfSpace, MetricAndDistance) {
  const auto h = geometry::HyperbolicHalfSpace(3);
  EXPECT_EQ(h->name(), "hyperbolic-3");
  EXPECT_EQ(geometry::HyperbolicHalfSpace(2)->name(), geometry::PoincareHalfPlane()->name());
  const Eigen::Vector3d p(0.2, -0.4, 0.5);
  Eigen::MatrixXd g;
  std::vector<Eigen::MatrixXd> dg;
  h->Evaluate(p, &g, &dg);
  EXPECT_LT((g - Eigen::Matrix3d::Identity() / 0.25).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(dg[0].norm(), 0.0);
  EXPECT_LT((dg[2] + 2.0 / 0.125 * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-13);
  // Points in a vertical plane y = const: the half-plane's distance.
  const Eigen::Vector3d a(-1.0, 0.3, 0.5), b(1.2, 0.3, 1.5);
  EXPECT_NEAR(geometry::PoincareDistance(a, b),
              geometry::PoincareDistance(Eigen::Vector2d(-1.0, 0.5), Eigen::Vector2d(1.2, 1.5)), 1e-15);
  // Vertical: log(z2 / z1). Horizontal at height z: 2 asinh(|dx| / (2 z)).
  EXPECT_NEAR(geometry::PoincareDistance(Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d(0, 0, 2.0)), std::log(4.0), 1e-15);
  EXPECT_NEAR(geometry::PoincareDistance(Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d(0.6, 0.8, 0.5)),
              2 * std::asinh(1.0), 1e-15);
  EXPECT_THROW(geometry::HyperbolicHalfSpace(1), Error);
  EXPECT_THROW(h->G(Eigen::Vector3d(0, 0, -0.1)), Error);
}

TEST(SampledMetric3d, InterpolationOrderOnTheHyperbolicSpace) {
  for (auto interpolation : {geometry::SampledInterpolation::kMonotone, geometry::SampledInterpolation::kSpline}) {
    const double coarse = MaxRelativeError(SampledHyperbolic3(21, interpolation));
    const double fine = MaxRelativeError(SampledHyperbolic3(41, interpolation));
    std::printf(
        "%s tricubic log-Euclidean, hyperbolic 3-space: max relative error %.3g (21^3), %.3g (41^3), ratio %.1f\n",
        geometry::ToString(interpolation).c_str(), coarse, fine, coarse / fine);
    // h^3 (8) for Steffen's slopes, h^4 (16) for the spline.
    EXPECT_GT(coarse / fine, interpolation == geometry::SampledInterpolation::kSpline ? 12.0 : 6.0);
    EXPECT_LT(fine, 2e-3);
  }
}

// g3(x, y, z) = [[g2(x, y), 0], [0, 1]] sampled in 3-D, constant along z:
// the 3-D interpolant (eigen exp) is the 2-D one (closed-form exp) with a 1
// appended, to rounding, for both slope rules.
TEST(SampledMetric3d, ReducesToThe2dInterpolantOnAFieldConstantAlongAnAxis) {
  const auto base = geometry::PoincareHalfPlane();
  // A non-diagonal 2-D metric: the half-plane sheared, g = J^T g_h J, J = [[1, 0.4], [0, 1]].
  Eigen::Matrix2d J;
  J << 1, 0.4, 0, 1;
  auto g2 = [&](double x, double y) -> Eigen::Matrix2d { return J.transpose() * base->G(Eigen::Vector2d(x, y)) * J; };
  const geometry::GridAxes grid2{{Axis(-1.0, 1.0, 9), Axis(0.4, 1.6, 7)}};
  const geometry::GridAxes grid3{{grid2.axes[0], grid2.axes[1], Axis(-0.5, 0.5, 5)}};
  std::vector<Eigen::MatrixXd> n2, n3;
  for (int64_t i = 0; i < grid2.num_points(); ++i) {
    const Eigen::VectorXd p = grid2.Point(i);
    n2.push_back(g2(p[0], p[1]));
  }
  for (int64_t i = 0; i < grid3.num_points(); ++i) {
    const Eigen::VectorXd p = grid3.Point(i);
    Eigen::MatrixXd m = Eigen::MatrixXd::Identity(3, 3);
    m.topLeftCorner(2, 2) = g2(p[0], p[1]);
    n3.push_back(m);
  }
  for (auto interpolation : {geometry::SampledInterpolation::kMonotone, geometry::SampledInterpolation::kSpline}) {
    geometry::SampledMetricOptions o;
    o.interpolation = interpolation;
    const geometry::SampledMetric s2(grid2, n2, o), s3(grid3, n3, o);
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.123, 0.77, 0.31), Eigen::Vector3d(-0.9, 1.55, -0.44)}) {
      Eigen::MatrixXd a, b;
      std::vector<Eigen::MatrixXd> da, db;
      s2.Evaluate(p.head<2>(), &a, &da);
      s3.Evaluate(p, &b, &db);
      const double scale = a.cwiseAbs().maxCoeff();
      EXPECT_LT((b.topLeftCorner(2, 2) - a).cwiseAbs().maxCoeff(), 1e-13 * scale);
      EXPECT_NEAR(b(2, 2), 1.0, 1e-14);
      EXPECT_LT(std::abs(b(0, 2)) + std::abs(b(1, 2)), 1e-14 * scale);
      for (int k = 0; k < 2; ++k)
        EXPECT_LT((db[static_cast<size_t>(k)].topLeftCorner(2, 2) - da[static_cast<size_t>(k)]).cwiseAbs().maxCoeff(),
                  1e-12 * (scale + da[static_cast<size_t>(k)].cwiseAbs().maxCoeff()));
      EXPECT_LT(db[2].cwiseAbs().maxCoeff(), 1e-13 * scale);
      const Eigen::Vector3d v(0.3, -1.1, 0.7);
      EXPECT_NEAR(s3.SquaredSpeed(p, v), v.dot(b * v), 1e-13 * v.dot(b * v));
    }
  }
}

TEST(SampledMetric3d, DerivativesMatchDifferencesAndNodesAreReproduced) {
  // A non-diagonal 3-D metric that varies along every axis: the hyperbolic
  // 3-space pulled back by p -> J p, g(p) = J^T h(J p) J ((J p)_z >= 0.2 on the grid).
  Eigen::Matrix3d J;
  J << 1, 0.3, -0.2, 0, 1, 0.5, 0.2, -0.1, 1;
  const auto h = geometry::HyperbolicHalfSpace(3);
  const geometry::GridAxes grid{{Axis(-1.0, 1.0, 7), Axis(-1.0, 1.0, 6), Axis(0.5, 1.5, 8)}};
  std::vector<Eigen::MatrixXd> nodes;
  for (int64_t i = 0; i < grid.num_points(); ++i) {
    const Eigen::VectorXd p = grid.Point(i);
    nodes.push_back(J.transpose() * h->G(J * p) * J);
  }
  for (auto interpolation : {geometry::SampledInterpolation::kMonotone, geometry::SampledInterpolation::kSpline}) {
    geometry::SampledMetricOptions o;
    o.interpolation = interpolation;
    const geometry::SampledMetric s(grid, nodes, o);
    EXPECT_EQ(s.smoothness(), interpolation == geometry::SampledInterpolation::kSpline ? 2 : 1);
    EXPECT_LT((s.G(grid.Point(123)) - nodes[123]).cwiseAbs().maxCoeff(), 1e-13 * nodes[123].cwiseAbs().maxCoeff());
    const Eigen::Vector3d x(0.123, -0.37, 0.77);
    Eigen::MatrixXd g;
    std::vector<Eigen::MatrixXd> dg;
    s.Evaluate(x, &g, &dg);
    for (int k = 0; k < 3; ++k) {
      const double step = 1e-6;
      Eigen::Vector3d p = x, q = x;
      p[k] += step;
      q[k] -= step;
      const Eigen::MatrixXd fd = (s.G(p) - s.G(q)) / (2 * step);
      EXPECT_LT((dg[static_cast<size_t>(k)] - fd).cwiseAbs().maxCoeff(), 1e-7 * fd.cwiseAbs().maxCoeff()) << k;
    }
  }
}

TEST(SampledMetric4d, ReproducesNodesConvergesAndRefusesFiveDimensions) {
  const auto h = geometry::HyperbolicHalfSpace(4);
  const Eigen::Vector4d x(0.71, 0.93, 1.21, 0.87);
  double error[2];
  for (int n : {5, 9}) {
    const geometry::GridAxes grid = geometry::GridAxes::Uniform(4, 0.5, 1.5, n);
    const geometry::SampledMetric s(grid, geometry::SampleNodes(*h, grid));
    const Eigen::VectorXd node = grid.Point(311);
    EXPECT_LT((s.G(node) - h->G(node)).cwiseAbs().maxCoeff(), 1e-13 * h->G(node).norm());
    error[n == 9] = (s.G(x) - h->G(x)).cwiseAbs().maxCoeff() / h->G(x).cwiseAbs().maxCoeff();
  }
  std::printf("monotone 4-D log-Euclidean, hyperbolic 4-space: relative error %.3g (5^4), %.3g (9^4)\n", error[0],
              error[1]);
  EXPECT_LT(error[1], error[0] / 6);  // h^3: 8
  const geometry::GridAxes five = geometry::GridAxes::Uniform(5, 0.5, 1.5, 2);
  EXPECT_THROW(geometry::SampledMetric(five, std::vector<Eigen::MatrixXd>(32, Eigen::MatrixXd::Identity(5, 5))), Error);
}

}  // namespace
