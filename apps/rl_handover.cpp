// `taskgeo train` and `taskgeo sweep` live in taskgeo-rl (apps/cmd_train.cpp,
// cmd_sweep.cpp), installed beside taskgeo and built with TASKGEO_BUILD_RL:
// libtorch loads ~300 shared libraries and runs its static registrations at
// start-up, which every other subcommand would pay on every call. The core
// executable lists them and hands the whole command line over.
#include "command.h"

namespace taskgeo::apps {
namespace {

Registration train_handover(
    {"train", "Train ASAC (or SAC) with a temperature schedule on a MuJoCo task (taskgeo-rl)", {}, "taskgeo-rl"});
Registration sweep_handover(
    {"sweep", "Run a sweep of `taskgeo train` runs from a JSON config (taskgeo-rl)", {}, "taskgeo-rl"});

}  // namespace
}  // namespace taskgeo::apps
