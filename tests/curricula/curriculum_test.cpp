// Curricula (schedules, exact regret and its linear-response prediction, the
// regret-optimal lag schedule): identities and limits that hold whatever the
// grid world's numbers say about straight lines and geodesics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "taskgeo/core/error.h"
#include "taskgeo/curricula/optimal_schedule.h"
#include "taskgeo/curricula/regret.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/mdp/builders.h"

namespace {

using namespace taskgeo;
using namespace taskgeo::curricula;

CurriculumOptions Options(const std::string& agent, double alpha) {
  CurriculumOptions o;
  o.agent.model = AgentModelFromString(agent);
  o.alpha = alpha;
  return o;
}

mdp::Mdp SmallRandomMdp() {
  mdp::RandomMdpOptions ro;
  ro.num_states = 10;
  ro.seed = 3;
  return mdp::RandomErgodicMdp(ro);
}

TEST(Curriculum, RegretAndPredictionAreNonNegativeForEveryModel) {
  const mdp::Mdp grid = mdp::GridWorld({5, 0.1});
  const mdp::Mdp random = SmallRandomMdp();
  for (const char* agent : {"lag", "vi:1", "vi:10", "q:0.3", "q:0.9"}) {
    for (const mdp::Mdp* m : {&grid, &random}) {
      const Schedule s = LinearSchedule(Eigen::Vector2d(0.0, 0.8), Eigen::Vector2d(0.8, -0.3), 15);
      const CurriculumEvaluation ev = EvaluateCurriculum(*m, s, Options(agent, 0.3));
      ASSERT_EQ(ev.stages.size(), 16u);
      EXPECT_EQ(ev.stages[0].regret, 0.0);
      for (const CurriculumStage& st : ev.stages) {
        EXPECT_GE(st.regret, -1e-13) << agent;
        EXPECT_GE(st.predicted, 0.0) << agent;
      }
      EXPECT_GT(ev.cumulative_regret, 0.0) << agent;
      // Consistency checks of the bookkeeping (the values themselves are
      // compared with independent ones in reference_values_test.cpp).
      EXPECT_NEAR(ev.stages.back().cumulative_regret, ev.cumulative_regret, 1e-15);
      EXPECT_NEAR(ev.ratio, ev.cumulative_regret / ev.predicted_excess_work, 1e-15);
    }
  }
}

TEST(Curriculum, LagRegretIsTheBregmanIdentity) {
  const mdp::Mdp m = mdp::GridWorld();
  const Schedule s = LinearSchedule(Eigen::Vector2d(-0.4, 0.7), Eigen::Vector2d(0.6, -0.2), 20);
  const CurriculumEvaluation ev = EvaluateCurriculum(m, s, Options("lag", 0.2));
  mdp::MaxEntOptions mo;
  mo.alpha = 0.2;
  double worst = 0;
  for (int k = 1; k <= s.stages(); ++k) {
    const mdp::MaxEntSolution a = mdp::SolveMaxEnt(m, s.points.row(k - 1).transpose(), mo);
    const mdp::MaxEntSolution b = mdp::SolveMaxEnt(m, s.points.row(k).transpose(), mo);
    const Eigen::VectorXd step = (s.points.row(k) - s.points.row(k - 1)).transpose();
    worst = std::max(worst, std::abs(ev.stages[static_cast<size_t>(k)].regret -
                                     BregmanCost(a.gain, a.feature_mean.data(), b.gain, step.data(), 2)));
  }
  EXPECT_LT(worst, 1e-10);
}

TEST(Curriculum, SlowDrivingIsLinearResponse) {
  // A smooth MDP (no transition): regret ~ 1/K and regret / W -> constant.
  const mdp::Mdp m = SmallRandomMdp();
  std::vector<double> regret, ratio;
  for (int K : {10, 20, 40, 80, 160}) {
    const CurriculumEvaluation ev = EvaluateCurriculum(
        m, LinearSchedule(Eigen::Vector2d(-0.6, 0.4), Eigen::Vector2d(0.7, -0.5), K), Options("lag", 0.5));
    regret.push_back(ev.cumulative_regret * K);
    ratio.push_back(ev.ratio);
  }
  for (size_t i = 2; i < regret.size(); ++i) {
    // K * regret and the ratio converge: successive changes shrink (first order in 1/K).
    EXPECT_LT(std::abs(regret[i] - regret[i - 1]), 0.7 * std::abs(regret[i - 1] - regret[i - 2]));
    EXPECT_LT(std::abs(ratio[i] - ratio[i - 1]), 0.7 * std::abs(ratio[i - 1] - ratio[i - 2]));
  }
  EXPECT_LT(std::abs(regret.back() / regret[regret.size() - 2] - 1), 0.02);
  EXPECT_LT(std::abs(ratio.back() / ratio[ratio.size() - 2] - 1), 0.02);
  // And to what: sum_k (1/2) Delta^T Hess theta* Delta -> (1/(2K)) int_0^1 Delta^T Hess Delta dt
  // = (1/(2K)) Delta . (E_1[phi] - E_0[phi]) (the envelope identity), so K x regret tends to
  // (1/2) Delta . (E_1[phi] - E_0[phi]) with an O(1/K) error: Richardson's 2 R(160) - R(80)
  // removes it.
  mdp::MaxEntOptions mo;
  mo.alpha = 0.5;
  const Eigen::Vector2d from(-0.6, 0.4), to(0.7, -0.5);
  const double limit =
      0.5 * (to - from).dot(mdp::SolveMaxEnt(m, to, mo).feature_mean - mdp::SolveMaxEnt(m, from, mo).feature_mean);
  const double extrapolated = 2 * regret[4] - regret[3];
  std::printf("K x regret: %.10f (K = 160), extrapolated %.10f, limit %.10f, rel %.1e\n", regret[4], extrapolated,
              limit, extrapolated / limit - 1);
  EXPECT_NEAR(extrapolated / limit, 1.0, 4e-7);  // measured 3.9e-8, the O(1/K^2) remainder
}

TEST(Curriculum, ConstantMetricSpeedMatchesTheClosedFormOnTheHalfPlane) {
  // On the Poincare half-plane the vertical line is a geodesic with length
  // log(y / y0), so constant metric speed from (0, 0.5) to (0, 2) puts stage k
  // at y_k = 0.5 * 4^(k / K): a closed form, not the Length the schedule uses.
  const Schedule s = LinearMetricSpeedSchedule(*geometry::PoincareHalfPlane(), Eigen::Vector2d(0.0, 0.5),
                                               Eigen::Vector2d(0.0, 2.0), 10);
  ASSERT_EQ(s.stages(), 10);
  double worst = 0;
  for (int k = 0; k <= 10; ++k) {
    EXPECT_EQ(s.points(k, 0), 0.0);
    worst = std::max(worst, std::abs(s.points(k, 1) / (0.5 * std::pow(4.0, k / 10.0)) - 1));
  }
  std::printf("constant metric speed on the half-plane: worst stage |y_k / closed form - 1| = %.1e\n", worst);
  EXPECT_LT(worst, 5e-14);  // measured 4.9e-15
}

TEST(Curriculum, ScheduleCsvRoundTripsAndNamesBadValues) {
  const mdp::Mdp m = SmallRandomMdp();
  const CurriculumEvaluation ev = EvaluateCurriculum(
      m, LinearSchedule(Eigen::Vector2d(0.1, 0.2), Eigen::Vector2d(0.3, -0.4), 7), Options("vi:2", 0.4));
  const Schedule back = ScheduleFromCsv(ev.ToCsv(), 2);
  ASSERT_EQ(back.stages(), 7);
  EXPECT_EQ(back.kind, ScheduleKind::kFile);
  EXPECT_LT((back.points - LinearSchedule(Eigen::Vector2d(0.1, 0.2), Eigen::Vector2d(0.3, -0.4), 7).points)
                .cwiseAbs()
                .maxCoeff(),
            1e-16);
  try {
    ScheduleFromCsv("t,lambda_1,lambda_2\n0,0.1,0.2\n1,0.3,zz\n", 2, "s.csv");
    FAIL() << "bad value accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3 lambda_2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ScheduleFromCsv("lambda_1\n0.1\n0.2\n", 2), Error);
  EXPECT_THROW(ScheduleFromCsv("lambda_1,lambda_2\n0.1,0.2\n", 2), Error);
  EXPECT_THROW(FromString<ScheduleKind>("straight"), Error);
  EXPECT_EQ(FromString<ScheduleKind>("linear-metric-speed"), ScheduleKind::kLinearMetricSpeed);
}

// The regret-optimal lag schedule on a small grid world's lattice.
struct Lattice {
  mdp::Mdp mdp = mdp::GridWorld({4, 0.0});
  double alpha = 0.3;
  geometry::MetricField field;
  Lattice() {
    geometry::MetricFieldOptions o;
    o.maxent.alpha = alpha;
    o.progress = false;
    o.threads = 1;
    field = geometry::SampleMetricField(mdp, geometry::GridAxes::Uniform(2, -1.0, 1.0, 15), o);
  }
  Eigen::VectorXd Node(int i, int j) const { return field.grid.Point(int64_t(i) * 15 + j); }
};

TEST(OptimalSchedule, LatticeDpBeatsEveryOtherLatticeScheduleAndRefinementDoesNotHurt) {
  const Lattice lat;
  const int K = 12;
  // Across the first-order line lambda_1 = lambda_2 > 0 (nodes on it included).
  const Eigen::VectorXd from = lat.Node(7, 13), to = lat.Node(13, 7);
  RegretOptimalScheduleOptions oo;
  oo.stages = K;
  oo.radius = 2.0;
  RegretOptimalScheduleSummary summary;
  const Schedule dp = LatticeOptimalSchedule(lat.field, from, to, oo, &summary);
  ASSERT_EQ(dp.stages(), K);
  const CurriculumOptions lag = Options("lag", lat.alpha);
  const double best = EvaluateCurriculum(lat.mdp, dp, lag).cumulative_regret;
  // Independent solves agree on a stage through the metastable diagonal only
  // to ~ Bellman residual x mixing time in E[phi] (1e-12 x ~1e3 here).
  const double agree = 1e-9;
  EXPECT_NEAR(best, summary.lattice_cost, agree);

  // Other lattice schedules with the same K and steps within the radius.
  std::vector<Schedule> others;
  {
    Schedule s = LinearSchedule(from, to, K);  // the straight line, snapped to nodes
    for (int k = 0; k <= K; ++k)
      for (int d = 0; d < 2; ++d) s.points(k, d) = -1 + std::round((s.points(k, d) + 1) * 7) / 7;
    others.push_back(s);
  }
  std::mt19937 rng(7);
  for (int trial = 0; trial < 12; ++trial) {
    // A random walk of unit and diagonal steps (|d| <= sqrt 2 < radius) that
    // reaches `to` at stage K: the 12 needed moves, shuffled with stays.
    std::vector<std::pair<int, int>> moves;
    for (int q = 0; q < 6; ++q) moves.push_back(trial % 2 ? std::make_pair(1, -1) : std::make_pair(1, 0));
    if (trial % 2 == 0)
      for (int q = 0; q < 6; ++q) moves.push_back({0, -1});
    while (static_cast<int>(moves.size()) < K) moves.push_back({0, 0});
    std::shuffle(moves.begin(), moves.end(), rng);
    Schedule s;
    s.kind = ScheduleKind::kFile;
    s.points.resize(K + 1, 2);
    int i = 7, j = 13;
    s.points.row(0) = lat.Node(i, j).transpose();
    for (int k = 0; k < K; ++k) {
      i += moves[static_cast<size_t>(k)].first;
      j += moves[static_cast<size_t>(k)].second;
      s.points.row(k + 1) = lat.Node(i, j).transpose();
    }
    ASSERT_LT((s.points.row(K).transpose() - to).norm(), 1e-12);
    others.push_back(s);
  }
  for (const Schedule& s : others) EXPECT_LE(best, EvaluateCurriculum(lat.mdp, s, lag).cumulative_regret + agree);

  RegretOptimalScheduleSummary refined_summary;
  oo.max_iterations = 20;
  const Schedule refined = RefineOptimalSchedule(lat.mdp, dp, lat.alpha, oo, &refined_summary);
  const double after = EvaluateCurriculum(lat.mdp, refined, lag).cumulative_regret;
  std::printf("%s\n%s\n", summary.BriefReport().c_str(), refined_summary.BriefReport().c_str());
  EXPECT_LE(after, best + agree);
  EXPECT_NEAR(after, refined_summary.refined_cost, agree);
  EXPECT_NEAR(refined_summary.initial_exact_cost, best, agree);
  for (const char* agent : {"vi:3", "q:0.5"})
    EXPECT_GE(EvaluateCurriculum(lat.mdp, refined, Options(agent, lat.alpha)).cumulative_regret, 0.0);
}

// Off the first-order line (both weights negative) the lattice's whole-cell
// steps cost more than the straight line; OptimalSchedule refines from both and
// must not lose to either start.
TEST(OptimalSchedule, NeverCostsMoreThanTheStraightLine) {
  const Lattice lat;
  const int K = 12;
  for (const auto& [from, to] :
       {std::make_pair(lat.Node(1, 4), lat.Node(4, 1)), std::make_pair(lat.Node(7, 13), lat.Node(13, 7))}) {
    RegretOptimalScheduleOptions oo;
    oo.stages = K;
    oo.radius = 2.0;
    oo.max_iterations = 20;
    RegretOptimalScheduleSummary summary;
    const Schedule best = RegretOptimalSchedule(lat.mdp, lat.field, from, to, oo, &summary);
    const CurriculumOptions lag = Options("lag", lat.alpha);
    const double cost = EvaluateCurriculum(lat.mdp, best, lag).cumulative_regret;
    const double line = EvaluateCurriculum(lat.mdp, LinearSchedule(from, to, K), lag).cumulative_regret;
    std::printf("%s\n", summary.BriefReport().c_str());
    EXPECT_LE(cost, line + 1e-9);
    EXPECT_NEAR(cost, summary.refined_cost, 1e-9);
    EXPECT_LE(summary.refined_cost, summary.other_start_cost);
    EXPECT_TRUE(summary.start == "lattice" || summary.start == "straight line") << summary.start;
  }
}

TEST(OptimalSchedule, RejectsEndsOffTheLatticeAndOutOfReach) {
  const Lattice lat;
  RegretOptimalScheduleOptions oo;
  oo.stages = 2;
  oo.radius = 1.0;
  try {
    LatticeOptimalSchedule(lat.field, Eigen::Vector2d(0.05, 0.0), lat.Node(7, 7), oo);
    FAIL() << "off-lattice end accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("0.05"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LatticeOptimalSchedule(lat.field, lat.Node(0, 0), lat.Node(14, 14), oo), Error);
  oo.radius = 0.5;
  EXPECT_THROW(LatticeOptimalSchedule(lat.field, lat.Node(0, 0), lat.Node(1, 1), oo), Error);
}

}  // namespace
