// Every geodesic solver by name, its options and summary as Python objects,
// the path as arrays.
#include "common.h"
#include "taskgeo/core/error.h"
#include "taskgeo/solvers/registry.h"

namespace taskgeo::python {
namespace {

// The options of one solver, or of all (GeodesicOptions), as GeodesicOptions.
solvers::GeodesicOptions OptionsFrom(const py::object& options) {
  if (options.is_none()) return {};
  if (py::isinstance<solvers::GeodesicOptions>(options)) return options.cast<solvers::GeodesicOptions>();
  solvers::GeodesicOptions o;
  if (py::isinstance<solvers::ShootingOptions>(options))
    o.shooting = options.cast<solvers::ShootingOptions>();
  else if (py::isinstance<solvers::RelaxationOptions>(options))
    o.relaxation = options.cast<solvers::RelaxationOptions>();
  else if (py::isinstance<solvers::LatticeOptions>(options))
    o.lattice = options.cast<solvers::LatticeOptions>();
  else if (py::isinstance<solvers::SpectralOptions>(options))
    o.spectral = options.cast<solvers::SpectralOptions>();
  else if (py::isinstance<solvers::PipelineOptions>(options))
    o.pipeline = options.cast<solvers::PipelineOptions>();
  else if (py::isinstance<solvers::EikonalOptions>(options))
    o.eikonal = options.cast<solvers::EikonalOptions>();
  else
    throw py::type_error(
        "options: expected GeodesicOptions or ShootingOptions, RelaxationOptions, LatticeOptions, "
        "SpectralOptions, PipelineOptions, EikonalOptions, got " +
        std::string(py::str(options.get_type())));
  return o;
}

}  // namespace

void BindSolvers(py::module_& m) {
  py::class_<solvers::ShootingOptions> shooting(m, "ShootingOptions", "solvers/shooting.h");
  DefKeywordInit(shooting);
  shooting.def_readwrite("segments", &solvers::ShootingOptions::segments)
      .def_property(
          "method", [](const solvers::ShootingOptions& o) { return solvers::ToString(o.method); },
          [](solvers::ShootingOptions& o, const std::string& s) { o.method = solvers::OdeMethodFromString(s); })
      .def_readwrite("relative_tolerance", &solvers::ShootingOptions::relative_tolerance)
      .def_readwrite("absolute_tolerance", &solvers::ShootingOptions::absolute_tolerance)
      .def_readwrite("max_steps", &solvers::ShootingOptions::max_steps)
      .def_readwrite("boundary_tolerance", &solvers::ShootingOptions::boundary_tolerance)
      .def_readwrite("max_newton_iterations", &solvers::ShootingOptions::max_newton_iterations)
      .def_readwrite("max_order", &solvers::ShootingOptions::max_order)
      .def_readwrite("max_step_halvings", &solvers::ShootingOptions::max_step_halvings)
      .def_readwrite("max_evaluations", &solvers::ShootingOptions::max_evaluations)
      .def_readwrite("output_points", &solvers::ShootingOptions::output_points)
      .def_readwrite("regularization", &solvers::ShootingOptions::regularization);

  py::class_<solvers::RelaxationOptions> relax(m, "RelaxationOptions", "solvers/relaxation.h");
  DefKeywordInit(relax);
  relax.def_readwrite("points", &solvers::RelaxationOptions::points)
      .def_readwrite("regularization", &solvers::RelaxationOptions::regularization)
      .def_readwrite("stationarity_tolerance", &solvers::RelaxationOptions::stationarity_tolerance)
      .def_readwrite("energy_tolerance", &solvers::RelaxationOptions::energy_tolerance)
      .def_readwrite("gradient_tolerance", &solvers::RelaxationOptions::gradient_tolerance)
      .def_readwrite("max_iterations", &solvers::RelaxationOptions::max_iterations)
      .def_readwrite("newton_handover", &solvers::RelaxationOptions::newton_handover)
      .def_readwrite("stall_window", &solvers::RelaxationOptions::stall_window)
      .def_readwrite("stall_decrease", &solvers::RelaxationOptions::stall_decrease)
      .def_readwrite("newton_iterations", &solvers::RelaxationOptions::newton_iterations)
      .def_readwrite("polish_steps", &solvers::RelaxationOptions::polish_steps)
      .def_readwrite("quadrature_tolerance", &solvers::RelaxationOptions::quadrature_tolerance)
      .def_readwrite("max_quadrature_depth", &solvers::RelaxationOptions::max_quadrature_depth)
      .def_readwrite("length_tolerance", &solvers::RelaxationOptions::length_tolerance)
      .def_readwrite("max_points", &solvers::RelaxationOptions::max_points);

  py::class_<solvers::LatticeOptions> lattice(m, "LatticeOptions", "solvers/lattice.h");
  DefKeywordInit(lattice);
  lattice.def_readwrite("stencil", &solvers::LatticeOptions::stencil)
      .def_readwrite("axes", &solvers::LatticeOptions::axes)
      .def_readwrite("resolution", &solvers::LatticeOptions::resolution)
      .def_readwrite("lower", &solvers::LatticeOptions::lower)
      .def_readwrite("upper", &solvers::LatticeOptions::upper)
      .def_readwrite("margin", &solvers::LatticeOptions::margin)
      .def_readwrite("edge_tolerance", &solvers::LatticeOptions::edge_tolerance)
      .def_readwrite("max_edge_depth", &solvers::LatticeOptions::max_edge_depth)
      .def_readwrite("regularization", &solvers::LatticeOptions::regularization);

  py::class_<solvers::SpectralOptions> spectral(m, "SpectralOptions", "solvers/spectral.h");
  DefKeywordInit(spectral);
  spectral.def_readwrite("terms", &solvers::SpectralOptions::terms)
      .def_readwrite("quadrature_nodes", &solvers::SpectralOptions::quadrature_nodes)
      .def_readwrite("algorithm", &solvers::SpectralOptions::algorithm)
      .def_readwrite("energy_tolerance", &solvers::SpectralOptions::energy_tolerance)
      .def_readwrite("gradient_tolerance", &solvers::SpectralOptions::gradient_tolerance)
      .def_readwrite("max_evaluations", &solvers::SpectralOptions::max_evaluations)
      .def_readwrite("output_points", &solvers::SpectralOptions::output_points)
      .def_readwrite("regularization", &solvers::SpectralOptions::regularization);

  py::class_<solvers::DistanceMapOptions> map_options(m, "DistanceMapOptions", "solvers/distance_map.h");
  DefKeywordInit(map_options);
  map_options.def_readwrite("axes", &solvers::DistanceMapOptions::axes)
      .def_readwrite("resolution", &solvers::DistanceMapOptions::resolution)
      .def_readwrite("lower", &solvers::DistanceMapOptions::lower)
      .def_readwrite("upper", &solvers::DistanceMapOptions::upper)
      .def_readwrite("order", &solvers::DistanceMapOptions::order)
      .def_readwrite("factoring", &solvers::DistanceMapOptions::factoring)
      .def_readwrite("source_radius", &solvers::DistanceMapOptions::source_radius)
      .def_readwrite("step", &solvers::DistanceMapOptions::step)
      .def_readwrite("regularization", &solvers::DistanceMapOptions::regularization);

  py::class_<solvers::EikonalOptions> eikonal(m, "EikonalOptions", "solvers/distance_map.h (solver 'eikonal')");
  DefKeywordInit(eikonal);
  eikonal.def_readwrite("map", &solvers::EikonalOptions::map).def_readwrite("margin", &solvers::EikonalOptions::margin);

  py::class_<solvers::DistanceMapSummary>(m, "DistanceMapSummary")
      .def_property_readonly("termination",
                             [](const solvers::DistanceMapSummary& s) { return solvers::ToString(s.termination); })
      .def_readonly("message", &solvers::DistanceMapSummary::message)
      .def_readonly("nodes", &solvers::DistanceMapSummary::nodes)
      .def_readonly("accepted", &solvers::DistanceMapSummary::accepted)
      .def_readonly("metric_evaluations", &solvers::DistanceMapSummary::metric_evaluations)
      .def_readonly("dropped_terms", &solvers::DistanceMapSummary::dropped_terms)
      .def_readonly("floored_nodes", &solvers::DistanceMapSummary::floored_nodes)
      .def_readonly("largest_offset", &solvers::DistanceMapSummary::largest_offset)
      .def_readonly("order", &solvers::DistanceMapSummary::order)
      .def_readonly("wall_ms", &solvers::DistanceMapSummary::wall_ms)
      .def_readonly("interpolant", &solvers::DistanceMapSummary::interpolant)
      .def("__str__", &solvers::DistanceMapSummary::BriefReport);

  py::class_<solvers::DistanceMap>(m, "DistanceMap")
      .def_readonly("axes", &solvers::DistanceMap::axes)
      .def_readonly("summary", &solvers::DistanceMap::summary)
      .def_property_readonly("source", [](const solvers::DistanceMap& d) { return FromVector(d.source); })
      .def_property_readonly(
          "distance",
          [](const solvers::DistanceMap& d) {
    std::vector<py::ssize_t> shape;
    for (const auto& a : d.axes) shape.push_back(static_cast<py::ssize_t>(a.size()));
    return FromVector(Eigen::Map<const Eigen::VectorXd>(d.distance.data(), Eigen::Index(d.distance.size())), shape);
          })
      .def_property_readonly(
          "flow",
          [](const solvers::DistanceMap& d) {
    std::vector<py::ssize_t> shape;
    for (const auto& a : d.axes) shape.push_back(static_cast<py::ssize_t>(a.size()));
    shape.push_back(static_cast<py::ssize_t>(d.axes.size()));
    return FromVector(Eigen::Map<const Eigen::VectorXd>(d.flow.data(), Eigen::Index(d.flow.size())), shape);
          })
      .def(
          "distance_at",
          [](const solvers::DistanceMap& d, const py::object& x) {
    return d.DistanceAt(ToVector(x, "lam", d.dimension()));
          },
          py::arg("lam"))
      .def(
          "backtrack",
          [](const solvers::DistanceMap& d, const py::object& x, double step) {
    return d.Backtrack(ToVector(x, "target", d.dimension()), step);
          },
          py::arg("target"), py::arg("step") = 0.25, "The globally shortest path from the source to target (Path)");

  m.def(
      "distance_map",
      [](const geometry::Metric& metric, const py::object& source, const py::object& options) {
    const solvers::DistanceMapOptions o =
        options.is_none() ? solvers::DistanceMapOptions{} : options.cast<solvers::DistanceMapOptions>();
    const Eigen::VectorXd s = ToVector(source, "source", metric.dimension());
    solvers::GeodesicOptions fits;  // the grid's nodes estimated before they are allocated
    fits.eikonal.map = o;
    solvers::RequireSolveFits("eikonal", fits, metric.dimension(),
                              {"points", "segments", "terms", "DistanceMapOptions.resolution"});
    return Interruptible([&] { return solvers::ComputeDistanceMap(metric, s, o); });
      },
      py::arg("metric"), py::arg("source"), py::arg("options") = py::none(),
      "The Riemannian distance map from source on a 2-D or 3-D grid (fast marching on Selling stencils; "
      "options: DistanceMapOptions)");

  py::class_<solvers::PipelineOptions> pipeline(m, "PipelineOptions", "solvers/pipeline.h (solver 'auto')");
  DefKeywordInit(pipeline);
  pipeline.def_readwrite("route", &solvers::PipelineOptions::route)
      .def_readwrite("polish", &solvers::PipelineOptions::polish)
      .def_readwrite("polish_max_condition", &solvers::PipelineOptions::polish_max_condition);

  py::class_<solvers::GeodesicOptions> all(m, "GeodesicOptions", "Every solver's options (solvers/registry.h)");
  DefKeywordInit(all);
  all.def_readwrite("shooting", &solvers::GeodesicOptions::shooting)
      .def_readwrite("relaxation", &solvers::GeodesicOptions::relaxation)
      .def_readwrite("lattice", &solvers::GeodesicOptions::lattice)
      .def_readwrite("spectral", &solvers::GeodesicOptions::spectral)
      .def_readwrite("eikonal", &solvers::GeodesicOptions::eikonal)
      .def_readwrite("pipeline", &solvers::GeodesicOptions::pipeline)
      .def("set_regularization", &solvers::GeodesicOptions::SetRegularization, py::arg("eps"));

  py::class_<solvers::SolverSummary>(m, "SolverSummary")
      .def_readonly("solver", &solvers::SolverSummary::solver)
      .def_property_readonly("termination",
                             [](const solvers::SolverSummary& s) { return solvers::ToString(s.termination); })
      .def_readonly("message", &solvers::SolverSummary::message)
      .def_readonly("iterations", &solvers::SolverSummary::iterations)
      .def_readonly("metric_evaluations", &solvers::SolverSummary::metric_evaluations)
      .def_readonly("wall_ms", &solvers::SolverSummary::wall_ms)
      .def_readonly("residual", &solvers::SolverSummary::residual)
      .def_readonly("tolerance", &solvers::SolverSummary::tolerance)
      .def_readonly("tolerance_met", &solvers::SolverSummary::tolerance_met)
      .def_readonly("regularization", &solvers::SolverSummary::regularization)
      .def_readonly("interpolant", &solvers::SolverSummary::interpolant)
      .def_readonly("length", &solvers::SolverSummary::length)
      .def_readonly("energy", &solvers::SolverSummary::energy)
      .def_readonly("path_points", &solvers::SolverSummary::path_points)
      .def_readonly("length_error", &solvers::SolverSummary::length_error)
      .def_readonly("stages", &solvers::SolverSummary::stages)
      .def("__str__", &solvers::SolverSummary::BriefReport);

  py::class_<solvers::GeodesicResult>(m, "GeodesicResult")
      .def_readonly("path", &solvers::GeodesicResult::path)
      .def_readonly("summary", &solvers::GeodesicResult::summary)
      .def_property_readonly("points", [](const solvers::GeodesicResult& r) { return FromMatrix(r.path.points); })
      .def_property_readonly("times", [](const solvers::GeodesicResult& r) { return FromVector(r.path.times); });

  m.def("solver_names", &solvers::SolverNames);
  m.def(
      "geodesic",
      [](const geometry::Metric& metric, const py::object& start, const py::object& end, const std::string& solver,
         const py::object& options, const geometry::Path* initial) {
    const solvers::GeodesicOptions o = OptionsFrom(options);
    RequireValid(o, "geodesic options");
    const Eigen::VectorXd from = ToVector(start, "start", metric.dimension());
    const Eigen::VectorXd to = ToVector(end, "end", metric.dimension());
    solvers::RequireSolveFits(
        solver, o, metric.dimension(),
        {"points", "ShootingOptions.segments", "SpectralOptions.terms", "LatticeOptions.resolution"});
    return Interruptible([&] { return solvers::MakeSolver(solver, o)->Solve(metric, from, to, initial); });
      },
      py::arg("metric"), py::arg("start"), py::arg("end"), py::arg("solver") = "auto", py::arg("options") = py::none(),
      py::arg("initial") = nullptr,
      "A geodesic from start to end: solver shooting, relax, lattice, eikonal, spectral or auto; options: "
      "GeodesicOptions "
      "or the solver's own Options; raises taskgeo.Error unless it converged.");
}

}  // namespace taskgeo::python
