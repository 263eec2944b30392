// Exact 1-D annealing on tabular MDPs (definitions §5): the thermodynamic identities
// behind the schedules, the estimator against the exact friction, and what
// theory guarantees about the regret-optimal schedule.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "../reference/reference_values.h"
#include "taskgeo/core/error.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/rl/anneal.h"

namespace {

using namespace taskgeo;
using namespace taskgeo::rl;

mdp::Mdp SmallGrid() { return mdp::GridWorld({5, 0.0}); }
Eigen::VectorXd GridReward(const mdp::Mdp& m) { return m.Reward(Eigen::Vector2d(1.0, 0.5)); }
mdp::Mdp RandomMdp() {
  mdp::RandomMdpOptions o;
  o.num_states = 10;
  o.num_actions = 3;
  o.seed = 3;
  return mdp::RandomErgodicMdp(o);
}

TEST(TemperaturePoint, CurvatureIsTheDerivativeOfTheRewardRate) {
  // theta_s'' = E[A_r^2] (policy-gradient identity) against central
  // differences of theta_s' = E[r], on stochastic dynamics; and, for
  // deterministic dynamics, the two-sided reward autocovariance sum.
  const mdp::Mdp rm = RandomMdp();
  const Eigen::VectorXd rr = rm.Reward(Eigen::Vector2d(1.0, 0.5));
  for (double beta : {0.5, 2.0, 6.0}) {
    const double h = 1e-5 * beta;
    const TemperaturePoint p = ExactTemperaturePoint(rm, rr, beta, {}, true);
    const double fd = (ExactTemperaturePoint(rm, rr, beta + h, {}, false).reward_rate -
                       ExactTemperaturePoint(rm, rr, beta - h, {}, false).reward_rate) /
                      (2 * h);
    EXPECT_NEAR(p.curvature / fd, 1.0, 1e-7) << "beta " << beta;
    EXPECT_NEAR(p.scaled_gain, beta * p.reward_rate + p.entropy_rate, 1e-12);
  }
  const mdp::Mdp g = mdp::GridWorld();
  for (double beta : {5.0, 10.0, 20.0}) {
    const TemperaturePoint p = ExactTemperaturePoint(g, GridReward(g), beta, {}, true);
    EXPECT_NEAR(p.curvature / p.two_sided, 1.0, 1e-8) << "beta " << beta;
  }
}

TEST(TemperaturePoint, LagAgentRegretIsTheScaledBregmanDivergence) {
  // regret_k = [theta_s(b_k) - theta_s(b_{k-1}) - (b_k - b_{k-1}) theta_s'(b_{k-1})] / b_k
  for (const bool grid : {true, false}) {
    const mdp::Mdp m = grid ? mdp::GridWorld() : RandomMdp();
    const Eigen::VectorXd r = grid ? GridReward(m) : m.Reward(Eigen::Vector2d(1.0, 0.5));
    std::vector<double> alphas;
    for (int k = 0; k <= 12; ++k) alphas.push_back(0.2 * std::pow(0.1, k / 12.0));
    curricula::AgentOptions ao;
    const curricula::AgentRun run = curricula::RunAgent(m, curricula::TemperatureStages(r, alphas), ao);
    double worst = 0;
    for (size_t k = 1; k < alphas.size(); ++k) {
      const TemperaturePoint a = ExactTemperaturePoint(m, r, 1 / alphas[k - 1], {}, false);
      const TemperaturePoint b = ExactTemperaturePoint(m, r, 1 / alphas[k], {}, false);
      worst = std::max(worst, std::abs(LagStepRegret(a, b) - run.stages[k].regret));
      // Below alpha ~ 0.03 on the grid world the step's regret is under the
      // rounding of the gains (reward variance ~1e-10): zero, never negative.
      EXPECT_GE(run.stages[k].regret, 0.0);
    }
    EXPECT_LT(worst, 1e-10) << (grid ? "grid world" : "random MDP");
  }
}

// Mean of R independent estimates within 3 of their own standard errors of
// the exact zeta, for each N and each consistent estimator (Sokal at the
// given c, Geyer's initial monotone sequence; batch means at N = 50000,
// where its batches of 223 outlast the correlations); the full window's
// spread is reported against Sokal's.
void CheckEstimator(const mdp::Mdp& m, const Eigen::VectorXd& r, double beta, double sokal_c) {
  const TemperaturePoint p = ExactTemperaturePoint(m, r, beta, {}, true);
  const int R = 16;
  const FrictionWindow windows[] = {FrictionWindow::kSokal, FrictionWindow::kReferenceCode,
                                    FrictionWindow::kGeyerMonotone, FrictionWindow::kBatchMeans};
  for (int64_t N : {500, 5000, 50000}) {
    SCOPED_TRACE(testing::Message() << m.name() << ", N = " << N);
    double spread[4];
    for (int w = 0; w < 4; ++w) {
      RewardFrictionEstimator est(FrictionOptions{windows[w], sokal_c});
      double sum = 0, sum2 = 0;
      for (int i = 0; i < R; ++i) {
        const std::vector<double> x =
            SampleRewardSeries(m, p.solution.policy, p.solution.pair_distribution, r, N, 1000 + uint64_t(i));
        const RewardFriction f = est.Estimate(x.data(), N);
        sum += f.one_sided;
        sum2 += f.one_sided * f.one_sided;
      }
      const double mean = sum / R, sd = std::sqrt(std::max(0.0, sum2 / R - mean * mean) * R / (R - 1));
      spread[w] = sd;
      const bool checked = w == 0 || w == 2 || (w == 3 && N == 50000);
      if (checked) {
        EXPECT_LT(std::abs(mean - p.friction), 3 * sd / std::sqrt(R))
            << ToString(windows[w]) << ": mean " << mean << " exact " << p.friction;
      }
    }
    if (N == 50000) {
      EXPECT_GT(spread[1], 3 * spread[0]);
    }
  }
}

TEST(FrictionEstimator, AgreesWithTheExactFrictionWithinItsErrorBars) {
  const mdp::Mdp g = SmallGrid();
  CheckEstimator(g, GridReward(g), 3.0, 5.0);
  // This MDP's reward autocovariance changes sign after lag 1: Sokal's
  // c = 5 stops at M = 3 and misses ~4% of zeta (docs/mew.md), c = 50 does not.
  const mdp::Mdp rm = RandomMdp();
  CheckEstimator(rm, rm.Reward(Eigen::Vector2d(1.0, 0.5)), 2.0, 50.0);
}

AnnealResult Anneal(const mdp::Mdp& m, const Eigen::VectorXd& r, TemperatureSchedule s, int steps,
                    MewConvention c = MewConvention::kText, double eps = 1e-8) {
  AnnealOptions o;
  o.schedule = s;
  o.steps = steps;
  o.convention = c;
  o.eps = eps;
  o.optimal.grid_points = 400;
  return RunAnnealing(m, r, o);
}

TEST(Annealing, EveryScheduleSpansAlpha0ToAlphaFinalAndNoneBeatsTheOptimum) {
  for (const bool grid : {true, false}) {
    const mdp::Mdp m = grid ? SmallGrid() : RandomMdp();
    const Eigen::VectorXd r = grid ? GridReward(m) : m.Reward(Eigen::Vector2d(1.0, 0.5));
    SCOPED_TRACE(m.name());
    const int S = 20;
    const AnnealResult best = Anneal(m, r, TemperatureSchedule::kOptimal, S);
    EXPECT_LE(best.optimal.regret, best.optimal.grid_regret);
    EXPECT_NEAR(best.cumulative_regret, best.optimal.regret, 1e-10);  // agent model vs Bregman formula
    std::vector<AnnealResult> others;
    for (TemperatureSchedule s :
         {TemperatureSchedule::kLinearBeta, TemperatureSchedule::kExponential, TemperatureSchedule::kEntropyTarget})
      others.push_back(Anneal(m, r, s, S));
    for (MewConvention c :
         {MewConvention::kText, MewConvention::kAlgorithm1, MewConvention::kReferenceCode, MewConvention::kBregman})
      others.push_back(Anneal(m, r, TemperatureSchedule::kMew, S, c));
    for (const AnnealResult& o : others) {
      SCOPED_TRACE(o.BriefReport());
      ASSERT_EQ(o.alphas.size(), size_t(S) + 1);
      EXPECT_EQ(o.alphas.front(), 0.2);
      EXPECT_EQ(o.final_alpha, 0.02);
      EXPECT_LE(std::abs(o.calibration_mismatch), 1e-12);
      EXPECT_LT(best.cumulative_regret, o.cumulative_regret);
    }
  }
}

TEST(Annealing, BregmanScheduleApproachesTheOptimumAsStepsGrow) {
  // eps = 0: with eps = 1e-8 the rule's step is capped wherever the reward
  // variance falls below eps, which costs a fixed fraction (docs/mew.md).
  const mdp::Mdp m = SmallGrid();
  const Eigen::VectorXd r = GridReward(m);
  std::vector<double> excess;
  for (int S : {10, 20, 40, 80}) {
    const double opt = Anneal(m, r, TemperatureSchedule::kOptimal, S).cumulative_regret;
    const double bregman = Anneal(m, r, TemperatureSchedule::kMew, S, MewConvention::kBregman, 0.0).cumulative_regret;
    EXPECT_GE(bregman, opt);
    excess.push_back(bregman / opt - 1);
  }
  for (size_t i = 1; i < excess.size(); ++i) EXPECT_LT(excess[i], excess[i - 1]);
  // First order in 1/S: eight times the steps, under a quarter of the excess.
  EXPECT_LT(excess.back(), 0.25 * excess.front());
}

TEST(Annealing, SchedulerDrivenByTheEstimatorTracksTheExactOne) {
  // Where the reward keeps fluctuating (this random MDP, alpha 0.5 -> 0.1),
  // N = 5000 fresh rewards per stage (Sokal, c = 50) keep every beta within
  // 2% of the schedule driven by the exact friction (0.84% measured; on the
  // grid world's cold end the estimate is 0 and it does not track:
  // docs/mew.md).
  const mdp::Mdp m = RandomMdp();
  const Eigen::VectorXd r = m.Reward(Eigen::Vector2d(1.0, 0.5));
  AnnealOptions o;
  o.steps = 20;
  o.alpha0 = 0.5;
  o.alpha_final = 0.1;
  const AnnealResult exact = RunAnnealing(m, r, o);
  o.friction = FrictionSource::kSampled;
  o.samples = 5000;
  o.sokal_c = 50;
  const AnnealResult sampled = RunAnnealing(m, r, o);
  ASSERT_EQ(sampled.alphas.size(), exact.alphas.size());
  for (size_t k = 0; k < exact.alphas.size(); ++k) EXPECT_NEAR(exact.alphas[k] / sampled.alphas[k], 1.0, 0.02) << k;
  EXPECT_NEAR(sampled.cumulative_regret / exact.cumulative_regret, 1.0, 0.02);
  EXPECT_EQ(sampled.friction_stderr.size(), size_t(o.steps));
}

TEST(Annealing, OneStepOptimumIsTheDirectJump) {
  // With one stage the schedule has no freedom: its regret is the lag regret
  // of the direct jump, theta*(1/50) - theta^{pi*(1/5)}(1/50), computed by
  // tests/reference/make_reference.py (mpmath, 60 digits). Measured agreement
  // 9e-14 relative (1.2e-16 absolute on 1.3e-3); the bound is 1e-12.
  namespace ref = taskgeo_reference;
  const mdp::Mdp m = SmallGrid();
  const Eigen::VectorXd r = GridReward(m);
  const OptimalLagScheduleResult o =
      OptimalLagSchedule(m, r, ref::kTemperatureStepBeta0, ref::kTemperatureStepBeta1, 1, {});
  ASSERT_EQ(o.betas.size(), 2u);
  std::printf("one-step regret %.17g, reference %.17g\n", o.regret, ref::kTemperatureStepRegret);
  EXPECT_NEAR(o.regret / ref::kTemperatureStepRegret, 1.0, 1e-12);
}

TEST(Annealing, RejectsBadOptionsByName) {
  const mdp::Mdp m = SmallGrid();
  AnnealOptions o;
  o.alpha_final = 0.3;
  try {
    RunAnnealing(m, GridReward(m), o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("alpha_final"), std::string::npos) << e.what();
  }
  EXPECT_THROW(FromString<TemperatureSchedule>("cosine"), Error);
  EXPECT_EQ(FromString<TemperatureSchedule>(ToString(TemperatureSchedule::kEntropyTarget)),
            TemperatureSchedule::kEntropyTarget);
}

// The help texts' lists come from the spelling table: every listed name parses
// back, and each runner's list leaves out exactly the schedule it refuses.
TEST(ScheduleNames, ListTheTableAndEachRunnersSchedules) {
  EXPECT_EQ(Names<TemperatureSchedule>(), "mew, const, auto, linear-beta, exp or optimal");
  EXPECT_EQ(Names<TemperatureSchedule>(AnnealRuns), "mew, auto, linear-beta, exp or optimal");
  EXPECT_EQ(Names<TemperatureSchedule>(OnlineRuns), "mew, const, auto, linear-beta or exp");
  EXPECT_EQ(Names<FrictionEstimatorKind>(), "fft or rolling");
  std::string all = Names<FrictionWindow>();
  for (const std::string sep : {", ", " or "})
    for (size_t at; (at = all.find(sep)) != std::string::npos;) all.replace(at, sep.size(), " ");
  std::istringstream names(all);
  int count = 0;
  for (std::string name; names >> name; ++count) EXPECT_EQ(ToString(FromString<FrictionWindow>(name)), name);
  EXPECT_EQ(count, 5);
}

}  // namespace
