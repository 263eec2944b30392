// Curricula in a 3-D task space: the grid world with three corner goals
// (docs/model.md), its exact lag regret against the Bregman identity and its
// linear-response limit, and constant-speed schedules on the hyperbolic
// 3-space.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taskgeo/curricula/agent.h"
#include "taskgeo/curricula/optimal_schedule.h"
#include "taskgeo/curricula/regret.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/path.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/maxent.h"

namespace {

using namespace taskgeo;
using namespace taskgeo::curricula;

CurriculumOptions Lag(double alpha) {
  CurriculumOptions o;
  o.agent.model = AgentModelFromString("lag");
  o.alpha = alpha;
  return o;
}

TEST(Curriculum3d, LagRegretIsTheBregmanIdentity) {
  const mdp::Mdp m = mdp::GridWorld({5, 0.1, 3});
  const Schedule s = LinearSchedule(Eigen::Vector3d(-0.4, 0.7, 0.1), Eigen::Vector3d(0.6, -0.2, 0.5), 12);
  const CurriculumEvaluation ev = EvaluateCurriculum(m, s, Lag(0.3));
  ASSERT_EQ(ev.stages.size(), 13u);
  ASSERT_EQ(ev.stages[3].lambda.size(), 3);
  mdp::MaxEntOptions mo;
  mo.alpha = 0.3;
  double worst = 0;
  for (int k = 1; k <= s.stages(); ++k) {
    const mdp::MaxEntSolution a = mdp::SolveMaxEnt(m, s.points.row(k - 1).transpose(), mo);
    const mdp::MaxEntSolution b = mdp::SolveMaxEnt(m, s.points.row(k).transpose(), mo);
    const Eigen::VectorXd step = (s.points.row(k) - s.points.row(k - 1)).transpose();
    worst = std::max(worst, std::abs(ev.stages[static_cast<size_t>(k)].regret -
                                     BregmanCost(a.gain, a.feature_mean.data(), b.gain, step.data(), 3)));
  }
  EXPECT_LT(worst, 1e-10);
  EXPECT_GT(ev.cumulative_regret, 0.0);
}

TEST(Curriculum3d, SlowDrivingIsLinearResponse) {
  // Off the first-order surfaces (one corner's weight clearly largest): K *
  // regret and regret / W converge as K grows.
  const mdp::Mdp m = mdp::GridWorld({4, 0.1, 3});
  std::vector<double> regret, ratio;
  for (int K : {10, 20, 40, 80}) {
    const CurriculumEvaluation ev = EvaluateCurriculum(
        m, LinearSchedule(Eigen::Vector3d(0.9, 0.1, -0.2), Eigen::Vector3d(1.0, -0.3, 0.4), K), Lag(0.5));
    regret.push_back(ev.cumulative_regret * K);
    ratio.push_back(ev.ratio);
    std::printf("K = %3d: K * regret %.10f, regret / W %.10f\n", K, regret.back(), ratio.back());
  }
  for (size_t i = 2; i < regret.size(); ++i) {
    EXPECT_LT(std::abs(regret[i] - regret[i - 1]), 0.7 * std::abs(regret[i - 1] - regret[i - 2]));
    EXPECT_LT(std::abs(ratio[i] - ratio[i - 1]), 0.7 * std::abs(ratio[i - 1] - ratio[i - 2]));
  }
  EXPECT_LT(std::abs(regret.back() / regret[regret.size() - 2] - 1), 0.02);
  // The limit, as in curriculum_test.cpp: (1/2) Delta . (E_1[phi] - E_0[phi]), met by
  // Richardson's 2 R(80) - R(40) up to its O(1/K^2) remainder.
  mdp::MaxEntOptions mo;
  mo.alpha = 0.5;
  const Eigen::Vector3d from(0.9, 0.1, -0.2), to(1.0, -0.3, 0.4);
  const double limit =
      0.5 * (to - from).dot(mdp::SolveMaxEnt(m, to, mo).feature_mean - mdp::SolveMaxEnt(m, from, mo).feature_mean);
  const double extrapolated = 2 * regret[3] - regret[2];
  std::printf("K x regret extrapolated %.10f, limit %.10f, rel %.1e\n", extrapolated, limit, extrapolated / limit - 1);
  EXPECT_NEAR(extrapolated / limit, 1.0, 3e-8);  // measured 2.5e-9
}

TEST(Curriculum3d, ConstantMetricSpeedMatchesTheClosedFormOnTheHalfSpace) {
  // On the straight line from a to b the hyperbolic metric's arc length is
  // |b - a| / (z_b - z_a) log(z / z_a), so constant metric speed puts stage k at
  // height z_k = z_a (z_b / z_a)^(k / K), on the line: a closed form, not the
  // Length the schedule is built from.
  const Eigen::Vector3d a(-1, 0.2, 0.3), b(1, -0.3, 1.5);
  const Schedule s = LinearMetricSpeedSchedule(*geometry::HyperbolicHalfSpace(3), a, b, 10);
  ASSERT_EQ(s.stages(), 10);
  double worst = 0;
  for (int k = 0; k <= 10; ++k) {
    const double z = 0.3 * std::pow(5.0, k / 10.0);
    const Eigen::Vector3d expected = a + (b - a) * (z - a[2]) / (b[2] - a[2]);
    worst = std::max(worst, (s.points.row(k).transpose() - expected).norm());
  }
  std::printf("constant metric speed on the half-space: worst stage distance from the closed form %.1e\n", worst);
  EXPECT_LT(worst, 3e-14);  // measured 3.3e-15
}

// The regret-optimal lag schedule over a 3-D field (the layered DP over
// the field's nodes, then refined) never loses to the straight line.
TEST(OptimalSchedule3d, NeverCostsMoreThanTheStraightLine) {
  const mdp::Mdp m = mdp::GridWorld({4, 0.1, 3});
  geometry::MetricFieldOptions fo;
  fo.progress = false;
  fo.threads = 2;
  fo.maxent.alpha = 0.3;
  const geometry::MetricField field = geometry::SampleMetricField(m, geometry::GridAxes::Uniform(3, -1.0, 1.0, 5), fo);
  const Eigen::Vector3d from(-1.0, 0.5, 0.0), to(0.5, -1.0, 0.5);  // nodes of the 5^3 grid
  const int K = 8;
  RegretOptimalScheduleOptions oo;
  oo.stages = K;
  oo.radius = 1.8;
  oo.max_iterations = 10;
  RegretOptimalScheduleSummary summary;
  const Schedule best = RegretOptimalSchedule(m, field, from, to, oo, &summary);
  ASSERT_EQ(best.dimension(), 3);
  const double cost = EvaluateCurriculum(m, best, Lag(0.3)).cumulative_regret;
  const double line = EvaluateCurriculum(m, LinearSchedule(from, to, K), Lag(0.3)).cumulative_regret;
  std::printf("%s\n", summary.BriefReport().c_str());
  EXPECT_LE(cost, line + 1e-9);
  EXPECT_NEAR(cost, summary.refined_cost, 1e-9);
  EXPECT_LE(summary.refined_cost, summary.other_start_cost);
}

}  // namespace
