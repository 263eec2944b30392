// `taskgeo train`: one ASAC / SAC run on a MuJoCo task (rl/asac). Absent
// when the toolkit is built without the deep-RL module.
#ifdef TASKGEO_HAVE_ASAC
#include <cstdio>

#include "command.h"
#include "schema_cli.h"
#include "taskgeo/asac/train.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"

namespace taskgeo::apps {
namespace {

// train's flags: the training options' schema (core/schema.h) and the five
// declared here, which set more than one field, take a list or are the
// command's own.
struct TrainCli {
  asac::TrainOptions o;
  std::string env = "humanoid";
  std::string temperature = "mew";
  std::string hidden = "256,256";
  std::string resume;
  bool no_progress = false;
  SchemaFlags flags;

  void Add(CLI::App& app) {
    app.add_option("--env", env,
                   "humanoid-v5 (Gymnasium's body) | humanoid (MuJoCo's sample body) | hopper | half-cheetah | "
                   "pendulum | cartpole | "
                   "FILE.xml (a generic locomotion task)")
        ->capture_default_str();
    app.add_option("--temperature", temperature,
                   rl::Names<rl::TemperatureSchedule>(rl::OnlineRuns) + " (const:ALPHA: constant ALPHA)")
        ->capture_default_str();
    app.add_option("--hidden", hidden, "hidden layer widths, comma separated")->capture_default_str();
    AddSchemaFlags(app, &o, &flags);
    app.add_option("--resume", resume,
                   "continue the run in DIR (its run.json gives the options; --steps may extend it)");
    app.add_flag("--no-progress", no_progress, "no progress line even on a terminal");
  }

  asac::TrainOptions Build() {
    flags.Apply();  // the enum flags' spellings, into o
    asac::TrainOptions out = o;
    if (env.size() > 4 && env.compare(env.size() - 4, 4, ".xml") == 0) {
      out.env.task = asac::TaskKind::kFile;
      Require(out.env.model_path.empty(), "--model '" + out.env.model_path + "' conflicts with --env " + env);
      out.env.model_path = env;
    } else {
      out.env.task = FromString<asac::TaskKind>(env);
      Require(out.env.task != asac::TaskKind::kFile, "--env file needs the MJCF path itself: --env FILE.xml");
      Require(out.env.model_path.empty() || out.env.task == asac::TaskKind::kHumanoid,
              "--model applies to --env humanoid only, not '" + env + "'");
    }
    asac::ParseTemperature(temperature, &out.temperature);
    out.agent.hidden.clear();
    for (double h : ParseVector(hidden, "--hidden")) {
      Require(h == static_cast<int>(h) && h > 0, "--hidden '" + hidden + "' needs positive integer widths");
      out.agent.hidden.push_back(static_cast<int>(h));
    }
    out.progress = !no_progress;
    return out;
  }
};

Registration train_command({"train", "Train ASAC (or SAC) with a temperature schedule on a MuJoCo task",
                            [](CLI::App& app) -> std::function<void()> {
                              auto cli = std::make_shared<TrainCli>();
                              cli->Add(app);
                              CLI::App* self = &app;
                              return
                                  [=]() {
    if (!cli->resume.empty()) {
      for (const CLI::Option* opt : self->get_options())
        if (opt->count() > 0 && opt->get_name() != "--resume" && opt->get_name() != "--steps" &&
            opt->get_name() != "--no-progress")
          throw Error("--resume takes its options from " + cli->resume + "/run.json; " + opt->get_name() +
                      " cannot be given with it (only --steps, to extend the run)");
      const asac::TrainSummary s =
          asac::Resume(cli->resume, self->count("--steps") ? cli->o.steps : 0, !cli->no_progress);
      std::printf("%s\n", s.Brief().c_str());
      return;
    }
    Require(!cli->o.run_dir.empty(), "--run-dir is required (or --resume DIR)");
    const asac::TrainOptions options = cli->Build();
    const asac::TrainSummary s = asac::Train(options);
    std::printf("%s\n", s.Brief().c_str());
    if (options.warmup >= options.steps)
      std::fprintf(stderr,
                   "taskgeo train: note: --warmup %lld >= --steps %lld: the run took random actions only, "
                   "no gradient update\n",
                   static_cast<long long>(options.warmup), static_cast<long long>(options.steps));
                                  };
                            }});

}  // namespace
}  // namespace taskgeo::apps
#endif  // TASKGEO_HAVE_ASAC
