#pragma once
// The MaxEnt solution where double precision cannot hold it: soft policy
// iteration (Newton) with the policy carried as log-probabilities, and the
// chain, its stationary law and every Poisson solve in MPFR, by the sparse
// cancellation-free state reduction (sparse_state_reduction.h).
//
// Why MPFR and not float128 or a log-space double: on the ridge
// lambda_1 = lambda_2 of an N x N grid world the optimal chain mixes in
// tau ~ 10^(1.1 N) steps, and the optimal policy is conditioned like tau:
// a rounding error eps in any well's local gain moves the bias between the
// wells by ~ eps tau, and the well weights (hence zeta) by ~ eps tau / alpha
// relative. Log-space double or long double (eps ~ 1e-16, 1e-19) and
// float128 (1e-34) resolve tau up to about 1e4, 1e7 and 1e22 for a 1e-12
// result: side ~20 at best. The side-100 ridge (tau ~ 1e110) needs ~130
// digits, so the precision is chosen from a ladder (40, 80, 160, 320 decimal
// digits) by the residual each reaches, and the answer is checked by the
// next precision up (docs/definitions.md, "exact friction on the ridge").
#include <Eigen/Dense>

#include "taskgeo/mdp/maxent.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::mdp {

// Throws taskgeo::Error when no precision of the ladder converges within
// the options' iteration budget; the message says how far each got.
MaxEntSolution SolveMaxEntExtended(const Mdp& mdp, const Eigen::VectorXd& reward, const MaxEntOptions& options);

}  // namespace taskgeo::mdp
