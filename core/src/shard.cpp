#include "taskgeo/core/shard.h"

#include <cstdlib>

#include "taskgeo/core/error.h"

namespace taskgeo {

namespace {

// A non-negative decimal integer below 2^31, or -1.
long long Count(const std::string& text) {
  if (text.empty() || text.size() > 9 || text.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stoll(text);
}

std::string Environment(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

}  // namespace

std::string Shard::ToString() const { return std::to_string(index) + "/" + std::to_string(count); }

Shard Shard::Parse(const std::string& text, const std::string& what) {
  if (text == "array") {
    const long long id = Count(Environment("SLURM_ARRAY_TASK_ID")), min = Count(Environment("SLURM_ARRAY_TASK_MIN")),
                    n = Count(Environment("SLURM_ARRAY_TASK_COUNT"));
    Require(id >= 0 && min >= 0 && n >= 1, what +
                                               " 'array': SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and "
                                               "SLURM_ARRAY_TASK_COUNT are not all set (not a Slurm job array task)");
    Require(id - min < n, what + " 'array': task " + std::to_string(id) + " of an array from " + std::to_string(min) +
                              " with " + std::to_string(n) + " tasks; number the array without gaps (--array=A-B)");
    return Shard{static_cast<int>(id - min), static_cast<int>(n)};
  }
  const size_t slash = text.find('/');
  const long long i = slash == std::string::npos ? -1 : Count(text.substr(0, slash));
  const long long n = slash == std::string::npos ? -1 : Count(text.substr(slash + 1));
  Require(i >= 0 && n >= 1 && i < n, what + " '" + text + "': expected I/N with 0 <= I < N (e.g. 0/4) or 'array'");
  return Shard{static_cast<int>(i), static_cast<int>(n)};
}

Shard Shard::FromLauncher() {
  for (const auto& [rank, size] :
       {std::pair{"OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"}, std::pair{"SLURM_PROCID", "SLURM_STEP_NUM_TASKS"}}) {
    const long long r = Count(Environment(rank)), n = Count(Environment(size));
    if (r >= 0 && n >= 1 && r < n) return Shard{static_cast<int>(r), static_cast<int>(n)};
  }
  return Shard{};
}

}  // namespace taskgeo
