// Geodesic solver comparison: length error against a reference, wall time
// and metric evaluations (medians over repeats, all in this run), for every
// solver and setting on the closed-form manifolds and on the grid world's
// sampled field. Prints a markdown table and writes CSV.
//
//   bench_solvers_compare [--out solvers.csv] [--repeats 3] [--field F.npy] [--quick]
//
// Without --field the grid world's exact field (7 x 7, alpha 0.2) is
// computed on a 101 x 101 grid over [-1, 1]^2 first (a few seconds).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/geometry/metric_field.h"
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
  try {
    for (int r = 0; r < repeats; ++r) {
      const auto result = solvers::MakeSolver(solver, o)->Solve(m, a, b, initial);
      ms.push_back(result.summary.wall_ms);
      row.length = result.summary.length;
      row.evaluations = result.summary.metric_evaluations;
    }
    row.ms = Median(ms);
    row.error = reference > 0 ? std::abs(row.length / reference - 1) : 0;
  } catch (const Error& e) {
    row.status = "failed";
    const std::string what = e.what();
    row.setting += " (" + what.substr(0, what.find(';')) + ")";
  }
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "solvers.csv", field_path;
  int repeats = 3;
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc) repeats = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--field") && i + 1 < argc) field_path = argv[++i];
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
    else {
      std::fprintf(stderr, "usage: %s [--out solvers.csv] [--repeats 3] [--field F.npy] [--quick]\n", argv[0]);
      return 2;
    }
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
      rows.push_back(Run(c.name, *c.metric, c.a, c.b, c.distance, "shooting", "samples=" + std::to_string(n), o, repeats));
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

  // The grid world's sampled field: no closed form. Off the ridge the
  // metric is rank one, geodesics are not unique and relaxation finds the
  // local minimum next to its start (docs/solvers.md); the reference is the
  // one next to the 16-neighbour lattice route on the field's own grid,
  // refined by doubling to an estimated 1e-4 (relaxation.h's
  // length_tolerance: tighter is refused there, the minimum keeps sliding).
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
  const Row reference =
      Run(fname, *field, g0, g1, 0, "relax", "length tolerance 1e-4 from the lattice route (reference)", tight, 1, &route.path);
  rows.push_back(reference);
  for (int st : {4, 8, 16, 32}) {
    solvers::GeodesicOptions o = on_grid;
    o.lattice.stencil = st;
    rows.push_back(Run(fname, *field, g0, g1, reference.length, "lattice", std::to_string(st) + "-nbr field grid", o, repeats));
  }
  for (int n : {65, 129, 257, 513}) {
    solvers::GeodesicOptions o = on_grid;
    o.relaxation.points = n;
    rows.push_back(Run(fname, *field, g0, g1, reference.length, "relax", "N=" + std::to_string(n) + " from the lattice route",
                       o, repeats, &route.path));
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
  std::printf("\nwrote %s (%d repeats per row, medians; reference: closed forms, or for the grid world relax from the lattice route to length tolerance 1e-4)\n",
              out.c_str(), repeats);
  return 0;
}
