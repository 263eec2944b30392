#pragma once
// Solvers by name, so the command line, the benchmark and the tests pick
// them alike: "shooting", "relax", "lattice", "eikonal", "spectral", "auto".
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "taskgeo/solvers/distance_map.h"
#include "taskgeo/solvers/geodesic_solver.h"
#include "taskgeo/solvers/lattice.h"
#include "taskgeo/solvers/pipeline.h"
#include "taskgeo/solvers/relaxation.h"
#include "taskgeo/solvers/shooting.h"
#include "taskgeo/solvers/spectral.h"

namespace taskgeo::solvers {

// Every solver's options in one place; a factory takes what it needs.
struct GeodesicOptions {
  ShootingOptions shooting;
  RelaxationOptions relaxation;
  LatticeOptions lattice;
  SpectralOptions spectral;
  EikonalOptions eikonal;
  PipelineOptions pipeline;

  // The same eps of g + eps I for every solver (cross-solver comparisons
  // need them to see one metric).
  void SetRegularization(double eps);
  bool IsValid(std::string* why) const;
};

using SolverFactory = std::function<std::unique_ptr<GeodesicSolver>(const GeodesicOptions&)>;

// Adds (or replaces) a solver under a name.
void RegisterSolver(const std::string& name, SolverFactory factory);
// Throws taskgeo::Error listing the known names for an unknown one.
std::unique_ptr<GeodesicSolver> MakeSolver(const std::string& name, const GeodesicOptions& options = {});
std::vector<std::string> SolverNames();

}  // namespace taskgeo::solvers
