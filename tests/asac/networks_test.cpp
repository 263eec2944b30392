// The hand-written backward passes and optimiser against libtorch's own:
// ParallelMlp's gradients against autograd through the same layers,
// FlatAdam against torch::optim::Adam, and whole agent updates against the
// update written with autograd and torch::optim::Adam (ASAC and SAC).
#include <gtest/gtest.h>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/optim/adam.h>
#include <torch/serialize.h>

#include <cmath>
#include <sstream>

#include "random_batch.h"
#include "taskgeo/asac/agent.h"
#include "taskgeo/asac/losses.h"
#include "taskgeo/asac/networks.h"

namespace {

using namespace taskgeo::asac;

void ExpectClose(const torch::Tensor& actual, const torch::Tensor& expected, const std::string& what,
                 double rtol = 1e-4, double atol = 1e-6) {
  ASSERT_EQ(actual.sizes(), expected.sizes()) << what;
  EXPECT_TRUE(torch::allclose(actual, expected, rtol, atol))
      << what << ": max |difference| " << (actual - expected).abs().max().item<double>() << " of max |value| "
      << expected.abs().max().item<double>();
}

// The network through autograd, written as the agent was before it had ParallelMlp.
torch::Tensor AutogradForward(const ParallelMlp& net, const torch::Tensor& flat, const torch::Tensor& x,
                              int64_t hidden_layers) {
  const std::vector<torch::Tensor> p = net.Layers(flat);
  const int64_t n = x.size(0);
  torch::Tensor h = torch::relu(torch::addmm(p[1], x, p[0]));
  h = h.view({n, net.copies(), -1}).transpose(0, 1);
  for (int64_t l = 1; l <= hidden_layers; ++l) {
    h = torch::baddbmm(p[2 * l + 1], h, p[2 * l]);
    if (l < hidden_layers) h = torch::relu(h);
  }
  return h;
}

void CheckGradients(int64_t in, const std::vector<int64_t>& hidden, int64_t out, int64_t copies, int64_t rows,
                    int64_t input_from) {
  torch::manual_seed(7);
  ParallelMlp net(in, hidden, out, copies);
  const torch::Tensor flat = torch::empty({net.num_params()});
  net.Initialise(flat);
  const torch::Tensor x = torch::randn({rows, in}), d_out = torch::randn({copies, rows, out});

  const torch::Tensor leaf = flat.clone().requires_grad_(true), x_leaf = x.clone().requires_grad_(true);
  const torch::Tensor expected = AutogradForward(net, leaf, x_leaf, static_cast<int64_t>(hidden.size()));
  (expected * d_out).sum().backward();

  // A wider forward pass first: the buffers then hold more rows than are in use.
  net.Forward(flat, torch::randn({rows + 3, in}));
  ExpectClose(net.Forward(flat, x), expected.detach(), "outputs", 1e-5, 1e-6);
  const torch::Tensor grad = torch::full({net.num_params()}, std::nan("")), d_x = torch::empty({rows, in - input_from});
  net.Backward(flat, d_out, grad, d_x, input_from);
  ExpectClose(grad, leaf.grad(), "parameter gradient");
  ExpectClose(d_x, x_leaf.grad().narrow(1, input_from, in - input_from), "input gradient");

  // Either part alone gives the same numbers.
  const torch::Tensor grad_only = torch::empty_like(grad), d_x_only = torch::empty_like(d_x);
  net.Backward(flat, d_out, grad_only, {}, 0);
  net.Backward(flat, d_out, {}, d_x_only, input_from);
  EXPECT_TRUE(torch::equal(grad_only, grad));
  EXPECT_TRUE(torch::equal(d_x_only, d_x));
}

TEST(ParallelMlp, TwinCriticGradientsMatchAutograd) { CheckGradients(9, {16, 12}, 1, 2, 20, 6); }
TEST(ParallelMlp, ActorGradientsMatchAutograd) { CheckGradients(7, {10, 8}, 6, 1, 13, 0); }
TEST(ParallelMlp, OneAndThreeHiddenLayers) {
  CheckGradients(5, {11}, 3, 2, 8, 2);
  CheckGradients(5, {6, 7, 4}, 2, 3, 9, 4);
}
TEST(ParallelMlp, HumanoidCriticShapes) { CheckGradients(447, {256, 256}, 1, 2, 256, 426); }

TEST(ParallelMlp, InitialisationIsPyTorchsLinear) {
  torch::manual_seed(3);
  ParallelMlp net(100, {64}, 4, 2);
  const torch::Tensor flat = torch::empty({net.num_params()});
  net.Initialise(flat);
  const std::vector<torch::Tensor> p = net.Layers(flat);
  EXPECT_LE(p[0].abs().max().item<double>(), 0.1);
  EXPECT_GT(p[0].abs().max().item<double>(), 0.099);
  EXPECT_LE(p[2].abs().max().item<double>(), 0.125);
  EXPECT_GT(p[2].abs().max().item<double>(), 0.12);
  EXPECT_EQ(net.num_params(), 100 * 128 + 128 + 2 * (64 * 4 + 4));
}

TEST(FlatAdam, MatchesTorchAdam) {
  torch::manual_seed(5);
  const torch::Tensor start = torch::randn({1000});
  torch::Tensor reference = start.clone().requires_grad_(true);
  torch::optim::Adam adam({reference}, torch::optim::AdamOptions(3e-4));
  const torch::Tensor param = start.clone();
  FlatAdam flat(1000, 3e-4);
  for (int step = 0; step < 20; ++step) {
    const torch::Tensor grad = torch::randn({1000}) * (step % 3 ? 1e-3 : 10.0);
    reference.mutable_grad() = grad.clone();
    adam.step();
    flat.Step(param, grad);
  }
  ExpectClose(param, reference.detach(), "parameters after 20 steps", 1e-6, 1e-7);
  EXPECT_EQ(flat.steps, 20);
}

// One ASAC / SAC update as the agent computed it through autograd and
// torch::optim::Adam, on views of the agent's own flat parameters.
struct AutogradAgent {
  AutogradAgent(int obs, int act, const AgentOptions& options, const std::string& checkpoint)
      : o(options),
        obs_dim(obs),
        act_dim(act),
        actor_net(obs, {o.hidden.begin(), o.hidden.end()}, 2 * act, 1),
        critic_net(obs + act, {o.hidden.begin(), o.hidden.end()}, 1, 2) {
    torch::serialize::InputArchive archive;
    std::istringstream in(checkpoint);
    archive.load_from(in);
    torch::Tensor a, c, t;
    archive.read("actor", a);
    archive.read("critic", c);
    archive.read("target", t);
    actor = a.clone().requires_grad_(true);
    critic = c.clone().requires_grad_(true);
    target = t.clone();
    actor_opt = std::make_unique<torch::optim::Adam>(std::vector<torch::Tensor>{actor},
                                                     torch::optim::AdamOptions(o.learning_rate));
    critic_opt = std::make_unique<torch::optim::Adam>(std::vector<torch::Tensor>{critic},
                                                      torch::optim::AdamOptions(o.learning_rate));
    rho = o.variant == Variant::kAverageReward ? o.rho0 : 0.0;
  }

  SquashedSample Sample(const torch::Tensor& obs) const {
    const torch::Tensor x = AutogradForward(actor_net, actor, obs, static_cast<int64_t>(o.hidden.size()))[0];
    const torch::Tensor mean = x.narrow(1, 0, act_dim);
    const torch::Tensor log_std = x.narrow(1, act_dim, act_dim).clamp(o.log_std_min, o.log_std_max);
    return SquashedGaussian(mean, log_std, torch::randn_like(mean));
  }
  torch::Tensor Critics(const torch::Tensor& flat, const torch::Tensor& obs, const torch::Tensor& action) const {
    return AutogradForward(critic_net, flat, torch::cat({obs, action}, 1), static_cast<int64_t>(o.hidden.size()))
        .squeeze(-1);
  }

  UpdateReport Update(const ReplayBatch& b, double alpha) {
    const int64_t n = b.size;
    auto blob = [&](const std::vector<float>& v, int64_t cols) {
      return torch::from_blob(const_cast<float*>(v.data()), {n, cols}, torch::kFloat32);
    };
    const torch::Tensor obs = blob(b.obs, obs_dim), next_obs = blob(b.next_obs, obs_dim);
    const torch::Tensor action = blob(b.action, act_dim);
    const torch::Tensor reward = blob(b.reward, 1).view({n}), done = blob(b.done, 1).view({n});
    const bool average = o.variant == Variant::kAverageReward;
    torch::Tensor y;
    double next_rho = rho;
    {
      torch::NoGradGuard no_grad;
      const SquashedSample next = Sample(next_obs);
      if (average) {
        const torch::Tensor q = Critics(target, torch::cat({next_obs, obs}), torch::cat({next.action, action}));
        const torch::Tensor qn = q.narrow(1, 0, n), qsa = q.narrow(1, n, n);
        y = CriticTarget(reward, done, qn[0], qn[1], next.log_pi, alpha, true, rho, 1.0);
        next_rho = UpdateRho(rho, qsa[0], qsa[1], y, o.rho_step);
      } else {
        const torch::Tensor q = Critics(target, next_obs, next.action);
        y = CriticTarget(reward, done, q[0], q[1], next.log_pi, alpha, false, 0.0, o.gamma);
      }
    }
    UpdateReport r;
    const torch::Tensor q = Critics(critic, obs, action);
    const torch::Tensor critic_loss = CriticLoss(q[0], q[1], y);
    critic_opt->zero_grad();
    critic_loss.backward();
    critic_opt->step();
    rho = next_rho;
    const SquashedSample pi = Sample(obs);
    const torch::Tensor q_pi = Critics(critic.detach(), obs, pi.action);
    const torch::Tensor actor_loss = ActorLoss(pi.log_pi, q_pi[0], q_pi[1], alpha);
    actor_opt->zero_grad();
    actor_loss.backward();
    actor_opt->step();
    target.mul_(1.0 - o.tau).add_(critic.detach(), o.tau);
    r.critic_loss = critic_loss.item<double>();
    r.actor_loss = actor_loss.item<double>();
    r.mean_log_pi = pi.log_pi.mean().item<double>();
    r.q_mean = torch::min(q_pi[0], q_pi[1]).mean().item<double>();
    r.rho = rho;
    return r;
  }

  AgentOptions o;
  int obs_dim, act_dim;
  ParallelMlp actor_net, critic_net;
  torch::Tensor actor, critic, target;
  std::unique_ptr<torch::optim::Adam> actor_opt, critic_opt;
  double rho = 0;
};

// Rewards that differ between transitions, and some terminal ones for SAC.
ReplayBatch VariedBatch(int64_t size, int obs_dim, int act_dim, uint64_t seed) {
  ReplayBatch b = test_support::RandomBatch(size, obs_dim, act_dim, seed, 0.0f);
  for (int64_t i = 0; i < size; ++i) {
    b.reward[static_cast<size_t>(i)] = std::sin(static_cast<float>(i + seed));
    b.done[static_cast<size_t>(i)] = i % 7 == 0 ? 1.0f : 0.0f;
  }
  return b;
}

torch::Tensor Read(const std::string& checkpoint, const std::string& key) {
  torch::serialize::InputArchive archive;
  std::istringstream in(checkpoint);
  archive.load_from(in);
  torch::Tensor t;
  archive.read(key, t);
  return t;
}

TEST(Agent, UpdatesMatchTheAutogradUpdate) {
  for (Variant v : {Variant::kAverageReward, Variant::kDiscounted}) {
    AgentOptions o;
    o.variant = v;
    o.hidden = {32, 24};
    o.rho0 = 0.3;
    o.log_std_max = 0.1;  // some clamped outputs, so the clamp's gradient mask is exercised
    const int obs = 6, act = 3;
    Agent agent(obs, act, o, 21);
    AutogradAgent reference(obs, act, o, agent.Save());
    for (int i = 0; i < 4; ++i) {
      const ReplayBatch batch = VariedBatch(48, obs, act, 50 + uint64_t(i));
      const torch::Tensor rng = Read(agent.Save(), "rng");
      const UpdateReport got = agent.Update(batch, 0.2);
      at::Generator gen = at::detail::getDefaultCPUGenerator();
      gen.set_state(rng);
      const UpdateReport want = reference.Update(batch, 0.2);
      const std::string what = ToString(v) + " update " + std::to_string(i);
      EXPECT_NEAR(got.critic_loss, want.critic_loss, 1e-5 * (1 + std::abs(want.critic_loss))) << what;
      EXPECT_NEAR(got.actor_loss, want.actor_loss, 1e-5 * (1 + std::abs(want.actor_loss))) << what;
      EXPECT_NEAR(got.mean_log_pi, want.mean_log_pi, 1e-5 * (1 + std::abs(want.mean_log_pi))) << what;
      EXPECT_NEAR(got.q_mean, want.q_mean, 1e-5 * (1 + std::abs(want.q_mean))) << what;
      EXPECT_NEAR(got.rho, want.rho, 1e-6) << what;
      const std::string saved = agent.Save();
      ExpectClose(Read(saved, "actor"), reference.actor.detach(), what + " actor");
      ExpectClose(Read(saved, "critic"), reference.critic.detach(), what + " critics");
      ExpectClose(Read(saved, "target"), reference.target, what + " target critics");
    }
  }
}

}  // namespace
