// Exact regret of every agent model and the predicted excess work against
// values computed outside the library (tests/reference/make_reference.py:
// mpmath at 60 digits from docs/definitions.md §1-§4, soft policy iteration
// on dense matrices, the fundamental matrix of the state chain).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "../reference/reference_values.h"
#include "taskgeo/curricula/regret.h"
#include "taskgeo/mdp/builders.h"

namespace {

using namespace taskgeo;
using namespace taskgeo::curricula;
namespace ref = taskgeo_reference;

mdp::Mdp Build(const ref::CurriculumCase& c) {
  return c.grid_world ? mdp::GridWorld({c.size, c.slip}) : mdp::TwoStateChain(c.switch_cost);
}

Schedule Line(const ref::CurriculumCase& c) {
  Eigen::VectorXd from(c.dimension), to(c.dimension);
  for (int d = 0; d < c.dimension; ++d) {
    from[d] = c.from[static_cast<size_t>(d)];
    to[d] = c.to[static_cast<size_t>(d)];
  }
  return LinearSchedule(from, to, c.stages);
}

// Regrets of 1e-12..1.5 and works of 1e-5..5e-2, each a difference of two
// gains or a product of a friction, from double-precision solves: measured
// worst 2.7e-14 absolute (two_state, lag) and 1.5e-13 relative on values
// above 1e-3 (docs/testing.md); the bound is 10x both.
constexpr double kAbsolute = 3e-13, kRelative = 1.5e-12;

double Excess(double value, double reference) {
  return std::abs(value - reference) / (kAbsolute + kRelative * std::abs(reference));
}

TEST(ReferenceRegret, EveryAgentMatchesTheIndependentValuePerStage) {
  for (const ref::CurriculumCase& c : ref::kCurricula) {
    const mdp::Mdp m = Build(c);
    const Schedule s = Line(c);
    for (int a = 0; a < c.num_agents; ++a) {
      const ref::AgentRegret& r = c.agents[static_cast<size_t>(a)];
      SCOPED_TRACE(std::string(c.name) + " " + r.agent);
      CurriculumOptions o;
      o.agent.model = AgentModelFromString(r.agent);
      o.alpha = c.alpha;
      const CurriculumEvaluation ev = EvaluateCurriculum(m, s, o);
      ASSERT_EQ(static_cast<int>(ev.stages.size()), c.stages + 1);
      double worst_abs = 0, worst_rel = 0;
      for (int k = 0; k <= c.stages; ++k) {
        const double got = ev.stages[static_cast<size_t>(k)].regret, want = r.regret[static_cast<size_t>(k)];
        EXPECT_LE(Excess(got, want), 1.0) << "stage " << k << ": " << got << " vs " << want;
        worst_abs = std::max(worst_abs, std::abs(got - want));
        if (want != 0) worst_rel = std::max(worst_rel, std::abs(got / want - 1));
      }
      EXPECT_LE(Excess(ev.cumulative_regret, r.cumulative), 1.0) << ev.cumulative_regret << " vs " << r.cumulative;
      std::printf("%-10s %-6s cumulative %.12e (reference %.12e), worst stage |d| %.1e, rel %.1e\n", c.name, r.agent,
                  ev.cumulative_regret, r.cumulative, worst_abs, worst_rel);
    }
  }
}

TEST(ReferenceExcessWork, PredictedWorkMatchesTheIndependentValuePerStage) {
  for (const ref::CurriculumCase& c : ref::kCurricula) {
    SCOPED_TRACE(c.name);
    CurriculumOptions o;
    o.alpha = c.alpha;
    const CurriculumEvaluation ev = EvaluateCurriculum(Build(c), Line(c), o);
    double worst = 0;
    for (int k = 0; k <= c.stages; ++k) {
      const double got = ev.stages[static_cast<size_t>(k)].predicted, want = c.predicted[static_cast<size_t>(k)];
      EXPECT_LE(Excess(got, want), 1.0) << "stage " << k << ": " << got << " vs " << want;
      if (want != 0) worst = std::max(worst, std::abs(got / want - 1));
    }
    EXPECT_LE(Excess(ev.predicted_excess_work, c.predicted_total), 1.0);
    std::printf("%-10s W %.12e (reference %.12e), worst stage rel %.1e\n", c.name, ev.predicted_excess_work,
                c.predicted_total, worst);
  }
}

}  // namespace
