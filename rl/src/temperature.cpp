#include "taskgeo/rl/temperature.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "taskgeo/core/error.h"

namespace taskgeo::rl {

using nlohmann::json;

// The authors' code floors beta * sum C here before the root.
constexpr double kReferenceCodeFloor = 1e-3;

double MewStep(MewConvention convention, double beta, double eta, double eps, double one_sided, double two_sided) {
  const double zeta = std::max(one_sided, 0.0);
  double step = 0;
  switch (convention) {
    case MewConvention::kText:
      step = eta / std::sqrt(zeta + eps);
      break;
    case MewConvention::kAlgorithm1:
      step = eta / (beta * std::sqrt(zeta + eps));
      break;
    case MewConvention::kReferenceCode:
      step = eta / std::sqrt(std::max(beta * one_sided, kReferenceCodeFloor));
      break;
    case MewConvention::kBregman:
      step = eta * std::sqrt(beta / (std::max(two_sided, 0.0) + eps));
      break;
  }
  if (!std::isfinite(step))
    throw Error("MEW " + ToString(convention) + ": the step in beta is not finite (friction " +
                std::to_string(one_sided) + ", eps " + std::to_string(eps) + "); use eps > 0");
  return step;
}

bool TemperatureOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!OnlineRuns(mode)) return fail("the optimal schedule needs the exact MDP (rl/anneal.h), not a reward stream");
  if (!(std::isfinite(alpha0) && alpha0 > 0)) return fail("alpha0 must be positive, got " + std::to_string(alpha0));
  if (!(std::isfinite(alpha_min) && alpha_min >= 0))
    return fail("alpha_min must be >= 0, got " + std::to_string(alpha_min));
  if (alpha_min > alpha0)
    return fail("alpha_min " + std::to_string(alpha_min) + " exceeds alpha0 " + std::to_string(alpha0));
  if (warmup < 0) return fail("warmup must be >= 0, got " + std::to_string(warmup));
  if (mode == TemperatureSchedule::kMew) {
    if (!(std::isfinite(eta) && eta >= 0)) return fail("eta must be >= 0, got " + std::to_string(eta));
    if (recency < 2) return fail("recency N must be >= 2, got " + std::to_string(recency));
    if (!(std::isfinite(eps) && eps >= 0)) return fail("eps must be >= 0, got " + std::to_string(eps));
    if (!(sokal_c > 0)) return fail("sokal_c must be positive, got " + std::to_string(sokal_c));
    if (!(max_relative_stderr > 0))
      return fail("max_relative_stderr must be positive, got " + std::to_string(max_relative_stderr));
    if (!(std::isfinite(max_relative_step) && max_relative_step >= 0))
      return fail("max_relative_step must be >= 0, got " + std::to_string(max_relative_step));
    if (estimator == FrictionEstimatorKind::kRolling && (max_lag < 0 || max_lag >= recency))
      return fail("max_lag must lie in [0, recency - 1], got " + std::to_string(max_lag));
  }
  if (mode == TemperatureSchedule::kLinearBeta || mode == TemperatureSchedule::kExponential) {
    if (total_steps < 1)
      return fail("total_steps must be >= 1 for " + ToString(mode) + ", got " + std::to_string(total_steps));
    if (!(std::isfinite(alpha_final) && alpha_final > 0))
      return fail("alpha_final must be positive, got " + std::to_string(alpha_final));
  }
  if (mode == TemperatureSchedule::kEntropyTarget) {
    if (!(std::isfinite(learning_rate) && learning_rate >= 0))
      return fail("learning_rate must be >= 0, got " + std::to_string(learning_rate));
    if (!std::isfinite(target_entropy)) return fail("target_entropy must be finite");
    if (!(adam_beta1 >= 0 && adam_beta1 < 1 && adam_beta2 >= 0 && adam_beta2 < 1 && adam_epsilon > 0))
      return fail("Adam constants must satisfy 0 <= beta1, beta2 < 1 and epsilon > 0");
  }
  return true;
}

namespace {

json Parse(const std::string& state, const std::string& expected_name) {
  json j;
  try {
    j = json::parse(state);
  } catch (const json::exception& e) {
    throw Error("temperature scheduler: state is not valid JSON: " + std::string(e.what()));
  }
  Require(j.is_object() && j.value("scheduler", "") == expected_name,
          "temperature scheduler: state belongs to '" + (j.is_object() ? j.value("scheduler", "?") : "?") + "', not '" +
              expected_name + "'");
  return j;
}

// Applies the optional floor; returns whether it bound.
bool Floor(double& beta, double alpha_min) {
  if (alpha_min > 0 && beta > 1.0 / alpha_min) {
    beta = 1.0 / alpha_min;
    return true;
  }
  return false;
}

SchedulerReport Report(double beta, bool updated) {
  SchedulerReport r;
  r.beta = beta;
  r.alpha = 1.0 / beta;
  r.updated = updated;
  return r;
}

class ConstantScheduler : public TemperatureScheduler {
 public:
  explicit ConstantScheduler(const TemperatureOptions& o) : alpha_(o.alpha0) {}
  std::string name() const override { return "const"; }
  double alpha() const override { return alpha_; }
  SchedulerReport Update(const SchedulerInput&) override { return Report(1.0 / alpha_, false); }
  std::string SaveState() const override { return json{{"scheduler", name()}, {"alpha", alpha_}}.dump(); }
  void LoadState(const std::string& state) override { alpha_ = Parse(state, name()).at("alpha").get<double>(); }

 private:
  double alpha_;
};

// linear-beta and exp: a fixed function of the number of updates after
// warm-up, reaching alpha_final after total_steps and staying there.
class ProgrammedScheduler : public TemperatureScheduler {
 public:
  explicit ProgrammedScheduler(const TemperatureOptions& o) : o_(o) {}
  std::string name() const override { return ToString(o_.mode); }
  double alpha() const override { return 1.0 / BetaAt(updates_); }
  SchedulerReport Update(const SchedulerInput&) override {
    const double before = BetaAt(updates_);
    ++updates_;
    double beta = BetaAt(updates_);
    SchedulerReport r = Report(beta, beta != before);
    r.delta_beta = beta - before;
    r.floored = o_.alpha_min > 0 && 1.0 / beta <= o_.alpha_min;
    return r;
  }
  std::string SaveState() const override { return json{{"scheduler", name()}, {"updates", updates_}}.dump(); }
  void LoadState(const std::string& state) override { updates_ = Parse(state, name()).at("updates").get<int64_t>(); }

 private:
  double BetaAt(int64_t updates) const {
    const double f = double(std::clamp<int64_t>(updates - o_.warmup, 0, o_.total_steps)) / double(o_.total_steps);
    double beta = o_.mode == TemperatureSchedule::kLinearBeta
                      ? 1.0 / o_.alpha0 + f * (1.0 / o_.alpha_final - 1.0 / o_.alpha0)
                      : 1.0 / (o_.alpha0 * std::pow(o_.alpha_final / o_.alpha0, f));
    Floor(beta, o_.alpha_min);
    return beta;
  }
  TemperatureOptions o_;
  int64_t updates_ = 0;
};

// SAC's automatic temperature: Adam on log alpha for the loss
// -log_alpha * (log_pi + target_entropy), whose gradient is
// -(mean log pi + target): alpha falls while the entropy exceeds the target.
class EntropyTargetScheduler : public TemperatureScheduler {
 public:
  explicit EntropyTargetScheduler(const TemperatureOptions& o) : o_(o), log_alpha_(std::log(o.alpha0)) {}
  std::string name() const override { return "auto"; }
  double alpha() const override { return std::exp(log_alpha_); }
  SchedulerReport Update(const SchedulerInput& input) override {
    if (!std::isfinite(input.mean_log_pi)) throw Error("entropy-target scheduler: mean log pi is not finite");
    const double before = alpha();
    ++updates_;
    if (updates_ <= o_.warmup) return Report(1.0 / before, false);
    const double gradient = -(input.mean_log_pi + o_.target_entropy);
    ++adam_steps_;
    m_ = o_.adam_beta1 * m_ + (1 - o_.adam_beta1) * gradient;
    v_ = o_.adam_beta2 * v_ + (1 - o_.adam_beta2) * gradient * gradient;
    const double m_hat = m_ / (1 - std::pow(o_.adam_beta1, double(adam_steps_)));
    const double v_hat = v_ / (1 - std::pow(o_.adam_beta2, double(adam_steps_)));
    log_alpha_ -= o_.learning_rate * m_hat / (std::sqrt(v_hat) + o_.adam_epsilon);
    SchedulerReport r;
    if (o_.alpha_min > 0 && log_alpha_ < std::log(o_.alpha_min)) {
      log_alpha_ = std::log(o_.alpha_min);
      r.floored = true;
    }
    r.alpha = alpha();
    r.beta = 1.0 / r.alpha;
    r.updated = true;
    r.delta_beta = r.beta - 1.0 / before;
    return r;
  }
  std::string SaveState() const override {
    return json{{"scheduler", name()},       {"log_alpha", log_alpha_}, {"m", m_}, {"v", v_},
                {"adam_steps", adam_steps_}, {"updates", updates_}}
        .dump();
  }
  void LoadState(const std::string& state) override {
    const json j = Parse(state, name());
    log_alpha_ = j.at("log_alpha").get<double>();
    m_ = j.at("m").get<double>();
    v_ = j.at("v").get<double>();
    adam_steps_ = j.at("adam_steps").get<int64_t>();
    updates_ = j.at("updates").get<int64_t>();
  }

 private:
  TemperatureOptions o_;
  double log_alpha_;
  double m_ = 0, v_ = 0;
  int64_t adam_steps_ = 0, updates_ = 0;
};

}  // namespace

MewScheduler::MewScheduler(const TemperatureOptions& options)
    : options_(options),
      friction_options_{options.window, options.sokal_c},
      beta_(1.0 / options.alpha0),
      fft_(friction_options_) {
  RequireValid(options, "temperature options");
  if (options_.estimator == FrictionEstimatorKind::kRolling)
    rolling_ = std::make_unique<RollingAutocovariance>(options.recency, options.max_lag);
}

std::string MewScheduler::name() const { return "mew/" + ToString(options_.convention); }
double MewScheduler::alpha() const { return 1.0 / beta_; }

RewardFriction MewScheduler::EstimateFriction(const SchedulerInput& input) {
  if (input.rewards == nullptr && input.num_rewards != 0) throw Error("MEW scheduler: rewards pointer is null");
  const int64_t n = std::min(input.num_rewards, options_.recency);
  const double* recent = input.rewards + (input.num_rewards - n);
  if (options_.estimator == FrictionEstimatorKind::kFft) {
    if (n < 2) throw Error("MEW scheduler: needs at least 2 rewards, got " + std::to_string(input.num_rewards));
    return fft_.Estimate(recent, n);
  }
  // Incremental only when the rewards it holds plus the new ones cover the
  // window the caller sees; otherwise the window is reloaded whole.
  const bool reload =
      input.num_new_rewards < 0 || input.num_new_rewards > n || rolling_->size() + input.num_new_rewards < n;
  if (reload) {
    rolling_ = std::make_unique<RollingAutocovariance>(options_.recency, options_.max_lag);
    for (int64_t i = 0; i < n; ++i) rolling_->Push(recent[i]);
  } else {
    for (int64_t i = input.num_rewards - input.num_new_rewards; i < input.num_rewards; ++i)
      rolling_->Push(input.rewards[i]);
  }
  return rolling_->Estimate(friction_options_);
}

SchedulerReport MewScheduler::Update(const SchedulerInput& input) {
  const RewardFriction f = EstimateFriction(input);
  return Step(f);
}

SchedulerReport MewScheduler::Step(const RewardFriction& f) {
  ++updates_;
  SchedulerReport r;
  r.friction = f.one_sided;
  r.friction_stderr = f.standard_error;
  r.friction_two_sided = f.two_sided;
  r.lag_window = f.window;
  r.num_rewards = f.samples;
  if (updates_ > options_.warmup) {
    const bool unresolved =
        !(f.one_sided > 0) || !f.resolved || f.standard_error > options_.max_relative_stderr * f.one_sided;
    if (options_.hold_unresolved && unresolved) {
      r.held = true;
      ++held_;
    } else {
      const double before = beta_;
      double step = MewStep(options_.convention, beta_, options_.eta, options_.eps, f.one_sided, f.two_sided);
      if (options_.max_relative_step > 0 && std::abs(step) > options_.max_relative_step * beta_) {
        step = std::copysign(options_.max_relative_step * beta_, step);
        r.capped = true;
        ++capped_;
      }
      beta_ += step;
      r.floored = Floor(beta_, options_.alpha_min);
      r.delta_beta = beta_ - before;
      r.updated = true;
    }
  }
  r.held_updates = held_;
  r.capped_updates = capped_;
  r.beta = beta_;
  r.alpha = 1.0 / beta_;
  return r;
}

std::string MewScheduler::SaveState() const {
  json j = {{"scheduler", name()}, {"beta", beta_}, {"updates", updates_}, {"held", held_}, {"capped", capped_}};
  if (rolling_) {
    const RollingAutocovariance::State s = rolling_->GetState();
    j["rolling"] = {{"capacity", s.capacity},
                    {"max_lag", s.max_lag},
                    {"shift", s.shift},
                    {"has_shift", s.has_shift},
                    {"pushes_since_refresh", s.pushes_since_refresh},
                    {"window", s.window},
                    {"products", s.products},
                    {"total", s.total}};
  }
  return j.dump();
}

void MewScheduler::LoadState(const std::string& state) {
  const json j = Parse(state, name());
  beta_ = j.at("beta").get<double>();
  updates_ = j.at("updates").get<int64_t>();
  held_ = j.value("held", int64_t{0});
  capped_ = j.value("capped", int64_t{0});
  Require(std::isfinite(beta_) && beta_ > 0, "MEW scheduler: saved beta " + std::to_string(beta_) + " is not positive");
  if (rolling_) {
    Require(j.contains("rolling"), "MEW scheduler: saved state has no rolling estimator");
    const json& r = j.at("rolling");
    RollingAutocovariance::State s;
    s.capacity = r.at("capacity").get<int64_t>();
    s.max_lag = r.at("max_lag").get<int>();
    s.shift = r.at("shift").get<double>();
    s.has_shift = r.at("has_shift").get<bool>();
    s.pushes_since_refresh = r.at("pushes_since_refresh").get<int64_t>();
    s.window = r.at("window").get<std::vector<double>>();
    s.products = r.at("products").get<std::vector<double>>();
    s.total = r.at("total").get<double>();
    rolling_ = std::make_unique<RollingAutocovariance>(RollingAutocovariance::FromState(s));
  }
}

std::unique_ptr<TemperatureScheduler> MakeTemperatureScheduler(const TemperatureOptions& options) {
  RequireValid(options, "temperature options");
  switch (options.mode) {
    case TemperatureSchedule::kMew:
      return std::make_unique<MewScheduler>(options);
    case TemperatureSchedule::kConstant:
      return std::make_unique<ConstantScheduler>(options);
    case TemperatureSchedule::kEntropyTarget:
      return std::make_unique<EntropyTargetScheduler>(options);
    case TemperatureSchedule::kLinearBeta:
    case TemperatureSchedule::kExponential:
      return std::make_unique<ProgrammedScheduler>(options);
    case TemperatureSchedule::kOptimal:
      break;  // refused by IsValid
  }
  throw Error("temperature scheduler: no online scheduler for '" + ToString(options.mode) + "'");
}

}  // namespace taskgeo::rl
