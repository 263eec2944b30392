// The core layer's shared algorithms against independent answers: the
// Illinois root finder, the layered dynamic program (against enumerating
// every path) and adaptive bisection (against closed-form integrals).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "taskgeo/core/bisection.h"
#include "taskgeo/core/layered_path.h"
#include "taskgeo/core/roots.h"

namespace taskgeo {
namespace {

TEST(IllinoisRoot, FindsTheCubeRootOfTwoSuperlinearly) {
  int evaluations = 0;
  auto f = [&](double x) {
    ++evaluations;
    return x * x * x - 2;
  };
  const double root = IllinoisRoot(f, 1.0, 2.0, f(1.0), f(2.0), 1e-14, 1e-15, 0.0);
  EXPECT_NEAR(root, std::cbrt(2.0), 1e-14);
  // Bisection would need ~47 evaluations for 1e-14; Illinois is superlinear.
  EXPECT_LT(evaluations, 16);
}

TEST(IllinoisRoot, BisectsTowardAnInfiniteEndAndStopsAtAJump) {
  // f = +infinity above 0.7: bisection until a finite end is found.
  auto f = [](double x) { return x < 0.7 ? x - 0.45 : std::numeric_limits<double>::infinity(); };
  EXPECT_NEAR(IllinoisRoot(f, 0.0, 1.0, -0.45, f(1.0), 1e-14, 1e-15, 0.0), 0.45, 1e-14);
  // A jump from -1 to +2 at 0.3: no |f| is small; the bracket closes on the
  // jump and one of its ends comes back.
  auto step = [](double x) { return x < 0.3 ? -1.0 : 2.0; };
  EXPECT_NEAR(IllinoisRoot(step, 0.0, 1.0, -1.0, 2.0, 1e-12, 1e-12, 0.0), 0.3, 1e-11);
}

TEST(LayeredPath, MatchesEveryPathEnumerated) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int N = 5, K = 4;
  for (int trial = 0; trial < 20; ++trial) {
    // A random graph; about a third of the edges absent.
    std::vector<double> c(N * N);
    for (double& v : c) v = u(rng) < 0.35 ? std::numeric_limits<double>::infinity() : u(rng);
    auto edges = [&](int64_t m, auto visit) {
      for (int n = 0; n < N; ++n)
        if (std::isfinite(c[size_t(m * N + n)])) visit(n, c[size_t(m * N + n)]);
    };
    const int source = trial % N, target = (trial * 3 + 1) % N;
    const LayeredPath p = ShortestLayeredPath(N, K, source, target, edges);
    double best = std::numeric_limits<double>::infinity();
    for (int code = 0; code < N * N * N; ++code) {  // the K - 1 interior nodes
      const int path[K + 1] = {source, code % N, code / N % N, code / (N * N), target};
      double sum = 0;
      for (int k = 0; k < K; ++k) sum += c[size_t(path[k] * N + path[k + 1])];
      best = std::min(best, sum);
    }
    if (std::isinf(best)) {
      EXPECT_TRUE(std::isinf(p.cost));
      EXPECT_TRUE(p.nodes.empty());
      continue;
    }
    EXPECT_NEAR(p.cost, best, 1e-14);
    ASSERT_EQ(p.nodes.size(), size_t(K) + 1);
    EXPECT_EQ(p.nodes.front(), source);
    EXPECT_EQ(p.nodes.back(), target);
    double along = 0;
    for (int k = 0; k < K; ++k) along += c[size_t(p.nodes[size_t(k)] * N + p.nodes[size_t(k) + 1])];
    EXPECT_EQ(along, p.cost);
  }
}

// Adaptive Simpson of f on [0, 1] through the engine, in either order.
template <class F>
double Simpson(const F& f, double tolerance, BisectionOrder order, std::vector<double>* lefts) {
  struct Interval {
    double l, r, whole;
  };
  auto rule = [&](double l, double r) { return (r - l) / 6 * (f(l) + 4 * f(0.5 * (l + r)) + f(r)); };
  double total = 0;
  Bisection<Interval>().Run(
      Interval{0, 1, rule(0, 1)},
      [&](const Interval& I) {
    const double m = 0.5 * (I.l + I.r);
    return std::make_pair(Interval{I.l, m, rule(I.l, m)}, Interval{m, I.r, rule(m, I.r)});
      },
      [&](const Interval& I, const Interval& a, const Interval& b, int depth) {
    if (depth < 40 && std::abs(a.whole + b.whole - I.whole) > 15 * tolerance * (I.r - I.l)) return false;
    total += a.whole + b.whole;
    lefts->push_back(I.l);
    return true;
  },
      order);
  return total;
}

TEST(Bisection, AdaptiveSimpsonMeetsClosedFormsInEitherOrder) {
  std::vector<double> lefts;
  // sqrt is singular in its derivative at 0: the pieces crowd there.
  EXPECT_NEAR(Simpson([](double x) { return std::sqrt(x); }, 1e-12, BisectionOrder::kLeftFirst, &lefts), 2.0 / 3.0,
              1e-11);
  EXPECT_TRUE(std::is_sorted(lefts.begin(), lefts.end()));
  EXPECT_GT(lefts.size(), 20u);
  EXPECT_LT(lefts[1], 1e-6);
  lefts.clear();
  EXPECT_NEAR(Simpson([](double x) { return std::exp(x); }, 1e-13, BisectionOrder::kRightFirst, &lefts),
              std::exp(1.0) - 1, 1e-12);
  EXPECT_TRUE(std::is_sorted(lefts.rbegin(), lefts.rend()));
}

}  // namespace
}  // namespace taskgeo
