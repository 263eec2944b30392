// The Metric interface on the closed-form manifolds: Christoffel symbols,
// curvature and derivatives against their closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <exception>
#include <type_traits>

#include "taskgeo/core/error.h"
#include "taskgeo/core/interrupt.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/maxent.h"

namespace {

using namespace taskgeo;
using geometry::Metric;

// Central differences of g against the metric's own dg.
void ExpectDerivativesMatchDifferences(const Metric& m, const Eigen::VectorXd& x, double tol) {
  Eigen::MatrixXd g;
  std::vector<Eigen::MatrixXd> dg;
  m.Evaluate(x, &g, &dg);
  for (int k = 0; k < m.dimension(); ++k) {
    const double h = 1e-5 * std::max(1.0, std::abs(x[k]));
    Eigen::VectorXd p = x, q = x;
    p[k] += h;
    q[k] -= h;
    const Eigen::MatrixXd fd = (m.G(p) - m.G(q)) / (2 * h);
    EXPECT_LE((fd - dg[static_cast<size_t>(k)]).cwiseAbs().maxCoeff(), tol * std::max(1.0, fd.cwiseAbs().maxCoeff()))
        << m.name() << " d/dlambda_" << k;
  }
}

TEST(PoincareMetric, ChristoffelSymbolsAndCurvatureMatchClosedForms) {
  const auto m = geometry::PoincareHalfPlane();
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(0.3, 0.5), Eigen::Vector2d(-2.0, 3.0)}) {
    const double y = x[1];
    const auto G = geometry::ChristoffelSymbols(*m, x);
    // Gamma^x_xy = -1/y, Gamma^y_xx = 1/y, Gamma^y_yy = -1/y, the rest 0.
    EXPECT_NEAR(G[0](0, 1), -1 / y, 1e-14);
    EXPECT_NEAR(G[0](0, 0), 0, 1e-14);
    EXPECT_NEAR(G[0](1, 1), 0, 1e-14);
    EXPECT_NEAR(G[1](0, 0), 1 / y, 1e-14);
    EXPECT_NEAR(G[1](1, 1), -1 / y, 1e-14);
    EXPECT_NEAR(G[1](0, 1), 0, 1e-14);
    EXPECT_NEAR(geometry::GaussianCurvature(*m, x), -1.0, 1e-7);
    ExpectDerivativesMatchDifferences(*m, x, 1e-8);
  }
}

TEST(SphereMetric, ChristoffelSymbolsAndCurvatureMatchClosedForms) {
  const auto m = geometry::UnitSphere();
  const Eigen::Vector2d x(1.1, 0.4);
  const auto G = geometry::ChristoffelSymbols(*m, x);
  // Gamma^theta_phiphi = -sin cos, Gamma^phi_thetaphi = cot.
  EXPECT_NEAR(G[0](1, 1), -std::sin(1.1) * std::cos(1.1), 1e-14);
  EXPECT_NEAR(G[1](0, 1), std::cos(1.1) / std::sin(1.1), 1e-14);
  EXPECT_NEAR(G[0](0, 0), 0, 1e-14);
  EXPECT_NEAR(G[1](1, 1), 0, 1e-14);
  EXPECT_NEAR(geometry::GaussianCurvature(*m, x), 1.0, 1e-7);
  ExpectDerivativesMatchDifferences(*m, x, 1e-8);
}

TEST(WarpedFlatMetric, IsFlatAndItsDistanceIsEuclideanInTheWarpedCoordinates) {
  const auto m = geometry::WarpedFlat(0.5);
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(1.3, -0.7)}) {
    EXPECT_NEAR(geometry::GaussianCurvature(*m, x), 0.0, 1e-7);
    ExpectDerivativesMatchDifferences(*m, x, 1e-8);
  }
  EXPECT_NEAR(geometry::WarpedFlatDistance(Eigen::Vector2d(-1, 0), Eigen::Vector2d(1, 0), 0.5), 2.0, 1e-15);
  EXPECT_NEAR(geometry::WarpedFlatDistance(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), 0.5), std::sqrt(1.25), 1e-15);
}

TEST(ClosedFormDistances, MatchKnownValues) {
  // Vertical geodesic: log(y2 / y1).
  EXPECT_NEAR(geometry::PoincareDistance(Eigen::Vector2d(0, 1), Eigen::Vector2d(0, std::exp(2.0))), 2.0, 1e-14);
  // Equator quarter turn and pole-to-equator arc.
  EXPECT_NEAR(geometry::SphereDistance(Eigen::Vector2d(M_PI / 2, 0), Eigen::Vector2d(M_PI / 2, M_PI / 2)), M_PI / 2,
              1e-15);
  EXPECT_NEAR(geometry::SphereDistance(Eigen::Vector2d(0.2, 0.3), Eigen::Vector2d(1.2, 0.3)), 1.0, 1e-15);
}

TEST(CallbackMetric, FiniteDifferenceDerivativesMatchAnExactCallback) {
  auto g = [](const Eigen::VectorXd& x) {
    Eigen::MatrixXd m(2, 2);
    m << 1 + x[0] * x[0], std::sin(x[1]), std::sin(x[1]), 2 + std::exp(x[0]);
    return m;
  };
  auto dg = [](const Eigen::VectorXd& x) {
    std::vector<Eigen::MatrixXd> d(2, Eigen::MatrixXd::Zero(2, 2));
    d[0] << 2 * x[0], 0, 0, std::exp(x[0]);
    d[1] << 0, std::cos(x[1]), std::cos(x[1]), 0;
    return d;
  };
  const geometry::CallbackMetric exact("exact", geometry::Domain::Unbounded(2), g, dg);
  const geometry::CallbackMetric approx("fd", geometry::Domain::Unbounded(2), g);
  const Eigen::Vector2d x(0.3, -0.8);
  Eigen::MatrixXd a, b;
  std::vector<Eigen::MatrixXd> da, db;
  exact.Evaluate(x, &a, &da);
  approx.Evaluate(x, &b, &db);
  for (size_t k = 0; k < 2; ++k) EXPECT_LE((da[k] - db[k]).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_EQ(exact.evaluations(), 1);
}

TEST(MetricInterface, RejectsPointsOutsideTheDomainAndNonFiniteMetrics) {
  const auto m = geometry::PoincareHalfPlane();
  EXPECT_THROW(m->G(Eigen::Vector2d(0.0, -1.0)), Error);
  EXPECT_THROW(m->G(Eigen::Vector3d(0.0, 1.0, 2.0)), Error);
  const geometry::CallbackMetric bad("bad", geometry::Domain::Unbounded(2),
                                     [](const Eigen::VectorXd&) { return Eigen::MatrixXd::Constant(2, 2, NAN); });
  EXPECT_THROW(bad.G(Eigen::Vector2d(0, 0)), Error);
}

// A callback's g must be a metric where it is evaluated: symmetric and positive semi-definite.
TEST(CallbackMetric, RefusesAGThatIsNotAMetric) {
  auto refusal = [](Eigen::MatrixXd g) {
    const geometry::CallbackMetric m("user", geometry::Domain::Unbounded(2), [g](const Eigen::VectorXd&) { return g; });
    try {
      m.G(Eigen::Vector2d(0.5, 0));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Eigen::MatrixXd indefinite(2, 2), skew(2, 2), semidefinite(2, 2);
  indefinite << 1, 0, 0, -1;
  skew << 1, 0.5, 0, 1;
  semidefinite << 1, 1, 1, 1;  // rank one: a metric (definitions: degenerate where a corner is never visited)
  EXPECT_EQ(refusal(indefinite),
            "callback metric user: g at lambda = (0.5, 0) is not positive semi-definite (eigenvalue -1 against 1)");
  EXPECT_EQ(refusal(skew),
            "callback metric user: g at lambda = (0.5, 0) is not symmetric (max |g - g^T| = 0.5, max |g| = 1)");
  EXPECT_EQ(refusal(semidefinite), "");
}

}  // namespace

// Cooperative interruption (core/interrupt.h): while the flag is set every
// metric evaluation and MaxEnt solve throws Interrupted, which is not a
// taskgeo::Error (nor a std::exception), so no solver takes it for a
// rejected step; cleared, both give their values again.
TEST(Interrupt, StopsMetricEvaluationsAndMaxEntSolvesUntilCleared) {
  static_assert(!std::is_base_of_v<std::exception, Interrupted>);
  const auto half_plane = geometry::PoincareHalfPlane();
  const mdp::Mdp chain = mdp::TwoStateChain(1.0);
  const Eigen::VectorXd p = Eigen::Vector2d(0.3, 2.0), lambda = Eigen::VectorXd::Constant(1, 0.5);
  const int64_t before = half_plane->evaluations();
  RequestInterrupt();
  EXPECT_THROW(half_plane->G(p), Interrupted);
  EXPECT_THROW(half_plane->SquaredSpeed(p, p), Interrupted);
  EXPECT_THROW(mdp::SolveMaxEnt(chain, lambda, {}), Interrupted);
  EXPECT_EQ(half_plane->evaluations(), before);  // refused before it counted
  ClearInterrupt();
  EXPECT_DOUBLE_EQ(half_plane->G(p)(0, 0), 1.0 / 4.0);  // 1 / y^2
  EXPECT_TRUE(std::isfinite(mdp::SolveMaxEnt(chain, lambda, {}).gain));
}
