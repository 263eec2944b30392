#pragma once
// Agent relaxation models (definitions §4): how a learning agent's policy follows a
// sequence of tasks, and its exact regret on a tabular MDP.
//
// A stage is a task: a reward vector (one entry per pair) and a temperature.
// Lambda curricula (r_k = r0 + Phi lambda_k at a fixed alpha) and temperature
// annealing (a fixed reward at alpha_k) are both sequences of stages, so the
// same models serve both. At every stage
//
//   regret_k = theta*(stage k) - theta^{pi_k}(stage k) >= 0,
//
// theta^pi the exact gain of pi (mdp::EvaluatePolicy, entropy term at the
// stage's alpha, in the task's own reward units).
#include <Eigen/Dense>
#include <chrono>
#include <string>
#include <vector>

#include "taskgeo/core/spellings.h"
#include "taskgeo/mdp/maxent.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::curricula {

struct Stage {
  Eigen::VectorXd reward;  // S*A entries
  double alpha = 0.2;      // > 0
};

// Stages r0 + Phi lambda_k at one temperature.
std::vector<Stage> LambdaStages(const mdp::Mdp& mdp, const std::vector<Eigen::VectorXd>& lambdas, double alpha);
// One reward at temperatures alpha_k.
std::vector<Stage> TemperatureStages(const Eigen::VectorXd& reward, const std::vector<double>& alphas);

enum class AgentKind {
  kLag,             // "lag": pi_k = pi*(stage k-1), the one-stage lag
  kValueIteration,  // "vi:M": M soft value-iteration sweeps per stage on a kept bias h
  kQAveraging,      // "q:ETA": Q_agent <- (1 - eta) Q_agent + eta Q*(stage k)
};
// Spellings: "lag", "vi", "q" (AgentModel adds the argument).
const SpellingTable<AgentKind>& Spellings(AgentKind);
using taskgeo::ToString;

struct AgentModel {
  AgentKind kind = AgentKind::kLag;
  int sweeps = 1;     // vi: M >= 1
  double rate = 0.1;  // q: eta in (0, 1]

  bool IsValid(std::string* why) const;
};
// "lag", "vi:M", "q:ETA" (the CLI's spelling); throws taskgeo::Error naming the text.
std::string ToString(const AgentModel& model);
AgentModel AgentModelFromString(const std::string& text);

struct AgentOptions {
  AgentModel model;
  // The exact solver of every stage (its alpha is replaced by the stage's);
  // each solve is warm-started from the previous stage's bias.
  mdp::MaxEntOptions solver;
  bool keep_policies = false;   // fill StageOutcome::policy
  bool keep_solutions = false;  // fill AgentRun::optimal

  bool IsValid(std::string* why) const;
};

struct StageOutcome {
  double alpha = 0;
  double optimal_gain = 0;  // theta*(stage k)
  double agent_gain = 0;    // theta^{pi_k}(stage k)
  double regret = 0;        // optimal_gain - agent_gain
  double reward_rate = 0;   // of pi_k: E[r]
  double entropy_rate = 0;  // of pi_k: -E[log pi]
  Eigen::MatrixXd policy;   // pi_k (S x A) if kept
};

struct AgentRun {
  AgentModel model;
  std::vector<StageOutcome> stages;          // stage 0 starts from the exact solution: regret 0
  double cumulative_regret = 0;              // sum over all stages
  double max_residual = 0;                   // worst Bellman residual of the stage solves
  std::vector<mdp::MaxEntSolution> optimal;  // pi*(stage k), if kept
  double wall_seconds = 0;

  std::string BriefReport() const;
};

// The same, one stage at a time, for schedules that depend on what the agent
// did (a controller that reads the agent's entropy). Advance's first call is
// stage 0.
class AgentTracker {
 public:
  AgentTracker(const mdp::Mdp& mdp, const AgentOptions& options);
  const StageOutcome& Advance(const Stage& stage);
  const AgentRun& run() const { return run_; }

 private:
  const mdp::Mdp& mdp_;
  AgentOptions options_;
  AgentRun run_;
  Eigen::VectorXd h_, q_;  // the agent's kept bias (vi) or Q (q)
  mdp::MaxEntSolution previous_;
  std::chrono::steady_clock::duration elapsed_{};
};

// Runs the model through the stages. Throws taskgeo::Error on bad options or
// stages (naming the stage), or when a stage solve does not converge.
AgentRun RunAgent(const mdp::Mdp& mdp, const std::vector<Stage>& stages, const AgentOptions& options = {});

}  // namespace taskgeo::curricula
