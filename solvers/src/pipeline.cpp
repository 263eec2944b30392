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
  if (route_min_nodes != 0 && route_min_nodes < 2) {
    if (why) *why = "route_min_nodes must be 0 (the dimension's default) or >= 2";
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

// Each axis with fewer than min_nodes nodes has every cell split into k
// equal parts, k the least that reaches min_nodes.
std::vector<std::vector<double>> Subdivided(std::vector<std::vector<double>> axes, int min_nodes) {
  for (auto& a : axes) {
    const int cells = static_cast<int>(a.size()) - 1;
    if (cells < 1 || cells + 1 >= min_nodes) continue;
    const int k = (min_nodes - 1 + cells - 1) / cells;
    std::vector<double> fine;
    for (int c = 0; c < cells; ++c)
      for (int j = 0; j < k; ++j) fine.push_back(a[size_t(c)] + (a[size_t(c) + 1] - a[size_t(c)]) * j / k);
    fine.push_back(a.back());
    a = std::move(fine);
  }
  return axes;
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
    const int min_nodes = options_.route_min_nodes != 0 ? options_.route_min_nodes : (D == 2 ? 101 : 21);
    LatticeOptions lattice_options = lattice_.options();
    EikonalOptions eikonal_options = eikonal_.options();
    lattice_options.axes = Subdivided(lattice_options.axes, min_nodes);
    eikonal_options.map.axes = Subdivided(eikonal_options.map.axes, min_nodes);
    bool eikonal = options_.route == "eikonal";
    std::string fallback;
    // An eikonal route that cannot be backtracked (a degenerate metric's map
    // may have no descent to the source) gives way to the lattice's.
    if (eikonal && !solvers::Solve(EikonalSolver(eikonal_options), metric, from, to, &route).IsSolutionUsable()) {
      fallback = "; the eikonal route failed: " + route.summary.message;
      eikonal = false;
    }
    if (!eikonal) route = LatticeSolver(lattice_options).Solve(metric, from, to);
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
