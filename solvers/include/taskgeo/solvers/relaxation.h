#pragma once
// Path relaxation: the path as N points lambda_0..lambda_{N-1} (endpoints
// fixed) at times k / (N - 1), joined by straight segments, and the
// discrete energy of that polyline
//   E_N = (N - 1) sum_k int_0^1 d_k^T (g(lambda_k + s d_k) + eps I) d_k ds,  d_k = lambda_{k+1} - lambda_k,
// each integral by 2-point Gauss-Legendre on adaptively bisected pieces
// (so no segment can "jump" a wall narrower than itself, as it can under the
// midpoint rule: see discrete_energy.h), minimised in two stages:
//   1. Ceres (Levenberg-Marquardt, sparse normal Cholesky) on the
//      least-squares form r_kq = sqrt((N - 1) w_q) A(x_kq) d_k,
//      A = (g + eps I)^{1/2}, one block per quadrature node (the Jacobian is
//      analytic: dA from the Daleckii-Krein formula applied to dg). Robust
//      far from the solution, and all that smooth metrics need.
//   2. Once the path is near stationary (at the start already, or during
//      Ceres), or if Ceres stalls (the energy falling by less than
//      stall_decrease over stall_window iterations) or stops short of the
//      stationarity tolerance, Newton's method on the same E_N with
//      its full Hessian, Levenberg-damped. Near the solution Newton
//      converges quadratically while Levenberg-Marquardt's Gauss-Newton
//      model may only crawl: Gauss-Newton drops the residuals' own
//      curvature, which is what holds a path at a mountain pass of a ridge
//      (the grid world's sampled wall, definitions §2), where its
//      trust-region ratios fall to ~1e-6 (docs/solvers.md has the
//      iteration counts). d^2 g come from Metric::EvaluateSecond (forward
//      differences of dg, L more evaluations, unless a metric overrides it).
// The returned path is the cubic form through the points (path.h), whose
// length is O(h^4) accurate on a smooth metric, or the polyline where that
// is shorter (a cubic can overshoot into a sampled wall).
#include <string>

#include "taskgeo/solvers/geodesic_solver.h"

namespace taskgeo::solvers {

struct RelaxationOptions {
  int points = 129;               // N, endpoints included
  double regularization = 1e-14;  // eps of g + eps I (absolute)
  // Converged when the path is stationary: moving any one point by a mean
  // chord h = |to - from| / (N - 1) changes E_N to first order by at most
  //   max_k |dE_N/dlambda_k| h / E_N <= stationarity_tolerance
  // (components pressed against a domain bound excluded). This residual is
  // the summary's; either stage may meet it.
  double stationarity_tolerance = 1e-6;
  // Stage 1 stops on Ceres's function tolerance
  //   |E_N(i) - E_N(i+1)| / E_N(i) <= energy_tolerance,
  // its gradient tolerance max_k |dE_N/dlambda_k| <= gradient_tolerance * E_N,
  // its parameter tolerance |step| <= 1e-14 (|lambda| + 1e-14), after
  // max_iterations, or (when Newton is enabled) on a hand-over: the
  // stationarity residual (estimated from Ceres's max-norm gradient) is at
  // most newton_handover, or E_N fell by less than stall_decrease
  // (relative) over the last stall_window iterations. A start already
  // within newton_handover skips stage 1.
  double energy_tolerance = 1e-14;
  double gradient_tolerance = 1e-12;
  int max_iterations = 500;
  double newton_handover = 1e-4;
  int stall_window = 1;
  double stall_decrease = 1e-3;
  // Stage 2: at most newton_iterations Newton steps (d^2 g from
  // Metric::EvaluateSecond); 0 leaves the solve to Ceres alone. Once they
  // meet the tolerance, up to polish_steps more aim at 1e-3 of it, kept if
  // they lower the residual: the length error of a path at stationarity r
  // can be ~N^3 r^2 (the soft modes of sliding points), so the tolerance
  // alone would leave 3.7e-7 on a flat metric at N = 129.
  int newton_iterations = 100;
  int polish_steps = 2;
  // Each segment's integral: 2-point Gauss-Legendre on pieces of the
  // segment, a piece of width w (segment = 1) bisected while its halves
  // change it by more than quadrature_tolerance * w * (the segment's
  // integral + the mean segment's), at most max_quadrature_depth times
  // (chosen once for Ceres; for Newton, again whenever the rules in use are
  // off by more than 1e-6 of E_N at an accepted point).
  double quadrature_tolerance = 1e-8;
  int max_quadrature_depth = 8;
  // Refinement to a length accuracy (0: off). The solve is repeated with
  // 2N - 1, 4N - 3, ... points, each level started from the one before
  // (so that all follow one local minimum) and held to a stationarity
  // tolerance shrunk by ((points - 1) / (N - 1))^2 (the residual of a given
  // continuum force shrinks so with N: without it a finer level passed
  // without moving). The error left is estimated from the last two relative
  // changes of the length, d_(k-1) and d_k, as d_k q / (1 - q) with q =
  // max(1/4, d_k / d_(k-1)) (Richardson's d_k / 3 at second order; more
  // where the levels converge slower); the refinement stops once that is at
  // most length_tolerance. The summary's length_error holds it and its
  // stages the levels. Not met within max_points (>= 4 points - 3), or a
  // level that does not converge: throws. On the grid world's sampled field
  // the minimum keeps sliding as N grows (docs/solvers.md): 1e-4 is met
  // there, 1e-5 is refused.
  double length_tolerance = 0;
  int max_points = 8193;
  // Initial path when none is given: the straight line.
  bool IsValid(std::string* why) const;
};

class RelaxationSolver : public GeodesicSolver {
 public:
  explicit RelaxationSolver(RelaxationOptions options = {});
  std::string name() const override { return "relax"; }
  GeodesicResult Solve(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                       const geometry::Path* initial = nullptr) const override;
  const RelaxationOptions& options() const { return options_; }

 private:
  RelaxationOptions options_;
};

}  // namespace taskgeo::solvers
