#pragma once
// The Riemannian distance map from a source, d(x) = min over paths from the
// source to x of their length, on an equally spaced grid in 2-D or 3-D:
// the viscosity solution of the eikonal equation grad d^T g^-1 grad d = 1,
// by fast marching on adaptive stencils (Mirebeau's scheme for Riemannian
// metrics, "Riemannian fast-marching on Cartesian grids using Voronoi's
// first reduction of quadratic forms", SIAM J. Numer. Anal. 2019).
//
// Scheme. In grid-index coordinates (lambda_k = lower_k + h_k i_k) the
// inverse metric D = (H (g + eps I) H)^-1, H = diag(h) (its eigenvalues
// floored at 1e-14 of the largest, a condition of 1e14), is decomposed by
// Selling's algorithm as D = sum_j rho_j e_j e_j^T with rho_j >= 0 and
// integer offsets e_j (3 in 2-D, 6 in 3-D; the obtuse superbase of D gives
// them), so grad d^T D grad d = sum_j rho_j (e_j . grad d)^2 and the
// upwind scheme
//   sum_j rho_j max(0, d(x) - d(x - e_j), d(x) - d(x + e_j))^2 = 1
// is monotone and causal: fast marching (Dijkstra's order) solves it in one
// pass. Where the second upwind node x -/+ 2 e_j is accepted and the map
// decreases along it, the one-sided difference is the second-order one,
// (3 d(x) - 4 d(x - e) + d(x - 2 e)) / 2 (order = 2, the default). An
// offset whose nodes leave the grid drops its term (the scheme stays
// monotone; the boundary is an outflow boundary).
// Factoring (on by default): with d = d0 + tau, d0(x) = |x - source| in
// the constant metric g(source), each upwind difference of d is tau's
// difference plus d0's exact derivative along the offset; d0 carries the
// point source's cone, tau is smooth near the source, and the scheme keeps
// its order there (without it the source's singularity limits the map to
// about first order whatever the differences' order).
// The source: the nodes within source_radius cells (in index units) get the
// length of the straight segment from the source (8-point Gauss-Legendre):
// exact to O(r^3) there, and it removes the point source's singularity from
// the scheme.
//
// Geodesics: the geodesic flow at a node is V = D grad d in the scheme's
// own differences (sum_j rho_j (upwind difference) e_j); backtracking from
// a target along -V (Heun steps of `step` cells, V interpolated
// multilinearly) until the source's neighbourhood gives the globally
// shortest path (up to the grid's resolution), which relaxation or shooting
// can polish (the `eikonal` solver and `auto`, pipeline.h).
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "taskgeo/geometry/metric.h"
#include "taskgeo/geometry/path.h"
#include "taskgeo/solvers/geodesic_solver.h"

namespace taskgeo::solvers {

struct DistanceMapOptions {
  // The grid: explicit equally spaced axes (a sampled field's own nodes), or
  // `resolution` nodes per axis over [lower, upper] (empty: the metric's
  // domain, which must then be a finite closed box).
  std::vector<std::vector<double>> axes;
  int resolution = 0;  // 0: 121 in 2-D, 41 in 3-D
  Eigen::VectorXd lower, upper;
  int order = 2;  // 1: first-order upwind differences only; 2: second order where upwind data allow
  // Additive factoring: d = d0 + tau with d0 the distance in the source's
  // constant metric, whose differences are replaced by its exact gradient.
  bool factoring = true;
  double source_radius = 2.5;     // cells (index units) around the source set from the straight segment
  double step = 0.25;             // backtracking step, cells
  double regularization = 1e-14;  // eps of g + eps I (absolute)
  bool IsValid(std::string* why) const;
};

struct DistanceMapSummary {
  TerminationType termination = TerminationType::kFailure;
  std::string message;
  int64_t nodes = 0, accepted = 0;  // grid nodes; nodes reached (finite distance)
  int64_t metric_evaluations = 0;
  int64_t dropped_terms = 0;  // Selling terms whose offset left the grid
  int64_t floored_nodes = 0;  // nodes whose H g H had eigenvalues below 1e-14 of its largest, raised to it
  int largest_offset = 0;     // the longest offset used, max-norm in cells
  int order = 2;
  double wall_ms = 0;
  std::string interpolant;  // Metric::interpolant()
  std::string BriefReport() const;
};

struct DistanceMap {
  std::vector<std::vector<double>> axes;
  Eigen::VectorXd source;
  // Per node (C order over the axes): the distance (+inf where not reached)
  // and the geodesic flow D grad d in lambda units (dimension() entries).
  std::vector<double> distance, flow;
  // Per node, the upwind node its distance came from (the accepted
  // neighbour whose term carries the largest share of the scheme's sum), -1
  // at the source's nodes and where not reached. Accepted before its child,
  // so following parents always ends at the source: the fallback path where
  // the flow does not lead there (a rank-one metric's free directions).
  std::vector<int64_t> parent;
  DistanceMapSummary summary;

  int dimension() const { return static_cast<int>(axes.size()); }
  // d at any point of the grid's box: tensor-product cubic Lagrange
  // interpolation on the 4^D nodes around it (fewer next to the edge).
  double DistanceAt(const Eigen::VectorXd& lambda) const;
  // The path from the source to `target` by backtracking the flow (polyline,
  // source first). Throws taskgeo::Error where the target is outside the
  // grid, was not reached, or the backtracking does not reach the source.
  geometry::Path Backtrack(const Eigen::VectorXd& target, double step = 0.25) const;
};

// Throws taskgeo::Error on bad options, a source outside the grid, or a
// grid that is not equally spaced.
DistanceMap ComputeDistanceMap(const geometry::Metric& metric, const Eigen::VectorXd& source,
                               const DistanceMapOptions& options = {});

// Selling's decomposition of a symmetric positive definite 2 x 2 or 3 x 3
// matrix: D = sum_j weights[j] offsets[j] offsets[j]^T, weights >= 0,
// integer offsets (3 in 2-D, 6 in 3-D). Throws if D is not positive definite.
void SellingDecomposition(const Eigen::MatrixXd& D, std::vector<double>* weights,
                          std::vector<Eigen::VectorXi>* offsets);

// `eikonal`: the distance map from `from` on a grid over the box of the
// lattice's rule (LatticeOptions::margin about the endpoints, or the given
// axes / lower / upper), backtracked from `to`. The summary's length is the
// map's value at `to`; the path the backtracked polyline.
struct EikonalOptions {
  DistanceMapOptions map;
  double margin = 0.5;  // as LatticeOptions::margin, where map.axes and map.lower are empty
  bool IsValid(std::string* why) const;
};

class EikonalSolver : public GeodesicSolver {
 public:
  explicit EikonalSolver(EikonalOptions options = {});
  std::string name() const override { return "eikonal"; }
  // The initial path is not used.
  GeodesicResult Solve(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                       const geometry::Path* initial = nullptr) const override;
  const EikonalOptions& options() const { return options_; }

 private:
  EikonalOptions options_;
};

}  // namespace taskgeo::solvers
