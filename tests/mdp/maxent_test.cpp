// MaxEnt average-reward solver against closed forms and brute force.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "taskgeo/core/error.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/io.h"
#include "taskgeo/mdp/maxent.h"

namespace {

using namespace taskgeo;
using mdp::MaxEntMethod;

const MaxEntMethod kAll[] = {MaxEntMethod::kPolicyIteration, MaxEntMethod::kRelativeValueIteration,
                             MaxEntMethod::kPerron};

TEST(MaxEnt, BanditClosedForm) {
  Eigen::MatrixXd arms(3, 1);
  arms << 0.3, -0.2, 1.1;
  const mdp::Mdp bandit = mdp::Bandit(arms);
  for (MaxEntMethod method : kAll) {
    mdp::MaxEntOptions o;
    o.alpha = 0.5;
    o.method = method;
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(bandit, Eigen::VectorXd::Ones(1), o);
    const double z = std::exp(0.3 / 0.5) + std::exp(-0.2 / 0.5) + std::exp(1.1 / 0.5);
    EXPECT_NEAR(sol.gain, 0.5 * std::log(z), 1e-13) << mdp::ToString(method);
    EXPECT_NEAR(sol.policy(0, 2), std::exp(1.1 / 0.5) / z, 1e-13);
  }
}

TEST(MaxEnt, TwoStateChainClosedForm) {
  // M = [[1, e^{-c/a}], [e^{-c/a} e^{1/a}, e^{1/a}]] (reward lambda * [s == 1], lambda = 1):
  // e^{theta/alpha} is its Perron root.
  const double c = 0.7, alpha = 0.3;
  const mdp::Mdp chain = mdp::TwoStateChain(c);
  const double w = std::exp(-c / alpha), e1 = std::exp(1.0 / alpha);
  const double tr = 1 + e1, det = e1 - w * w * e1;
  const double root = 0.5 * (tr + std::sqrt(tr * tr - 4 * det));
  for (MaxEntMethod method : kAll) {
    mdp::MaxEntOptions o;
    o.alpha = alpha;
    o.method = method;
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(chain, Eigen::VectorXd::Ones(1), o);
    EXPECT_NEAR(sol.gain, alpha * std::log(root), 1e-12) << mdp::ToString(method);
    EXPECT_LE(sol.residual, 1e-12);
  }
}

TEST(MaxEnt, OptimalGainBoundsEveryPolicyOnRandomMdps) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.01, 1.0);
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    mdp::RandomMdpOptions ro;
    ro.num_states = 4;
    ro.num_actions = 2;
    ro.seed = seed;
    const mdp::Mdp m = mdp::RandomErgodicMdp(ro);
    const Eigen::VectorXd lambda = Eigen::VectorXd::Constant(2, 0.5);
    const Eigen::VectorXd r = m.Reward(lambda);
    mdp::MaxEntOptions o;
    o.alpha = 0.4;
    const mdp::MaxEntSolution pi_sol = mdp::SolveMaxEnt(m, lambda, o);
    o.method = MaxEntMethod::kRelativeValueIteration;
    const mdp::MaxEntSolution rvi = mdp::SolveMaxEnt(m, lambda, o);
    EXPECT_NEAR(pi_sol.gain, rvi.gain, 1e-12);
    // Exact evaluation of the returned policy reproduces the gain.
    EXPECT_NEAR(mdp::EvaluatePolicy(m, r, pi_sol.policy, 0.4).gain, pi_sol.gain, 1e-13);
    // Brute force: no random stochastic policy does better.
    for (int trial = 0; trial < 200; ++trial) {
      Eigen::MatrixXd pi(4, 2);
      for (int s = 0; s < 4; ++s) {
        pi(s, 0) = u(rng);
        pi(s, 1) = u(rng);
        pi.row(s) /= pi.row(s).sum();
      }
      EXPECT_LE(mdp::EvaluatePolicy(m, r, pi, 0.4).gain, pi_sol.gain + 1e-13);
    }
  }
}

TEST(MaxEnt, EnvelopeIdentityGradientIsFeatureMean) {
  mdp::RandomMdpOptions ro;
  ro.num_states = 6;
  ro.seed = 3;
  const mdp::Mdp m = mdp::RandomErgodicMdp(ro);
  const Eigen::Vector2d lambda(0.3, -0.6);
  const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, lambda, {});
  const double h = 1e-5;
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector2d up = lambda, down = lambda;
    up[k] += h;
    down[k] -= h;
    const double fd = (mdp::SolveMaxEnt(m, up, {}).gain - mdp::SolveMaxEnt(m, down, {}).gain) / (2 * h);
    EXPECT_NEAR(fd, sol.feature_mean[k], 1e-8);
  }
}

TEST(MaxEnt, GridWorldMethodsAgreeAtLowTemperature) {
  const mdp::Mdp m = mdp::GridWorld();
  mdp::MaxEntOptions o;
  o.alpha = 0.05;
  const mdp::MaxEntSolution pi_sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(0.2, 0.7), o);
  o.method = MaxEntMethod::kPerron;
  EXPECT_NEAR(mdp::SolveMaxEnt(m, Eigen::Vector2d(0.2, 0.7), o).gain, pi_sol.gain, 1e-12);
  EXPECT_LT(pi_sol.iterations, 30);
}

TEST(MaxEnt, LowTemperaturesConvergeFromAColdStart) {
  // alpha down to 0.005: probabilities of 1e-87 and Newton steps that
  // would underflow from the uniform start (the safeguarded step copes).
  const mdp::Mdp m = mdp::GridWorld();
  for (double alpha : {0.02, 0.015, 0.01, 0.005}) {
    mdp::MaxEntOptions o;
    o.alpha = alpha;
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(1.0, 0.5), o);
    EXPECT_LE(sol.residual, 1e-12);
    o.method = MaxEntMethod::kRelativeValueIteration;
    EXPECT_NEAR(mdp::SolveMaxEnt(m, Eigen::Vector2d(1.0, 0.5), o).gain, sol.gain, 1e-12) << alpha;
  }
}

TEST(MaxEnt, MetastableDiagonalConvergesInExtendedPrecision) {
  const mdp::Mdp m = mdp::GridWorld();
  const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(0.9, 0.9), {});
  EXPECT_LE(sol.residual, 1e-12);
  EXPECT_GT(sol.extended_iterations, 0);
  // The two corners are mirror images: the wells must carry equal mass.
  EXPECT_NEAR(sol.stationary[6], sol.stationary[42], 1e-6);
}

TEST(MaxEnt, AWarmStartFromTheOtherWellGivesTheSameDiagonalSolutionQuickly) {
  // A metric field warm-starts each point from its neighbour; next to the
  // diagonal that neighbour sits in one well. The float128 polish then
  // starts from the uniform policy (it took 8-61 iterations from the
  // neighbour's well, 7-9 from uniform) and must land on the same solution.
  const mdp::Mdp m = mdp::GridWorld();
  for (double c : {0.3, 0.6, 0.9}) {
    SCOPED_TRACE(c);
    const mdp::MaxEntSolution cold = mdp::SolveMaxEnt(m, Eigen::Vector2d(c, c), {});
    mdp::MaxEntOptions o;
    o.initial_bias = mdp::SolveMaxEnt(m, Eigen::Vector2d(c + 0.02, c), {}).bias;
    const mdp::MaxEntSolution warm = mdp::SolveMaxEnt(m, Eigen::Vector2d(c, c), o);
    EXPECT_GT(warm.extended_iterations, 0);
    EXPECT_LE(warm.extended_iterations, 12);
    EXPECT_NEAR(warm.gain, cold.gain, 1e-13);
    EXPECT_NEAR(warm.stationary[6], warm.stationary[42], 1e-6);
    EXPECT_NEAR((warm.stationary - cold.stationary).lpNorm<Eigen::Infinity>(), 0.0, 1e-6);
  }
}

TEST(MaxEnt, RejectsBadInput) {
  const mdp::Mdp m = mdp::GridWorld();
  mdp::MaxEntOptions o;
  o.alpha = 0;
  EXPECT_THROW(mdp::SolveMaxEnt(m, Eigen::Vector2d(0, 0), o), Error);
  EXPECT_THROW(mdp::SolveMaxEnt(m, Eigen::Vector3d(0, 0, 0), {}), Error);
  EXPECT_THROW(mdp::SolveMaxEnt(m, Eigen::Vector2d(NAN, 0), {}), Error);
  mdp::MaxEntOptions tight;
  tight.method = MaxEntMethod::kRelativeValueIteration;
  tight.max_iterations = 5;
  try {
    mdp::SolveMaxEnt(m, Eigen::Vector2d(0.3, 0.3), tight);
    FAIL() << "an unconverged solve must throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("did not converge"), std::string::npos);
  }
}

TEST(MaxEnt, NonUnichainMdpIsAnError) {
  // Two absorbing states: two closed classes.
  std::vector<std::vector<mdp::Transition>> kernel = {{{0, 1.0}}, {{1, 1.0}}};
  const mdp::Mdp m(2, 1, kernel, Eigen::MatrixXd::Ones(2, 1));
  try {
    mdp::SolveMaxEnt(m, Eigen::VectorXd::Ones(1), {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not unichain"), std::string::npos);
  }
}

TEST(Mdp, ValidationNamesTheProblem) {
  auto build = [](double p) {
    std::vector<std::vector<mdp::Transition>> kernel = {{{0, p}, {1, 0.5}}, {{0, 1.0}}};
    return mdp::Mdp(2, 1, kernel, Eigen::MatrixXd::Ones(2, 1), {}, "bad");
  };
  try {
    build(0.6);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sums to"), std::string::npos) << e.what();
  }
  EXPECT_THROW(build(-0.5), Error);
  EXPECT_THROW(build(NAN), Error);
}

TEST(Mdp, JsonRoundTrip) {
  mdp::RandomMdpOptions ro;
  ro.num_states = 5;
  const mdp::Mdp m = mdp::RandomErgodicMdp(ro);
  const mdp::Mdp back = mdp::MdpFromJson(mdp::MdpToJson(m));
  EXPECT_EQ(back.num_states(), 5);
  EXPECT_EQ((back.features() - m.features()).cwiseAbs().maxCoeff(), 0.0);
  const Eigen::Vector2d lambda(0.1, 0.2);
  EXPECT_EQ(mdp::SolveMaxEnt(back, lambda, {}).gain, mdp::SolveMaxEnt(m, lambda, {}).gain);
  EXPECT_THROW(mdp::MdpFromJson("{\"num_states\": 1}"), Error);
  EXPECT_THROW(mdp::MdpFromJson("not json"), Error);
}

TEST(Builders, GridWorldShape) {
  const mdp::Mdp m = mdp::GridWorld({7, 0.0});
  EXPECT_EQ(m.num_states(), 49);
  EXPECT_EQ(m.num_actions(), 5);
  EXPECT_TRUE(m.IsDeterministic());
  EXPECT_TRUE(m.HasStateOnlyFeatures());
  EXPECT_EQ(m.features()(6 * 5, 0), 1.0);
  EXPECT_EQ(m.features()(42 * 5, 1), 1.0);
  // Moving right from the top-right corner hits the wall.
  EXPECT_EQ(m.begin(6 * 5 + 0)->next_state, 6);
  const mdp::Mdp slippery = mdp::GridWorld({5, 0.1});
  EXPECT_FALSE(slippery.IsDeterministic());
  EXPECT_THROW(mdp::GridWorld({1, 0.0}), Error);
}

}  // namespace
