#include "taskgeo/solvers/lattice.h"

#include <boost/graph/dijkstra_shortest_paths.hpp>
#include <boost/iterator/counting_iterator.hpp>
#include <boost/iterator/iterator_facade.hpp>
#include <boost/property_map/property_map.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common.h"
#include "taskgeo/core/bisection.h"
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

// The lattice as an implicit Boost.Graph (IncidenceGraph, VertexListGraph):
// vertices are the grid nodes i ny + j, then the off-grid endpoints, and a
// vertex's out-edges are generated from the stencil, so no edge list is
// built (on 101 x 101 nodes with 16 neighbours, building the list and its
// compressed-sparse-row copy took longer than the search itself).
class StencilGraph {
 public:
  struct Edge {
    size_t source, target;
    size_t id;  // the undirected edge: its slot in the weight cache
    bool operator==(const Edge& o) const { return source == o.source && target == o.target; }
    bool operator!=(const Edge& o) const { return !(*this == o); }
  };
  class out_edge_iterator;
  // What boost::graph_traits reads.
  using vertex_descriptor = size_t;
  using edge_descriptor = Edge;
  using directed_category = boost::directed_tag;
  using edge_parallel_category = boost::disallow_parallel_edge_tag;
  struct traversal_category : boost::incidence_graph_tag, boost::vertex_list_graph_tag {};
  using vertex_iterator = boost::counting_iterator<size_t>;
  using vertices_size_type = size_t;
  using degree_size_type = size_t;
  static size_t null_vertex() { return std::numeric_limits<size_t>::max(); }

  StencilGraph(int nx, int ny, const std::vector<std::pair<int, int>>& offsets) : nx_(nx), ny_(ny) {
    // Dijkstra breaks ties between routes of equal length by the order of
    // the out-edges, and the grid world's rank-one triangles are full of
    // such ties: lower-numbered neighbours first (ascending), then the
    // higher ones in stencil order, the order of the edge list this graph
    // replaced, so the routes did not change with it.
    std::vector<std::pair<int, int>> lower, higher;
    for (auto o : offsets) (IsForward(o) ? higher : lower).push_back(o);
    std::sort(lower.begin(), lower.end(), [&](auto a, auto b) { return Shift(a) < Shift(b); });
    directions_ = lower;
    directions_.insert(directions_.end(), higher.begin(), higher.end());
    // An edge's id: (its lower-numbered end) * stencil / 2 + (the index of
    // its direction, taken from there, among the forward directions).
    for (auto [di, dj] : directions_) {
      const std::pair<int, int> forward = IsForward({di, dj}) ? std::make_pair(di, dj) : std::make_pair(-di, -dj);
      forward_index_.push_back(static_cast<int>(std::find(higher.begin(), higher.end(), forward) - higher.begin()));
      edges_ += size_t(nx - std::abs(di)) * size_t(ny - std::abs(dj));
    }
    edges_ /= 2;
  }
  // A vertex off the grid, joined to the nodes (i, j) with i0 <= i < i0 + 4,
  // j0 <= j < j0 + 4 that lie on the grid.
  size_t AddEndpoint(int i0, int j0) {
    blocks_.push_back({i0, j0});
    for (int i = std::max(0, i0); i < std::min(nx_, i0 + 4); ++i) edges_ += size_t(std::min(ny_, j0 + 4) - std::max(0, j0));
    return grid_nodes() + blocks_.size() - 1;
  }
  size_t grid_nodes() const { return size_t(nx_) * size_t(ny_); }
  size_t vertices() const { return grid_nodes() + blocks_.size(); }
  size_t edges() const { return edges_; }
  size_t edge_ids() const { return grid_nodes() * directions_.size() / 2 + 16 * blocks_.size(); }
  int slots(size_t u) const { return u < grid_nodes() ? static_cast<int>(directions_.size() + blocks_.size()) : 16; }
  // The slot-th candidate out-edge of u; false where it would leave the grid.
  bool OutEdge(size_t u, int slot, Edge* e) const {
    const size_t half = directions_.size() / 2, block_ids = grid_nodes() * half;
    if (u >= grid_nodes()) {
      const size_t b = u - grid_nodes();
      const int i = blocks_[b].first + slot / 4, j = blocks_[b].second + slot % 4;
      if (i < 0 || i >= nx_ || j < 0 || j >= ny_) return false;
      *e = {u, Node(i, j), block_ids + 16 * b + size_t(slot)};
      return true;
    }
    const int i = static_cast<int>(u / size_t(ny_)), j = static_cast<int>(u % size_t(ny_));
    const size_t k = size_t(slot);
    if (k < directions_.size()) {
      const auto [di, dj] = directions_[k];
      if (i + di < 0 || i + di >= nx_ || j + dj < 0 || j + dj >= ny_) return false;
      const size_t v = Node(i + di, j + dj);
      *e = {u, v, std::min(u, v) * half + size_t(forward_index_[k])};
      return true;
    }
    const size_t b = k - directions_.size();
    const int bi = i - blocks_[b].first, bj = j - blocks_[b].second;
    if (bi < 0 || bi >= 4 || bj < 0 || bj >= 4) return false;
    *e = {u, grid_nodes() + b, block_ids + 16 * b + size_t(4 * bi + bj)};
    return true;
  }

 private:
  static bool IsForward(std::pair<int, int> o) { return o.first > 0 || (o.first == 0 && o.second > 0); }
  int Shift(std::pair<int, int> o) const { return o.first * ny_ + o.second; }
  size_t Node(int i, int j) const { return size_t(i) * size_t(ny_) + size_t(j); }
  int nx_, ny_;
  std::vector<std::pair<int, int>> directions_;
  std::vector<int> forward_index_;
  std::vector<std::pair<int, int>> blocks_;  // each endpoint's 4 x 4 block origin
  size_t edges_ = 0;
};

class StencilGraph::out_edge_iterator
    : public boost::iterator_facade<out_edge_iterator, Edge, boost::forward_traversal_tag, Edge> {
 public:
  out_edge_iterator() = default;
  out_edge_iterator(const StencilGraph* g, size_t u, int slot) : g_(g), u_(u), slot_(slot) { Skip(); }

 private:
  friend class boost::iterator_core_access;
  void Skip() {
    while (slot_ < g_->slots(u_) && !g_->OutEdge(u_, slot_, &edge_)) ++slot_;
  }
  void increment() {
    ++slot_;
    Skip();
  }
  bool equal(const out_edge_iterator& o) const { return u_ == o.u_ && slot_ == o.slot_; }
  Edge dereference() const { return edge_; }
  const StencilGraph* g_ = nullptr;
  size_t u_ = 0;
  int slot_ = 0;
  Edge edge_{};
};

// The free functions Boost.Graph's concepts ask for (found by ADL).
std::pair<StencilGraph::out_edge_iterator, StencilGraph::out_edge_iterator> out_edges(size_t u, const StencilGraph& g) {
  return {StencilGraph::out_edge_iterator(&g, u, 0), StencilGraph::out_edge_iterator(&g, u, g.slots(u))};
}
size_t out_degree(size_t u, const StencilGraph& g) {
  const auto [b, e] = out_edges(u, g);
  return static_cast<size_t>(std::distance(b, e));
}
size_t source(const StencilGraph::Edge& e, const StencilGraph&) { return e.source; }
size_t target(const StencilGraph::Edge& e, const StencilGraph&) { return e.target; }
std::pair<StencilGraph::vertex_iterator, StencilGraph::vertex_iterator> vertices(const StencilGraph& g) {
  return {StencilGraph::vertex_iterator(0), StencilGraph::vertex_iterator(g.vertices())};
}
size_t num_vertices(const StencilGraph& g) { return g.vertices(); }

// A readable property map that weighs an edge when Dijkstra first asks for it.
template <class Weigh>
struct LazyWeightMap {
  using key_type = StencilGraph::Edge;
  using value_type = double;
  using reference = double;
  using category = boost::readable_property_map_tag;
  Weigh* weigh;
  friend double get(const LazyWeightMap& m, const key_type& e) { return (*m.weigh)(e); }
};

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

  std::vector<Eigen::Vector2d> vertex_point;
  vertex_point.reserve(grid_nodes + 2);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) vertex_point.push_back(node_point(i, j));

  // The speed integrand at the grid nodes, per stencil direction, needs g
  // there: each node's g once, when an edge at it is first weighed.
  std::vector<Eigen::Matrix2d> node_g(grid_nodes);
  std::vector<char> node_g_known(grid_nodes, 0);
  auto cached_g = [&](size_t v) -> const Eigen::Matrix2d* {
    if (v >= grid_nodes) return nullptr;
    if (!node_g_known[v]) {
      node_g[v] = metric.G(vertex_point[v]);
      node_g_known[v] = 1;
    }
    return &node_g[v];
  };

  // Adaptive Simpson for int_0^1 sqrt(d^T (g(a + s d) + eps I) d) ds; ga, gb:
  // cached end metrics (or null). Interval [l, r] is accepted when its two
  // halves' Simpson sums differ from its own by <= 15 * edge_tolerance * (r - l) * S,
  // S the largest estimate of the whole edge so far.
  struct Interval {
    double l, r, fl, fm, fr, whole;
  };
  // Reused across edges: weighing an edge allocates nothing.
  Eigen::VectorXd point(2), direction(2);
  Bisection<Interval> bisection;
  auto edge_length = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Matrix2d* ga,
                         const Eigen::Matrix2d* gb) {
    const Eigen::Vector2d d = b - a;
    direction = d;
    const double eps_d2 = o.regularization * d.squaredNorm();
    auto speed_of = [&](const Eigen::Matrix2d& g) { return std::sqrt(std::max(0.0, d.dot(g * d) + eps_d2)); };
    auto speed = [&](double t) {
      point = a + t * d;
      return std::sqrt(std::max(0.0, metric.SquaredSpeed(point, direction) + eps_d2));
    };
    const double f0 = ga ? speed_of(*ga) : speed(0.0), f1 = gb ? speed_of(*gb) : speed(1.0), fh = speed(0.5);
    const Interval all{0.0, 1.0, f0, fh, f1, (f0 + 4 * fh + f1) / 6};
    double total = 0, scale = all.whole;
    auto split = [&](const Interval& I) {
      const double m = 0.5 * (I.l + I.r), w = I.r - I.l;
      const double fa = speed(0.5 * (I.l + m)), fb = speed(0.5 * (m + I.r));
      const double left = w / 12 * (I.fl + 4 * fa + I.fm), right = w / 12 * (I.fm + 4 * fb + I.fr);
      return std::make_pair(Interval{I.l, m, I.fl, fa, I.fm, left}, Interval{m, I.r, I.fm, fb, I.fr, right});
    };
    auto accept = [&](const Interval& I, const Interval& left, const Interval& right, int depth) {
      const double refined = left.whole + right.whole, w = I.r - I.l;
      scale = std::max(scale, total + refined);
      if (depth < o.max_edge_depth && !(std::abs(refined - I.whole) <= 15 * o.edge_tolerance * w * scale)) return false;
      total += refined + (refined - I.whole) / 15;
      return true;
    };
    bisection.Run(all, split, accept, BisectionOrder::kRightFirst);
    return total;
  };

  // The endpoints: a grid node if they sit on one, else an extra vertex
  // joined to the 4 x 4 block of nodes around it.
  StencilGraph graph(nx, ny, StencilOffsets(o.stencil));
  auto attach = [&](const Eigen::VectorXd& p) -> size_t {
    auto locate = [](const std::vector<double>& a, double x) {
      const size_t c = static_cast<size_t>(std::upper_bound(a.begin(), a.end(), x) - a.begin());
      return static_cast<int>(std::min(a.size() - 2, c == 0 ? 0 : c - 1));
    };
    const int ci = locate(ax, p[0]), cj = locate(ay, p[1]);
    for (int i = ci; i <= ci + 1; ++i)
      for (int j = cj; j <= cj + 1; ++j)
        if ((node_point(i, j) - p).norm() <= 1e-12 * (1 + p.norm())) return size_t(i) * size_t(ny) + size_t(j);
    vertex_point.push_back(p);
    return graph.AddEndpoint(ci - 1, cj - 1);
  };
  const size_t source = attach(from), target = attach(to);
  const size_t num_vertices = graph.vertices();

  // Edge weights on demand: Dijkstra asks only for the edges out of the
  // vertices it settles before it reaches the target (the costly edges
  // through a sampled wall are mostly beyond it), each undirected edge once.
  std::vector<double> weights(graph.edge_ids(), std::numeric_limits<double>::quiet_NaN());
  int64_t weighed = 0;
  auto weigh = [&](const StencilGraph::Edge& e) {
    double& w = weights[e.id];
    if (std::isnan(w)) {
      // In one direction whichever end Dijkstra reaches first (the adaptive
      // quadrature is not exactly symmetric): from the lower-numbered grid
      // node, or from the endpoint off the grid.
      size_t u = std::min(e.source, e.target), v = std::max(e.source, e.target);
      if (v >= grid_nodes) std::swap(u, v);
      w = edge_length(vertex_point[u], vertex_point[v], cached_g(u), cached_g(v));
      ++weighed;
    }
    return w;
  };
  std::vector<size_t> predecessor(num_vertices);
  std::vector<double> distance(num_vertices, std::numeric_limits<double>::infinity());
  int64_t examined = 0;
  try {
    boost::dijkstra_shortest_paths(
        graph, source,
        boost::predecessor_map(boost::make_iterator_property_map(predecessor.begin(), boost::typed_identity_property_map<size_t>()))
            .distance_map(boost::make_iterator_property_map(distance.begin(), boost::typed_identity_property_map<size_t>()))
            .vertex_index_map(boost::typed_identity_property_map<size_t>())
            .weight_map(LazyWeightMap<decltype(weigh)>{&weigh})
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
      << graph.edges() << " edges (" << weighed << " weighed), " << examined << " vertices settled; lattice distance "
      << distance[target];
  s.message = msg.str();
  GeodesicResult result = internal::Finish(metric, std::move(path), std::move(s), evaluations, clock);
  // The polyline's length by the edges' adaptive quadrature: 4 Gauss nodes
  // per edge (path.h) misjudge an edge that crosses a sampled wall.
  result.summary.length = distance[target];
  return result;
}

}  // namespace taskgeo::solvers
