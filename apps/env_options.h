#pragma once
// The options every tabular subcommand shares: which MDP (--env, --size,
// --slip, --mdp), the temperature (--alpha) and the reward parameters.
#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <string>

#include "taskgeo/core/error.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/maxent.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::apps {

// build(), its taskgeo::Error's message led by `flags` ("--range 0:1e308: ..."):
// a library refusal named by the flags and values that caused it.
template <class Build>
auto Led(const std::string& flags, Build build) {
  try {
    return build();
  } catch (const Error& e) {
    throw Error(flags + ": " + e.what());
  }
}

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
  // The flags and values that choose the MDP ("--env gridworld --size 5 --slip 0.3 --features 2").
  std::string Describe() const;
  mdp::MaxEntOptions MaxEnt() const;
};

// The number of comma-separated entries of a lambda as typed ("0.1,0.2": 2),
// for naming files before the MDP or field that fixes L is read.
int FeatureCount(const std::string& lambda_text);

// Parses "x,y,..." into a vector with one entry per feature of the MDP.
Eigen::VectorXd ParseLambda(const std::string& text, const mdp::Mdp& mdp, const std::string& what = "--lambda");

}  // namespace taskgeo::apps
