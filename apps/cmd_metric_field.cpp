#include <cstdio>
#include <iostream>

#include "command.h"
#include "env_options.h"
#include "friction_options.h"
#include "json_output.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"
#include "taskgeo/geometry/metric_field.h"

namespace taskgeo::apps {
namespace {

Registration metric_field_command({"metric-field", "Sample the friction tensor over a lambda grid",
                                   [](CLI::App& app) -> std::function<void()> {
  auto env = std::make_shared<EnvOptions>();
  auto fr = std::make_shared<FrictionCliOptions>();
  auto range = std::make_shared<std::string>("-1:1");
  auto resolution = std::make_shared<int>(101);
  auto out = std::make_shared<std::string>("field.npy");
  auto threads = std::make_shared<int>(0);
  auto chunk = std::make_shared<int64_t>(0);
  auto resume_dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  env->Add(app);
  fr->Add(app);
  app.add_option("--range", *range, "lo:hi on every axis")->capture_default_str();
  app.add_option("--resolution", *resolution, "points per axis")->capture_default_str();
  app.add_option("--out", *out, "output .npy (companions F.axis<k>.npy, F.gain.npy, F.grad.npy, F.csv, F.json)")
      ->capture_default_str();
  app.add_option("--threads", *threads, "worker threads (0: all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxThreads));
  app.add_option("--chunk", *chunk, "points per chunk (0: one row of the last axis)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--checkpoint", *resume_dir, "directory for chunk files; rerun with the same to resume");
  app.add_flag("--json", *json, "print the summary as JSON");
  return [=]() {
    const mdp::Mdp m = env->Build();
    // The output is checked before the computation, not after it.
    for (const std::string& file : geometry::MetricFieldFiles(*out, m.num_features())) RequireWritable(file, "--out");
    const auto [lo, hi] = ParseRange(*range, "--range");
    const geometry::GridAxes grid = geometry::GridAxes::Uniform(m.num_features(), lo, hi, *resolution);
    geometry::MetricFieldOptions o;
    o.maxent = env->MaxEnt();
    o.friction = fr->Build();
    o.threads = *threads;
    o.chunk_size = *chunk;
    o.checkpoint_dir = *resume_dir;
    geometry::MetricFieldSummary summary;
    const geometry::MetricField field = geometry::SampleMetricField(m, grid, o, &summary);
    geometry::SaveMetricField(*out, field);
    if (*json) {
      std::cout << nlohmann::json{{"out", *out},
                                  {"points", summary.points},
                                  {"wall_seconds", summary.wall_seconds},
                                  {"points_per_second", summary.points / summary.wall_seconds},
                                  {"max_residual", summary.max_residual},
                                  {"max_accuracy", summary.max_accuracy},
                                  {"chunks", summary.chunks},
                                  {"chunks_resumed", summary.chunks_resumed},
                                  {"method", geometry::ToString(o.friction.method)}}
                       .dump(2)
                << "\n";
    } else {
      std::printf("%s\nwrote %s\n", summary.BriefReport().c_str(), out->c_str());
    }
  };
}});

}  // namespace
}  // namespace taskgeo::apps
