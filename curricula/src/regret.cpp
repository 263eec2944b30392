#include "taskgeo/curricula/regret.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "taskgeo/core/error.h"
#include "taskgeo/core/resources.h"

namespace taskgeo::curricula {

bool CurriculumOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(std::isfinite(alpha) && alpha > 0)) return fail("alpha must be finite and > 0, got " + std::to_string(alpha));
  if (friction.method == geometry::FrictionMethod::kSampled)
    return fail("the predicted excess work needs an exact or truncated friction, not sampled");
  return agent.IsValid(why) && friction.IsValid(why);
}

std::string CurriculumEvaluation::BriefReport() const {
  std::ostringstream s;
  s.precision(8);
  s << ToString(schedule) << " schedule, " << (stages.empty() ? 0 : stages.size() - 1) << " stages, agent "
    << ToString(model) << ": cumulative regret " << cumulative_regret << ", predicted excess work "
    << predicted_excess_work << " (" << geometry::ToString(friction);
  if (friction == geometry::FrictionMethod::kTruncated) s << " T = " << horizon;
  s << "), ratio " << ratio << ", worst residual " << max_residual << ", " << wall_seconds << " s";
  return s.str();
}

std::string CurriculumEvaluation::ToCsv() const {
  std::string out = "stage";
  const int L = stages.empty() ? 0 : static_cast<int>(stages[0].lambda.size());
  for (int d = 0; d < L; ++d) out += ",lambda_" + std::to_string(d + 1);
  out += ",regret,cumulative_regret,predicted,cumulative_predicted\n";
  char buf[64];
  for (size_t k = 0; k < stages.size(); ++k) {
    const CurriculumStage& st = stages[k];
    out += std::to_string(k);
    auto put = [&](double v) {
      std::snprintf(buf, sizeof buf, ",%.17g", v);
      out += buf;
    };
    for (int d = 0; d < L; ++d) put(st.lambda[d]);
    put(st.regret);
    put(st.cumulative_regret);
    put(st.predicted);
    put(st.cumulative_predicted);
    out += "\n";
  }
  return out;
}

CurriculumEvaluation EvaluateCurriculum(const mdp::Mdp& mdp, const Schedule& schedule,
                                        const CurriculumOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  RequireValid(options, "curriculum options");
  RequireValid(schedule, "curriculum schedule");
  // Every stage solves the MDP and keeps its outcome (the CLI's --stages estimate).
  const double K = schedule.stages(), pairs = mdp.num_pairs();
  RequireResources(K * (2.0 * mdp.num_features() + 8 + pairs) * 8.0, K * pairs * 1000,
                   "curriculum: a schedule of " + std::to_string(schedule.stages()) + " stages");
  Require(schedule.dimension() == mdp.num_features(), "curriculum: the schedule has dimension " +
                                                          std::to_string(schedule.dimension()) + ", the MDP " +
                                                          std::to_string(mdp.num_features()) + " features");
  const std::vector<Eigen::VectorXd> lambdas = schedule.Lambdas();
  AgentOptions ao = options.agent;
  ao.keep_solutions = true;  // the prediction needs each stage's optimum
  const AgentRun run = RunAgent(mdp, LambdaStages(mdp, lambdas, options.alpha), ao);

  CurriculumEvaluation ev;
  ev.schedule = schedule.kind;
  ev.model = options.agent.model;
  ev.friction = options.friction.method;
  ev.horizon = options.friction.method == geometry::FrictionMethod::kTruncated ? options.friction.horizon : 0;
  ev.max_residual = run.max_residual;
  ev.stages.resize(lambdas.size());
  for (size_t k = 0; k < lambdas.size(); ++k) {
    CurriculumStage& st = ev.stages[k];
    st.lambda = lambdas[k];
    st.regret = run.stages[k].regret;
    ev.cumulative_regret += st.regret;
    st.cumulative_regret = ev.cumulative_regret;
    if (k > 0) {
      const Eigen::VectorXd step = lambdas[k] - lambdas[k - 1];
      if (step.squaredNorm() > 0) {
        const geometry::FrictionTensor z = geometry::ComputeFriction(mdp, run.optimal[k - 1], options.friction);
        st.predicted = step.dot(z.metric * step);
      }
    }
    ev.predicted_excess_work += st.predicted;
    st.cumulative_predicted = ev.predicted_excess_work;
  }
  ev.ratio = ev.predicted_excess_work > 0 ? ev.cumulative_regret / ev.predicted_excess_work : 0.0;
  ev.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return ev;
}

}  // namespace taskgeo::curricula
