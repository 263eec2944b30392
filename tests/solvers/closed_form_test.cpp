// Every solver against the closed-form distances of the test manifolds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/solvers/registry.h"

namespace {

using namespace taskgeo;

struct Case {
  const char* name;
  std::shared_ptr<const geometry::Metric> metric;
  Eigen::Vector2d from, to;
  double distance;
};

std::vector<Case> Cases() {
  const Eigen::Vector2d p(-1.0, 0.5), q(1.2, 1.5);
  const Eigen::Vector2d a(0.6, -0.4), b(2.3, 1.9);
  const Eigen::Vector2d u(-1.0, 0.3), v(1.0, 0.6);
  return {{"poincare", geometry::PoincareHalfPlane(), p, q, geometry::PoincareDistance(p, q)},
          {"sphere", geometry::UnitSphere(), a, b, geometry::SphereDistance(a, b)},
          {"warped-flat", geometry::WarpedFlat(0.5), u, v, geometry::WarpedFlatDistance(u, v, 0.5)}};
}

class PreciseSolvers : public ::testing::TestWithParam<std::string> {};

TEST_P(PreciseSolvers, LengthMatchesTheClosedFormDistance) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    const auto solver = solvers::MakeSolver(GetParam());
    const solvers::GeodesicResult r = solver->Solve(*c.metric, c.from, c.to);
    std::printf("%-9s %-12s length %.12f exact %.12f rel %.2e E/L^2-1 %.1e  %d it %lld evals %.1f ms\n",
                GetParam().c_str(), c.name, r.summary.length, c.distance, r.summary.length / c.distance - 1,
                r.summary.energy / (r.summary.length * r.summary.length) - 1, r.summary.iterations,
                static_cast<long long>(r.summary.metric_evaluations), r.summary.wall_ms);
    // Measured worst 1.1e-9 (relax on the sphere, the O(h^4) floor of its
    // quadrature; docs/solvers.md); 1e-8 is 10x that.
    EXPECT_NEAR(r.summary.length / c.distance, 1.0, 1e-8);
    EXPECT_EQ(r.summary.termination, solvers::TerminationType::kConverged);
    EXPECT_TRUE(r.summary.tolerance_met);
    EXPECT_GT(r.summary.metric_evaluations, 0);
    // At constant speed E = L^2: measured worst 3.3e-9 (relax, sphere).
    EXPECT_NEAR(r.summary.energy / (r.summary.length * r.summary.length), 1.0, 3e-8);
    EXPECT_NEAR((r.path.points.row(0).transpose() - c.from).norm(), 0.0, 1e-12);
    EXPECT_NEAR((r.path.points.row(r.path.size() - 1).transpose() - c.to).norm(), 0.0, 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(Solvers, PreciseSolvers, ::testing::Values("shooting", "relax", "spectral", "auto"));

TEST(Relaxation, ConvergesBeyondItsStationarityTolerance) {
  // Stationarity 1e-6 alone left 3.7e-7 of length error on the flat metric
  // at N = 129 (the soft modes of points sliding along the path); Newton's
  // polish steps take it to rounding, and the half-plane to its O(h^4)
  // quadrature floor.
  for (int points : {33, 129}) {
    solvers::GeodesicOptions o;
    o.relaxation.points = points;
    for (const Case& c : Cases()) {
      SCOPED_TRACE(std::string(c.name) + ", N = " + std::to_string(points));
      const auto r = solvers::MakeSolver("relax", o)->Solve(*c.metric, c.from, c.to);
      const std::string name = c.name;
      if (name == "warped-flat") {
        EXPECT_NEAR(r.summary.length / c.distance, 1.0, 1e-12);
      } else if (name == "poincare" && points == 129) {
        EXPECT_NEAR(r.summary.length / c.distance, 1.0, 1e-9);
      }
      EXPECT_LE(r.summary.residual, 1e-3 * r.summary.tolerance) << r.summary.message;
    }
  }
}

TEST(Relaxation, RefinesToALengthToleranceWithAnHonestEstimate) {
  // The returned (cubic) length converges at fourth order here, so the
  // estimate, which assumes at most second order, bounds the true error.
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    solvers::GeodesicOptions o;
    o.relaxation.points = 17;
    o.relaxation.length_tolerance = 1e-8;
    const auto r = solvers::MakeSolver("relax", o)->Solve(*c.metric, c.from, c.to);
    const double error = std::abs(r.summary.length / c.distance - 1);
    std::printf("%-12s N = %d, estimated %.2e, actual %.2e\n", c.name, r.summary.path_points, r.summary.length_error,
                error);
    EXPECT_LE(error, r.summary.length_error);
    // The estimate from the last two changes (same curve kind here): the
    // last change times q / (1 - q), q their ratio but at least 1/4.
    const auto& levels = r.summary.stages;
    ASSERT_GE(levels.size(), 3u);
    const size_t n = levels.size();
    auto change = [&](size_t k) {
      return std::max(std::abs(levels[k - 1].length - levels[k].length) / levels[k].length, 1e-14);
    };
    const double q = change(n - 2) <= 1e-13 ? 0.25 : std::max(0.25, change(n - 1) / change(n - 2));
    EXPECT_DOUBLE_EQ(r.summary.length_error, std::max(change(n - 1) * q / (1 - q), 1e-14));
    EXPECT_EQ(r.summary.length, levels.back().length);
    EXPECT_EQ(r.summary.path_points, r.path.size());
    for (size_t k = 1; k < n; ++k) EXPECT_EQ(levels[k].path_points, 2 * levels[k - 1].path_points - 1);
  }
  solvers::GeodesicOptions o;
  o.relaxation.points = 17;
  o.relaxation.length_tolerance = 1e-13;
  o.relaxation.max_points = 129;
  const std::vector<Case> cases = Cases();
  const Case& half_plane = cases.front();
  try {
    solvers::MakeSolver("relax", o)->Solve(*half_plane.metric, half_plane.from, half_plane.to);
    ADD_FAILURE() << "a length tolerance beyond max_points must throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("max_points"), std::string::npos) << e.what();
  }
  o.relaxation.max_points = 64;  // < 4 * 17 - 3: three levels do not fit
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("max_points"), std::string::npos) << why;
}

TEST(MultipleShooting, EverySegmentCountMatchesTheClosedFormDistance) {
  for (const Case& c : Cases())
    for (int segments : {2, 4, 8}) {
      SCOPED_TRACE(std::string(c.name) + ", " + std::to_string(segments) + " segments");
      solvers::GeodesicOptions o;
      o.shooting.segments = segments;
      const solvers::GeodesicResult r = solvers::MakeSolver("shooting", o)->Solve(*c.metric, c.from, c.to);
      EXPECT_TRUE(r.summary.tolerance_met);
      EXPECT_NEAR(r.summary.length / c.distance, 1.0, 1e-9);
      EXPECT_LE(r.summary.residual, r.summary.tolerance);
    }
}

}  // namespace

// The status-returning call: a solve that stops short returns its summary
// (no exception), the throwing convenience carries the same summary, and a
// converged solve gives the same numbers either way.
TEST(SolveStatus, ReturnsTheSummaryWhateverTheOutcome) {
  const auto metric = geometry::PoincareHalfPlane();
  const Eigen::Vector2d p(-1.0, 0.5), q(1.2, 1.5);
  solvers::GeodesicOptions o;
  o.shooting.max_newton_iterations = 1;
  const auto stopped = solvers::MakeSolver("shooting", o);
  solvers::GeodesicResult result;
  const solvers::SolverSummary s = solvers::Solve(*stopped, *metric, p, q, &result);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_EQ(s.termination, solvers::TerminationType::kNoConvergence);
  EXPECT_EQ(s.iterations, 1);
  EXPECT_GT(s.residual, s.tolerance);
  EXPECT_NE(s.message.find("the Newton iteration limit"), std::string::npos) << s.message;
  EXPECT_EQ(result.path.size(), 0);
  try {
    stopped->Solve(*metric, p, q);
    ADD_FAILURE() << "an unconverged solve returned";
  } catch (const solvers::SolveError& e) {
    EXPECT_EQ(e.summary().termination, s.termination);
    EXPECT_EQ(e.summary().residual, s.residual);
    EXPECT_EQ(std::string(e.what()).rfind("geodesic shooting: no-convergence", 0), 0u) << e.what();
  }

  const auto solver = solvers::MakeSolver("shooting");
  const solvers::SolverSummary ok = solvers::Solve(*solver, *metric, p, q, &result);
  ASSERT_TRUE(ok.IsSolutionUsable());
  EXPECT_EQ(ok.length, solver->Solve(*metric, p, q).summary.length);
  EXPECT_NEAR(ok.length / geometry::PoincareDistance(p, q), 1.0, 1e-10);
  EXPECT_EQ(result.path.size(), 129);
}
