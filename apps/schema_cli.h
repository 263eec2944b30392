#pragma once
// Command-line flags made from an Options struct's schema (core/schema.h):
// one CLI11 option per field that has a flag, with the field's description as
// its help and its default shown; an enum's flag takes its spellings (listed
// in the help; SchemaFlags::Apply converts them, failing with the spelling
// table's message); a nested struct with a schema adds its own fields' flags.
#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "taskgeo/core/schema.h"

namespace taskgeo::apps {

// What AddSchemaFlags leaves for the command's run: an enum's flag keeps its
// text until then, so that an unknown spelling fails as any bad input does
// (one line, exit 1) rather than inside the parse.
class SchemaFlags {
 public:
  void Add(std::function<void()> conversion) { conversions_.push_back(std::move(conversion)); }
  // Sets the enum fields whose flags were given (throws taskgeo::Error on an unknown spelling).
  void Apply() const {
    for (const auto& convert : conversions_) convert();
  }

 private:
  std::vector<std::function<void()>> conversions_;
};

template <class S>
void AddSchemaFlags(CLI::App& app, S* s, SchemaFlags* flags) {
  ForEachField<S>([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    T* value = &(s->*f.member);
    if constexpr (HasSchema<T>::value) {
      AddSchemaFlags(app, value, flags);
    } else {
      const std::string flag = f.FlagName();
      if (flag.empty()) return;
      if constexpr (HasSpellings<T>::value) {
        auto text = std::make_shared<std::string>();
        app.add_option(flag, *text, std::string(f.doc) + ": " + Names<T>())->default_str(ToString(*value));
        flags->Add([value, text] {
          if (!text->empty()) *value = FromString<T>(*text);
        });
      } else if constexpr (std::is_same_v<T, bool>) {
        app.add_flag(flag, *value, f.doc);
      } else {
        app.add_option(flag, *value, f.doc)->capture_default_str();
      }
    }
  });
}

}  // namespace taskgeo::apps
