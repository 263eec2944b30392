#pragma once
// Temperature schedulers for MaxEnt RL: the MEW rule (constant
// thermodynamic speed, definitions §5) and the baselines, behind one interface so
// that the tabular annealing experiments and the ASAC agent drive alpha the
// same way. No neural-network dependency.
#include <cstdint>
#include <memory>
#include <string>

#include "taskgeo/core/schema.h"
#include "taskgeo/rl/reward_friction.h"
#include "taskgeo/rl/types.h"

namespace taskgeo::rl {

// What a scheduler sees at one update (one gradient step).
struct SchedulerInput {
  const double* rewards = nullptr;  // the most recent rewards, oldest first
  int64_t num_rewards = 0;
  double mean_log_pi = 0;  // batch mean of log pi(a|s) (entropy-target controller)
  int64_t step = 0;        // updates so far
  // How many of `rewards` (at the end) arrived since the previous update;
  // -1 = unknown. Only the rolling estimator uses it (-1 or a gap larger
  // than its window makes it reload the whole window).
  int64_t num_new_rewards = -1;
};

// What happened at one update.
struct SchedulerReport {
  double alpha = 0;
  double beta = 0;
  double friction = 0;            // the friction estimate used (0 when none)
  double friction_stderr = 0;     // its standard error
  bool updated = false;           // false during warm-up or for constant schedules
  double delta_beta = 0;          // the step taken in beta
  double friction_two_sided = 0;  // S2 (bregman), 0 when none
  int lag_window = 0;             // lags summed by the estimator
  int64_t num_rewards = 0;        // rewards the estimate used
  bool floored = false;           // alpha was held at alpha_min
  bool held = false;              // mew: beta held, the estimate being unresolved
  bool capped = false;            // mew: the step was cut to max_relative_step * beta
  int64_t held_updates = 0;       // mew: held updates so far (after warm-up)
  int64_t capped_updates = 0;     // mew: capped updates so far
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

// The step in beta of one MEW update, given the friction. A negative
// estimate (reference-code's full window gives them) is clipped to 0 before
// eps is added; reference-code floors beta * zeta at 1e-3 as the authors' code does.
// Throws taskgeo::Error when the step is not finite (eps = 0 with zero friction).
double MewStep(MewConvention convention, double beta, double eta, double eps, double one_sided, double two_sided);

// Options for MakeTemperatureScheduler; see rl/src for the defaults' sources.
struct TemperatureOptions {
  TemperatureSchedule mode = TemperatureSchedule::kMew;  // any but optimal (that one needs the exact MDP: rl/anneal.h)
  MewConvention convention = MewConvention::kText;       // mew: the update rule
  double alpha0 = 0.2;                                   // the paper's initial temperature
  double eta = 1e-5;                                     // mew: thermodynamic speed (paper sweeps 1e-7..1e-4)
  int64_t recency = 5000;                                // mew: N most recent rewards (paper: 5000)
  double eps = 1e-8;                                     // mew: zeta + eps under the root
  int64_t warmup = 0;                                    // updates before the first change
  double alpha_min = 0;                                  // optional floor (0: none)
  FrictionWindow window = FrictionWindow::kSokal;        // mew: the friction estimator's window
  // mew: no step from an unresolved estimate. With hold_unresolved, beta is
  // held (and the update counted as held) when
  //   zeta <= 0,  or the window rule was not met,  or  se(zeta) / zeta > max_relative_stderr.
  // 0.5 keeps zeta's 2-standard-error interval clear of 0.
  bool hold_unresolved = true;
  double max_relative_stderr = 0.5;
  // mew: |d beta| / beta <= max_relative_step per update (0: no cap), so no
  // single estimate moves alpha by more than 0.1% (the default); a thousand
  // capped updates in a row change alpha by at most a factor e.
  double max_relative_step = 1e-3;
  double target_entropy = 0;                                      // auto: usually -dim(A)
  double learning_rate = 3e-4;                                    // auto: Adam step on log alpha (SAC's default)
  int64_t total_steps = 0;                                        // linear-beta / exp: steps from alpha0 to alpha_final
  double alpha_final = 0.02;                                      // linear-beta / exp
  FrictionEstimatorKind estimator = FrictionEstimatorKind::kFft;  // mew: fft (reference) | rolling
  int max_lag = 1000;                                             // mew, rolling: last lag held
  double sokal_c = 5.0;                                           // mew, sokal window: M >= c tau_int(M)
  // auto: Adam's constants (PyTorch defaults, as SAC uses them).
  double adam_beta1 = 0.9, adam_beta2 = 0.999, adam_epsilon = 1e-8;

  bool IsValid(std::string* why) const;
};

// run.json's "temperature" object and train's flags (core/schema.h); mode
// and alpha0 also come together from train's --temperature, "mew" or "const:ALPHA".
inline auto Schema(const TemperatureOptions*) {
  using T = TemperatureOptions;
  return std::make_tuple(
      Field("mode", &T::mode, "the schedule", nullptr), Field("convention", &T::convention, "MEW: the update rule"),
      Field("alpha0", &T::alpha0, "initial temperature (const:ALPHA overrides)"),
      Field("eta", &T::eta, "MEW thermodynamic speed"),
      Field("recency", &T::recency, "MEW: rewards in the friction window"),
      Field("eps", &T::eps, "MEW: zeta + eps under the root", nullptr),
      Field("warmup", &T::warmup, "updates before the first change", nullptr),
      Field("alpha_min", &T::alpha_min, "floor of alpha (0: none)", nullptr),
      Field("window", &T::window, "MEW friction estimator (reference-code is degenerate)"),
      Field("hold_unresolved", &T::hold_unresolved, "MEW: step even on a non-positive or unresolved friction estimate",
            "!--no-hold"),
      Field("max_relative_stderr", &T::max_relative_stderr,
            "MEW: hold beta when the friction's standard error exceeds this fraction of it"),
      Field("max_relative_step", &T::max_relative_step, "MEW: cap on |d beta| / beta per update (0: none)"),
      Field("target_entropy", &T::target_entropy, "auto: the entropy target (0: -dim(A))", nullptr),
      Field("learning_rate", &T::learning_rate, "auto: Adam step on log alpha", nullptr),
      Field("total_steps", &T::total_steps, "linear-beta / exp: steps from alpha0 to alpha_final", nullptr),
      Field("alpha_final", &T::alpha_final, "linear-beta / exp: the last temperature", nullptr),
      Field("estimator", &T::estimator, "MEW autocovariance"),
      Field("max_lag", &T::max_lag, "MEW, rolling: last lag held", nullptr),
      Field("sokal_c", &T::sokal_c, "MEW, sokal: window constant c (M >= c tau_int(M))"),
      Field("adam_beta1", &T::adam_beta1, "auto: Adam's beta1", nullptr),
      Field("adam_beta2", &T::adam_beta2, "auto: Adam's beta2", nullptr),
      Field("adam_epsilon", &T::adam_epsilon, "auto: Adam's epsilon", nullptr));
}

std::unique_ptr<TemperatureScheduler> MakeTemperatureScheduler(const TemperatureOptions& options);

// The MEW scheduler, exposed so that a caller who knows the friction (the
// exact tabular experiments) can drive the same rule without a reward window.
class MewScheduler : public TemperatureScheduler {
 public:
  explicit MewScheduler(const TemperatureOptions& options);
  std::string name() const override;
  double alpha() const override;
  SchedulerReport Update(const SchedulerInput& input) override;
  // One update with a given friction (warm-up, the hold rule, the cap and
  // alpha_min apply as in Update).
  SchedulerReport Step(const RewardFriction& friction);
  std::string SaveState() const override;
  void LoadState(const std::string& state) override;
  double beta() const { return beta_; }

 private:
  RewardFriction EstimateFriction(const SchedulerInput& input);
  TemperatureOptions options_;
  FrictionOptions friction_options_;
  double beta_;
  int64_t updates_ = 0, held_ = 0, capped_ = 0;
  RewardFrictionEstimator fft_;
  std::unique_ptr<RollingAutocovariance> rolling_;
};

}  // namespace taskgeo::rl
