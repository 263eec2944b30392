// The environment layer against the task definitions: Humanoid-v5's
// observation layout and reward terms (definitions §5), termination, truncation, the
// small tasks' rewards at known states, and exact save/restore.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

#include "taskgeo/asac/env.h"
#include "taskgeo/core/error.h"

namespace {

using namespace taskgeo;
using namespace taskgeo::asac;

int CountBodies(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  const std::string xml = s.str();
  const std::regex body("<body[ >]");
  return static_cast<int>(std::distance(std::sregex_iterator(xml.begin(), xml.end(), body), std::sregex_iterator()));
}

TEST(HumanoidEnv, ObservationIsGymnasiumV5Layout) {
  Env env(EnvOptions{});
  // MuJoCo's humanoid: a free root (7 qpos, 6 dof) and 21 hinges = 21 motors.
  const int nq = 28, nv = 27, bodies = CountBodies(kHumanoidModelPath);
  ASSERT_EQ(bodies, 16);
  EXPECT_EQ(env.act_dim(), 21);
  // qpos[2:] + qvel + cinert[1:] + cvel[1:] + qfrc_actuator[6:] + cfrc_ext[1:].
  EXPECT_EQ(env.obs_dim(), (nq - 2) + nv + 10 * bodies + 6 * bodies + (nv - 6) + 6 * bodies);
  EXPECT_EQ(env.frame_skip(), 3);
  EXPECT_DOUBLE_EQ(env.control_dt(), 0.015);
  EXPECT_EQ(env.max_episode_steps(), 1000);
  std::vector<float> obs(static_cast<size_t>(env.obs_dim()));
  env.Seed(1);
  env.Reset(obs.data());
  // The first entry is the torso height (x, y are excluded).
  EXPECT_FLOAT_EQ(obs[0], static_cast<float>(env.root_height()));
  EXPECT_NEAR(env.root_height(), 1.5, 0.01 + 1e-12);
}

TEST(HumanoidEnv, RewardTermsMatchTheTask) {
  Env env(EnvOptions{});
  std::vector<float> obs(static_cast<size_t>(env.obs_dim())), action(21, 0.0f);
  env.Seed(2);
  env.Reset(obs.data());
  double ctrl_sq = 0;
  for (int i = 0; i < 21; ++i) {
    action[static_cast<size_t>(i)] = 0.05f * static_cast<float>(i % 7) - 0.15f;
    ctrl_sq += double(action[static_cast<size_t>(i)]) * double(action[static_cast<size_t>(i)]);
  }
  const StepResult r = env.Step(action.data(), obs.data());
  const std::vector<double>& t = env.last_terms();
  ASSERT_EQ(env.term_names(), (std::vector<std::string>{"forward", "healthy", "-ctrl_cost", "-contact_cost"}));
  EXPECT_DOUBLE_EQ(t[1], 5.0);              // healthy at the start (torso at ~1.5 m)
  EXPECT_NEAR(t[2], -0.1 * ctrl_sq, 1e-7);  // ctrlrange [-1, 1]: ctrl = action
  EXPECT_LE(t[3], 0.0);
  EXPECT_GE(t[3], -10.0);  // clipped at 10
  EXPECT_NEAR(r.reward, t[0] + t[1] + t[2] + t[3], 1e-12);
  EXPECT_FALSE(r.terminated);
  // Dropped from 1.5 m with no support yet, the centre of mass barely moves forward.
  EXPECT_LT(std::abs(t[0]), 1.25 * 1.0);
}

TEST(HumanoidEnv, FallTerminatesBelowHealthyRange) {
  Env env(EnvOptions{});
  std::vector<float> obs(static_cast<size_t>(env.obs_dim())), action(21, 0.0f);
  env.Seed(3);
  env.Reset(obs.data());
  StepResult r;
  int steps = 0;
  double height_before = 0;
  do {
    height_before = env.root_height();
    r = env.Step(action.data(), obs.data());
    ++steps;
  } while (!r.terminated && !r.truncated);
  // A passive humanoid collapses long before 1000 steps.
  ASSERT_TRUE(r.terminated);
  EXPECT_LT(steps, 1000);
  EXPECT_GT(height_before, 1.0);
  EXPECT_LE(env.root_height(), 1.0);
  EXPECT_DOUBLE_EQ(env.last_terms()[1], 0.0);  // no healthy reward on the falling step
}

TEST(HumanoidEnv, TruncatesAtEpisodeLimit) {
  EnvOptions o;
  o.max_episode_steps = 4;
  Env env(o);
  std::vector<float> obs(static_cast<size_t>(env.obs_dim())), action(21, 0.0f);
  env.Reset(obs.data());
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(env.Step(action.data(), obs.data()).truncated);
  const StepResult r = env.Step(action.data(), obs.data());
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
}

// Hopper-v5: obs = qpos[1:] (5) + clip(qvel, -10, 10) (6); reward =
// dx/dt + 1 (healthy) - 1e-3 |a|^2; a fall (z <= 0.7 or |pitch| >= 0.2) ends
// the episode with no healthy reward.
TEST(HopperEnv, ObservationRewardAndFall) {
  EnvOptions o;
  o.task = TaskKind::kHopper;
  Env env(o);
  ASSERT_EQ(env.obs_dim(), 11);
  ASSERT_EQ(env.act_dim(), 3);
  EXPECT_EQ(env.frame_skip(), 4);
  EXPECT_DOUBLE_EQ(env.control_dt(), 0.008);
  EXPECT_EQ(env.term_names(), (std::vector<std::string>{"forward", "healthy", "-ctrl_cost"}));
  std::vector<float> obs(11);
  env.Seed(4);
  env.Reset(obs.data());
  // The first entry is the torso height qpos[1] (1.25 m, reset noise 0.005).
  EXPECT_NEAR(obs[0], 1.25, 0.005 + 1e-6);
  EXPECT_NEAR(obs[1], 0.0, 0.005 + 1e-6);
  std::vector<float> action{0.3f, -0.5f, 2.0f};  // the last is clipped to 1
  const StepResult r = env.Step(action.data(), obs.data());
  const std::vector<double>& t = env.last_terms();
  EXPECT_DOUBLE_EQ(t[1], 1.0);
  EXPECT_NEAR(t[2], -1e-3 * (0.09 + 0.25 + 1.0), 1e-9);
  EXPECT_NEAR(r.reward, t[0] + t[1] + t[2], 1e-12);
  EXPECT_FALSE(r.terminated);
  // Velocities in the observation are clipped at 10.
  for (int i = 5; i < 11; ++i) EXPECT_LE(std::abs(obs[size_t(i)]), 10.0f);
  // Passive, it topples: the pitch leaves (-0.2, 0.2) or the torso drops.
  std::vector<float> zero(3, 0.0f);
  StepResult last;
  int steps = 1;
  double z = 0, pitch = 0;
  do {
    last = env.Step(zero.data(), obs.data());
    z = obs[0];
    pitch = obs[1];
    ++steps;
  } while (!last.terminated && steps < 1000);
  ASSERT_TRUE(last.terminated);
  EXPECT_TRUE(z <= 0.7 || std::abs(pitch) >= 0.2) << "z " << z << ", pitch " << pitch;
  EXPECT_DOUBLE_EQ(env.last_terms()[1], 0.0);
}

// HalfCheetah-v5: obs = qpos[1:] (8) + qvel (9); reward = dx/dt - 0.1 |a|^2;
// never terminates, truncated at 1000 steps.
TEST(HalfCheetahEnv, ObservationRewardAndNoTermination) {
  EnvOptions o;
  o.task = TaskKind::kHalfCheetah;
  o.max_episode_steps = 300;
  Env env(o);
  ASSERT_EQ(env.obs_dim(), 17);
  ASSERT_EQ(env.act_dim(), 6);
  EXPECT_EQ(env.frame_skip(), 5);
  EXPECT_DOUBLE_EQ(env.control_dt(), 0.05);
  EXPECT_EQ(env.term_names(), (std::vector<std::string>{"forward", "-ctrl_cost"}));
  std::vector<float> obs(17), action(6);
  env.Seed(5);
  env.Reset(obs.data());
  for (int i = 0; i < 8; ++i) EXPECT_LE(std::abs(obs[size_t(i)]), 0.1f + 1e-6f);  // qpos0 = 0 plus U(-0.1, 0.1)
  // obs[8] is qvel[0], the root's forward speed: the trapezoid rule over the
  // speeds at the control steps must give the distance the forward terms sum to.
  double x_sum = 0, trapezoid = 0, path = 0;
  for (int step = 1; step <= 300; ++step) {
    const double v_before = obs[8];
    double squared = 0;  // a periodic gait, over-driven to test the clipping
    for (int i = 0; i < 6; ++i) {
      action[size_t(i)] = 1.2f * std::sin(0.6f * float(step) + float(i));
      const double a = std::clamp(double(action[size_t(i)]), -1.0, 1.0);
      squared += a * a;
    }
    const StepResult r = env.Step(action.data(), obs.data());
    const std::vector<double>& t = env.last_terms();
    EXPECT_NEAR(t[1], -0.1 * squared, 1e-9);
    EXPECT_NEAR(r.reward, t[0] + t[1], 1e-12);
    x_sum += t[0] * env.control_dt();
    trapezoid += 0.5 * (v_before + obs[8]) * env.control_dt();
    path += std::abs(t[0]) * env.control_dt();
    EXPECT_FALSE(r.terminated);
    EXPECT_EQ(r.truncated, step == 300);
  }
  EXPECT_GT(path, 0.5);  // the legs' torques move the body
  EXPECT_NEAR(x_sum, trapezoid, 0.05 * path) << "path " << path;
}

TEST(PendulumEnv, GymCostsAtKnownStates) {
  EnvOptions o;
  o.task = TaskKind::kPendulum;
  o.reset_noise = 0;
  Env env(o);
  ASSERT_EQ(env.obs_dim(), 3);
  ASSERT_EQ(env.act_dim(), 1);
  EXPECT_DOUBLE_EQ(env.control_dt(), 0.05);
  std::vector<float> obs(3);
  env.Reset(obs.data());
  EXPECT_EQ(obs, (std::vector<float>{1.0f, 0.0f, 0.0f}));  // upright, at rest
  float zero = 0.0f, full = 1.0f;
  // Upright and still, no torque: no cost.
  EXPECT_DOUBLE_EQ(env.Step(&zero, obs.data()).reward, 0.0);
  env.Reset(obs.data());
  // Full torque is 2 (gear): 0.001 * 4.
  EXPECT_NEAR(env.Step(&full, obs.data()).reward, -0.004, 1e-12);
  // Torque 2 cannot hold the rod against gravity's 5 once it leans: it
  // swings below the horizontal.
  float lowest = 1.0f;
  for (int i = 0; i < 60; ++i) {
    env.Step(&full, obs.data());
    lowest = std::min(lowest, obs[0]);
  }
  EXPECT_LT(lowest, 0.0f);
}

TEST(CartPoleEnv, AliveRewardAndFallPenalty) {
  EnvOptions o;
  o.task = TaskKind::kCartPole;
  o.reset_noise = 0;
  Env env(o);
  ASSERT_EQ(env.obs_dim(), 4);
  std::vector<float> obs(4);
  env.Reset(obs.data());
  float zero = 0.0f, push = 1.0f;
  StepResult r = env.Step(&zero, obs.data());
  EXPECT_DOUBLE_EQ(r.reward, 1.0);
  EXPECT_FALSE(r.terminated);
  int steps = 1;
  do {
    r = env.Step(&push, obs.data());
    ++steps;
  } while (!r.terminated && steps < 500);
  ASSERT_TRUE(r.terminated);  // pushing one way topples the pole
  EXPECT_DOUBLE_EQ(r.reward, -100.0);
}

TEST(Env, SaveAndLoadStateContinueExactly) {
  for (TaskKind task :
       {TaskKind::kHumanoid, TaskKind::kHumanoidV5, TaskKind::kCartPole, TaskKind::kHopper, TaskKind::kHalfCheetah}) {
    EnvOptions o;
    o.task = task;
    Env env(o);
    std::vector<float> obs(static_cast<size_t>(env.obs_dim())), action(static_cast<size_t>(env.act_dim()));
    env.Seed(7);
    env.Reset(obs.data());
    for (int i = 0; i < 20; ++i) {
      for (size_t k = 0; k < action.size(); ++k) action[k] = std::sin(0.3f * float(i + int(k)));
      env.Step(action.data(), obs.data());
    }
    const std::string state = env.SaveState();
    std::vector<std::vector<float>> first, second;
    for (int pass = 0; pass < 2; ++pass) {
      if (pass == 1) env.LoadState(state);
      auto& out = pass == 0 ? first : second;
      for (int i = 0; i < 20; ++i) {
        for (size_t k = 0; k < action.size(); ++k) action[k] = std::cos(0.2f * float(i + int(k)));
        const StepResult r = env.Step(action.data(), obs.data());
        out.push_back(obs);
        if (r.terminated || r.truncated) env.Reset(obs.data());
      }
    }
    EXPECT_EQ(first, second) << ToString(task);
  }
}

TEST(Env, BadInputNamesTheValue) {
  EnvOptions o;
  o.task = TaskKind::kFile;
  EXPECT_THROW(Env{o}, Error);
  o.model_path = "/nonexistent/robot.xml";
  try {
    Env env(o);
    FAIL() << "loaded a missing file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.xml"), std::string::npos);
  }
  EXPECT_THROW(FromString<TaskKind>("walker"), Error);
  EXPECT_EQ(FromString<TaskKind>("half-cheetah"), TaskKind::kHalfCheetah);
  EXPECT_EQ(FromString<TaskKind>("hopper"), TaskKind::kHopper);
}

TEST(Env, AnyMjcfFileAsGenericTask) {
  EnvOptions o;
  o.task = TaskKind::kFile;
  o.model_path = kHumanoidModelPath;
  Env env(o);
  EXPECT_EQ(env.obs_dim(), 26 + 27);  // qpos without root x, y, and qvel
  std::vector<float> obs(static_cast<size_t>(env.obs_dim())), action(21, 0.5f);
  env.Reset(obs.data());
  env.Step(action.data(), obs.data());
  EXPECT_NEAR(env.last_terms()[1], -0.1 * 21 * 0.25, 1e-7);
}

}  // namespace
