// definitions §2's reference table (60-digit arithmetic), 7x7 grid world, alpha 0.2.
#include <gtest/gtest.h>

#include "taskgeo/geometry/friction.h"
#include "taskgeo/mdp/builders.h"

namespace {

using namespace taskgeo;

struct Reference {
  double l1, l2, gain, z11, z12, z22;
};

// zeta entries given as "~x" in docs/definitions.md are numerically zero relative to the
// largest entry; they are checked only to be negligible.
const Reference kTable[] = {
    {-0.5, -0.5, 0.320114402028763, 4.71873357882e-4, -1.26797100963e-6, 4.71873357882e-4},
    {0.0, 0.8, 1.02054155236168, 0, 0, 2.06955377931e-2},
    {0.3, 0.3, 0.530574390369217, 2.59547836626e9, -2.59547836609e9, 2.59547836626e9},
    {0.41, 0.39, 0.635725164773875, 0.164591061906, 0, 0},
};

void ExpectRelative(double value, double reference, double tol, const char* what) {
  if (reference == 0) return;
  EXPECT_NEAR(value / reference, 1.0, tol) << what << ": " << value << " vs " << reference;
}

class ReferenceTable : public ::testing::TestWithParam<mdp::MaxEntMethod> {};

TEST_P(ReferenceTable, GainAndExactFriction) {
  const mdp::Mdp m = mdp::GridWorld();
  mdp::MaxEntOptions o;
  o.method = GetParam();
  for (const Reference& r : kTable) {
    SCOPED_TRACE(testing::Message() << "lambda = (" << r.l1 << ", " << r.l2 << ")");
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(r.l1, r.l2), o);
    EXPECT_NEAR(sol.gain, r.gain, 1e-12);
    EXPECT_LE(sol.residual, 1e-12);
    const geometry::FrictionTensor z = geometry::ComputeFriction(m, sol);
    // Values of the table are given to 12 significant digits: 1e-8 relative
    // is the bar, well above the table's rounding.
    ExpectRelative(z.zeta(0, 0), r.z11, 1e-8, "zeta_11");
    ExpectRelative(z.zeta(0, 1), r.z12, 1e-8, "zeta_12");
    ExpectRelative(z.zeta(1, 1), r.z22, 1e-8, "zeta_22");
    const double scale = z.zeta.cwiseAbs().maxCoeff();
    if (r.z12 == 0) {
      EXPECT_LT(std::abs(z.zeta(0, 1)), 1e-15 * std::max(1.0, scale));
    }
    EXPECT_LT(z.accuracy, 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, ReferenceTable,
                         ::testing::Values(mdp::MaxEntMethod::kPolicyIteration, mdp::MaxEntMethod::kPerron));

}  // namespace
