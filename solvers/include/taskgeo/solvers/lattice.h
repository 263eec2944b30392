#pragma once
// Lattice geodesics: Dijkstra's algorithm (Boost.Graph) on a 2-D or 3-D grid of
// lambda, each node joined to its stencil neighbours by straight edges
// weighted by their metric length
//   w(a, b) = int_0^1 sqrt((b - a)^T (g(a + s (b - a)) + eps I) (b - a)) ds
// (adaptive Simpson to a relative edge_tolerance; the end values are cached
// per grid node, so a smooth edge costs 3 metric evaluations, while an edge
// through the one-cell-wide wall of a sampled ridge, where g changes by
// e^40 within a cell, gets as many as it needs). Edges are weighed lazily:
// only those out of the vertices Dijkstra settles before it reaches the
// target, each once, with the integrand from Metric::SquaredSpeed (which
// SampledMetric computes without forming g as a dynamic matrix).
// Stencils: 4 neighbours (the paper's moves), 8 (+ diagonals), 16 (+ knight
// moves (1, 2)), 32 (+ (1, 3), (2, 3)); in 3-D 6 (the axes), 18 (+ the
// face diagonals) or 26 (+ the body diagonals: all of {-1, 0, 1}^3). A lattice path can only turn
// between stencil directions, so its length overestimates the geodesic
// distance by a metrication error set by the widest angle between
// neighbouring directions (~8 % for 4, ~2.7 % for 16, ~1.3 % for 32 in the
// worst direction of a flat metric) plus O(h) from the grid spacing: it is
// a global route finder (it cannot get trapped on the wrong side of a
// ridge), not a precise length.
// The summary's length is the Dijkstra distance (the polyline's length by
// the edges' adaptive quadrature), not path.h's fixed 4-node rule.
// Endpoints off the grid are joined by straight edges to every node of the
// 4 x 4 (4 x 4 x 4) block of nodes around them.
#include <string>
#include <vector>

#include "taskgeo/solvers/geodesic_solver.h"

namespace taskgeo::solvers {

struct LatticeOptions {
  // 2-D: 4, 8, 16 or 32; 3-D: 6, 18 or 26; 0: 16 in 2-D, 26 in 3-D.
  int stencil = 0;
  // The grid: explicit axes (e.g. a sampled field's own nodes), or
  // `resolution` equally spaced nodes per axis over the box [lower, upper].
  std::vector<std::vector<double>> axes;
  int resolution = 0;  // 0: 101 in 2-D, 21 in 3-D (about 10^4 nodes)
  // Empty: each axis spans the domain where its bounds are finite and
  // closed; otherwise the endpoints' range widened by margin times the
  // largest endpoint separation on either side (kept inside an open bound).
  Eigen::VectorXd lower, upper;
  double margin = 0.5;
  // Adaptive Simpson: an interval of width w (edge = 1) is accepted when
  // its halves change its sum by |S_halves - S_w| <= 15 edge_tolerance w S_edge,
  // S_edge the edge's estimated length, or after max_edge_depth bisections.
  double edge_tolerance = 1e-6;
  int max_edge_depth = 16;
  double regularization = 1e-14;  // eps of g + eps I (absolute)
  bool IsValid(std::string* why) const;
};

class LatticeSolver : public GeodesicSolver {
 public:
  explicit LatticeSolver(LatticeOptions options = {});
  std::string name() const override { return "lattice"; }
  // The initial path is not used: Dijkstra needs no start.
  GeodesicResult Solve(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                       const geometry::Path* initial = nullptr) const override;
  const LatticeOptions& options() const { return options_; }

 private:
  LatticeOptions options_;
};

// The stencil's directions (integer offsets), one per neighbour.
// 2-D stencils give 2 entries per offset, 3-D ones 3.
std::vector<std::vector<int>> StencilOffsets(int stencil);
// The dimension a stencil is for: 2 (4, 8, 16, 32), 3 (6, 18, 26), -1 for
// 0 (the dimension's default), 0 for any other number.
int StencilDimension(int stencil);

}  // namespace taskgeo::solvers
