// The grid world with 3 and 4 features (docs/model.md): its features, its
// identities with the paper's 2-feature grid world, and its symmetry.
#include <gtest/gtest.h>

#include "taskgeo/core/error.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/maxent.h"

namespace {

using namespace taskgeo;

TEST(GridWorldFeatures, ColumnsAreCornersAndHazard) {
  const int N = 5, A = 5;
  const mdp::Mdp two = mdp::GridWorld({N, 0.0});
  const mdp::Mdp four = mdp::GridWorld({N, 0.0, 4});
  EXPECT_EQ(two.name(), "gridworld-5");
  EXPECT_EQ(four.name(), "gridworld-5-L4");
  ASSERT_EQ(four.num_features(), 4);
  // The first two columns are the paper's features, bit for bit.
  EXPECT_EQ((four.features().leftCols(2) - two.features()).cwiseAbs().maxCoeff(), 0.0);
  // phi_3: the bottom-right corner; phi_4: -1 at the centre cell; nothing else.
  EXPECT_EQ(four.features().col(2).sum(), double(A));
  EXPECT_EQ(four.features().col(3).sum(), -double(A));
  for (int a = 0; a < A; ++a) {
    EXPECT_EQ(four.features()(mdp::GridState(N, N - 1, N - 1) * A + a, 2), 1.0);
    EXPECT_EQ(four.features()(mdp::GridState(N, 2, 2) * A + a, 3), -1.0);
  }
  EXPECT_EQ(mdp::GridWorld({N, 0.0, 3}).num_features(), 3);
  EXPECT_THROW(mdp::GridWorld({N, 0.0, 5}), Error);
  EXPECT_THROW(mdp::GridWorld({N, 0.0, 1}), Error);
  EXPECT_THROW(mdp::GridWorld({2, 0.0, 4}), Error);  // the hazard would be a corner
}

// With lambda_3 = lambda_4 = 0 the reward, so the MaxEnt solution, is the
// paper's grid world's.
TEST(GridWorldFeatures, ZeroExtraWeightsAreThePapersGridWorld) {
  const mdp::Mdp two = mdp::GridWorld({5, 0.1});
  const mdp::Mdp four = mdp::GridWorld({5, 0.1, 4});
  mdp::MaxEntOptions o;
  o.alpha = 0.3;
  const mdp::MaxEntSolution a = mdp::SolveMaxEnt(two, Eigen::Vector2d(0.4, 0.7), o);
  const mdp::MaxEntSolution b = mdp::SolveMaxEnt(four, Eigen::Vector4d(0.4, 0.7, 0.0, 0.0), o);
  EXPECT_NEAR(a.gain, b.gain, 1e-13);
  EXPECT_LT((a.policy - b.policy).cwiseAbs().maxCoeff(), 1e-12);
}

// Transposing the grid (row <-> column) swaps corners 1 and 2 and fixes
// corner 3 and the centre, so theta(a, b, c, d) = theta(b, a, c, d).
TEST(GridWorldFeatures, TransposeSymmetry) {
  const mdp::Mdp m = mdp::GridWorld({5, 0.0, 4});
  mdp::MaxEntOptions o;
  o.alpha = 0.25;
  const double t1 = mdp::SolveMaxEnt(m, Eigen::Vector4d(0.2, 0.9, 0.5, 0.3), o).gain;
  const double t2 = mdp::SolveMaxEnt(m, Eigen::Vector4d(0.9, 0.2, 0.5, 0.3), o).gain;
  EXPECT_NEAR(t1, t2, 1e-13);
  // A hazard lowers the gain: a positive weight on phi_4 = -1 can only cost.
  const double safe = mdp::SolveMaxEnt(m, Eigen::Vector4d(0.2, 0.9, 0.5, 0.0), o).gain;
  EXPECT_LT(t1, safe);
}

}  // namespace
