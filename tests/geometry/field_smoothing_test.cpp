// SmoothMetric: Gaussian smoothing of log g on a uniform grid.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/field_smoothing.h"

namespace {

using namespace taskgeo;

std::vector<double> Axis(int n, double lo, double hi) {
  std::vector<double> a(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) a[static_cast<size_t>(i)] = lo + (hi - lo) * i / (n - 1);
  return a;
}

// g = R diag(exp(f), exp(-f)) R^T with a fixed rotation R: log g is linear in f,
// so smoothing log g smooths f and keeps R.
Eigen::Matrix2d Rotation() {
  const double c = std::cos(0.3), s = std::sin(0.3);
  Eigen::Matrix2d R;
  R << c, -s, s, c;
  return R;
}
Eigen::MatrixXd Rotated(double f) {
  return Rotation() * Eigen::Vector2d(std::exp(f), std::exp(-f)).asDiagonal() * Rotation().transpose();
}
// f back from g (exact when g = Rotated(f)); the off-diagonal part of
// R^T g R measures how far g has left that form.
double F(const Eigen::MatrixXd& g) { return std::log((Rotation().transpose() * g * Rotation())(0, 0)); }
double OffDiagonal(const Eigen::MatrixXd& g) {
  const Eigen::Matrix2d d = Rotation().transpose() * g * Rotation();
  return std::abs(d(0, 1)) / std::sqrt(d(0, 0) * d(1, 1));
}

TEST(SmoothMetric, ConstantFieldIsUnchanged) {
  const geometry::GridAxes grid{{Axis(21, -1, 1), Axis(17, 0, 2)}};
  Eigen::Matrix2d g;
  g << 3.0, 1e-3, 1e-3, 1e-6;  // positive definite, eigenvalues 6 orders apart
  const std::vector<Eigen::MatrixXd> nodes(static_cast<size_t>(grid.num_points()), g);
  geometry::MetricSmoothingOptions o;
  o.sigma = 0.3;  // wider than part of the axes: the mirror wraps several times
  for (const Eigen::MatrixXd& s : geometry::SmoothMetric(grid, nodes, o))
    EXPECT_LE((s - g).cwiseAbs().maxCoeff(), 1e-12 * g.cwiseAbs().maxCoeff());
}

// Away from the boundary a Gaussian of variance sigma^2 adds a sigma^2 to a
// quadratic a x^2. Tolerance: the kernel stops at 4 sigma (variance 0.11 % low)
// and is sampled at 5 points per sigma with its end points included (+0.04 %).
TEST(SmoothMetric, QuadraticLogGainsTheKernelVariance) {
  const double h = 0.02, sigma = 0.1, a = 3.0;
  const geometry::GridAxes grid{{Axis(101, -1, 1), Axis(101, -1, 1)}};
  std::vector<Eigen::MatrixXd> nodes;
  for (int64_t i = 0; i < grid.num_points(); ++i) {
    const Eigen::VectorXd p = grid.Point(i);
    nodes.push_back(Rotated(a * p[0] * p[0] - 2.0 * p[1]));  // linear in lambda_2: unchanged inside
  }
  geometry::MetricSmoothingOptions o;
  o.sigma = sigma;
  const auto out = geometry::SmoothMetric(grid, nodes, o);
  int checked = 0;
  for (int64_t i = 0; i < grid.num_points(); ++i) {
    const Eigen::VectorXd p = grid.Point(i);
    if (std::abs(p[0]) > 1 - 4 * sigma - h || std::abs(p[1]) > 1 - 4 * sigma - h) continue;
    const Eigen::MatrixXd& got = out[static_cast<size_t>(i)];
    // a sigma^2 to within 0.2 %, and the eigenvectors stay R's.
    EXPECT_NEAR(F(got), a * (p[0] * p[0] + sigma * sigma) - 2.0 * p[1], 2e-3 * a * sigma * sigma) << p.transpose();
    EXPECT_LE(OffDiagonal(got), 1e-12) << p.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

// Mirror boundaries with a symmetric kernel make the smoothing matrix
// symmetric and row-stochastic, hence column-stochastic: the sum of log g over
// every grid line is preserved, whatever the data.
TEST(SmoothMetric, MirrorBoundariesPreserveTheSumOfTheLog) {
  const geometry::GridAxes grid{{Axis(13, 0, 1.2), Axis(9, -1, 1)}};
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0, 3);
  std::vector<double> f;
  std::vector<Eigen::MatrixXd> nodes;
  for (int64_t i = 0; i < grid.num_points(); ++i) {
    f.push_back(normal(rng));
    nodes.push_back(Rotated(f.back()));
  }
  geometry::MetricSmoothingOptions o;
  o.sigma = 0.17;
  const auto out = geometry::SmoothMetric(grid, nodes, o);
  double before = 0, after = 0, change = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    const double fi = F(out[i]);
    before += f[i];
    after += fi;
    change += std::abs(fi - f[i]);
  }
  EXPECT_NEAR(after, before, 1e-10 * double(out.size()));
  EXPECT_GT(change, 1.0 * double(out.size()));  // it did smooth
}

// In linear space a one-node wall spreads into the product of the two 1-D
// kernels: sampled Gaussians normalised to 1, so the wall's total is kept and
// the centre keeps 1 / (2 pi s^2) of it (s = sigma / h cells) up to the
// renormalisation of the kernel cut at 4 sigma (the normal mass beyond it,
// 6.3e-5 per axis) and the sampling (O(exp(-2 pi^2 s^2)), negligible).
TEST(SmoothMetric, LinearSpaceSpreadsAWallIntoTheKernel) {
  const geometry::GridAxes grid{{Axis(41, -1, 1), Axis(41, -1, 1)}};
  const double h = 0.05, sigma = 0.1, s = sigma / h, wall = 1e3;
  std::vector<Eigen::MatrixXd> nodes;
  for (int64_t i = 0; i < grid.num_points(); ++i) {
    const Eigen::VectorXd p = grid.Point(i);
    const bool centre = std::abs(p[0]) < 1e-12 && std::abs(p[1]) < 1e-12;
    nodes.push_back(Eigen::Matrix2d::Identity() * (1.0 + (centre ? wall : 0.0)));
  }
  geometry::MetricSmoothingOptions o;
  o.sigma = sigma;
  o.space = geometry::SmoothingSpace::kLinear;
  const auto out = geometry::SmoothMetric(grid, nodes, o);
  double total = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_NEAR(out[i](0, 1), 0.0, 1e-15);
    total += out[i](0, 0) - 1.0;
  }
  EXPECT_NEAR(total, wall, 1e-9 * wall);
  const double centre = out[static_cast<size_t>(20 * 41 + 20)](0, 0) - 1.0;
  EXPECT_NEAR(centre, wall / (2 * M_PI * s * s), 2 * 6.4e-5 * centre);
  // One cell off the centre along an axis: the kernel's exp(-1 / (2 s^2)).
  EXPECT_NEAR((out[static_cast<size_t>(21 * 41 + 20)](0, 0) - 1.0) / centre, std::exp(-0.5 / (s * s)), 1e-12);
}

// A kernel wider than the axis (radius 25 cells on 4 nodes) folded onto the
// mirror's period equals the unfolded sum over its 51 offsets, each sent
// through the mirror (... 1 0 | 0 1 2 3 | 3 2 ...); a kernel of 4e9 cells
// (an int radius overflowed) averages the axis: the mean of the nodes.
TEST(SmoothMetric, KernelsWiderThanTheAxisFoldOntoTheMirror) {
  const geometry::GridAxes grid{{Axis(4, 0, 3)}};
  const std::vector<double> f = {0.5, -1.0, 2.0, 0.25};
  std::vector<Eigen::MatrixXd> nodes;
  for (double v : f) nodes.push_back(Eigen::MatrixXd::Constant(1, 1, v));
  geometry::MetricSmoothingOptions o;
  o.space = geometry::SmoothingSpace::kLinear;
  o.sigma = 6.25;  // cells of width 1: radius floor(4 * 6.25 + 0.5) = 25
  const auto smoothed = geometry::SmoothMetric(grid, nodes, o);
  auto mirror = [](int j) {
    j %= 8;
    if (j < 0) j += 8;
    return j < 4 ? j : 7 - j;
  };
  for (int j = 0; j < 4; ++j) {
    double sum = 0, total = 0;
    for (int d = -25; d <= 25; ++d) {
      const double w = std::exp(-0.5 * d * d / (6.25 * 6.25));
      sum += w * f[static_cast<size_t>(mirror(j + d))];
      total += w;
    }
    EXPECT_NEAR(smoothed[static_cast<size_t>(j)](0, 0), sum / total, 1e-15);
  }
  o.sigma = 1e9;
  const double mean = (0.5 - 1.0 + 2.0 + 0.25) / 4;
  for (const Eigen::MatrixXd& g : geometry::SmoothMetric(grid, nodes, o)) EXPECT_NEAR(g(0, 0), mean, 1e-15);
}

TEST(SmoothMetric, ZeroSigmaAndBadInput) {
  const geometry::GridAxes grid{{Axis(5, 0, 1), Axis(4, 0, 1)}};
  std::vector<Eigen::MatrixXd> nodes;
  for (int64_t i = 0; i < grid.num_points(); ++i) nodes.push_back(Rotated(0.1 * double(i)));
  geometry::MetricSmoothingOptions o;
  o.sigma = 0;
  const auto same = geometry::SmoothMetric(grid, nodes, o);
  for (size_t i = 0; i < nodes.size(); ++i) EXPECT_EQ(same[i], nodes[i]);
  o.sigma = 0.1;
  EXPECT_THROW(geometry::SmoothMetric(grid, {nodes.begin(), nodes.end() - 1}, o), Error);
  geometry::GridAxes uneven = grid;
  uneven.axes[0][1] = 0.3;
  EXPECT_THROW(geometry::SmoothMetric(uneven, nodes, o), Error);
  o.sigma = -1;
  EXPECT_THROW(geometry::SmoothMetric(grid, nodes, o), Error);
}

}  // namespace
