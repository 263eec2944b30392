#include "taskgeo/curricula/agent.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"

namespace taskgeo::curricula {

using mdp::MaxEntSolution;
using mdp::Mdp;

std::vector<Stage> LambdaStages(const Mdp& mdp, const std::vector<Eigen::VectorXd>& lambdas, double alpha) {
  std::vector<Stage> stages;
  stages.reserve(lambdas.size());
  for (const Eigen::VectorXd& l : lambdas) stages.push_back({mdp.Reward(l), alpha});
  return stages;
}

std::vector<Stage> TemperatureStages(const Eigen::VectorXd& reward, const std::vector<double>& alphas) {
  std::vector<Stage> stages;
  stages.reserve(alphas.size());
  for (double a : alphas) stages.push_back({reward, a});
  return stages;
}

const SpellingTable<AgentKind>& Spellings(AgentKind) {
  static const SpellingTable<AgentKind> table{
      "agent model", {{AgentKind::kLag, "lag"}, {AgentKind::kValueIteration, "vi"}, {AgentKind::kQAveraging, "q"}}};
  return table;
}

bool AgentModel::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (kind == AgentKind::kValueIteration && sweeps < 1)
    return fail("vi: the number of sweeps M must be >= 1, got " + std::to_string(sweeps));
  if (kind == AgentKind::kQAveraging && !(rate > 0 && rate <= 1))
    return fail("q: the rate eta must lie in (0, 1], got " + std::to_string(rate));
  return true;
}

std::string ToString(const AgentModel& model) {
  std::ostringstream s;
  s << ToString(model.kind);
  if (model.kind == AgentKind::kValueIteration) s << ":" << model.sweeps;
  if (model.kind == AgentKind::kQAveraging) s << ":" << model.rate;
  return s.str();
}

AgentModel AgentModelFromString(const std::string& text) {
  AgentModel m;
  const size_t colon = text.find(':');
  const std::string head = text.substr(0, colon), arg = colon == std::string::npos ? "" : text.substr(colon + 1);
  const std::string what = "agent model '" + text + "'";
  const std::vector<AgentKind> kinds = Values<AgentKind>();
  const auto kind = std::find_if(kinds.begin(), kinds.end(), [&](AgentKind k) { return ToString(k) == head; });
  // lag takes no argument, vi and q one each.
  if (kind == kinds.end() || (*kind == AgentKind::kLag ? colon != std::string::npos : arg.empty()))
    throw Error("unknown " + what + " (expected lag, vi:M or q:ETA)");
  m.kind = *kind;
  if (m.kind == AgentKind::kValueIteration) {
    const double M = ParseFinite(arg, what);
    Require(M == std::floor(M) && M >= 1 && M <= 1e9, what + ": M must be a whole number >= 1");
    m.sweeps = static_cast<int>(M);
  } else if (m.kind == AgentKind::kQAveraging) {
    m.rate = ParseFinite(arg, what);
  }
  RequireValid(m, what);
  return m;
}

bool AgentOptions::IsValid(std::string* why) const {
  if (!model.IsValid(why)) return false;
  mdp::MaxEntOptions s = solver;
  s.alpha = 1.0;  // each stage supplies its own
  return s.IsValid(why);
}

std::string AgentRun::BriefReport() const {
  std::ostringstream s;
  s.precision(10);
  s << "agent " << ToString(model) << ": " << stages.size() << " stages, cumulative regret " << cumulative_regret
    << ", worst stage residual " << max_residual << ", " << wall_seconds << " s";
  return s.str();
}

AgentTracker::AgentTracker(const Mdp& mdp, const AgentOptions& options) : mdp_(mdp), options_(options) {
  RequireValid(options, "agent options");
  run_.model = options.model;
}

const StageOutcome& AgentTracker::Advance(const Stage& st) {
  const auto start = std::chrono::steady_clock::now();
  const size_t k = run_.stages.size();
  Require(st.reward.size() == mdp_.num_pairs() && st.reward.allFinite(),
          "agent: stage " + std::to_string(k) +
              " needs a finite reward with S*A = " + std::to_string(mdp_.num_pairs()) + " entries");
  Require(std::isfinite(st.alpha) && st.alpha > 0,
          "agent: stage " + std::to_string(k) + " has temperature " + std::to_string(st.alpha) + ", not > 0");
  mdp::MaxEntOptions so = options_.solver;
  so.alpha = st.alpha;
  if (k > 0) so.initial_bias = previous_.bias;
  MaxEntSolution opt = mdp::SolveMaxEntForReward(mdp_, st.reward, so);
  run_.max_residual = std::max(run_.max_residual, opt.residual);
  const Eigen::VectorXd q_opt = st.reward + mdp::ExpectNext(mdp_, opt.bias);
  Eigen::MatrixXd pi;
  if (k == 0) {
    pi = opt.policy;
    h_ = opt.bias;
    q_ = q_opt;
  } else {
    switch (options_.model.kind) {
      case AgentKind::kLag:
        pi = previous_.policy;
        break;
      case AgentKind::kValueIteration:
        // The sweep commutes with constant shifts; removing the mean keeps
        // h bounded while it grows by about theta per sweep.
        for (int m = 0; m < options_.model.sweeps; ++m) {
          h_ = mdp::SoftMaxValue(mdp_, st.reward + mdp::ExpectNext(mdp_, h_), st.alpha);
          h_.array() -= h_.mean();
        }
        pi = mdp::SoftmaxPolicy(mdp_, st.reward + mdp::ExpectNext(mdp_, h_), st.alpha);
        break;
      case AgentKind::kQAveraging:
        q_ = (1.0 - options_.model.rate) * q_ + options_.model.rate * q_opt;
        pi = mdp::SoftmaxPolicy(mdp_, q_, st.alpha);
        break;
    }
  }
  const mdp::PolicyEvaluation ev = mdp::EvaluatePolicy(mdp_, st.reward, pi, st.alpha, options_.solver.chain);
  StageOutcome out;
  out.alpha = st.alpha;
  out.optimal_gain = opt.gain;
  out.agent_gain = ev.gain;
  out.regret = opt.gain - ev.gain;
  out.reward_rate = ev.reward_rate;
  out.entropy_rate = ev.entropy_rate;
  if (options_.keep_policies) out.policy = pi;
  run_.cumulative_regret += out.regret;
  run_.stages.push_back(std::move(out));
  if (options_.keep_solutions) run_.optimal.push_back(opt);
  previous_ = std::move(opt);
  elapsed_ += std::chrono::steady_clock::now() - start;
  run_.wall_seconds = std::chrono::duration<double>(elapsed_).count();
  return run_.stages.back();
}

AgentRun RunAgent(const Mdp& mdp, const std::vector<Stage>& stages, const AgentOptions& options) {
  Require(!stages.empty(), "agent: no stages");
  AgentTracker tracker(mdp, options);
  for (const Stage& st : stages) tracker.Advance(st);
  return tracker.run();
}

}  // namespace taskgeo::curricula
