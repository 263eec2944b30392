#include "common.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "taskgeo/core/error.h"

namespace taskgeo::solvers {

std::string ToString(TerminationType type) {
  switch (type) {
    case TerminationType::kConverged:
      return "converged";
    case TerminationType::kNoConvergence:
      return "no-convergence";
    case TerminationType::kFailure:
      return "failure";
  }
  return "unknown";
}

TerminationType TerminationTypeFromString(const std::string& name) {
  if (name == "converged") return TerminationType::kConverged;
  if (name == "no-convergence") return TerminationType::kNoConvergence;
  if (name == "failure") return TerminationType::kFailure;
  throw Error("unknown termination type '" + name + "' (expected converged, no-convergence or failure)");
}

std::string SolverSummary::BriefReport() const {
  std::ostringstream s;
  s.precision(12);
  s << solver << ": " << ToString(termination) << " (" << message << "); ";
  // A failed solve has no path, so no length or energy to report.
  if (termination == TerminationType::kConverged) s << "length " << length << ", energy " << energy << ", ";
  s << iterations << " iterations, " << metric_evaluations << " metric evaluations, ";
  s.precision(4);
  s << wall_ms << " ms, residual " << residual << " (tolerance " << tolerance << "), eps " << regularization << ", "
    << path_points << " points";
  if (!interpolant.empty()) s << ", " << interpolant << " interpolant";
  if (std::isfinite(length_error)) s << ", estimated length error " << length_error;
  for (const SolverSummary& stage : stages) s << "\n  " << stage.BriefReport();
  return s.str();
}

SolveError::SolveError(SolverSummary summary)
    : Error("geodesic " + summary.BriefReport()), summary_(std::move(summary)) {}

SolverSummary Solve(const GeodesicSolver& solver, const geometry::Metric& metric, const Eigen::VectorXd& from,
                    const Eigen::VectorXd& to, GeodesicResult* result, const geometry::Path* initial) {
  Require(result != nullptr, "solvers::Solve needs a result to fill");
  try {
    *result = solver.Solve(metric, from, to, initial);
  } catch (const SolveError& e) {
    *result = GeodesicResult{geometry::Path{}, e.summary()};
  }
  return result->summary;
}

namespace internal {

void CheckProblem(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                  const geometry::Path* initial, const std::string& solver) {
  const int L = metric.dimension();
  Require(from.size() == L && to.size() == L,
          solver + ": endpoints must have " + std::to_string(L) + " coordinates (the metric's dimension)");
  auto describe = [](const Eigen::VectorXd& v) {
    std::ostringstream s;
    s.precision(10);
    for (Eigen::Index i = 0; i < v.size(); ++i) s << (i ? "," : "") << v[i];
    return s.str();
  };
  Require(metric.domain().Contains(from),
          solver + ": the start " + describe(from) + " lies outside the metric's domain " + metric.domain().ToString());
  Require(metric.domain().Contains(to),
          solver + ": the end " + describe(to) + " lies outside the metric's domain " + metric.domain().ToString());
  Require((from - to).norm() > 0, solver + ": the endpoints coincide");
  if (initial) {
    std::string why;
    Require(initial->IsValid(&why), solver + ": initial path: " + why);
    Require(initial->dimension() == L, solver + ": the initial path has the wrong dimension");
    const double scale = 1e-9 * (1.0 + (from - to).norm());
    Require((initial->points.row(0).transpose() - from).norm() <= scale &&
                (initial->points.row(initial->size() - 1).transpose() - to).norm() <= scale,
            solver + ": the initial path does not join the endpoints");
  }
}

geometry::Path StartingPath(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                            const geometry::Path* initial, int points, double regularization) {
  if (!initial) return geometry::StraightPath(from, to, points);
  geometry::Path p = geometry::ReparameterizeConstantSpeed(metric, *initial, points, regularization);
  p.interpolation = geometry::PathInterpolation::kCubic;
  p.points.row(0) = from.transpose();
  p.points.row(points - 1) = to.transpose();
  return p;
}

std::vector<std::vector<double>> BoxAxes(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                         const Eigen::VectorXd& to, const Eigen::VectorXd& lower,
                                         const Eigen::VectorXd& upper, double margin, int nodes,
                                         const std::string& solver) {
  const geometry::Domain& d = metric.domain();
  std::vector<std::vector<double>> axes;
  const double spread = margin * (from - to).cwiseAbs().maxCoeff();
  for (int k = 0; k < metric.dimension(); ++k) {
    double lo, hi;
    if (lower.size()) {
      lo = lower[k];
      hi = upper[k];
    } else {
      lo = std::min(from[k], to[k]) - spread;
      hi = std::max(from[k], to[k]) + spread;
      // A closed finite bound is the box's edge; an open one is kept at a
      // distance (half the way from the nearest endpoint to the bound).
      if (std::isfinite(d.lower[k]))
        lo = d.open ? std::max(lo, 0.5 * (d.lower[k] + std::min(from[k], to[k]))) : d.lower[k];
      if (std::isfinite(d.upper[k]))
        hi = d.open ? std::min(hi, 0.5 * (d.upper[k] + std::max(from[k], to[k]))) : d.upper[k];
    }
    Require(lo < hi, solver + ": empty box on axis " + std::to_string(k));
    std::vector<double> a(static_cast<size_t>(nodes));
    for (int i = 0; i < nodes; ++i) a[static_cast<size_t>(i)] = (lo * (nodes - 1 - i) + hi * i) / (nodes - 1);
    axes.push_back(std::move(a));
  }
  return axes;
}

void SummarizeStages(SolverSummary* summary) {
  Require(!summary->stages.empty(), summary->solver + ": no stages to summarize");
  const SolverSummary& last = summary->stages.back();
  summary->termination = last.termination;
  summary->residual = last.residual;
  summary->tolerance = last.tolerance;
  summary->tolerance_met = last.tolerance_met;
  summary->regularization = last.regularization;
  summary->length_error = last.length_error;
  summary->length = last.length;
  summary->energy = last.energy;
  summary->path_points = last.path_points;
  summary->iterations = 0;
  for (const SolverSummary& stage : summary->stages) summary->iterations += stage.iterations;
}

GeodesicResult Finish(const geometry::Metric& metric, geometry::Path path, SolverSummary summary,
                      int64_t evaluations_at_start, const Stopwatch& clock, bool length_measured) {
  if (summary.termination == TerminationType::kConverged && !length_measured) {
    summary.length = geometry::Length(metric, path, summary.regularization);
    summary.energy = geometry::Energy(metric, path, summary.regularization);
  }
  summary.path_points = path.size();
  summary.interpolant = metric.interpolant();
  summary.metric_evaluations = metric.evaluations() - evaluations_at_start;
  summary.wall_ms = clock.ms();
  if (!summary.IsSolutionUsable()) throw SolveError(std::move(summary));
  return GeodesicResult{std::move(path), std::move(summary)};
}

}  // namespace internal
}  // namespace taskgeo::solvers
