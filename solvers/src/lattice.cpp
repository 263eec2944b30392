#include "taskgeo/solvers/lattice.h"

#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/graph/dijkstra_shortest_paths.hpp>
#include <boost/property_map/property_map.hpp>
#include <cmath>
#include <limits>
#include <sstream>

#include "common.h"
#include "taskgeo/core/error.h"

namespace taskgeo::solvers {

bool LatticeOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (stencil != 4 && stencil != 8 && stencil != 16 && stencil != 32)
    return fail("lattice: stencil must be 4, 8, 16 or 32, got " + std::to_string(stencil));
  if (axes.empty() && resolution < 2) return fail("lattice: resolution must be >= 2");
  if (!axes.empty() && axes.size() != 2) return fail("lattice: axes must hold 2 axes");
  for (const auto& a : axes) {
    if (a.size() < 2) return fail("lattice: every axis needs at least 2 nodes");
    for (size_t i = 1; i < a.size(); ++i)
      if (!(a[i] > a[i - 1])) return fail("lattice: axes must be strictly increasing");
  }
  if (lower.size() != upper.size()) return fail("lattice: lower and upper must both be given or both empty");
  if (!(margin >= 0)) return fail("lattice: margin must be >= 0");
  if (!(edge_tolerance > 0) || max_edge_depth < 0) return fail("lattice: edge_tolerance must be > 0, max_edge_depth >= 0");
  if (!(regularization >= 0) || !std::isfinite(regularization)) return fail("lattice: regularization must be >= 0");
  return true;
}

LatticeSolver::LatticeSolver(LatticeOptions options) : options_(std::move(options)) {
  std::string why;
  Require(options_.IsValid(&why), why);
}

std::vector<std::pair<int, int>> StencilOffsets(int stencil) {
  std::vector<std::pair<int, int>> base = {{1, 0}};
  if (stencil >= 8) base.push_back({1, 1});
  if (stencil >= 16) base.push_back({1, 2});
  if (stencil >= 32) {
    base.push_back({1, 3});
    base.push_back({2, 3});
  }
  // Each primitive direction (a, b) with its reflections and the swap (b, a).
  std::vector<std::pair<int, int>> out;
  for (auto [a, b] : base)
    for (int swap = 0; swap < (a == b ? 1 : 2); ++swap) {
      const int p = swap ? b : a, q = swap ? a : b;
      for (int sp : {1, -1})
        for (int sq : {1, -1}) {
          if ((p == 0 && sp < 0) || (q == 0 && sq < 0)) continue;
          out.push_back({sp * p, sq * q});
        }
    }
  Require(static_cast<int>(out.size()) == stencil, "lattice: internal stencil size mismatch");
  return out;
}

namespace {

struct EdgeWeight {
  double weight;
};
using Graph = boost::compressed_sparse_row_graph<boost::directedS, boost::no_property, EdgeWeight>;

struct TargetReached {};
class StopAtTarget : public boost::default_dijkstra_visitor {
 public:
  StopAtTarget(size_t target, int64_t* examined) : target_(target), examined_(examined) {}
  template <class G>
  void examine_vertex(size_t u, const G&) {
    ++*examined_;
    if (u == target_) throw TargetReached{};
  }

 private:
  size_t target_;
  int64_t* examined_;
};

std::vector<double> Axis(double lo, double hi, int n) {
  std::vector<double> a(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) a[static_cast<size_t>(i)] = (lo * (n - 1 - i) + hi * i) / (n - 1);
  return a;
}

std::vector<std::vector<double>> LatticeAxes(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                             const Eigen::VectorXd& to, const LatticeOptions& o) {
  if (!o.axes.empty()) return o.axes;
  const geometry::Domain& d = metric.domain();
  std::vector<std::vector<double>> axes;
  const double spread = o.margin * (from - to).cwiseAbs().maxCoeff();
  for (int k = 0; k < 2; ++k) {
    double lo, hi;
    if (o.lower.size()) {
      lo = o.lower[k];
      hi = o.upper[k];
    } else {
      lo = std::min(from[k], to[k]) - spread;
      hi = std::max(from[k], to[k]) + spread;
      // A closed finite bound is the box's edge; an open one is kept at a
      // distance (half the way from the nearest endpoint to the bound).
      if (std::isfinite(d.lower[k]))
        lo = d.open ? std::max(lo, 0.5 * (d.lower[k] + std::min(from[k], to[k]))) : d.lower[k];
      if (std::isfinite(d.upper[k]))
        hi = d.open ? std::min(hi, 0.5 * (d.upper[k] + std::max(from[k], to[k]))) : d.upper[k];
    }
    Require(lo < hi, "lattice: empty box on axis " + std::to_string(k));
    axes.push_back(Axis(lo, hi, o.resolution));
  }
  return axes;
}

}  // namespace

GeodesicResult LatticeSolver::Solve(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                    const Eigen::VectorXd& to, const geometry::Path* initial) const {
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  internal::CheckProblem(metric, from, to, initial, name());
  Require(metric.dimension() == 2, "lattice: only 2-D metrics are supported; " + metric.name() + " has dimension " +
                                       std::to_string(metric.dimension()));
  const LatticeOptions& o = options_;
  const auto axes = LatticeAxes(metric, from, to, o);
  const auto& ax = axes[0];
  const auto& ay = axes[1];
  const int nx = static_cast<int>(ax.size()), ny = static_cast<int>(ay.size());
  const size_t grid_nodes = size_t(nx) * size_t(ny);
  auto node_point = [&](int i, int j) { return Eigen::Vector2d(ax[static_cast<size_t>(i)], ay[static_cast<size_t>(j)]); };
  for (const Eigen::VectorXd* p : {&from, &to})
    Require((*p)[0] >= ax.front() && (*p)[0] <= ax.back() && (*p)[1] >= ay.front() && (*p)[1] <= ay.back(),
            "lattice: an endpoint lies outside the lattice box");

  // The speed integrand at the grid nodes, per stencil direction, needs g there.
  std::vector<Eigen::MatrixXd> node_g(grid_nodes);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      node_g[size_t(i) * size_t(ny) + size_t(j)] = geometry::Regularized(metric.G(node_point(i, j)), o.regularization);

  // Adaptive Simpson for int_0^1 sqrt(d^T g(a + s d) d) ds; ga, gb: cached
  // end metrics (or null). Interval [l, r] is accepted when its two halves'
  // Simpson sums differ from its own by <= 15 * edge_tolerance * (r - l) * S,
  // S the largest estimate of the whole edge so far.
  auto edge_length = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::MatrixXd* ga,
                         const Eigen::MatrixXd* gb) {
    const Eigen::Vector2d d = b - a;
    auto speed_of = [&](const Eigen::MatrixXd& g) { return std::sqrt(std::max(0.0, d.dot(g * d))); };
    auto speed = [&](double t) { return speed_of(geometry::Regularized(metric.G(a + t * d), o.regularization)); };
    struct Interval {
      double l, r, fl, fm, fr, whole;
      int depth;
    };
    const double f0 = ga ? speed_of(*ga) : speed(0.0), f1 = gb ? speed_of(*gb) : speed(1.0), fh = speed(0.5);
    std::vector<Interval> stack = {{0.0, 1.0, f0, fh, f1, (f0 + 4 * fh + f1) / 6, 0}};
    double total = 0, scale = stack.front().whole;
    while (!stack.empty()) {
      const Interval I = stack.back();
      stack.pop_back();
      const double m = 0.5 * (I.l + I.r), w = I.r - I.l;
      const double fa = speed(0.5 * (I.l + m)), fb = speed(0.5 * (m + I.r));
      const double left = w / 12 * (I.fl + 4 * fa + I.fm), right = w / 12 * (I.fm + 4 * fb + I.fr);
      const double refined = left + right;
      scale = std::max(scale, total + refined);
      if (I.depth >= o.max_edge_depth || std::abs(refined - I.whole) <= 15 * o.edge_tolerance * w * scale) {
        total += refined + (refined - I.whole) / 15;
      } else {
        stack.push_back({I.l, m, I.fl, fa, I.fm, left, I.depth + 1});
        stack.push_back({m, I.r, I.fm, fb, I.fr, right, I.depth + 1});
      }
    }
    return total;
  };

  std::vector<std::pair<size_t, size_t>> edges;
  std::vector<EdgeWeight> weights;
  const auto offsets = StencilOffsets(o.stencil);
  edges.reserve(grid_nodes * offsets.size());
  weights.reserve(grid_nodes * offsets.size());
  auto add = [&](size_t u, size_t v, double w) {
    edges.push_back({u, v});
    weights.push_back({w});
    edges.push_back({v, u});
    weights.push_back({w});
  };
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const size_t u = size_t(i) * size_t(ny) + size_t(j);
      for (auto [di, dj] : offsets) {
        // Each undirected edge once: from the node where (di, dj) points "forward".
        if (di < 0 || (di == 0 && dj < 0)) continue;
        const int i2 = i + di, j2 = j + dj;
        if (i2 < 0 || i2 >= nx || j2 < 0 || j2 >= ny) continue;
        const size_t v = size_t(i2) * size_t(ny) + size_t(j2);
        add(u, v, edge_length(node_point(i, j), node_point(i2, j2), &node_g[u], &node_g[v]));
      }
    }
  // The endpoints: a grid node if they sit on one, else an extra vertex
  // joined to the 4 x 4 block of nodes around it.
  size_t next_vertex = grid_nodes;
  auto attach = [&](const Eigen::VectorXd& p) -> size_t {
    auto locate = [](const std::vector<double>& a, double x) {
      const size_t c = static_cast<size_t>(std::upper_bound(a.begin(), a.end(), x) - a.begin());
      return static_cast<int>(std::min(a.size() - 2, c == 0 ? 0 : c - 1));
    };
    const int ci = locate(ax, p[0]), cj = locate(ay, p[1]);
    for (int i = ci; i <= ci + 1; ++i)
      for (int j = cj; j <= cj + 1; ++j)
        if ((node_point(i, j) - p).norm() <= 1e-12 * (1 + p.norm())) return size_t(i) * size_t(ny) + size_t(j);
    const size_t vertex = next_vertex++;
    for (int i = std::max(0, ci - 1); i <= std::min(nx - 1, ci + 2); ++i)
      for (int j = std::max(0, cj - 1); j <= std::min(ny - 1, cj + 2); ++j) {
        const size_t v = size_t(i) * size_t(ny) + size_t(j);
        add(vertex, v, edge_length(p, node_point(i, j), nullptr, &node_g[v]));
      }
    return vertex;
  };
  const size_t source = attach(from), target = attach(to);
  const size_t num_vertices = next_vertex;
  std::vector<Eigen::Vector2d> vertex_point(num_vertices);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) vertex_point[size_t(i) * size_t(ny) + size_t(j)] = node_point(i, j);
  if (source >= grid_nodes) vertex_point[source] = from;
  if (target >= grid_nodes) vertex_point[target] = to;

  const Graph graph(boost::edges_are_unsorted_multi_pass, edges.begin(), edges.end(), weights.begin(), num_vertices);
  std::vector<size_t> predecessor(num_vertices);
  std::vector<double> distance(num_vertices, std::numeric_limits<double>::infinity());
  int64_t examined = 0;
  try {
    boost::dijkstra_shortest_paths(graph, source,
                                   boost::predecessor_map(boost::make_iterator_property_map(
                                                              predecessor.begin(), boost::get(boost::vertex_index, graph)))
                                       .distance_map(boost::make_iterator_property_map(
                                           distance.begin(), boost::get(boost::vertex_index, graph)))
                                       .weight_map(boost::get(&EdgeWeight::weight, graph))
                                       .visitor(StopAtTarget(target, &examined)));
  } catch (const TargetReached&) {
  }

  SolverSummary s;
  s.solver = name();
  s.regularization = o.regularization;
  s.iterations = 1;
  geometry::Path path;
  if (!std::isfinite(distance[target])) {
    s.termination = TerminationType::kFailure;
    s.message = "the end is unreachable on the lattice";
    path = geometry::StraightPath(from, to, 2, geometry::PathInterpolation::kLinear);
    return internal::Finish(metric, std::move(path), std::move(s), evaluations, clock);
  }
  std::vector<size_t> route;
  for (size_t v = target;; v = predecessor[v]) {
    route.push_back(v);
    if (v == source) break;
  }
  std::reverse(route.begin(), route.end());
  path.interpolation = geometry::PathInterpolation::kLinear;
  path.points.resize(static_cast<Eigen::Index>(route.size()), 2);
  path.times.resize(static_cast<Eigen::Index>(route.size()));
  Eigen::VectorXd euclid(static_cast<Eigen::Index>(route.size()));
  for (size_t k = 0; k < route.size(); ++k) {
    path.points.row(static_cast<Eigen::Index>(k)) = vertex_point[route[k]].transpose();
    path.times[static_cast<Eigen::Index>(k)] = distance[route[k]];
    euclid[static_cast<Eigen::Index>(k)] =
        k ? euclid[static_cast<Eigen::Index>(k - 1)] + (vertex_point[route[k]] - vertex_point[route[k - 1]]).norm() : 0;
  }
  // Times at constant metric speed; where an edge has zero metric length
  // (eps = 0 on a degenerate metric) constant Euclidean speed instead.
  path.times /= distance[target];
  bool increasing = true;
  for (Eigen::Index k = 1; k < path.times.size(); ++k) increasing = increasing && path.times[k] > path.times[k - 1];
  if (!increasing) path.times = euclid / euclid[euclid.size() - 1];
  path.times[0] = 0;
  path.times[path.times.size() - 1] = 1;
  s.termination = TerminationType::kConverged;
  s.tolerance_met = true;
  std::ostringstream msg;
  msg.precision(12);
  msg << "Dijkstra (Boost.Graph) on " << nx << " x " << ny << " nodes, " << o.stencil << "-neighbour stencil, "
      << edges.size() / 2 << " edges, " << examined << " vertices settled; lattice distance " << distance[target];
  s.message = msg.str();
  GeodesicResult result = internal::Finish(metric, std::move(path), std::move(s), evaluations, clock);
  // The polyline's length by the edges' adaptive quadrature: 4 Gauss nodes
  // per edge (path.h) misjudge an edge that crosses a sampled wall.
  result.summary.length = distance[target];
  return result;
}

}  // namespace taskgeo::solvers
