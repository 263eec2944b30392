#include "taskgeo/solvers/registry.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"

namespace taskgeo::solvers {

void GeodesicOptions::SetRegularization(double eps) {
  shooting.regularization = relaxation.regularization = lattice.regularization = spectral.regularization =
      eikonal.map.regularization = eps;
}

bool GeodesicOptions::IsValid(std::string* why) const {
  return shooting.IsValid(why) && relaxation.IsValid(why) && lattice.IsValid(why) && spectral.IsValid(why) &&
         eikonal.IsValid(why) && pipeline.IsValid(why);
}

void RequireSolveFits(const std::string& name, const GeodesicOptions& o, int dimension, const SolveSizeNames& names) {
  const double L = dimension, doubles = 8;
  const bool all = name == "auto";
  // Output samples (shooting, spectral): t, lambda and s per point, held a few times over.
  auto output = [&](int points, const std::string& flag) {
    RequireResources(4 * double(points) * (L + 2) * doubles, 0, flag + " " + std::to_string(points));
  };
  if (name == "relax" || all) {
    // A point's residual blocks, Jacobian and Newton band: about 600 + 100 L^2
    // doubles; an iteration integrates every segment (up to 2^depth pieces).
    const double n = o.relaxation.length_tolerance > 0 ? std::max(o.relaxation.points, o.relaxation.max_points)
                                                       : o.relaxation.points;
    const double per_point = (600 + 100 * L * L) * doubles;
    const double work = n * 2 * std::ldexp(1.0, o.relaxation.max_quadrature_depth) * L * L *
                        (o.relaxation.max_iterations + o.relaxation.newton_iterations);
    RequireResources(n * per_point, work, names.points + " " + std::to_string(o.relaxation.points));
  }
  if (name == "shooting" || all) {
    // The multiple-shooting Newton system is dense: (2 L S)^2 doubles, factorised each iteration.
    const double unknowns = 2 * L * o.shooting.segments;
    RequireResources(unknowns * unknowns * doubles, unknowns * unknowns * unknowns * o.shooting.max_newton_iterations,
                     names.segments + " " + std::to_string(o.shooting.segments));
    output(o.shooting.output_points, names.points);
  }
  if (name == "spectral") {
    // Each energy evaluation sums M terms at every quadrature node, per coordinate and its derivative;
    // SLSQP holds a dense quasi-Newton matrix of the M L unknowns.
    const double m = o.spectral.terms;
    const double q = o.spectral.quadrature_nodes > 0 ? o.spectral.quadrature_nodes : 2 * m + 16;
    const double unknowns = m * L;
    const double bytes = (2 * q * m + unknowns * unknowns) * doubles;
    const double work = 4 * q * m * L * double(o.spectral.max_evaluations) * (o.spectral.restarts + 1);
    RequireResources(bytes, work, names.terms + " " + std::to_string(o.spectral.terms));
    output(o.spectral.output_points, names.points);
  }
  if (name == "lattice" || all) {
    // Per node: its stencil's edges (target and weight) and Dijkstra's arrays;
    // an edge's weight is an adaptive quadrature of up to 2^depth pieces (a few dozen typically).
    double nodes = 1;
    if (!o.lattice.axes.empty()) {
      for (const auto& axis : o.lattice.axes) nodes *= double(axis.size());
    } else {
      const double r = o.lattice.resolution > 0 ? o.lattice.resolution : (dimension == 3 ? 21 : 101);
      nodes = std::pow(r, L);
    }
    const double stencil = o.lattice.stencil > 0 ? o.lattice.stencil : (dimension == 3 ? 26 : 16);
    RequireResources(
        nodes * (stencil * 16 + 64), nodes * stencil * 64 * L * L,
        names.resolution + " " + std::to_string(o.lattice.resolution) + " (" + FormatNumber(nodes) + " lattice nodes)");
  }
  if (name == "eikonal" || all) {
    // Per node: the distance, its flow (L), the state and the heap entry, and
    // the Selling stencil's offsets and weights (at most L (L + 1) of them).
    const DistanceMapOptions& m = o.eikonal.map;
    double nodes = 1;
    if (!m.axes.empty()) {
      for (const auto& axis : m.axes) nodes *= double(axis.size());
    } else {
      nodes = std::pow(m.resolution > 0 ? m.resolution : (dimension == 3 ? 41 : 121), L);
    }
    const double stencil = L * (L + 1);
    RequireResources(
        nodes * (L + 4 + 2 * stencil) * doubles, nodes * stencil * 64 * std::log2(nodes + 1),
        names.resolution + " " + std::to_string(m.resolution) + " (" + FormatNumber(nodes) + " distance-map nodes)");
  }
}

namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, SolverFactory> factories;
  Registry() {
    factories["shooting"] = [](const GeodesicOptions& o) { return std::make_unique<ShootingSolver>(o.shooting); };
    factories["relax"] = [](const GeodesicOptions& o) { return std::make_unique<RelaxationSolver>(o.relaxation); };
    factories["lattice"] = [](const GeodesicOptions& o) { return std::make_unique<LatticeSolver>(o.lattice); };
    factories["eikonal"] = [](const GeodesicOptions& o) { return std::make_unique<EikonalSolver>(o.eikonal); };
    factories["spectral"] = [](const GeodesicOptions& o) { return std::make_unique<SpectralSolver>(o.spectral); };
    factories["auto"] = [](const GeodesicOptions& o) {
      return std::make_unique<PipelineSolver>(o.lattice, o.relaxation, o.shooting, o.pipeline, o.eikonal);
    };
  }
};

Registry& TheRegistry() {
  static Registry registry;
  return registry;
}

}  // namespace

void RegisterSolver(const std::string& name, SolverFactory factory) {
  Require(!name.empty() && static_cast<bool>(factory), "solver registry: a solver needs a name and a factory");
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.factories[name] = std::move(factory);
}

std::unique_ptr<GeodesicSolver> MakeSolver(const std::string& name, const GeodesicOptions& options) {
  Registry& r = TheRegistry();
  SolverFactory factory;
  {
    std::lock_guard<std::mutex> lock(r.mutex);
    const auto it = r.factories.find(name);
    if (it == r.factories.end()) {
      std::string known;
      for (const auto& [n, f] : r.factories) known += (known.empty() ? "" : ", ") + n;
      throw Error("unknown geodesic solver '" + name + "' (expected one of " + known + ")");
    }
    factory = it->second;
  }
  return factory(options);
}

std::vector<std::string> SolverNames() {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [n, f] : r.factories) names.push_back(n);
  return names;
}

}  // namespace taskgeo::solvers
