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

// How a caller spells the sizes a solve's memory and time grow with, for
// messages: the command line's flags by default (Python passes its option
// names).
struct SolveSizeNames {
  std::string points = "--points";
  std::string segments = "--segments";
  std::string terms = "--terms";
  std::string resolution = "--resolution";
};

// The memory-and-time estimate of core/resources.h (RequireResources) for
// solver `name` ("auto": its lattice, relax and shooting stages) with these
// options in `dimension` dimensions, made before anything is allocated:
// relax's points (max_points where it refines), shooting's segments (its
// dense Newton system) and output points, spectral's terms and quadrature
// nodes, the lattice's nodes. Throws Error naming the size and its value.
void RequireSolveFits(const std::string& name, const GeodesicOptions& options, int dimension,
                      const SolveSizeNames& names = {});

using SolverFactory = std::function<std::unique_ptr<GeodesicSolver>(const GeodesicOptions&)>;

// Adds (or replaces) a solver under a name.
void RegisterSolver(const std::string& name, SolverFactory factory);
// Throws taskgeo::Error listing the known names for an unknown one.
std::unique_ptr<GeodesicSolver> MakeSolver(const std::string& name, const GeodesicOptions& options = {});
std::vector<std::string> SolverNames();

}  // namespace taskgeo::solvers
