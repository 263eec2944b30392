#pragma once
// Average-reward soft actor-critic (ASAC, definitions §5) and, behind
// AgentOptions::variant, the discounted SAC it derives from. The temperature
// is not the agent's: the trainer passes alpha from a TemperatureScheduler
// and feeds the scheduler the batch mean of log pi this update returns.
// libtorch stays in the implementation (losses.h is the torch-facing part).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "taskgeo/asac/replay.h"
#include "taskgeo/core/schema.h"
#include "taskgeo/core/spellings.h"

namespace taskgeo::asac {

enum class Variant {
  kAverageReward,  // ASAC: gamma = 1, the reward rate rho subtracted, no terminal states
  kDiscounted,     // SAC: gamma < 1, falls are terminal
};
// Spellings: "average", "discounted".
const SpellingTable<Variant>& Spellings(Variant);
using taskgeo::ToString;

struct AgentOptions {
  Variant variant = Variant::kAverageReward;
  double gamma = 0.99;                        // discounted only (ASAC's is 1)
  std::vector<int> hidden = {256, 256};       // both MLPs (actor and each critic)
  double learning_rate = 3e-4;                // Adam, actor and critics
  double tau = 0.005;                         // Polyak factor of the target critics
  double rho_step = 0.1;                      // ASAC: SGD step of rho on mean(Qbar(s,a) - y)
  double rho0 = 0;                            // ASAC: initial reward-rate estimate
  double log_std_min = -20, log_std_max = 2;  // clamp of the policy's log std (SAC's)
  int threads = 1;                            // the BLAS's threads (SetComputeThreads); 1 makes runs reproducible

  bool IsValid(std::string* why) const;
};

// run.json's "agent" object and train's flags (core/schema.h); hidden comes
// from train's --hidden "256,256".
inline auto Schema(const AgentOptions*) {
  using A = AgentOptions;
  return std::make_tuple(
      Field("variant", &A::variant, "average (ASAC, gamma = 1) or discounted (SAC)"),
      Field("gamma", &A::gamma, "discount of the discounted variant"),
      Field("hidden", &A::hidden, "hidden layer widths", nullptr),
      Field("learning_rate", &A::learning_rate, "Adam step of actor and critics", "--lr"),
      Field("tau", &A::tau, "Polyak factor"), Field("rho_step", &A::rho_step, "ASAC: SGD step of the reward rate"),
      Field("rho0", &A::rho0, "ASAC: initial reward-rate estimate", nullptr),
      Field("log_std_min", &A::log_std_min, "clamp of the policy's log std, below", nullptr),
      Field("log_std_max", &A::log_std_max, "clamp of the policy's log std, above", nullptr),
      Field("threads", &A::threads,
            "OpenBLAS threads for the matrix products; libtorch's own ops stay on 1 (1: reproducible)"));
}

// What one gradient step did.
struct UpdateReport {
  double critic_loss = 0;  // 0.5 (MSE(Q1, y) + MSE(Q2, y))
  double actor_loss = 0;   // mean(alpha log pi - min Q)
  double mean_log_pi = 0;  // batch mean of log pi(a|s) at the actor step (for the scheduler)
  double rho = 0;          // reward-rate estimate after the step (ASAC; 0 for SAC)
  double q_mean = 0;       // batch mean of min Q at the actor step
};

// Seconds spent inside Update, by part, accumulated since construction.
struct UpdateTimes {
  double batch_to_tensor = 0, target = 0, critic = 0, actor = 0, polyak = 0;
};

class Agent {
 public:
  // Seeds libtorch's generator with seed (network initialisation and policy noise).
  Agent(int obs_dim, int act_dim, const AgentOptions& options, uint64_t seed);
  ~Agent();
  Agent(const Agent&) = delete;
  Agent& operator=(const Agent&) = delete;

  const AgentOptions& options() const;
  int obs_dim() const;
  int act_dim() const;
  double rho() const;
  int64_t updates() const;

  // One action in [-1, 1]^act_dim: tanh of the mean (deterministic, for
  // evaluation) or a sample of the squashed Gaussian.
  void Act(const float* obs, bool deterministic, float* action);
  UpdateReport Update(const ReplayBatch& batch, double alpha);
  const UpdateTimes& times() const;

  // Networks, target networks, both optimisers, rho and libtorch's RNG state.
  std::string Save() const;
  void Load(const std::string& bytes);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// The agent's compute threads: `threads` for the matrix products (OpenBLAS),
// one for libtorch's own (element-wise) operations. Those are a small part
// of an update, and libtorch's OpenMP threads beside OpenBLAS's
// oversubscribe the cores: on 2 cores, 2 threads for both made the update
// 2.3 to 3.5 times slower than 1, 2 for OpenBLAS alone 1.25 times faster
// (docs/asac.md).
// (The BLAS itself: taskgeo/core/blas.h.)
void SetComputeThreads(int threads);

}  // namespace taskgeo::asac
