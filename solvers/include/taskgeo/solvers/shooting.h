#pragma once
// Shooting: the geodesic equation as a first-order ODE in y = (lambda, v),
//   lambda' = v,   v'^k = -Gamma^k_ij(lambda) v^i v^j    (Gamma of g + eps I),
// integrated over t in [0, 1] by SUNDIALS CVODES, and the boundary-value
// problem lambda(1) = to solved by SUNDIALS KINSOL (Newton with line
// search; its Jacobian from CVODES forward sensitivities dy(t)/dy(t_j)).
// Multiple shooting (segments > 1) splits [0, 1] into equal segments whose
// initial states are unknowns too, tied by continuity: each integration is
// shorter, so a long or stiff path's sensitivities stay bounded.
// The sensitivity equations s' = (df/dy) s use the exact dv'/dv = -2 Gamma v
// and a central difference of v' along s_lambda (the metric interface has
// no second derivatives): they steer Newton only; the boundary residual,
// hence convergence, is computed from the ODE itself.
// Start: the initial path's points and velocities at t_j, else the straight
// line's, both at constant metric speed (a geodesic's speed is constant; a
// uniform Euclidean speed on a curved metric gives every segment a wrong
// start velocity, and multiple shooting's first Newton step then left the
// half-plane).
#include <string>

#include "taskgeo/solvers/geodesic_solver.h"

namespace taskgeo::solvers {

enum class OdeMethod { kAdams, kBdf };  // CVODES linear multistep family
std::string ToString(OdeMethod method);
OdeMethod OdeMethodFromString(const std::string& name);

struct ShootingOptions {
  int segments = 1;
  OdeMethod method = OdeMethod::kAdams;
  // CVODES's local error test per step: |e_i| <= rtol |y_i| + atol.
  double relative_tolerance = 1e-12;
  double absolute_tolerance = 1e-14;
  long max_steps = 20000;  // CVODES steps per segment
  // Converged when the boundary and continuity mismatch
  //   max_i |F_i| <= boundary_tolerance * max(1, max_k |to_k - from_k|),
  // F = (y_j(t_{j+1}) - y_{j+1})_{j < M-1} and lambda_{M-1}(1) - to.
  double boundary_tolerance = 1e-10;
  int max_newton_iterations = 30;
  double sensitivity_step = 1e-7;  // relative step of the directional difference
  int output_points = 129;         // samples of the returned path
  double regularization = 1e-14;   // eps of g + eps I (absolute)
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
