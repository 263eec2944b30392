#pragma once
// The regret-optimal K-stage schedule of the one-stage-lag agent.
//
// The lag agent's regret at stage k depends only on lambda_{k-1} and lambda_k:
// it is the Bregman divergence of the convex gain theta* (definitions §4),
//
//   B(l -> l') = theta*(l') - theta*(l) - (l' - l) . E_{rho*(l)}[phi],
//
// so the cumulative regret sum_k B(lambda_{k-1} -> lambda_k) of a schedule
// on a lattice is a path length in the layered graph (stage k, node) whose
// edges join a node to every node within `radius` lattice cells at the next
// stage (staying put costs 0). Dynamic programming over the layers finds the
// exact minimum on the lattice, from the gains and E[phi] a metric field
// already holds (no MaxEnt solve). That schedule is then refined off the
// lattice: the K - 1 interior points are free, the cost is the same sum with
// theta* and E[phi] from exact MaxEnt solves, minimised by Ceres (L-BFGS)
// from the DP schedule and from the straight line (it is a local method).
// This is the non-perturbative answer that the friction geodesic
// approximates to second order in Delta lambda.
#include <string>

#include "taskgeo/curricula/schedule.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/mdp/maxent.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::curricula {

// B(l -> l + step) from the gain and E[phi] (= grad theta*) at l and the gain
// at l + step; the one formula the lattice DP and the refinement share.
double BregmanCost(double gain_from, const double* grad_from, double gain_to, const double* step, int dimension);

struct RegretOptimalScheduleOptions {
  int stages = 100;  // K >= 1
  // Lattice steps: integer offsets d with |d|_2 <= radius (in cells), the
  // zero step included. K * radius must reach `to` from `from`.
  double radius = 3.0;
  bool refine = true;         // the off-lattice refinement
  mdp::MaxEntOptions maxent;  // the exact solves of the refinement (alpha = the field's)
  // Ceres L-BFGS stops when
  //   |C_{i+1} - C_i| <= function_tolerance * C_i               (relative cost change), or
  //   max_j |dC / dlambda_j| <= gradient_tolerance              (absolute gradient), or
  //   |step|_2 <= parameter_tolerance (|lambda|_2 + parameter_tolerance), or
  // after max_iterations; any of them is a usable result (the refinement
  // never returns a schedule costing more than the lattice one).
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  int max_iterations = 60;
  // The Hessian-vector product H(l) v of the gradient is the central
  // difference (E[phi](l + h u) - E[phi](l - h u)) |v| / (2 h), u = v / |v|:
  // truncation O(h^2 theta'''), rounding O(Bellman residual / h); h = 1e-4
  // balances them at ~1e-8 for the 1e-12 default residual.
  double hessian_step = 1e-4;

  bool IsValid(std::string* why) const;
};

struct RegretOptimalScheduleSummary {
  int lattice_nodes = 0;
  int steps_per_node = 0;   // stencil size of the layered graph, the stay included
  double lattice_cost = 0;  // DP minimum: sum of B from the field's gains and E[phi]
  double lattice_seconds = 0;
  bool refined = false;           // the refinement ran and lowered the cost
  double initial_exact_cost = 0;  // the lattice schedule's cost from exact solves
  double refined_cost = 0;        // after the refinement (= initial when it did not help)
  int refine_iterations = 0;
  int cost_evaluations = 0;
  std::string refine_message;  // Ceres' termination
  double refine_seconds = 0;
  // RegretOptimalSchedule: which start the kept refinement came from ("lattice" or
  // "straight line"; the fields above describe that one) and the other's result.
  std::string start;
  double other_start_cost = 0;

  std::string BriefReport() const;
};

// The exact DP minimum on the field's grid. from and to must be grid nodes
// (to 1e-9 of a cell); throws taskgeo::Error naming them otherwise, or when
// `to` is out of reach in K steps of the radius.
Schedule LatticeOptimalSchedule(const geometry::MetricField& field, const Eigen::VectorXd& from,
                                const Eigen::VectorXd& to, const RegretOptimalScheduleOptions& options = {},
                                RegretOptimalScheduleSummary* summary = nullptr);

// Ceres refinement of the interior points with the exact Bregman cost.
Schedule RefineOptimalSchedule(const mdp::Mdp& mdp, const Schedule& initial, double alpha,
                               const RegretOptimalScheduleOptions& options = {},
                               RegretOptimalScheduleSummary* summary = nullptr);

// The lattice DP, then (when options.refine) the refinement from the DP
// schedule and from the straight line, keeping the cheaper.
Schedule RegretOptimalSchedule(const mdp::Mdp& mdp, const geometry::MetricField& field, const Eigen::VectorXd& from,
                               const Eigen::VectorXd& to, const RegretOptimalScheduleOptions& options = {},
                               RegretOptimalScheduleSummary* summary = nullptr);

}  // namespace taskgeo::curricula
