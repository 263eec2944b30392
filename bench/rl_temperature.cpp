// Cost of the MEW friction step (issue 6, definitions §5/§6): the reference code's
// full FFT recompute of the last N rewards at every gradient step, against
// the rolling estimator that updates lags 0..L as each reward arrives.
// Targets: full recompute < 2 ms at N = 50,000; rolling < 20 us per reward
// at L = 1,000. Prints medians over repetitions and their ratios; then the
// estimator's accuracy against the exact zeta(beta) on tabular MDPs
// (mean and spread over independent trajectories, and the median of the
// Madras-Sokal error bar it reports); last, the annealing comparison on
// random MDPs, which `taskgeo anneal --env` does not build.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "taskgeo/mdp/builders.h"
#include "taskgeo/rl/anneal.h"
#include "taskgeo/rl/temperature.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace taskgeo::rl;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// An AR(1) reward stream with a Humanoid-like mean (~5 per step).
std::vector<double> Rewards(size_t n) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> normal;
  std::vector<double> x(n);
  double y = 0;
  for (double& v : x) v = 5.0 + (y = 0.95 * y + normal(rng));
  return x;
}

template <class F>
double MedianSeconds(int repetitions, F f) {
  std::vector<double> t;
  for (int i = 0; i < repetitions; ++i) {
    const auto start = Clock::now();
    f();
    t.push_back(std::chrono::duration<double>(Clock::now() - start).count());
  }
  return Median(t);
}

}  // namespace

int main() {
  const std::vector<double> stream = Rewards(400000);
  std::printf("MEW friction step (medians; one thread)\n\n");
  std::printf("%-44s %12s\n", "full FFT recompute (reference behaviour)", "per update");
  double full50k = 0;
  for (int64_t N : {500, 5000, 50000}) {
    for (const char* window : {"reference-code", "sokal"}) {
      TemperatureOptions o;
      o.recency = N;
      o.window = taskgeo::FromString<FrictionWindow>(window);
      MewScheduler s(o);
      size_t offset = 0;
      const double t = MedianSeconds(N >= 50000 ? 300 : 2000, [&] {
        SchedulerInput in;
        in.rewards = stream.data() + (offset++ % 1000);
        in.num_rewards = N;
        s.Update(in);
      });
      if (N == 50000 && std::string(window) == "reference-code") full50k = t;
      std::printf("  N = %6lld, %-5s window %26.3f us\n", static_cast<long long>(N), window, t * 1e6);
    }
  }

  std::printf("\n%-44s %12s %12s\n", "rolling estimator (window N = 50,000)", "push", "push+query");
  double rolling1000 = 0;
  for (int L : {100, 1000}) {
    RollingAutocovariance r(50000, L);
    size_t t = 0;
    for (; t < 50000; ++t) r.Push(stream[t]);
    // Blocks of 1000 pushes; the exact refresh every N pushes lands in one
    // block out of 50 and is amortised in the mean below.
    std::vector<double> per_push;
    double total = 0;
    int blocks = 0;
    for (int b = 0; b < 150; ++b) {
      const auto start = Clock::now();
      for (int i = 0; i < 1000; ++i) r.Push(stream[t++]);
      const double s = std::chrono::duration<double>(Clock::now() - start).count() / 1000;
      per_push.push_back(s);
      total += s;
      ++blocks;
    }
    const taskgeo::rl::FrictionOptions sokal{taskgeo::rl::FrictionWindow::kSokal, 5.0};
    const double query = MedianSeconds(2000, [&] {
      r.Push(stream[t++ % stream.size()]);
      r.Estimate(sokal);
    });
    if (L == 1000) rolling1000 = query;
    std::printf("  L = %4d lags: median %8.3f us, mean %.3f us (refresh amortised) %10.3f us\n", L,
                Median(per_push) * 1e6, total / blocks * 1e6, query * 1e6);
  }
  std::printf("\nfull recompute (N = 50,000) / rolling push+query (L = 1,000): %.1fx\n", full50k / rolling1000);
  std::printf("targets: full < 2000 us (%s), rolling < 20 us per reward (%s)\n", full50k < 2e-3 ? "met" : "missed",
              rolling1000 < 2e-5 ? "met" : "missed");

  std::printf("\nFFT estimator vs exact zeta(beta) (16 trajectories each; z = (mean - exact) / (spread / 4))\n");
  const taskgeo::mdp::Mdp grid = taskgeo::mdp::GridWorld({5, 0.0});
  taskgeo::mdp::RandomMdpOptions ro;
  ro.num_states = 10;
  ro.num_actions = 3;
  ro.seed = 3;
  const taskgeo::mdp::Mdp random = taskgeo::mdp::RandomErgodicMdp(ro);
  struct Case {
    const taskgeo::mdp::Mdp* mdp;
    double beta;
  };
  for (const Case& c : {Case{&grid, 3.0}, Case{&grid, 5.0}, Case{&random, 2.0}}) {
    const Eigen::VectorXd r = c.mdp->Reward(Eigen::Vector2d(1.0, 0.5));
    const TemperaturePoint p = ExactTemperaturePoint(*c.mdp, r, c.beta, {}, true);
    std::printf("%s, beta = %g: exact zeta %.6g, C(0) %.6g, S2 %.6g, theta_s'' %.6g\n", c.mdp->name().c_str(), c.beta,
                p.friction, p.variance, p.two_sided, p.curvature);
    for (int64_t N : {500, 5000, 50000}) {
      for (const auto& [window, sokal_c] : {std::pair{taskgeo::rl::FrictionWindow::kReferenceCode, 5.0},
                                            std::pair{taskgeo::rl::FrictionWindow::kSokal, 5.0},
                                            std::pair{taskgeo::rl::FrictionWindow::kSokal, 50.0}}) {
        RewardFrictionEstimator est({window, sokal_c});
        std::vector<double> v, se;
        for (int i = 0; i < 16; ++i) {
          const std::vector<double> x =
              SampleRewardSeries(*c.mdp, p.solution.policy, p.solution.pair_distribution, r, N, 1000 + uint64_t(i));
          const RewardFriction f = est.Estimate(x.data(), N);
          v.push_back(f.one_sided);
          se.push_back(f.standard_error);
        }
        double mean = 0, var = 0;
        for (double x : v) mean += x / 16;
        for (double x : v) var += (x - mean) * (x - mean) / 15;
        const double spread = std::sqrt(var);
        const std::string label = window == taskgeo::rl::FrictionWindow::kReferenceCode
                                      ? std::string("full")
                                      : "sokal c=" + std::to_string(static_cast<int>(sokal_c));
        std::printf("  N = %6lld %-11s: mean %11.4e  spread %10.3e  error bar (median) %10.3e  z %7.2f\n",
                    static_cast<long long>(N), label.c_str(), mean, spread, Median(se),
                    spread > 0 ? (mean - p.friction) / (spread / 4) : 0.0);
      }
    }
  }

  std::printf(
      "\nAnnealing on random MDPs (10 states, 3 actions, seeds 3..5), alpha 0.5 -> 0.05, lag agent,\n"
      "exact friction, eps = 0: cumulative regret / the lag-optimal schedule's\n");
  struct Spec {
    const char* label;
    TemperatureSchedule schedule;
    MewConvention convention;
  };
  const Spec specs[] = {{"linear-beta", TemperatureSchedule::kLinearBeta, MewConvention::kText},
                        {"exp", TemperatureSchedule::kExponential, MewConvention::kText},
                        {"entropy-target", TemperatureSchedule::kEntropyTarget, MewConvention::kText},
                        {"text", TemperatureSchedule::kMew, MewConvention::kText},
                        {"algorithm1", TemperatureSchedule::kMew, MewConvention::kAlgorithm1},
                        {"reference-code", TemperatureSchedule::kMew, MewConvention::kReferenceCode},
                        {"bregman", TemperatureSchedule::kMew, MewConvention::kBregman}};
  std::printf("%-28s %4s %11s", "MDP", "S", "optimum");
  for (const Spec& sp : specs) std::printf(" %14s", sp.label);
  std::printf("\n");
  for (const bool deterministic : {true, false}) {
    for (uint64_t seed : {3, 4, 5}) {
      taskgeo::mdp::RandomMdpOptions mo = ro;
      mo.seed = seed;
      mo.deterministic = deterministic;
      const taskgeo::mdp::Mdp m = taskgeo::mdp::RandomErgodicMdp(mo);
      const Eigen::VectorXd r = m.Reward(Eigen::Vector2d(1.0, 0.5));
      for (int S : {25, 100}) {
        AnnealOptions o;
        o.alpha0 = 0.5;
        o.alpha_final = 0.05;
        o.steps = S;
        o.eps = 0;
        o.schedule = TemperatureSchedule::kOptimal;
        const double opt = RunAnnealing(m, r, o).cumulative_regret;
        std::printf("%-28s %4d %11.4e", (m.name() + (deterministic ? " deterministic" : " stochastic")).c_str(), S,
                    opt);
        for (const Spec& sp : specs) {
          o.schedule = sp.schedule;
          o.convention = sp.convention;
          std::printf(" %14.4f", RunAnnealing(m, r, o).cumulative_regret / opt);
        }
        std::printf("\n");
      }
    }
  }
  return 0;
}
