#pragma once
// The least-cost path through a layered graph (stage x node): a dynamic
// program over `layers` copies of one graph, the path starting at a source
// node before layer 1 and taking one edge per layer. The lattice-optimal
// curriculum (curricula/optimal_schedule.h) and the lag-optimal temperature
// schedule (rl/anneal.h) are both this program.
//
//   cost_0(source) = 0,   cost_k(n) = min over edges m -> n of cost_{k-1}(m) + c(m, n),
//
// nodes visited in increasing order, edges in the order the caller gives
// them; ties keep the first (strict <), so the path found is reproducible.
#include <cstdint>
#include <limits>
#include <vector>

#include "taskgeo/core/error.h"

namespace taskgeo {

struct LayeredPath {
  double cost = std::numeric_limits<double>::infinity();  // infinity: the target is unreachable
  std::vector<int64_t> nodes;  // layers + 1 node indices, source first (empty when unreachable)
};

// for_each_edge(m, visit) calls visit(n, c(m, n)) for each edge out of node m.
template <class ForEachEdge>
LayeredPath ShortestLayeredPath(int64_t num_nodes, int layers, int64_t source, int64_t target,
                                ForEachEdge&& for_each_edge) {
  Require(num_nodes > 0 && num_nodes <= std::numeric_limits<int32_t>::max() && layers >= 0 && source >= 0 &&
              source < num_nodes && target >= 0 && target < num_nodes,
          "layered path: bad nodes, layers, source or target");
  const double inf = std::numeric_limits<double>::infinity();
  const size_t N = static_cast<size_t>(num_nodes);
  std::vector<double> cost(N, inf), next(N);
  std::vector<int32_t> parent(static_cast<size_t>(layers) * N, -1);  // layer k's best predecessors
  cost[static_cast<size_t>(source)] = 0;
  for (int k = 0; k < layers; ++k) {
    std::fill(next.begin(), next.end(), inf);
    int32_t* par = parent.data() + static_cast<size_t>(k) * N;
    for (int64_t m = 0; m < num_nodes; ++m) {
      const double c = cost[static_cast<size_t>(m)];
      if (c == inf) continue;
      for_each_edge(m, [&](int64_t n, double edge) {
        const double v = c + edge;
        if (v < next[static_cast<size_t>(n)]) {
          next[static_cast<size_t>(n)] = v;
          par[n] = static_cast<int32_t>(m);
        }
      });
    }
    cost.swap(next);
  }
  LayeredPath path;
  path.cost = cost[static_cast<size_t>(target)];
  if (path.cost == inf) return path;
  path.nodes.resize(static_cast<size_t>(layers) + 1);
  path.nodes[static_cast<size_t>(layers)] = target;
  for (int k = layers; k > 0; --k)
    path.nodes[static_cast<size_t>(k - 1)] =
        parent[static_cast<size_t>(k - 1) * N + static_cast<size_t>(path.nodes[static_cast<size_t>(k)])];
  return path;
}

}  // namespace taskgeo
