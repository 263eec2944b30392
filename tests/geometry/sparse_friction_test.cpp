// Exact friction through the sparse LU path of the chain factorisation
// against the dense state reduction (tests/mdp/sparse_chain_test.cpp checks
// the factorisations themselves).
#include <gtest/gtest.h>

#include "taskgeo/geometry/friction.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/maxent.h"

namespace taskgeo {
namespace {

TEST(SparseChain, GridWorldMaxEntAndFrictionAgree) {
  // 20 x 20 grid world with slip, off the ridge: both factorisations give the
  // same gain, bias and exact friction.
  const mdp::Mdp m = mdp::GridWorld({20, 0.1});
  const Eigen::Vector2d lambda(0.2, 0.6);
  mdp::MaxEntOptions dense, sparse;
  dense.chain.solver = mdp::ChainSolver::kStateReduction;
  sparse.chain.solver = mdp::ChainSolver::kSparseLU;
  const mdp::MaxEntSolution a = mdp::SolveMaxEnt(m, lambda, dense), b = mdp::SolveMaxEnt(m, lambda, sparse);
  EXPECT_EQ(b.chain->solver(), mdp::ChainSolver::kSparseLU);
  EXPECT_NEAR(a.gain, b.gain, 1e-13);
  EXPECT_LE(b.residual, 1e-12);
  EXPECT_LE((a.bias - b.bias).cwiseAbs().maxCoeff(), 1e-10);
  const Eigen::MatrixXd za = geometry::ComputeFriction(m, a).zeta, zb = geometry::ComputeFriction(m, b).zeta;
  EXPECT_LE((za - zb).cwiseAbs().maxCoeff(), 1e-9 * za.cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace taskgeo
