#pragma once
// Sweeps: methods x seeds x hyper-parameters from a small JSON file, each
// combination one `taskgeo train` process in its own run directory, run
// sequentially or several at a time. A sweep started again skips finished
// runs and resumes interrupted ones, so a killed sweep loses at most the
// steps since each run's last checkpoint. A sweep can be split into shards
// (processes of an mpirun or srun launch, or tasks of a Slurm job array):
// shard I/N takes the runs whose index in Expand's order is I mod N.
//
// Config (JSON):
//   {"out": "runs/humanoid",              run directories go below it
//    "processes": 2,                       concurrent runs (1: sequential)
//    "args": ["--env", "pendulum", "--steps", "20000"],   common train arguments
//    "methods": ["mew", "auto", "const:0.05", "const:0.2"],
//    "seeds": [0, 1, 2],
//    "eta": [1e-5], "recency": [5000],     swept for mew only
//    "order": "by-seed"}                   run order: "by-method" (default) or "by-seed"
#include <cstdint>
#include <string>
#include <vector>

#include "taskgeo/core/shard.h"

namespace taskgeo::asac {

struct SweepRun {
  std::string name;               // e.g. "mew_eta1e-05_N5000_seed0"
  std::string dir;                // out/name
  std::vector<std::string> args;  // train arguments for a fresh start
};

struct SweepConfig {
  std::string out;
  int processes = 1;
  std::vector<std::string> args;
  std::vector<std::string> methods;
  std::vector<uint64_t> seeds;  // train --seed values
  std::vector<double> eta{1e-5};
  std::vector<int64_t> recency{5000};
  // The order of Expand()'s runs, in which the sweep starts them: by method
  // ("by-method": every seed of the first method, then of the next), or by
  // seed ("by-seed": every method of the first seed, then the next seed), so
  // that an interrupted sweep leaves whole seed blocks of every method.
  bool by_seed = false;

  bool IsValid(std::string* why) const;
  // Throws Error "<source>: ..." naming the key (and the list index) and
  // the value of a bad entry, a missing required key or a key given twice.
  static SweepConfig FromJson(const std::string& text, const std::string& source = "sweep config");
  std::vector<SweepRun> Expand() const;
};

struct SweepSummary {
  int64_t runs = 0;  // in the whole sweep
  Shard shard;
  int64_t shard_runs = 0;  // this shard's; the counts below are of these
  int64_t skipped = 0, resumed = 0, started = 0, failed = 0;
  std::vector<std::string> failures;  // "name: exit status"
  std::string Brief() const;
};

// The runs of `shard` among Expand()'s, in its order.
std::vector<SweepRun> ShardRuns(const SweepConfig& config, const Shard& shard);

// Runs `executable train ...` per run of `shard`; each child's output goes
// to <dir>/train.out; a child gets SIGTERM if the sweep dies. One sweep at a
// time per `out`: a whole sweep locks out/.sweep.lock exclusively; a shard
// holds it shared, so shards run together but not beside a whole sweep,
// and locks out/.sweep.shard-I-of-N.lock exclusively, so no shard runs
// twice at once (every run directory has its own lock as well, held by its
// train process). Throws Error if a run cannot be started. A config is refused when it lists a run twice, a method that
// would leave `out` ('/' or a leading '.'), or (FromJson) a seed that is
// not an integer from 0 to 2^64 - 1.
SweepSummary RunSweep(const SweepConfig& config, const std::string& executable, const Shard& shard = {});

}  // namespace taskgeo::asac
