#include <cmath>
#include <cstdio>
#include <iostream>

#include "command.h"
#include "json_output.h"
#include "metric_options.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/geometry/path.h"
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
                      {"interpolant", s.interpolant.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.interpolant)},
                      {"points", s.path_points}};
  // The discretisation's length error where the solver estimated it (relax with --length-tolerance).
  if (std::isfinite(s.length_error)) j["length_error"] = s.length_error;
  if (!s.stages.empty()) {
    j["stages"] = nlohmann::json::array();
    for (const auto& stage : s.stages) j["stages"].push_back(SummaryJson(stage));
  }
  return j;
}

Registration geodesic_command(
    {"geodesic", "A geodesic between two lambdas: shooting, relax, lattice, eikonal, spectral or auto",
     [](CLI::App& app) -> std::function<void()> {
       auto source = std::make_shared<MetricCliOptions>();
       auto from = std::make_shared<std::string>();
       auto to = std::make_shared<std::string>();
       auto solver = std::make_shared<std::string>("auto");
       auto stencil = std::make_shared<int>(0);
       auto points = std::make_shared<int>(129);
       auto resolution = std::make_shared<int>(0);
       auto segments = std::make_shared<int>(1);
       auto terms = std::make_shared<int>(24);
       auto spectral_algorithm = std::make_shared<std::string>("auto");
       auto eps = std::make_shared<double>(1e-14);
       auto length_tolerance = std::make_shared<double>(0.0);
       auto max_evaluations = std::make_shared<int64_t>(0);
       auto out = std::make_shared<std::string>();
       auto json = std::make_shared<bool>(false);
       source->Add(app);
       app.add_option("--from", *from, "start lambda, comma separated")->required();
       app.add_option("--to", *to, "end lambda, comma separated")->required();
       app.add_option("--solver", *solver, "shooting, relax, lattice, eikonal, spectral or auto")
           ->capture_default_str();
       app.add_option("--stencil", *stencil,
                      "lattice neighbours: 4, 8, 16 or 32 (2-D), 6, 18 or 26 (3-D); 0: 16 in 2-D, 26 in 3-D")
           ->capture_default_str();
       app.add_option("--points", *points, "relax: path points; shooting, spectral: output samples")
           ->capture_default_str();
       app.add_option("--length-tolerance", *length_tolerance,
                      "relax (and auto's relax stage; a shooting polish replaces its estimate): refine by doubling the "
                      "points until the estimated relative length error is below this (0: off)")
           ->capture_default_str();
       app.add_option("--resolution", *resolution,
                      "lattice and eikonal map nodes per axis (0: a field's own grid, else lattice 101 in 2-D, 21 in "
                      "3-D; eikonal 121, 41)")
           ->capture_default_str();
       app.add_option("--segments", *segments, "shooting: multiple-shooting segments")->capture_default_str();
       app.add_option("--terms", *terms, "spectral: Chebyshev terms per coordinate")->capture_default_str();
       app.add_option("--spectral-algorithm", *spectral_algorithm,
                      "spectral: auto (LD_LBFGS, then LD_SLSQP, a dense quasi-Newton, where L-BFGS stalls short of "
                      "stationarity) or an NLopt gradient algorithm's name")
           ->capture_default_str();
       app.add_option("--regularization", *eps, "eps of g + eps I, for every solver")->capture_default_str();
       app.add_option("--max-evaluations", *max_evaluations,
                      "metric evaluations the whole solve may use before it stops with an error (0: 20 million)")
           ->capture_default_str();
       app.add_option("--out", *out, "path CSV (t, lambda_1..L, s); optional with --json");
       app.add_flag("--json", *json, "print the summary as JSON");
       return
           [=]() {
    Require(!out->empty() || *json, "--out is required (or --json, whose summary is then the answer)");
    // --out must not name an input: the field set read (every companion) or the MDP.
    RequireOutputsAreNotInputs({{"--out", *out}}, source->Inputs(FeatureCount(*from)));
    Require(*resolution == 0 || *resolution >= 2,
            "--resolution: got " + std::to_string(*resolution) + ", expected 0 (the field's grid, else 101) or >= 2");
    Require(*max_evaluations >= 0, "--max-evaluations: got " + std::to_string(*max_evaluations) + ", expected >= 0");
    const std::shared_ptr<const geometry::Metric> metric = source->Build();
    const std::vector<std::vector<double>>& field_axes = source->field_axes;
    const size_t L = static_cast<size_t>(metric->dimension());
    const std::vector<double> a = ParseVector(*from, "--from", L), b = ParseVector(*to, "--to", L);
    const Eigen::VectorXd va = Eigen::Map<const Eigen::VectorXd>(a.data(), static_cast<Eigen::Index>(L));
    const Eigen::VectorXd vb = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(L));

    // The endpoints as typed: a metric's own message would print them rounded.
    Require(metric->domain().Contains(va),
            "--from " + *from + " lies outside the domain " + metric->domain().ToString() + " of " + metric->name());
    Require(metric->domain().Contains(vb),
            "--to " + *to + " lies outside the domain " + metric->domain().ToString() + " of " + metric->name());
    solvers::GeodesicOptions o;
    o.SetRegularization(*eps);
    o.lattice.stencil = *stencil;
    if (*resolution > 0) {
      o.lattice.resolution = o.eikonal.map.resolution = *resolution;
    } else if (!field_axes.empty()) {
      o.lattice.axes = o.eikonal.map.axes = field_axes;
    }
    o.relaxation.points = *points;
    o.relaxation.length_tolerance = *length_tolerance;
    o.shooting.output_points = *points;
    o.shooting.segments = *segments;
    o.spectral.output_points = *points;
    o.spectral.terms = *terms;
    o.spectral.algorithm = *spectral_algorithm;
    std::string why;
    const bool spectral_valid = o.spectral.IsValid(&why);
    Require(spectral_valid || why.find("algorithm") == std::string::npos, "--spectral-algorithm: " + why);
    // MakeSolver checks the options of the solver it makes (and only those:
    // --points 2 is fine for the lattice, not for shooting's output).
    // Every evaluation of the solve, its path integrals included, counts against one budget.
    const int64_t budget = *max_evaluations > 0 ? *max_evaluations : 20000000;
    const geometry::BudgetedMetric budgeted(metric, budget, "--max-evaluations");
    o.shooting.max_evaluations = budget;
    solvers::RequireSolveFits(*solver, o, static_cast<int>(L));
    const auto run = solvers::MakeSolver(*solver, o);
    solvers::GeodesicResult r;
    try {
      r = run->Solve(budgeted, va, vb);
    } catch (const Error&) {
      // A solver may take the budget's refusals for rejected steps: name the cause.
      if (budgeted.exhausted()) throw Error(budgeted.Exhausted());
      throw;
    }
    if (!out->empty()) WriteFileAtomically(*out, geometry::PathToCsv(*metric, r.path, r.summary.regularization));
    if (*json) {
      nlohmann::json j = SummaryJson(r.summary);
      j["metric"] = metric->name();
      if (source->smooth.sigma > 0) j["smooth"] = {{"sigma", source->smooth.sigma}, {"of", source->smooth.of}};
      j["from"] = a;
      j["to"] = b;
      if (!out->empty()) j["out"] = *out;
      std::cout << j.dump(2) << "\n";
    } else {
      std::printf("%s\n", r.summary.BriefReport().c_str());
      if (!out->empty()) std::printf("wrote %s\n", out->c_str());
    }
           };
     }});

}  // namespace
}  // namespace taskgeo::apps
