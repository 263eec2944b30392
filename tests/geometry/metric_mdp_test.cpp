// MdpMetric: the exact friction metric on the fly; its implicit derivatives
// against central differences.
#include <gtest/gtest.h>

#include "taskgeo/geometry/friction.h"
#include "taskgeo/geometry/metric_mdp.h"
#include "taskgeo/mdp/builders.h"

namespace {

using namespace taskgeo;

void ExpectDerivativesMatchDifferences(const geometry::MdpMetric& m, const Eigen::VectorXd& x, double tol) {
  Eigen::MatrixXd zeta;
  std::vector<Eigen::MatrixXd> dzeta;
  m.Friction(x, &zeta, &dzeta);
  // One scale for all entries: an entry many orders below the largest (the
  // unvisited corner's) is below what a difference quotient resolves.
  double scale = zeta.cwiseAbs().maxCoeff();
  for (const auto& d : dzeta) scale = std::max(scale, d.cwiseAbs().maxCoeff());
  for (int k = 0; k < m.dimension(); ++k) {
    const double h = 1e-5;
    Eigen::VectorXd p = x, q = x;
    p[k] += h;
    q[k] -= h;
    Eigen::MatrixXd zp, zq;
    m.Friction(p, &zp, nullptr);
    m.Friction(q, &zq, nullptr);
    const Eigen::MatrixXd fd = (zp - zq) / (2 * h);
    EXPECT_LE((fd - dzeta[static_cast<size_t>(k)]).cwiseAbs().maxCoeff(), tol * scale)
        << "d zeta / d lambda_" << k << " at " << x.transpose() << "\nexact\n"
        << dzeta[static_cast<size_t>(k)] << "\ndifference\n"
        << fd;
  }
}

TEST(MdpMetric, MatchesTheFrictionTensor) {
  const mdp::Mdp world = mdp::GridWorld();
  const geometry::MdpMetric m(world);
  const Eigen::Vector2d x(-0.5, -0.5);
  const geometry::FrictionTensor z = geometry::ComputeFriction(world, mdp::SolveMaxEnt(world, x));
  EXPECT_LE((m.G(x) - z.metric).cwiseAbs().maxCoeff(), 1e-12 * z.metric.cwiseAbs().maxCoeff());
  // definitions §2's reference value.
  EXPECT_NEAR(m.G(x)(0, 0) / 4.71873357882e-4, 1.0, 1e-8);
}

TEST(MdpMetric, GridWorldDerivativesMatchCentralDifferences) {
  const geometry::MdpMetric m(mdp::GridWorld());
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.1, -0.2), Eigen::Vector2d(0.35, 0.3),
                                   Eigen::Vector2d(-0.2, -0.15)})
    ExpectDerivativesMatchDifferences(m, x, 1e-5);
}

TEST(MdpMetric, StochasticMdpWithPairFeaturesDerivativesMatchCentralDifferences) {
  mdp::RandomMdpOptions o;
  o.num_states = 8;
  o.num_actions = 3;
  o.num_features = 3;
  o.seed = 5;
  geometry::MdpMetricOptions mo;
  mo.maxent.alpha = 0.7;
  const geometry::MdpMetric m(mdp::RandomErgodicMdp(o), mo);
  ExpectDerivativesMatchDifferences(m, Eigen::Vector3d(0.3, -0.2, 0.5), 1e-6);
}

}  // namespace
