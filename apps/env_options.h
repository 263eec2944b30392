#pragma once
// The options every tabular subcommand shares: which MDP (--env, --size,
// --slip, --mdp), the temperature (--alpha) and the reward parameters.
#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <string>

#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/maxent.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::apps {

struct EnvOptions {
  std::string env = "gridworld";
  int size = 7;
  double slip = 0.0;
  std::string mdp_file;
  mdp::RandomMdpOptions random;
  double alpha = 0.2;
  std::string maxent_method = "policy-iteration";
  std::string chain_solver = "auto";
  std::string precision = "auto";
  double tolerance = 1e-12;

  void Add(CLI::App& app);
  // Builds the MDP named by --env; throws taskgeo::Error on bad input, its
  // message led by the flags and values that chose the MDP.
  mdp::Mdp Build() const;
  mdp::MaxEntOptions MaxEnt() const;
};

// Parses "x,y,..." into a vector with one entry per feature of the MDP.
Eigen::VectorXd ParseLambda(const std::string& text, const mdp::Mdp& mdp, const std::string& what = "--lambda");

}  // namespace taskgeo::apps
