#pragma once
// The `auto` pipeline: a global route first (route = "eikonal", the default:
// the backtracked fast-marching distance map, distance_map.h; "lattice":
// Dijkstra on a stencil graph; neither can be trapped on the wrong side of
// a high-friction ridge, as a local method started on the straight line
// can), relaxation refines it to a smooth geodesic, and shooting polishes
// that to the ODE's tolerance. Where the eikonal route cannot be had (an
// anisotropy beyond what the grid's stencils reach, as the grid world's
// rank-one metric: distance_map.h), the lattice route replaces it and the
// message says why. Beyond 3-D, where neither route exists,
// relaxation starts from the straight line and the summary says so. If the polish
// fails to converge, the converged relaxation is the result and the summary
// says so; the stages' own summaries are kept in summary.stages.
// The polish is skipped (and the summary says why) where g + eps I has a
// condition number above polish_max_condition somewhere on the relaxed
// path: the geodesic equation needs g^-1, and a (nearly) rank-one metric,
// like the grid world's triangles off the ridge (definitions §2), makes it singular
// and its geodesics non-unique, so shooting cannot converge there.
#include <string>

#include "taskgeo/solvers/distance_map.h"
#include "taskgeo/solvers/geodesic_solver.h"
#include "taskgeo/solvers/lattice.h"
#include "taskgeo/solvers/relaxation.h"
#include "taskgeo/solvers/shooting.h"

namespace taskgeo::solvers {

struct PipelineOptions {
  std::string route = "eikonal";  // the global stage: eikonal or lattice
  bool polish = true;             // run the shooting stage
  double polish_max_condition = 1e12;
  // The route's grid has at least this many nodes per axis (0: 101 in 2-D,
  // 21 in 3-D): explicit axes coarser than that (a field's own nodes) are
  // subdivided, each cell into the same number of parts, so that the field's
  // nodes stay nodes. On the 21 x 21 grid-world field (7 x 7 world, alpha
  // 0.2, (0, 0.8) -> (0.8, 0)) the route on the field's nodes leads
  // relaxation to a local minimum of length 0.48758; on 101 nodes to 0.43314.
  int route_min_nodes = 0;
  bool IsValid(std::string* why) const;
};

class PipelineSolver : public GeodesicSolver {
 public:
  PipelineSolver(LatticeOptions lattice = {}, RelaxationOptions relaxation = {}, ShootingOptions shooting = {},
                 PipelineOptions options = {}, EikonalOptions eikonal = {});
  std::string name() const override { return "auto"; }
  // An initial path replaces the route stage.
  GeodesicResult Solve(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                       const geometry::Path* initial = nullptr) const override;

 private:
  LatticeSolver lattice_;
  EikonalSolver eikonal_;
  RelaxationSolver relaxation_;
  ShootingSolver shooting_;
  PipelineOptions options_;
};

}  // namespace taskgeo::solvers
