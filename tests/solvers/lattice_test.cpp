// The lattice's metrication error against closed forms: it must shrink as
// the stencil grows and as the grid refines.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/solvers/registry.h"

namespace {

using namespace taskgeo;

double LatticeError(const geometry::Metric& m, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double exact,
                    int stencil, int resolution) {
  solvers::LatticeOptions o;
  o.stencil = stencil;
  o.resolution = resolution;
  const auto r = solvers::LatticeSolver(o).Solve(m, a, b);
  EXPECT_EQ(r.path.interpolation, geometry::PathInterpolation::kLinear);
  return r.summary.length / exact - 1;
}

TEST(Lattice, MetricationErrorShrinksWithStencilAndResolution) {
  const auto m = geometry::PoincareHalfPlane();
  const Eigen::Vector2d a(-1.0, 0.5), b(1.2, 1.5);
  const double exact = geometry::PoincareDistance(a, b);
  double previous = INFINITY;
  for (int stencil : {4, 8, 16, 32}) {
    const double e = LatticeError(*m, a, b, exact, stencil, 81);
    std::printf("poincare, 81 x 81, %2d neighbours: relative error %.3e\n", stencil, e);
    EXPECT_GT(e, -1e-9);  // a lattice path is a path: never shorter than the geodesic
    EXPECT_LT(e, previous);
    previous = e;
  }
  EXPECT_LT(previous, 5e-3);
  const double coarse = LatticeError(*m, a, b, exact, 16, 21), fine = LatticeError(*m, a, b, exact, 16, 161);
  std::printf("poincare, 16 neighbours: %.3e (21 x 21), %.3e (161 x 161)\n", coarse, fine);
  EXPECT_LT(fine, coarse);
}

TEST(Lattice, SphereWithinItsStencilError) {
  const auto m = geometry::UnitSphere();
  const Eigen::Vector2d a(0.6, -0.4), b(2.3, 1.9);
  const double e = LatticeError(*m, a, b, geometry::SphereDistance(a, b), 32, 101);
  EXPECT_GT(e, -1e-9);
  EXPECT_LT(e, 1.3e-2);  // 32 neighbours: <= 1/cos(9.2 deg) - 1 in the worst direction
}

TEST(Lattice, StencilsHaveTheirSizes) {
  for (int s : {4, 8, 16, 32}) EXPECT_EQ(static_cast<int>(solvers::StencilOffsets(s).size()), s);
  solvers::LatticeOptions twelve;
  twelve.stencil = 12;
  EXPECT_THROW(solvers::LatticeSolver{twelve}, Error);
}

TEST(Registry, NamesEnumsAndBadInput) {
  for (const std::string n : {"shooting", "relax", "lattice", "spectral", "auto"}) {
    const auto s = solvers::MakeSolver(n);
    EXPECT_EQ(s->name(), n);
  }
  EXPECT_THROW(solvers::MakeSolver("magic"), Error);
  for (auto t : {solvers::TerminationType::kConverged, solvers::TerminationType::kNoConvergence,
                 solvers::TerminationType::kFailure})
    EXPECT_EQ(solvers::TerminationTypeFromString(solvers::ToString(t)), t);
  EXPECT_EQ(solvers::OdeMethodFromString("bdf"), solvers::OdeMethod::kBdf);
  const auto m = geometry::PoincareHalfPlane();
  EXPECT_THROW(solvers::MakeSolver("relax")->Solve(*m, Eigen::Vector2d(0, -1), Eigen::Vector2d(1, 1)), Error);
  EXPECT_THROW(solvers::MakeSolver("relax")->Solve(*m, Eigen::Vector2d(0, 1), Eigen::Vector2d(0, 1)), Error);
}

TEST(Shooting, FailsLoudlyWhereTheTrajectoryLeavesTheDomain) {
  // Single shooting from the straight line leaves the half-plane on a long, low pair.
  const auto m = geometry::PoincareHalfPlane();
  EXPECT_THROW(solvers::ShootingSolver().Solve(*m, Eigen::Vector2d(-3.0, 0.05), Eigen::Vector2d(3.0, 0.05)), Error);
}

}  // namespace
