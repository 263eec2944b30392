// `taskgeo train`: one ASAC / SAC run on a MuJoCo task (rl/asac). Absent
// when the toolkit is built without the deep-RL module.
#ifdef TASKGEO_HAVE_ASAC
#include <cstdio>

#include "command.h"
#include "taskgeo/asac/train.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"

namespace taskgeo::apps {
namespace {

struct TrainCli {
  asac::TrainOptions o;
  std::string env = "humanoid";
  std::string temperature = "mew";
  // The named choices as spelled on the command line (rl/types.h).
  std::string convention = rl::ToString(o.temperature.convention);
  std::string window = rl::ToString(o.temperature.window);
  std::string estimator = rl::ToString(o.temperature.estimator);
  std::string hidden = "256,256";
  std::string variant = "average";
  std::string resume;
  bool no_progress = false;

  void Add(CLI::App& app) {
    app.add_option("--env", env,
                   "humanoid-v5 (Gymnasium's body) | humanoid (MuJoCo's sample body) | hopper | half-cheetah | "
                   "pendulum | cartpole | "
                   "FILE.xml (a generic locomotion task)")
        ->capture_default_str();
    app.add_option("--model", o.env.model_path, "humanoid MJCF to use instead of MuJoCo's humanoid.xml");
    app.add_option("--frame-skip", o.env.frame_skip, "physics steps per action (0: the task's default)")
        ->capture_default_str();
    app.add_option("--max-episode-steps", o.env.max_episode_steps, "episode limit (0: the task's default)")
        ->capture_default_str();
    app.add_option("--reset-noise", o.env.reset_noise, "reset noise half-width (negative: the task's default)")
        ->capture_default_str();
    app.add_option("--temperature", temperature,
                   rl::Names<rl::TemperatureSchedule>(rl::OnlineRuns) + " (const:ALPHA: constant ALPHA)")
        ->capture_default_str();
    app.add_option("--alpha0", o.temperature.alpha0, "initial temperature (const:ALPHA overrides)")
        ->capture_default_str();
    app.add_option("--eta", o.temperature.eta, "MEW thermodynamic speed")->capture_default_str();
    app.add_option("--recency", o.temperature.recency, "MEW: rewards in the friction window")->capture_default_str();
    app.add_option("--convention", convention, "MEW: " + rl::Names<rl::MewConvention>())->capture_default_str();
    app.add_option("--window", window,
                   "MEW friction estimator: " + rl::Names<rl::FrictionWindow>() + " (reference-code is degenerate)")
        ->capture_default_str();
    app.add_option("--sokal-c", o.temperature.sokal_c, "MEW, sokal: window constant c (M >= c tau_int(M))")
        ->capture_default_str();
    app.add_option("--max-relative-stderr", o.temperature.max_relative_stderr,
                   "MEW: hold beta when the friction's standard error exceeds this fraction of it")
        ->capture_default_str();
    app.add_option("--max-relative-step", o.temperature.max_relative_step,
                   "MEW: cap on |d beta| / beta per update (0: none)")
        ->capture_default_str();
    app.add_flag("!--no-hold", o.temperature.hold_unresolved,
                 "MEW: step even on a non-positive or unresolved friction estimate");
    app.add_option("--estimator", estimator, "MEW autocovariance: " + rl::Names<rl::FrictionEstimatorKind>())
        ->capture_default_str();
    app.add_option("--variant", variant, "average (ASAC, gamma = 1) | discounted (SAC)")->capture_default_str();
    app.add_option("--gamma", o.agent.gamma, "discount of the discounted variant")->capture_default_str();
    app.add_option("--hidden", hidden, "hidden layer widths, comma separated")->capture_default_str();
    app.add_option("--lr", o.agent.learning_rate, "Adam step of actor and critics")->capture_default_str();
    app.add_option("--tau", o.agent.tau, "Polyak factor")->capture_default_str();
    app.add_option("--rho-step", o.agent.rho_step, "ASAC: SGD step of the reward rate")->capture_default_str();
    app.add_option("--threads", o.agent.threads,
                   "OpenBLAS threads for the matrix products; libtorch's own ops stay on 1 (1: reproducible)")
        ->capture_default_str();
    app.add_option("--steps", o.steps, "environment steps")->capture_default_str();
    app.add_option("--seed", o.seed, "seed of everything random")->capture_default_str();
    app.add_option("--warmup", o.warmup, "random-action steps before learning")->capture_default_str();
    app.add_option("--buffer", o.buffer, "replay capacity")->capture_default_str();
    app.add_option("--batch", o.batch, "minibatch size")->capture_default_str();
    app.add_option("--updates-per-step", o.updates_per_step, "gradient steps per environment step")
        ->capture_default_str();
    app.add_option("--log-every", o.log_every, "steps per log row")->capture_default_str();
    app.add_option("--eval-every", o.eval_every, "steps between deterministic evaluations")->capture_default_str();
    app.add_option("--eval-episodes", o.eval_episodes, "episodes per evaluation")->capture_default_str();
    app.add_option("--checkpoint-every", o.checkpoint_every, "C: steps between atomic checkpoints")
        ->capture_default_str();
    app.add_option("--run-dir", o.run_dir, "run directory (log.csv, checkpoint.bin, run.json)");
    app.add_option("--resume", resume,
                   "continue the run in DIR (its run.json gives the options; --steps may extend it)");
    app.add_flag("--no-progress", no_progress, "no progress line even on a terminal");
  }

  asac::TrainOptions Build() const {
    asac::TrainOptions out = o;
    if (env.size() > 4 && env.compare(env.size() - 4, 4, ".xml") == 0) {
      out.env.task = asac::TaskKind::kFile;
      Require(out.env.model_path.empty(), "--model '" + out.env.model_path + "' conflicts with --env " + env);
      out.env.model_path = env;
    } else {
      out.env.task = asac::TaskKindFromString(env);
      Require(out.env.task != asac::TaskKind::kFile, "--env file needs the MJCF path itself: --env FILE.xml");
      Require(out.env.model_path.empty() || out.env.task == asac::TaskKind::kHumanoid,
              "--model applies to --env humanoid only, not '" + env + "'");
    }
    asac::ParseTemperature(temperature, &out.temperature);
    out.temperature.convention = rl::MewConventionFromString(convention);
    out.temperature.window = rl::FrictionWindowFromString(window);
    out.temperature.estimator = rl::FrictionEstimatorKindFromString(estimator);
    out.agent.variant = asac::VariantFromString(variant);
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
