#pragma once
// One interface for every geodesic solver: endpoints + metric (+ an optional
// initial path) -> Path + Summary. Solvers are registered by name, so the
// command line, the benchmark and the tests pick them alike:
//
//   shooting  SUNDIALS (ARKODE ERK, or CVODES) integrates the geodesic equation, Newton with backtracking
//             solves for the initial velocity (Jacobian from the variational equations);
//             multiple shooting splits [0, 1] into segments   (shooting.h)
//   relax     the discrete energy of an N-point path minimised by Ceres   (relaxation.h)
//   lattice   Dijkstra (Boost.Graph) on a 2-D or 3-D lambda grid, 4/8/16/32 or 6/18/26 stencil (lattice.h)
//   spectral  the path as a Chebyshev series, energy minimised by NLopt   (spectral.h)
//   auto      lattice for the global route, relax to refine, shooting to polish (pipeline.h)
//
// Regularisation: a solver works with g + eps I, eps = its options'
// `regularization` (absolute, in metric units; default 1e-14, ~ the rounding
// of an O(1e-2) metric). It makes a semi-definite metric (definitions §2: rank one
// where a corner is never visited) invertible for the shooting equations
// and factorisable for the relaxation's residuals, and adds at most
// sqrt(eps) |d lambda| to a length. The summary reports the eps used, and
// the path's length and energy are measured with it.
//
// Two ways to call a solver, in Ceres's manner:
//   - solvers::Solve(solver, metric, from, to, &result) runs it and returns
//     the summary whatever the outcome; summary.IsSolutionUsable() says
//     whether result.path is a converged geodesic (else the path is empty);
//   - GeodesicSolver::Solve, the convenience on top: a solve that does not
//     meet its tolerance throws SolveError (a taskgeo::Error holding the
//     summary), so a returned GeodesicResult always holds a converged path.
// Bad input (endpoints outside the domain, invalid options) throws
// taskgeo::Error from both.
#include <Eigen/Dense>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/geometry/path.h"

namespace taskgeo::solvers {

// Why a solver stopped.
enum class TerminationType {
  kConverged,      // its tolerance was met
  kNoConvergence,  // iteration limit reached or progress stalled above the tolerance
  kFailure,        // the method broke down (left the domain, singular system, ...)
};
std::string ToString(TerminationType type);
TerminationType TerminationTypeFromString(const std::string& name);

struct SolverSummary {
  std::string solver;
  TerminationType termination = TerminationType::kFailure;
  std::string message;
  int iterations = 0;              // the solver's outer iterations (Newton, LM, L-BFGS; 1 for Dijkstra)
  int64_t metric_evaluations = 0;  // calls of Metric::Evaluate during the solve
  double wall_ms = 0;
  double residual = 0;  // the quantity its tolerance bounds (see each solver's Options)
  double tolerance = 0;
  bool tolerance_met = false;
  double regularization = 0;  // the eps of g + eps I
  std::string interpolant;    // Metric::interpolant(): a sampled field's interpolant, empty for an exact metric
  double length = 0;          // Length(metric, path, eps)
  double energy = 0;          // Energy(metric, path, eps)
  int path_points = 0;
  // Estimated relative error of `length` from the discretisation (relax
  // refined to a length_tolerance); NaN where the solver gives none.
  double length_error = std::numeric_limits<double>::quiet_NaN();
  std::vector<SolverSummary> stages;  // the auto pipeline's stages, or relax's refinement levels, in order

  std::string BriefReport() const;
  // The path may be used: the solver met its tolerance.
  bool IsSolutionUsable() const { return termination == TerminationType::kConverged; }
};

struct GeodesicResult {
  geometry::Path path;
  SolverSummary summary;
};

// What GeodesicSolver::Solve throws when the tolerance is not met:
// what() is "geodesic " + summary.BriefReport().
class SolveError : public Error {
 public:
  explicit SolveError(SolverSummary summary);
  const SolverSummary& summary() const { return summary_; }

 private:
  SolverSummary summary_;
};

class GeodesicSolver {
 public:
  virtual ~GeodesicSolver() = default;
  virtual std::string name() const = 0;
  // initial: a path from `from` to `to` to start from (any times and
  // interpolation), or null for the solver's default start.
  virtual GeodesicResult Solve(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                               const geometry::Path* initial = nullptr) const = 0;
};

// Runs solver.Solve and returns its summary without throwing for a solve
// that ran: *result holds the path and summary when it converged, else an
// empty path and the summary (termination, message, residual).
SolverSummary Solve(const GeodesicSolver& solver, const geometry::Metric& metric, const Eigen::VectorXd& from,
                    const Eigen::VectorXd& to, GeodesicResult* result, const geometry::Path* initial = nullptr);

}  // namespace taskgeo::solvers
