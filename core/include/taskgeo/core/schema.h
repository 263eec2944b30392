#pragma once
// The schema of an Options struct: one row per field, from which the JSON
// written and read (run.json, --json outputs) and the command-line flags
// (apps/schema_cli.h) are made, so that a field added to the struct and to
// its row appears in all of them.
//
// The struct stays plain data with its documented defaults; its schema is a
// function next to it, in its namespace (found by ADL), returning a tuple of
// fields:
//
//   struct EnvOptions { TaskKind task = TaskKind::kHumanoid; int frame_skip = 0; ... };
//   inline auto Schema(const EnvOptions*) {
//     return std::make_tuple(Field("task", &EnvOptions::task, "the MuJoCo task", nullptr),
//                            Field("frame_skip", &EnvOptions::frame_skip, "physics steps per action"), ...);
//   }
//
// A field's value converts by its type: an enum through its spelling table
// (core/spellings.h), a struct with a schema as a nested object, anything
// else as nlohmann::json converts it. docs/architecture.md says why a table
// of member pointers and not a field-list macro or Boost.Describe.
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>

#include <nlohmann/json.hpp>

#include "taskgeo/core/spellings.h"

namespace taskgeo {

// One field: its JSON key, the member, a one-line description (the flag's
// help) and its command-line flag: by default "--" and the key with '-' for
// '_'; nullptr for a field the command line sets another way (or not at all).
template <class S, class T>
struct Field {
  using Struct = S;
  using Type = T;
  const char* key;
  T S::*member;
  const char* doc;
  const char* flag;

  Field(const char* key_, T S::*member_, const char* doc_, const char* flag_ = "")
      : key(key_), member(member_), doc(doc_), flag(flag_) {}

  // The flag's spelling, or "" where the field has none.
  std::string FlagName() const {
    if (!flag) return "";
    if (*flag) return flag;
    std::string name = std::string("--") + key;
    for (char& c : name)
      if (c == '_') c = '-';
    return name;
  }
};

template <class S, class = void>
struct HasSchema : std::false_type {};
template <class S>
struct HasSchema<S, std::void_t<decltype(Schema(static_cast<const S*>(nullptr)))>> : std::true_type {};

// Calls visit(field) for each field of S's schema, in its order.
template <class S, class Visit>
void ForEachField(Visit&& visit) {
  std::apply([&](const auto&... field) { (visit(field), ...); }, Schema(static_cast<const S*>(nullptr)));
}

template <class S>
nlohmann::json WriteJson(const S& s);
template <class S>
void ReadJson(const nlohmann::json& j, S* s);

namespace schema_detail {
template <class T>
nlohmann::json ValueToJson(const T& value) {
  if constexpr (HasSpellings<T>::value) {
    return ToString(value);
  } else if constexpr (HasSchema<T>::value) {
    return WriteJson(value);
  } else {
    return value;
  }
}
template <class T>
void ValueFromJson(const nlohmann::json& j, T* value) {
  if constexpr (HasSpellings<T>::value) {
    *value = FromString<T>(j.get<std::string>());
  } else if constexpr (HasSchema<T>::value) {
    ReadJson(j, value);
  } else {
    *value = j.get<T>();
  }
}
}  // namespace schema_detail

// The object of every field of s, keyed as its schema says.
template <class S>
nlohmann::json WriteJson(const S& s) {
  nlohmann::json j = nlohmann::json::object();
  ForEachField<S>([&](const auto& f) { j[f.key] = schema_detail::ValueToJson(s.*f.member); });
  return j;
}

// Sets the fields whose keys j holds; the others keep their values. Throws
// nlohmann::json::exception on a value of the wrong type, taskgeo::Error on
// an unknown spelling.
template <class S>
void ReadJson(const nlohmann::json& j, S* s) {
  ForEachField<S>([&](const auto& f) {
    if (j.contains(f.key)) schema_detail::ValueFromJson(j.at(f.key), &(s->*f.member));
  });
}

}  // namespace taskgeo
