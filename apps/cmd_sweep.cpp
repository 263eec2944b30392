// `taskgeo sweep CONFIG.json`: methods x seeds x hyper-parameters of
// `taskgeo train`, one resumable process per run (rl/asac/sweep.h). Absent
// when the toolkit is built without the deep-RL module.
#ifdef TASKGEO_HAVE_ASAC
#include <unistd.h>

#include <climits>
#include <cstdio>

#include "command.h"
#include "taskgeo/asac/sweep.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/shard.h"

namespace taskgeo::apps {
namespace {

std::string SelfExecutable() {
  char path[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", path, sizeof(path) - 1);
  Require(n > 0, "sweep: cannot find the taskgeo executable (/proc/self/exe)");
  return std::string(path, static_cast<size_t>(n));
}

Registration sweep_command(
    {"sweep", "Run a sweep of `taskgeo train` runs from a JSON config (resumable)",
     [](CLI::App& app) -> std::function<void()> {
       auto config = std::make_shared<std::string>();
       auto processes = std::make_shared<int>(0);
       auto list = std::make_shared<bool>(false);
       auto shard_text = std::make_shared<std::string>();
       app.add_option("config", *config, "sweep config (JSON; see docs/asac.md)")->required();
       app.add_option("--processes", *processes, "concurrent runs, overriding the config's (0: the config's)");
       app.add_option("--shard", *shard_text,
                      "I/N or 'array' (a Slurm job array's task): run only the runs whose index is I mod N "
                      "(default: the rank of an mpirun or srun launch; docs/cluster.md)");
       app.add_flag("--list", *list, "print the runs (of the shard) and their train arguments, run nothing");
       return
           [=]() {
    asac::SweepConfig c = asac::SweepConfig::FromJson(ReadFile(*config), "sweep config " + *config);
    if (*processes > 0) c.processes = *processes;
    Shard shard = Shard::FromLauncher();
    if (!shard_text->empty()) {
      Require(shard.IsWhole(), "--shard: this is task " + shard.ToString() +
                                   " of an mpirun or srun launch, which splits the runs already; use one or the other");
      shard = Shard::Parse(*shard_text, "--shard");
    }
    if (*list) {
      for (const asac::SweepRun& r : asac::ShardRuns(c, shard)) {
        std::printf("%s:", r.name.c_str());
        for (const std::string& a : r.args) std::printf(" %s", a.c_str());
        std::printf("\n");
      }
      return;
    }
    const asac::SweepSummary s = asac::RunSweep(c, SelfExecutable(), shard);
    std::printf("%s\n", s.Brief().c_str());
    Require(s.failed == 0, "sweep: " + std::to_string(s.failed) + " run(s) failed (see their train.out)");
           };
     }});

}  // namespace
}  // namespace taskgeo::apps
#endif  // TASKGEO_HAVE_ASAC
