// ASAC training throughput on Humanoid (issue 3's speed target) and the
// planar hopper and half-cheetah tasks, one row each: env steps
// per second with one gradient step (batch 256, 256-256 MLPs) per env step,
// and where the time goes: simulation (env.Step), acting (the policy's
// sample), replay (store + sample a batch), the update, the scheduler (MEW,
// FFT over the last 5000 rewards), and inside the update the critic target,
// the critic step, the actor step and the Polyak average. Run on 1 and 2
// threads; prints the BLAS that sgemm_ resolved to (and an OPENBLAS_CORETYPE
// that forced its kernels). Each figure is the median over blocks.
//
//   bench_asac_throughput [--blocks 5] [--steps 100] [--threads 1,2] [--mode mew]
//                         [--tasks humanoid,hopper,half-cheetah]
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "taskgeo/asac/agent.h"
#include "taskgeo/asac/env.h"
#include "taskgeo/asac/replay.h"
#include "taskgeo/core/blas.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/rl/temperature.h"

namespace {

using namespace taskgeo;
using namespace taskgeo::asac;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// CPU seconds of the whole process: on a shared machine wall time measures
// the other tenants too, CPU time what this process consumed.
double ProcessCpuSeconds() {
  timespec t{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string one, five;
  in >> one >> five;
  return one + " (1 min), " + five + " (5 min)";
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  int blocks = 5, steps = 100;
  std::string threads_text = "1,2", mode = "mew", tasks_text = "humanoid,hopper,half-cheetah";
  const char* usage =
      "usage: bench_asac_throughput [--blocks 5] [--steps 100] [--threads 1,2] [--mode mew]\n"
      "                             [--tasks humanoid,hopper,half-cheetah]\n"
      "  Env steps/s of each task with one update per step, and the time split, for each thread count (the\n"
      "  agent's --threads: OpenBLAS's threads). OPENBLAS_CORETYPE picks OpenBLAS's kernels.\n";
  for (int i = 1; i < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--help" || key == "-h") {
      std::printf("%s", usage);
      return 0;
    }
    if (i + 1 == argc) {
      std::fprintf(stderr, "bench_asac_throughput: option '%s' needs a value\n%s", key.c_str(), usage);
      return 2;
    }
    if (key == "--blocks")
      blocks = static_cast<int>(ParseFinite(argv[i + 1], "--blocks"));
    else if (key == "--steps")
      steps = static_cast<int>(ParseFinite(argv[i + 1], "--steps"));
    else if (key == "--threads")
      threads_text = argv[i + 1];
    else if (key == "--mode")
      mode = argv[i + 1];
    else if (key == "--tasks")
      tasks_text = argv[i + 1];
    else {
      std::fprintf(stderr, "bench_asac_throughput: unknown option '%s'\n%s", key.c_str(), usage);
      return 2;
    }
  }
  std::vector<std::string> tasks;
  for (size_t a = 0, b; a <= tasks_text.size(); a = b + 1) {
    b = std::min(tasks_text.find(',', a), tasks_text.size());
    tasks.push_back(tasks_text.substr(a, b - a));
  }
  std::printf("BLAS: %s\nmachine: %u hardware threads, load average %s\n", DescribeBlas().c_str(),
              std::thread::hardware_concurrency(), LoadAverage().c_str());
  for (const std::string& task : tasks) {
    EnvOptions env_options;
    env_options.task = FromString<TaskKind>(task);
    Env env(env_options);
    std::printf("\n%s\n", env.Describe().c_str());
    std::printf("update: batch 256, 256-256 MLPs, one gradient step per env step; scheduler %s\n", mode.c_str());
    const int obs_dim = env.obs_dim(), act_dim = env.act_dim();
    std::vector<float> obs(static_cast<size_t>(obs_dim)), next(obs.size()), action(static_cast<size_t>(act_dim));
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);

    // A buffer of 10k random transitions, as after ASAC's warm-up.
    ReplayBuffer replay(1000000, obs_dim, act_dim);
    std::vector<double> rewards;
    env.Seed(1);
    env.Reset(obs.data());
    for (int i = 0; i < 10000; ++i) {
      for (float& a : action) a = uniform(rng);
      const StepResult r = env.Step(action.data(), next.data());
      rewards.push_back(r.reward);
      replay.Add(obs.data(), action.data(), static_cast<float>(r.reward), next.data(), false);
      if (r.terminated || r.truncated) env.Reset(next.data());
      obs.swap(next);
    }

    for (double threads : ParseVector(threads_text, "--threads")) {
      const int t = static_cast<int>(threads);
      AgentOptions ao;
      ao.threads = t;
      Agent agent(obs_dim, act_dim, ao, 1);
      rl::TemperatureOptions to;
      to.mode = FromString<rl::TemperatureSchedule>(mode);
      to.target_entropy = -act_dim;
      auto scheduler = rl::MakeTemperatureScheduler(to);
      ReplayBatch batch;
      std::vector<double> rate, cpu_rate, sim, act, rep, upd, sch, target, critic, actor, polyak;
      for (int b = -1; b < blocks; ++b) {  // block -1 warms caches and allocators
        double t_sim = 0, t_act = 0, t_rep = 0, t_upd = 0, t_sch = 0;
        const auto start = Clock::now();
        const double cpu_start = ProcessCpuSeconds();
        const UpdateTimes parts = agent.times();
        for (int s = 0; s < steps; ++s) {
          auto t0 = Clock::now();
          agent.Act(obs.data(), false, action.data());
          auto t1 = Clock::now();
          const StepResult r = env.Step(action.data(), next.data());
          if (r.terminated || r.truncated) env.Reset(next.data());
          auto t2 = Clock::now();
          rewards.push_back(r.reward);
          replay.Add(obs.data(), action.data(), static_cast<float>(r.reward), next.data(), false);
          obs.swap(next);
          replay.Sample(256, rng, &batch);
          auto t3 = Clock::now();
          const UpdateReport u = agent.Update(batch, scheduler->alpha());
          auto t4 = Clock::now();
          rl::SchedulerInput in;
          const int64_t n = std::min<int64_t>(static_cast<int64_t>(rewards.size()), 5000);
          in.rewards = rewards.data() + rewards.size() - static_cast<size_t>(n);
          in.num_rewards = n;
          in.mean_log_pi = u.mean_log_pi;
          in.step = agent.updates();
          scheduler->Update(in);
          auto t5 = Clock::now();
          t_act += Seconds(t0, t1);
          t_sim += Seconds(t1, t2);
          t_rep += Seconds(t2, t3);
          t_upd += Seconds(t3, t4);
          t_sch += Seconds(t4, t5);
        }
        const double total = Seconds(start, Clock::now()), cpu = ProcessCpuSeconds() - cpu_start;
        if (b < 0) continue;
        rate.push_back(steps / total);
        cpu_rate.push_back(steps / cpu);
        sim.push_back(1e3 * t_sim / steps);
        act.push_back(1e3 * t_act / steps);
        rep.push_back(1e3 * t_rep / steps);
        upd.push_back(1e3 * t_upd / steps);
        sch.push_back(1e3 * t_sch / steps);
        const UpdateTimes& now = agent.times();
        target.push_back(1e3 * (now.target - parts.target) / steps);
        critic.push_back(1e3 * (now.critic - parts.critic) / steps);
        actor.push_back(1e3 * (now.actor - parts.actor) / steps);
        polyak.push_back(1e3 * (now.polyak - parts.polyak) / steps);
      }
      const double per_step = 1e3 / Median(rate);
      const double outside = Median(sim) + Median(act) + Median(rep) + Median(sch);
      std::printf(
          "%s, threads %d: %.1f env steps/s (median of %d blocks of %d); per step %.2f ms = simulation %.3f + acting "
          "%.3f "
          "+ replay %.3f + update %.2f + scheduler %.3f ms; outside the update %.1f%%; steps per CPU second %.1f "
          "(the rate with the cores to itself, for 1 thread)\n",
          task.c_str(), t, Median(rate), blocks, steps, per_step, Median(sim), Median(act), Median(rep), Median(upd),
          Median(sch), 100.0 * outside / per_step, Median(cpu_rate));
      std::printf("  update %.2f ms = critic target %.2f + critic step %.2f + actor step %.2f + Polyak %.3f ms\n",
                  Median(upd), Median(target), Median(critic), Median(actor), Median(polyak));
    }
  }
  std::printf("targets (issue 3): Humanoid >= 60 env steps/s end to end; outside the update < 10%% of the step\n");
  return 0;
}
