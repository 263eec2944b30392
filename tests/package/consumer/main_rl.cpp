#include <cstdio>

#include "taskgeo/asac/env.h"

int main() {
  std::printf("asac task %d\n", static_cast<int>(taskgeo::asac::TaskKindFromString("pendulum")));
  return 0;
}
