#pragma once
// A small MuJoCo environment layer: any MJCF file, a task (observation and
// reward builders, termination, episode limit, reset noise), frame skip and
// a seeded RNG of its own. MuJoCo stays behind the implementation so that
// callers (the trainer, tests, the CLI) compile without its headers.
//
// Tasks:
//   humanoid-v5  Humanoid-v5 of Gymnasium (definitions §5) on the project's
//             models/humanoid-v5.xml, the body Gymnasium's task uses (17
//             actuators, observation 348): the task the paper reports.
//   humanoid  the same task on MuJoCo's sample humanoid.xml (another body: 21
//             actuators, observation 426), or on any humanoid MJCF given as
//             the model file.
//   hopper    Hopper-v5 of Gymnasium on the project's models/hopper.xml:
//             forward velocity + 1 while healthy - 1e-3 |a|^2; a fall ends it.
//   half-cheetah  HalfCheetah-v5 on models/half-cheetah.xml: forward
//             velocity - 0.1 |a|^2; no termination.
//   pendulum  the project's swing-up (models/pendulum.xml), Gym's costs.
//   cartpole  the project's balance task (models/cartpole.xml).
//   file      any MJCF: a generic locomotion task (see env.cpp).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "taskgeo/core/schema.h"
#include "taskgeo/core/spellings.h"

namespace taskgeo::asac {

enum class TaskKind { kHumanoid, kHumanoidV5, kHopper, kHalfCheetah, kPendulum, kCartPole, kFile };
// Spellings: "humanoid", "humanoid-v5", "hopper", "half-cheetah", "pendulum", "cartpole", "file".
const SpellingTable<TaskKind>& Spellings(TaskKind);
using taskgeo::ToString;

struct EnvOptions {
  TaskKind task = TaskKind::kHumanoid;
  // MJCF file. Empty: the task's own model (humanoid: the libmujoco-samples
  // file below; the others: the models built into the library).
  // Required for kFile.
  std::string model_path;
  // Physics steps per control step. 0: the task's default; the humanoid's
  // is the one that makes the control step 0.015 s (Gymnasium's 5 x 0.003 s),
  // i.e. 3 on MuJoCo's humanoid.xml with its 0.005 s timestep; humanoid-v5
  // 5 (Gymnasium's, on its 0.003 s timestep); hopper 4 x
  // 0.002 s, half-cheetah 5 x 0.01 s (Gymnasium's).
  int frame_skip = 0;
  // Half-width of the uniform noise added to qpos0 and qvel = 0 at reset.
  // Negative: the task's default (humanoid and humanoid-v5 0.01, hopper 0.005, half-cheetah
  // 0.1 as Gymnasium; cartpole 0.05; file 0.01; pendulum 1, where the angle's half-width is pi times it, so
  // by default every start angle is equally likely, as in Gym).
  double reset_noise = -1;
  // Control steps before an episode is truncated. 0: the task's default
  // (humanoid, humanoid-v5, hopper, half-cheetah and file 1000, pendulum 200, cartpole 1000).
  int64_t max_episode_steps = 0;

  bool IsValid(std::string* why) const;
};

// run.json's "env" object and train's flags (core/schema.h); the task comes
// from train's --env, a task name or an MJCF file.
inline auto Schema(const EnvOptions*) {
  using E = EnvOptions;
  return std::make_tuple(
      Field("task", &E::task, "the task", nullptr),
      Field("model_path", &E::model_path, "humanoid MJCF to use instead of MuJoCo's humanoid.xml", "--model"),
      Field("frame_skip", &E::frame_skip, "physics steps per action (0: the task's default)"),
      Field("reset_noise", &E::reset_noise, "reset noise half-width (negative: the task's default)"),
      Field("max_episode_steps", &E::max_episode_steps, "episode limit (0: the task's default)"));
}

inline constexpr const char* kHumanoidModelPath = "/usr/share/mujoco/model/humanoid/humanoid.xml";

struct StepResult {
  double reward = 0;
  bool terminated = false;  // left the healthy region (a "fall")
  bool truncated = false;   // reached max_episode_steps without falling
};

class Env {
 public:
  explicit Env(const EnvOptions& options);  // throws Error on a bad option or model
  ~Env();
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  const EnvOptions& options() const;
  std::string Describe() const;  // model, task, sizes, frame skip, control step
  int obs_dim() const;
  int act_dim() const;
  int frame_skip() const;
  double control_dt() const;
  int64_t max_episode_steps() const;
  int64_t episode_step() const;

  void Seed(uint64_t seed);
  // Starts an episode from qpos0 and zero velocity plus reset noise; writes
  // obs_dim floats.
  void Reset(float* obs);
  // action: act_dim values in [-1, 1] (clipped), mapped affinely onto the
  // actuators' ctrlrange. Writes the observation after the step.
  StepResult Step(const float* action, float* obs);

  // A physical state: generalised positions (nq) and velocities (nv).
  struct PhysicalState {
    std::vector<double> qpos, qvel;
  };
  // The state Reset() perturbs: the model's qpos0 at rest.
  PhysicalState InitialState() const;
  // Starts an episode at `state` exactly (Gymnasium's set_state: no noise,
  // zero controls); writes the observation. Throws Error naming the sizes
  // when they are not the model's.
  void SetState(const PhysicalState& state, float* obs);

  // The named reward terms of the last step, in term_names() order, such that
  // their sum is the reward (humanoid, humanoid-v5: forward, healthy, -ctrl_cost,
  // -contact_cost; hopper: forward, healthy, -ctrl_cost; half-cheetah:
  // forward, -ctrl_cost).
  const std::vector<std::string>& term_names() const;
  const std::vector<double>& last_terms() const;
  // Height of the root body (qpos[2]) for free-floating models, else 0.
  double root_height() const;

  // Everything a resumed run needs to continue bit for bit: physics state
  // (including the solver's warm start), the episode counter and the RNG.
  std::string SaveState() const;
  void LoadState(const std::string& bytes);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace taskgeo::asac
