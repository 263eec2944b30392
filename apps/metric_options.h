#pragma once
// --metric and the flags that make it (`geodesic`, `distance-map`): a saved
// field (with --interpolation and --smooth), a closed form, or the exact
// metric of the --env MDP on the fly. One home, so both commands read a
// field file as the same metric.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "env_options.h"
#include "smooth_options.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_mdp.h"
#include "taskgeo/geometry/metric_sampled.h"

namespace taskgeo::apps {

struct MetricCliOptions {
  EnvOptions env;
  std::string metric;
  std::string range = "-1:1";
  std::string interpolation = "limited";
  SmoothCliOptions smooth;
  // Filled by Build: the field's axes (empty for a closed form or the exact metric).
  std::vector<std::vector<double>> field_axes;

  void Add(CLI::App& app) {
    env.Add(app);
    app.add_option("--metric", metric,
                   "FIELD.npy (a saved metric field), poincare, sphere, warped-flat, or exact (the exact friction "
                   "metric of the --env MDP on the fly, lambda in --range on every axis; gridworld-exact: the same "
                   "with --env gridworld)")
        ->required();
    app.add_option("--range", range, "exact: lo:hi, the box lambda may visit on every axis")->capture_default_str();
    app.add_option("--interpolation", interpolation,
                   "FIELD.npy, the same for every solver: limited (the C2 spline of log g with a monotonicity "
                   "limiter: the spline on smooth data, no overshoot at walls), spline (C2, rings at walls) or "
                   "monotone (Steffen, C1)")
        ->capture_default_str();
    smooth.Add(app, "FIELD.npy");
  }

  bool IsFieldFile() const {
    return metric != "poincare" && metric != "sphere" && metric != "warped-flat" && metric != "exact" &&
           metric != "gridworld-exact";
  }

  // The files Build reads (the MDP, and every member of a field set), for a
  // command's check that no output names an input; `dimension` is the
  // endpoints' (a field set's companions are named by it).
  std::vector<NamedPath> Inputs(int dimension) const {
    std::vector<NamedPath> inputs = {{"--mdp", env.mdp_file}};
    if (IsFieldFile() && metric.size() > 4 && metric.compare(metric.size() - 4, 4, ".npy") == 0)
      for (const std::string& file : geometry::MetricFieldFiles(metric, dimension))
        inputs.push_back({"--metric (its field set)", file});
    return inputs;
  }

  std::shared_ptr<const geometry::Metric> Build() {
    smooth.Validate();
    env.MaxEnt();  // --alpha and --tolerance are checked whichever metric reads them
    Require(interpolation == "limited" || interpolation == "monotone" || interpolation == "spline",
            "--interpolation: got '" + interpolation + "', expected limited, monotone or spline");
    Require(smooth.sigma == 0 || IsFieldFile(),
            "--smooth applies to a sampled field (--metric FIELD.npy), not to --metric " + metric);
    if (metric == "poincare") return geometry::PoincareHalfPlane();
    if (metric == "sphere") return geometry::UnitSphere();
    if (metric == "warped-flat") return geometry::WarpedFlat();
    if (metric == "exact" || metric == "gridworld-exact") {
      Require(metric == "exact" || env.env == "gridworld",
              "--metric gridworld-exact is the grid world's exact metric; use --metric exact with --env " + env.env);
      mdp::Mdp m = env.Build();
      geometry::MdpMetricOptions o;
      o.maxent = env.MaxEnt();
      const auto [lo, hi] = ParseRange(range, "--range");
      const int L = m.num_features();
      o.domain = geometry::Domain{Eigen::VectorXd::Constant(L, lo), Eigen::VectorXd::Constant(L, hi), false};
      return std::make_shared<geometry::MdpMetric>(std::move(m), o, metric == "exact" ? "exact-" + env.env : metric);
    }
    Require(FileExists(metric), "--metric: '" + metric +
                                    "' is neither a metric field file nor one of poincare, sphere, "
                                    "warped-flat, exact, gridworld-exact");
    geometry::SampledMetricOptions so;
    so.interpolation = FromString<geometry::SampledInterpolation>(interpolation);
    auto sampled = smooth.Apply(geometry::LoadMetricField(metric), so, metric);
    field_axes = sampled->grid().axes;
    return sampled;
  }
};

}  // namespace taskgeo::apps
