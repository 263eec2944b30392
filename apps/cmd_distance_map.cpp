#include <cmath>
#include <cstdio>
#include <iostream>

#include "command.h"
#include "json_output.h"
#include "metric_options.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/npy.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/geometry/path.h"
#include "taskgeo/solvers/distance_map.h"
#include "taskgeo/solvers/registry.h"

namespace taskgeo::apps {
namespace {

Registration distance_map_command(
    {"distance-map", "The Riemannian distance map from a lambda (fast marching on Selling stencils, 2-D and 3-D)",
     [](CLI::App& app) -> std::function<void()> {
       auto source = std::make_shared<MetricCliOptions>();
       auto from = std::make_shared<std::string>();
       auto to = std::make_shared<std::string>();
       auto box = std::make_shared<std::string>();
       auto resolution = std::make_shared<int>(0);
       auto order = std::make_shared<int>(2);
       auto eps = std::make_shared<double>(1e-14);
       auto out = std::make_shared<std::string>();
       auto path_out = std::make_shared<std::string>();
       auto json = std::make_shared<bool>(false);
       source->Add(app);
       app.add_option("--from", *from, "the source lambda, comma separated")->required();
       app.add_option("--box", *box,
                      "lo:hi on every axis, the map's box (default: a field's own grid; the metric's domain where it "
                      "is a finite box, as for exact)");
       app.add_option("--resolution", *resolution,
                      "nodes per axis over --box (0: a field's own grid, else 121 in 2-D, "
                      "41 in 3-D)")
           ->capture_default_str();
       app.add_option("--order", *order, "1: first-order upwind differences; 2: second order where they apply")
           ->capture_default_str();
       app.add_option("--regularization", *eps, "eps of g + eps I")->capture_default_str();
       app.add_option("--to", *to, "optional: a target whose distance is reported and whose path is backtracked");
       app.add_option("--path-out", *path_out, "with --to: the backtracked path as CSV (t, lambda_1..L, s)");
       app.add_option("--out", *out,
                      "MAP.npy: the distances, shape (n_1, ..., n_L), inf where not reached; MAP.axis<k>.npy the "
                      "axes; MAP.flow.npy the geodesic flow D grad d, shape (n_1, ..., n_L, L)")
           ->required();
       app.add_flag("--json", *json, "print the summary as JSON");
       return
           [=]() {
    Require(*resolution == 0 || *resolution >= 3,
            "--resolution: got " + std::to_string(*resolution) + ", expected 0 or >= 3");
    Require(*order == 1 || *order == 2, "--order: got " + std::to_string(*order) + ", expected 1 or 2");
    Require(path_out->empty() || !to->empty(), "--path-out needs --to");
    Require(out->size() > 4 && out->compare(out->size() - 4, 4, ".npy") == 0,
            "--out must end in .npy, got '" + *out + "'");
    const std::string stem = out->substr(0, out->size() - 4);
    {
      const int dimension = FeatureCount(*from);
      std::vector<NamedPath> outputs = {{"--out", *out}, {"--out (its flow)", stem + ".flow.npy"}};
      for (int k = 0; k < dimension; ++k)
        outputs.push_back({"--out (its axes)", stem + ".axis" + std::to_string(k) + ".npy"});
      if (!path_out->empty()) outputs.push_back({"--path-out", *path_out});
      RequireOutputsAreNotInputs(outputs, source->Inputs(dimension));
    }
    const std::shared_ptr<const geometry::Metric> metric = source->Build();
    const int L = metric->dimension();
    Require(L == 2 || L == 3,
            "--metric: the distance map is for 2-D and 3-D metrics, this one is " + std::to_string(L) + "-D");
    const std::vector<double> a = ParseVector(*from, "--from", size_t(L));
    const Eigen::VectorXd va = Eigen::Map<const Eigen::VectorXd>(a.data(), L);
    solvers::DistanceMapOptions o;
    o.order = *order;
    o.regularization = *eps;
    if (!box->empty()) {
      const auto [lo, hi] = ParseRange(*box, "--box");
      o.lower = Eigen::VectorXd::Constant(L, lo);
      o.upper = Eigen::VectorXd::Constant(L, hi);
      o.resolution = *resolution;
    } else if (*resolution > 0 || source->field_axes.empty()) {
      o.resolution = *resolution;
    } else {
      o.axes = source->field_axes;
    }
    solvers::GeodesicOptions fits;  // the grid's nodes estimated before they are allocated
    fits.eikonal.map = o;
    solvers::RequireSolveFits("eikonal", fits, L);
    const solvers::DistanceMap map = solvers::ComputeDistanceMap(*metric, va, o);
    double target_distance = NAN;
    geometry::Path path;
    if (!to->empty()) {
      const std::vector<double> b = ParseVector(*to, "--to", size_t(L));
      const Eigen::VectorXd vb = Eigen::Map<const Eigen::VectorXd>(b.data(), L);
      target_distance = map.DistanceAt(vb);
      path = map.Backtrack(vb, o.step);
    }
    // The axes and the flow first, the map last (a MAP.npy present means the set is complete).
    NpyArray d, flow;
    for (int k = 0; k < L; ++k) {
      d.shape.push_back(static_cast<int64_t>(map.axes[size_t(k)].size()));
      WriteNpy(stem + ".axis" + std::to_string(k) + ".npy", NpyArray{{d.shape.back()}, map.axes[size_t(k)]});
    }
    flow.shape = d.shape;
    flow.shape.push_back(L);
    flow.data = map.flow;
    WriteNpy(stem + ".flow.npy", flow);
    d.data = map.distance;
    WriteNpy(*out, d);
    if (!path_out->empty()) WriteFileAtomically(*path_out, geometry::PathToCsv(*metric, path, *eps));
    if (*json) {
      nlohmann::json j = {{"metric", metric->name()},
                          {"interpolant", map.summary.interpolant.empty() ? nlohmann::json(nullptr)
                                                                          : nlohmann::json(map.summary.interpolant)},
                          {"from", a},
                          {"nodes", map.summary.nodes},
                          {"reached", map.summary.accepted},
                          {"order", map.summary.order},
                          {"metric_evaluations", map.summary.metric_evaluations},
                          {"wall_ms", map.summary.wall_ms},
                          {"largest_offset", map.summary.largest_offset},
                          {"dropped_terms", map.summary.dropped_terms},
                          {"floored_nodes", map.summary.floored_nodes},
                          {"message", map.summary.message},
                          {"out", *out}};
      if (!to->empty()) {
        j["to"] = ParseVector(*to, "--to", size_t(L));
        j["distance"] = target_distance;
        j["path_points"] = path.size();
        j["path_length"] = geometry::Length(*metric, path, *eps);
      }
      std::cout << j.dump(2) << "\n";
    } else {
      std::printf("%s\n", map.summary.BriefReport().c_str());
      if (!to->empty()) std::printf("distance to %s: %.12g\n", to->c_str(), target_distance);
      std::printf("wrote %s\n", out->c_str());
    }
           };
     }});

}  // namespace
}  // namespace taskgeo::apps
