// The geodesic solvers in a 3-D task space: every solver against the
// hyperbolic 3-space's closed-form distance, the lattice's 3-D stencils to
// their metrication error, and a geodesic through the metric field of the
// grid world with three corner goals (docs/model.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_mdp.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/solvers/lattice.h"
#include "taskgeo/solvers/registry.h"

namespace {

using namespace taskgeo;

const Eigen::Vector3d kFrom(-1.0, 0.3, 0.5), kTo(1.2, -0.4, 1.5);

class PreciseSolvers3d : public ::testing::TestWithParam<std::string> {};

TEST_P(PreciseSolvers3d, LengthMatchesTheHyperbolicDistance) {
  const auto metric = geometry::HyperbolicHalfSpace(3);
  const double exact = geometry::PoincareDistance(kFrom, kTo);
  const solvers::GeodesicResult r = solvers::MakeSolver(GetParam())->Solve(*metric, kFrom, kTo);
  std::printf("%-9s hyperbolic-3 length %.12f exact %.12f rel %.2e E/L^2-1 %.1e  %d it %lld evals %.1f ms\n",
              GetParam().c_str(), r.summary.length, exact, r.summary.length / exact - 1,
              r.summary.energy / (r.summary.length * r.summary.length) - 1, r.summary.iterations,
              static_cast<long long>(r.summary.metric_evaluations), r.summary.wall_ms);
  // Measured worst 3.9e-10 (relax, spectral, auto) in length and 1.0e-9 in
  // E / L^2 - 1; the bounds are 10x that.
  EXPECT_NEAR(r.summary.length / exact, 1.0, 4e-9);
  EXPECT_EQ(r.summary.termination, solvers::TerminationType::kConverged);
  EXPECT_TRUE(r.summary.tolerance_met);
  EXPECT_NEAR(r.summary.energy / (r.summary.length * r.summary.length), 1.0, 1e-8);
  ASSERT_EQ(r.path.points.cols(), 3);
  EXPECT_NEAR((r.path.points.row(0).transpose() - kFrom).norm(), 0.0, 1e-12);
  EXPECT_NEAR((r.path.points.row(r.path.size() - 1).transpose() - kTo).norm(), 0.0, 1e-9);
  // The geodesic lies in the vertical plane through its ends (a circle
  // orthogonal to z = 0): every point's (x, y) on the segment's line.
  const Eigen::Vector2d d = (kTo - kFrom).head<2>().normalized();
  for (Eigen::Index i = 0; i < r.path.size(); ++i) {
    const Eigen::Vector2d q = r.path.points.row(i).head<2>().transpose() - kFrom.head<2>();
    EXPECT_NEAR(q[0] * d[1] - q[1] * d[0], 0.0, 1e-5);
  }
}

INSTANTIATE_TEST_SUITE_P(Solvers, PreciseSolvers3d, ::testing::Values("shooting", "relax", "spectral", "auto"));

double LatticeError(int stencil, int resolution) {
  solvers::LatticeOptions o;
  o.stencil = stencil;
  o.resolution = resolution;
  const auto r = solvers::LatticeSolver(o).Solve(*geometry::HyperbolicHalfSpace(3), kFrom, kTo);
  EXPECT_EQ(r.summary.termination, solvers::TerminationType::kConverged);
  const double e = r.summary.length / geometry::PoincareDistance(kFrom, kTo) - 1;
  std::printf("lattice hyperbolic-3, %d^3 nodes, %2d neighbours: relative error %.3e, %lld evals, %.0f ms\n",
              resolution, stencil, e, static_cast<long long>(r.summary.metric_evaluations), r.summary.wall_ms);
  return e;
}

TEST(Lattice3d, MetricationErrorShrinksWithStencilAndResolution) {
  const double e6 = LatticeError(6, 21), e18 = LatticeError(18, 21), e26 = LatticeError(26, 21);
  // A lattice path is never shorter than the geodesic (up to quadrature).
  for (double e : {e6, e18, e26}) EXPECT_GT(e, -1e-6);
  EXPECT_LT(e26, e18);
  EXPECT_LT(e18, e6);
  // In a flat metric a lattice path overestimates by at most 1 / r - 1, r
  // the inradius of the hull of the unit stencil directions; for 26
  // neighbours its face through (1,0,0), (1,1,0)/sqrt 2, (1,1,1)/sqrt 3 has
  // normal n = (1, sqrt 2 - 1, sqrt 3 - sqrt 2), 1 / r = |n|: 12.8 %.
  const double bound = Eigen::Vector3d(1, std::sqrt(2.0) - 1, std::sqrt(3.0) - std::sqrt(2.0)).norm() - 1;
  EXPECT_LT(e26, bound);
  // Refining the grid, the lattice length converges (successive changes
  // shrink) to the stencil's own continuum limit, which keeps the
  // metrication error: no resolution removes it.
  const double coarse = LatticeError(26, 11), fine = LatticeError(26, 41);
  EXPECT_LT(std::abs(fine - e26), 0.1 * std::abs(e26 - coarse));
  EXPECT_LT(fine, bound);
  EXPECT_EQ(solvers::LatticeOptions{}.stencil, 0);       // 26 in 3-D
  EXPECT_LT(std::abs(LatticeError(0, 0) - e26), 1e-15);  // and 21 nodes per axis
}

TEST(Lattice3d, StencilsAndDimensionsAreChecked) {
  for (int s : {6, 18, 26}) {
    EXPECT_EQ(static_cast<int>(solvers::StencilOffsets(s).size()), s);
    EXPECT_EQ(solvers::StencilDimension(s), 3);
  }
  solvers::LatticeOptions o;
  o.stencil = 16;
  EXPECT_THROW(solvers::LatticeSolver(o).Solve(*geometry::HyperbolicHalfSpace(3), kFrom, kTo), Error);
  o.stencil = 26;
  EXPECT_THROW(solvers::LatticeSolver(o).Solve(*geometry::PoincareHalfPlane(), kFrom.head<2>(), kTo.head<2>()), Error);
  EXPECT_THROW(solvers::LatticeSolver(o).Solve(*geometry::HyperbolicHalfSpace(4), Eigen::Vector4d(0, 0, 0, 1),
                                               Eigen::Vector4d(1, 0, 0, 1)),
               Error);
}

// A real 3-D task space: the 5 x 5 grid world with three corner goals
// (slip 0.1), its metric field on 9^3 nodes of [-1, 1]^3, and a geodesic
// inside the region where corner 1 dominates, relaxed on the sampled field
// (monotone patches) and on the exact metric evaluated on the fly. (On this
// coarse field the spline's Newton iteration does not converge: docs/solvers.md.)
TEST(GridWorld3d, FieldGeodesicMatchesTheExactMetric) {
  const mdp::Mdp m = mdp::GridWorld({5, 0.1, 3});
  geometry::MetricFieldOptions fo;
  fo.progress = false;
  fo.threads = 2;
  fo.maxent.alpha = 0.2;
  const geometry::MetricField field = geometry::SampleMetricField(m, geometry::GridAxes::Uniform(3, -1.0, 1.0, 9), fo);
  ASSERT_EQ(field.num_points(), 729);
  const auto sampled = geometry::SampledMetric::FromField(
      field, geometry::SampledMetricOptions{geometry::SampledInterpolation::kMonotone});
  geometry::MdpMetricOptions mo;
  mo.maxent.alpha = 0.2;
  mo.domain = geometry::Domain{Eigen::VectorXd::Constant(3, -1.0), Eigen::VectorXd::Constant(3, 1.0), false};
  const geometry::MdpMetric exact(m, mo);
  const Eigen::Vector3d a(0.8, -0.5, -0.3), b(0.9, 0.3, 0.2);
  const auto relax = solvers::MakeSolver("relax");
  const auto on_field = relax->Solve(*sampled, a, b), on_exact = relax->Solve(exact, a, b);
  solvers::LatticeOptions lo;
  lo.axes = sampled->grid().axes;
  const auto lattice = solvers::LatticeSolver(lo).Solve(*sampled, a, b);
  std::printf("grid world L = 3, 9^3 field: relax %.8f (field), %.8f (exact metric), lattice %.8f; %lld + %lld evals\n",
              on_field.summary.length, on_exact.summary.length, lattice.summary.length,
              static_cast<long long>(on_field.summary.metric_evaluations),
              static_cast<long long>(on_exact.summary.metric_evaluations));
  EXPECT_EQ(on_field.summary.termination, solvers::TerminationType::kConverged);
  EXPECT_EQ(on_exact.summary.termination, solvers::TerminationType::kConverged);
  // The interpolation error of a 9^3 field (spacing 0.25) in the length.
  EXPECT_NEAR(on_field.summary.length / on_exact.summary.length, 1.0, 0.02);
  // The lattice route, from the field's own 9^3 nodes, is an upper bound.
  EXPECT_GE(lattice.summary.length, on_field.summary.length * (1 - 1e-6));
}

}  // namespace
