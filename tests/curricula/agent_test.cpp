// Agent relaxation models (definitions §4): exact regret identities and limits.
#include <gtest/gtest.h>

#include "taskgeo/core/error.h"
#include "taskgeo/curricula/agent.h"
#include "taskgeo/mdp/builders.h"

namespace {

using namespace taskgeo;
using namespace taskgeo::curricula;

std::vector<Eigen::VectorXd> Line(const Eigen::Vector2d& from, const Eigen::Vector2d& to, int K) {
  std::vector<Eigen::VectorXd> l;
  for (int k = 0; k <= K; ++k) l.push_back(from + (to - from) * (double(k) / K));
  return l;
}

AgentOptions Model(const std::string& text, bool keep_solutions = false) {
  AgentOptions o;
  o.model = AgentModelFromString(text);
  o.keep_solutions = keep_solutions;
  return o;
}

// regret_k = theta*(l_k) - theta*(l_{k-1}) - (l_k - l_{k-1}) . E_{rho*_{k-1}}[phi]
void CheckLagBregman(const mdp::Mdp& m, const std::vector<Eigen::VectorXd>& lambdas, double alpha) {
  const AgentRun run = RunAgent(m, LambdaStages(m, lambdas, alpha), Model("lag", true));
  ASSERT_EQ(run.stages.size(), lambdas.size());
  EXPECT_EQ(run.stages[0].regret, 0.0);
  double worst = 0, total = 0;
  for (size_t k = 1; k < lambdas.size(); ++k) {
    const double bregman = run.optimal[k].gain - run.optimal[k - 1].gain -
                           (lambdas[k] - lambdas[k - 1]).dot(run.optimal[k - 1].feature_mean);
    worst = std::max(worst, std::abs(run.stages[k].regret - bregman));
    EXPECT_GT(run.stages[k].regret, 0.0) << "stage " << k;
    total += run.stages[k].regret;
  }
  EXPECT_LT(worst, 1e-10);
  EXPECT_NEAR(run.cumulative_regret, total, 1e-15);
}

TEST(LagAgent, RegretIsTheBregmanDivergenceOfTheGain) {
  // The paper's grid world off the metastable diagonal, and a stochastic MDP.
  CheckLagBregman(mdp::GridWorld(), Line({-0.5, 0.2}, {0.6, -0.3}, 20), 0.2);
  mdp::RandomMdpOptions ro;
  ro.num_states = 12;
  ro.seed = 5;
  CheckLagBregman(mdp::RandomErgodicMdp(ro), Line({-1.0, 0.5}, {1.0, -0.5}, 15), 0.5);
}

TEST(Agents, RegretIsNonNegativeAndOrderedByRelaxation) {
  const mdp::Mdp m = mdp::GridWorld({5, 0.1});
  const std::vector<Stage> stages = LambdaStages(m, Line({0.0, 0.8}, {0.8, 0.0}, 12), 0.2);
  std::map<std::string, double> total;
  for (const char* model : {"lag", "vi:1", "vi:5", "vi:50", "q:0.2", "q:0.7", "q:1"}) {
    const AgentRun run = RunAgent(m, stages, Model(model));
    for (const StageOutcome& s : run.stages) EXPECT_GE(s.regret, -1e-13) << model;
    total[model] = run.cumulative_regret;
  }
  // Q averaging with rate 1 is the exact solution at every stage.
  EXPECT_LT(std::abs(total["q:1"]), 1e-12);
  // More relaxation per stage leaves less regret.
  EXPECT_LT(total["vi:5"], total["vi:1"]);
  EXPECT_LT(total["vi:50"], total["vi:5"]);
  EXPECT_LT(total["q:0.7"], total["q:0.2"]);
}

TEST(Agents, TemperatureStagesUseTheStageAlpha) {
  // One reward, two temperatures: the lag agent at stage 1 runs pi*(alpha_0),
  // whose gain at alpha_1 is its reward rate plus alpha_1 times its entropy.
  const mdp::Mdp m = mdp::GridWorld({4, 0.0});
  const Eigen::VectorXd r = m.Reward(Eigen::Vector2d(1.0, 0.5));
  const AgentRun run = RunAgent(m, TemperatureStages(r, {0.3, 0.1}), Model("lag", true));
  const mdp::MaxEntSolution& s0 = run.optimal[0];
  const double entropy0 = (s0.gain - s0.pair_distribution.dot(r)) / 0.3;
  EXPECT_NEAR(run.stages[1].agent_gain, s0.pair_distribution.dot(r) + 0.1 * entropy0, 1e-12);
  EXPECT_NEAR(run.stages[1].entropy_rate, entropy0, 1e-12);
}

TEST(AgentModel, ParsesTheCliSpellingAndNamesBadInput) {
  EXPECT_EQ(ToString(AgentModelFromString("lag")), "lag");
  EXPECT_EQ(AgentModelFromString("vi:7").sweeps, 7);
  EXPECT_DOUBLE_EQ(AgentModelFromString("q:0.25").rate, 0.25);
  for (const char* bad : {"vi:0", "vi:1.5", "q:0", "q:2", "lag:3", "sarsa", "vi:"}) {
    try {
      AgentModelFromString(bad);
      FAIL() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  const mdp::Mdp m = mdp::GridWorld({3, 0.0});
  EXPECT_THROW(RunAgent(m, {{Eigen::VectorXd::Zero(3), 0.2}}), Error);  // wrong reward size
  EXPECT_THROW(RunAgent(m, {{Eigen::VectorXd::Zero(m.num_pairs()), -1.0}}), Error);
}

}  // namespace
