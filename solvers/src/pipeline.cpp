#include "taskgeo/solvers/pipeline.h"

#include <limits>
#include <sstream>

#include "common.h"
#include "taskgeo/core/error.h"

namespace taskgeo::solvers {

bool PipelineOptions::IsValid(std::string* why) const {
  if (route != "eikonal" && route != "lattice") {
    if (why) *why = "route must be eikonal or lattice, got '" + route + "'";
    return false;
  }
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
                               PipelineOptions options, EikonalOptions eikonal)
    : lattice_(std::move(lattice)),
      eikonal_(std::move(eikonal)),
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
  std::string start = "the given start";
  const int D = metric.dimension();
  if (!initial && (D == 2 || D == 3)) {
    bool eikonal = options_.route == "eikonal";
    std::string fallback;
    // An eikonal route that cannot be backtracked (a degenerate metric's map
    // may have no descent to the source) gives way to the lattice's.
    if (eikonal && !solvers::Solve(eikonal_, metric, from, to, &route).IsSolutionUsable()) {
      fallback = "; the eikonal route failed: " + route.summary.message;
      eikonal = false;
    }
    if (!eikonal) route = lattice_.Solve(metric, from, to);
    s.stages.push_back(route.summary);
    initial = &route.path;
    std::ostringstream m;
    m.precision(10);
    m << (eikonal ? "the eikonal map's route (map length " : "the lattice route (lattice length ")
      << route.summary.length << fallback << ")";
    start = m.str();
  } else if (!initial) {
    start = "the straight line (no global route beyond 3-D)";
  }
  GeodesicResult result = relaxation_.Solve(metric, from, to, initial);
  s.stages.push_back(result.summary);
  std::ostringstream relaxed;
  relaxed.precision(10);
  relaxed << "relaxation of " << start << " (relaxed length " << result.summary.length << ")";
  std::string note = relaxed.str();
  const double condition = options_.polish ? LargestCondition(metric, result.path, result.summary.regularization) : 0;
  if (options_.polish && condition > options_.polish_max_condition) {
    std::ostringstream m;
    m.precision(3);
    m << note << "; shooting polish skipped: g + eps I has condition " << condition << " on the path (> "
      << options_.polish_max_condition
      << "), the geodesic equation is singular there and geodesics need not be unique: this is the local"
         " minimum next to the start";
    note = m.str();
  } else if (options_.polish) {
    try {
      GeodesicResult polished = shooting_.Solve(metric, from, to, &result.path);
      s.stages.push_back(polished.summary);
      std::ostringstream m;
      m.precision(10);
      m << note << ", polished by shooting (length " << polished.summary.length << ")";
      note = m.str();
      result = std::move(polished);
    } catch (const Error& e) {
      note += std::string("; the shooting polish did not converge: ") + e.what();
    }
  }
  internal::SummarizeStages(&s);
  s.message = note;
  return internal::Finish(metric, std::move(result.path), std::move(s), evaluations, clock);
}

}  // namespace taskgeo::solvers
