#pragma once
// Pieces every solver shares: timing, filling the summary's path
// functionals, and the rule that an unconverged solve throws.
#include <chrono>
#include <string>
#include <vector>

#include "taskgeo/solvers/geodesic_solver.h"

namespace taskgeo::solvers::internal {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

// Checks the endpoints (dimension, domain) and, if given, the initial path.
void CheckProblem(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                  const geometry::Path* initial, const std::string& solver);

// An initial path for a solver that needs `points` samples: the given one
// resampled at constant metric speed, or the straight line.
geometry::Path StartingPath(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                            const geometry::Path* initial, int points, double regularization);

// Equally spaced axes of `nodes` nodes each over a box: [lower, upper] where
// given, else the endpoints' range widened by margin times their largest
// separation on either side, clipped to a closed finite bound of the
// domain and kept half way from an open one. Throws (naming `solver`) on
// an empty box.
std::vector<std::vector<double>> BoxAxes(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                         const Eigen::VectorXd& to, const Eigen::VectorXd& lower,
                                         const Eigen::VectorXd& upper, double margin, int nodes,
                                         const std::string& solver);

// A summary made of stages (auto's, relax's refinement levels): the last
// stage's outcome (termination, residual, tolerance, eps, length error,
// length, energy, points) and the stages' iterations summed.
void SummarizeStages(SolverSummary* summary);

// Fills length and energy (by quadrature of the path, unless the solver
// has measured them: length_measured), path size, evaluations and wall
// time, then throws SolveError (the summary, what() its brief report) unless
// the solve converged.
GeodesicResult Finish(const geometry::Metric& metric, geometry::Path path, SolverSummary summary,
                      int64_t evaluations_at_start, const Stopwatch& clock, bool length_measured = false);

}  // namespace taskgeo::solvers::internal
