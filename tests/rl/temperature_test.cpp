// The temperature schedulers: update rules, baselines, checkpoints, and the
// friction estimators against exact values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/friction.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/maxent.h"
#include "taskgeo/rl/temperature.h"

namespace {

using namespace taskgeo;
using namespace taskgeo::rl;

std::vector<double> Ar1(int64_t n, double phi, uint64_t seed, double mean = 0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<double> x(static_cast<size_t>(n));
  double y = 0;
  for (auto& v : x) v = mean + (y = phi * y + normal(rng));
  return x;
}

// AR(1) x_t = phi x_{t-1} + e_t, Var e = 1: C(k) = phi^k / (1 - phi^2), so
// the exact friction is zeta = C(0) / (1 - phi) and S2 = C(0) (1+phi)/(1-phi).
double Ar1Zeta(double phi) { return 1.0 / ((1 - phi * phi) * (1 - phi)); }

// A stationary AR(1) series (x_0 drawn from the stationary law).
std::vector<double> StationaryAr1(int64_t n, double phi, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<double> x(static_cast<size_t>(n));
  double y = normal(rng) / std::sqrt(1 - phi * phi);
  for (auto& v : x) {
    v = y;
    y = phi * y + normal(rng);
  }
  return x;
}

struct Replicas {
  double mean = 0, sd = 0, coverage = 0, median_stderr = 0;
};

Replicas RunReplicas(FrictionWindow window, double phi, int64_t n, int R) {
  RewardFrictionEstimator est(FrictionOptions{window, 5.0});
  const double zeta = Ar1Zeta(phi);
  double sum = 0, sum2 = 0;
  int inside = 0;
  std::vector<double> se;
  for (int i = 0; i < R; ++i) {
    const std::vector<double> x = StationaryAr1(n, phi, 5000 + uint64_t(i));
    const RewardFriction f = est.Estimate(x.data(), n);
    EXPECT_TRUE(f.resolved);
    sum += f.one_sided;
    sum2 += f.one_sided * f.one_sided;
    inside += std::abs(f.one_sided - zeta) <= 2 * f.standard_error;
    se.push_back(f.standard_error);
  }
  std::sort(se.begin(), se.end());
  Replicas r;
  r.mean = sum / R;
  r.sd = std::sqrt(std::max(0.0, sum2 / R - r.mean * r.mean) * R / (R - 1));
  r.coverage = double(inside) / R;
  r.median_stderr = se[se.size() / 2];
  return r;
}

// Bias and error bars of each consistent estimator against the exact
// integrated autocovariance over R = 400 replicas of n = 20000 (a binomial
// sd of the coverage is 1.1%):
//  - the mean within 3 of its own standard errors plus the estimator's
//    known bias bound: O(tau / n) for Sokal's window, O(tau / b) for batch
//    means of batches of b; Geyer's sequences stop at the first
//    non-positive pair, so positive noise lengthens them (an upward
//    selection bias, measured 1-2% for geyer, 2-3.4% for geyer-ips): 2.5%
//    and 5%;
//  - sokal and geyer: the median error bar within 15% of the replicas'
//    spread and 2-standard-error bars covering 92-98% (95% expected);
//  - geyer-ips: its data-chosen window adds spread that Bartlett's formula
//    (for a fixed window) does not see: error bar 0.6-1.15 of the spread,
//    coverage >= 90%;
//  - batch means: its O(tau / b) bias lowers the coverage at phi = 0.9
//    (measured 0.88): >= 85%.
TEST(FrictionEstimators, MatchTheExactAr1FrictionWithCalibratedErrorBars) {
  const int R = 400;
  const int64_t n = 20000;
  for (double phi : {0.5, 0.9}) {
    const double zeta = Ar1Zeta(phi), tau = (1 + phi) / (1 - phi);
    for (FrictionWindow w : {FrictionWindow::kSokal, FrictionWindow::kGeyerMonotone, FrictionWindow::kGeyerPositive,
                             FrictionWindow::kBatchMeans}) {
      SCOPED_TRACE(ToString(w) + ", phi = " + std::to_string(phi));
      const Replicas r = RunReplicas(w, phi, n, R);
      const bool batch = w == FrictionWindow::kBatchMeans, ips = w == FrictionWindow::kGeyerPositive;
      const double systematic = batch                                 ? tau / std::floor(std::sqrt(double(n)))
                                : w == FrictionWindow::kGeyerMonotone ? 0.025
                                : ips                                 ? 0.05
                                                                      : 10 * tau / double(n);
      EXPECT_LT(std::abs(r.mean - zeta), 3 * r.sd / std::sqrt(double(R)) + systematic * zeta)
          << "mean " << r.mean << " exact " << zeta;
      const double ratio = r.median_stderr / r.sd;
      EXPECT_GE(ratio, ips ? 0.6 : 0.85) << "median error bar " << r.median_stderr << ", spread " << r.sd;
      EXPECT_LE(ratio, 1.15) << "median error bar " << r.median_stderr << ", spread " << r.sd;
      EXPECT_GE(r.coverage, batch ? 0.85 : ips ? 0.90 : 0.92);
      EXPECT_LE(r.coverage, 0.98);
      std::printf("  %-12s phi %.1f: mean/exact %.4f, spread/exact %.4f, median se/spread %.3f, coverage %.3f\n",
                  ToString(w).c_str(), phi, r.mean / zeta, r.sd / zeta, ratio, r.coverage);
    }
  }
}

// The full lag sum is an identity, not an estimate: with 1/n normalisation
// the lags of a mean-centred series satisfy C(0) + 2 sum_{k>=1} C(k) = 0, so
// the one-sided sum is C(0)/2 whatever the data.
TEST(FrictionEstimators, FullLagSumOfACentredSeriesIsHalfTheVariance) {
  for (int64_t n : {17, 1000, 4096}) {
    for (uint64_t seed : {1, 2, 3}) {
      const std::vector<double> x = seed == 3 ? StationaryAr1(n, 0.99, seed) : Ar1(n, 0.3 * double(seed), seed, 4.0);
      geometry::AutocovarianceFft fft(static_cast<int>(n));
      const std::vector<double> c = fft.Autocovariance(x.data());  // (n - k)-normalised
      double full = 0;
      for (int64_t k = 0; k < n; ++k) full += c[size_t(k)] * double(n - k) / double(n);
      EXPECT_NEAR(full, 0.5 * c[0], 1e-12 * c[0] * double(n)) << "n = " << n;
      // reference-code sums the (n - k)-normalised lags: the same degenerate
      // sum with the last lags magnified.
      RewardFrictionEstimator reference(FrictionOptions{FrictionWindow::kReferenceCode, 5});
      EXPECT_EQ(reference.Estimate(x.data(), n).window, n - 1);
    }
  }
}

TEST(FrictionEstimators, NamesRoundTripAndConstantSeriesHasNoFriction) {
  for (FrictionWindow w : {FrictionWindow::kSokal, FrictionWindow::kGeyerMonotone, FrictionWindow::kGeyerPositive,
                           FrictionWindow::kBatchMeans, FrictionWindow::kReferenceCode})
    EXPECT_EQ(FromString<FrictionWindow>(ToString(w)), w);
  EXPECT_THROW(FromString<FrictionWindow>("full"), Error);
  const std::vector<double> flat(100, 3.0);
  const RewardFriction f = RewardFrictionEstimator().Estimate(flat.data(), 100);
  EXPECT_EQ(f.one_sided, 0.0);
  EXPECT_EQ(f.standard_error, 0.0);
}

TEST(MewStep, FourConventions) {
  const double beta = 8, eta = 1e-3, eps = 1e-8, zeta = 2.5, s2 = 4.0;
  EXPECT_DOUBLE_EQ(MewStep(MewConvention::kText, beta, eta, eps, zeta, s2), eta / std::sqrt(zeta + eps));
  EXPECT_DOUBLE_EQ(MewStep(MewConvention::kAlgorithm1, beta, eta, eps, zeta, s2), eta / (beta * std::sqrt(zeta + eps)));
  EXPECT_DOUBLE_EQ(MewStep(MewConvention::kReferenceCode, beta, eta, eps, zeta, s2), eta / std::sqrt(beta * zeta));
  EXPECT_DOUBLE_EQ(MewStep(MewConvention::kBregman, beta, eta, eps, zeta, s2), eta * std::sqrt(beta / (s2 + eps)));
  // The authors' floor on beta * sum C, and clipping of a negative estimate.
  EXPECT_DOUBLE_EQ(MewStep(MewConvention::kReferenceCode, beta, eta, eps, -1.0, s2), eta / std::sqrt(1e-3));
  EXPECT_DOUBLE_EQ(MewStep(MewConvention::kText, beta, eta, eps, -1.0, s2), eta / std::sqrt(eps));
  EXPECT_THROW(MewStep(MewConvention::kText, beta, eta, 0.0, 0.0, s2), Error);
  for (auto c :
       {MewConvention::kText, MewConvention::kAlgorithm1, MewConvention::kReferenceCode, MewConvention::kBregman})
    EXPECT_EQ(FromString<MewConvention>(ToString(c)), c);
}

// No step from an unresolved estimate; no step beyond the cap.
TEST(MewScheduler, HoldsOnUnresolvedEstimatesAndCapsTheStep) {
  TemperatureOptions o;
  o.eta = 1e-3;
  MewScheduler s(o);
  RewardFriction f;
  f.one_sided = 2.0;
  f.standard_error = 0.1;
  SchedulerReport r = s.Step(f);  // resolved: the text rule's step
  EXPECT_FALSE(r.held);
  EXPECT_NEAR(r.delta_beta, 1e-3 / std::sqrt(2.0 + 1e-8), 1e-14);  // (beta + d) - beta rounds
  for (double zeta : {0.0, -3.0}) {                                // non-positive
    f.one_sided = zeta;
    r = s.Step(f);
    EXPECT_TRUE(r.held);
    EXPECT_EQ(r.delta_beta, 0.0);
  }
  f.one_sided = 2.0;
  f.standard_error = 1.01;  // relative error above 0.5
  EXPECT_TRUE(s.Step(f).held);
  f.standard_error = 0.1;
  f.resolved = false;  // the window rule was not met
  r = s.Step(f);
  EXPECT_TRUE(r.held);
  EXPECT_EQ(r.held_updates, 4);
  EXPECT_DOUBLE_EQ(r.beta, 5.0 + 1e-3 / std::sqrt(2.0 + 1e-8));
  // A tiny friction asks for a huge step: cut to 0.1% of beta.
  f.resolved = true;
  f.one_sided = 1e-12;
  f.standard_error = 0;
  const double before = s.beta();
  r = s.Step(f);
  EXPECT_TRUE(r.capped);
  EXPECT_DOUBLE_EQ(r.beta, before * 1.001);
  EXPECT_EQ(r.capped_updates, 1);
  // Both survive a checkpoint.
  MewScheduler t(o);
  t.LoadState(s.SaveState());
  EXPECT_EQ(t.Step(f).capped_updates, 2);
  // Without the hold (the tabular experiments), a zero friction steps eta / sqrt(eps).
  o.hold_unresolved = false;
  o.max_relative_step = 0;
  MewScheduler u(o);
  f.one_sided = 0;
  EXPECT_NEAR(u.Step(f).delta_beta, 1e-3 / std::sqrt(1e-8), 1e-12);
}

TEST(TemperatureOptions, RejectsBadValuesByName) {
  TemperatureOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  try {
    FromString<MewConvention>("sqrt");
    ADD_FAILURE() << "sqrt accepted as a MEW convention";
  } catch (const Error& e) {
    why = e.what();
  }
  EXPECT_NE(why.find("sqrt"), std::string::npos);
  o = {};
  o.alpha0 = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("alpha0"), std::string::npos);
  o = {};
  o.mode = FromString<TemperatureSchedule>("exp");
  EXPECT_FALSE(o.IsValid(&why));  // total_steps missing
  EXPECT_NE(why.find("total_steps"), std::string::npos);
  EXPECT_THROW(MakeTemperatureScheduler(o), Error);
}

TEST(Baselines, ReachAlphaFinalInTotalSteps) {
  TemperatureOptions o;
  o.alpha0 = 0.2;
  o.alpha_final = 0.02;
  o.total_steps = 10;
  o.warmup = 3;
  for (const char* mode : {"linear-beta", "exp"}) {
    o.mode = FromString<TemperatureSchedule>(mode);
    auto s = MakeTemperatureScheduler(o);
    SchedulerReport r;
    for (int k = 0; k < 3; ++k) EXPECT_FALSE(s->Update({}).updated);
    EXPECT_DOUBLE_EQ(s->alpha(), 0.2);
    for (int k = 0; k < 5; ++k) r = s->Update({});
    // Half way: beta midway (linear-beta) or alpha geometric mean (exp).
    if (o.mode == TemperatureSchedule::kLinearBeta) {
      EXPECT_NEAR(r.beta, 0.5 * (5 + 50), 1e-12);
    } else {
      EXPECT_NEAR(r.alpha, std::sqrt(0.2 * 0.02), 1e-15);
    }
    for (int k = 0; k < 10; ++k) r = s->Update({});
    EXPECT_NEAR(r.alpha, 0.02, 1e-15) << mode;
  }
  o.mode = FromString<TemperatureSchedule>("const");
  EXPECT_DOUBLE_EQ(MakeTemperatureScheduler(o)->Update({}).alpha, 0.2);
}

TEST(EntropyTarget, AdamOnLogAlphaMovesTowardTheTarget) {
  TemperatureOptions o;
  o.mode = FromString<TemperatureSchedule>("auto");
  o.target_entropy = -1.0;
  o.learning_rate = 0.01;
  auto s = MakeTemperatureScheduler(o);
  EXPECT_EQ(s->name(), "auto");
  // Entropy 2 > target -1: alpha falls; Adam's first step is lr |g| / (|g| + 1e-8).
  SchedulerInput in;
  in.mean_log_pi = -2.0;
  const SchedulerReport r = s->Update(in);
  EXPECT_NEAR(std::log(r.alpha), std::log(0.2) - 0.01, 1e-9);
  in.mean_log_pi = 3.0;  // entropy -3 < target: alpha rises again
  for (int k = 0; k < 50; ++k) s->Update(in);
  EXPECT_GT(s->alpha(), 0.2);
}

// Saves mid-run, restores into a fresh scheduler, continues both with the
// same inputs: every later alpha must agree bit for bit.
void CheckRoundTrip(const TemperatureOptions& o) {
  SCOPED_TRACE(ToString(o.mode) + "/" + ToString(o.convention) + "/" + ToString(o.estimator) + "/" +
               ToString(o.window));
  const std::vector<double> rewards = Ar1(3000, 0.8, 7, 1.5);
  auto a = MakeTemperatureScheduler(o);
  auto feed = [&](TemperatureScheduler& s, int64_t t) {
    SchedulerInput in;
    in.rewards = rewards.data();
    in.num_rewards = 1000 + t * 10;
    in.num_new_rewards = t == 0 ? -1 : 10;
    in.mean_log_pi = -1.0 + 0.01 * double(t % 7);
    in.step = t;
    return s.Update(in);
  };
  for (int64_t t = 0; t < 40; ++t) feed(*a, t);
  auto b = MakeTemperatureScheduler(o);
  b->LoadState(a->SaveState());
  EXPECT_EQ(a->alpha(), b->alpha());
  for (int64_t t = 40; t < 80; ++t) {
    const SchedulerReport ra = feed(*a, t), rb = feed(*b, t);
    ASSERT_EQ(ra.alpha, rb.alpha) << "update " << t;
    ASSERT_EQ(ra.friction, rb.friction);
  }
  EXPECT_NE(a->alpha(), o.alpha0);
}

TEST(Checkpoint, SaveLoadRoundTripIsExact) {
  TemperatureOptions o;
  o.recency = 1500;
  o.eta = 1e-2;
  o.warmup = 5;
  for (const char* c : {"text", "algorithm1", "reference-code", "bregman"}) {
    o.convention = FromString<MewConvention>(c);
    CheckRoundTrip(o);
  }
  o.estimator = FromString<FrictionEstimatorKind>("rolling");
  o.max_lag = 200;
  o.window = FromString<FrictionWindow>("sokal");
  CheckRoundTrip(o);
  TemperatureOptions b;
  b.mode = FromString<TemperatureSchedule>("auto");
  b.learning_rate = 1e-2;
  CheckRoundTrip(b);
  b.mode = FromString<TemperatureSchedule>("exp");
  b.total_steps = 100;
  CheckRoundTrip(b);
  // A state from another scheduler is refused, naming both.
  auto mew = MakeTemperatureScheduler(o);
  try {
    MakeTemperatureScheduler(b)->LoadState(mew->SaveState());
    FAIL() << "loaded a foreign state";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(mew->name()), std::string::npos) << e.what();
  }
}

TEST(Rolling, MatchesTheFftRecomputeOnASlidingWindow) {
  const int64_t N = 2000;
  const int L = 300;
  // A large mean: the shift keeps the lagged products of fluctuation size.
  const std::vector<double> x = Ar1(7 * N + 123, 0.9, 3, 1000.0);
  RollingAutocovariance rolling(N, L);
  RewardFrictionEstimator fft(FrictionOptions{FrictionWindow::kReferenceCode, 5.0});
  geometry::AutocovarianceFft plan(static_cast<int>(N));
  double worst = 0;
  for (size_t t = 0; t < x.size(); ++t) {
    rolling.Push(x[t]);
    if (t + 1 >= size_t(N) && (t % 997 == 0 || t + 1 == x.size())) {
      const std::vector<double> exact = plan.Autocovariance(x.data() + (t + 1 - size_t(N)));
      const std::vector<double> c = rolling.Autocovariance();
      ASSERT_EQ(c.size(), size_t(L) + 1);
      for (int k = 0; k <= L; ++k) worst = std::max(worst, std::abs(c[size_t(k)] - exact[size_t(k)]) / exact[0]);
    }
  }
  EXPECT_LT(worst, 1e-10);
  // Every estimator gives the FFT's answer from the rolling window (lags
  // beyond L do not matter to the windowed ones here: tau_int ~ 10).
  for (FrictionWindow w : {FrictionWindow::kSokal, FrictionWindow::kGeyerMonotone, FrictionWindow::kGeyerPositive,
                           FrictionWindow::kBatchMeans}) {
    const FrictionOptions fo{w, 5.0};
    const RewardFriction a = rolling.Estimate(fo);
    const RewardFriction b = RewardFrictionEstimator(fo).Estimate(x.data() + (x.size() - size_t(N)), N);
    EXPECT_NEAR(a.one_sided, b.one_sided, 1e-9 * b.one_sided) << ToString(w);
    EXPECT_NEAR(a.standard_error, b.standard_error, 1e-9 * b.standard_error) << ToString(w);
    EXPECT_EQ(a.window, b.window) << ToString(w);
  }
  // Before the window fills, the lags held are those the data allow.
  RollingAutocovariance small(100, 50);
  for (int t = 0; t < 10; ++t) small.Push(x[size_t(t)]);
  EXPECT_EQ(small.Autocovariance().size(), 10u);
}

// zeta(beta) of an i.i.d. bandit is Var_pi(r): a closed-form metric whose
// 1-D geodesic t(beta) = (1/eta) int sqrt(metric) is a quadrature.
struct BanditMetric {
  Eigen::Vector3d r{0.0, 0.5, 1.0};
  double Variance(double beta) const {
    const Eigen::Vector3d w = (beta * (r.array() - r.maxCoeff())).exp();
    const Eigen::Vector3d p = w / w.sum();
    const double mean = p.dot(r);
    return p.dot((r.array() - mean).square().matrix());
  }
};

// Gauss-Legendre (5 points) over n panels of [a, b].
template <class F>
double Integrate(F f, double a, double b, int n = 2000) {
  const double x[5] = {0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640, 0.9061798459386640};
  const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665, 0.2369268850561891,
                       0.2369268850561891};
  double sum = 0, h = (b - a) / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 5; ++j) sum += 0.5 * h * w[j] * f(a + h * (i + 0.5) + 0.5 * h * x[j]);
  return sum;
}

TEST(Geodesic, SchedulerDrivenByTheExactMetricReproducesTheClosedForm) {
  const BanditMetric m;
  // The closed-form metric is the exact friction of geometry/ for this MDP.
  const mdp::Mdp bandit = mdp::Bandit(m.r);
  for (double beta : {2.0, 7.0}) {
    mdp::MaxEntOptions so;
    so.alpha = 1 / beta;
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(bandit, Eigen::VectorXd::Ones(1), so);
    const geometry::FrictionTensor z = geometry::IntegratedCorrelation(bandit, sol, bandit.features());
    EXPECT_NEAR(z.zeta(0, 0), m.Variance(beta), 1e-14);
  }
  struct Case {
    const char* convention;
    double (*density)(double beta, double zeta);  // sqrt of the metric in beta
  };
  const Case cases[] = {
      {"text", [](double, double z) { return std::sqrt(z); }},
      {"algorithm1", [](double b, double z) { return b * std::sqrt(z); }},
      {"reference-code", [](double b, double z) { return std::sqrt(b * z); }},
      {"bregman", [](double b, double z) { return std::sqrt(z / b); }},
  };
  const double beta0 = 1.0, beta_end = 10.0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.convention);
    const double length = Integrate([&](double b) { return c.density(b, m.Variance(b)); }, beta0, beta_end);
    // Forward Euler in curriculum time: the arrival time's error is first
    // order in the step, so it shrinks tenfold per tenfold more steps, and
    // 2e6 steps put it below 1e-6.
    double error[2];
    const int64_t steps[2] = {200000, 2000000};
    for (int i = 0; i < 2; ++i) {
      TemperatureOptions o;
      o.alpha0 = 1 / beta0;
      o.convention = FromString<MewConvention>(c.convention);
      o.eps = 0;
      o.eta = length / double(steps[i]);
      MewScheduler s(o);
      int64_t k = 0;
      while (s.beta() < beta_end) {
        const double z = m.Variance(s.beta());
        RewardFriction f;  // exact, i.i.d.: one-sided = two-sided = C(0), no error bar
        f.one_sided = f.two_sided = f.variance = z;
        s.Step(f);
        ++k;
      }
      // Arrival time from the closed form, at the beta actually reached.
      const double t_exact = Integrate([&](double b) { return c.density(b, m.Variance(b)); }, beta0, s.beta()) / o.eta;
      error[i] = std::abs(double(k) - t_exact) / double(steps[i]);
    }
    EXPECT_LT(error[1], 1e-6);
    EXPECT_GT(error[0] / error[1], 5.0);
  }
}

}  // namespace
