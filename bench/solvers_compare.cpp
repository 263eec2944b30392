// Geodesic solver comparison: length error against a reference, wall time
// and metric evaluations (medians over repeats, all in this run), for every
// solver and setting on the closed-form manifolds and on the grid world's
// sampled field. Prints a markdown table and writes CSV.
//
//   bench_solvers_compare [--out solvers.csv] [--repeats 3] [--field F.npy] [--quick] [--no-gridworld]
//   bench_solvers_compare --halfplane-shooting N [--method erk|adams|bdf]
//       (only: N warm half-plane shooting solves with that ODE method, the
//        median wall and thread-CPU ms and the error as JSON, for
//        bench/shooting_vs_scipy.py)
//
// Metric families: the closed forms; random-MDP fields (12 states, 3
// actions, 2 features, alpha 0.3, 41 x 41 over [-1, 1]^2, spline of log g)
// of seeds 1, 3, 5, 7; the exact metric of the seed-3 MDP on the fly; the
// grid world's field. Without --field the grid world's exact field (7 x 7,
// alpha 0.2) is computed on a 101 x 101 grid over [-1, 1]^2 first (a few
// seconds). A last table gives, per problem and solver, the cheapest
// setting whose length is within 1e-8 of the reference ("time to 1e-8").
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_mdp.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/solvers/registry.h"

using namespace taskgeo;

namespace {

struct Row {
  std::string problem, solver, setting, status;
  double length = 0, reference = 0, error = 0, ms = 0;
  long long evaluations = 0;
};

// CPU time of the calling thread, in ms.
double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

Row Run(const std::string& problem, const geometry::Metric& m, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
        double reference, const std::string& solver, const std::string& setting, const solvers::GeodesicOptions& o,
        int repeats, const geometry::Path* initial = nullptr) {
  Row row{problem, solver, setting, "converged"};
  row.reference = reference;
  std::vector<double> ms;
  for (int r = 0; r < repeats; ++r) {
    solvers::GeodesicResult result;
    const solvers::SolverSummary s = solvers::Solve(*solvers::MakeSolver(solver, o), m, a, b, &result, initial);
    if (!s.IsSolutionUsable()) {
      row.status = "failed";
      const std::string report = "geodesic " + s.BriefReport();  // SolveError's what()
      row.setting += " (" + report.substr(0, report.find(';')) + ")";
      return row;
    }
    ms.push_back(s.wall_ms);
    row.length = s.length;
    row.evaluations = s.metric_evaluations;
  }
  row.ms = Median(ms);
  row.error = reference > 0 ? std::abs(row.length / reference - 1) : 0;
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "solvers.csv", field_path, method = "erk";
  int repeats = 3, halfplane_shooting = 0;
  bool quick = false, gridworld = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--out") && i + 1 < argc)
      out = argv[++i];
    else if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc)
      repeats = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--field") && i + 1 < argc)
      field_path = argv[++i];
    else if (!std::strcmp(argv[i], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[i], "--no-gridworld"))
      gridworld = false;
    else if (!std::strcmp(argv[i], "--halfplane-shooting") && i + 1 < argc)
      halfplane_shooting = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--method") && i + 1 < argc)
      method = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [--out solvers.csv] [--repeats 3] [--field F.npy] [--quick] [--no-gridworld]\n",
                   argv[0]);
      return 2;
    }
  }
  if (halfplane_shooting > 0) {
    // Wall time is what the summary reports; the thread's CPU time is what
    // a shared machine cannot inflate (bench/shooting_vs_scipy.py compares both).
    const Eigen::Vector2d p(-1.0, 0.5), q(1.2, 1.5);
    const auto metric = geometry::PoincareHalfPlane();
    solvers::GeodesicOptions o;
    o.shooting.method = solvers::OdeMethodFromString(method);
    const auto solver = solvers::MakeSolver("shooting", o);
    std::vector<double> ms, cpu;
    double length = 0;
    int evaluations = 0;
    for (int r = 0; r < halfplane_shooting; ++r) {
      const double cpu0 = ThreadCpuMs();
      const auto result = solver->Solve(*metric, p, q);
      cpu.push_back(ThreadCpuMs() - cpu0);
      ms.push_back(result.summary.wall_ms);
      length = result.summary.length;
      evaluations = static_cast<int>(result.summary.metric_evaluations);
    }
    std::printf(
        "{\"median_ms\": %.6f, \"median_cpu_ms\": %.6f, \"relative_error\": %.3e, \"metric_evaluations\": %d, "
        "\"method\": \"%s\", \"repeats\": %d}\n",
        Median(ms), Median(cpu), std::abs(length / geometry::PoincareDistance(p, q) - 1), evaluations, method.c_str(),
        halfplane_shooting);
    return 0;
  }
  std::vector<Row> rows;
  struct Closed {
    std::string name;
    std::shared_ptr<const geometry::Metric> metric;
    Eigen::Vector2d a, b;
    double distance;
  };
  const Eigen::Vector2d p(-1.0, 0.5), q(1.2, 1.5), s0(0.6, -0.4), s1(2.3, 1.9), w0(-1.0, 0.3), w1(1.0, 0.6);
  const std::vector<Closed> closed = {
      {"poincare", geometry::PoincareHalfPlane(), p, q, geometry::PoincareDistance(p, q)},
      {"sphere", geometry::UnitSphere(), s0, s1, geometry::SphereDistance(s0, s1)},
      {"warped-flat", geometry::WarpedFlat(0.5), w0, w1, geometry::WarpedFlatDistance(w0, w1, 0.5)}};
  for (const Closed& c : closed) {
    for (int n : {17, 33, 65, 129}) {
      solvers::GeodesicOptions o;
      o.relaxation.points = n;
      rows.push_back(Run(c.name, *c.metric, c.a, c.b, c.distance, "relax", "N=" + std::to_string(n), o, repeats));
    }
    for (int n : {33, 129}) {
      solvers::GeodesicOptions o;
      o.shooting.output_points = n;
      rows.push_back(
          Run(c.name, *c.metric, c.a, c.b, c.distance, "shooting", "samples=" + std::to_string(n), o, repeats));
    }
    for (int m : {4, 8, 16, 24}) {
      solvers::GeodesicOptions o;
      o.spectral.terms = m;
      rows.push_back(Run(c.name, *c.metric, c.a, c.b, c.distance, "spectral", "M=" + std::to_string(m), o, repeats));
    }
    for (int res : quick ? std::vector<int>{41} : std::vector<int>{41, 101})
      for (int st : {4, 8, 16, 32}) {
        solvers::GeodesicOptions o;
        o.lattice.stencil = st;
        o.lattice.resolution = res;
        rows.push_back(Run(c.name, *c.metric, c.a, c.b, c.distance, "lattice",
                           std::to_string(st) + "-nbr " + std::to_string(res) + "^2", o, repeats));
      }
    rows.push_back(Run(c.name, *c.metric, c.a, c.b, c.distance, "auto", "default", {}, repeats));
  }

  // Random-MDP metrics: no closed form. The reference is shooting at
  // tighter tolerances (boundary 1e-12, CVODES rtol 1e-13), which the
  // other solvers meet to 1e-8 (tests/solvers/random_mdp_test.cpp).
  auto random_mdp = [](uint64_t seed) {
    mdp::RandomMdpOptions ro;
    ro.num_states = 12;
    ro.num_actions = 3;
    ro.num_features = 2;
    ro.seed = seed;
    return mdp::RandomErgodicMdp(ro);
  };
  auto smooth_rows = [&](const std::string& name, const geometry::Metric& m, bool exact) {
    const Eigen::Vector2d r0(-0.6, 0.5), r1(0.7, -0.4);
    solvers::GeodesicOptions tight;
    tight.shooting.boundary_tolerance = 1e-12;
    tight.shooting.relative_tolerance = 1e-13;
    tight.shooting.absolute_tolerance = 1e-15;
    const Row reference = Run(name, m, r0, r1, 0, "shooting", "boundary 1e-12, rtol 1e-13 (reference)", tight, 1);
    rows.push_back(reference);
    const int reps = exact ? 1 : repeats;
    rows.push_back(Run(name, m, r0, r1, reference.length, "shooting", "defaults", {}, reps));
    for (int n : exact ? std::vector<int>{65, 129} : std::vector<int>{65, 129, 257}) {
      solvers::GeodesicOptions o;
      o.relaxation.points = n;
      rows.push_back(Run(name, m, r0, r1, reference.length, "relax", "N=" + std::to_string(n), o, reps));
    }
    for (int terms : exact ? std::vector<int>{16} : std::vector<int>{16, 24, 32}) {
      solvers::GeodesicOptions o;
      o.spectral.terms = terms;
      rows.push_back(Run(name, m, r0, r1, reference.length, "spectral", "M=" + std::to_string(terms), o, reps));
    }
    if (!exact) {
      solvers::GeodesicOptions o;
      o.lattice.resolution = 41;
      rows.push_back(Run(name, m, r0, r1, reference.length, "lattice", "16-nbr 41^2", o, reps));
      rows.push_back(Run(name, m, r0, r1, reference.length, "auto", "lattice 41^2", o, reps));
    }
  };
  for (uint64_t seed : {1u, 3u, 5u, 7u}) {
    geometry::MetricFieldOptions fo;
    fo.maxent.alpha = 0.3;
    fo.progress = false;
    fo.threads = 2;
    geometry::SampledMetricOptions so;
    so.interpolation = geometry::SampledInterpolation::kSpline;
    const auto field = geometry::SampledMetric::FromField(
        geometry::SampleMetricField(random_mdp(seed), geometry::GridAxes::Uniform(2, -1.0, 1.0, 41), fo), so);
    smooth_rows("random-" + std::to_string(seed) + " field", *field, false);
  }
  {
    geometry::MdpMetricOptions mo;
    mo.maxent.alpha = 0.3;
    mo.domain = geometry::Domain{Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1), false};
    const geometry::MdpMetric exact(random_mdp(3), mo);
    smooth_rows("random-3 exact", exact, true);
  }

  // The grid world's sampled field: no closed form. Off the ridge the
  // metric is rank one, geodesics are not unique and relaxation finds the
  // local minimum next to its start (docs/solvers.md); the reference is the
  // one next to the 16-neighbour lattice route on the field's own grid,
  // refined by doubling to an estimated 1e-4 (relaxation.h's
  // length_tolerance: tighter is refused there, the minimum keeps sliding).
  if (gridworld) {
    std::shared_ptr<geometry::SampledMetric> field;
    if (!field_path.empty()) {
      field = geometry::SampledMetric::Load(field_path);
    } else {
      geometry::MetricFieldOptions fo;
      fo.progress = false;
      fo.threads = 2;
      field = geometry::SampledMetric::FromField(geometry::SampleMetricField(
          mdp::GridWorld(), geometry::GridAxes::Uniform(2, -1.0, 1.0, quick ? 41 : 101), fo));
    }
    const Eigen::Vector2d g0(0.0, 0.8), g1(0.8, 0.0);
    const int field_nodes = static_cast<int>(field->grid().axes[0].size());
    const std::string fname = "gridworld-" + std::to_string(field_nodes);
    solvers::GeodesicOptions on_grid;
    on_grid.lattice.axes = field->grid().axes;
    const auto route = solvers::MakeSolver("lattice", on_grid)->Solve(*field, g0, g1);
    solvers::GeodesicOptions tight = on_grid;
    tight.relaxation.length_tolerance = 1e-4;
    const Row reference = Run(fname, *field, g0, g1, 0, "relax",
                              "length tolerance 1e-4 from the lattice route (reference)", tight, 1, &route.path);
    rows.push_back(reference);
    for (int st : {4, 8, 16, 32}) {
      solvers::GeodesicOptions o = on_grid;
      o.lattice.stencil = st;
      rows.push_back(
          Run(fname, *field, g0, g1, reference.length, "lattice", std::to_string(st) + "-nbr field grid", o, repeats));
    }
    for (int n : {65, 129, 257, 513}) {
      solvers::GeodesicOptions o = on_grid;
      o.relaxation.points = n;
      rows.push_back(Run(fname, *field, g0, g1, reference.length, "relax",
                         "N=" + std::to_string(n) + " from the lattice route", o, repeats, &route.path));
    }
    for (double tolerance : {1e-3, 1e-5}) {
      solvers::GeodesicOptions o = on_grid;
      o.relaxation.length_tolerance = tolerance;
      std::ostringstream setting;
      setting << "length tolerance " << tolerance << " from the lattice route";
      rows.push_back(Run(fname, *field, g0, g1, reference.length, "relax", setting.str(), o, repeats, &route.path));
    }
    rows.push_back(Run(fname, *field, g0, g1, reference.length, "auto", "field grid", on_grid, repeats));
    for (int refine : {2, 4}) {
      // A finer lattice than the field's: its route leads relaxation to a lower local minimum.
      solvers::GeodesicOptions o;
      o.lattice.resolution = refine * (field_nodes - 1) + 1;
      o.lattice.lower = Eigen::Vector2d(field->grid().axes[0].front(), field->grid().axes[1].front());
      o.lattice.upper = Eigen::Vector2d(field->grid().axes[0].back(), field->grid().axes[1].back());
      const std::string res = std::to_string(o.lattice.resolution) + "^2";
      rows.push_back(Run(fname, *field, g0, g1, reference.length, "lattice", "16-nbr " + res, o, 1));
      rows.push_back(Run(fname, *field, g0, g1, reference.length, "auto", "lattice " + res, o, 1));
    }
    rows.push_back(Run(fname, *field, g0, g1, reference.length, "relax", "straight start", on_grid, 1));
    rows.push_back(Run(fname, *field, g0, g1, reference.length, "spectral", "straight start", on_grid, 1));
    rows.push_back(Run(fname, *field, g0, g1, reference.length, "shooting", "straight start", on_grid, 1));
  }

  std::printf("| problem | solver | setting | status | length | rel. error | median ms | metric evals |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::ostringstream csv;
  csv.precision(12);
  csv << "problem,solver,setting,status,length,reference,relative_error,median_ms,metric_evaluations\n";
  for (const Row& r : rows) {
    std::printf("| %s | %s | %s | %s | %.10f | %.2e | %.2f | %lld |\n", r.problem.c_str(), r.solver.c_str(),
                r.setting.c_str(), r.status.c_str(), r.length, r.error, r.ms, r.evaluations);
    std::string setting = r.setting;
    std::replace(setting.begin(), setting.end(), ',', ';');
    csv << r.problem << "," << r.solver << "," << setting << "," << r.status << "," << r.length << "," << r.reference
        << "," << r.error << "," << r.ms << "," << r.evaluations << "\n";
  }
  WriteFileAtomically(out, csv.str());

  // Time to 1e-8: per problem and solver, the cheapest converged setting within 1e-8 of the reference.
  std::printf("\n| problem | solver | time to 1e-8 (ms) | setting |\n|---|---|---|---|\n");
  std::vector<std::pair<std::string, std::string>> seen;
  for (const Row& r : rows) {
    if (r.reference <= 0 || std::find(seen.begin(), seen.end(), std::pair{r.problem, r.solver}) != seen.end()) continue;
    seen.emplace_back(r.problem, r.solver);
    const Row* best = nullptr;
    for (const Row& c : rows)
      if (c.problem == r.problem && c.solver == r.solver && c.reference > 0 && c.status == "converged" &&
          c.error <= 1e-8 && (!best || c.ms < best->ms))
        best = &c;
    if (best)
      std::printf("| %s | %s | %.2f | %s |\n", r.problem.c_str(), r.solver.c_str(), best->ms, best->setting.c_str());
    else
      std::printf("| %s | %s | not reached | |\n", r.problem.c_str(), r.solver.c_str());
  }
  std::printf(
      "\nwrote %s (%d repeats per row, medians; reference: closed forms, or for the grid world relax from the lattice "
      "route to length tolerance 1e-4)\n",
      out.c_str(), repeats);
  return 0;
}
