// Cost growth of one exact friction point (MaxEnt solve + exact friction)
// with the grid world's side N (S = N^2 states), alpha 0.2, lambda = (0.2, 0.6)
// off the ridge: the dense state reduction against the sparse LU path, and
// the log-log slope of time against S for each.
//
// usage: bench_geometry_sparse_friction [max_side=200] [dense_max_side=30] [csv]
// Prints one row per (side, solver) with the median of a few repeats, in wall
// seconds and in process CPU seconds (the latter less disturbed by other
// load on a shared machine); with a third argument also writes those rows as
// CSV to that file.
//
// usage: bench_geometry_sparse_friction ridge [max_side=50]
// The ridge lambda = (0.2, 0.2), where double precision stalls or
// underflows: one point each at sides 7, 10, 15, 20, 30, 50, 70, 100 up to
// max_side (one run each: they are long), with the precision the extended
// solve chose, its Newton iterations, zeta_11 and the stated accuracy.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "taskgeo/geometry/friction.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/maxent.h"

using namespace taskgeo;

namespace {

struct Row {
  int side;
  std::string solver;
  double seconds, cpu_seconds;
  int iterations;
  double gain, zeta22;
};

Row Measure(int side, mdp::ChainSolver solver) {
  const mdp::Mdp m = mdp::GridWorld({side, 0.0});
  mdp::MaxEntOptions o;
  o.alpha = 0.2;
  o.chain.solver = solver;
  const int repeats = side <= 50 ? 5 : 3;
  std::vector<double> times, cpu_times;
  Row row{side, mdp::ToString(solver), 0, 0, 0, 0, 0};
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpu_start = std::clock();
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(0.2, 0.6), o);
    const geometry::FrictionTensor f = geometry::ComputeFriction(m, sol);
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    cpu_times.push_back(double(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    row.iterations = sol.iterations;
    row.gain = sol.gain;
    row.zeta22 = f.zeta(1, 1);
  }
  std::sort(times.begin(), times.end());
  std::sort(cpu_times.begin(), cpu_times.end());
  row.seconds = times[times.size() / 2];
  row.cpu_seconds = cpu_times[cpu_times.size() / 2];
  return row;
}

// Least-squares slope of log(CPU seconds) against log(S) over rows with S >= s_min.
double Exponent(const std::vector<Row>& rows, const std::string& solver, int s_min) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const Row& r : rows)
    if (r.solver == solver && r.side * r.side >= s_min) {
      const double x = std::log(double(r.side) * r.side), y = std::log(r.cpu_seconds);
      n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
  return n >= 2 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : NAN;
}

}  // namespace

int Ridge(int max_side) {
  std::printf("%6s %8s %10s %10s %7s %6s %28s %10s %12s\n", "side", "states", "wall_s", "cpu_s", "digits", "iters",
              "zeta_11", "accuracy", "precision");
  for (int side : {7, 10, 15, 20, 30, 50, 70, 100}) {
    if (side > max_side) break;
    const mdp::Mdp m = mdp::GridWorld({side, 0.0});
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpu_start = std::clock();
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(0.2, 0.2), {});
    const geometry::FrictionTensor f = geometry::ComputeFriction(m, sol);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpu = double(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    std::printf("%6d %8d %10.3f %10.3f %7d %6d %28.17g %10.3g %12.3g\n", side, side * side, wall, cpu,
                sol.extended_digits, sol.extended_iterations, f.zeta(0, 0), f.accuracy, sol.chain->precision_error());
    std::fflush(stdout);
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "ridge") return Ridge(argc > 2 ? std::atoi(argv[2]) : 50);
  const int max_side = argc > 1 ? std::atoi(argv[1]) : 200;
  const int dense_max_side = argc > 2 ? std::atoi(argv[2]) : 30;
  std::vector<Row> rows;
  std::printf("%6s %8s %16s %10s %10s %6s %20s %16s\n", "side", "states", "solver", "wall_s", "cpu_s", "iters", "gain",
              "zeta_22");
  for (int side : {7, 10, 14, 20, 30, 50, 70, 100, 140, 200}) {
    if (side > max_side) break;
    for (mdp::ChainSolver solver : {mdp::ChainSolver::kStateReduction, mdp::ChainSolver::kSparseLU}) {
      if (solver == mdp::ChainSolver::kStateReduction && side > dense_max_side) continue;
      rows.push_back(Measure(side, solver));
      const Row& r = rows.back();
      std::printf("%6d %8d %16s %10.5f %10.5f %6d %20.15g %16.10g\n", r.side, r.side * r.side, r.solver.c_str(),
                  r.seconds, r.cpu_seconds, r.iterations, r.gain, r.zeta22);
      std::fflush(stdout);
    }
  }
  std::printf("CPU time ~ S^k fitted over S >= 400: state-reduction k = %.2f, sparse-lu k = %.2f\n",
              Exponent(rows, "state-reduction", 400), Exponent(rows, "sparse-lu", 400));
  if (argc > 3) {
    const std::string path = argv[3], tmp = path + ".tmp";
    FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) return std::perror(tmp.c_str()), 1;
    std::fprintf(f, "side,states,solver,wall_seconds,cpu_seconds,iterations,gain,zeta22\n");
    for (const Row& r : rows)
      std::fprintf(f, "%d,%d,%s,%.6g,%.6g,%d,%.15g,%.12g\n", r.side, r.side * r.side, r.solver.c_str(), r.seconds,
                   r.cpu_seconds, r.iterations, r.gain, r.zeta22);
    std::fclose(f);
    if (std::rename(tmp.c_str(), path.c_str()) != 0) return std::perror(path.c_str()), 1;
  }
  return 0;
}
