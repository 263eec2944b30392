#pragma once
// Newton (soft policy iteration) carried out in float128, for the points
// where double precision cannot resolve the solution: in a metastable chain
// the optimal policy is conditioned like the mixing time (~1e10 at
// lambda = (0.3, 0.3) in the grid world, far more at (0.9, 0.9)), and
// double-precision rounding of the policy alone, amplified by that factor,
// stalls the Bellman residual far above 1e-12.
#include <Eigen/Dense>

#include "taskgeo/mdp/mdp.h"

namespace taskgeo::mdp {

struct QuadPolish {
  Eigen::MatrixXd policy;  // the final Newton policy, rounded to double
  Eigen::VectorXd bias;    // h from float128, mu^T h = 0
  double gain = 0;         // theta from float128
  double residual = 0;     // Bellman residual evaluated in float128
  int iterations = 0;
  bool converged = false;
};

// Starts from `policy`; stops once the float128 residual <= tolerance
// (then one more Newton step) or after max_iterations.
QuadPolish PolishInQuad(const Mdp& mdp, const Eigen::VectorXd& reward, const Eigen::MatrixXd& policy, double alpha,
                        double tolerance, int max_iterations);

}  // namespace taskgeo::mdp
