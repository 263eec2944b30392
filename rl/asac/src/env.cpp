#include "taskgeo/asac/env.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <sstream>

#include "taskgeo/core/error.h"

namespace taskgeo::asac {
namespace detail {
const std::map<std::string, std::string>& BuiltinModels();  // generated models.cpp
}  // namespace detail

const SpellingTable<TaskKind>& Spellings(TaskKind) {
  static const SpellingTable<TaskKind> table{"task",
                                             {{TaskKind::kHumanoid, "humanoid"},
                                              {TaskKind::kHumanoidV5, "humanoid-v5"},
                                              {TaskKind::kHopper, "hopper"},
                                              {TaskKind::kHalfCheetah, "half-cheetah"},
                                              {TaskKind::kPendulum, "pendulum"},
                                              {TaskKind::kCartPole, "cartpole"},
                                              {TaskKind::kFile, "file"}}};
  return table;
}

bool EnvOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (task == TaskKind::kFile && model_path.empty()) return fail("task 'file' needs a model path");
  if (frame_skip < 0) return fail("frame_skip " + std::to_string(frame_skip) + " is negative");
  if (!std::isfinite(reset_noise)) return fail("reset_noise is not finite");
  if (max_episode_steps < 0) return fail("max_episode_steps " + std::to_string(max_episode_steps) + " is negative");
  return true;
}

namespace {

// Gymnasium Humanoid-v5 constants (definitions §5).
constexpr double kForwardWeight = 1.25;
constexpr double kHealthyReward = 5.0;
constexpr double kCtrlCostWeight = 0.1;
constexpr double kContactCostWeight = 5e-7;
constexpr double kContactCostMax = 10.0;
constexpr double kHealthyZMin = 1.0, kHealthyZMax = 2.0;
constexpr double kLocomotionControlDt = 0.015;
constexpr int kHumanoidV5FrameSkip = 5;  // 5 x 0.003 s on models/humanoid-v5.xml

// Gymnasium Hopper-v5 and HalfCheetah-v5 constants.
constexpr double kHopperCtrlCostWeight = 1e-3, kHopperHealthyReward = 1.0;
constexpr double kHopperHealthyZMin = 0.7, kHopperHealthyAngle = 0.2, kHopperHealthyState = 100.0;
constexpr double kHopperVelocityClip = 10.0;
constexpr double kCheetahCtrlCostWeight = 0.1;

// Cart-pole: the classic failure thresholds. A fall costs 100, the order of
// what it costs a discounted agent (1 / (1 - 0.99) steps of reward); with
// only the lost +1 the average-reward signal of a fall would be drowned by
// the entropy bonus.
constexpr double kCartPoleMaxAngle = 0.2, kCartPoleMaxX = 2.4, kCartPoleFallReward = -100.0;

constexpr double kPendulumMaxSpeed = 8.0;

double WrapAngle(double a) { return std::remainder(a, 2.0 * M_PI); }

void Append(std::string* out, const void* data, size_t bytes) { out->append(static_cast<const char*>(data), bytes); }
void AppendDoubles(std::string* out, const mjtNum* data, int n) {
  const int64_t count = n;
  Append(out, &count, sizeof(count));
  Append(out, data, sizeof(mjtNum) * static_cast<size_t>(n));
}

class Reader {
 public:
  explicit Reader(const std::string& bytes) : bytes_(bytes) {}
  void Read(void* data, size_t n) {
    Require(pos_ + n <= bytes_.size(), "environment state is truncated");
    std::memcpy(data, bytes_.data() + pos_, n);
    pos_ += n;
  }
  void ReadDoubles(mjtNum* data, int n, const char* what) {
    int64_t count = 0;
    Read(&count, sizeof(count));
    Require(count == n, std::string("environment state has ") + std::to_string(count) + " " + what +
                            " values, the model " + std::to_string(n));
    Read(data, sizeof(mjtNum) * static_cast<size_t>(n));
  }
  std::string Rest() const { return bytes_.substr(pos_); }

 private:
  const std::string& bytes_;
  size_t pos_ = 0;
};

mjModel* LoadModel(const EnvOptions& o) {
  char error[1000] = "";
  mjModel* m = nullptr;
  std::string label;
  if (o.model_path.empty() && o.task != TaskKind::kHumanoid) {
    const std::string name = ToString(o.task);
    const std::string& xml = detail::BuiltinModels().at(name);
    label = "built-in " + name + ".xml";
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const std::string file = name + ".xml";
    Require(mj_makeEmptyFileVFS(vfs.get(), file.c_str(), static_cast<int>(xml.size())) == 0,
            "cannot create the in-memory file for " + label);
    const int index = mj_findFileVFS(vfs.get(), file.c_str());
    std::memcpy(vfs->filedata[index], xml.data(), xml.size());
    m = mj_loadXML(file.c_str(), vfs.get(), error, sizeof(error));
    mj_deleteVFS(vfs.get());
  } else {
    label = o.model_path.empty() ? std::string(kHumanoidModelPath) : o.model_path;
    m = mj_loadXML(label.c_str(), nullptr, error, sizeof(error));
  }
  if (!m) {
    std::string why = error;  // MuJoCo's message spans lines; the CLI prints one
    std::replace(why.begin(), why.end(), '\n', ' ');
    throw Error("cannot load MJCF '" + label + "': " + why);
  }
  return m;
}

}  // namespace

struct Env::Impl {
  EnvOptions options;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int frame_skip = 1;
  int64_t max_steps = 1000;
  double noise = 0.01;
  int64_t step = 0;
  bool free_root = false;
  int obs_dim = 0;
  std::vector<std::string> term_names;
  std::vector<double> terms;
  std::mt19937_64 rng{0};
  std::string model_label;

  ~Impl() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }

  double dt() const { return m->opt.timestep * frame_skip; }

  double MassCenterX() const {
    double mass = 0, x = 0;
    for (int b = 0; b < m->nbody; ++b) {
      mass += m->body_mass[b];
      x += m->body_mass[b] * d->xipos[3 * b];
    }
    return x / mass;
  }

  void Observe(float* obs) const {
    int k = 0;
    auto put = [&](const mjtNum* v, int n) {
      for (int i = 0; i < n; ++i) obs[k++] = static_cast<float>(v[i]);
    };
    switch (options.task) {
      case TaskKind::kHumanoid:
      case TaskKind::kHumanoidV5:
        // Gymnasium v5: qpos[2:], qvel, cinert[1:], cvel[1:], qfrc_actuator[6:], cfrc_ext[1:].
        put(d->qpos + 2, m->nq - 2);
        put(d->qvel, m->nv);
        put(d->cinert + 10, 10 * (m->nbody - 1));
        put(d->cvel + 6, 6 * (m->nbody - 1));
        put(d->qfrc_actuator + 6, m->nv - 6);
        put(d->cfrc_ext + 6, 6 * (m->nbody - 1));
        break;
      case TaskKind::kHopper:
        // Gymnasium v5: qpos[1:], clip(qvel, -10, 10).
        put(d->qpos + 1, m->nq - 1);
        for (int i = 0; i < m->nv; ++i)
          obs[k++] = static_cast<float>(std::clamp(d->qvel[i], -kHopperVelocityClip, kHopperVelocityClip));
        break;
      case TaskKind::kHalfCheetah:
        // Gymnasium v5: qpos[1:], qvel.
        put(d->qpos + 1, m->nq - 1);
        put(d->qvel, m->nv);
        break;
      case TaskKind::kPendulum:
        obs[k++] = static_cast<float>(std::cos(d->qpos[0]));
        obs[k++] = static_cast<float>(std::sin(d->qpos[0]));
        obs[k++] = static_cast<float>(d->qvel[0]);
        break;
      case TaskKind::kCartPole:
      case TaskKind::kFile:
        put(d->qpos + (free_root ? 2 : 0), m->nq - (free_root ? 2 : 0));
        put(d->qvel, m->nv);
        break;
    }
  }

  int ObsDim() const {
    switch (options.task) {
      case TaskKind::kHumanoid:
      case TaskKind::kHumanoidV5:
        return (m->nq - 2) + m->nv + 22 * (m->nbody - 1) + (m->nv - 6);
      case TaskKind::kHopper:
      case TaskKind::kHalfCheetah:
        return (m->nq - 1) + m->nv;
      case TaskKind::kPendulum:
        return 3;
      case TaskKind::kCartPole:
      case TaskKind::kFile:
        return m->nq - (free_root ? 2 : 0) + m->nv;
    }
    return 0;
  }

  void Simulate(const float* action) {
    for (int i = 0; i < m->nu; ++i) {
      const double a = std::clamp(static_cast<double>(action[i]), -1.0, 1.0);
      if (m->actuator_ctrllimited[i]) {
        const double lo = m->actuator_ctrlrange[2 * i], hi = m->actuator_ctrlrange[2 * i + 1];
        d->ctrl[i] = lo + 0.5 * (a + 1.0) * (hi - lo);
      } else {
        d->ctrl[i] = a;
      }
    }
    for (int i = 0; i < frame_skip; ++i) mj_step(m, d);
    // mj_step leaves cacc/cfrc_ext stale unless a sensor needs them; Gymnasium
    // refreshes them the same way before observing.
    mj_rnePostConstraint(m, d);
  }

  // Gymnasium's Hopper health: z > 0.7, |pitch| < 0.2 and every other
  // coordinate and velocity (state_vector()[2:]) inside (-100, 100).
  bool HopperHealthy() const {
    const double z = d->qpos[1], angle = d->qpos[2];
    for (int i = 2; i < m->nq; ++i)
      if (std::abs(d->qpos[i]) >= kHopperHealthyState) return false;
    for (int i = 0; i < m->nv; ++i)
      if (std::abs(d->qvel[i]) >= kHopperHealthyState) return false;
    return z > kHopperHealthyZMin && std::abs(angle) < kHopperHealthyAngle;
  }

  // After qpos and qvel are set: derived quantities, a new episode, its observation.
  void BeginEpisode(float* obs) {
    mj_forward(m, d);
    step = 0;
    std::fill(terms.begin(), terms.end(), 0.0);
    Observe(obs);
  }

  double CtrlSquared() const {
    double s = 0;
    for (int i = 0; i < m->nu; ++i) s += d->ctrl[i] * d->ctrl[i];
    return s;
  }
};

Env::Env(const EnvOptions& options) : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("environment options: " + why);
  Impl& s = *impl_;
  s.options = options;
  s.m = LoadModel(options);
  s.d = mj_makeData(s.m);
  Require(s.m->nu > 0, "model '" + options.model_path + "' has no actuators");
  s.free_root = s.m->njnt > 0 && s.m->jnt_type[0] == mjJNT_FREE;
  const auto skip_for = [&](double control_dt) {
    return std::max(1, static_cast<int>(std::lround(control_dt / s.m->opt.timestep)));
  };
  switch (options.task) {
    case TaskKind::kHumanoid:
    case TaskKind::kHumanoidV5:
      Require(s.free_root, "humanoid model '" + options.model_path + "' has no free root joint");
      Require(s.m->nv > 6, "humanoid model has no joints besides its root");
      s.frame_skip = options.task == TaskKind::kHumanoidV5 ? kHumanoidV5FrameSkip : skip_for(kLocomotionControlDt);
      s.max_steps = 1000;
      s.noise = 0.01;
      s.term_names = {"forward", "healthy", "-ctrl_cost", "-contact_cost"};
      break;
    case TaskKind::kHopper:
    case TaskKind::kHalfCheetah: {
      const bool hopper = options.task == TaskKind::kHopper;
      Require(s.m->njnt >= 3 && s.m->jnt_type[0] == mjJNT_SLIDE && s.m->jnt_type[1] == mjJNT_SLIDE &&
                  s.m->jnt_type[2] == mjJNT_HINGE,
              ToString(options.task) + " model must start with a planar root (slide x, slide z, hinge)");
      s.frame_skip = hopper ? 4 : 5;
      s.max_steps = 1000;
      s.noise = hopper ? 5e-3 : 0.1;
      s.term_names = hopper ? std::vector<std::string>{"forward", "healthy", "-ctrl_cost"}
                            : std::vector<std::string>{"forward", "-ctrl_cost"};
      break;
    }
    case TaskKind::kPendulum:
      Require(s.m->nq == 1 && s.m->nv == 1 && s.m->nu == 1, "pendulum model must have one hinge and one actuator");
      s.frame_skip = skip_for(0.05);
      s.max_steps = 200;
      s.noise = 1.0;
      s.term_names = {"-angle_cost", "-velocity_cost", "-ctrl_cost"};
      break;
    case TaskKind::kCartPole:
      Require(s.m->nq == 2 && s.m->nv == 2 && s.m->nu == 1,
              "cart-pole model must have a slider, a hinge and one actuator");
      s.frame_skip = skip_for(0.02);
      s.max_steps = 1000;
      s.noise = 0.05;
      s.term_names = {"alive", "fall"};
      break;
    case TaskKind::kFile:
      s.frame_skip = skip_for(kLocomotionControlDt);
      s.max_steps = 1000;
      s.noise = 0.01;
      s.term_names = {"forward", "-ctrl_cost"};
      break;
  }
  if (options.frame_skip > 0) s.frame_skip = options.frame_skip;
  if (options.max_episode_steps > 0) s.max_steps = options.max_episode_steps;
  if (options.reset_noise >= 0) s.noise = options.reset_noise;
  s.terms.assign(s.term_names.size(), 0.0);
  s.obs_dim = s.ObsDim();
  s.model_label = options.model_path.empty()
                      ? (options.task == TaskKind::kHumanoid ? std::string(kHumanoidModelPath)
                                                             : "built-in " + ToString(options.task) + ".xml")
                      : options.model_path;
  mj_forward(s.m, s.d);
}

Env::~Env() = default;

const EnvOptions& Env::options() const { return impl_->options; }
int Env::obs_dim() const { return impl_->obs_dim; }
int Env::act_dim() const { return impl_->m->nu; }
int Env::frame_skip() const { return impl_->frame_skip; }
double Env::control_dt() const { return impl_->dt(); }
int64_t Env::max_episode_steps() const { return impl_->max_steps; }
int64_t Env::episode_step() const { return impl_->step; }
const std::vector<std::string>& Env::term_names() const { return impl_->term_names; }
const std::vector<double>& Env::last_terms() const { return impl_->terms; }
double Env::root_height() const { return impl_->free_root ? impl_->d->qpos[2] : 0.0; }

std::string Env::Describe() const {
  const Impl& s = *impl_;
  std::ostringstream o;
  o << ToString(s.options.task) << " on " << s.model_label << ": obs " << s.obs_dim << ", act " << s.m->nu << ", nq "
    << s.m->nq << ", nv " << s.m->nv << ", frame skip " << s.frame_skip << " x " << s.m->opt.timestep
    << " s = " << s.dt() << " s, episodes of " << s.max_steps << " steps, reset noise " << s.noise;
  return o.str();
}

void Env::Seed(uint64_t seed) { impl_->rng.seed(seed); }

void Env::Reset(float* obs) {
  Impl& s = *impl_;
  mj_resetData(s.m, s.d);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  if (s.options.task == TaskKind::kPendulum) {
    s.d->qpos[0] = M_PI * s.noise * u(s.rng);
    s.d->qvel[0] = s.noise * u(s.rng);
  } else if (s.options.task == TaskKind::kHalfCheetah) {
    // Gymnasium: uniform position noise, normal velocity noise.
    std::normal_distribution<double> normal;
    for (int i = 0; i < s.m->nq; ++i) s.d->qpos[i] = s.m->qpos0[i] + s.noise * u(s.rng);
    for (int i = 0; i < s.m->nv; ++i) s.d->qvel[i] = s.noise * normal(s.rng);
  } else {
    for (int i = 0; i < s.m->nq; ++i) s.d->qpos[i] = s.m->qpos0[i] + s.noise * u(s.rng);
    for (int i = 0; i < s.m->nv; ++i) s.d->qvel[i] = s.noise * u(s.rng);
  }
  s.BeginEpisode(obs);
}

Env::PhysicalState Env::InitialState() const {
  const Impl& s = *impl_;
  PhysicalState state;
  state.qpos.assign(s.m->qpos0, s.m->qpos0 + s.m->nq);
  state.qvel.assign(static_cast<size_t>(s.m->nv), 0.0);
  return state;
}

void Env::SetState(const PhysicalState& state, float* obs) {
  Impl& s = *impl_;
  Require(state.qpos.size() == static_cast<size_t>(s.m->nq) && state.qvel.size() == static_cast<size_t>(s.m->nv),
          "environment state has " + std::to_string(state.qpos.size()) + " qpos and " +
              std::to_string(state.qvel.size()) + " qvel values, the model " + std::to_string(s.m->nq) + " and " +
              std::to_string(s.m->nv));
  mj_resetData(s.m, s.d);
  std::copy(state.qpos.begin(), state.qpos.end(), s.d->qpos);
  std::copy(state.qvel.begin(), state.qvel.end(), s.d->qvel);
  s.BeginEpisode(obs);
}

StepResult Env::Step(const float* action, float* obs) {
  Impl& s = *impl_;
  StepResult r;
  switch (s.options.task) {
    case TaskKind::kHumanoid:
    case TaskKind::kHumanoidV5: {
      const double x_before = s.MassCenterX();
      s.Simulate(action);
      const double x_velocity = (s.MassCenterX() - x_before) / s.dt();
      const double z = s.d->qpos[2];
      const bool healthy = z > kHealthyZMin && z < kHealthyZMax;
      double contact = 0;
      for (int i = 0; i < 6 * s.m->nbody; ++i) contact += s.d->cfrc_ext[i] * s.d->cfrc_ext[i];
      s.terms[0] = kForwardWeight * x_velocity;
      s.terms[1] = healthy ? kHealthyReward : 0.0;
      s.terms[2] = -kCtrlCostWeight * s.CtrlSquared();
      s.terms[3] = -std::min(kContactCostWeight * contact, kContactCostMax);
      r.terminated = !healthy;
      break;
    }
    case TaskKind::kHopper:
    case TaskKind::kHalfCheetah: {
      const bool hopper = s.options.task == TaskKind::kHopper;
      const double x_before = s.d->qpos[0];
      s.Simulate(action);
      double action_squared = 0;  // Gymnasium's control cost is on the action
      for (int i = 0; i < s.m->nu; ++i) {
        const double a = std::clamp(static_cast<double>(action[i]), -1.0, 1.0);
        action_squared += a * a;
      }
      s.terms[0] = (s.d->qpos[0] - x_before) / s.dt();
      if (hopper) {
        const bool healthy = s.HopperHealthy();
        s.terms[1] = healthy ? kHopperHealthyReward : 0.0;
        s.terms[2] = -kHopperCtrlCostWeight * action_squared;
        r.terminated = !healthy;
      } else {
        s.terms[1] = -kCheetahCtrlCostWeight * action_squared;
      }
      break;
    }
    case TaskKind::kPendulum: {
      // Gym's costs, on the state the action was taken in.
      const double theta = WrapAngle(s.d->qpos[0]), omega = s.d->qvel[0];
      s.Simulate(action);
      // Gym bounds the speed at 8 rad/s. Without the bound a spinning
      // pendulum leaves the region the critic has seen and its
      // extrapolation can reward spinning faster (the average-reward agent,
      // with no discount to damp it, then runs away).
      s.d->qvel[0] = std::clamp(s.d->qvel[0], -kPendulumMaxSpeed, kPendulumMaxSpeed);
      const double torque = s.d->ctrl[0] * s.m->actuator_gear[0];
      s.terms[0] = -theta * theta;
      s.terms[1] = -0.1 * omega * omega;
      s.terms[2] = -0.001 * torque * torque;
      break;
    }
    case TaskKind::kCartPole: {
      s.Simulate(action);
      const bool healthy =
          std::abs(s.d->qpos[0]) <= kCartPoleMaxX && std::abs(WrapAngle(s.d->qpos[1])) <= kCartPoleMaxAngle;
      s.terms[0] = healthy ? 1.0 : 0.0;
      s.terms[1] = healthy ? 0.0 : kCartPoleFallReward;
      r.terminated = !healthy;
      break;
    }
    case TaskKind::kFile: {
      const double x_before = s.MassCenterX();
      s.Simulate(action);
      s.terms[0] = kForwardWeight * (s.MassCenterX() - x_before) / s.dt();
      s.terms[1] = -kCtrlCostWeight * s.CtrlSquared();
      break;
    }
  }
  for (double t : s.terms) r.reward += t;
  ++s.step;
  r.truncated = !r.terminated && s.step >= s.max_steps;
  s.Observe(obs);
  return r;
}

std::string Env::SaveState() const {
  const Impl& s = *impl_;
  std::string out;
  AppendDoubles(&out, s.d->qpos, s.m->nq);
  AppendDoubles(&out, s.d->qvel, s.m->nv);
  AppendDoubles(&out, s.d->act, s.m->na);
  AppendDoubles(&out, s.d->ctrl, s.m->nu);
  AppendDoubles(&out, s.d->qacc_warmstart, s.m->nv);
  AppendDoubles(&out, &s.d->time, 1);
  Append(&out, &s.step, sizeof(s.step));
  std::ostringstream rng;
  rng << s.rng;
  out += rng.str();
  return out;
}

void Env::LoadState(const std::string& bytes) {
  Impl& s = *impl_;
  Reader in(bytes);
  in.ReadDoubles(s.d->qpos, s.m->nq, "qpos");
  in.ReadDoubles(s.d->qvel, s.m->nv, "qvel");
  in.ReadDoubles(s.d->act, s.m->na, "act");
  in.ReadDoubles(s.d->ctrl, s.m->nu, "ctrl");
  in.ReadDoubles(s.d->qacc_warmstart, s.m->nv, "qacc_warmstart");
  in.ReadDoubles(&s.d->time, 1, "time");
  in.Read(&s.step, sizeof(s.step));
  std::istringstream rng(in.Rest());
  rng >> s.rng;
  Require(!rng.fail(), "environment state has a corrupt RNG state");
  // Derived quantities (positions of bodies, the centre of mass the next
  // reward starts from) are recomputed; the warm start is not touched.
  mj_forward(s.m, s.d);
  mj_rnePostConstraint(s.m, s.d);
}

}  // namespace taskgeo::asac
