#include "taskgeo/curricula/schedule.h"

#include <sstream>

#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"

namespace taskgeo::curricula {

const SpellingTable<ScheduleKind>& Spellings(ScheduleKind) {
  static const SpellingTable<ScheduleKind> table{"schedule",
                                                 {{ScheduleKind::kLinear, "linear"},
                                                  {ScheduleKind::kGeodesic, "geodesic"},
                                                  {ScheduleKind::kLinearMetricSpeed, "linear-metric-speed"},
                                                  {ScheduleKind::kOptimal, "optimal"},
                                                  {ScheduleKind::kFile, "file"}}};
  return table;
}

std::vector<Eigen::VectorXd> Schedule::Lambdas() const {
  std::vector<Eigen::VectorXd> l;
  l.reserve(static_cast<size_t>(points.rows()));
  for (Eigen::Index k = 0; k < points.rows(); ++k) l.push_back(points.row(k).transpose());
  return l;
}

bool Schedule::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (points.rows() < 2 || points.cols() < 1)
    return fail("a schedule needs at least 2 points of dimension >= 1, got " + std::to_string(points.rows()) + " x " +
                std::to_string(points.cols()));
  for (Eigen::Index k = 0; k < points.rows(); ++k)
    if (!points.row(k).allFinite()) return fail("point " + std::to_string(k) + " is not finite");
  return true;
}

namespace {

// A schedule's (or its dense path's) points, count rows of dimension
// numbers, held twice on the way (path and schedule) and each placed by a
// few metric evaluations: estimated before they are allocated.
void RequirePointsFit(double count, double dimension, const std::string& what) {
  RequireResources(2 * count * dimension * 8.0, count * 1000.0, what);
}

}  // namespace

Schedule LinearSchedule(const Eigen::VectorXd& from, const Eigen::VectorXd& to, int stages) {
  Require(stages >= 1, "linear schedule: stages must be >= 1, got " + std::to_string(stages));
  RequirePointsFit(stages + 1.0, double(from.size()), "linear schedule: stages " + std::to_string(stages));
  Require(from.size() == to.size() && from.size() > 0 && from.allFinite() && to.allFinite(),
          "linear schedule: from and to must be finite points of one dimension");
  Schedule s;
  s.kind = ScheduleKind::kLinear;
  s.points.resize(stages + 1, from.size());
  for (int k = 0; k <= stages; ++k) s.points.row(k) = (from + (to - from) * (double(k) / stages)).transpose();
  return s;
}

Schedule ConstantSpeedSchedule(const geometry::Metric& metric, const geometry::Path& path, int stages,
                               ScheduleKind kind, double regularization) {
  Require(stages >= 1, "constant-speed schedule: stages must be >= 1, got " + std::to_string(stages));
  RequirePointsFit(stages + 1.0, metric.dimension(), "constant-speed schedule: stages " + std::to_string(stages));
  const geometry::Path p = geometry::ReparameterizeConstantSpeed(metric, path, stages + 1, regularization);
  Schedule s;
  s.kind = kind;
  s.points = p.points;
  // The resampling finds interior points by bisection; the ends are the path's own.
  s.points.row(0) = path.points.row(0);
  s.points.row(stages) = path.points.row(path.size() - 1);
  return s;
}

Schedule LinearMetricSpeedSchedule(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                   const Eigen::VectorXd& to, int stages, double regularization, int dense_points) {
  Require(dense_points >= 2,
          "linear-metric-speed schedule: dense_points must be >= 2, got " + std::to_string(dense_points));
  RequirePointsFit(dense_points, metric.dimension(),
                   "linear-metric-speed schedule: dense_points " + std::to_string(dense_points));
  RequirePointsFit(stages + 1.0, metric.dimension(), "linear-metric-speed schedule: stages " + std::to_string(stages));
  const geometry::Path line = geometry::StraightPath(from, to, dense_points, geometry::PathInterpolation::kLinear);
  return ConstantSpeedSchedule(metric, line, stages, ScheduleKind::kLinearMetricSpeed, regularization);
}

Schedule GeodesicSchedule(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                          int stages, const std::string& solver, const solvers::GeodesicOptions& options,
                          solvers::SolverSummary* summary, geometry::Path* path) {
  RequirePointsFit(stages + 1.0, metric.dimension(), "geodesic schedule: stages " + std::to_string(stages));
  const solvers::GeodesicResult r = solvers::MakeSolver(solver, options)->Solve(metric, from, to);
  if (summary) *summary = r.summary;
  if (path) *path = r.path;
  return ConstantSpeedSchedule(metric, r.path, stages, ScheduleKind::kGeodesic, r.summary.regularization);
}

Schedule ScheduleFromCsv(const std::string& text, int dimension, const std::string& source) {
  Require(dimension >= 1, source + ": dimension must be >= 1");
  std::istringstream in(text);
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream ss(l);
    std::string c;
    while (std::getline(ss, c, ',')) {
      const size_t b = c.find_first_not_of(" \t\r"), e = c.find_last_not_of(" \t\r");
      cells.push_back(b == std::string::npos ? "" : c.substr(b, e - b + 1));
    }
    return cells;
  };
  Require(static_cast<bool>(std::getline(in, line)),
          source + ": empty, expected a header with lambda_1..lambda_" + std::to_string(dimension));
  const std::vector<std::string> header = split(line);
  std::vector<size_t> column(static_cast<size_t>(dimension), header.size());
  for (int d = 0; d < dimension; ++d) {
    const std::string want = "lambda_" + std::to_string(d + 1);
    for (size_t c = 0; c < header.size(); ++c)
      if (header[c] == want) column[static_cast<size_t>(d)] = c;
    Require(column[static_cast<size_t>(d)] < header.size(),
            source + ": the header '" + line + "' has no column '" + want + "'");
  }
  std::vector<Eigen::VectorXd> rows;
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> cells = split(line);
    Eigen::VectorXd p(dimension);
    for (int d = 0; d < dimension; ++d) {
      const size_t c = column[static_cast<size_t>(d)];
      const std::string what = source + " line " + std::to_string(number) + " lambda_" + std::to_string(d + 1);
      Require(c < cells.size(), what + ": missing");
      p[d] = ParseFinite(cells[c], what);
    }
    rows.push_back(p);
  }
  Schedule s;
  s.kind = ScheduleKind::kFile;
  s.points.resize(static_cast<Eigen::Index>(rows.size()), dimension);
  for (size_t k = 0; k < rows.size(); ++k) s.points.row(static_cast<Eigen::Index>(k)) = rows[k].transpose();
  RequireValid(s, source);
  return s;
}

}  // namespace taskgeo::curricula
