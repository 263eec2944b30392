#pragma once
// Spectral path: lambda(t) = from + t (to - from) + t (1 - t) sum_{m<M} c_m T_m(2t - 1)
// (Chebyshev polynomials T_m; the factor t (1 - t) pins the endpoints), and
// the energy E(c) = int_0^1 lambda'^T (g + eps I) lambda' dt by Gauss-Legendre
// quadrature, minimised over the coefficients by NLopt (L-BFGS, then SLSQP
// where L-BFGS stalls, by default)
// with the analytic gradient
//   dE/dc_{m,i} = int [2 (g lambda')_i b_m' + (lambda'^T d_i g lambda') b_m] dt.
// For a smooth metric the error falls faster than any power of M; a field
// interpolated with C1 patches limits it to an algebraic rate.
#include <string>

#include "taskgeo/solvers/geodesic_solver.h"

namespace taskgeo::solvers {

struct SpectralOptions {
  int terms = 24;            // M Chebyshev terms per coordinate
  int quadrature_nodes = 0;  // Gauss-Legendre nodes; 0: 2 M + 16
  // "auto", or an NLopt gradient algorithm name (LD_LBFGS, LD_MMA, LD_SLSQP,
  // ...). auto: LD_LBFGS, then LD_SLSQP from where it stopped if that was
  // short of stationarity; the message names both.
  std::string algorithm = "auto";
  // Converged when NLopt stops (on its relative energy tolerance
  //   |E_i - E_{i+1}| <= energy_tolerance |E_i|,
  // on x_tol_rel = 1e-12 or on round-off) at a stationary point:
  //   max |dE/dc| <= gradient_tolerance * E   (the summary's residual).
  // 1e-7: the energy is quadratic there, so it is within ~1e-14 of the
  // minimum; a tighter bound hits the rounding of E itself (warped flat,
  // 16 terms: the length exact to 7e-15 at a relative gradient of 1.2e-8).
  double energy_tolerance = 1e-15;
  double gradient_tolerance = 1e-7;
  int max_evaluations = 20000;  // objective evaluations per NLopt run
  // NLopt runs started again from where the last stopped on its own
  // tolerances above the gradient tolerance, while the energy still falls.
  int restarts = 4;
  int output_points = 129;
  double regularization = 1e-14;  // eps of g + eps I (absolute)
  bool IsValid(std::string* why) const;
};

class SpectralSolver : public GeodesicSolver {
 public:
  explicit SpectralSolver(SpectralOptions options = {});
  std::string name() const override { return "spectral"; }
  GeodesicResult Solve(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                       const geometry::Path* initial = nullptr) const override;
  const SpectralOptions& options() const { return options_; }

 private:
  SpectralOptions options_;
};

}  // namespace taskgeo::solvers
