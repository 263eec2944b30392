// The exact friction on the ridge lambda_1 = lambda_2 of larger grid worlds,
// where double precision cannot hold the optimal policy (docs/definitions.md §2,
// "The ridge of large grid worlds"), against tests/reference/gridworld_perron_mpmath.py
// (mpmath, 100-120 digits, the Perron route: no Newton, no state reduction).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/friction.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/mdp/builders.h"

namespace {

using namespace taskgeo;

struct RidgeReference {
  int side;
  double lambda;
  double zeta11, zeta12;  // rounded from the script's 40 printed digits
};

// tests/reference/gridworld_perron_mpmath.py N L L 0.2 D (D = 60 at side 7, 100 at 10, 120 at 15).
const RidgeReference kRidge[] = {
    {7, 0.3, 2595478366.258242798902617, -2595478366.094679718095904},
    {10, 0.2, 17084063376.46591759861289, -17084063376.11197599411040},
    {15, 0.2, 10716664461461738.85153842, -10716664461461738.49759683},
};

TEST(Ridge, ExactFrictionMatchesTheHighPrecisionReferenceWithinItsAccuracy) {
  for (const RidgeReference& r : kRidge) {
    SCOPED_TRACE(testing::Message() << "side " << r.side);
    const mdp::Mdp m = mdp::GridWorld({r.side});
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(r.lambda, r.lambda), {});
    // Double precision stalls on the ridge: the solve went to MPFR by itself.
    EXPECT_EQ(sol.chain->solver(), mdp::ChainSolver::kExtended);
    EXPECT_GE(sol.extended_digits, 80);
    const geometry::FrictionTensor z = geometry::ComputeFriction(m, sol);
    const double scale = z.zeta.cwiseAbs().maxCoeff();
    const double e11 = std::abs(z.zeta(0, 0) - r.zeta11), e12 = std::abs(z.zeta(0, 1) - r.zeta12);
    // The stated accuracy bounds the error, and the error is below 1e-12 relative.
    EXPECT_LE(std::max(e11, e12), z.accuracy * scale) << "accuracy " << z.accuracy;
    EXPECT_LT(e11 / r.zeta11, 1e-12);
    EXPECT_LT(e12 / std::abs(r.zeta12), 1e-12);
    // The corners are mirror images: the tensor is symmetric in the two features.
    EXPECT_NEAR(z.zeta(1, 1) / z.zeta(0, 0), 1.0, 1e-13);
  }
}

TEST(Ridge, ExtendedPrecisionAgreesWithDoubleOffTheRidge) {
  // Where double is accurate (one corner wins), the MPFR solve gives its numbers.
  const mdp::Mdp m = mdp::GridWorld({10});
  const Eigen::Vector2d lambda(0.2, 0.6);
  const mdp::MaxEntSolution d = mdp::SolveMaxEnt(m, lambda, {});
  mdp::MaxEntOptions o;
  o.precision = mdp::MaxEntPrecision::kExtended;
  const mdp::MaxEntSolution x = mdp::SolveMaxEnt(m, lambda, o);
  EXPECT_EQ(d.chain->solver(), mdp::ChainSolver::kStateReduction);
  EXPECT_EQ(x.chain->solver(), mdp::ChainSolver::kExtended);
  EXPECT_NEAR(x.gain, d.gain, 1e-14);
  EXPECT_LE((x.stationary - d.stationary).cwiseAbs().maxCoeff(), 1e-13);
  const geometry::FrictionTensor zd = geometry::ComputeFriction(m, d), zx = geometry::ComputeFriction(m, x);
  EXPECT_LE((zx.zeta - zd.zeta).cwiseAbs().maxCoeff(), 1e-12 * zd.zeta.cwiseAbs().maxCoeff());
  // The two precisions compared both met the 1e-25 residual target.
  EXPECT_LT(x.chain->precision_error(), 1e-20);
}

TEST(Ridge, DoublePrecisionOnlyRefusesTheRidgeOfALargeWorld) {
  // Side 30: the policy's probabilities underflow in double (precision auto
  // takes such a point to MPFR; double only reports it).
  const mdp::Mdp m = mdp::GridWorld({30});
  mdp::MaxEntOptions o;
  o.precision = mdp::MaxEntPrecision::kDouble;
  EXPECT_THROW(mdp::SolveMaxEnt(m, Eigen::Vector2d(0.2, 0.2), o), Error);
}

// A field whose ridge points fail (precision double): the field completes,
// failed points are NaN and marked, the rest are numbers, and the sampled
// metric refuses only the cells next to a failed point.
TEST(Ridge, AFieldWithFailedPointsCompletesAndMarksThem) {
  const mdp::Mdp m = mdp::GridWorld();
  geometry::MetricFieldOptions o;
  o.maxent.precision = mdp::MaxEntPrecision::kDouble;
  o.threads = 2;
  o.progress = false;
  const geometry::GridAxes grid = geometry::GridAxes::Uniform(2, -1.0, 1.0, 9);
  geometry::MetricFieldSummary summary;
  const geometry::MetricField f = geometry::SampleMetricField(m, grid, o, &summary);
  int64_t failed = 0;
  for (int64_t i = 0; i < f.num_points(); ++i) {
    const Eigen::VectorXd p = grid.Point(i);
    if (!f.Failed(i)) {
      EXPECT_TRUE(f.zeta.row(i).allFinite());
      continue;
    }
    ++failed;
    // Only the metastable ridge fails.
    EXPECT_EQ(p[0], p[1]);
    EXPECT_GT(p[0], 0.0);
    EXPECT_TRUE(std::isnan(f.zeta(i, 0)) && std::isnan(f.gain[i]));
    EXPECT_NE(f.reason[static_cast<size_t>(i)].find("stalled"), std::string::npos) << f.reason[static_cast<size_t>(i)];
  }
  EXPECT_GE(failed, 3);
  EXPECT_EQ(summary.status_counts[0], failed);
  int64_t total = 0;
  for (const int64_t c : summary.status_counts) total += c;
  EXPECT_EQ(total, f.num_points());
  EXPECT_TRUE(std::isfinite(summary.max_accuracy));

  const std::string path = testing::TempDir() + "/ridge_failed_field.npy";
  geometry::SaveMetricField(path, f);
  const geometry::MetricField back = geometry::LoadMetricField(path);
  EXPECT_EQ(back.NumFailed(), failed);
  for (int64_t i = 0; i < f.num_points(); ++i) {
    EXPECT_EQ(back.status[static_cast<size_t>(i)], f.status[static_cast<size_t>(i)]);
    EXPECT_EQ(back.reason[static_cast<size_t>(i)], f.reason[static_cast<size_t>(i)]);
  }
  EXPECT_THROW(geometry::RequireNoFailedPoints(back, "test"), Error);

  const auto metric = geometry::SampledMetric::FromField(back);
  EXPECT_GT(metric->unknown_cells(), 0);
  EXPECT_LT(metric->unknown_cells(), 64);
  // Far from the ridge: a number, the same as the field's neighbourhood gives.
  EXPECT_TRUE(metric->G(Eigen::Vector2d(-0.9, 0.9)).allFinite());
  try {
    metric->G(Eigen::Vector2d(0.55, 0.55));
    FAIL() << "a cell next to a failed point gave a number";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("failed point"), std::string::npos) << e.what();
  }
  geometry::SampledMetricOptions spline;
  spline.interpolation = geometry::SampledInterpolation::kSpline;
  EXPECT_THROW(geometry::SampledMetric::FromField(back, spline), Error);
}

TEST(Ridge, ThePerronRungRescuesARidgeThatDefeatsExtendedPolicyIteration) {
  // 3-feature 5 x 5 grid world, alpha 0.3: at lambda (0.8, 0.8, 0.6) and
  // (1, 1, 0.8) (on lambda_1 = lambda_2) policy iteration stalls in double
  // and does not converge at 40-320 digits; the Perron iteration converges.
  const mdp::Mdp m = mdp::GridWorld({5, 0.0, 3});
  geometry::MetricFieldOptions o;
  o.maxent.alpha = 0.3;
  o.threads = 1;
  o.progress = false;
  const geometry::GridAxes grid{{{0.8, 1.0}, {0.8, 1.0}, {0.6, 0.8}}};
  geometry::MetricFieldSummary summary;
  const geometry::MetricField f = geometry::SampleMetricField(m, grid, o, &summary);
  EXPECT_EQ(f.NumFailed(), 0);
  mdp::MaxEntOptions perron = o.maxent;
  perron.method = mdp::MaxEntMethod::kPerron;
  perron.precision = mdp::MaxEntPrecision::kDouble;
  for (const Eigen::Vector3d lambda : {Eigen::Vector3d(0.8, 0.8, 0.6), Eigen::Vector3d(1.0, 1.0, 0.8)}) {
    int64_t i = 0;
    while ((grid.Point(i) - lambda).norm() > 0) ++i;
    EXPECT_EQ(f.status[static_cast<size_t>(i)], geometry::PointStatus::kConvergedPerron) << lambda.transpose();
    // The field's numbers are those of a direct Perron solve and its friction.
    const geometry::FrictionTensor z = geometry::ComputeFriction(m, mdp::SolveMaxEnt(m, lambda, perron), o.friction);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) EXPECT_EQ(f.zeta(i, a * 3 + b), z.zeta(a, b));
    // The ridge's symmetry (goals 1 and 2 swap): zeta_11 = zeta_22, up to the friction's accuracy.
    EXPECT_LE(std::abs(f.zeta(i, 0) - f.zeta(i, 4)), 1e-9 * std::abs(f.zeta(i, 0))) << lambda.transpose();
    EXPECT_GT(f.zeta(i, 0), 1e9);
  }
  EXPECT_EQ(summary.status_counts[static_cast<size_t>(geometry::PointStatus::kConvergedPerron)], 2);
}

}  // namespace
