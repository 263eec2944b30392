#pragma once
// Strict JSON for every file taskgeo reads back. nlohmann's parser keeps the
// last of two equal keys of an object without a word ("transitions" given
// twice reads as the second block); this one refuses the file naming the
// key. Header-only: a layer that reads JSON links nlohmann_json itself.
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "taskgeo/core/error.h"

namespace taskgeo {

// Parses text. Throws Error "<source>: not valid JSON (<parser's message>)"
// for a syntax error and "<source>: key '<key>' appears twice in one object"
// for a duplicate key (at any depth).
inline nlohmann::json ParseStrictJson(const std::string& text, const std::string& source) {
  using Json = nlohmann::json;
  std::vector<std::set<std::string>> open_objects;  // the keys seen in each object being parsed
  std::string duplicate;
  const Json::parser_callback_t check = [&](int, Json::parse_event_t event, Json& parsed) {
    if (event == Json::parse_event_t::object_start) {
      open_objects.emplace_back();
    } else if (event == Json::parse_event_t::object_end) {
      if (!open_objects.empty()) open_objects.pop_back();
    } else if (event == Json::parse_event_t::key && !open_objects.empty() &&
               !open_objects.back().insert(parsed.get<std::string>()).second && duplicate.empty()) {
      duplicate = parsed.get<std::string>();
    }
    return true;
  };
  Json j;
  try {
    j = Json::parse(text, check);
  } catch (const Json::exception& e) {
    throw Error(source + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!duplicate.empty()) throw Error(source + ": key '" + duplicate + "' appears twice in one object");
  return j;
}

}  // namespace taskgeo
