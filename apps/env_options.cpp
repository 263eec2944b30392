#include "env_options.h"

#include <algorithm>

#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/mdp/io.h"

namespace taskgeo::apps {

void EnvOptions::Add(CLI::App& app) {
  app.add_option("--env", env, "MDP: gridworld (the paper's), two-state, random, or json (with --mdp)")
      ->capture_default_str();
  app.add_option("--size", size, "grid world side N")->capture_default_str();
  app.add_option("--slip", slip, "grid world slip probability")->capture_default_str();
  app.add_option("--mdp", mdp_file, "MDP file (schema taskgeo.mdp/1) for --env json");
  app.add_option("--states", random.num_states, "random MDP: states")->capture_default_str();
  app.add_option("--actions", random.num_actions, "random MDP: actions")->capture_default_str();
  app.add_option("--features", random.num_features,
                 "features L (random MDP: any >= 1; grid world: 2, the paper's, 3 or 4, docs/model.md)")
      ->capture_default_str();
  app.add_option("--branching", random.branching, "random MDP: successors per pair")->capture_default_str();
  app.add_option("--deterministic", random.deterministic, "random MDP: one successor per pair")->capture_default_str();
  app.add_option("--mdp-seed", random.seed, "random MDP: seed")->capture_default_str();
  app.add_option("--alpha", alpha, "temperature alpha > 0")->capture_default_str();
  app.add_option("--maxent-method", maxent_method, "MaxEnt method: policy-iteration, rvi or perron")
      ->capture_default_str();
  app.add_option("--tolerance", tolerance, "Bellman residual tolerance")->capture_default_str();
  app.add_option("--chain", chain_solver,
                 "chain factorisation: auto (state reduction up to 400 states, sparse LU above), state-reduction "
                 "or sparse-lu")
      ->capture_default_str();
  app.add_option("--precision", precision,
                 "MaxEnt arithmetic: auto (double; MPFR where double stalls or fails, as on a metastable ridge), "
                 "double, or extended (MPFR from the start)")
      ->capture_default_str();
}

std::string EnvOptions::Describe() const {
  if (env == "gridworld")
    return "--env gridworld --size " + std::to_string(size) + " --slip " + FormatNumber(slip) + " --features " +
           std::to_string(random.num_features);
  if (env == "random")
    return "--env random --states " + std::to_string(random.num_states) + " --actions " +
           std::to_string(random.num_actions) + " --features " + std::to_string(random.num_features) + " --branching " +
           std::to_string(random.branching) + " --mdp-seed " + std::to_string(random.seed) + " --deterministic " +
           std::to_string(random.deterministic);
  if (env == "json") return "--env json --mdp " + mdp_file;
  return "--env " + env;
}

mdp::Mdp EnvOptions::Build() const {
  auto led = [this](auto build) { return Led(Describe(), build); };
  // Otherwise the file would be ignored and the result be another MDP's.
  Require(env == "json" || mdp_file.empty(),
          "--mdp '" + mdp_file + "' is read only with --env json (here --env " + env + "); add --env json");
  if (env == "gridworld") return led([&] { return mdp::GridWorld({size, slip, random.num_features}); });
  if (env == "two-state") return mdp::TwoStateChain(1.0);
  if (env == "random") return led([&] { return mdp::RandomErgodicMdp(random); });
  if (env == "json") {
    Require(!mdp_file.empty(), "--env json needs --mdp FILE");
    return led([&] { return mdp::LoadMdp(mdp_file); });
  }
  throw Error("unknown --env '" + env + "' (expected gridworld, two-state, random or json)");
}

mdp::MaxEntOptions EnvOptions::MaxEnt() const {
  mdp::MaxEntOptions o;
  o.alpha = alpha;
  o.tolerance = tolerance;
  o.method = FromString<mdp::MaxEntMethod>(maxent_method);
  o.chain.solver = FromString<mdp::ChainSolver>(chain_solver);
  try {
    o.precision = FromString<mdp::MaxEntPrecision>(precision);
  } catch (const Error& e) {
    throw Error(std::string("--precision: ") + e.what());
  }
  RequireValid(o, "--alpha/--tolerance/--maxent-method/--precision");
  return o;
}

int FeatureCount(const std::string& lambda_text) {
  return 1 + static_cast<int>(std::count(lambda_text.begin(), lambda_text.end(), ','));
}

Eigen::VectorXd ParseLambda(const std::string& text, const mdp::Mdp& mdp, const std::string& what) {
  const std::vector<double> v = ParseVector(text, what, static_cast<size_t>(mdp.num_features()));
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace taskgeo::apps
