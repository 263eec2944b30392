#pragma once
// --method / --T / --stationary options for the friction subcommands.
#include <CLI/CLI.hpp>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/friction.h"

namespace taskgeo::apps {

struct FrictionCliOptions {
  std::string method = "exact";
  int horizon = 2000;
  std::string stationary = "power";
  int64_t samples = 100000;
  int replicas = 8;
  uint64_t seed = 1;
  std::string window = "sokal";

  void Add(CLI::App& app) {
    app.add_option("--method", method, "friction: exact (T = infinity), truncated (sum to T) or sampled (FFT)")
        ->capture_default_str();
    app.add_option("--T", horizon, "truncated: last lag T")->capture_default_str();
    app.add_option("--stationary", stationary, "truncated: mu by 'power' iteration (paper) or 'exact'")
        ->capture_default_str();
    app.add_option("--samples", samples, "sampled: trajectory length")->capture_default_str();
    app.add_option("--replicas", replicas, "sampled: independent trajectories")->capture_default_str();
    app.add_option("--seed", seed, "sampled: random seed")->capture_default_str();
    app.add_option("--window", window, "sampled: lag window, sokal or full")->capture_default_str();
  }
  geometry::FrictionOptions Build() const {
    geometry::FrictionOptions o;
    o.method = FromString<geometry::FrictionMethod>(method);
    o.horizon = horizon;
    Require(stationary == "power" || stationary == "exact",
            "--stationary must be power or exact, got '" + stationary + "'");
    o.power_iteration_stationary = stationary == "power";
    o.trajectory_length = samples;
    o.replicas = replicas;
    o.seed = seed;
    o.lags.window = FromString<geometry::LagWindow>(window);
    RequireValid(o, "friction options");
    return o;
  }
};

}  // namespace taskgeo::apps
