#pragma once
// Sweeps: methods x seeds x hyper-parameters from a small JSON file, each
// combination one `taskgeo train` process in its own run directory, run
// sequentially or several at a time. A sweep started again skips finished
// runs and resumes interrupted ones, so a killed sweep loses at most the
// steps since each run's last checkpoint.
//
// Config (JSON):
//   {"out": "runs/humanoid",              run directories go below it
//    "processes": 2,                       concurrent runs (1: sequential)
//    "args": ["--env", "pendulum", "--steps", "20000"],   common train arguments
//    "methods": ["mew", "auto", "const:0.05", "const:0.2"],
//    "seeds": [0, 1, 2],
//    "eta": [1e-5], "recency": [5000]}     swept for mew only
#include <cstdint>
#include <string>
#include <vector>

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
  std::vector<int64_t> seeds;
  std::vector<double> eta{1e-5};
  std::vector<int64_t> recency{5000};

  bool IsValid(std::string* why) const;
  static SweepConfig FromJson(const std::string& text);  // throws Error naming a bad field
  std::vector<SweepRun> Expand() const;
};

struct SweepSummary {
  int64_t runs = 0, skipped = 0, resumed = 0, started = 0, failed = 0;
  std::vector<std::string> failures;  // "name: exit status"
  std::string Brief() const;
};

// Runs `executable train ...` per run; each child's output goes to
// <dir>/train.out; a child gets SIGTERM if the sweep dies. One sweep at a
// time per `out` (a lock file there). Throws Error if a run cannot be
// started. A config is refused when it lists a run twice, a method that
// would leave `out` ('/' or a leading '.'), or a seed that is not a
// non-negative integer.
SweepSummary RunSweep(const SweepConfig& config, const std::string& executable);

}  // namespace taskgeo::asac
