// definitions §2's reference table, 7x7 grid world, alpha 0.2, every entry against
// tests/reference/make_reference.py (mpmath, 60 digits).
#include <gtest/gtest.h>

#include <cstdio>

#include "../reference/reference_values.h"
#include "taskgeo/geometry/friction.h"
#include "taskgeo/mdp/builders.h"

namespace {

using namespace taskgeo;

namespace ref = taskgeo_reference;

// The library states its accuracy relative to the largest entry (FrictionTensor::accuracy).
// Entries the table gives to 12 digits: relative 1e-10 (measured worst 4.2e-12, at (0.3, 0.3)
// by policy iteration). Entries the table writes as ~0 (1e-45 .. 1e-21): absolute
// 1e-14 max|zeta|, the rounding of the largest entry, so that any floor or leak above
// it fails (measured 1e-35 max|zeta| or less: they come out to 1e-11 of themselves).
constexpr double kRelative = 1e-10, kZeroFloor = 1e-14;
constexpr double kNegligible = 1e-12;  // |reference| / max|zeta| below this: a ~0 entry

class ReferenceTable : public ::testing::TestWithParam<mdp::MaxEntMethod> {};

TEST_P(ReferenceTable, GainAndExactFriction) {
  const mdp::Mdp m = mdp::GridWorld();
  mdp::MaxEntOptions o;
  o.method = GetParam();
  for (const ref::FrictionPoint& r : ref::kExactTable) {
    SCOPED_TRACE(testing::Message() << "lambda = (" << r.lambda1 << ", " << r.lambda2 << ")");
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(r.lambda1, r.lambda2), o);
    EXPECT_NEAR(sol.gain, r.gain, 1e-12);
    EXPECT_LE(sol.residual, 1e-12);
    const geometry::FrictionTensor z = geometry::ComputeFriction(m, sol);
    const double scale = std::max(std::abs(r.zeta[0]), std::abs(r.zeta[3]));
    for (int e = 0; e < 4; ++e) {
      const double got = z.zeta(e / 2, e % 2), want = r.zeta[static_cast<size_t>(e)];
      const double bound = std::abs(want) < kNegligible * scale ? kZeroFloor * scale : kRelative * std::abs(want);
      EXPECT_LE(std::abs(got - want), bound) << "zeta(" << e / 2 << ", " << e % 2 << ") = " << got << " vs " << want;
      std::printf("zeta(%d,%d) = %.17g, reference %.17g, |d| / max|zeta| = %.1e\n", e / 2, e % 2, got, want,
                  std::abs(got - want) / scale);
    }
    EXPECT_LT(z.accuracy, 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, ReferenceTable,
                         ::testing::Values(mdp::MaxEntMethod::kPolicyIteration, mdp::MaxEntMethod::kPerron));

}  // namespace
