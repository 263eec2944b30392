// ASAC / SAC losses and targets on hand-computed batches, their gradients
// against autograd, the reward-rate update, the squashed Gaussian's density
// and gradient, and the agent's determinism and exact checkpoint round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "random_batch.h"
#include "taskgeo/asac/agent.h"
#include "taskgeo/asac/losses.h"
#include "taskgeo/core/error.h"

namespace {

using namespace taskgeo::asac;
using taskgeo::asac::test_support::RandomBatch;

torch::Tensor T(std::vector<float> v) { return torch::tensor(v); }

void ExpectValues(const torch::Tensor& t, const std::vector<double>& expected, double tol = 1e-6) {
  ASSERT_EQ(t.numel(), static_cast<int64_t>(expected.size()));
  for (size_t i = 0; i < expected.size(); ++i)
    EXPECT_NEAR(t[static_cast<int64_t>(i)].item<double>(), expected[i], tol) << "entry " << i;
}

TEST(Losses, AverageRewardTargetSubtractsRhoAndIgnoresDone) {
  // min(Q1', Q2') = [3, 2]; minus alpha log pi: [3.2, 1.9]; r - rho + that.
  const torch::Tensor y = CriticTarget(T({1, -2}), T({0, 1}), T({3, 5}), T({4, 2}), T({-1, 0.5}), 0.2, true, 0.5, 0.9);
  ExpectValues(y, {3.7, -0.6});
}

TEST(Losses, DiscountedTargetBootstrapsOnlyNonTerminal) {
  const torch::Tensor y = CriticTarget(T({1, -2}), T({0, 1}), T({3, 5}), T({4, 2}), T({-1, 0.5}), 0.2, false, 0.5, 0.9);
  ExpectValues(y, {1 + 0.9 * 3.2, -2});
}

TEST(Losses, CriticLossIsHalfTheSumOfTwinMse) {
  // MSE1 = (0.49 + 0.36) / 2, MSE2 = (0.09 + 0.16) / 2.
  EXPECT_NEAR(CriticLoss(T({3, 0}), T({4, -1}), T({3.7f, -0.6f})).item<double>(), 0.5 * (0.425 + 0.125), 1e-6);
}

TEST(Losses, ActorLossUsesTheSmallerCritic) {
  // alpha log pi - min Q = [-0.5 - 1, 1 - 0].
  EXPECT_NEAR(ActorLoss(T({-1, 2}), T({1, 3}), T({2, 0}), 0.5).item<double>(), -0.25, 1e-6);
}

TEST(Rho, StepIsMinusStepTimesMeanResidual) {
  // min(Qbar1, Qbar2)(s, a) = [3, 0]; minus y = [-0.7, 0.6]; mean -0.05.
  EXPECT_NEAR(UpdateRho(0.5, T({4, 0}), T({3, 1}), T({3.7f, -0.6f}), 0.1), 0.505, 1e-7);
}

TEST(Rho, ConvergesToTheRewardRateOfAConstantReward) {
  // Every transition pays 1 and the critic is flat (c): y = 1 - rho + c, so
  // the residual is rho - 1 and rho contracts to 1 by a factor 0.9 per step.
  double rho = 0;
  for (int i = 0; i < 100; ++i) {
    const torch::Tensor q = T({2.5f, 2.5f});
    const torch::Tensor y = CriticTarget(T({1, 1}), T({0, 0}), q, q, T({0, 0}), 0.2, true, rho, 1.0);
    rho = UpdateRho(rho, q, q, y, 0.1);
  }
  EXPECT_NEAR(rho, 1.0, 1e-4);
}

TEST(SquashedGaussian, LogDensityIncludesTanhJacobian) {
  const double mean = 0.3, log_std = -0.5, noise = 0.7;
  const SquashedSample s =
      SquashedGaussian(T({0.3f, 0.3f}).view({1, 2}), T({-0.5f, -0.5f}).view({1, 2}), T({0.7f, 0.7f}).view({1, 2}));
  const double u = mean + std::exp(log_std) * noise;
  const double one =
      -0.5 * noise * noise - log_std - 0.5 * std::log(2 * M_PI) - std::log(1 - std::tanh(u) * std::tanh(u));
  EXPECT_NEAR(s.action[0][0].item<double>(), std::tanh(u), 1e-6);
  EXPECT_NEAR(s.log_pi[0].item<double>(), 2 * one, 2e-5);
}

TEST(LossGradients, CriticLossGradIsAutograds) {
  const torch::Tensor q1 = torch::randn({6}).requires_grad_(true), q2 = torch::randn({6}).requires_grad_(true);
  const torch::Tensor y = torch::randn({6});
  CriticLoss(q1, q2, y).backward();
  const torch::Tensor d = CriticLossGrad(q1.detach(), q2.detach(), y);
  EXPECT_TRUE(torch::allclose(d[0], q1.grad(), 1e-6, 1e-7));
  EXPECT_TRUE(torch::allclose(d[1], q2.grad(), 1e-6, 1e-7));
}

TEST(LossGradients, ActorLossGradIsAutogradsTiesIncluded) {
  const torch::Tensor log_pi = T({-1, 2, 0.5f, 3}).requires_grad_(true);
  const torch::Tensor q1 = T({1, 3, 2, -1}).requires_grad_(true), q2 = T({2, 0, 2, -4}).requires_grad_(true);
  ActorLoss(log_pi, q1, q2, 0.3).backward();
  const ActorLossGrads d = ActorLossGrad(log_pi.detach(), q1.detach(), q2.detach(), 0.3);
  EXPECT_TRUE(torch::allclose(d.log_pi, log_pi.grad(), 1e-6, 1e-8));
  EXPECT_TRUE(torch::allclose(d.q[0], q1.grad(), 1e-6, 1e-8));
  EXPECT_TRUE(torch::allclose(d.q[1], q2.grad(), 1e-6, 1e-8));
  ExpectValues(d.q[0], {-0.25, 0, -0.125, 0});  // entry 2 is a tie
}

TEST(SquashedGaussian, BackwardIsAutogradsThroughTheSample) {
  torch::manual_seed(4);
  const torch::Tensor mean = (3 * torch::randn({5, 3})).requires_grad_(true);
  const torch::Tensor log_std = torch::randn({5, 3}).requires_grad_(true);
  const torch::Tensor noise = torch::randn({5, 3}), d_action = torch::randn({5, 3}), d_log_pi = torch::randn({5});
  const SquashedSample s = SquashedGaussian(mean, log_std, noise);
  ((s.action * d_action).sum() + (s.log_pi * d_log_pi).sum()).backward();
  const SquashedGrads g = SquashedGaussianBackward(s.action.detach(), log_std.detach(), noise, d_action, d_log_pi);
  EXPECT_TRUE(torch::allclose(g.mean, mean.grad(), 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(g.log_std, log_std.grad(), 1e-5, 1e-6));
}

AgentOptions Small() {
  AgentOptions o;
  o.hidden = {32, 32};
  return o;
}

TEST(Agent, SameSeedSameUpdates) {
  // The policy noise comes from libtorch's one global generator, which the
  // constructor seeds: agents are reproducible one after the other.
  const ReplayBatch batch = RandomBatch(64, 5, 2, 3, 0.5f);
  std::vector<UpdateReport> runs[2];
  for (auto& reports : runs) {
    Agent agent(5, 2, Small(), 11);
    for (int i = 0; i < 3; ++i) reports.push_back(agent.Update(batch, 0.2));
  }
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(runs[0][i].critic_loss, runs[1][i].critic_loss);
    EXPECT_EQ(runs[0][i].actor_loss, runs[1][i].actor_loss);
    EXPECT_EQ(runs[0][i].rho, runs[1][i].rho);
  }
}

TEST(Agent, CheckpointRoundTripContinuesBitForBit) {
  for (Variant v : {Variant::kAverageReward, Variant::kDiscounted}) {
    AgentOptions o = Small();
    o.variant = v;
    Agent a(5, 2, o, 1);
    const ReplayBatch batch = RandomBatch(64, 5, 2, 4, -1.0f);
    for (int i = 0; i < 3; ++i) a.Update(batch, 0.1);
    const std::string saved = a.Save();
    std::vector<UpdateReport> expected;
    for (int i = 0; i < 3; ++i) expected.push_back(a.Update(batch, 0.1));
    std::vector<float> act_a(2), act_b(2);
    const std::vector<float> obs{0.1f, -0.2f, 0.3f, 0.0f, 1.0f};
    a.Act(obs.data(), false, act_a.data());

    Agent b(5, 2, o, 999);  // another seed: everything must come from the checkpoint
    b.Load(saved);
    EXPECT_EQ(b.updates(), 3);
    for (int i = 0; i < 3; ++i) {
      const UpdateReport r = b.Update(batch, 0.1);
      EXPECT_EQ(r.critic_loss, expected[static_cast<size_t>(i)].critic_loss) << ToString(v);
      EXPECT_EQ(r.actor_loss, expected[static_cast<size_t>(i)].actor_loss) << ToString(v);
      EXPECT_EQ(r.rho, expected[static_cast<size_t>(i)].rho) << ToString(v);
    }
    b.Act(obs.data(), false, act_b.data());
    EXPECT_EQ(act_a, act_b);
  }
}

TEST(Agent, RhoLearnsTheRateOfAConstantReward) {
  // With alpha = 0 the soft rate is the reward rate: 1.5 on every transition.
  AgentOptions o = Small();
  Agent agent(3, 1, o, 5);
  double rho = 0;
  for (int i = 0; i < 300; ++i) rho = agent.Update(RandomBatch(64, 3, 1, 100 + uint64_t(i), 1.5f), 0.0).rho;
  EXPECT_NEAR(rho, 1.5, 0.05);
}

TEST(Agent, DeterministicActionIsTanhOfMeanAndInRange) {
  Agent agent(4, 3, Small(), 2);
  const std::vector<float> obs{1, 2, 3, 4};
  std::vector<float> a1(3), a2(3), s(3);
  agent.Act(obs.data(), true, a1.data());
  agent.Act(obs.data(), true, a2.data());
  agent.Act(obs.data(), false, s.data());
  EXPECT_EQ(a1, a2);
  for (float x : s) {
    EXPECT_GE(x, -1.0f);
    EXPECT_LE(x, 1.0f);
  }
  EXPECT_NE(a1, s);
}

TEST(Agent, BadOptionsAreRejected) {
  AgentOptions o;
  o.hidden = {0};
  EXPECT_THROW(Agent(3, 1, o, 0), taskgeo::Error);
  o = AgentOptions{};
  o.gamma = 1.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("gamma"), std::string::npos);
  EXPECT_THROW(taskgeo::FromString<Variant>("episodic"), taskgeo::Error);
}

}  // namespace
