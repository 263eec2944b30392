#include "taskgeo/mdp/io.h"

#include <limits>
#include <nlohmann/json.hpp>

#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/json.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"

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

namespace {

using Json = nlohmann::json;

// A JSON integer in [lo, hi]: 2.0, 0.5, true and "3" are refused, not
// truncated. `what` is called for the message only on failure (these run
// once per transition).
template <class What>
int64_t Integer(const Json& v, int64_t lo, int64_t hi, const What& what) {
  if (!v.is_number_integer()) throw Error(what() + " must be an integer, got " + v.dump());
  // An unsigned JSON value above INT64_MAX would wrap in get<int64_t>.
  const bool in_range = (!v.is_number_unsigned() || v.get<uint64_t>() <= static_cast<uint64_t>(hi)) &&
                        v.get<int64_t>() >= lo && v.get<int64_t>() <= hi;
  if (!in_range)
    throw Error(what() + " must lie in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + v.dump());
  return v.get<int64_t>();
}

// A JSON number (integer or floating point; not a boolean or a string).
template <class What>
double Number(const Json& v, const What& what) {
  if (!v.is_number()) throw Error(what() + " must be a number, got " + v.dump());
  return v.get<double>();
}

template <class What>
const Json& Array(const Json& v, const What& what) {
  if (!v.is_array()) throw Error(what() + " must be an array, got " + v.dump().substr(0, 40));
  return v;
}

// A fixed message as a What.
auto Text(const std::string& text) {
  return [text] { return text; };
}

}  // namespace

Mdp MdpFromJson(const std::string& text, const std::string& source) {
  const Json j = ParseStrictJson(text, source);
  try {
    Require(j.is_object(), source + ": expected a JSON object");
    if (j.contains("format"))
      Require(j["format"] == "taskgeo.mdp/1", source + ": unsupported format " + j["format"].dump());
    const int max_int = std::numeric_limits<int>::max();
    const int S = static_cast<int>(Integer(j.at("num_states"), 1, max_int, Text(source + ": num_states")));
    const int A = static_cast<int>(Integer(j.at("num_actions"), 1, max_int, Text(source + ": num_actions")));
    // Pair indices are int throughout taskgeo; the kernel's row table is
    // allocated before any transition is read.
    const int64_t pairs = int64_t{S} * A;
    Require(pairs <= max_int, source + ": num_states * num_actions = " + std::to_string(pairs) +
                                  " pairs, more than the " + std::to_string(max_int) + " taskgeo can index");
    // Every pair needs a transition ("[s,a,n,p]", 9 characters at least)
    // and a feature row ("[f]", 3): a short text declaring many states is
    // refused here, before its sizes are allocated.
    const double least_bytes = 12.0 * double(pairs);
    Require(double(text.size()) >= least_bytes,
            source + ": num_states * num_actions = " + std::to_string(pairs) + " pairs need at least " +
                FormatNumber(least_bytes) + " bytes of JSON (a transition and a feature row each), the text has " +
                std::to_string(text.size()));
    RequireMemory(double(pairs) * (sizeof(std::vector<Transition>) + 2 * sizeof(double)),
                  source + ": " + std::to_string(S) + " states x " + std::to_string(A) + " actions");
    std::vector<std::vector<Transition>> kernel(static_cast<size_t>(pairs));
    for (const auto& t : Array(j.at("transitions"), Text(source + ": 'transitions'"))) {
      if (!(t.is_array() && t.size() == 4))
        throw Error(source + ": each transition must be [s, a, s_next, p], got " + t.dump());
      auto at = [&](const char* field) {
        return [&source, &t, field] { return source + ": transition " + t.dump() + ": " + field; };
      };
      const int s = static_cast<int>(Integer(t[0], 0, S - 1, at("s")));
      const int a = static_cast<int>(Integer(t[1], 0, A - 1, at("a")));
      const int next = static_cast<int>(Integer(t[2], 0, S - 1, at("s_next")));
      kernel[static_cast<size_t>(s) * A + a].push_back({next, Number(t[3], at("p"))});
    }
    const auto& f = Array(j.at("features"), Text(source + ": 'features'"));
    Require(static_cast<int64_t>(f.size()) == pairs, source + ": 'features' must have S*A = " + std::to_string(pairs) +
                                                         " rows, got " + std::to_string(f.size()));
    const int L = static_cast<int>(Array(f.at(0), Text(source + ": feature row 0")).size());
    Eigen::MatrixXd phi(pairs, L);
    for (int x = 0; x < pairs; ++x) {
      auto row = [&] { return source + ": feature row " + std::to_string(x); };
      const auto& fx = Array(f[static_cast<size_t>(x)], row);
      if (static_cast<int>(fx.size()) != L)
        throw Error(row() + " has " + std::to_string(fx.size()) +
                    " entries; every row must have L = " + std::to_string(L));
      for (int l = 0; l < L; ++l)
        phi(x, l) = Number(fx[static_cast<size_t>(l)], [&] { return row() + ", entry " + std::to_string(l); });
    }
    Eigen::VectorXd r0;
    if (j.contains("base_reward")) {
      const auto& b = Array(j["base_reward"], Text(source + ": 'base_reward'"));
      Require(static_cast<int64_t>(b.size()) == pairs, source +
                                                           ": 'base_reward' must have S*A = " + std::to_string(pairs) +
                                                           " entries, got " + std::to_string(b.size()));
      r0.resize(pairs);
      for (int x = 0; x < pairs; ++x)
        r0[x] = Number(b[static_cast<size_t>(x)], [&] { return source + ": base_reward entry " + std::to_string(x); });
    }
    std::string name = "mdp";
    if (j.contains("name")) {
      Require(j["name"].is_string(), source + ": 'name' must be a string, got " + j["name"].dump());
      name = j["name"].get<std::string>();
    }
    return Mdp(S, A, std::move(kernel), std::move(phi), std::move(r0), name);
  } catch (const Json::exception& e) {
    throw Error(source + ": malformed MDP (" + std::string(e.what()) + ")");
  }
}

void SaveMdp(const std::string& path, const Mdp& mdp) { WriteFileAtomically(path, MdpToJson(mdp)); }

// A parsed JSON value takes up to ~16 bytes per byte of text (a number of
// two characters becomes a 16-byte value): checked before the file is read.
constexpr double kJsonValueBytesPerTextByte = 16;

Mdp LoadMdp(const std::string& path) {
  const int64_t size = RegularFileSize(path);
  RequireMemory(kJsonValueBytesPerTextByte * double(size),
                "'" + path + "' (" + FormatBytes(double(size)) + " of JSON)");
  return MdpFromJson(ReadFile(path), path);
}

}  // namespace taskgeo::mdp
