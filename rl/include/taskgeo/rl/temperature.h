#pragma once
// Temperature schedulers for MaxEnt RL: the MEW rule (constant
// thermodynamic speed, SPEC 5) and the baselines, behind one interface so
// that the tabular annealing experiments and the ASAC agent drive alpha the
// same way. No neural-network dependency.
#include <cstdint>
#include <memory>
#include <string>

namespace taskgeo::rl {

// What a scheduler sees at one update (one gradient step).
struct SchedulerInput {
  const double* rewards = nullptr;  // the most recent rewards, oldest first
  int64_t num_rewards = 0;
  double mean_log_pi = 0;           // batch mean of log pi(a|s) (entropy-target controller)
  int64_t step = 0;                 // updates so far
};

// What happened at one update.
struct SchedulerReport {
  double alpha = 0;
  double beta = 0;
  double friction = 0;         // the friction estimate used (0 when none)
  double friction_stderr = 0;  // its standard error
  bool updated = false;        // false during warm-up or for constant schedules
};

class TemperatureScheduler {
 public:
  virtual ~TemperatureScheduler() = default;
  virtual std::string name() const = 0;  // e.g. "mew/text", "auto", "const"
  virtual double alpha() const = 0;
  virtual SchedulerReport Update(const SchedulerInput& input) = 0;
  // Complete state as JSON text, for checkpoints; LoadState restores it.
  virtual std::string SaveState() const = 0;
  virtual void LoadState(const std::string& state) = 0;
};

// Options for MakeTemperatureScheduler; see rl/src for the defaults' sources.
struct TemperatureOptions {
  std::string mode = "mew";            // mew | const | auto | linear-beta | exp
  std::string convention = "text";     // mew: text | algorithm1 | reference-code | bregman
  double alpha0 = 0.2;
  double eta = 1e-5;                   // mew: thermodynamic speed
  int64_t recency = 5000;              // mew: N most recent rewards
  double eps = 1e-8;                   // mew: zeta + eps under the root
  int64_t warmup = 0;                  // updates before the first change
  double alpha_min = 0;                // optional floor (0: none)
  std::string window = "full";         // mew: lag window, full (reference) | sokal
  double target_entropy = 0;           // auto: usually -dim(A)
  double learning_rate = 3e-4;         // auto: Adam step on log alpha
  int64_t total_steps = 0;             // linear-beta / exp: steps from alpha0 to alpha_final
  double alpha_final = 0.02;           // linear-beta / exp

  bool IsValid(std::string* why) const;
};

std::unique_ptr<TemperatureScheduler> MakeTemperatureScheduler(const TemperatureOptions& options);

}  // namespace taskgeo::rl
