// Throughput of the metric field on the paper's 7x7 grid world (alpha 0.2):
// the full 101 x 101 grid over (-1, 1)^2 with the exact friction, then the
// paper's recipe (T = 2000 truncated sum, mu by power iteration) on a
// subsample for the ratio. Prints medians of repeated runs.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/mdp/builders.h"

using namespace taskgeo;

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 5;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 0;
  const mdp::Mdp grid_world = mdp::GridWorld({7, 0.0});
  geometry::MetricFieldOptions o;
  o.maxent.alpha = 0.2;
  o.threads = threads;
  o.progress = false;
  const geometry::GridAxes grid = geometry::GridAxes::Uniform(2, -1.0, 1.0, 101);
  std::vector<double> walls;
  geometry::MetricFieldSummary s;
  for (int r = 0; r < repeats; ++r) {
    geometry::SampleMetricField(grid_world, grid, o, &s);
    walls.push_back(s.wall_seconds);
  }
  std::sort(walls.begin(), walls.end());
  const double median = walls[walls.size() / 2];
  std::printf("exact friction, 101 x 101 grid, %d threads: median %.3f s over %d runs, %.0f points/s\n", s.threads,
              median, repeats, s.points / median);
  std::printf("  per point (summed over threads): solve %.1f us, friction %.1f us, %.2f MaxEnt iterations\n",
              1e6 * s.solve_seconds / s.points, 1e6 * s.friction_seconds / s.points, s.mean_iterations);

  geometry::MetricFieldOptions paper = o;
  paper.friction.method = geometry::FrictionMethod::kTruncated;
  paper.friction.horizon = 2000;
  const geometry::GridAxes coarse = geometry::GridAxes::Uniform(2, -1.0, 1.0, 11);
  geometry::SampleMetricField(grid_world, coarse, paper, &s);
  const double paper_rate = s.points / s.wall_seconds;
  std::printf(
      "truncated T = 2000 (paper's sum, power-iteration mu), 11 x 11 grid: %.0f points/s "
      "(solve %.1f us, friction %.1f us per point)\n",
      paper_rate, 1e6 * s.solve_seconds / s.points, 1e6 * s.friction_seconds / s.points);
  std::printf("exact / truncated throughput ratio: %.1fx\n", (grid.num_points() / median) / paper_rate);
  return 0;
}
