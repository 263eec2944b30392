#pragma once
// Communicating classes of a directed graph, shared by the MDP's unichain
// check and the chain reduction's choice of a recurrent reference state.
#include <vector>

namespace taskgeo::mdp {

struct ClassStructure {
  std::vector<int> component;  // component[v]: index of v's strongly connected component
  std::vector<char> closed;    // closed[c]: no edge leaves component c
  int num_closed() const;
};

// succ[v] lists the successors of v.
ClassStructure CommunicatingClasses(const std::vector<std::vector<int>>& succ);

}  // namespace taskgeo::mdp
