#include <cstdio>

#include "taskgeo/asac/env.h"

int main() {
  std::printf("asac task %d\n", static_cast<int>(taskgeo::FromString<taskgeo::asac::TaskKind>("pendulum")));
  return 0;
}
