// SampledMetric: log-Euclidean bicubic interpolation of node metrics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric_sampled.h"

namespace {

using namespace taskgeo;

geometry::SampledMetricOptions WithInterpolation(geometry::SampledInterpolation interpolation) {
  geometry::SampledMetricOptions options;
  options.interpolation = interpolation;
  return options;
}

geometry::SampledMetric SampledPoincare(int n, geometry::SampledMetricOptions options = {}) {
  const geometry::GridAxes grid{{[&] {
    std::vector<double> a(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) a[static_cast<size_t>(i)] = -1.5 + 3.0 * i / (n - 1);
    return a;
                                 }(),
                                 [&] {
    std::vector<double> a(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) a[static_cast<size_t>(i)] = 0.2 + 2.0 * i / (n - 1);
    return a;
  }()}};
  return geometry::SampledMetric(grid, geometry::SampleNodes(*geometry::PoincareHalfPlane(), grid), options);
}

double MaxRelativeError(const geometry::SampledMetric& s) {
  const auto exact = geometry::PoincareHalfPlane();
  double worst = 0;
  for (double x : {-1.23, 0.017, 0.91})
    for (double y : {0.261, 0.55, 1.3, 2.07}) {
      const Eigen::Vector2d p(x, y);
      const Eigen::MatrixXd g = exact->G(p);
      worst = std::max(worst, (s.G(p) - g).cwiseAbs().maxCoeff() / g.cwiseAbs().maxCoeff());
    }
  return worst;
}

TEST(SampledMetric, InterpolatesASmoothMetricAtThirdOrder) {
  const auto monotone = WithInterpolation(geometry::SampledInterpolation::kMonotone);
  const double coarse = MaxRelativeError(SampledPoincare(21, monotone));
  const double fine = MaxRelativeError(SampledPoincare(41, monotone));
  std::printf(
      "monotone log-Euclidean interpolation of the half-plane: max relative error %.3g (21 nodes), %.3g (41 nodes)\n",
      coarse, fine);
  EXPECT_LT(fine, 1e-3);
  EXPECT_GT(coarse / fine, 6.0);  // h^3: 8
}

TEST(SampledMetric, ReproducesNodesAndItsDerivativesMatchDifferences) {
  const geometry::SampledMetric s = SampledPoincare(21);
  const auto exact = geometry::PoincareHalfPlane();
  const Eigen::Vector2d node(-1.5 + 3.0 * 7 / 20, 0.2 + 2.0 * 5 / 20);
  EXPECT_LE((s.G(node) - exact->G(node)).cwiseAbs().maxCoeff(), 1e-12 * exact->G(node).cwiseAbs().maxCoeff());
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(0.123, 0.77), Eigen::Vector2d(-1.0, 1.9)}) {
    Eigen::MatrixXd g;
    std::vector<Eigen::MatrixXd> dg;
    s.Evaluate(x, &g, &dg);
    for (int k = 0; k < 2; ++k) {
      const double h = 1e-6;
      Eigen::Vector2d p = x, q = x;
      p[k] += h;
      q[k] -= h;
      const Eigen::MatrixXd fd = (s.G(p) - s.G(q)) / (2 * h);
      EXPECT_LE((fd - dg[static_cast<size_t>(k)]).cwiseAbs().maxCoeff(), 1e-7 * g.cwiseAbs().maxCoeff());
    }
  }
  EXPECT_THROW(s.G(Eigen::Vector2d(0.0, 0.1)), Error);
}

// n x n nodes 0..n-1 on each axis, random rotations with eigenvalues from
// 1e-40 to 1e9 (and node rank_one_node rank one, if >= 0): what the grid
// world's field looks like near its ridge.
const int kWideNodes = 9;
geometry::SampledMetric WideField(std::mt19937& rng, int rank_one_node) {
  const int n = kWideNodes;
  std::vector<double> axis(n);
  for (int i = 0; i < n; ++i) axis[static_cast<size_t>(i)] = double(i);
  const geometry::GridAxes grid{{axis, axis}};
  std::uniform_real_distribution<double> angle(0, M_PI), exponent(-40, 9);
  std::vector<Eigen::MatrixXd> nodes;
  for (int i = 0; i < n * n; ++i) {
    const double a = angle(rng);
    Eigen::Matrix2d R;
    R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
    const Eigen::Vector2d values(std::pow(10.0, exponent(rng)),
                                 i == rank_one_node ? 0.0 : std::pow(10.0, exponent(rng)));
    nodes.push_back(R * values.asDiagonal() * R.transpose());
  }
  return geometry::SampledMetric(grid, nodes);
}

TEST(SampledMetric, StaysPositiveDefiniteAcrossTwentyOrdersOfMagnitude) {
  const int n = kWideNodes;
  std::mt19937 rng(3);
  const geometry::SampledMetric s = WideField(rng, 40);
  EXPECT_GE(s.floored_nodes(), 1);
  std::uniform_real_distribution<double> u(0, n - 1);
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector2d x(u(rng), u(rng));
    const Eigen::Matrix2d g = s.G(x);
    const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(g).eigenvalues();
    // Positive definite up to the rounding of its largest eigenvalue.
    EXPECT_GT(ev[0], -1e-15 * ev[1]) << x.transpose();
    EXPECT_GT(g(0, 0), 0);
    EXPECT_GT(g(1, 1), 0);
  }
}

TEST(SampledMetric, RefusesANodeMetricThatIsNotPositiveSemiDefinite) {
  const geometry::GridAxes grid{{{-1.0, 0.0, 1.0}, {0.5, 1.0, 1.5}}};
  std::vector<Eigen::MatrixXd> nodes = geometry::SampleNodes(*geometry::PoincareHalfPlane(), grid);
  // Rounding-level negative eigenvalues (a computed friction tensor's) are floored, not refused.
  nodes[4](1, 1) = -1e-9 * nodes[4](0, 0);
  EXPECT_NO_THROW(geometry::SampledMetric(grid, nodes));
  // A negated metric (or one eigenvalue far below zero) is refused, naming the point.
  nodes[4] = -nodes[4];
  try {
    geometry::SampledMetric(grid, nodes, {}, "negated");
    FAIL() << "a negated node metric was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'negated': the metric at lambda = (0, 1) is not positive semi-definite"),
              std::string::npos)
        << e.what();
  }
}

TEST(SampledMetric, SquaredSpeedIsTheQuadraticFormOfG) {
  // The fast path (from S alone) against v^T g v through Evaluate, on a
  // field whose eigenvalues span 1e-40 to 1e9, and on a closed form (the
  // default implementation); each call is one counted evaluation.
  std::mt19937 rng(5);
  const geometry::SampledMetric s = WideField(rng, -1);
  std::uniform_real_distribution<double> u(0, kWideNodes - 1), w(-1, 1);
  const auto poincare = geometry::PoincareHalfPlane();
  for (int k = 0; k < 1000; ++k) {
    const Eigen::VectorXd x = Eigen::Vector2d(u(rng), u(rng)), v = Eigen::Vector2d(w(rng), w(rng));
    const Eigen::MatrixXd g = s.G(x);
    const int64_t before = s.evaluations();
    const double fast = s.SquaredSpeed(x, v);
    EXPECT_EQ(s.evaluations(), before + 1);
    // Relative to |g| |v|^2: v^T g v itself cancels where v lies along the small eigenvector.
    EXPECT_LE(std::abs(fast - v.dot(g * v)), 1e-13 * g.norm() * v.squaredNorm()) << x.transpose();
    const Eigen::VectorXd y = Eigen::Vector2d(x[0], 0.1 + x[1]);
    EXPECT_EQ(poincare->SquaredSpeed(y, v), v.dot(poincare->G(y) * v));
  }
  EXPECT_THROW(s.SquaredSpeed(Eigen::Vector2d(-0.5, 1.0), Eigen::Vector2d(1.0, 0.0)), Error);
  EXPECT_THROW(s.SquaredSpeed(Eigen::Vector2d(0.5, 1.0), Eigen::Vector3d(1.0, 0.0, 0.0)), Error);
}

}  // namespace

namespace {

// The largest entry of d2g's central differences of the exact dg, against d2g.
double SecondDerivativeError(const geometry::Metric& m, const Eigen::Vector2d& x, double* scale) {
  Eigen::MatrixXd g;
  std::vector<Eigen::MatrixXd> dg;
  std::vector<std::vector<Eigen::MatrixXd>> d2g;
  m.EvaluateSecond(x, &g, &dg, &d2g);
  double worst = 0;
  *scale = 0;
  for (int j = 0; j < 2; ++j) {
    const double h = 1e-5;
    Eigen::Vector2d p = x, q = x;
    p[j] += h;
    q[j] -= h;
    Eigen::MatrixXd gp, gq;
    std::vector<Eigen::MatrixXd> dp, dq;
    m.Evaluate(p, &gp, &dp);
    m.Evaluate(q, &gq, &dq);
    for (int i = 0; i < 2; ++i) {
      const Eigen::MatrixXd fd = (dp[static_cast<size_t>(i)] - dq[static_cast<size_t>(i)]) / (2 * h);
      worst = std::max(worst, (fd - d2g[static_cast<size_t>(i)][static_cast<size_t>(j)]).cwiseAbs().maxCoeff());
      *scale = std::max(*scale, fd.cwiseAbs().maxCoeff());
    }
  }
  return worst;
}

}  // namespace

TEST(SampledMetric, SecondDerivativesAreForwardDifferencesOfDg) {
  // Metric::EvaluateSecond's default, inside cells (the monotone patches are
  // C1 only: d2 g jumps across cell edges).
  const geometry::SampledMetric s = SampledPoincare(21, WithInterpolation(geometry::SampledInterpolation::kMonotone));
  for (const Eigen::Vector2d& x :
       {Eigen::Vector2d(0.123, 0.77), Eigen::Vector2d(-1.03, 1.93), Eigen::Vector2d(0.61, 0.31)}) {
    double scale = 0;
    const double error = SecondDerivativeError(s, x, &scale);
    EXPECT_LE(error, 1e-5 * scale) << x.transpose();
  }
  std::mt19937 rng(5);
  const geometry::SampledMetric wide = WideField(rng, -1);
  std::uniform_real_distribution<double> cell(0.1, 0.9);
  std::uniform_int_distribution<int> corner(0, kWideNodes - 2);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector2d x(corner(rng) + cell(rng), corner(rng) + cell(rng));
    double scale = 0;
    const double error = SecondDerivativeError(wide, x, &scale);
    EXPECT_LE(error, 1e-4 * scale) << x.transpose();
  }
  // L + 1 evaluations.
  const int64_t before = s.evaluations();
  Eigen::MatrixXd g;
  std::vector<Eigen::MatrixXd> dg;
  std::vector<std::vector<Eigen::MatrixXd>> d2g;
  s.EvaluateSecond(Eigen::Vector2d(0.1, 0.5), &g, &dg, &d2g);
  EXPECT_EQ(s.evaluations() - before, 3);
  // At the domain's edge the step goes inwards.
  EXPECT_NO_THROW(s.EvaluateSecond(Eigen::Vector2d(1.5, 2.2), &g, &dg, &d2g));
}

// ---- The C2 spline of log g -------------------------------------------------

TEST(SampledMetricSpline, InterpolatesTheHalfPlaneAtFourthOrder) {
  const auto spline = WithInterpolation(geometry::SampledInterpolation::kSpline);
  double errors[3];
  const int nodes[3] = {21, 41, 81};
  for (int k = 0; k < 3; ++k) errors[k] = MaxRelativeError(SampledPoincare(nodes[k], spline));
  std::printf("spline of log g on the half-plane: max relative error %.3g (21), %.3g (41), %.3g (81 nodes)\n",
              errors[0], errors[1], errors[2]);
  // Not-a-knot cubic splines: O(h^4), a factor 16 per halving of h.
  EXPECT_GT(errors[0] / errors[1], 12.0);
  EXPECT_GT(errors[1] / errors[2], 12.0);
  // Against the monotone patches' third order at 41 nodes (6.3e-4).
  EXPECT_LT(errors[1],
            0.3 * MaxRelativeError(SampledPoincare(41, WithInterpolation(geometry::SampledInterpolation::kMonotone))));
}

TEST(SampledMetricSpline, ReproducesACubicLogMetricExactly) {
  // log g = diag(c(x, y), c(x, y)) with c a bicubic polynomial: the
  // tensor-product spline reproduces it, on non-uniform axes too.
  auto c = [](double x, double y) { return 0.3 * x * x * x - x * y * y + 0.5 * y * y * y - 0.2 * x * y + y; };
  const geometry::GridAxes grid{{{-1.0, -0.7, -0.1, 0.2, 0.9, 1.0}, {0.0, 0.3, 0.4, 1.1, 1.5}}};
  std::vector<Eigen::MatrixXd> nodes;
  for (int64_t i = 0; i < grid.num_points(); ++i) {
    const Eigen::VectorXd p = grid.Point(i);
    nodes.push_back(Eigen::Matrix2d::Identity() * std::exp(c(p[0], p[1])));
  }
  geometry::SampledMetricOptions spline;
  spline.interpolation = geometry::SampledInterpolation::kSpline;
  const geometry::SampledMetric s(grid, nodes, spline);
  for (const Eigen::Vector2d& x :
       {Eigen::Vector2d(-0.93, 0.11), Eigen::Vector2d(0.05, 0.77), Eigen::Vector2d(0.97, 1.43)})
    EXPECT_NEAR(std::log(s.G(x)(0, 0)), c(x[0], x[1]), 1e-12) << x.transpose();
}

TEST(SampledMetricSpline, SecondDerivativesAreContinuousAcrossCellEdges) {
  geometry::SampledMetricOptions spline;
  spline.interpolation = geometry::SampledInterpolation::kSpline;
  const geometry::SampledMetric s = SampledPoincare(21, spline);
  auto d2 = [&](const Eigen::Vector2d& x) {
    Eigen::MatrixXd g;
    std::vector<Eigen::MatrixXd> dg;
    std::vector<std::vector<Eigen::MatrixXd>> d2g;
    s.EvaluateSecond(x, &g, &dg, &d2g);
    return d2g;
  };
  // x = -1.5 + 3 * 7 / 20 is a node line; y = 0.2 + 2 * 5 / 20 another.
  const double xe = -1.5 + 3.0 * 7 / 20, ye = 0.2 + 2.0 * 5 / 20, h = 1e-9;
  for (const auto& [a, b] : {std::pair{Eigen::Vector2d(xe - h, 0.77), Eigen::Vector2d(xe + h, 0.77)},
                             std::pair{Eigen::Vector2d(0.123, ye - h), Eigen::Vector2d(0.123, ye + h)}}) {
    const auto da = d2(a), db = d2(b);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        const Eigen::MatrixXd& A = da[static_cast<size_t>(i)][static_cast<size_t>(j)];
        EXPECT_LE((A - db[static_cast<size_t>(i)][static_cast<size_t>(j)]).cwiseAbs().maxCoeff(),
                  1e-6 * std::max(1.0, A.cwiseAbs().maxCoeff()));
      }
  }
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(0.123, 0.77), Eigen::Vector2d(-1.03, 1.93)}) {
    double scale = 0;
    const double error = SecondDerivativeError(s, x, &scale);
    EXPECT_LE(error, 1e-6 * scale) << x.transpose();
  }
  // In closed form: one evaluation, also at the domain's corner.
  const int64_t before = s.evaluations();
  Eigen::MatrixXd g;
  std::vector<Eigen::MatrixXd> dg;
  std::vector<std::vector<Eigen::MatrixXd>> d2g;
  s.EvaluateSecond(Eigen::Vector2d(1.5, 2.2), &g, &dg, &d2g);
  EXPECT_EQ(s.evaluations() - before, 1);
  EXPECT_THROW(FromString<geometry::SampledInterpolation>("bicubic"), Error);
}
