#pragma once
// A curriculum evaluated exactly: an agent model (agent.h) driven through a
// schedule, its per-stage and cumulative regret, and the excess work the
// friction metric predicts for the same steps (the linear-response check).
//
// Predicted excess work (definitions §3, W = E / tau, discretised over the K stages):
//
//   W_k = Delta lambda_k^T g(lambda_{k-1}) Delta lambda_k,   Delta lambda_k = lambda_k - lambda_{k-1},
//   W   = sum_{k=1}^{K} W_k,
//
// g = (zeta + zeta^T) / 2 the friction metric (friction.h: exact or truncated
// at T) at the exact optimum of the previous stage, where the agent starts the
// step from. For a smooth schedule lambda(k / K), W = E / K + O(1 / K^2): W
// and the lag regret both fall like 1 / K, and their ratio tends to a
// constant (the linear-response regime); across the first-order line
// lambda_1 = lambda_2 > 0 (definitions §2) they do not.
#include <string>
#include <vector>

#include "taskgeo/curricula/agent.h"
#include "taskgeo/curricula/schedule.h"
#include "taskgeo/geometry/friction.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::curricula {

struct CurriculumOptions {
  AgentOptions agent;                  // model (default lag) and stage solver
  geometry::FrictionOptions friction;  // the metric of the prediction (default exact, T = infinity)
  double alpha = 0.2;                  // the temperature of every stage, > 0

  bool IsValid(std::string* why) const;
};

struct CurriculumStage {
  Eigen::VectorXd lambda;
  double regret = 0;             // theta*(lambda_k) - theta^{pi_k}(lambda_k)
  double cumulative_regret = 0;  // sum over stages 0..k
  double predicted = 0;          // W_k (0 at stage 0)
  double cumulative_predicted = 0;
};

struct CurriculumEvaluation {
  ScheduleKind schedule = ScheduleKind::kLinear;
  AgentModel model;
  geometry::FrictionMethod friction = geometry::FrictionMethod::kExact;
  int horizon = 0;  // T of a truncated friction
  std::vector<CurriculumStage> stages;
  double cumulative_regret = 0;
  double predicted_excess_work = 0;
  // cumulative_regret / predicted_excess_work (0 when nothing is predicted).
  double ratio = 0;
  double max_residual = 0;  // worst Bellman residual of the stage solves
  double wall_seconds = 0;

  std::string BriefReport() const;
  // Header stage,lambda_1..lambda_L,regret,cumulative_regret,predicted,cumulative_predicted.
  std::string ToCsv() const;
};

// Runs the agent through the schedule (stage 0 starts from the exact
// solution) and the prediction beside it. Throws taskgeo::Error on bad
// options, a schedule of the wrong dimension, or an unconverged stage solve.
CurriculumEvaluation EvaluateCurriculum(const mdp::Mdp& mdp, const Schedule& schedule,
                                        const CurriculumOptions& options = {});

}  // namespace taskgeo::curricula
