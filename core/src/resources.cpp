#include "taskgeo/core/resources.h"

#include <unistd.h>

#include <cstdio>

#include "taskgeo/core/error.h"

namespace taskgeo {

int64_t PhysicalMemoryBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? static_cast<int64_t>(pages) * page : INT64_MAX;
}

std::string FormatBytes(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (bytes >= 1000 && u < 6) {
    bytes /= 1000;
    ++u;
  }
  char text[64];
  std::snprintf(text, sizeof text, u == 0 ? "%.0f %s" : "%.3g %s", bytes, units[u]);
  return text;
}

void RequireMemory(double bytes, const std::string& what) {
  const double have = static_cast<double>(PhysicalMemoryBytes());
  Require(!(bytes > have),
          what + " needs about " + FormatBytes(bytes) + " of memory, more than this machine's " + FormatBytes(have));
}

void RequireResources(double bytes, double operations, const std::string& what) {
  RequireMemory(bytes, what);
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", operations);
  Require(!(operations > kMaxOperations),
          what + " needs about " + text + " operations, more than the 1e+12 one request may plan");
}

}  // namespace taskgeo
