// Geodesics on the metrics of random MDPs: sampled fields (spline of log g)
// of several seeds and the exact metric on the fly. Shooting, relaxation
// and the spectral solver are independent methods (ODE + Newton, discrete
// energy + Ceres, Chebyshev energy + L-BFGS), so their agreement checks
// each of them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_mdp.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/solvers/registry.h"

namespace {

using namespace taskgeo;

// The problem: 12 states, 3 actions, 2 features, alpha 0.3.
mdp::Mdp RandomMdp(uint64_t seed) {
  mdp::RandomMdpOptions o;
  o.num_states = 12;
  o.num_actions = 3;
  o.num_features = 2;
  o.seed = seed;
  return mdp::RandomErgodicMdp(o);
}

mdp::MaxEntOptions MaxEnt() {
  mdp::MaxEntOptions o;
  o.alpha = 0.3;
  return o;
}

const Eigen::Vector2d kFrom(-0.6, 0.5), kTo(0.7, -0.4);

std::shared_ptr<geometry::SampledMetric> SplineField(uint64_t seed, int resolution) {
  geometry::MetricFieldOptions fo;
  fo.maxent = MaxEnt();
  fo.progress = false;
  fo.threads = 2;
  geometry::SampledMetricOptions so;
  so.interpolation = geometry::SampledInterpolation::kSpline;
  return geometry::SampledMetric::FromField(
      geometry::SampleMetricField(RandomMdp(seed), geometry::GridAxes::Uniform(2, -1.0, 1.0, resolution), fo), so);
}

class RandomField : public ::testing::TestWithParam<uint64_t> {};

// Seeds 1 and 3 are where single shooting failed on the C1 field (flags
// -14 and -5: the start's trajectory left the box; a residual floor of
// 4.5e-10 above the 1.3e-10 tolerance).
TEST_P(RandomField, ShootingRelaxAndSpectralAgree) {
  const auto field = SplineField(GetParam(), 41);
  const auto shooting = solvers::MakeSolver("shooting")->Solve(*field, kFrom, kTo);
  const auto relax = solvers::MakeSolver("relax")->Solve(*field, kFrom, kTo);
  const auto spectral = solvers::MakeSolver("spectral")->Solve(*field, kFrom, kTo);
  std::printf("seed %llu: shooting %.12f (%.1f ms, %s)\n  relax %.12f spectral %.12f\n",
              static_cast<unsigned long long>(GetParam()), shooting.summary.length, shooting.summary.wall_ms,
              shooting.summary.message.c_str(), relax.summary.length, spectral.summary.length);
  EXPECT_TRUE(shooting.summary.tolerance_met);
  EXPECT_NEAR(relax.summary.length / shooting.summary.length, 1.0, 1e-8);
  EXPECT_NEAR(spectral.summary.length / shooting.summary.length, 1.0, 1e-6);
  // The returned path carries the length too (its own quadrature).
  EXPECT_NEAR(geometry::Length(*field, shooting.path, 1e-14) / shooting.summary.length, 1.0, 1e-8);
}

INSTANTIATE_TEST_SUITE_P(Seeds, RandomField, ::testing::Values(1u, 3u, 5u, 7u));

TEST(ExactRandomMetric, ShootingAndRelaxAgreeOnTheFly) {
  geometry::MdpMetricOptions o;
  o.maxent = MaxEnt();
  o.domain = geometry::Domain{Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1), false};
  const geometry::MdpMetric metric(RandomMdp(3), o);
  const auto shooting = solvers::MakeSolver("shooting")->Solve(metric, kFrom, kTo);
  const auto relax = solvers::MakeSolver("relax")->Solve(metric, kFrom, kTo);
  std::printf("exact metric, seed 3: shooting %.12f (%.0f ms), relax %.12f (%.0f ms)\n", shooting.summary.length,
              shooting.summary.wall_ms, relax.summary.length, relax.summary.wall_ms);
  EXPECT_TRUE(shooting.summary.tolerance_met);
  EXPECT_NEAR(relax.summary.length / shooting.summary.length, 1.0, 1e-8);
}

TEST(Shooting, AnExhaustedBudgetIsAnErrorNamingIt) {
  const auto field = SplineField(5, 21);
  solvers::GeodesicOptions o;
  o.shooting.max_evaluations = 200;
  try {
    solvers::MakeSolver("shooting", o)->Solve(*field, kFrom, kTo);
    ADD_FAILURE() << "a solve beyond its budget must throw";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("budget"), std::string::npos) << what;
    // A failed solve has no path: no length or energy is reported.
    EXPECT_EQ(what.find("length"), std::string::npos) << what;
  }
  // Relaxation takes a refused evaluation for a step out of the domain; the
  // budgeted metric says what happened.
  const geometry::BudgetedMetric budgeted(field, 1000, "--max-evaluations");
  EXPECT_THROW(solvers::MakeSolver("relax")->Solve(budgeted, kFrom, kTo), Error);
  EXPECT_TRUE(budgeted.exhausted());
  EXPECT_NE(budgeted.Exhausted().find("--max-evaluations"), std::string::npos);
}

}  // namespace
