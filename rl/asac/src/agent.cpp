// ASAC / SAC on libtorch. The twin critics live in one set of stacked
// tensors (first layer one [in, 2h] product, deeper layers batched products)
// so that an update issues half the operator calls of two separate networks;
// the actor's loss reads the critics through detached weights, so its
// backward pass computes no critic weight gradients it would throw away.
#include <dlfcn.h>

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <torch/optim/adam.h>
#include <torch/serialize.h>
#include <torch/types.h>
#include <torch/utils.h>

#include <climits>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <sstream>

#include "taskgeo/asac/agent.h"
#include "taskgeo/asac/losses.h"
#include "taskgeo/core/error.h"

namespace taskgeo::asac {

std::string ToString(Variant v) { return v == Variant::kAverageReward ? "average" : "discounted"; }

Variant VariantFromString(const std::string& text) {
  if (text == "average") return Variant::kAverageReward;
  if (text == "discounted") return Variant::kDiscounted;
  throw Error("unknown variant '" + text + "' (expected average or discounted)");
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

torch::Tensor ActorLoss(const torch::Tensor& log_pi, const torch::Tensor& q1, const torch::Tensor& q2,
                        double alpha) {
  return (alpha * log_pi - torch::min(q1, q2)).mean();
}

SquashedSample SquashedGaussian(const torch::Tensor& mean, const torch::Tensor& log_std, const torch::Tensor& noise) {
  const torch::Tensor u = mean + log_std.exp() * noise;
  const double half_log_2pi = 0.5 * std::log(2.0 * M_PI);
  const torch::Tensor gaussian = (-0.5 * noise.pow(2) - log_std - half_log_2pi).sum(-1);
  const torch::Tensor jacobian = (2.0 * (std::log(2.0) - u - torch::softplus(-2.0 * u))).sum(-1);
  return {torch::tanh(u), gaussian - jacobian};
}

void SetComputeThreads(int threads) {
  Require(threads >= 1, "thread count " + std::to_string(threads) + " is below 1");
  at::set_num_threads(threads);
  SetBlasThreads(threads);
}

void SetBlasThreads(int threads) {
  Require(threads >= 1, "BLAS thread count " + std::to_string(threads) + " is below 1");
  // Debian's libtorch calls the generic libblas.so.3 and cannot tell OpenBLAS
  // its thread count; without this OpenBLAS would use every core.
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(threads);
}

std::string DescribeBlas() {
  Dl_info info{};
  void* sgemm = ::dlsym(RTLD_DEFAULT, "sgemm_");
  if (!sgemm || !::dladdr(sgemm, &info) || !info.dli_fname) return "unknown BLAS (no sgemm_ bound)";
  // The file the binding came from, through the update-alternatives links.
  char resolved[PATH_MAX];
  const std::string file = ::realpath(info.dli_fname, resolved) ? resolved : info.dli_fname;
  std::string kind = "unrecognised BLAS";
  if (file.find("openblas") != std::string::npos) {
    kind = "OpenBLAS";
    using GetConfig = char* (*)();
    if (auto config = reinterpret_cast<GetConfig>(::dlsym(RTLD_DEFAULT, "openblas_get_config")))
      kind += std::string(" (") + config() + ")";
  } else if (file.find("atlas") != std::string::npos || file.find("f77blas") != std::string::npos) {
    kind = "ATLAS";
  } else if (file.find("/blas/") != std::string::npos) {
    kind = "reference BLAS";
  }
  return kind + ", sgemm_ from " + file;
}

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// PyTorch's nn.Linear initialisation: U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
torch::Tensor Uniform(at::IntArrayRef shape, int64_t fan_in) {
  const double bound = 1.0 / std::sqrt(static_cast<double>(fan_in));
  return torch::empty(shape).uniform_(-bound, bound).requires_grad_(true);
}

std::vector<torch::Tensor> Detached(const std::vector<torch::Tensor>& params) {
  std::vector<torch::Tensor> out;
  out.reserve(params.size());
  for (const auto& p : params) out.push_back(p.detach());
  return out;
}

torch::Tensor Blob(const std::vector<float>& data, int64_t rows, int64_t cols) {
  return torch::from_blob(const_cast<float*>(data.data()), {rows, cols}, torch::kFloat32);
}

}  // namespace

struct Agent::Impl {
  AgentOptions options;
  int obs_dim = 0, act_dim = 0;
  std::vector<torch::Tensor> actor;     // W0, b0, W1, b1, ...; W as [in, out]
  std::vector<torch::Tensor> critic;    // W0 [in, 2 h0], b0 [2 h0], then W [2, in, out], b [2, 1, out]
  std::vector<torch::Tensor> target;    // same shapes as critic, no grad
  std::unique_ptr<torch::optim::Adam> actor_opt, critic_opt;
  double rho = 0;
  int64_t updates = 0;
  UpdateTimes times;

  void Build() {
    std::vector<int64_t> widths{obs_dim};
    for (int h : options.hidden) widths.push_back(h);
    widths.push_back(2 * act_dim);
    for (size_t l = 0; l + 1 < widths.size(); ++l) {
      actor.push_back(Uniform({widths[l], widths[l + 1]}, widths[l]));
      actor.push_back(Uniform({widths[l + 1]}, widths[l]));
    }
    std::vector<int64_t> cw{obs_dim + act_dim};
    for (int h : options.hidden) cw.push_back(h);
    cw.push_back(1);
    critic.push_back(Uniform({cw[0], 2 * cw[1]}, cw[0]));
    critic.push_back(Uniform({2 * cw[1]}, cw[0]));
    for (size_t l = 1; l + 1 < cw.size(); ++l) {
      critic.push_back(Uniform({2, cw[l], cw[l + 1]}, cw[l]));
      critic.push_back(Uniform({2, 1, cw[l + 1]}, cw[l]));
    }
    for (const auto& p : critic) target.push_back(p.detach().clone());
    const auto adam = torch::optim::AdamOptions(options.learning_rate);
    actor_opt = std::make_unique<torch::optim::Adam>(actor, adam);
    critic_opt = std::make_unique<torch::optim::Adam>(critic, adam);
  }

  // [B, 2A] -> mean, clamped log std.
  std::pair<torch::Tensor, torch::Tensor> Policy(const torch::Tensor& obs) const {
    torch::Tensor x = obs;
    const size_t layers = actor.size() / 2;
    for (size_t l = 0; l < layers; ++l) {
      x = torch::addmm(actor[2 * l + 1], x, actor[2 * l]);
      if (l + 1 < layers) x = torch::relu(x);
    }
    return {x.narrow(1, 0, act_dim), x.narrow(1, act_dim, act_dim).clamp(options.log_std_min, options.log_std_max)};
  }

  // Both critics at once: [2, B].
  static torch::Tensor Critics(const std::vector<torch::Tensor>& p, const torch::Tensor& obs,
                               const torch::Tensor& action) {
    const int64_t batch = obs.size(0);
    torch::Tensor x = torch::relu(torch::addmm(p[1], torch::cat({obs, action}, 1), p[0]));
    x = x.view({batch, 2, -1}).transpose(0, 1);
    const size_t layers = p.size() / 2;
    for (size_t l = 1; l < layers; ++l) {
      x = torch::baddbmm(p[2 * l + 1], x, p[2 * l]);
      if (l + 1 < layers) x = torch::relu(x);
    }
    return x.squeeze(-1);
  }

  SquashedSample Sample(const torch::Tensor& obs) const {
    auto [mean, log_std] = Policy(obs);
    return SquashedGaussian(mean, log_std, torch::randn_like(mean));
  }
};

Agent::Agent(int obs_dim, int act_dim, const AgentOptions& options, uint64_t seed) : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("agent options: " + why);
  Require(obs_dim > 0 && act_dim > 0, "agent dimensions " + std::to_string(obs_dim) + "x" +
                                          std::to_string(act_dim) + " are not positive");
  SetComputeThreads(options.threads);
  torch::manual_seed(seed);
  impl_->options = options;
  impl_->obs_dim = obs_dim;
  impl_->act_dim = act_dim;
  impl_->rho = options.variant == Variant::kAverageReward ? options.rho0 : 0.0;
  impl_->Build();
}

Agent::~Agent() = default;

const AgentOptions& Agent::options() const { return impl_->options; }
int Agent::obs_dim() const { return impl_->obs_dim; }
int Agent::act_dim() const { return impl_->act_dim; }
double Agent::rho() const { return impl_->rho; }
int64_t Agent::updates() const { return impl_->updates; }
const UpdateTimes& Agent::times() const { return impl_->times; }

void Agent::Act(const float* obs, bool deterministic, float* action) {
  torch::NoGradGuard no_grad;
  const Impl& s = *impl_;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(obs), {1, s.obs_dim}, torch::kFloat32);
  torch::Tensor a;
  if (deterministic) {
    a = torch::tanh(s.Policy(x).first);
  } else {
    a = s.Sample(x).action;
  }
  a = a.contiguous();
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
  s.times.batch_to_tensor += Since(t);

  t = Clock::now();
  torch::Tensor y;
  double rho = s.rho;
  {
    torch::NoGradGuard no_grad;
    const SquashedSample next = s.Sample(next_obs);
    if (average) {
      // Qbar at (s', a') and at (s, a) in one pass of the target critics.
      const torch::Tensor q = Impl::Critics(s.target, torch::cat({next_obs, obs}), torch::cat({next.action, action}));
      const torch::Tensor qn = q.narrow(1, 0, B), qsa = q.narrow(1, B, B);
      y = CriticTarget(reward, done, qn[0], qn[1], next.log_pi, alpha, true, s.rho, 1.0);
      rho = UpdateRho(s.rho, qsa[0], qsa[1], y, s.options.rho_step);
    } else {
      const torch::Tensor q = Impl::Critics(s.target, next_obs, next.action);
      y = CriticTarget(reward, done, q[0], q[1], next.log_pi, alpha, false, 0.0, s.options.gamma);
    }
  }
  s.times.target += Since(t);

  t = Clock::now();
  const torch::Tensor q = Impl::Critics(s.critic, obs, action);
  const torch::Tensor critic_loss = CriticLoss(q[0], q[1], y);
  s.critic_opt->zero_grad();
  critic_loss.backward();
  s.critic_opt->step();
  s.rho = rho;
  s.times.critic += Since(t);

  t = Clock::now();
  const SquashedSample pi = s.Sample(obs);
  const torch::Tensor q_pi = Impl::Critics(Detached(s.critic), obs, pi.action);
  const torch::Tensor actor_loss = ActorLoss(pi.log_pi, q_pi[0], q_pi[1], alpha);
  s.actor_opt->zero_grad();
  actor_loss.backward();
  s.actor_opt->step();
  s.times.actor += Since(t);

  t = Clock::now();
  {
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < s.critic.size(); ++i) s.target[i].mul_(1.0 - s.options.tau).add_(s.critic[i], s.options.tau);
  }
  s.times.polyak += Since(t);
  ++s.updates;
  report.critic_loss = critic_loss.item<double>();
  report.actor_loss = actor_loss.item<double>();
  report.mean_log_pi = pi.log_pi.mean().item<double>();
  report.q_mean = torch::min(q_pi[0], q_pi[1]).mean().item<double>();
  report.rho = s.rho;
  return report;
}

std::string Agent::Save() const {
  const Impl& s = *impl_;
  torch::serialize::OutputArchive archive;
  auto put = [&](const std::string& prefix, const std::vector<torch::Tensor>& params) {
    for (size_t i = 0; i < params.size(); ++i) archive.write(prefix + std::to_string(i), params[i].detach());
  };
  put("actor.", s.actor);
  put("critic.", s.critic);
  put("target.", s.target);
  torch::serialize::OutputArchive actor_opt, critic_opt;
  s.actor_opt->save(actor_opt);
  s.critic_opt->save(critic_opt);
  archive.write("actor_opt", actor_opt);
  archive.write("critic_opt", critic_opt);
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
    auto get = [&](const std::string& prefix, std::vector<torch::Tensor>& params) {
      for (size_t i = 0; i < params.size(); ++i) {
        torch::Tensor t;
        archive.read(prefix + std::to_string(i), t);
        Require(t.sizes() == params[i].sizes(), "checkpoint tensor " + prefix + std::to_string(i) +
                                                    " has another shape than the network");
        torch::NoGradGuard no_grad;
        params[i].copy_(t);
      }
    };
    get("actor.", s.actor);
    get("critic.", s.critic);
    get("target.", s.target);
    torch::serialize::InputArchive actor_opt, critic_opt;
    archive.read("actor_opt", actor_opt);
    archive.read("critic_opt", critic_opt);
    s.actor_opt->load(actor_opt);
    s.critic_opt->load(critic_opt);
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
