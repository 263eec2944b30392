#pragma once
// What a request may ask of the machine, checked before anything is
// allocated or started: a size that cannot fit fails at once with a message
// naming it and what it would need, instead of growing until the kernel
// kills the process or std::bad_alloc ends it without a word.
#include <cstdint>
#include <string>

namespace taskgeo {

// The most worker threads any taskgeo pool starts (far above any core count
// taskgeo is run on; a larger request is a typo, and thousands of threads
// exhaust the process's limits).
constexpr int kMaxThreads = 1024;

// The machine's physical memory in bytes.
int64_t PhysicalMemoryBytes();

// "12.3 GB" (decimal units), "512 B" below a kilobyte.
std::string FormatBytes(double bytes);

// Throws Error("<what> needs about <bytes>, more than this machine's
// <physical memory>") when bytes exceeds the physical memory. bytes is a
// double so that products of large sizes cannot overflow.
void RequireMemory(double bytes, const std::string& what);

// The most elementary steps (floating-point operations, metric evaluations
// counted by their cost) one request may plan: 1e12 is an hour or more on one
// core; a size that asks for more is a typo (--terms 1000000) or needs a
// cluster, not one call.
constexpr double kMaxOperations = 1e12;

// The memory-and-time estimate every size a flag or keyword sets passes
// before anything is allocated: RequireMemory(bytes, what), then Error("<what>
// needs about <operations> operations, more than the 1e+12 one request may
// plan") when operations exceeds kMaxOperations. Both are doubles, so a
// product of large sizes cannot overflow.
void RequireResources(double bytes, double operations, const std::string& what);

}  // namespace taskgeo
