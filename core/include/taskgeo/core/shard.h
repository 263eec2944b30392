#pragma once
// One of several processes sharing a job (metric-field chunks, sweep runs):
// item i of the job belongs to shard i mod count. The items of a shard are
// fixed by (index, count) alone, so processes that never talk to each other
// (a Slurm job array) still split the job without overlap, and a shard
// restarted later gets the same items again.
#include <cstdint>
#include <string>

namespace taskgeo {

struct Shard {
  int index = 0;  // 0 <= index < count
  int count = 1;

  bool Owns(int64_t item) const { return item % count == index; }
  bool IsWhole() const { return count == 1; }
  // "I/N", e.g. "0/4".
  std::string ToString() const;

  // "I/N" with 0 <= I < N, or "array": the index and count of a Slurm job
  // array (SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN, SLURM_ARRAY_TASK_COUNT;
  // the array must be numbered without gaps, --array=A-B). Throws Error
  // naming `what` otherwise.
  static Shard Parse(const std::string& text, const std::string& what);
  // The launcher's place for this process: mpirun's OMPI_COMM_WORLD_RANK and
  // OMPI_COMM_WORLD_SIZE, else srun's SLURM_PROCID and SLURM_STEP_NUM_TASKS
  // (set for the tasks of a step, not in the batch script itself); the whole
  // job (0/1) when neither is set.
  static Shard FromLauncher();
};

}  // namespace taskgeo
