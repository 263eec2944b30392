#include "taskgeo/solvers/lattice.h"

#include <algorithm>
#include <array>
#include <boost/graph/dijkstra_shortest_paths.hpp>
#include <boost/iterator/counting_iterator.hpp>
#include <boost/iterator/iterator_facade.hpp>
#include <boost/property_map/property_map.hpp>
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
  if (StencilDimension(stencil) == 0)
    return fail(
        "lattice: stencil must be 0 (the dimension's default), 4, 8, 16 or 32 (2-D), or 6, 18 or 26 (3-D), got " +
        std::to_string(stencil));
  if (axes.empty() && resolution != 0 && resolution < 2)
    return fail("lattice: resolution must be 0 (the dimension's default) or >= 2");
  if (!axes.empty() && axes.size() != 2 && axes.size() != 3) return fail("lattice: axes must hold 2 or 3 axes");
  for (const auto& a : axes) {
    if (a.size() < 2) return fail("lattice: every axis needs at least 2 nodes");
    for (size_t i = 1; i < a.size(); ++i)
      if (!(a[i] > a[i - 1])) return fail("lattice: axes must be strictly increasing");
  }
  if (lower.size() != upper.size()) return fail("lattice: lower and upper must both be given or both empty");
  if (!(margin >= 0)) return fail("lattice: margin must be >= 0");
  if (!(edge_tolerance > 0) || max_edge_depth < 0)
    return fail("lattice: edge_tolerance must be > 0, max_edge_depth >= 0");
  if (!(regularization >= 0) || !std::isfinite(regularization)) return fail("lattice: regularization must be >= 0");
  return true;
}

LatticeSolver::LatticeSolver(LatticeOptions options) : options_(std::move(options)) {
  std::string why;
  Require(options_.IsValid(&why), why);
}

int StencilDimension(int stencil) {
  switch (stencil) {
    case 0:
      return -1;
    case 4:
    case 8:
    case 16:
    case 32:
      return 2;
    case 6:
    case 18:
    case 26:
      return 3;
    default:
      return 0;
  }
}

std::vector<std::vector<int>> StencilOffsets(int stencil) {
  Require(StencilDimension(stencil) > 0, "lattice: no stencil of " + std::to_string(stencil) + " neighbours");
  std::vector<std::vector<int>> out;
  if (StencilDimension(stencil) == 3) {
    // The offsets in {-1, 0, 1}^3 with at most 1 (6), 2 (18) or 3 (26) non-zero entries.
    const int most = stencil == 6 ? 1 : (stencil == 18 ? 2 : 3);
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int c = -1; c <= 1; ++c) {
          const int nonzero = (a != 0) + (b != 0) + (c != 0);
          if (nonzero >= 1 && nonzero <= most) out.push_back({a, b, c});
        }
  } else {
    std::vector<std::pair<int, int>> base = {{1, 0}};
    if (stencil >= 8) base.push_back({1, 1});
    if (stencil >= 16) base.push_back({1, 2});
    if (stencil >= 32) {
      base.push_back({1, 3});
      base.push_back({2, 3});
    }
    // Each primitive direction (a, b) with its reflections and the swap (b, a).
    for (auto [a, b] : base)
      for (int swap = 0; swap < (a == b ? 1 : 2); ++swap) {
        const int p = swap ? b : a, q = swap ? a : b;
        for (int sp : {1, -1})
          for (int sq : {1, -1}) {
            if ((p == 0 && sp < 0) || (q == 0 && sq < 0)) continue;
            out.push_back({sp * p, sq * q});
          }
      }
  }
  Require(static_cast<int>(out.size()) == stencil, "lattice: internal stencil size mismatch");
  return out;
}

namespace {

// The lattice as an implicit Boost.Graph (IncidenceGraph, VertexListGraph):
// vertices are the grid nodes (C order), then the off-grid endpoints, and a
// vertex's out-edges are generated from the stencil, so no edge list is
// built: on a fine lattice with a wide stencil, building the list and its
// compressed-sparse-row copy would cost more than the search itself.
class StencilGraph {
 public:
  static constexpr int kMaxDimension = 3;
  using Index = std::array<int, kMaxDimension>;  // a node's or an offset's coordinates, unused ones 0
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

  StencilGraph(const std::vector<int>& sizes, const std::vector<std::vector<int>>& offsets)
      : dimension_(static_cast<int>(sizes.size())) {
    block_ = 1;
    for (int k = 0; k < dimension_; ++k) {
      size_[k] = sizes[static_cast<size_t>(k)];
      block_ *= 4;
    }
    for (int k = dimension_ - 1; k >= 0; --k)
      stride_[k] = k == dimension_ - 1 ? 1 : stride_[k + 1] * size_t(size_[k + 1]);
    // Dijkstra breaks ties between routes of equal length by the order of
    // the out-edges, and the grid world's rank-one triangles are full of
    // such ties: lower-numbered neighbours first (ascending), then the
    // higher ones in stencil order, the order of the edge list this graph
    // replaced, so the routes did not change with it.
    std::vector<Index> lower, higher;
    for (const auto& o : offsets) {
      Index d{};
      std::copy(o.begin(), o.end(), d.begin());
      (IsForward(d) ? higher : lower).push_back(d);
    }
    std::sort(lower.begin(), lower.end(), [&](const Index& a, const Index& b) { return Shift(a) < Shift(b); });
    directions_ = lower;
    directions_.insert(directions_.end(), higher.begin(), higher.end());
    // An edge's id: (its lower-numbered end) * stencil / 2 + (the index of
    // its direction, taken from there, among the forward directions).
    for (const Index& d : directions_) {
      Index forward = d;
      if (!IsForward(d))
        for (int& x : forward) x = -x;
      forward_index_.push_back(static_cast<int>(std::find(higher.begin(), higher.end(), forward) - higher.begin()));
      size_t count = 1;
      for (int k = 0; k < dimension_; ++k) count *= size_t(size_[k] - std::abs(d[k]));
      edges_ += count;
    }
    edges_ /= 2;
  }
  // A vertex off the grid, joined to the nodes of the 4^D block with
  // origin `origin` (4 x 4 in 2-D) that lie on the grid.
  size_t AddEndpoint(const Index& origin) {
    blocks_.push_back(origin);
    size_t count = 1;
    for (int k = 0; k < dimension_; ++k) count *= size_t(std::min(size_[k], origin[k] + 4) - std::max(0, origin[k]));
    edges_ += count;
    return grid_nodes() + blocks_.size() - 1;
  }
  size_t grid_nodes() const { return stride_[0] * size_t(size_[0]); }
  size_t vertices() const { return grid_nodes() + blocks_.size(); }
  size_t edges() const { return edges_; }
  size_t edge_ids() const { return grid_nodes() * directions_.size() / 2 + block_ * blocks_.size(); }
  int slots(size_t u) const {
    return u < grid_nodes() ? static_cast<int>(directions_.size() + blocks_.size()) : static_cast<int>(block_);
  }
  // The slot-th candidate out-edge of u; false where it would leave the grid.
  bool OutEdge(size_t u, int slot, Edge* e) const {
    const size_t half = directions_.size() / 2, block_ids = grid_nodes() * half;
    if (u >= grid_nodes()) {
      // Slot: the block's node in base 4, axis 0 the leading digit.
      const size_t b = u - grid_nodes();
      size_t v = 0;
      for (int k = 0, rest = slot, place = static_cast<int>(block_) / 4; k < dimension_; ++k, place /= 4) {
        const int i = blocks_[b][k] + rest / place;
        rest %= place;
        if (i < 0 || i >= size_[k]) return false;
        v += size_t(i) * stride_[k];
      }
      *e = {u, v, block_ids + block_ * b + size_t(slot)};
      return true;
    }
    const Index at = Coordinates(u);
    const size_t k = size_t(slot);
    if (k < directions_.size()) {
      const Index& d = directions_[k];
      for (int j = 0; j < dimension_; ++j)
        if (at[j] + d[j] < 0 || at[j] + d[j] >= size_[j]) return false;
      const size_t v = size_t(static_cast<std::ptrdiff_t>(u) + Shift(d));
      *e = {u, v, std::min(u, v) * half + size_t(forward_index_[k])};
      return true;
    }
    const size_t b = k - directions_.size();
    size_t in_block = 0;
    for (int j = 0; j < dimension_; ++j) {
      const int offset = at[j] - blocks_[b][j];
      if (offset < 0 || offset >= 4) return false;
      in_block = 4 * in_block + size_t(offset);
    }
    *e = {u, grid_nodes() + b, block_ids + block_ * b + in_block};
    return true;
  }

 private:
  static bool IsForward(const Index& o) {
    for (int x : o)
      if (x != 0) return x > 0;
    return false;
  }
  std::ptrdiff_t Shift(const Index& o) const {
    std::ptrdiff_t shift = 0;
    for (int k = 0; k < dimension_; ++k) shift += std::ptrdiff_t(o[k]) * std::ptrdiff_t(stride_[k]);
    return shift;
  }
  Index Coordinates(size_t u) const {
    Index at{};
    for (int k = 0; k < dimension_; ++k) {
      at[k] = static_cast<int>(u / stride_[k]);
      u %= stride_[k];
    }
    return at;
  }
  int dimension_;
  Index size_{};
  size_t stride_[kMaxDimension] = {};
  size_t block_ = 1;  // 4^D
  std::vector<Index> directions_;
  std::vector<int> forward_index_;
  std::vector<Index> blocks_;  // each endpoint's block origin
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

std::vector<std::vector<double>> LatticeAxes(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                             const Eigen::VectorXd& to, const LatticeOptions& o) {
  if (!o.axes.empty()) return o.axes;
  // About 10^4 nodes by default: 101 per axis in 2-D, 21 in 3-D.
  return internal::BoxAxes(metric, from, to, o.lower, o.upper, o.margin,
                           o.resolution != 0 ? o.resolution : (metric.dimension() == 2 ? 101 : 21), "lattice");
}

// One lattice solve in D dimensions (fixed-size points and metrics), as
// named steps: the grid and its nodes (constructor), Attach each endpoint,
// Search (Dijkstra with lazily weighed edges), and Route (the path).
template <int D>
class Lattice {
 public:
  using Point = Eigen::Matrix<double, D, 1>;
  using Matrix = Eigen::Matrix<double, D, D>;

  Lattice(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
          const LatticeOptions& o, int stencil)
      : metric_(metric), o_(o), axes_(LatticeAxes(metric, from, to, o)), graph_(Sizes(axes_), StencilOffsets(stencil)) {
    Require(static_cast<int>(axes_.size()) == D,
            "lattice: " + std::to_string(axes_.size()) + " axes for a " + std::to_string(D) + "-D metric");
    for (const Eigen::VectorXd* p : {&from, &to})
      for (int k = 0; k < D; ++k)
        Require((*p)[k] >= axes_[size_t(k)].front() && (*p)[k] <= axes_[size_t(k)].back(),
                "lattice: an endpoint lies outside the lattice box");
    grid_nodes_ = graph_.grid_nodes();
    vertex_point_.reserve(grid_nodes_ + 2);
    for (size_t v = 0; v < grid_nodes_; ++v) vertex_point_.push_back(NodePoint(Coordinates(v)));
    node_g_.resize(grid_nodes_);
    node_g_known_.assign(grid_nodes_, 0);
  }

  // An endpoint: a grid node if it sits on one, else an extra vertex joined
  // to the 4^D block of nodes around it.
  size_t Attach(const Eigen::VectorXd& p) {
    StencilGraph::Index cell{};
    for (int k = 0; k < D; ++k) {
      const auto& a = axes_[size_t(k)];
      const size_t c = static_cast<size_t>(std::upper_bound(a.begin(), a.end(), p[k]) - a.begin());
      cell[k] = static_cast<int>(std::min(a.size() - 2, c == 0 ? 0 : c - 1));
    }
    for (int corner = 0; corner < (1 << D); ++corner) {
      StencilGraph::Index at = cell;
      for (int k = 0; k < D; ++k) at[k] += corner >> (D - 1 - k) & 1;
      if ((NodePoint(at) - p).norm() <= 1e-12 * (1 + p.norm())) return Node(at);
    }
    vertex_point_.push_back(p);
    for (int k = 0; k < D; ++k) --cell[k];
    return graph_.AddEndpoint(cell);
  }

  struct Search {
    std::vector<size_t> predecessor;
    std::vector<double> distance;
    int64_t examined = 0;
  };
  // Dijkstra from source until it settles target. Edge weights on demand:
  // Dijkstra asks only for the edges out of the vertices it settles before
  // it reaches the target (the costly edges through a sampled wall are
  // mostly beyond it), each undirected edge once.
  Search Run(size_t source, size_t target) {
    weights_.assign(graph_.edge_ids(), std::numeric_limits<double>::quiet_NaN());
    auto weigh = [&](const StencilGraph::Edge& e) {
      double& w = weights_[e.id];
      if (std::isnan(w)) {
        // In one direction whichever end Dijkstra reaches first (the adaptive
        // quadrature is not exactly symmetric): from the lower-numbered grid
        // node, or from the endpoint off the grid.
        size_t u = std::min(e.source, e.target), v = std::max(e.source, e.target);
        if (v >= grid_nodes_) std::swap(u, v);
        w = EdgeLength(vertex_point_[u], vertex_point_[v], CachedG(u), CachedG(v));
        ++weighed_;
      }
      return w;
    };
    Search s;
    s.predecessor.resize(graph_.vertices());
    s.distance.assign(graph_.vertices(), std::numeric_limits<double>::infinity());
    try {
      boost::dijkstra_shortest_paths(
          graph_, source,
          boost::predecessor_map(
              boost::make_iterator_property_map(s.predecessor.begin(), boost::typed_identity_property_map<size_t>()))
              .distance_map(
                  boost::make_iterator_property_map(s.distance.begin(), boost::typed_identity_property_map<size_t>()))
              .vertex_index_map(boost::typed_identity_property_map<size_t>())
              .weight_map(LazyWeightMap<decltype(weigh)>{&weigh})
              .visitor(StopAtTarget(target, &s.examined)));
    } catch (const TargetReached&) {
    }
    return s;
  }

  // The route source -> target as a linear path, timed at constant metric
  // speed; where an edge has zero metric length (eps = 0 on a degenerate
  // metric) at constant Euclidean speed instead.
  geometry::Path Route(const Search& search, size_t source, size_t target) const {
    std::vector<size_t> route;
    for (size_t v = target;; v = search.predecessor[v]) {
      route.push_back(v);
      if (v == source) break;
    }
    std::reverse(route.begin(), route.end());
    geometry::Path path;
    path.interpolation = geometry::PathInterpolation::kLinear;
    path.points.resize(static_cast<Eigen::Index>(route.size()), D);
    path.times.resize(static_cast<Eigen::Index>(route.size()));
    Eigen::VectorXd euclid(static_cast<Eigen::Index>(route.size()));
    for (size_t k = 0; k < route.size(); ++k) {
      path.points.row(static_cast<Eigen::Index>(k)) = vertex_point_[route[k]].transpose();
      path.times[static_cast<Eigen::Index>(k)] = search.distance[route[k]];
      euclid[static_cast<Eigen::Index>(k)] =
          k ? euclid[static_cast<Eigen::Index>(k - 1)] + (vertex_point_[route[k]] - vertex_point_[route[k - 1]]).norm()
            : 0;
    }
    path.times /= search.distance[target];
    bool increasing = true;
    for (Eigen::Index k = 1; k < path.times.size(); ++k) increasing = increasing && path.times[k] > path.times[k - 1];
    if (!increasing) path.times = euclid / euclid[euclid.size() - 1];
    path.times[0] = 0;
    path.times[path.times.size() - 1] = 1;
    return path;
  }

  std::string Describe(int stencil, const Search& search, double distance) const {
    std::ostringstream msg;
    msg.precision(12);
    msg << "Dijkstra (Boost.Graph) on ";
    for (int k = 0; k < D; ++k) msg << (k ? " x " : "") << axes_[size_t(k)].size();
    msg << " nodes, " << stencil << "-neighbour stencil, " << graph_.edges() << " edges (" << weighed_ << " weighed), "
        << search.examined << " vertices settled; lattice distance " << distance;
    return msg.str();
  }

 private:
  static std::vector<int> Sizes(const std::vector<std::vector<double>>& axes) {
    std::vector<int> n;
    for (const auto& a : axes) n.push_back(static_cast<int>(a.size()));
    return n;
  }
  StencilGraph::Index Coordinates(size_t v) const {
    StencilGraph::Index at{};
    for (int k = D - 1; k >= 0; --k) {
      const size_t n = axes_[size_t(k)].size();
      at[k] = static_cast<int>(v % n);
      v /= n;
    }
    return at;
  }
  size_t Node(const StencilGraph::Index& at) const {
    size_t v = 0;
    for (int k = 0; k < D; ++k) v = v * axes_[size_t(k)].size() + size_t(at[k]);
    return v;
  }
  Point NodePoint(const StencilGraph::Index& at) const {
    Point p;
    for (int k = 0; k < D; ++k) p[k] = axes_[size_t(k)][size_t(at[k])];
    return p;
  }
  // The speed integrand at the grid nodes, per stencil direction, needs g
  // there: each node's g once, when an edge at it is first weighed.
  const Matrix* CachedG(size_t v) {
    if (v >= grid_nodes_) return nullptr;
    if (!node_g_known_[v]) {
      node_g_[v] = metric_.G(vertex_point_[v]);
      node_g_known_[v] = 1;
    }
    return &node_g_[v];
  }

  // Adaptive Simpson for int_0^1 sqrt(d^T (g(a + s d) + eps I) d) ds; ga, gb:
  // cached end metrics (or null). Interval [l, r] is accepted when its two
  // halves' Simpson sums differ from its own by <= 15 * edge_tolerance * (r - l) * S,
  // S the largest estimate of the whole edge so far.
  double EdgeLength(const Point& a, const Point& b, const Matrix* ga, const Matrix* gb) {
    const Point d = b - a;
    direction_ = d;
    const double eps_d2 = o_.regularization * d.squaredNorm();
    auto speed_of = [&](const Matrix& g) { return std::sqrt(std::max(0.0, d.dot(g * d) + eps_d2)); };
    auto speed = [&](double t) {
      point_ = a + t * d;
      return std::sqrt(std::max(0.0, metric_.SquaredSpeed(point_, direction_) + eps_d2));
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
      if (depth < o_.max_edge_depth && !(std::abs(refined - I.whole) <= 15 * o_.edge_tolerance * w * scale))
        return false;
      total += refined + (refined - I.whole) / 15;
      return true;
    };
    bisection_.Run(all, split, accept, BisectionOrder::kRightFirst);
    return total;
  }

  struct Interval {
    double l, r, fl, fm, fr, whole;
  };
  const geometry::Metric& metric_;
  const LatticeOptions& o_;
  std::vector<std::vector<double>> axes_;
  StencilGraph graph_;
  size_t grid_nodes_ = 0;
  std::vector<Point> vertex_point_;
  std::vector<Matrix> node_g_;
  std::vector<char> node_g_known_;
  std::vector<double> weights_;
  int64_t weighed_ = 0;
  // Reused across edges: weighing an edge allocates nothing.
  Eigen::VectorXd point_ = Eigen::VectorXd(D), direction_ = Eigen::VectorXd(D);
  Bisection<Interval> bisection_;
};

template <int D>
GeodesicResult SolveOnLattice(const geometry::Metric& metric, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                              const LatticeOptions& o, int stencil, const std::string& name,
                              const internal::Stopwatch& clock, int64_t evaluations) {
  Lattice<D> lattice(metric, from, to, o, stencil);
  const size_t source = lattice.Attach(from), target = lattice.Attach(to);
  const auto search = lattice.Run(source, target);
  SolverSummary s;
  s.solver = name;
  s.regularization = o.regularization;
  s.iterations = 1;
  if (!std::isfinite(search.distance[target])) {
    s.termination = TerminationType::kFailure;
    s.message = "the end is unreachable on the lattice";
    return internal::Finish(metric, geometry::StraightPath(from, to, 2, geometry::PathInterpolation::kLinear),
                            std::move(s), evaluations, clock);
  }
  s.termination = TerminationType::kConverged;
  s.tolerance_met = true;
  s.message = lattice.Describe(stencil, search, search.distance[target]);
  GeodesicResult result =
      internal::Finish(metric, lattice.Route(search, source, target), std::move(s), evaluations, clock);
  // The polyline's length by the edges' adaptive quadrature: 4 Gauss nodes
  // per edge (path.h) misjudge an edge that crosses a sampled wall.
  result.summary.length = search.distance[target];
  return result;
}

}  // namespace

GeodesicResult LatticeSolver::Solve(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                    const Eigen::VectorXd& to, const geometry::Path* initial) const {
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  internal::CheckProblem(metric, from, to, initial, name());
  const int D = metric.dimension();
  Require(D == 2 || D == 3,
          "lattice: only 2-D and 3-D metrics are supported; " + metric.name() + " has dimension " + std::to_string(D));
  const int stencil = options_.stencil != 0 ? options_.stencil : (D == 2 ? 16 : 26);
  Require(StencilDimension(stencil) == D, "lattice: a " + std::to_string(stencil) + "-neighbour stencil is " +
                                              std::to_string(StencilDimension(stencil)) + "-D; " + metric.name() +
                                              " has dimension " + std::to_string(D) +
                                              (D == 2 ? " (stencils 4, 8, 16, 32)" : " (stencils 6, 18, 26)"));
  return D == 2 ? SolveOnLattice<2>(metric, from, to, options_, stencil, name(), clock, evaluations)
                : SolveOnLattice<3>(metric, from, to, options_, stencil, name(), clock, evaluations);
}

}  // namespace taskgeo::solvers
