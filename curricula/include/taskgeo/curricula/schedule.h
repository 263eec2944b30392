#pragma once
// Curricula through reward-parameter space (definitions §4): a K-stage schedule is
// the sequence lambda_0..lambda_K (K + 1 points; stage 0 is where the agent
// starts, solved exactly). Ways to make one:
//   linear               the straight line at constant Euclidean speed
//   geodesic             a geodesic solver's path, at constant metric speed
//   linear-metric-speed  the straight line at constant metric speed (separates
//                        "which path" from "how fast along it")
//   optimal              the regret-optimal schedule of the lag agent
//                        (optimal_schedule.h)
//   file                 a user's points from CSV
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "taskgeo/core/spellings.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/geometry/path.h"
#include "taskgeo/solvers/registry.h"

namespace taskgeo::curricula {

enum class ScheduleKind { kLinear, kGeodesic, kLinearMetricSpeed, kOptimal, kFile };
// Spellings: "linear", "geodesic", "linear-metric-speed", "optimal", "file".
const SpellingTable<ScheduleKind>& Spellings(ScheduleKind);
using taskgeo::ToString;

struct Schedule {
  ScheduleKind kind = ScheduleKind::kLinear;
  Eigen::MatrixXd points;  // (K + 1) x L: row k is lambda_k

  int stages() const { return static_cast<int>(points.rows()) - 1; }
  int dimension() const { return static_cast<int>(points.cols()); }
  std::vector<Eigen::VectorXd> Lambdas() const;
  // At least two finite points.
  bool IsValid(std::string* why) const;
};

// lambda_k = from + (k / K) (to - from).
Schedule LinearSchedule(const Eigen::VectorXd& from, const Eigen::VectorXd& to, int stages);

// K + 1 points of `path` equally spaced in metric length (g + regularization I):
// each stage then costs the same Delta lambda^T g Delta lambda to first order.
Schedule ConstantSpeedSchedule(const geometry::Metric& metric, const geometry::Path& path, int stages,
                               ScheduleKind kind, double regularization = 0);

// The straight line at constant metric speed. The line is sampled densely
// (dense_points, polyline) before the reparameterisation, so that a
// one-cell-wide wall of a sampled metric is integrated, not stepped over.
Schedule LinearMetricSpeedSchedule(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                   const Eigen::VectorXd& to, int stages, double regularization = 0,
                                   int dense_points = 4001);

// The geodesic of solver `solver` (registry.h) from -> to, at constant
// metric speed; the solver's summary is returned through `summary`.
Schedule GeodesicSchedule(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                          int stages, const std::string& solver, const solvers::GeodesicOptions& options,
                          solvers::SolverSummary* summary = nullptr, geometry::Path* path = nullptr);

// CSV with a header naming columns lambda_1..lambda_L (any other columns,
// such as t, stage or regret, are ignored; the run CSV of regret.h and the
// path CSV of path.h both qualify); one row per point, K + 1 >= 2 rows.
// Throws taskgeo::Error naming the source, line and bad value.
Schedule ScheduleFromCsv(const std::string& text, int dimension, const std::string& source = "schedule CSV");

}  // namespace taskgeo::curricula
