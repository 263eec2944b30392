#include <cstdio>
#include <iostream>
#include <sstream>

#include "command.h"
#include "env_options.h"
#include "json_output.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/resources.h"
#include "taskgeo/rl/anneal.h"

namespace taskgeo::apps {
namespace {

struct AnnealCli {
  std::string lambda;  // empty: (1.0, 0.5) for two features, all ones otherwise
  double alpha0 = 0.2, alpha_final = 0.02;
  std::string schedule = "mew", convention = "text", agent = "lag", friction = "exact", window = "sokal";
  int steps = 100, grid_points = 800;
  int64_t samples = 5000;
  uint64_t seed = 1;
  double eps = 1e-8, sokal_c = 5.0;
  std::string out;
  bool json = false;
};

std::string Csv(const rl::AnnealResult& r) {
  std::ostringstream s;
  s.precision(17);
  s << "stage,alpha,beta,regret,cumulative_regret,optimal_gain,agent_gain,agent_entropy_rate,friction\n";
  double cumulative = 0;
  for (size_t k = 0; k < r.run.stages.size(); ++k) {
    const curricula::StageOutcome& o = r.run.stages[k];
    cumulative += o.regret;
    s << k << "," << o.alpha << "," << 1.0 / o.alpha << "," << o.regret << "," << cumulative << "," << o.optimal_gain
      << "," << o.agent_gain << "," << o.entropy_rate << ",";
    // The friction that set the step out of stage k (mew only).
    if (k < r.friction.size()) s << r.friction[k];
    s << "\n";
  }
  return s.str();
}

Registration anneal_command(
    {"anneal", "Temperature annealing on an exact tabular MDP: cumulative regret of a schedule",
     [](CLI::App& app) -> std::function<void()> {
       auto env = std::make_shared<EnvOptions>();
       auto o = std::make_shared<AnnealCli>();
       env->Add(app);
       app.remove_option(app.get_option("--alpha"));  // the temperature is what is scheduled
       app.add_option("--lambda", o->lambda,
                      "reward parameters r = r0 + Phi lambda (default 1.0,0.5 for two features)");
       app.add_option("--alpha0", o->alpha0, "initial temperature")->capture_default_str();
       app.add_option("--alpha-final", o->alpha_final, "final temperature (every schedule ends there)")
           ->capture_default_str();
       app.add_option("--schedule", o->schedule, rl::Names<rl::TemperatureSchedule>(rl::AnnealRuns))
           ->capture_default_str();
       app.add_option("--steps", o->steps, "S stages after stage 0")->capture_default_str();
       app.add_option("--agent", o->agent, "agent relaxation model: lag, vi:M or q:ETA")->capture_default_str();
       app.add_option("--convention", o->convention, "mew: " + rl::Names<rl::MewConvention>())->capture_default_str();
       app.add_option("--friction", o->friction,
                      "mew: " + rl::Names<rl::FrictionSource>() +
                          " (sampled: an FFT estimate from --samples rewards per stage)")
           ->capture_default_str();
       app.add_option("--samples", o->samples, "mew, sampled: rewards per stage (recency N)")->capture_default_str();
       app.add_option("--window", o->window, "mew, sampled: friction estimator, " + rl::Names<rl::FrictionWindow>())
           ->capture_default_str();
       app.add_option("--sokal-c", o->sokal_c, "mew, sampled, sokal: window constant c (M >= c tau_int)")
           ->capture_default_str();
       app.add_option("--seed", o->seed, "mew, sampled: random seed")->capture_default_str();
       app.add_option("--eps", o->eps, "mew: eps under the root")->capture_default_str();
       app.add_option("--grid-points", o->grid_points, "optimal: DP grid nodes")->capture_default_str();
       app.add_option("--out", o->out, "per-stage CSV (written atomically)");
       app.add_flag("--json", o->json, "machine-readable summary on stdout");
       return
           [=]() {
    RequireOutputsAreNotInputs({{"--out", o->out}}, {{"--mdp", env->mdp_file}});
    const mdp::Mdp m = env->Build();
    Eigen::VectorXd lambda;
    if (!o->lambda.empty()) {
      lambda = ParseLambda(o->lambda, m);
    } else if (m.num_features() == 2) {
      lambda = Eigen::Vector2d(1.0, 0.5);
    } else {
      lambda = Eigen::VectorXd::Ones(m.num_features());
    }
    // Every stage solves the MDP and keeps its outcome; the optimal schedule's DP spans grid points^2 per stage.
    const double stages = o->steps, pairs = m.num_pairs();
    RequireResources(stages * (pairs + 16) * 8.0, stages * pairs * 1000, "--steps " + std::to_string(o->steps));
    RequireResources(0, stages * double(o->grid_points) * o->grid_points,
                     "--grid-points " + std::to_string(o->grid_points) + " with --steps " + std::to_string(o->steps));
    rl::AnnealOptions a;
    a.alpha0 = o->alpha0;
    a.alpha_final = o->alpha_final;
    a.steps = o->steps;
    a.schedule = FromString<rl::TemperatureSchedule>(o->schedule);
    a.convention = FromString<rl::MewConvention>(o->convention);
    a.friction = FromString<rl::FrictionSource>(o->friction);
    a.samples = o->samples;
    a.window = FromString<rl::FrictionWindow>(o->window);
    a.seed = o->seed;
    a.sokal_c = o->sokal_c;
    a.eps = o->eps;
    a.optimal.grid_points = o->grid_points;
    a.agent = curricula::AgentModelFromString(o->agent);
    a.solver = env->MaxEnt();
    const rl::AnnealResult r = rl::RunAnnealing(m, m.Reward(lambda), a);
    if (!o->out.empty()) WriteFileAtomically(o->out, Csv(r));
    if (o->json) {
      std::vector<double> regret;
      for (const auto& s : r.run.stages) regret.push_back(s.regret);
      nlohmann::json j = {{"schedule", rl::ToString(a.schedule)},
                          {"agent", curricula::ToString(a.agent)},
                          {"steps", a.steps},
                          {"alpha0", a.alpha0},
                          {"alpha_final", a.alpha_final},
                          {"final_alpha", r.final_alpha},
                          {"cumulative_regret", r.cumulative_regret},
                          {"lambda", ToJson(lambda)},
                          {"mdp", m.name()},
                          {"alphas", r.alphas},
                          {"regret", regret},
                          {"max_residual", r.run.max_residual},
                          {"wall_seconds", r.wall_seconds}};
      if (a.schedule == rl::TemperatureSchedule::kMew) {
        j["convention"] = rl::ToString(a.convention);
        j["friction"] = rl::ToString(a.friction);
        j["eta"] = r.speed;
        j["calibration_trials"] = r.calibration_trials;
        j["calibration_mismatch"] = r.calibration_mismatch;
      }
      if (a.schedule == rl::TemperatureSchedule::kEntropyTarget) {
        j["target_entropy"] = r.target_entropy;
        j["learning_rate"] = r.speed;
        j["calibration_trials"] = r.calibration_trials;
        j["calibration_mismatch"] = r.calibration_mismatch;
      }
      if (a.schedule == rl::TemperatureSchedule::kOptimal)
        j["optimal"] = {{"grid_points", r.optimal.grid_points},
                        {"grid_regret", r.optimal.grid_regret},
                        {"lag_regret", r.optimal.regret},
                        {"newton_iterations", r.optimal.newton_iterations},
                        {"newton_decrement", r.optimal.newton_decrement},
                        {"solves", r.optimal.solves}};
      std::cout << j.dump(2) << "\n";
    } else {
      std::printf("%s\n", r.BriefReport().c_str());
      if (a.schedule == rl::TemperatureSchedule::kOptimal) std::printf("%s\n", r.optimal.BriefReport().c_str());
    }
           };
     }});

}  // namespace
}  // namespace taskgeo::apps
