// The lattice's metrication error against closed forms: it must shrink as
// the stencil grows and as the grid refines.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/mdp/builders.h"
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

// Lengths the lattice gave before its edge weights became lazy (every edge
// weighed up front, on a compressed-sparse-row graph, through Metric::G):
// the search must settle the same route at the same length, since every
// edge it uses gets the same adaptive quadrature.
TEST(Lattice, LazyWeightsKeepTheEagerLengthsOnTheGridWorldField) {
  geometry::MetricFieldOptions fo;
  fo.progress = false;
  fo.threads = 2;
  const auto field = geometry::SampledMetric::FromField(
      geometry::SampleMetricField(mdp::GridWorld(), geometry::GridAxes::Uniform(2, -1.0, 1.0, 41), fo),
      geometry::SampledMetricOptions{geometry::SampledInterpolation::kMonotone});
  for (int stencil : {8, 16, 32}) {
    solvers::LatticeOptions o;
    o.axes = field->grid().axes;
    o.stencil = stencil;
    const auto r = solvers::LatticeSolver(o).Solve(*field, Eigen::Vector2d(0.0, 0.8), Eigen::Vector2d(0.8, 0.0));
    std::printf("grid world 41 x 41, %2d neighbours: length %.17g, %lld metric evaluations\n", stencil,
                r.summary.length, static_cast<long long>(r.summary.metric_evaluations));
    // The eager solver's length (to 1e-9 when both existed), pinned to 1e-5:
    // the field's diagonal nodes carry a small eigenvalue that is rounding
    // noise (entries 1e9-1e20), and a change in the exact solver's rounding
    // moved this length by 1.2e-6 (docs/performance.md).
    EXPECT_NEAR(r.summary.length, 0.4070852449468359, 1e-5 * 0.407);
    EXPECT_EQ(r.path.size(), 64);
    // Eager: 502k, 580k and 861k evaluations; the wall edges beyond the target are never weighed.
    EXPECT_LT(r.summary.metric_evaluations, (stencil == 32 ? 350000 : 120000));
  }
}

TEST(Lattice, LazyWeightsKeepTheEagerLengthsOnClosedForms) {
  solvers::LatticeOptions o;
  o.resolution = 41;
  const auto poincare = solvers::LatticeSolver(o).Solve(*geometry::PoincareHalfPlane(), Eigen::Vector2d(-1.0, 0.5),
                                                        Eigen::Vector2d(1.2, 1.5));
  EXPECT_NEAR(poincare.summary.length, 2.308799343506283, 1e-9 * 2.31);
  EXPECT_EQ(poincare.path.size(), 20);
  o.stencil = 32;
  const auto sphere =
      solvers::LatticeSolver(o).Solve(*geometry::UnitSphere(), Eigen::Vector2d(0.6, -0.4), Eigen::Vector2d(2.3, 1.9));
  EXPECT_NEAR(sphere.summary.length, 2.5577382947391047, 1e-9 * 2.56);
  EXPECT_EQ(sphere.path.size(), 17);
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

TEST(Shooting, ConvergesWhereTheStraightLinesTrajectoryLeavesTheDomain) {
  // On a long, low pair the straight line's start velocity shoots out of
  // the half-plane (this used to fail): it is halved, and Newton's steps
  // that leave the domain are rejected, until the semicircle is found.
  const auto m = geometry::PoincareHalfPlane();
  const Eigen::Vector2d a(-1.0, 0.1), b(1.0, 0.1);
  const auto r = solvers::ShootingSolver().Solve(*m, a, b);
  EXPECT_NEAR(r.summary.length / geometry::PoincareDistance(a, b), 1.0, 1e-9) << r.summary.message;
  EXPECT_NE(r.summary.message.find("halved"), std::string::npos);
}

}  // namespace
