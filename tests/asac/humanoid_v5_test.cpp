// --env humanoid-v5 against Gymnasium's Humanoid-v5 definitions: the sizes
// (observation 348, action 17, 0.003 s x 5), the observation's layout, the
// masses the geometry implies, the reward terms on scripted states, and the
// healthy range (1, 2) of the torso height.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "taskgeo/asac/env.h"
#include "taskgeo/core/error.h"

namespace {

using namespace taskgeo;
using namespace taskgeo::asac;

constexpr int kNq = 24, kNv = 23, kBodies = 13, kActuators = 17;
// Offsets of the observation's parts: qpos[2:], qvel, cinert, cvel,
// qfrc_actuator[6:], cfrc_ext (world body excluded from the last four).
constexpr int kQvelAt = kNq - 2, kCinertAt = kQvelAt + kNv, kCvelAt = kCinertAt + 10 * kBodies,
              kActuatorAt = kCvelAt + 6 * kBodies, kContactAt = kActuatorAt + (kNv - 6),
              kObsDim = kContactAt + 6 * kBodies;

EnvOptions V5() {
  EnvOptions o;
  o.task = TaskKind::kHumanoidV5;
  return o;
}

// Mass of a solid at 1000 kg/m^3 (MuJoCo's default density).
double Sphere(double r) { return 1000.0 * 4.0 / 3.0 * M_PI * r * r * r; }
double Capsule(double r, double length) { return 1000.0 * M_PI * r * r * length + Sphere(r); }

TEST(HumanoidV5Env, SizesAreGymnasiumV5) {
  Env env(V5());
  EXPECT_EQ(kObsDim, 348);
  EXPECT_EQ(env.obs_dim(), 348);  // 22 + 23 + 130 + 78 + 17 + 78
  EXPECT_EQ(env.act_dim(), kActuators);
  EXPECT_EQ(env.frame_skip(), 5);
  EXPECT_DOUBLE_EQ(env.control_dt() / env.frame_skip(), 0.003);  // the model's timestep
  EXPECT_DOUBLE_EQ(env.control_dt(), 0.015);
  EXPECT_EQ(env.max_episode_steps(), 1000);
  EXPECT_EQ(env.term_names(), (std::vector<std::string>{"forward", "healthy", "-ctrl_cost", "-contact_cost"}));
  const Env::PhysicalState initial = env.InitialState();
  ASSERT_EQ(initial.qpos.size(), size_t(kNq));
  ASSERT_EQ(initial.qvel.size(), size_t(kNv));
  EXPECT_DOUBLE_EQ(initial.qpos[2], 1.4);  // the torso's height
  EXPECT_NE(env.Describe().find("built-in humanoid-v5.xml: obs 348, act 17, nq 24, nv 23, frame skip 5 x 0.003 s"),
            std::string::npos)
      << env.Describe();
  EXPECT_EQ(FromString<TaskKind>("humanoid-v5"), TaskKind::kHumanoidV5);
  EXPECT_EQ(ToString(TaskKind::kHumanoidV5), "humanoid-v5");
}

TEST(HumanoidV5Env, ResetNoiseIsUniformOnePercent) {
  Env env(V5());
  const Env::PhysicalState initial = env.InitialState();
  std::vector<float> obs(kObsDim);
  double largest = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    env.Seed(seed);
    env.Reset(obs.data());
    for (int i = 2; i < kNq; ++i) {
      const double d = obs[size_t(i - 2)] - initial.qpos[size_t(i)];
      EXPECT_LE(std::abs(d), 0.01 + 1e-6) << "qpos " << i;
      largest = std::max(largest, std::abs(d));
    }
    for (int i = 0; i < kNv; ++i) EXPECT_LE(std::abs(obs[size_t(kQvelAt + i)]), 0.01f + 1e-6f) << "qvel " << i;
  }
  EXPECT_GT(largest, 0.009);  // the half-width is reached, not a smaller one
}

// The observation at a scripted state: qpos[2:] and qvel as set, and each
// body's cinert block ends with its mass, which the geometry fixes.
TEST(HumanoidV5Env, ObservationLayoutAndMasses) {
  Env env(V5());
  Env::PhysicalState state = env.InitialState();
  for (int i = 0; i < kNv; ++i) state.qvel[size_t(i)] = 0.01 * (i + 1);
  state.qpos[7] = 0.1;  // abdomen_z
  std::vector<float> obs(kObsDim);
  env.SetState(state, obs.data());
  for (int i = 2; i < kNq; ++i) EXPECT_FLOAT_EQ(obs[size_t(i - 2)], float(state.qpos[size_t(i)])) << i;
  for (int i = 0; i < kNv; ++i) EXPECT_FLOAT_EQ(obs[size_t(kQvelAt + i)], float(state.qvel[size_t(i)])) << i;
  // Masses are compared at the float observation's rounding (5e-7 at 9 kg).
  auto mass = [&](int body) { return double(obs[size_t(kCinertAt + 10 * body + 9)]); };  // body 0 = torso
  // torso: capsules torso1 (r 0.07, 0.14 long) and uwaist (0.06, 0.12), sphere head (0.09).
  EXPECT_NEAR(mass(0), Capsule(0.07, 0.14) + Sphere(0.09) + Capsule(0.06, 0.12), 1e-6);
  EXPECT_NEAR(mass(1), Capsule(0.06, 0.12), 1e-6);  // lower waist
  EXPECT_NEAR(mass(2), Capsule(0.09, 0.14), 1e-6);  // pelvis (butt)
  const double thigh = Capsule(0.06, std::hypot(0.01, 0.34)), shin = Capsule(0.049, 0.3), foot = Sphere(0.075);
  for (int leg : {3, 6}) {  // right thigh, shin, foot; then the left
    EXPECT_NEAR(mass(leg), thigh, 1e-6);
    EXPECT_NEAR(mass(leg + 1), shin, 1e-6);
    EXPECT_NEAR(mass(leg + 2), foot, 1e-6);
  }
  const double upper = Capsule(0.04, 0.16 * std::sqrt(3.0)),
               lower = Capsule(0.031, 0.16 * std::sqrt(3.0)) + Sphere(0.04);
  for (int arm : {9, 11}) {
    EXPECT_NEAR(mass(arm), upper, 1e-6);
    EXPECT_NEAR(mass(arm + 1), lower, 1e-6);
  }
  EXPECT_THROW(env.SetState(Env::PhysicalState{std::vector<double>(3), state.qvel}, obs.data()), Error);
}

// Lifted to z = 1.9 (feet 0.5 m above the floor), moving at 1 m/s along x:
// no contact, so the centre of mass keeps its x velocity (only gravity acts
// from outside) and forward = 1.25 * 1; healthy = 5; ctrl cost = 0.1 sum
// (0.4 a)^2 (actions in [-1, 1] scaled onto ctrlrange [-0.4, 0.4]);
// contact cost 0. The actuator forces in the observation are gear * ctrl on
// each hinge: gears 100 (abdomen, hips x and z), 300 (hips y), 200 (knees)
// and 25 (arms).
TEST(HumanoidV5Env, RewardTermsOnAScriptedFlight) {
  Env env(V5());
  Env::PhysicalState state = env.InitialState();
  state.qpos[2] = 1.9;
  state.qvel[0] = 1.0;
  std::vector<float> obs(kObsDim), action(kActuators);
  env.SetState(state, obs.data());
  double ctrl_squared = 0;
  for (int i = 0; i < kActuators; ++i) {
    action[size_t(i)] = 0.1f * float(i % 5) - 0.2f;
    ctrl_squared += std::pow(0.4 * double(action[size_t(i)]), 2);
  }
  for (int step = 0; step < 3; ++step) {
    const StepResult r = env.Step(action.data(), obs.data());
    const std::vector<double>& t = env.last_terms();
    // RK4 keeps the momentum to about 7e-7 of it over these steps.
    EXPECT_NEAR(t[0], 1.25, 2e-6) << "step " << step;
    EXPECT_DOUBLE_EQ(t[1], 5.0);
    EXPECT_NEAR(t[2], -0.1 * ctrl_squared, 1e-12);
    EXPECT_EQ(t[3], 0.0);
    EXPECT_NEAR(r.reward, t[0] + t[1] + t[2] + t[3], 1e-12);
    EXPECT_FALSE(r.terminated);
    EXPECT_FALSE(r.truncated);
    // Actuators are listed abdomen y, z, x; the hinges abdomen z, y, x: the
    // first two swap, the rest are in the same order.
    const double gear[kActuators] = {100, 100, 100, 100, 100, 300, 200, 100, 100, 300, 200, 25, 25, 25, 25, 25, 25};
    for (int dof = 0; dof < kActuators; ++dof) {
      const int actuator = dof < 2 ? 1 - dof : dof;
      EXPECT_NEAR(obs[size_t(kActuatorAt + dof)], gear[actuator] * 0.4 * action[size_t(actuator)], 1e-5)
          << dof;  // float obs
    }
    for (int i = kContactAt; i < kObsDim; ++i) EXPECT_EQ(obs[size_t(i)], 0.0f) << i;
  }
}

// Thrown at the floor at 10 m/s: the impact's contact forces exceed the
// clip, so the contact term is exactly -10 on the step of the impact and
// never below it.
TEST(HumanoidV5Env, ContactCostIsClippedAtTen) {
  Env env(V5());
  Env::PhysicalState state = env.InitialState();
  state.qpos[2] = 1.45;
  state.qvel[2] = -10.0;
  std::vector<float> obs(kObsDim), action(kActuators, 0.0f);
  env.SetState(state, obs.data());
  bool clipped = false;
  for (int step = 0; step < 10; ++step) {
    env.Step(action.data(), obs.data());
    const double contact = env.last_terms()[3];
    EXPECT_GE(contact, -10.0);
    clipped = clipped || contact == -10.0;
  }
  EXPECT_TRUE(clipped);
}

// Healthy while 1 < z < 2 after the step: terminated with no healthy reward
// above 2 m and below 1 m (lying in the air at 0.5 m), not at 1.9 m.
TEST(HumanoidV5Env, TerminatesOutsideTheHealthyRange) {
  Env env(V5());
  std::vector<float> obs(kObsDim), action(kActuators, 0.0f);
  auto step_from = [&](double z, bool lying) {
    Env::PhysicalState state = env.InitialState();
    state.qpos[2] = z;
    if (lying) {  // rotated 90 degrees about y: the body horizontal, 0.5 m up
      state.qpos[3] = std::sqrt(0.5);
      state.qpos[5] = std::sqrt(0.5);
    }
    env.SetState(state, obs.data());
    return env.Step(action.data(), obs.data());
  };
  StepResult r = step_from(2.05, false);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(env.last_terms()[1], 0.0);
  EXPECT_GT(obs[0], 2.0f);
  r = step_from(0.5, true);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(env.last_terms()[1], 0.0);
  EXPECT_LT(obs[0], 1.0f);
  r = step_from(1.9, false);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(env.last_terms()[1], 5.0);
  // A passive humanoid standing at 1.4 m collapses below 1 m well before 1000 steps.
  env.Seed(3);
  env.Reset(obs.data());
  int steps = 0;
  do {
    r = env.Step(action.data(), obs.data());
    ++steps;
  } while (!r.terminated && !r.truncated);
  EXPECT_TRUE(r.terminated);
  EXPECT_LT(steps, 200);
  EXPECT_LE(obs[0], 1.0f);
}

}  // namespace
