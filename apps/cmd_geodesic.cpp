#include <cmath>
#include <cstdio>
#include <iostream>

#include "command.h"
#include "json_output.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/geometry/metric_mdp.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/geometry/path.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/solvers/registry.h"

namespace taskgeo::apps {
namespace {

nlohmann::json SummaryJson(const solvers::SolverSummary& s) {
  nlohmann::json j = {{"solver", s.solver},
                      {"length", s.length},
                      {"energy", s.energy},
                      {"iterations", s.iterations},
                      {"metric_evaluations", s.metric_evaluations},
                      {"wall_ms", s.wall_ms},
                      {"converged", s.termination == solvers::TerminationType::kConverged},
                      {"termination", solvers::ToString(s.termination)},
                      {"message", s.message},
                      {"residual", s.residual},
                      {"tolerance", s.tolerance},
                      {"regularization", s.regularization},
                      {"points", s.path_points}};
  // The discretisation's length error where the solver estimated it (relax with --length-tolerance).
  if (std::isfinite(s.length_error)) j["length_error"] = s.length_error;
  if (!s.stages.empty()) {
    j["stages"] = nlohmann::json::array();
    for (const auto& stage : s.stages) j["stages"].push_back(SummaryJson(stage));
  }
  return j;
}

Registration geodesic_command({"geodesic", "A geodesic between two lambdas: shooting, relax, lattice, spectral or auto",
                               [](CLI::App& app) -> std::function<void()> {
  auto alpha = std::make_shared<double>(0.2);
  auto size = std::make_shared<int>(7);
  auto metric_name = std::make_shared<std::string>();
  auto from = std::make_shared<std::string>();
  auto to = std::make_shared<std::string>();
  auto solver = std::make_shared<std::string>("auto");
  auto stencil = std::make_shared<int>(16);
  auto points = std::make_shared<int>(129);
  auto resolution = std::make_shared<int>(0);
  auto segments = std::make_shared<int>(1);
  auto terms = std::make_shared<int>(24);
  auto eps = std::make_shared<double>(1e-14);
  auto length_tolerance = std::make_shared<double>(0.0);
  auto out = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  app.add_option("--alpha", *alpha, "gridworld-exact: temperature alpha > 0")->capture_default_str();
  app.add_option("--size", *size, "gridworld-exact: grid world side N")->capture_default_str();
  app.add_option("--metric", *metric_name,
                 "FIELD.npy (a saved metric field), poincare, sphere, warped-flat, or gridworld-exact (the grid "
                 "world's exact friction on the fly, lambda in [-1, 1]^2)")
      ->required();
  app.add_option("--from", *from, "start lambda, comma separated")->required();
  app.add_option("--to", *to, "end lambda, comma separated")->required();
  app.add_option("--solver", *solver, "shooting, relax, lattice, spectral or auto")->capture_default_str();
  app.add_option("--stencil", *stencil, "lattice neighbours: 4, 8, 16 or 32")->capture_default_str();
  app.add_option("--points", *points, "relax: path points; shooting, spectral: output samples")->capture_default_str();
  app.add_option("--length-tolerance", *length_tolerance,
                 "relax (and auto's relax stage; a shooting polish replaces its estimate): refine by doubling the "
                 "points until the estimated relative length error is below this (0: off)")
      ->capture_default_str();
  app.add_option("--resolution", *resolution, "lattice nodes per axis (0: a field's own grid, else 101)")
      ->capture_default_str();
  app.add_option("--segments", *segments, "shooting: multiple-shooting segments")->capture_default_str();
  app.add_option("--terms", *terms, "spectral: Chebyshev terms per coordinate")->capture_default_str();
  app.add_option("--regularization", *eps, "eps of g + eps I, for every solver")->capture_default_str();
  app.add_option("--out", *out, "path CSV (t, lambda_1..L, s)")->required();
  app.add_flag("--json", *json, "print the summary as JSON");
  return [=]() {
    std::shared_ptr<const geometry::Metric> metric;
    std::vector<std::vector<double>> field_axes;
    if (*metric_name == "poincare") {
      metric = geometry::PoincareHalfPlane();
    } else if (*metric_name == "sphere") {
      metric = geometry::UnitSphere();
    } else if (*metric_name == "warped-flat") {
      metric = geometry::WarpedFlat();
    } else if (*metric_name == "gridworld-exact") {
      mdp::Mdp m = mdp::GridWorld({*size, 0.0});
      geometry::MdpMetricOptions o;
      o.maxent.alpha = *alpha;
      std::string why;
      Require(o.IsValid(&why), "--alpha: " + why);
      const int L = m.num_features();
      o.domain = geometry::Domain{Eigen::VectorXd::Constant(L, -1.0), Eigen::VectorXd::Constant(L, 1.0), false};
      metric = std::make_shared<geometry::MdpMetric>(std::move(m), o, "gridworld-exact");
    } else {
      Require(FileExists(*metric_name), "--metric: '" + *metric_name +
                                            "' is neither a metric field file nor one of poincare, sphere, "
                                            "warped-flat, gridworld-exact");
      auto sampled = geometry::SampledMetric::Load(*metric_name);
      field_axes = sampled->grid().axes;
      metric = sampled;
    }
    const size_t L = static_cast<size_t>(metric->dimension());
    const std::vector<double> a = ParseVector(*from, "--from", L), b = ParseVector(*to, "--to", L);
    const Eigen::VectorXd va = Eigen::Map<const Eigen::VectorXd>(a.data(), static_cast<Eigen::Index>(L));
    const Eigen::VectorXd vb = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(L));

    solvers::GeodesicOptions o;
    o.SetRegularization(*eps);
    o.lattice.stencil = *stencil;
    if (*resolution > 0) {
      o.lattice.resolution = *resolution;
    } else if (!field_axes.empty()) {
      o.lattice.axes = field_axes;
    }
    o.relaxation.points = *points;
    o.relaxation.length_tolerance = *length_tolerance;
    o.shooting.output_points = *points;
    o.shooting.segments = *segments;
    o.spectral.output_points = *points;
    o.spectral.terms = *terms;
    std::string why;
    Require(o.IsValid(&why), why);
    const solvers::GeodesicResult r = solvers::MakeSolver(*solver, o)->Solve(*metric, va, vb);
    WriteFileAtomically(*out, geometry::PathToCsv(*metric, r.path, r.summary.regularization));
    if (*json) {
      nlohmann::json j = SummaryJson(r.summary);
      j["metric"] = metric->name();
      j["from"] = a;
      j["to"] = b;
      j["out"] = *out;
      std::cout << j.dump(2) << "\n";
    } else {
      std::printf("%s\nwrote %s\n", r.summary.BriefReport().c_str(), out->c_str());
    }
  };
}});

}  // namespace
}  // namespace taskgeo::apps
