#pragma once
// --smooth / --smooth-of: the Gaussian smoothing of a sampled metric field
// before a route is found (`curriculum`'s geodesic and linear-metric-speed
// schedules, `geodesic` on a FIELD.npy). One home for the flags, their
// checks and the smoothed metric (geometry/field_smoothing.h's SmoothMetric).
#include <CLI/CLI.hpp>
#include <cmath>
#include <memory>
#include <string>

#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/geometry/field_smoothing.h"
#include "taskgeo/geometry/metric_sampled.h"

namespace taskgeo::apps {

struct SmoothCliOptions {
  double sigma = 0;           // Gaussian sigma in lambda units; 0: none
  std::string of = "linear";  // what is smoothed: g itself, log g, or log Tr g (isotropic)

  void Add(CLI::App& app, const std::string& which) {
    app.add_option("--smooth", sigma,
                   which +
                       ": Gaussian sigma (lambda units) on the field's metric (see --smooth-of) before the "
                       "route is found (the paper's smoothed figure: 0.1; 0: none)")
        ->capture_default_str();
    app.add_option("--smooth-of", of,
                   "with --smooth: 'linear' (g itself), 'log' (the matrix log g) or 'log-trace' (log Tr g: the "
                   "route on the isotropic metric Tr g I, the scalar the paper's figure shows)")
        ->capture_default_str();
  }
  void Validate() const {
    Require(std::isfinite(sigma) && sigma >= 0, "--smooth must be a finite sigma >= 0, got " + std::to_string(sigma));
    Require(of == "linear" || of == "log" || of == "log-trace",
            "--smooth-of must be linear, log or log-trace, got '" + of + "'");
  }
  // The field's metric, smoothed when sigma > 0 (named name + "-smoothed-" + of).
  std::shared_ptr<geometry::SampledMetric> Apply(const geometry::MetricField& field, geometry::SampledMetricOptions so,
                                                 const std::string& name) const {
    // The kernel reads every node within its radius: a failed one is unknown, not a number.
    if (sigma > 0) geometry::RequireNoFailedPoints(field, "--smooth " + FormatNumber(sigma) + " of " + name);
    return geometry::SmoothedFieldMetric(field, so, sigma, of, name);
  }
};

}  // namespace taskgeo::apps
