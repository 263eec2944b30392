#include "taskgeo/solvers/registry.h"

#include <map>
#include <mutex>

#include "taskgeo/core/error.h"

namespace taskgeo::solvers {

void GeodesicOptions::SetRegularization(double eps) {
  shooting.regularization = relaxation.regularization = lattice.regularization = spectral.regularization =
      eikonal.map.regularization = eps;
}

bool GeodesicOptions::IsValid(std::string* why) const {
  return shooting.IsValid(why) && relaxation.IsValid(why) && lattice.IsValid(why) && spectral.IsValid(why) &&
         eikonal.IsValid(why) && pipeline.IsValid(why);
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
