#pragma once
// Temperature annealing on an exact tabular MDP (definitions §5): one reward r, the
// temperature lowered from alpha_0 to alpha_final in S stages, the agent's
// policy following by one of the relaxation models of curricula/agent.h, and
// regret counted in the task's own units (r - alpha log pi at the stage's
// alpha).
//
// With beta = 1/alpha the scaled optimal gain theta_s(beta) = beta theta*(1/beta)
// = max_pi E[beta r - log pi] is convex, theta_s' = E_rho*[r] and
//
//   theta_s''(beta) = E_rho*[ A_r(s,a)^2 ],   A_r = r + P h_r - E[r] - h_r(s),
//
// the policy-gradient theorem applied to d pi*/d beta = pi* A_r (h_r the
// differential value of r alone under pi*). For deterministic dynamics it is
// the two-sided reward autocovariance sum S2 (Boltzmann path measure).
// The one-stage-lag agent's regret of the step beta_{k-1} -> beta_k is then
//
//   c(beta_{k-1}, beta_k) = [theta_s(b) - theta_s(a) - (b - a) theta_s'(a)] / b,  a = beta_{k-1}, b = beta_k,
//
// which depends on the two values only: the regret-optimal schedule is a
// shortest path (OptimalLagSchedule).
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "taskgeo/curricula/agent.h"
#include "taskgeo/mdp/maxent.h"
#include "taskgeo/mdp/mdp.h"
#include "taskgeo/rl/temperature.h"

namespace taskgeo::rl {

// The exact 1-D thermodynamics of one reward at one beta.
struct TemperaturePoint {
  double beta = 0;
  double gain = 0;          // theta*(1/beta), task units
  double scaled_gain = 0;   // theta_s = beta theta*
  double reward_rate = 0;   // theta_s' = E_rho*[r]
  double entropy_rate = 0;  // -E_rho*[log pi*]
  double curvature = 0;     // theta_s'' = E_rho*[A_r^2]
  // With friction requested (else 0): the exact reward autocovariance sums
  // of geometry::IntegratedCorrelation, reward as the single feature.
  double friction = 0;   // zeta = sum_{t>=0} C_r(t)
  double variance = 0;   // C_r(0)
  double two_sided = 0;  // S2 = 2 zeta - C_r(0)
  double residual = 0;   // Bellman residual of the solve
  mdp::MaxEntSolution solution;
};
// warm_bias (may be empty) warm-starts the solve.
TemperaturePoint ExactTemperaturePoint(const mdp::Mdp& mdp, const Eigen::VectorXd& reward, double beta,
                                       const mdp::MaxEntOptions& solver, bool with_friction,
                                       const Eigen::VectorXd& warm_bias = {});

// The one-stage-lag regret of the step a -> b (the formula above).
double LagStepRegret(const TemperaturePoint& a, const TemperaturePoint& b);

struct OptimalLagScheduleOptions {
  // DP nodes between beta_0 and beta_final, spaced half uniformly in the
  // bregman metric's arc length sqrt(theta_s''/beta) d beta and half in log beta.
  int grid_points = 800;
  // Coarse points that place the grid (log-uniform exact evaluations).
  int placement_points = 33;
  bool refine = true;  // Newton on the stage values off the grid
  // Refinement stops when the Newton decrement -g.d (about twice the
  // remaining excess over the stationary point) satisfies
  //   -g.d <= refine_tolerance * F,   F = the cumulative lag regret,
  // or when no step decreases F any more while -g.d <= 1e-8 F (rounding
  // level of the gradient); throws otherwise or after refine_max_iterations.
  double refine_tolerance = 1e-12;
  int refine_max_iterations = 50;

  bool IsValid(std::string* why) const;
};

struct OptimalLagScheduleResult {
  std::vector<double> betas;  // S + 1 values, beta_0 .. beta_final
  double grid_regret = 0;     // the DP optimum on the grid (lag regret)
  double regret = 0;          // after refinement (lag regret, exact)
  int grid_points = 0;
  int newton_iterations = 0;
  double newton_decrement = 0;  // last -g.d
  int solves = 0;               // exact points evaluated
  std::string BriefReport() const;
};

// The S-step schedule from beta0 to beta_final of least cumulative lag
// regret: shortest path through S layers of grid nodes (any node to any
// node, staying allowed), then Newton on the S - 1 free values with the
// exact gradient (theta_s, theta_s', theta_s'' at the points) and a Hessian
// whose theta_s''' comes from differences of theta_s'' on the grid.
OptimalLagScheduleResult OptimalLagSchedule(const mdp::Mdp& mdp, const Eigen::VectorXd& reward, double beta0,
                                            double beta_final, int steps, const mdp::MaxEntOptions& solver,
                                            const OptimalLagScheduleOptions& options = {});

struct AnnealOptions {
  double alpha0 = 0.2;        // the paper's initial temperature
  double alpha_final = 0.02;  // where every schedule ends
  int steps = 100;            // S stages after stage 0
  // Any but const (which never reaches alpha_final). mew: the MEW scheduler,
  // speed eta calibrated to arrive in S steps; entropy-target: SAC's
  // controller (Adam on log alpha) with target H(pi*(alpha_final)), the
  // agent's own entropy rate as its input, and the learning rate with which
  // it first reaches alpha_final at stage S; optimal: OptimalLagSchedule.
  TemperatureSchedule schedule = TemperatureSchedule::kMew;
  // mew: the rule, its eps, and what drives it.
  MewConvention convention = MewConvention::kText;
  double eps = 1e-8;
  FrictionSource friction = FrictionSource::kExact;
  int64_t samples = 5000;  // sampled: N rewards per stage (the recency window)
  FrictionWindow window = FrictionWindow::kSokal;
  double sokal_c = 5.0;  // sampled, Sokal window: M >= c tau_int(M)
  uint64_t seed = 1;     // sampled: stage k uses seed + k, for every trial speed alike
  // mew (eta) and entropy-target (learning rate) are calibrated so that the
  // last stage lands on alpha_final: stop when
  //   |beta_S / beta_final - 1| <= calibration_tolerance
  // (or when the speed is pinned to 1e-13 relative where beta_S jumps), the
  // last stage is then set to alpha_final exactly; more than
  // calibration_max_iterations trials throw.
  double calibration_tolerance = 1e-12;
  int calibration_max_iterations = 200;
  OptimalLagScheduleOptions optimal;
  curricula::AgentModel agent;
  mdp::MaxEntOptions solver;

  bool IsValid(std::string* why) const;
};

struct AnnealResult {
  AnnealOptions options;
  std::vector<double> alphas;  // S + 1 stage temperatures
  curricula::AgentRun run;     // the agent's regret at every stage
  double cumulative_regret = 0;
  double final_alpha = 0;
  // mew: the calibrated eta; entropy-target: the calibrated learning rate.
  double speed = 0;
  double target_entropy = 0;  // entropy-target: H(pi*(alpha_final))
  int calibration_trials = 0;
  // beta_S / beta_final - 1 of the calibrated run before its last stage was
  // set to alpha_final: within calibration_tolerance for exact friction; with
  // sampled friction beta_S jumps with the noise, and the last step absorbs it.
  double calibration_mismatch = 0;
  std::vector<double> friction;         // mew: friction used at each step (S entries)
  std::vector<double> friction_stderr;  // mew, sampled: its standard error
  OptimalLagScheduleResult optimal;     // optimal: how it was found
  double wall_seconds = 0;
  std::string BriefReport() const;
};

// Builds the schedule and runs the agent along it. Throws taskgeo::Error on
// bad options, an unreachable calibration, or an unconverged solve.
AnnealResult RunAnnealing(const mdp::Mdp& mdp, const Eigen::VectorXd& reward, const AnnealOptions& options);

}  // namespace taskgeo::rl
