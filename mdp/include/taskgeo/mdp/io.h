#pragma once
// MDPs as JSON, schema "taskgeo.mdp/1" (docs/formats.md):
//   { "format": "taskgeo.mdp/1", "name": "...",
//     "num_states": S, "num_actions": A,
//     "transitions": [[s, a, s_next, p], ...],
//     "features": [[phi_1, ..., phi_L], ...]   // S*A rows, pair s*A + a
//     "base_reward": [r0, ...] }               // optional, S*A entries
#include <string>

#include "taskgeo/mdp/mdp.h"

namespace taskgeo::mdp {

std::string MdpToJson(const Mdp& mdp);
Mdp MdpFromJson(const std::string& text, const std::string& source = "MDP JSON");
void SaveMdp(const std::string& path, const Mdp& mdp);  // atomic
Mdp LoadMdp(const std::string& path);

}  // namespace taskgeo::mdp
