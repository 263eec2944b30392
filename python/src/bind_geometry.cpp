// The metric field (NumPy arrays with their axes, the CLI's .npy files),
// metrics (a field, the exact MDP metric, the closed forms, a Python
// callable) and paths with their length, energy and excess work.
#include <memory>
#include <optional>
#include <thread>

#include "common.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/progress.h"
#include "taskgeo/geometry/field_smoothing.h"
#include "taskgeo/geometry/metric.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_mdp.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/geometry/path.h"

namespace taskgeo::python {
namespace {

using geometry::Metric;

struct Field {
  geometry::MetricField field;
  std::optional<geometry::MetricFieldSummary> summary;  // absent for a field read from files
  // (zeta + zeta^T) / 2 in zeta's layout, made on the first read of
  // MetricField.metric and viewed by every read after it.
  mutable std::optional<Eigen::MatrixXd> metric;
};

std::vector<py::ssize_t> GridShape(const geometry::GridAxes& grid) {
  const std::vector<int64_t> grid_shape = grid.shape();
  return std::vector<py::ssize_t>(grid_shape.begin(), grid_shape.end());
}

// A read-only NumPy view, kept alive by `owner`, of an Eigen N x K matrix
// (column-major) whose rows are the grid's points in C order: shape grid +
// tail, the tail's entries (K of them) in C order over the columns. No copy:
// the grid axes step through the rows, the tail axes through the columns
// (N doubles apart). Read-only because the field's arrays are one job's
// result (the summary, its files and a SampledMetric made from it describe
// them); np.array(view) gives a writable copy.
py::array PointView(const py::object& owner, const double* data, int64_t rows, std::vector<py::ssize_t> grid_shape,
                    const std::vector<py::ssize_t>& tail) {
  const size_t grid_axes = grid_shape.size();
  std::vector<py::ssize_t> shape = std::move(grid_shape);
  shape.insert(shape.end(), tail.begin(), tail.end());
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t step = sizeof(double);
  for (size_t a = grid_axes; a-- > 0;) {
    strides[a] = step;
    step *= shape[a];
  }
  step = static_cast<py::ssize_t>(sizeof(double)) * rows;
  for (size_t a = shape.size(); a-- > grid_axes;) {
    strides[a] = step;
    step *= shape[a];
  }
  py::array view(py::dtype::of<double>(), shape, strides, data, owner);
  view.attr("setflags")(py::arg("write") = false);
  return view;
}

py::array PointView(const py::object& owner, const Eigen::MatrixXd& rows, const std::vector<py::ssize_t>& tail) {
  const Field& f = owner.cast<const Field&>();
  return PointView(owner, rows.data(), rows.rows(), GridShape(f.field.grid), tail);
}

py::array PointView(const py::object& owner, const Eigen::VectorXd& values) {
  const Field& f = owner.cast<const Field&>();
  return PointView(owner, values.data(), values.size(), GridShape(f.field.grid), {});
}

// Field::metric, made on the first call.
const Eigen::MatrixXd& MetricOf(const Field& f) {
  if (!f.metric) {
    const Eigen::MatrixXd& zeta = f.field.zeta;
    const int L = f.field.grid.dimension();
    f.metric.emplace(zeta.rows(), zeta.cols());
    for (int i = 0; i < L; ++i)
      for (int j = 0; j < L; ++j) f.metric->col(i * L + j) = 0.5 * (zeta.col(i * L + j) + zeta.col(j * L + i));
  }
  return *f.metric;
}

// SampleMetricField over consecutive blocks of the first axis, so that a
// Ctrl-C between blocks stops the field (the library has no cancellation
// hook). The chunks, and so every warm start, are those of one call: a
// chunk is a run of the last axis and each block holds whole chunks. With
// a checkpoint directory, a custom chunk size or a single axis it is one call.
geometry::MetricField SampleInterruptibly(const mdp::Mdp& x, const geometry::GridAxes& grid,
                                          geometry::MetricFieldOptions o, geometry::MetricFieldSummary* summary) {
  const bool blocks = o.checkpoint_dir.empty() && o.chunk_size == 0 && grid.dimension() >= 2;
  geometry::RequireMetricFieldFits(x, grid, o);  // the whole field, before the first block is allocated
  if (!blocks) return Interruptible([&] { return geometry::SampleMetricField(x, grid, o, summary); });
  const int64_t rows = static_cast<int64_t>(grid.axes[0].size());
  const int64_t per_row = grid.num_points() / rows;
  const int threads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  // Blocks of >= 4 chunks per thread keep the threads busy; ~1/50 of the field each.
  const int64_t step =
      std::max<int64_t>({1, rows / 50, 4 * threads * static_cast<int64_t>(grid.axes.back().size()) / per_row});
  ProgressBar progress("metric field", rows, o.progress);
  o.progress = false;
  geometry::MetricField field;
  *summary = {};
  const int L = x.num_features();
  for (int64_t r0 = 0; r0 < rows; r0 += step) {
    const int64_t r1 = std::min(rows, r0 + step);
    geometry::GridAxes block = grid;
    block.axes[0].assign(grid.axes[0].begin() + r0, grid.axes[0].begin() + r1);
    geometry::MetricFieldSummary s;
    const geometry::MetricField part = Interruptible([&] { return geometry::SampleMetricField(x, block, o, &s); });
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (r0 == 0) {
      field = part;
      field.grid = grid;
      const int64_t n = grid.num_points();
      field.gain.resize(n);
      field.feature_mean.resize(n, L);
      field.zeta.resize(n, L * L);
      field.accuracy.resize(n);
      field.condition.resize(n);
      field.residual.resize(n);
      field.status.resize(static_cast<size_t>(n));
      field.reason.resize(static_cast<size_t>(n));
    }
    const int64_t at = r0 * per_row, m = part.num_points();
    field.gain.segment(at, m) = part.gain;
    field.feature_mean.middleRows(at, m) = part.feature_mean;
    field.zeta.middleRows(at, m) = part.zeta;
    field.accuracy.segment(at, m) = part.accuracy;
    field.condition.segment(at, m) = part.condition;
    field.residual.segment(at, m) = part.residual;
    std::copy(part.status.begin(), part.status.end(), field.status.begin() + at);
    std::copy(part.reason.begin(), part.reason.end(), field.reason.begin() + at);
    for (size_t k = 0; k < s.status_counts.size(); ++k) summary->status_counts[k] += s.status_counts[k];
    const double iterations = summary->mean_iterations * summary->points + s.mean_iterations * s.points;
    summary->points += s.points;
    summary->chunks += s.chunks;
    summary->threads = s.threads;
    summary->wall_seconds += s.wall_seconds;
    summary->solve_seconds += s.solve_seconds;
    summary->friction_seconds += s.friction_seconds;
    summary->max_residual = std::max(summary->max_residual, s.max_residual);
    summary->max_accuracy = std::max(summary->max_accuracy, s.max_accuracy);
    summary->mean_iterations = iterations / summary->points;
    progress.Advance(r1 - r0);
  }
  progress.Finish();
  return field;
}

geometry::GridAxes AxesFrom(const py::object& axes, const py::object& range, int resolution, int L) {
  if (!axes.is_none()) {
    geometry::GridAxes g;
    for (const py::handle& a : axes) {
      const Eigen::VectorXd v = ToVector(a, "axes[" + std::to_string(g.axes.size()) + "]");
      g.axes.emplace_back(v.data(), v.data() + v.size());
    }
    Require(g.dimension() == L, "metric_field: " + std::to_string(g.dimension()) + " axes given, the MDP has " +
                                    std::to_string(L) + " features");
    return g;
  }
  const Eigen::VectorXd r = ToVector(range, "range (lo, hi)", 2);
  return geometry::GridAxes::Uniform(L, r[0], r[1], resolution);
}

Eigen::VectorXd Lambda(const Metric& metric, const py::object& lam) {
  return ToVector(lam, "lambda", metric.dimension());
}

// A Python callable held by C++ code that may run without the GIL: called
// and released with it.
std::shared_ptr<py::function> HoldCallable(const py::function& f) {
  return std::shared_ptr<py::function>(new py::function(f), [](py::function* p) {
    py::gil_scoped_acquire acquire;
    delete p;
  });
}

geometry::Domain DomainFrom(const py::object& lower, const py::object& upper, bool open, int dimension) {
  geometry::Domain d = geometry::Domain::Unbounded(dimension);
  if (!lower.is_none()) d.lower = ToVector(lower, "lower", dimension);
  if (!upper.is_none()) d.upper = ToVector(upper, "upper", dimension);
  d.open = open;
  return d;
}

}  // namespace

const geometry::MetricField& FieldOf(const py::handle& field) { return field.cast<const Field&>().field; }

void BindGeometry(py::module_& m) {
  py::class_<geometry::MetricFieldSummary>(m, "MetricFieldSummary")
      .def_readonly("points", &geometry::MetricFieldSummary::points)
      .def_readonly("chunks", &geometry::MetricFieldSummary::chunks)
      .def_readonly("chunks_resumed", &geometry::MetricFieldSummary::chunks_resumed)
      .def_readonly("threads", &geometry::MetricFieldSummary::threads)
      .def_readonly("wall_seconds", &geometry::MetricFieldSummary::wall_seconds)
      .def_readonly("solve_seconds", &geometry::MetricFieldSummary::solve_seconds)
      .def_readonly("friction_seconds", &geometry::MetricFieldSummary::friction_seconds)
      .def_readonly("max_residual", &geometry::MetricFieldSummary::max_residual)
      .def_readonly("max_accuracy", &geometry::MetricFieldSummary::max_accuracy)
      .def_readonly("mean_iterations", &geometry::MetricFieldSummary::mean_iterations)
      .def_property_readonly(
          "status_counts",
          [](const geometry::MetricFieldSummary& s) {
    py::dict out;
    for (int k = 0; k < geometry::kNumPointStatuses; ++k)
      out[py::str(geometry::ToString(static_cast<geometry::PointStatus>(k)))] = s.status_counts[static_cast<size_t>(k)];
    return out;
          },
          "points of each status: failed, converged, converged-cold-start, converged-state-reduction, "
          "converged-extended, converged-perron")
      .def("__str__", &geometry::MetricFieldSummary::BriefReport);

  py::class_<Field>(m, "MetricField",
                    "The friction tensor over a rectilinear lambda grid: arrays of shape (n_1, ..., n_L, ...)")
      .def_property_readonly(
          "axes",
          [](const py::object& self) {
    const Field& f = self.cast<const Field&>();
    py::list axes;
    for (const auto& a : f.field.grid.axes) {
      const auto n = static_cast<py::ssize_t>(a.size());
      axes.append(PointView(self, a.data(), n, {n}, {}));
    }
    return axes;
          },
          "the grid's axes, read-only views")
      .def_property_readonly("shape", [](const Field& f) { return py::tuple(py::cast(GridShape(f.field.grid))); })
      .def_property_readonly("alpha", [](const Field& f) { return f.field.alpha; })
      .def_property_readonly("method", [](const Field& f) { return geometry::ToString(f.field.method); })
      .def_property_readonly(
          "zeta",
          [](const py::object& self) {
    const Field& f = self.cast<const Field&>();
    const py::ssize_t L = f.field.grid.dimension();
    return PointView(self, f.field.zeta, {L, L});
          },
          "zeta_ij per point, shape (n_1, ..., n_L, L, L): a read-only view of the C++ field (strided, no copy)")
      .def_property_readonly(
          "metric",
          [](const py::object& self) {
    const Field& f = self.cast<const Field&>();
    const py::ssize_t L = f.field.grid.dimension();
    return PointView(self, MetricOf(f), {L, L});
          },
          "(zeta + zeta^T) / 2 per point, shape (n_1, ..., n_L, L, L): made once, on the first read, then a "
          "read-only view like zeta")
      .def_property_readonly(
          "gain", [](const py::object& self) { return PointView(self, self.cast<const Field&>().field.gain); },
          "theta* per point, shape (n_1, ..., n_L), read-only view")
      .def_property_readonly(
          "grad",
          [](const py::object& self) {
    const Field& f = self.cast<const Field&>();
    return PointView(self, f.field.feature_mean, {f.field.grid.dimension()});
          },
          "E[phi] = grad theta*, shape (n_1, ..., n_L, L), read-only view")
      .def_property_readonly(
          "accuracy", [](const py::object& self) { return PointView(self, self.cast<const Field&>().field.accuracy); })
      .def_property_readonly(
          "condition",
          [](const py::object& self) { return PointView(self, self.cast<const Field&>().field.condition); })
      .def_property_readonly(
          "residual", [](const py::object& self) { return PointView(self, self.cast<const Field&>().field.residual); })
      .def_property_readonly(
          "status",
          [](const Field& f) {
    py::array_t<double> codes(GridShape(f.field.grid));
    double* out = codes.mutable_data();
    for (int64_t i = 0; i < f.field.num_points(); ++i)
      out[i] = f.field.status.empty() ? 1.0 : static_cast<double>(f.field.status[static_cast<size_t>(i)]);
    return codes;
          },
          "per point: 0 failed (its numbers are NaN), 1 converged, 2 converged from a cold start, 3 converged by "
          "the dense state reduction, 4 converged in extended precision (docs/formats.md); a copy")
      .def_property_readonly(
          "failures",
          [](const Field& f) {
    py::dict out;
    for (int64_t i = 0; i < f.field.num_points(); ++i)
      if (f.field.Failed(i)) out[py::int_(i)] = f.field.reason[static_cast<size_t>(i)];
    return out;
          },
          "flat index -> why the point failed, for every failed point")
      .def_readonly("summary", &Field::summary)
      .def(
          "save", [](const Field& f, const std::string& path) { geometry::SaveMetricField(path, f.field); },
          py::arg("path"), "F.npy and its companions, as `taskgeo metric-field --out F.npy` writes them")
      .def_static(
          "load",
          [](const std::string& path) {
    return Field{geometry::LoadMetricField(path), {}, {}};
          },
          py::arg("path"), "read what `taskgeo metric-field --out F.npy` wrote");

  m.def(
      "metric_field",
      [](const mdp::Mdp& x, double alpha, const py::object& range, int resolution, const py::object& axes,
         const std::string& method, int threads, int64_t chunk_size, const py::object& checkpoint, bool progress,
         const py::kwargs& kwargs) {
    py::dict kw(kwargs);
    geometry::MetricFieldOptions o;
    o.maxent.alpha = alpha;
    o.friction.method = FromString<geometry::FrictionMethod>(method);
    o.threads = threads;
    o.chunk_size = chunk_size;
    o.progress = progress;
    if (!checkpoint.is_none()) o.checkpoint_dir = py::str(checkpoint);
    ApplyKeywords(py::cast(&o.friction, py::return_value_policy::reference), kw);
    ApplyMaxEntKeywords(&o.maxent, kw);
    RejectLeftover(kw, "metric_field");
    const geometry::GridAxes grid = AxesFrom(axes, range, resolution, x.num_features());
    Field f;
    f.summary.emplace();
    f.field = SampleInterruptibly(x, grid, o, &*f.summary);
    return f;
      },
      py::arg("mdp"), py::arg("alpha") = 0.2, py::arg("range") = py::make_tuple(-1.0, 1.0), py::arg("resolution") = 101,
      py::arg("axes") = py::none(), py::arg("method") = "exact", py::arg("threads") = 0, py::arg("chunk_size") = 0,
      py::arg("checkpoint") = py::none(), py::arg("progress") = true,
      "The friction tensor on the grid range^L (resolution points per axis) or on explicit axes. "
      "chunk_size: points per chunk (0: a row of the last axis); checkpoint: a directory of chunk files to "
      "resume from. Keywords: FrictionOptions (horizon, trajectory_length, ...) and MaxEntOptions fields. "
      "Ctrl-C stops it between blocks of rows.");

  // ---- Metrics --------------------------------------------------------------
  py::class_<Metric, std::shared_ptr<Metric>>(m, "Metric", "A Riemannian metric g(lambda) on a box of lambda")
      .def_property_readonly("name", &Metric::name)
      .def_property_readonly("dimension", &Metric::dimension)
      .def_property_readonly(
          "domain",
          [](const Metric& g) {
    return py::make_tuple(FromVector(g.domain().lower), FromVector(g.domain().upper), g.domain().open);
          },
          "(lower, upper, open)")
      .def_property_readonly("evaluations", &Metric::evaluations)
      .def(
          "g", [](const Metric& g, const py::object& lam) { return FromMatrix(g.G(Lambda(g, lam))); }, py::arg("lam"))
      .def(
          "__call__", [](const Metric& g, const py::object& lam) { return FromMatrix(g.G(Lambda(g, lam))); },
          py::arg("lam"))
      .def(
          "evaluate",
          [](const Metric& g, const py::object& lam) {
    Eigen::MatrixXd G;
    std::vector<Eigen::MatrixXd> dG;
    const Eigen::VectorXd l = Lambda(g, lam);
    {
      py::gil_scoped_release release;
      g.Evaluate(l, &G, &dG);
    }
    return py::make_tuple(FromMatrix(G), FromMatrices(dG));
          },
          py::arg("lam"), "(g, dg) with dg[k] = d g / d lambda_k, shapes (L, L) and (L, L, L)")
      .def(
          "squared_speed",
          [](const Metric& g, const py::object& lam, const py::object& v) {
    return g.SquaredSpeed(Lambda(g, lam), ToVector(v, "velocity", g.dimension()));
          },
          py::arg("lam"), py::arg("velocity"))
      .def(
          "christoffel",
          [](const Metric& g, const py::object& lam, double eps) {
    const Eigen::VectorXd l = Lambda(g, lam);
    py::gil_scoped_release release;
    const auto gamma = geometry::ChristoffelSymbols(g, l, eps);
    py::gil_scoped_acquire acquire;
    return FromMatrices(gamma);
          },
          py::arg("lam"), py::arg("regularization") = 0.0, "Gamma[k, i, j] = Gamma^k_ij")
      .def(
          "gaussian_curvature",
          [](const Metric& g, const py::object& lam, double eps, double step) {
    const Eigen::VectorXd l = Lambda(g, lam);
    py::gil_scoped_release release;
    return geometry::GaussianCurvature(g, l, eps, step);
          },
          py::arg("lam"), py::arg("regularization") = 0.0, py::arg("step") = 1e-4);

  py::class_<geometry::SampledMetric, Metric, std::shared_ptr<geometry::SampledMetric>>(
      m, "SampledMetric",
      "A metric field of dimension 1 to 4 interpolated log-Euclidean (geometry/metric_sampled.h); the options of "
      "`taskgeo geodesic --metric FIELD.npy`: interpolation 'limited' (default: the C2 spline of log g with a "
      "monotonicity limiter), 'spline' or 'monotone'; smooth (Gaussian sigma in lambda units, 0: none) and "
      "smooth_of ('linear', 'log', 'log-trace') as --smooth and --smooth-of; the eigenvalue floors")
      .def(py::init([](const Field& f, const std::string& interpolation, double smooth, const std::string& smooth_of,
                       double relative_floor, double absolute_floor, const std::string& name) {
             geometry::SampledMetricOptions o;
             o.interpolation = FromString<geometry::SampledInterpolation>(interpolation);
             o.relative_floor = relative_floor;
             o.absolute_floor = absolute_floor;
             return geometry::SmoothedFieldMetric(f.field, o, smooth, smooth_of, name);
           }),
           py::arg("field"), py::arg("interpolation") = "limited", py::arg("smooth") = 0.0,
           py::arg("smooth_of") = "linear", py::arg("relative_floor") = 1e-14, py::arg("absolute_floor") = 1e-300,
           py::arg("name") = "sampled")
      .def_property_readonly("floored_nodes", &geometry::SampledMetric::floored_nodes)
      .def_property_readonly("limited_slopes", &geometry::SampledMetric::limited_slopes)
      .def_property_readonly("interpolation", &geometry::SampledMetric::interpolant);

  py::class_<geometry::MdpMetric, Metric, std::shared_ptr<geometry::MdpMetric>>(
      m, "MdpMetric", "The exact friction metric of an MDP, on the fly, exact derivatives (geometry/metric_mdp.h)")
      .def(py::init([](const mdp::Mdp& x, double alpha, const py::object& lower, const py::object& upper,
                       const py::kwargs& kwargs) {
             py::dict kw(kwargs);
             geometry::MdpMetricOptions o;
             o.maxent.alpha = alpha;
             ApplyMaxEntKeywords(&o.maxent, kw);
             RejectLeftover(kw, "MdpMetric");
             if (!lower.is_none() || !upper.is_none()) o.domain = DomainFrom(lower, upper, false, x.num_features());
             return std::make_shared<geometry::MdpMetric>(x, o);
           }),
           py::arg("mdp"), py::arg("alpha") = 0.2, py::arg("lower") = py::none(), py::arg("upper") = py::none())
      .def(
          "friction",
          [](const geometry::MdpMetric& g, const py::object& lam) {
    Eigen::MatrixXd zeta;
    std::vector<Eigen::MatrixXd> dzeta;
    const Eigen::VectorXd l = Lambda(g, lam);
    {
      py::gil_scoped_release release;
      g.Friction(l, &zeta, &dzeta);
    }
    return py::make_tuple(FromMatrix(zeta), FromMatrices(dzeta));
          },
          py::arg("lam"), "(zeta, dzeta) with dzeta[k] = d zeta / d lambda_k");

  py::class_<geometry::CallbackMetric, Metric, std::shared_ptr<geometry::CallbackMetric>>(
      m, "CallbackMetric",
      "A metric from Python: g(lam) -> (L, L) and optionally dg(lam) -> (L, L, L) (else central differences)")
      .def(py::init([](const py::function& g, int dimension, const py::object& dg, const py::object& lower,
                       const py::object& upper, bool open, const std::string& name, double fd_step) {
             const auto g_fn = HoldCallable(g);
             const int L = dimension;
             geometry::CallbackMetric::MetricFn metric = [g_fn, L](const Eigen::VectorXd& lam) {
               py::gil_scoped_acquire acquire;
               // Ctrl-C during a solve on a Python metric: KeyboardInterrupt at its next evaluation.
               if (PyErr_CheckSignals() != 0) throw py::error_already_set();
               return ToMatrix((*g_fn)(FromVector(lam)), "metric callback result", L, L);
             };
             geometry::CallbackMetric::DerivativeFn derivative;
             if (!dg.is_none()) {
               const auto dg_fn = HoldCallable(dg.cast<py::function>());
               derivative =
                   [dg_fn, L](const Eigen::VectorXd& lam) {
        py::gil_scoped_acquire acquire;
        const auto a = CheckedArray((*dg_fn)(FromVector(lam)), "metric derivative callback result", {L, L, L});
        std::vector<Eigen::MatrixXd> out;
        for (int k = 0; k < L; ++k)
          out.push_back(Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
              a.data() + k * L * L, L, L));
        return out;
               };
             }
             return std::make_shared<geometry::CallbackMetric>(name, DomainFrom(lower, upper, open, L), metric,
                                                               derivative, fd_step);
           }),
           py::arg("g"), py::arg("dimension") = 2, py::arg("dg") = py::none(), py::arg("lower") = py::none(),
           py::arg("upper") = py::none(), py::arg("open") = false, py::arg("name") = "callback",
           py::arg("fd_step") = 1e-6);

  auto constant = [](std::shared_ptr<const Metric> g) { return std::const_pointer_cast<Metric>(g); };
  m.def(
      "poincare_half_plane", [constant]() { return constant(geometry::PoincareHalfPlane()); },
      "g = (dx^2 + dy^2) / y^2 on y > 0, K = -1");
  m.def(
      "unit_sphere", [constant]() { return constant(geometry::UnitSphere()); },
      "g = dtheta^2 + sin^2(theta) dphi^2, K = 1");
  m.def(
      "warped_flat", [constant](double shear) { return constant(geometry::WarpedFlat(shear)); }, py::arg("shear") = 0.5,
      "The Euclidean plane in the coordinates (x, y + shear x^2)");
  m.def(
      "poincare_distance",
      [](const py::object& p, const py::object& q) {
    return geometry::PoincareDistance(ToVector(p, "p", 2), ToVector(q, "q", 2));
      },
      py::arg("p"), py::arg("q"));
  m.def(
      "sphere_distance",
      [](const py::object& p, const py::object& q) {
    return geometry::SphereDistance(ToVector(p, "p", 2), ToVector(q, "q", 2));
      },
      py::arg("p"), py::arg("q"));
  m.def(
      "warped_flat_distance",
      [](const py::object& p, const py::object& q, double shear) {
    return geometry::WarpedFlatDistance(ToVector(p, "p", 2), ToVector(q, "q", 2), shear);
      },
      py::arg("p"), py::arg("q"), py::arg("shear") = 0.5);

  // ---- Paths ----------------------------------------------------------------
  py::class_<geometry::Path>(m, "Path", "lambda(t) sampled: points (n, L) at times (n,), t from 0 to 1")
      .def(py::init([](const py::object& points, const py::object& times, const std::string& interpolation) {
             geometry::Path p;
             p.points = ToMatrix(points, "points (n, L)");
             p.times = times.is_none() ? Eigen::VectorXd::LinSpaced(p.points.rows(), 0, 1)
                                       : ToVector(times, "times (n,)", p.points.rows());
             p.interpolation = FromString<geometry::PathInterpolation>(interpolation);
             RequireValid(p, "path");
             return p;
           }),
           py::arg("points"), py::arg("times") = py::none(), py::arg("interpolation") = "cubic")
      .def_property_readonly("points", [](const geometry::Path& p) { return FromMatrix(p.points); })
      .def_property_readonly("times", [](const geometry::Path& p) { return FromVector(p.times); })
      .def_property_readonly("interpolation",
                             [](const geometry::Path& p) { return geometry::ToString(p.interpolation); })
      .def("__len__", &geometry::Path::size)
      .def(
          "point", [](const geometry::Path& p, double t) { return FromVector(geometry::PathPoint(p, t)); },
          py::arg("t"))
      .def(
          "velocity", [](const geometry::Path& p, double t) { return FromVector(geometry::PathVelocity(p, t)); },
          py::arg("t"));
  m.def(
      "straight_path",
      [](const py::object& a, const py::object& b, int n, const std::string& interpolation) {
    const Eigen::VectorXd from = ToVector(a, "start");
    return geometry::StraightPath(from, ToVector(b, "end", from.size()), n,
                                  FromString<geometry::PathInterpolation>(interpolation));
      },
      py::arg("start"), py::arg("end"), py::arg("n") = 129, py::arg("interpolation") = "cubic");
  m.def(
      "length",
      [](const Metric& g, const geometry::Path& p, double eps) {
    return Interruptible([&] { return geometry::Length(g, p, eps); });
      },
      py::arg("metric"), py::arg("path"), py::arg("regularization") = 0.0,
      "int sqrt(lambda'^T (g + eps I) lambda') dt");
  m.def(
      "energy",
      [](const Metric& g, const geometry::Path& p, double eps) {
    return Interruptible([&] { return geometry::Energy(g, p, eps); });
      },
      py::arg("metric"), py::arg("path"), py::arg("regularization") = 0.0, "int lambda'^T (g + eps I) lambda' dt");
  m.def(
      "excess_work",
      [](const Metric& g, const geometry::Path& p, double duration, double eps) {
    return Interruptible([&] { return geometry::ExcessWork(g, p, duration, eps); });
      },
      py::arg("metric"), py::arg("path"), py::arg("duration"), py::arg("regularization") = 0.0, "energy / duration");
  m.def(
      "cumulative_length",
      [](const Metric& g, const geometry::Path& p, double eps) {
    return FromVector(Interruptible([&] { return geometry::CumulativeLength(g, p, eps); }));
      },
      py::arg("metric"), py::arg("path"), py::arg("regularization") = 0.0);
  m.def("reparameterize_constant_speed", &geometry::ReparameterizeConstantSpeed, py::arg("metric"), py::arg("path"),
        py::arg("points") = 0, py::arg("regularization") = 0.0, py::call_guard<py::gil_scoped_release>());
  m.def("path_to_csv", &geometry::PathToCsv, py::arg("metric"), py::arg("path"), py::arg("regularization") = 0.0,
        py::call_guard<py::gil_scoped_release>());
}

}  // namespace taskgeo::python
