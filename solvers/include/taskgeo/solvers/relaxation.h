#pragma once
// Path relaxation: the path as N points lambda_0..lambda_{N-1} (endpoints
// fixed) at times k / (N - 1), and the discrete energy
//   E_N = sum_k r_k^T r_k,   r_k = sqrt(N - 1) A(m_k) (lambda_{k+1} - lambda_k),
//   A = (g + eps I)^{1/2} (the symmetric square root), m_k the midpoint,
// minimised by Ceres (Levenberg-Marquardt, sparse normal Cholesky; the
// Jacobian is analytic: dA from the Daleckii-Krein formula applied to dg).
// The discrete Euler-Lagrange equations are a second-order discretisation
// of the geodesic equation at constant speed; the returned path is the
// cubic form through the points (path.h), whose length is O(h^4) accurate.
#include <string>

#include "taskgeo/solvers/geodesic_solver.h"

namespace taskgeo::solvers {

struct RelaxationOptions {
  int points = 129;               // N, endpoints included
  double regularization = 1e-14;  // eps of g + eps I (absolute)
  // Converged when Ceres stops on its function tolerance,
  //   |E_N(i) - E_N(i+1)| / E_N(i) <= energy_tolerance,
  // or on its gradient tolerance,
  //   max_k |dE_N/dlambda_k| <= gradient_tolerance * E_N,
  // (or on its parameter tolerance, |step| <= 1e-14 (|lambda| + 1e-14)).
  double energy_tolerance = 1e-14;
  double gradient_tolerance = 1e-12;
  // ... and then only if the path is stationary: moving any one point by a
  // mean chord h = |to - from| / (N - 1) changes E_N to first order by at most
  //   max_k |dE_N/dlambda_k| h / E_N <= stationarity_tolerance
  // (components pressed against a domain bound excluded). This residual is
  // the summary's.
  double stationarity_tolerance = 1e-6;
  int max_iterations = 500;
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
