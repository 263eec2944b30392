#pragma once
// Cooperative interruption of long computations. A host that wants Ctrl-C
// to stop a call (the Python module, python/src/common.h) sets the flag from
// its SIGINT handler; every metric evaluation (geometry::Metric), every
// MaxEnt solve (and its iterations) and every friction tensor checks it, so a geodesic solve, a distance map, a
// schedule, a curriculum's regret or an annealing run ends at its next evaluation. The command line never sets it
// (SIGINT ends the process there).
//
// Interrupted is deliberately not a std::exception: solvers that take a
// failed evaluation for a rejected step (they catch taskgeo::Error, some
// std::exception) let it through, and a catch (...) that goes on evaluates
// again and meets it again.
#include <atomic>

namespace taskgeo {

struct Interrupted {};

// Async-signal-safe (a lock-free atomic store).
void RequestInterrupt() noexcept;
void ClearInterrupt() noexcept;
bool InterruptRequested() noexcept;

inline void ThrowIfInterrupted() {
  if (InterruptRequested()) throw Interrupted{};
}

}  // namespace taskgeo
