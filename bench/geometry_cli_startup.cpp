// Start-up of the `taskgeo` command line, and the metric field through it.
//
//   bench_geometry_cli_startup TASKGEO [REPEATS]
//
// Each row is the median wall time of REPEATS runs of a child process
// (posix_spawn + waitpid, output to /dev/null). The start-up overhead of a
// subcommand is its median minus that of /bin/true (the cost of any process)
// minus the median of the same computation done in this process. The last
// rows time the exact 101 x 101 grid-world field through `taskgeo
// metric-field` against SampleMetricField plus SaveMetricField in this
// process (the same options as bench_geometry_metric_field), and their ratio.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "taskgeo/core/error.h"
#include "taskgeo/geometry/friction.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/mdp/builders.h"

extern char** environ;
using namespace taskgeo;

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double Seconds(const std::function<void()>& f) {
  const auto start = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct RunTimes {
  double wall = 0;  // median wall time
  double cpu = 0;   // median user + system time of the child (what a loaded machine does not inflate)
};

// Medians of running argv (exit status 0 required).
RunTimes MedianRun(std::vector<std::string> argv, int repeats) {
  std::vector<char*> c;
  for (std::string& a : argv) c.push_back(a.data());
  c.push_back(nullptr);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&files, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  std::vector<double> walls, cpus;
  for (int r = 0; r < repeats; ++r) {
    struct rusage usage {};
    walls.push_back(Seconds([&] {
      pid_t pid = 0;
      Require(::posix_spawn(&pid, c[0], &files, nullptr, c.data(), environ) == 0, "cannot start " + argv[0]);
      int status = 0;
      ::wait4(pid, &status, 0, &usage);
      Require(WIFEXITED(status) && WEXITSTATUS(status) == 0, argv[0] + " " + argv[1] + " failed");
    }));
    cpus.push_back(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
                   1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec));
  }
  posix_spawn_file_actions_destroy(&files);
  return {Median(walls), Median(cpus)};
}

double MedianOf(const std::function<void()>& f, int repeats) {
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r) times.push_back(Seconds(f));
  return Median(times);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s TASKGEO [REPEATS]\n", argv[0]);
    return 2;
  }
  const std::string taskgeo = argv[1];
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 21;
  const mdp::Mdp grid_world = mdp::GridWorld({7, 0.0});
  mdp::MaxEntOptions maxent;
  maxent.alpha = 0.2;

  const RunTimes spawn = MedianRun({"/bin/true", "-"}, repeats);
  const RunTimes help = MedianRun({taskgeo, "--help"}, repeats);
  const RunTimes friction_cli = MedianRun({taskgeo, "friction", "--lambda", "0.2,0.6", "--alpha", "0.2"}, repeats);
  const double friction_in = MedianOf(
      [&] {
    const mdp::MaxEntSolution s = mdp::SolveMaxEnt(grid_world, Eigen::Vector2d(0.2, 0.6), maxent);
    geometry::ComputeFriction(grid_world, s);
      },
      repeats);
  std::printf("medians of %d runs (wall, child cpu): /bin/true %.1f ms, %.1f ms\n", repeats, 1e3 * spawn.wall,
              1e3 * spawn.cpu);
  std::printf("  taskgeo --help                 %7.1f ms, cpu %6.1f ms   start-up overhead %6.1f ms\n", 1e3 * help.wall,
              1e3 * help.cpu, 1e3 * (help.wall - spawn.wall));
  std::printf(
      "  taskgeo friction (one point)   %7.1f ms, cpu %6.1f ms   start-up overhead %6.1f ms "
      "(in-process %.2f ms)\n",
      1e3 * friction_cli.wall, 1e3 * friction_cli.cpu, 1e3 * (friction_cli.wall - spawn.wall - friction_in),
      1e3 * friction_in);
  std::fflush(stdout);

  const int field_repeats = std::max(1, std::min(repeats, 3));
  char dir_template[] = "/tmp/taskgeo_bench_XXXXXX";
  Require(::mkdtemp(dir_template) != nullptr, "cannot create a temporary directory");
  const std::string out = std::string(dir_template) + "/field.npy";
  geometry::MetricFieldOptions o;
  o.maxent = maxent;
  o.progress = false;
  const geometry::GridAxes grid = geometry::GridAxes::Uniform(2, -1.0, 1.0, 101);
  geometry::MetricField field;
  const double field_in = MedianOf([&] { field = geometry::SampleMetricField(grid_world, grid, o); }, field_repeats);
  const double save =
      MedianOf([&] { geometry::SaveMetricField(std::string(dir_template) + "/in.npy", field); }, field_repeats);
  try {
    const RunTimes field_cli =
        MedianRun({taskgeo, "metric-field", "--alpha", "0.2", "--range", "-1:1", "--resolution", "101", "--out", out},
                  field_repeats);
    std::printf(
        "exact 101 x 101 field, medians of %d: taskgeo metric-field %.3f s (cpu %.3f s), in-process %.3f s "
        "+ writing its files %.3f s, ratio %.2f\n",
        field_repeats, field_cli.wall, field_cli.cpu, field_in, save, field_cli.wall / (field_in + save));
  } catch (const Error& e) {
    std::printf("exact 101 x 101 field: in-process %.3f s; through the CLI: %s\n", field_in, e.what());
  }
  std::system(("rm -rf " + std::string(dir_template)).c_str());
  return 0;
}
