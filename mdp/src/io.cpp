#include "taskgeo/mdp/io.h"

#include <nlohmann/json.hpp>

#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"

namespace taskgeo::mdp {

std::string MdpToJson(const Mdp& mdp) {
  nlohmann::json j;
  j["format"] = "taskgeo.mdp/1";
  j["name"] = mdp.name();
  j["num_states"] = mdp.num_states();
  j["num_actions"] = mdp.num_actions();
  auto& transitions = j["transitions"] = nlohmann::json::array();
  auto& features = j["features"] = nlohmann::json::array();
  for (int x = 0; x < mdp.num_pairs(); ++x) {
    for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t)
      transitions.push_back({x / mdp.num_actions(), x % mdp.num_actions(), t->next_state, t->probability});
    std::vector<double> row(static_cast<size_t>(mdp.num_features()));
    for (int l = 0; l < mdp.num_features(); ++l) row[static_cast<size_t>(l)] = mdp.features()(x, l);
    features.push_back(row);
  }
  j["base_reward"] = std::vector<double>(mdp.base_reward().data(), mdp.base_reward().data() + mdp.num_pairs());
  return j.dump(1) + "\n";
}

Mdp MdpFromJson(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  try {
    Require(j.is_object(), source + ": expected a JSON object");
    if (j.contains("format"))
      Require(j["format"] == "taskgeo.mdp/1", source + ": unsupported format " + j["format"].dump());
    const int S = j.at("num_states").get<int>(), A = j.at("num_actions").get<int>();
    Require(S > 0 && A > 0, source + ": num_states and num_actions must be positive");
    std::vector<std::vector<Transition>> kernel(static_cast<size_t>(S) * static_cast<size_t>(A));
    for (const auto& t : j.at("transitions")) {
      Require(t.is_array() && t.size() == 4, source + ": each transition must be [s, a, s_next, p]");
      const int s = t[0].get<int>(), a = t[1].get<int>();
      Require(s >= 0 && s < S && a >= 0 && a < A,
              source + ": transition " + t.dump() + " names a state or action out of range");
      Require(t[3].is_number(), source + ": transition " + t.dump() + " has a non-numeric probability");
      kernel[static_cast<size_t>(s * A + a)].push_back({t[2].get<int>(), t[3].get<double>()});
    }
    const auto& f = j.at("features");
    Require(f.is_array() && static_cast<int>(f.size()) == S * A,
            source + ": 'features' must have S*A = " + std::to_string(S * A) + " rows");
    const int L = static_cast<int>(f.at(0).size());
    Eigen::MatrixXd phi(S * A, L);
    for (int x = 0; x < S * A; ++x) {
      Require(static_cast<int>(f[static_cast<size_t>(x)].size()) == L, source + ": feature rows must all have the same length");
      for (int l = 0; l < L; ++l) {
        Require(f[static_cast<size_t>(x)][static_cast<size_t>(l)].is_number(), source + ": feature " + f[static_cast<size_t>(x)][static_cast<size_t>(l)].dump() + " is not a number");
        phi(x, l) = f[static_cast<size_t>(x)][static_cast<size_t>(l)].get<double>();
      }
    }
    Eigen::VectorXd r0;
    if (j.contains("base_reward")) {
      const auto& b = j["base_reward"];
      Require(b.is_array() && static_cast<int>(b.size()) == S * A, source + ": 'base_reward' must have S*A entries");
      r0.resize(S * A);
      for (int x = 0; x < S * A; ++x) {
        Require(b[static_cast<size_t>(x)].is_number(), source + ": base_reward entry " + b[static_cast<size_t>(x)].dump() + " is not a number");
        r0[x] = b[static_cast<size_t>(x)].get<double>();
      }
    }
    return Mdp(S, A, std::move(kernel), std::move(phi), std::move(r0), j.value("name", std::string("mdp")));
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": malformed MDP (" + std::string(e.what()) + ")");
  }
}

void SaveMdp(const std::string& path, const Mdp& mdp) { WriteFileAtomically(path, MdpToJson(mdp)); }

Mdp LoadMdp(const std::string& path) { return MdpFromJson(ReadFile(path), path); }

}  // namespace taskgeo::mdp
