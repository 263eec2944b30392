#pragma once
// The one exception type of taskgeo. Every layer throws it with a message that
// names the offending value; apps/ prints what() as a single line and exits
// non-zero. A numerical method that fails to meet its tolerance throws too:
// an unconverged result is never returned as if it were a value.
#include <stdexcept>
#include <string>

namespace taskgeo {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Throws Error(message) when condition is false.
void Require(bool condition, const std::string& message);

// Throws Error("<what>: <why>") unless options.IsValid(&why). (A single
// Require(options.IsValid(&why), what + why) would read `why` before
// IsValid has filled it: argument evaluation order is unspecified.)
template <class Options>
void RequireValid(const Options& options, const std::string& what) {
  std::string why;
  if (!options.IsValid(&why)) throw Error(what + ": " + why);
}

}  // namespace taskgeo
