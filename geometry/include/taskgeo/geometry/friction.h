#pragma once
// The friction tensor (definitions §2): with x = (s,a) the pair chain of the optimal
// policy, rho its stationary law and phi~ = phi - E_rho[phi],
//
//   C_ij(t)  = E_rho[ phi~_i(x_t) phi~_j(x_0) ],
//   zeta_ij  = beta sum_{t=0}^{T} C_ij(t)            (one-sided, paper Def. 1)
//   g        = (zeta + zeta^T) / 2                   (the metric)
//
// Three ways to the sum: exact (T = infinity, by state reduction on the state
// chain: cancellation-free, accurate in the metastable region), truncated at
// T (the paper's figure convention: power iteration for mu, T = 2000), and
// sampled (simulated trajectories of the optimal policy, FFT autocovariance).
#include <Eigen/Dense>
#include <cstdint>
#include <string>

#include "taskgeo/geometry/autocovariance.h"
#include "taskgeo/mdp/maxent.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::geometry {

enum class FrictionMethod { kExact, kTruncated, kSampled };
// Spellings: "exact", "truncated", "sampled" (alias "fft").
const SpellingTable<FrictionMethod>& Spellings(FrictionMethod);

struct FrictionOptions {
  FrictionMethod method = FrictionMethod::kExact;
  // kTruncated: the last lag T of the sum t = 0..T.
  int horizon = 2000;
  // kTruncated: mu by power iteration from the uniform distribution, as the
  // paper did, stopped when ||mu_{k+1} - mu_k||_1 <= power_tolerance or
  // after power_max_iterations; false uses the exact stationary law.
  bool power_iteration_stationary = true;
  double power_tolerance = 1e-14;
  int power_max_iterations = 100000;
  // kSampled: replicas independent trajectories of trajectory_length steps
  // from x_0 ~ rho; the estimate is their mean, its error their spread.
  int64_t trajectory_length = 100000;
  int replicas = 8;
  uint64_t seed = 1;
  LagSumOptions lags;

  bool IsValid(std::string* why) const;
};

struct FrictionTensor {
  FrictionMethod method = FrictionMethod::kExact;
  double beta = 0;
  Eigen::MatrixXd zeta;        // L x L
  Eigen::MatrixXd metric;      // (zeta + zeta^T) / 2
  Eigen::MatrixXd covariance;  // C(0) = Cov_rho(phi)
  // Achieved accuracy, relative to max |zeta_ij|:
  //   exact: (4 S eps + e) max_ij (sum_x rho |phi~_j g_i|) / max|zeta|, with
  //     4 S eps the rounding estimate of the double-precision sums and e the
  //     chain's precision_error (an extended-precision chain's measured
  //     error of its Poisson solutions; 0 for double)
  //   truncated: the power-iteration residual of mu times the horizon (the
  //     sum is of T + 1 terms each as good as mu), 0 with the exact mu
  //   sampled: max_ij standard_error_ij / max|zeta|
  double accuracy = 0;
  // Slowest time scale the features see: max |g| / max |phi~| for the
  // Poisson solution g (exact method; ~ the mixing time when metastable).
  double condition = 0;
  Eigen::MatrixXd standard_error;  // sampled: per entry; empty otherwise
  int lag_window = 0;              // sampled: lags summed (mean over replicas)

  std::string BriefReport() const;
};

// sum_t C(t) (no beta prefactor) for an arbitrary set of pair features
// (S*A x m) under a solved policy: the shared kernel of the friction tensor
// and of the 1-D temperature friction (definitions §5, features = the reward).
FrictionTensor IntegratedCorrelation(const mdp::Mdp& mdp, const mdp::MaxEntSolution& solution,
                                     const Eigen::MatrixXd& pair_features, const FrictionOptions& options = {});

// The friction tensor of the MDP's own features at a solved lambda:
// beta * IntegratedCorrelation(phi).
FrictionTensor ComputeFriction(const mdp::Mdp& mdp, const mdp::MaxEntSolution& solution,
                               const FrictionOptions& options = {});

}  // namespace taskgeo::geometry
