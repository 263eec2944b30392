#include <cstdio>

#include "taskgeo/geometry/friction.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/solvers/registry.h"

int main() {
  using namespace taskgeo;
  const mdp::Mdp m = mdp::GridWorld();
  const mdp::MaxEntSolution s = mdp::SolveMaxEnt(m, Eigen::Vector2d(0.2, 0.6));
  const geometry::FrictionTensor z = geometry::ComputeFriction(m, s);
  const auto r =
      solvers::MakeSolver("relax")->Solve(*geometry::WarpedFlat(), Eigen::Vector2d(-1, 0), Eigen::Vector2d(1, 0.5));
  std::printf("gain %.15g zeta_11 %.15g geodesic %.12g\n", s.gain, z.zeta(1, 1), r.summary.length);
  return 0;
}
