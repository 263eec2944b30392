#include "taskgeo/solvers/pipeline.h"

#include "common.h"
#include "taskgeo/core/error.h"

namespace taskgeo::solvers {

bool PipelineOptions::IsValid(std::string*) const { return true; }

PipelineSolver::PipelineSolver(LatticeOptions lattice, RelaxationOptions relaxation, ShootingOptions shooting,
                               PipelineOptions options)
    : lattice_(std::move(lattice)), relaxation_(std::move(relaxation)), shooting_(std::move(shooting)),
      options_(options) {
  std::string why;
  Require(options_.IsValid(&why), "auto: " + why);
}

GeodesicResult PipelineSolver::Solve(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                     const Eigen::VectorXd& to, const geometry::Path* initial) const {
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  internal::CheckProblem(metric, from, to, initial, name());
  SolverSummary s;
  s.solver = name();
  GeodesicResult route;
  if (!initial) {
    route = lattice_.Solve(metric, from, to);
    s.stages.push_back(route.summary);
    initial = &route.path;
  }
  GeodesicResult result = relaxation_.Solve(metric, from, to, initial);
  s.stages.push_back(result.summary);
  std::string note = "relaxation result";
  if (options_.polish) {
    try {
      GeodesicResult polished = shooting_.Solve(metric, from, to, &result.path);
      s.stages.push_back(polished.summary);
      result = std::move(polished);
      note = "shooting polish of the relaxation";
    } catch (const Error& e) {
      note = std::string("relaxation result; the shooting polish did not converge: ") + e.what();
    }
  }
  const SolverSummary& last = result.summary;
  s.termination = last.termination;
  s.message = note;
  s.residual = last.residual;
  s.tolerance = last.tolerance;
  s.tolerance_met = last.tolerance_met;
  s.regularization = last.regularization;
  for (const SolverSummary& stage : s.stages) s.iterations += stage.iterations;
  return internal::Finish(metric, std::move(result.path), std::move(s), evaluations, clock);
}

}  // namespace taskgeo::solvers
