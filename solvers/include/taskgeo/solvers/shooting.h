#pragma once
// Shooting: the geodesic equation as a first-order ODE in y = (lambda, v),
//   lambda' = v,   v' = a = -(g + eps I)^{-1} c,   c_l = (d_i g)_lj v^i v^j - 1/2 v^T (d_l g) v,
// integrated over t in [0, 1] by SUNDIALS (ARKODE's explicit Runge-Kutta by
// default, CVODES's Adams or BDF on request), and the boundary-value
// problem lambda(1) = to solved by Newton's method with backtracking on the
// shooting map (its Jacobian from the variational equations: integrated with
// the state by ARKODE, as forward sensitivities by CVODES).
// Multiple shooting (segments > 1) splits [0, 1] into equal segments whose
// initial states are unknowns too, tied by continuity: each integration is
// shorter, so a long or stiff path's sensitivities stay bounded.
//
// Variational equations: s' = (df/dy) s with the analytic
//   da/dlambda_m = -(g + eps I)^{-1} (dc/dlambda_m + d_m g a),   da/dv = -(g + eps I)^{-1} dc/dv,
// from d^2 g (Metric::EvaluateSecond: closed forms, the sampled field's
// spline, or differences of dg for the exact MDP metric). The same df/dy is
// CVODES's Newton Jacobian.
// Why ERK by default (docs/solvers.md, bench/shooting_vs_scipy.py): every
// Newton iterate integrates each segment afresh, and a multistep method
// restarts at order 1 there, so most of CVODES's steps were its order
// ramp-up; a one-step method starts at full order.
//
// Globalisation (why the straight line was not enough, docs/solvers.md):
//   - a trial whose trajectory leaves the domain (or where the metric fails)
//     is a rejected step: Newton halves it, it never fails the solve;
//   - if even the start's trajectory leaves the domain, its velocities are
//     halved until it stays inside (at v = 0 it stays at `from`);
//   - each Newton step must decrease |F|_2 (Armijo, 1e-4), else it is halved.
// Start: the initial path's points and velocities at t_j (at constant metric
// speed, as a geodesic's is), else for single shooting the velocity of the
// geodesic's second-order expansion about its midpoint (shooting.cpp,
// StartVelocity).
// Inexact Newton: early iterates are integrated at a looser rtol (and by
// ERK at order <= 5), convergence is declared only at the options' rtol;
// that last integration also samples the returned path.
// Length and energy: along the solution v^T (g + eps I) v is conserved, so
// L = |v(0)|_g and E = L^2; the summary's message gives the drift of the
// speed between t = 0 and 1, the integration's own accuracy check.
#include <string>

#include "taskgeo/solvers/geodesic_solver.h"

namespace taskgeo::solvers {

// erk: ARKODE's explicit Runge-Kutta (ERKStep); adams, bdf: CVODES's linear multistep families.
enum class OdeMethod { kErk, kAdams, kBdf };
std::string ToString(OdeMethod method);
OdeMethod OdeMethodFromString(const std::string& name);

struct ShootingOptions {
  int segments = 1;
  OdeMethod method = OdeMethod::kErk;
  // The local error test per step on the state y (not the sensitivities):
  //   |e_i| <= rtol |y_i| + atol.
  // With erk, 1e-10 keeps the global error of lambda(1) below the boundary
  // tolerance on the closed forms and the sampled fields (at 1e-9 Newton
  // stalled at a 4e-10 residual floor on a spline field, tighter costs
  // steps, not accuracy of the returned 129-sample path, whose own
  // quadrature floor is ~3e-10). A multistep method's global error runs
  // some 10x its local one: with adams or bdf set 1e-11 (and atol 1e-13).
  double relative_tolerance = 1e-10;
  double absolute_tolerance = 1e-12;
  long max_steps = 20000;  // integrator steps per segment
  // The integrator's largest order (ERK tables of order 3, 4, 5, 6, 8;
  // Adams 1..12, BDF 1..5); 0: automatic,
  // smoothness + 2 of the metric (Metric::smoothness(): g in C^k makes the
  // acceleration C^{k-1}, and a higher-order method misjudges its local
  // error where the derivatives jump, at the cell edges of a sampled field:
  // with order 12 the Newton iteration stalled at a 1-6e-10 residual floor
  // on the monotone C1 fields of docs/solvers.md, and the spline field took
  // 2-3x more steps than with order 4), capped at the method's own.
  int max_order = 0;
  // Converged when the boundary and continuity mismatch
  //   max_i |F_i| <= boundary_tolerance * max(1, max_k |to_k - from_k|),
  // F = (y_j(t_{j+1}) - y_{j+1})_{j < M-1} and lambda_{M-1}(1) - to.
  double boundary_tolerance = 1e-10;
  int max_newton_iterations = 40;
  int max_step_halvings = 40;  // per Newton step (and for the start)
  // Metric evaluations for the whole solve; beyond it the solve fails
  // naming the budget (a stuck solve ends instead of hanging).
  int64_t max_evaluations = 5000000;
  int output_points = 129;        // samples of the returned path
  double regularization = 1e-14;  // eps of g + eps I (absolute)
  bool IsValid(std::string* why) const;
};

class ShootingSolver : public GeodesicSolver {
 public:
  explicit ShootingSolver(ShootingOptions options = {});
  std::string name() const override { return "shooting"; }
  GeodesicResult Solve(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                       const geometry::Path* initial = nullptr) const override;
  const ShootingOptions& options() const { return options_; }

 private:
  ShootingOptions options_;
};

}  // namespace taskgeo::solvers
