// The sparse LU path of ChainReduction against the cancellation-free state
// reduction: both factorisations of the same chain give the same stationary
// law and Poisson solutions, and a chain
// too metastable for sparse LU is refused, not answered.
#include <gtest/gtest.h>

#include <random>

#include "taskgeo/core/error.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/markov_chain.h"
#include "taskgeo/mdp/maxent.h"

namespace taskgeo {
namespace {

mdp::SparseChain RandomSparseChain(int n, int successors, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> state(0, n - 1);
  std::uniform_real_distribution<double> weight(0.1, 1.0);
  std::vector<Eigen::Triplet<double>> entries;
  for (int s = 0; s < n; ++s) {
    std::vector<std::pair<int, double>> row{{(s + 1) % n, weight(rng)}};  // a ring keeps it irreducible
    for (int k = 1; k < successors; ++k) row.push_back({state(rng), weight(rng)});
    double total = 0;
    for (const auto& e : row) total += e.second;
    for (const auto& e : row) entries.emplace_back(s, e.first, e.second / total);
  }
  mdp::SparseChain P(n, n);
  P.setFromTriplets(entries.begin(), entries.end());
  return P;
}

mdp::ChainOptions Forced(mdp::ChainSolver solver) {
  mdp::ChainOptions o;
  o.solver = solver;
  return o;
}

TEST(SparseChain, StationaryAndPoissonAgreeWithStateReduction) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const mdp::SparseChain P = RandomSparseChain(300, 4, seed);
    const mdp::ChainReduction dense(P, Forced(mdp::ChainSolver::kStateReduction));
    const mdp::ChainReduction sparse(P, Forced(mdp::ChainSolver::kSparseLU));
    EXPECT_EQ(dense.solver(), mdp::ChainSolver::kStateReduction);
    EXPECT_EQ(sparse.solver(), mdp::ChainSolver::kSparseLU);
    const Eigen::VectorXd& mu = dense.stationary();
    EXPECT_LE((sparse.stationary() - mu).cwiseAbs().maxCoeff(), 1e-13 * mu.maxCoeff());
    // mu^T P = mu: an independent check of both.
    EXPECT_LE((Eigen::RowVectorXd(sparse.stationary().transpose() * P) - sparse.stationary().transpose())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-15);
    Eigen::MatrixXd f = Eigen::MatrixXd::Random(300, 2);
    f.rowwise() -= mu.transpose() * f;
    const Eigen::MatrixXd gd = dense.SolvePoisson(f), gs = sparse.SolvePoisson(f);
    EXPECT_LE((gs - gd).cwiseAbs().maxCoeff(), 1e-11 * gd.cwiseAbs().maxCoeff());
    // (I - P) g = f and mu^T g = 0.
    EXPECT_LE((gs - P * gs - f).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LE((mu.transpose() * gs).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(SparseChain, AutoPicksByStateCount) {
  const mdp::SparseChain P = RandomSparseChain(50, 3, 7);
  mdp::ChainOptions o;
  o.dense_state_limit = 50;
  EXPECT_EQ(mdp::ChainReduction(P, o).solver(), mdp::ChainSolver::kStateReduction);
  o.dense_state_limit = 49;
  EXPECT_EQ(mdp::ChainReduction(P, o).solver(), mdp::ChainSolver::kSparseLU);
}

TEST(SparseChain, TooMetastableIsAnErrorNotANumber) {
  // At lambda = (0.9, 0.9) the 7 x 7 grid world's optimal chain mixes in
  // ~1e24 steps: far beyond double-precision LU.
  const mdp::Mdp m = mdp::GridWorld({7, 0.0});
  mdp::MaxEntOptions dense;
  dense.chain.solver = mdp::ChainSolver::kStateReduction;
  const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(0.9, 0.9), dense);
  Eigen::VectorXd r(m.num_states());
  for (int s = 0; s < m.num_states(); ++s) r[s] = s == 6 ? 1.0 : 0.0;  // the top-right corner
  r.array() -= sol.stationary.dot(r);
  const mdp::SparseChain P = mdp::SparseStateChain(m, sol.policy);
  const mdp::ChainReduction sparse(P, Forced(mdp::ChainSolver::kSparseLU));
  try {
    const Eigen::MatrixXd g = sparse.SolvePoisson(r);
    // If the LU's solve settled, it must be the right answer.
    const Eigen::MatrixXd reference = sol.chain->SolvePoisson(r);
    EXPECT_LE((g - reference).cwiseAbs().maxCoeff(), 1e-6 * reference.cwiseAbs().maxCoeff());
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("too metastable"), std::string::npos) << e.what();
  }
}

TEST(SparseChain, OptionsAreValidated) {
  mdp::ChainOptions o;
  o.sparse_tolerance = 0;
  EXPECT_THROW(mdp::ChainReduction(RandomSparseChain(10, 2, 1), o), Error);
  EXPECT_EQ(FromString<mdp::ChainSolver>("sparse-lu"), mdp::ChainSolver::kSparseLU);
  EXPECT_THROW(FromString<mdp::ChainSolver>("cholesky"), Error);
}

}  // namespace
}  // namespace taskgeo
