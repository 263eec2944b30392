// ASAC / SAC on libtorch without autograd: the networks are ParallelMlp
// objects over flat parameter tensors (networks.h), the twin critics one of
// them (first layer one [in, 2h] product, deeper layers one product per
// twin), and every gradient is written out (losses.h, networks.h). The
// actor's loss reads the critics after their step and back-propagates into
// the action only, so it computes no critic weight gradients.

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <torch/serialize.h>
#include <torch/types.h>
#include <torch/utils.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "taskgeo/asac/agent.h"
#include "taskgeo/asac/losses.h"
#include "taskgeo/asac/networks.h"
#include "taskgeo/core/blas.h"
#include "taskgeo/core/error.h"

namespace taskgeo::asac {

const SpellingTable<Variant>& Spellings(Variant) {
  static const SpellingTable<Variant> table{
      "variant", {{Variant::kAverageReward, "average"}, {Variant::kDiscounted, "discounted"}}};
  return table;
}

bool AgentOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(gamma > 0 && gamma < 1)) return fail("gamma " + std::to_string(gamma) + " is outside (0, 1)");
  if (hidden.empty()) return fail("hidden layer list is empty");
  for (int h : hidden)
    if (h <= 0) return fail("hidden layer width " + std::to_string(h) + " is not positive");
  if (!(learning_rate > 0)) return fail("learning rate " + std::to_string(learning_rate) + " is not positive");
  if (!(tau > 0 && tau <= 1)) return fail("tau " + std::to_string(tau) + " is outside (0, 1]");
  if (!(rho_step > 0 && rho_step <= 1)) return fail("rho step " + std::to_string(rho_step) + " is outside (0, 1]");
  if (!std::isfinite(rho0)) return fail("rho0 is not finite");
  if (!(log_std_min < log_std_max)) return fail("log_std_min is not below log_std_max");
  if (threads < 1) return fail("threads " + std::to_string(threads) + " is below 1");
  return true;
}

torch::Tensor CriticTarget(const torch::Tensor& reward, const torch::Tensor& done, const torch::Tensor& next_q1,
                           const torch::Tensor& next_q2, const torch::Tensor& next_log_pi, double alpha,
                           bool average_reward, double rho, double gamma) {
  const torch::Tensor soft_value = torch::min(next_q1, next_q2) - alpha * next_log_pi;
  if (average_reward) return reward - rho + soft_value;
  return reward + gamma * (1.0 - done) * soft_value;
}

torch::Tensor CriticLoss(const torch::Tensor& q1, const torch::Tensor& q2, const torch::Tensor& y) {
  return 0.5 * ((q1 - y).pow(2).mean() + (q2 - y).pow(2).mean());
}

double UpdateRho(double rho, const torch::Tensor& target_q1_sa, const torch::Tensor& target_q2_sa,
                 const torch::Tensor& y, double step) {
  const double residual = (torch::min(target_q1_sa, target_q2_sa) - y).mean().item<double>();
  return rho - step * residual;
}

torch::Tensor CriticLossGrad(const torch::Tensor& q1, const torch::Tensor& q2, const torch::Tensor& y) {
  return torch::stack({q1 - y, q2 - y}) / static_cast<double>(y.numel());
}

torch::Tensor ActorLoss(const torch::Tensor& log_pi, const torch::Tensor& q1, const torch::Tensor& q2, double alpha) {
  return (alpha * log_pi - torch::min(q1, q2)).mean();
}

ActorLossGrads ActorLossGrad(const torch::Tensor& log_pi, const torch::Tensor& q1, const torch::Tensor& q2,
                             double alpha) {
  const double n = static_cast<double>(log_pi.numel());
  const torch::Tensor share = torch::where(q1 == q2, 0.5, (q1 < q2).to(torch::kFloat32));
  return {torch::full_like(log_pi, alpha / n), torch::stack({share, 1.0 - share}) * (-1.0 / n)};
}

SquashedSample SquashedGaussian(const torch::Tensor& mean, const torch::Tensor& log_std, const torch::Tensor& noise) {
  const torch::Tensor u = mean + log_std.exp() * noise;
  const double half_log_2pi = 0.5 * std::log(2.0 * M_PI);
  const torch::Tensor gaussian = (-0.5 * noise.pow(2) - log_std - half_log_2pi).sum(-1);
  const torch::Tensor jacobian = (2.0 * (std::log(2.0) - u - torch::softplus(-2.0 * u))).sum(-1);
  return {torch::tanh(u), gaussian - jacobian};
}

SquashedGrads SquashedGaussianBackward(const torch::Tensor& action, const torch::Tensor& log_std,
                                       const torch::Tensor& noise, const torch::Tensor& d_action,
                                       const torch::Tensor& d_log_pi) {
  const torch::Tensor d_lp = d_log_pi.unsqueeze(-1);
  const torch::Tensor du = d_action * (1.0 - action * action) + 2.0 * d_lp * action;
  return {du, du * log_std.exp() * noise - d_lp};
}

void SetComputeThreads(int threads) {
  Require(threads >= 1, "thread count " + std::to_string(threads) + " is below 1");
  at::set_num_threads(1);
  SetBlasThreads(threads);
}

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

torch::Tensor Blob(const std::vector<float>& data, int64_t rows, int64_t cols) {
  return torch::from_blob(const_cast<float*>(data.data()), {rows, cols}, torch::kFloat32);
}

std::vector<int64_t> Widths(const std::vector<int>& hidden) { return {hidden.begin(), hidden.end()}; }

}  // namespace

struct Agent::Impl {
  Impl(int obs, int act, const AgentOptions& o)
      : options(o),
        obs_dim(obs),
        act_dim(act),
        actor_net(obs, Widths(o.hidden), 2 * act, 1),
        critic_net(obs + act, Widths(o.hidden), 1, 2),
        actor(torch::empty({actor_net.num_params()})),
        critic(torch::empty({critic_net.num_params()})),
        actor_grad(torch::empty_like(actor)),
        critic_grad(torch::empty_like(critic)),
        actor_adam(actor_net.num_params(), o.learning_rate),
        critic_adam(critic_net.num_params(), o.learning_rate) {
    actor_net.Initialise(actor);
    critic_net.Initialise(critic);
    target = critic.clone();
  }

  // A policy sample and what its backward pass needs.
  struct Sampled {
    torch::Tensor raw_log_std, log_std, noise;
    SquashedSample sample;
  };

  AgentOptions options;
  int obs_dim, act_dim;
  ParallelMlp actor_net, critic_net;    // obs -> [mean, log std]; [obs, action] -> [Q1, Q2]
  torch::Tensor actor, critic, target;  // flat parameters; target: the critics' Polyak average
  torch::Tensor actor_grad, critic_grad;
  FlatAdam actor_adam, critic_adam;
  // Critic inputs [obs, action]: the target's 2B rows ((s', a') then (s, a),
  // the critic step reading the second half) and the actor step's (s, pi(s)).
  torch::Tensor target_in, policy_in, d_action;
  double rho = 0;
  int64_t updates = 0;
  UpdateTimes times;

  // The actor's head for obs [N, obs_dim] (this overwrites actor_net's buffers).
  std::pair<torch::Tensor, torch::Tensor> Head(const torch::Tensor& obs) {
    const torch::Tensor out = actor_net.Forward(actor, obs)[0];
    return {out.narrow(1, 0, act_dim), out.narrow(1, act_dim, act_dim)};
  }

  Sampled Sample(const torch::Tensor& obs) {
    auto [mean, raw_log_std] = Head(obs);
    Sampled s;
    s.raw_log_std = raw_log_std;
    s.log_std = raw_log_std.clamp(options.log_std_min, options.log_std_max);
    s.noise = torch::randn_like(mean);
    s.sample = SquashedGaussian(mean, s.log_std, s.noise);
    return s;
  }

  void Reserve(int64_t batch) {
    if (target_in.defined() && target_in.size(0) == 2 * batch) return;
    target_in = torch::empty({2 * batch, obs_dim + act_dim});
    policy_in = torch::empty({batch, obs_dim + act_dim});
    d_action = torch::empty({batch, act_dim});
  }

  static void Fill(const torch::Tensor& rows, const torch::Tensor& obs, const torch::Tensor& action) {
    rows.narrow(1, 0, obs.size(1)).copy_(obs);
    rows.narrow(1, obs.size(1), action.size(1)).copy_(action);
  }
};

Agent::Agent(int obs_dim, int act_dim, const AgentOptions& options, uint64_t seed) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("agent options: " + why);
  Require(obs_dim > 0 && act_dim > 0,
          "agent dimensions " + std::to_string(obs_dim) + "x" + std::to_string(act_dim) + " are not positive");
  SetComputeThreads(options.threads);
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(obs_dim, act_dim, options);
  impl_->rho = options.variant == Variant::kAverageReward ? options.rho0 : 0.0;
}

Agent::~Agent() = default;

const AgentOptions& Agent::options() const { return impl_->options; }
int Agent::obs_dim() const { return impl_->obs_dim; }
int Agent::act_dim() const { return impl_->act_dim; }
double Agent::rho() const { return impl_->rho; }
int64_t Agent::updates() const { return impl_->updates; }
const UpdateTimes& Agent::times() const { return impl_->times; }

void Agent::Act(const float* obs, bool deterministic, float* action) {
  Impl& s = *impl_;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(obs), {1, s.obs_dim}, torch::kFloat32);
  const torch::Tensor a = (deterministic ? torch::tanh(s.Head(x).first) : s.Sample(x).sample.action).contiguous();
  const float* p = a.data_ptr<float>();
  for (int i = 0; i < s.act_dim; ++i) action[i] = p[i];
}

UpdateReport Agent::Update(const ReplayBatch& batch, double alpha) {
  Impl& s = *impl_;
  const bool average = s.options.variant == Variant::kAverageReward;
  const int64_t B = batch.size;
  Require(B > 0 && batch.obs.size() == static_cast<size_t>(B * s.obs_dim) &&
              batch.action.size() == static_cast<size_t>(B * s.act_dim),
          "replay batch of size " + std::to_string(B) + " does not match the agent's dimensions");
  UpdateReport report;
  auto t = Clock::now();
  const torch::Tensor obs = Blob(batch.obs, B, s.obs_dim), next_obs = Blob(batch.next_obs, B, s.obs_dim);
  const torch::Tensor action = Blob(batch.action, B, s.act_dim);
  const torch::Tensor reward = Blob(batch.reward, B, 1).view({B}), done = Blob(batch.done, B, 1).view({B});
  s.Reserve(B);
  const torch::Tensor next_sa = s.target_in.narrow(0, 0, B), sa = s.target_in.narrow(0, B, B);
  Impl::Fill(sa, obs, action);
  s.times.batch_to_tensor += Since(t);

  t = Clock::now();
  torch::Tensor y;
  double rho = s.rho;
  {
    const Impl::Sampled next = s.Sample(next_obs);
    Impl::Fill(next_sa, next_obs, next.sample.action);
    if (average) {
      // Qbar at (s', a') and at (s, a) in one pass of the target critics.
      const torch::Tensor q = s.critic_net.Forward(s.target, s.target_in).squeeze(-1);
      const torch::Tensor qn = q.narrow(1, 0, B), qsa = q.narrow(1, B, B);
      y = CriticTarget(reward, done, qn[0], qn[1], next.sample.log_pi, alpha, true, s.rho, 1.0);
      rho = UpdateRho(s.rho, qsa[0], qsa[1], y, s.options.rho_step);
    } else {
      const torch::Tensor q = s.critic_net.Forward(s.target, next_sa).squeeze(-1);
      y = CriticTarget(reward, done, q[0], q[1], next.sample.log_pi, alpha, false, 0.0, s.options.gamma);
    }
  }
  s.times.target += Since(t);

  t = Clock::now();
  {
    const torch::Tensor q = s.critic_net.Forward(s.critic, sa).squeeze(-1);
    report.critic_loss = CriticLoss(q[0], q[1], y).item<double>();
    s.critic_net.Backward(s.critic, CriticLossGrad(q[0], q[1], y).unsqueeze(-1), s.critic_grad, {}, 0);
    s.critic_adam.Step(s.critic, s.critic_grad);
    s.rho = rho;
  }
  s.times.critic += Since(t);

  t = Clock::now();
  {
    const Impl::Sampled pi = s.Sample(obs);
    Impl::Fill(s.policy_in, obs, pi.sample.action);
    const torch::Tensor q = s.critic_net.Forward(s.critic, s.policy_in).squeeze(-1);
    report.actor_loss = ActorLoss(pi.sample.log_pi, q[0], q[1], alpha).item<double>();
    report.mean_log_pi = pi.sample.log_pi.mean().item<double>();
    report.q_mean = torch::min(q[0], q[1]).mean().item<double>();
    const ActorLossGrads d = ActorLossGrad(pi.sample.log_pi, q[0], q[1], alpha);
    s.critic_net.Backward(s.critic, d.q.unsqueeze(-1), {}, s.d_action, s.obs_dim);
    const SquashedGrads g = SquashedGaussianBackward(pi.sample.action, pi.log_std, pi.noise, s.d_action, d.log_pi);
    // The clamp of log std passes gradient only inside its bounds (autograd's clamp).
    const torch::Tensor outside = (pi.raw_log_std < s.options.log_std_min) | (pi.raw_log_std > s.options.log_std_max);
    const torch::Tensor d_head = torch::cat({g.mean, g.log_std.masked_fill(outside, 0.0)}, 1).unsqueeze(0);
    s.actor_net.Backward(s.actor, d_head, s.actor_grad, {}, 0);
    s.actor_adam.Step(s.actor, s.actor_grad);
  }
  s.times.actor += Since(t);

  t = Clock::now();
  s.target.mul_(1.0 - s.options.tau).add_(s.critic, s.options.tau);
  s.times.polyak += Since(t);
  ++s.updates;
  report.rho = s.rho;
  return report;
}

std::string Agent::Save() const {
  const Impl& s = *impl_;
  torch::serialize::OutputArchive archive;
  archive.write("actor", s.actor);
  archive.write("critic", s.critic);
  archive.write("target", s.target);
  for (const auto& [name, adam] : {std::pair<std::string, const FlatAdam*>{"actor_adam", &s.actor_adam},
                                   std::pair<std::string, const FlatAdam*>{"critic_adam", &s.critic_adam}}) {
    archive.write(name + ".exp_avg", adam->exp_avg);
    archive.write(name + ".exp_avg_sq", adam->exp_avg_sq);
    archive.write(name + ".steps", torch::tensor({adam->steps}, torch::kInt64));
  }
  archive.write("rho", torch::tensor({s.rho}, torch::kFloat64));
  archive.write("updates", torch::tensor({s.updates}, torch::kInt64));
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  {
    std::lock_guard<std::mutex> lock(gen.mutex());
    archive.write("rng", gen.get_state());
  }
  std::ostringstream out;
  archive.save_to(out);
  return out.str();
}

void Agent::Load(const std::string& bytes) {
  Impl& s = *impl_;
  torch::serialize::InputArchive archive;
  std::istringstream in(bytes);
  try {
    archive.load_from(in);
    // Checkpoints before the flat parameter layout hold one tensor per layer
    // and torch::optim::Adam's state.
    torch::Tensor probe;
    Require(archive.try_read("actor", probe), "the agent checkpoint has the per-layer layout of an older taskgeo");
    // A fresh tensor per read: read() into a defined tensor re-points it (set_).
    auto get = [&](const std::string& name, const torch::Tensor& dst) {
      torch::Tensor t;
      archive.read(name, t);
      Require(t.sizes() == dst.sizes() && t.scalar_type() == dst.scalar_type(),
              "checkpoint tensor " + name + " does not match the agent's networks");
      dst.copy_(t);
    };
    get("actor", s.actor);
    get("critic", s.critic);
    get("target", s.target);
    for (const auto& [name, adam] : {std::pair<std::string, FlatAdam*>{"actor_adam", &s.actor_adam},
                                     std::pair<std::string, FlatAdam*>{"critic_adam", &s.critic_adam}}) {
      get(name + ".exp_avg", adam->exp_avg);
      get(name + ".exp_avg_sq", adam->exp_avg_sq);
      torch::Tensor steps;
      archive.read(name + ".steps", steps);
      adam->steps = steps.item<int64_t>();
    }
    torch::Tensor rho, updates, rng;
    archive.read("rho", rho);
    archive.read("updates", updates);
    archive.read("rng", rng);
    s.rho = rho.item<double>();
    s.updates = updates.item<int64_t>();
    at::Generator gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    gen.set_state(rng);
  } catch (const c10::Error& e) {
    throw Error(std::string("cannot read the agent checkpoint: ") + e.what_without_backtrace());
  }
}

}  // namespace taskgeo::asac
