#include "taskgeo/solvers/pipeline.h"

#include <limits>
#include <sstream>

#include "common.h"
#include "taskgeo/core/error.h"

namespace taskgeo::solvers {

bool PipelineOptions::IsValid(std::string* why) const {
  if (polish_max_condition >= 1) return true;
  if (why) *why = "polish_max_condition must be >= 1";
  return false;
}

namespace {

// The largest condition number of g + eps I at the path's points.
double LargestCondition(const geometry::Metric& metric, const geometry::Path& path, double eps) {
  double largest = 1;
  for (int k = 0; k < path.size(); ++k) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(
        geometry::Regularized(metric.G(path.points.row(k).transpose()), eps), Eigen::EigenvaluesOnly);
    const Eigen::VectorXd& e = eig.eigenvalues();
    largest = std::max(largest, e[0] > 0 ? e[e.size() - 1] / e[0] : std::numeric_limits<double>::infinity());
  }
  return largest;
}

}  // namespace

PipelineSolver::PipelineSolver(LatticeOptions lattice, RelaxationOptions relaxation, ShootingOptions shooting,
                               PipelineOptions options)
    : lattice_(std::move(lattice)),
      relaxation_(std::move(relaxation)),
      shooting_(std::move(shooting)),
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
  const double condition = options_.polish ? LargestCondition(metric, result.path, result.summary.regularization) : 0;
  if (options_.polish && condition > options_.polish_max_condition) {
    std::ostringstream m;
    m.precision(3);
    m << "relaxation result; shooting polish skipped: g + eps I has condition " << condition << " on the path (> "
      << options_.polish_max_condition
      << "), the geodesic equation is singular there and geodesics need not be unique: this is the local"
         " minimum next to "
      << (route.path.size() > 0 ? "the lattice route (a finer lattice may lead to a shorter one)" : "the given start");
    note = m.str();
  } else if (options_.polish) {
    try {
      GeodesicResult polished = shooting_.Solve(metric, from, to, &result.path);
      s.stages.push_back(polished.summary);
      result = std::move(polished);
      note = "shooting polish of the relaxation";
    } catch (const Error& e) {
      note = std::string("relaxation result; the shooting polish did not converge: ") + e.what();
    }
  }
  internal::SummarizeStages(&s);
  s.message = note;
  return internal::Finish(metric, std::move(result.path), std::move(s), evaluations, clock);
}

}  // namespace taskgeo::solvers
