#include "taskgeo/core/error.h"

namespace taskgeo {

void Require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace taskgeo
