#pragma once
// One training run: environment, agent, replay buffer and temperature
// scheduler in a run directory, with CSV logs, periodic deterministic
// evaluation and atomic checkpoints from which a killed run resumes exactly.
//
// Run directory:
//   run.json        the options and the starting process's provenance
//                   (provenance.h; written once; --resume reads them back)
//   provenance.jsonl one line per training process (start or resume): the
//                   binary's commit and the kernels selected at run time
//   log.csv         one row every log_every steps and one at the last step
//                   (columns in kLogColumns),
//                   each row written and flushed whole, so a kill -9 leaves
//                   complete rows only; a resume cuts it back to the checkpoint
//   checkpoint.bin  everything needed to continue, replaced atomically
//   summary.json    written atomically when the run completes (with the
//                   temperature options and the held / capped counts)
#include <cstdint>
#include <string>
#include <vector>

#include "taskgeo/asac/agent.h"
#include "taskgeo/asac/env.h"
#include "taskgeo/rl/temperature.h"

namespace taskgeo::asac {

// step, eval_return (nan between evaluations), reward_rate (mean training
// reward over the row's window), episode_length (mean over episodes ended in
// the window; nan if none), alpha, friction, friction_stderr and window (the
// MEW scheduler's last estimate, its standard error and the last lag summed;
// 0 for the other schedulers), held_updates and capped_updates (MEW updates
// so far that held beta on an unresolved estimate / were cut to the step
// cap), rho, critic_loss, actor_loss (means over the window's updates; nan
// before the first), steps_per_s (wall clock: the only column a resumed run
// does not reproduce).
extern const std::vector<std::string> kLogColumns;

struct TrainOptions {
  EnvOptions env;
  AgentOptions agent;
  rl::TemperatureOptions temperature;  // target_entropy 0 under "auto" means -dim(A)
  int64_t steps = 1000000;             // environment steps
  uint64_t seed = 0;
  int64_t warmup = 10000;    // uniformly random actions before the first update
  int64_t buffer = 1000000;  // replay capacity
  int64_t batch = 256;
  int64_t updates_per_step = 1;      // gradient steps per environment step after warm-up
  int64_t log_every = 1000;          // steps between log rows
  int64_t eval_every = 10000;        // steps between evaluations (a multiple of log_every)
  int64_t eval_episodes = 5;         // deterministic episodes per evaluation
  int64_t checkpoint_every = 10000;  // C: steps between checkpoints (a multiple of log_every)
  std::string run_dir;
  bool progress = true;  // progress line with ETA when stderr is a terminal

  bool IsValid(std::string* why) const;
  std::string ToJson() const;
  static TrainOptions FromJson(const std::string& text);  // throws Error naming a bad field
};

// run.json (TrainOptions::ToJson) and train's flags (core/schema.h); progress
// is the terminal's, not the run's.
inline auto Schema(const TrainOptions*) {
  using O = TrainOptions;
  return std::make_tuple(Field("env", &O::env, "", nullptr), Field("agent", &O::agent, "", nullptr),
                         Field("temperature", &O::temperature, "", nullptr),
                         Field("steps", &O::steps, "environment steps"),
                         Field("seed", &O::seed, "seed of everything random"),
                         Field("warmup", &O::warmup, "random-action steps before learning"),
                         Field("buffer", &O::buffer, "replay capacity"), Field("batch", &O::batch, "minibatch size"),
                         Field("updates_per_step", &O::updates_per_step, "gradient steps per environment step"),
                         Field("log_every", &O::log_every, "steps per log row"),
                         Field("eval_every", &O::eval_every, "steps between deterministic evaluations"),
                         Field("eval_episodes", &O::eval_episodes, "episodes per evaluation"),
                         Field("checkpoint_every", &O::checkpoint_every, "C: steps between atomic checkpoints"),
                         Field("run_dir", &O::run_dir, "run directory (log.csv, checkpoint.bin, run.json)"));
}

// Parses --temperature: "mew", "auto", "const:0.2" (and the scheduler's
// other modes, optionally with ":alpha0"). Throws Error naming the text.
void ParseTemperature(const std::string& text, rl::TemperatureOptions* out);

struct TrainSummary {
  int64_t steps = 0;          // environment steps done in total
  int64_t resumed_from = -1;  // checkpoint step the run continued from (-1: fresh)
  int64_t updates = 0;
  int64_t episodes = 0;
  double last_eval_return = 0;  // nan if never evaluated
  double final_alpha = 0;
  double rho = 0;
  double seconds = 0;     // wall clock of this invocation
  std::string scheduler;  // the scheduler's name (which convention ran)
  std::string env;        // Env::Describe()
  std::string blas;
  std::string Brief() const;
};

// Fresh run: options.run_dir must not hold a run already.
TrainSummary Train(const TrainOptions& options);
// Continues the run in run_dir from its checkpoint (or from the start if it
// died before the first one). steps > 0 overrides the stored total;
// progress is this invocation's choice, not the run's.
TrainSummary Resume(const std::string& run_dir, int64_t steps = 0, bool progress = true);

// How one environment step enters the replay buffer. ASAC: a fall leads
// into the next episode's first state (first_obs), stored as non-terminal,
// never into an absorbing state; SAC: a fall is terminal (done = 1). A time
// limit is not part of either task, so a truncated step bootstraps from the
// state it reached (next_obs). first_obs is read only when the step ended
// the episode.
void StoreTransition(ReplayBuffer* replay, Variant variant, const float* obs, const float* action,
                     const StepResult& result, const float* next_obs, const float* first_obs);

// Deterministic evaluation: mean return of `episodes` episodes with tanh(mean)
// actions, on a fresh environment seeded with eval_seed.
double Evaluate(Agent& agent, const EnvOptions& env, int64_t episodes, uint64_t eval_seed);

}  // namespace taskgeo::asac
